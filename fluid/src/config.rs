//! The standard 2D tank solver assembled from the default parts.

use nalgebra::{SVector, Vector2, Vector3};

use crate::adami2012::Adami2012;
use crate::depth_friction::{coefficients, first_sloshing_frequency, DepthFriction};
use crate::error::FluidError;
use crate::fourtakas2019::Fourtakas2019;
use crate::morris1997::Morris1997;
use crate::particles::Particles;
use crate::solver::{Kinematics, Parts, Settings, Solver};
use crate::integrator::SphTimeScheme;
use crate::sps::Turbulence;
use crate::tait::Tait;
use crate::sph_liquid::TankSphD;
use crate::tank::{box_wall_particles, box_wall_particles_periodic_z, channel_walls, fill_box, fill_column, wall_particles, Tank};
use crate::wendland_c2::WendlandC2;
use crate::eos::EquationOfState;

/// The default 2D solver: Wendland C2, Tait, Fourtakas et al. (2019) density
/// diffusion, Morris laminar (+ optional Monaghan) viscosity, Adami et al. (2012)
/// walls, symplectic time stepping.
pub type TankSph = Solver<2, WendlandC2<2>, Tait, Fourtakas2019, Morris1997, Adami2012, SphTimeScheme>;

/// The fluid particles of a fill: positions, depths below the free surface \[m\] and the
/// mass of each \[kg\].
struct Fill<const D: usize> {
    x: Vec<SVector<f64, D>>,
    depth: Vec<f64>,
    mass: f64,
}

/// Everything that defines a 2D tank run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SphConfig {
    /// Tank geometry.
    pub tank: Tank,
    /// Fill depth of the level tank \[m\].
    pub fill: f64,
    /// Liquid density [kg/m^3].
    pub rho0: f64,
    /// Kinematic viscosity [m^2/s].
    pub nu: f64,
    /// Particle spacing \[m\].
    pub dx: f64,
    /// Smoothing length over spacing; 1.6 by default. At 1.3 or 1.4 the square start
    /// lattice is a stable crystal that resists small shears: under a 0.5 deg forced roll
    /// its moment falls 23-26% short of linear theory (`fluid/tests/linear_theory.rs`).
    /// From 1.5 the arrangement disorders and the liquid follows the theory.
    pub h_over_dx: f64,
    /// Sound speed [m/s].
    pub c0: f64,
    /// Density diffusion coefficient delta.
    pub delta: f64,
    /// Artificial viscosity alpha (0 = none); 0.005 by default, which keeps the largest
    /// particle speed of a tank at rest below 0.5% of sqrt(g h) at h = 1.6 dx.
    pub alpha: f64,
    /// Courant number.
    pub cfl: f64,
    /// Gravity [m/s^2].
    pub gravity: f64,
    /// Out-of-plane depth \[m\].
    pub depth: f64,
    /// Neighbour-list skin as a fraction of the kernel support.
    pub skin_ratio: f64,
    /// A forced time step \[s\].
    pub fixed_dt: Option<f64>,
    /// The time scheme ([`SphTimeScheme::Symplectic`] by default).
    pub time_scheme: SphTimeScheme,
    /// Roll angle at which the initial free surface is level in the world \[rad\].
    pub phi_fill: f64,
    /// Fill only a column this wide against the left wall \[m\] (a dam break); the
    /// tank level otherwise.
    pub fill_width: Option<f64>,
    /// A channel periodic along x (walls only at the bottom and top, filled to the
    /// top; `fill` must equal the height), for flows with exact viscous solutions.
    pub periodic_x: bool,
    /// 3D only: the tank periodic along z (the front/back direction) with the period
    /// `depth`, and no front and back walls. For a flow that is uniform across the depth
    /// (a planar sloshing mode) this is exactly a tank with free-slip front and back
    /// walls: by symmetry nothing varies along z and nothing shears. Off by default (the
    /// real no-slip walls); `depth` must then exceed twice the neighbour search radius
    /// `2 (2h) (1 + skin_ratio)`, so that no pair is met twice.
    pub periodic_z: bool,
    /// A constant body force per unit mass added to gravity [m/s^2].
    pub extra_body: [f64; 2],
    /// Friction of the front and back walls `depth` apart (a 2D model of the finite
    /// depth, [`crate::depth_friction`]); off by default.
    pub depth_friction: DepthFriction,
    /// The turbulence closure ([`crate::sps`]); none by default.
    #[serde(default)]
    pub turbulence: Turbulence,
}

