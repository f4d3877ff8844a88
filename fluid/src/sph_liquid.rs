//! The SPH solver as a [`Liquid`], generic over the dimension.
//!
//! Variables beside `Q_fluid`: outputs `energy` (kinetic + potential in the inertial
//! frame, potential from O), `com_x`, `com_y` (centre of mass in the tank frame),
//! `work_fluid` (integral of `Q_fluid phi_dot dt` with the liquid's own inputs),
//! `max_speed` (largest particle speed in the tank frame); locals `particles` and
//! `wall_particles`. The solver keeps its angular impulse, so the component can report
//! the step-mean moment. `advance` takes as many SPH steps as the stability limit needs
//! and lands exactly on the step's end; the state is saved and serialised bit-exactly.
//! Optional particle snapshots for visualisation are written at a fixed interval, and
//! once more when a step fails (for a post-mortem).

use std::path::PathBuf;
use std::sync::Arc;

use crate::adami2012::Adami2012;
use crate::error::FluidError;
use crate::fourtakas2019::Fourtakas2019;
use crate::liquid::{Liquid, LiquidVariable, RollKinematics};
use crate::morris1997::Morris1997;
use crate::solver::{Solver, SolverState};
use crate::integrator::SphTimeScheme;
use crate::tait::Tait;
use crate::vtk::{write_pvd, write_vtp, PointField};
use crate::wendland_c2::WendlandC2;

/// The default solver in `D` dimensions: Wendland C2, Tait, Fourtakas et al. (2019)
/// density diffusion, Morris laminar (+ optional Monaghan) viscosity, Adami et al.
/// (2012) walls, symplectic time stepping.
pub type TankSphD<const D: usize> = Solver<D, WendlandC2<D>, Tait, Fourtakas2019, Morris1997, Adami2012, SphTimeScheme>;

/// Where and how often to write particle snapshots.
#[derive(Clone, Debug)]
pub struct Snapshots {
    /// Folder (created if needed).
    pub dir: PathBuf,
    /// Interval \[s\].
    pub interval: f64,
}

/// The SPH solver with its thread pool, settling time and snapshots.
pub struct SphLiquid<const D: usize> {
    solver: TankSphD<D>,
    pool: Arc<rayon::ThreadPool>,
    settle: f64,
    settled: bool,
    snapshots: Option<Snapshots>,
    next_snapshot: f64,
    snapshot_index: usize,
    /// Times of the snapshots written, for the `.pvd` collection.
    snapshot_times: Vec<f64>,
}

/// The saved state of an [`SphLiquid`]: the solver's and the snapshot clock's.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SphLiquidState<const D: usize> {
    solver: SolverState<D>,
    next_snapshot: f64,
    snapshot_index: usize,
}

/// The name of the SPH liquid's local variable holding its number of fluid particles.
pub const PARTICLES: &str = "particles";
/// The name of its local variable holding its number of wall (dummy) particles.
pub const WALL_PARTICLES: &str = "wall_particles";

const SPH_VARIABLES: [LiquidVariable; 7] = [
    LiquidVariable::output("energy", "J", "liquid energy, kinetic + potential (from O), inertial frame"),
    LiquidVariable::output("com_x", "m", "centre of mass x, tank frame"),
    LiquidVariable::output("com_y", "m", "centre of mass y, tank frame"),
    LiquidVariable::interface_output(slosh_coupler::interface::WORK_FLUID, "work of Q_fluid on the roll, with the fluid's inputs"),
    LiquidVariable::output("max_speed", "m/s", "largest particle speed in the tank frame"),
    LiquidVariable::local(PARTICLES, "", "number of fluid particles"),
    LiquidVariable::local(WALL_PARTICLES, "", "number of wall (dummy) particles"),
];