impl Default for SphConfig {
    /// SPHERIC Test 9 with its fill of water at dx = fill / 16 ([`slosh_spheric9::data`]).
    fn default() -> Self {
        let b = slosh_spheric9::data();
        Self {
            tank: Tank::default(),
            fill: b.fill,
            rho0: b.water().density,
            nu: b.water().kinematic_viscosity(),
            dx: b.fill / 16.0,
            h_over_dx: 1.6,
            c0: 20.0,
            delta: 0.1,
            alpha: 0.005,
            cfl: 0.25,
            gravity: b.gravity,
            depth: b.tank.depth,
            skin_ratio: 0.1,
            fixed_dt: None,
            time_scheme: SphTimeScheme::Symplectic,
            phi_fill: 0.0,
            fill_width: None,
            periodic_x: false,
            periodic_z: false,
            extra_body: [0.0, 0.0],
            depth_friction: DepthFriction::default(),
            turbulence: Turbulence::none(),
        }
    }
}

/// The weight `-(1/2) sum_j V_j F(r_j) r_j^2 r_j^2 / (r_j^2 + 0.01 h^2)` of the Morris
/// Laplacian over a square lattice of spacing `dx` (2D): 1 in the continuum limit
/// without the regularisation, 0.957 at h = 1.3 dx. The laminar viscosity is divided
/// by it, so that the discrete Laplacian of a quadratic velocity field is exact on the
/// lattice; without this a Poiseuille flow runs 4-5% fast at h = 1.3 dx.
pub fn laplacian_lattice_moment(h: f64, dx: f64) -> f64 {
    use crate::kernel::Kernel;
    let k = WendlandC2::<2>::new(h);
    let n = (k.support() / dx).ceil() as i64 + 1;
    let mut s = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            let r2 = ((i * i + j * j) as f64) * dx * dx;
            if r2 == 0.0 || r2 >= k.support() * k.support() {
                continue;
            }
            s += dx * dx * k.grad_factor(r2.sqrt()) * r2 * r2 / (r2 + 0.01 * h * h);
        }
    }
    -0.5 * s
}

/// The 3D twin of [`laplacian_lattice_moment`]: the weight of the Morris Laplacian over
/// a cubic lattice of spacing `dx` with the 3D Wendland C2 kernel (1 in the continuum
/// limit in any dimension, as `sum_j V_j F(r_j) r_j^2 = -D` and the lattice's isotropy
/// gives `-1/D` of it to each axis).
pub fn laplacian_lattice_moment_3d(h: f64, dx: f64) -> f64 {
    use crate::kernel::Kernel;
    let k = WendlandC2::<3>::new(h);
    let n = (k.support() / dx).ceil() as i64 + 1;
    let mut s = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for l in -n..=n {
                let r2 = ((i * i + j * j + l * l) as f64) * dx * dx;
                if r2 == 0.0 || r2 >= k.support() * k.support() {
                    continue;
                }
                s += dx * dx * dx * k.grad_factor(r2.sqrt()) * r2 * r2 / (r2 + 0.01 * h * h);
            }
        }
    }
    -0.5 * s * 2.0 / 3.0
}

fn bad(field: &str, value: f64, reason: &str) -> FluidError {
    FluidError::InvalidConfig { field: field.into(), value, reason: reason.into() }
}

/// A switch that is on where it cannot be (its value printed as `true`).
fn bad_switch(field: &str, reason: &str) -> FluidError {
    FluidError::InvalidChoice { field: field.into(), value: "true".into(), reason: reason.into() }
}

impl SphConfig {
    /// The damping rate [1/s] and added-mass fraction of the front/back wall friction,
    /// `[0, 0]` when it is off. Evaluated at the case's frequency or, by default, at the
    /// first linear sloshing frequency of the filling.
    pub fn depth_friction_coefficients(&self) -> [f64; 2] {
        if !self.depth_friction.enabled || self.nu == 0.0 {
            return [0.0, 0.0];
        }
        let omega = self
            .depth_friction
            .omega
            .unwrap_or_else(|| first_sloshing_frequency(self.gravity, self.tank.length, self.fill));
        let (d, m) = coefficients(self.nu, self.depth, omega);
        [d, m]
    }

    /// Checks ranges; errors name the setting.
    pub fn validate(&self) -> Result<(), FluidError> {
        let pos = |f: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(f, v, "must be positive")) };
        pos("tank.length", self.tank.length)?;
        pos("tank.height", self.tank.height)?;
        pos("fill", self.fill)?;
        pos("density", self.rho0)?;
        if !(self.nu >= 0.0 && self.nu.is_finite()) {
            return Err(bad("viscosity", self.nu, "must not be negative"));
        }
        pos("dx", self.dx)?;
        pos("h_over_dx", self.h_over_dx)?;
        pos("sound_speed", self.c0)?;
        if !(self.gravity >= 0.0 && self.gravity.is_finite()) {
            return Err(bad("gravity", self.gravity, "must not be negative"));
        }
        for (k, b) in self.extra_body.iter().enumerate() {
            if !b.is_finite() {
                return Err(bad(&format!("extra_body[{k}]"), *b, "must be finite"));
            }
        }
        pos("depth", self.depth)?;
        if let Some(w) = self.depth_friction.omega {
            pos("depth_friction.omega", w)?;
        }
        pos("cfl", self.cfl)?;
        if self.cfl > 1.0 {
            return Err(bad("cfl", self.cfl, "must not exceed 1"));
        }
        if !(self.delta >= 0.0 && self.delta <= 1.0) {
            return Err(bad("delta", self.delta, "must be in [0, 1]"));
        }
        if !(self.alpha >= 0.0 && self.alpha.is_finite()) {
            return Err(bad("artificial_viscosity", self.alpha, "must not be negative"));
        }
        if !(self.skin_ratio >= 0.0 && self.skin_ratio < 1.0) {
            return Err(bad("skin_ratio", self.skin_ratio, "must be in [0, 1)"));
        }
        if self.periodic_x {
            if self.fill != self.tank.height {
                return Err(bad("fill", self.fill, "a periodic channel is filled to its height"));
            }
            if self.tank.length <= 2.2 * 2.0 * self.h() * (1.0 + self.skin_ratio) {
                return Err(bad("tank.length", self.tank.length, "a periodic channel must be longer than twice the search radius"));
            }
        } else if self.fill >= self.tank.height {
            return Err(bad("fill", self.fill, &format!("is deeper than the tank ({} m)", self.tank.height)));
        }
        let across = self.fill / self.dx;
        if across < 8.0 - 1e-9 {
            return Err(bad("dx", self.dx, &format!("gives {across:.1} particles across the fill depth; at least 8 are needed")));
        }
        if let Some(dt) = self.fixed_dt {
            pos("time_step", dt)?;
            // The acoustic limit at rest is known before the run; the viscous and
            // body-force limits are checked at every step.
            let acoustic = self.cfl * self.h() / self.c0;
            if dt > acoustic {
                return Err(bad("time_step", dt, &format!("exceeds the acoustic stability limit cfl h / c0 = {acoustic:.3e} s")));
            }
        }
        if let Some(w) = self.fill_width {
            if !(w > 0.0 && w <= self.tank.length) {
                return Err(bad("fill_width", w, "must be positive and at most the tank's length"));
            }
            if self.phi_fill != 0.0 {
                return Err(bad("phi_fill", self.phi_fill, "a column fill needs a level tank"));
            }
        }
        if !self.phi_fill.is_finite() || self.phi_fill.abs() > 1.2 {
            return Err(bad("phi_fill", self.phi_fill, "must be within +-1.2 rad"));
        }
        Ok(())
    }

    /// The smoothing length \[m\].
    pub fn h(&self) -> f64 {
        self.h_over_dx * self.dx
    }

    /// Builds the solver: hydrostatic density on a lattice below a surface level in
    /// the world at `phi_fill`, walls of ceil(2h/dx) layers, at time `t0` with the
    /// tank at `kin`.
    pub fn build(&self, kin: Kinematics) -> Result<TankSph, FluidError> {
        self.validate()?;
        if self.periodic_z {
            return Err(bad("periodic_z", 1.0, "is a 3D set-up (the 2D tank has no z)"));
        }
        let (x, depth) = fill_column(&self.tank, self.dx, self.fill, self.phi_fill, self.fill_width);
        // Mass from the exact area, so the liquid's weight is exact.
        let width = self.fill_width.unwrap_or(self.tank.length);
        let mass = self.rho0 * width * self.fill / x.len() as f64;
        let layers = self.wall_layers();
        let (wx, wv) = if self.periodic_x { channel_walls(&self.tank, self.dx, layers) } else { wall_particles(&self.tank, self.dx, layers) };
        let wx: Vec<Vector2<f64>> = wx;
        let period = [if self.periodic_x { self.tank.length } else { 0.0 }, 0.0, 0.0];
        let lattice = laplacian_lattice_moment(self.h(), self.dx);
        self.assemble(Fill { x, depth, mass }, (wx, wv), lattice, period, self.depth_friction_coefficients(), f64::INFINITY, kin)
    }

    /// Layers of wall particles: enough for the kernel's support, ceil(2h/dx).
    fn wall_layers(&self) -> usize {
        (2.0 * self.h() / self.dx - 1e-9).ceil() as usize
    }

    /// The solver of either dimension from its fluid and wall particles: the parts (the
    /// Laplacian's viscosity divided by the `lattice` moment of the dimension's lattice)
    /// and the settings of this configuration, the fluid's density hydrostatic.
    fn assemble<const D: usize>(
        &self,
        fill: Fill<D>,
        walls: (Vec<SVector<f64, D>>, Vec<f64>),
        lattice: f64,
        period: [f64; 3],
        depth_friction: [f64; 2],
        reach: f64,
        kin: Kinematics,
    ) -> Result<TankSphD<D>, FluidError> {
        let h = self.h();
        let eos = Tait::new(self.rho0, self.c0);
        let rho: Vec<f64> = fill.depth.iter().map(|d| eos.density(self.rho0 * self.gravity * d)).collect();
        let parts = Parts {
            kernel: WendlandC2::<D>::new(h),
            eos,
            diffusion: Fourtakas2019::new(self.delta, h, self.c0, self.rho0),
            viscosity: Morris1997::new(self.nu / lattice, h, self.alpha, self.c0),
            wall: Adami2012,
            integrator: self.time_scheme,
        };
        let set = Settings {
            tank: self.tank,
            dx: self.dx,
            gravity: self.gravity,
            depth: self.depth,
            cfl: self.cfl,
            skin: self.skin_ratio * 2.0 * h,
            fixed_dt: self.fixed_dt,
            period,
            extra_body: self.extra_body,
            body_oscillation: [0.0, 0.0],
            depth_friction,
            reach,
            turbulence: self.turbulence.closure(self.dx)?,
        };
        Solver::new(parts, set, Particles::<D>::new(fill.x, rho, fill.mass), walls.0, walls.1, kin)
    }

    /// Checks what the 3D tank cannot have on top of [`Self::validate`]: the front and
    /// back walls are real, so the 2D depth-friction model is refused, as are the
    /// periodic channel and the column fill (2D set-ups); `reach` must hold the fill.
    pub fn validate_3d(&self, reach: Option<f64>) -> Result<(), FluidError> {
        self.validate()?;
        if self.depth_friction.enabled {
            return Err(bad_switch("depth_friction.enabled", "is a 2D model of the front and back walls; in 3D the walls are real"));
        }
        if self.periodic_x {
            return Err(bad_switch("periodic_x", "is a 2D set-up"));
        }
        if let Some(w) = self.fill_width {
            return Err(bad("fill_width", w, "is a 2D set-up"));
        }
        let across = self.depth / self.dx;
        if across < 2.0 - 1e-9 {
            return Err(bad("dx", self.dx, &format!("gives {across:.1} particles across the tank's depth; at least 2 are needed in 3D")));
        }
        if self.periodic_z {
            let radius = 2.0 * self.h() * (1.0 + self.skin_ratio);
            if self.depth <= 2.0 * radius {
                return Err(bad("depth", self.depth, &format!("a tank periodic along z must be deeper than twice the search radius ({:.4} m)", 2.0 * radius)));
            }
        }
        if let Some(r) = reach {
            let top = self.fill + 0.5 * self.tank.length * self.phi_fill.abs().tan();
            if !(r.is_finite() && r > top) {
                return Err(bad("wall_reach", r, &format!("must be above the initial liquid ({top:.4} m above the bottom)")));
            }
        }
        Ok(())
    }

    /// Builds the 3D solver: the tank a closed box with front and back walls at
    /// `z = -depth/2` and `z = depth/2`, the liquid the 2D fill repeated across the
    /// depth (hydrostatic density, mass from the exact volume `length fill depth`), wall
    /// particles of ceil(2h/dx) layers on all six faces (lid included), or, with
    /// `reach = Some(r)`, only below `r` plus the kernel support above the bottom
    /// ([`box_wall_particles`]; the liquid is then held below `r`). The roll is about the
    /// z axis through O; gravity and the frame forces act in the x-y plane; there is no
    /// depth-friction term. With [`Self::periodic_z`] there are no front and back walls
    /// (the wall particles of the four other faces span the depth once) and the liquid
    /// is periodic along z with the period `depth` (free-slip front and back).
    pub fn build_3d(&self, kin: Kinematics, reach: Option<f64>) -> Result<TankSphD<3>, FluidError> {
        self.validate_3d(reach)?;
        let (x, depth) = fill_box(&self.tank, self.depth, self.dx, self.fill, self.phi_fill);
        let mass = self.rho0 * self.tank.length * self.fill * self.depth / x.len() as f64;
        let layers = self.wall_layers();
        use crate::kernel::Kernel;
        let reach_cut = reach.map(|r| (r, WendlandC2::<3>::new(self.h()).support()));
        let (wx, wv) = if self.periodic_z {
            box_wall_particles_periodic_z(&self.tank, self.depth, self.dx, layers, reach_cut)
        } else {
            box_wall_particles(&self.tank, self.depth, self.dx, layers, reach_cut)
        };
        let wx: Vec<Vector3<f64>> = wx;
        let period = [0.0, 0.0, if self.periodic_z { self.depth } else { 0.0 }];
        let lattice = laplacian_lattice_moment_3d(self.h(), self.dx);
        self.assemble(Fill { x, depth, mass }, (wx, wv), lattice, period, [0.0, 0.0], reach.unwrap_or(f64::INFINITY), kin)
    }
}