impl<const D: usize> SphLiquid<D> {
    /// Wraps `solver`, run on `threads` rayon threads, settling for `settle` seconds at
    /// the initial angle before the start.
    pub fn new(solver: TankSphD<D>, threads: usize, settle: f64, snapshots: Option<Snapshots>) -> Result<Self, FluidError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|source| FluidError::Threads { threads, source })?;
        Ok(Self { solver, pool: Arc::new(pool), settle, settled: settle <= 0.0, snapshots, next_snapshot: f64::INFINITY, snapshot_index: 0, snapshot_times: Vec::new() })
    }

    /// The solver.
    pub fn solver(&self) -> &TankSphD<D> {
        &self.solver
    }

    /// Writes a snapshot now, if snapshots are on: the particles as `sph_NNNNN.vtp`
    /// (VTK XML poly data, binary; pressure, density, velocity), the wall particles once
    /// as `walls.vtp` (volume), and the collection `sph.pvd` of every snapshot so far
    /// with its time, the walls as a second part, so that ParaView opens `sph.pvd` as an
    /// animated series in the tank frame.
    pub fn write_snapshot(&mut self) -> Result<(), FluidError> {
        let Some(s) = &self.snapshots else { return Ok(()) };
        std::fs::create_dir_all(&s.dir).map_err(|source| FluidError::Io { path: s.dir.clone(), source })?;
        let (t, phi) = (self.solver.time(), self.solver.kinematics().at(self.solver.time())[0]);
        let walls = s.dir.join("walls.vtp");
        if !walls.is_file() {
            let w = self.solver.wall_positions();
            let vol = self.solver.wall_volumes();
            write_vtp(&walls, t, phi, w, &[PointField::Scalar("volume", vol)])?;
        }
        let name = format!("sph_{:05}.vtp", self.snapshot_index);
        let p = self.solver.particles();
        let mut fields = vec![
            PointField::Scalar("pressure", self.solver.pressures()),
            PointField::Scalar("density", p.rho()),
            PointField::Vector("velocity", p.v()),
        ];
        // With the SPS closure, each particle's eddy viscosity.
        let nu_t = self.solver.eddy_viscosity();
        if !nu_t.is_empty() {
            fields.push(PointField::Scalar("eddy_viscosity", nu_t));
        }
        write_vtp(&s.dir.join(&name), t, phi, p.x(), &fields)?;
        self.snapshot_times.truncate(self.snapshot_index);
        self.snapshot_times.push(t);
        self.snapshot_index += 1;
        let steps: Vec<(f64, String)> = self.snapshot_times.iter().enumerate().map(|(k, &t)| (t, format!("sph_{k:05}.vtp"))).collect();
        write_pvd(&s.dir.join("sph.pvd"), &steps, Some("walls.vtp"))
    }
}

impl<const D: usize> Liquid for SphLiquid<D> {
    type State = SphLiquidState<D>;

    fn model_name(&self) -> &'static str {
        "sph"
    }
    fn variables(&self) -> &[LiquidVariable] {
        &SPH_VARIABLES
    }
    fn variable(&self, index: usize) -> f64 {
        let s = &self.solver;
        match index {
            0 => s.energy(),
            1 => s.centre_of_mass()[0],
            2 => s.centre_of_mass()[1],
            3 => s.work(),
            4 => s.max_speed(),
            5 => s.particles().x().len() as f64,
            _ => s.wall_positions().len() as f64,
        }
    }
    fn initialize(&mut self, t0: f64, kinematics: [f64; 3]) -> Result<(), FluidError> {
        let pool = self.pool.clone();
        let (settle, settled) = (self.settle, self.settled);
        let solver = &mut self.solver;
        pool.install(|| -> Result<(), FluidError> {
            solver.initialize(t0)?;
            solver.set_kinematics(kinematics, [0.0; 3])?;
            if !settled {
                solver.settle(kinematics[0], settle)?;
            }
            solver.initialize(t0)
        })?;
        self.settled = true;
        if let Some(s) = &self.snapshots {
            self.next_snapshot = t0 + s.interval;
            self.write_snapshot()?;
        }
        Ok(())
    }
    fn advance(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        let pool = self.pool.clone();
        let solver = &mut self.solver;
        let r = pool.install(|| -> Result<(), FluidError> {
            solver.set_kinematics(kinematics.value, kinematics.slope)?;
            solver.advance_to(t + dt)
        });
        if let Err(e) = r {
            // Keep the last state on disk for a post-mortem.
            let _ = self.write_snapshot();
            return Err(e);
        }
        if let Some(s) = &self.snapshots {
            if self.solver.time() >= self.next_snapshot - 1e-9 {
                self.next_snapshot += s.interval * ((self.solver.time() - self.next_snapshot) / s.interval).floor().max(0.0) + s.interval;
                self.write_snapshot()?;
            }
        }
        Ok(())
    }
    fn time(&self) -> f64 {
        self.solver.time()
    }
    fn moment(&self) -> f64 {
        self.solver.moment()
    }
    fn impulse(&self) -> Option<f64> {
        Some(self.solver.impulse())
    }
    fn save(&self) -> SphLiquidState<D> {
        SphLiquidState { solver: self.solver.save(), next_snapshot: self.next_snapshot, snapshot_index: self.snapshot_index }
    }
    fn restore(&mut self, state: &SphLiquidState<D>) -> Result<(), FluidError> {
        let pool = self.pool.clone();
        let solver = &mut self.solver;
        pool.install(|| solver.restore(&state.solver))?;
        self.next_snapshot = state.next_snapshot;
        self.snapshot_index = state.snapshot_index;
        Ok(())
    }
}
