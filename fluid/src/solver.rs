//! The SPH solver of a liquid in a rolling tank, in the tank's frame.
//!
//! The walls stand still; the liquid feels gravity turned by -phi,
//! `g_tank = R(-phi) (0, -g) = (-g sin phi, -g cos phi)`, plus the frame's Euler
//! `-phi'' e_z x r`, centrifugal `phi'^2 r` and Coriolis `-2 phi' e_z x v`
//! accelerations, with r measured from the rotation axis O (the origin).
//!
//! One force evaluation: pressures from the equation of state; wall-particle states
//! (Adami-type extrapolation) as a gather over the walls; then, as a gather over the
//! fluid, momentum (pressure, viscosity), continuity and density diffusion; or, with
//! [`PairMode::PairsOnce`], those fluid-fluid terms once per pair into a buffer that the
//! gather then reads in the same order, for the same bits. The
//! liquid's moment on the tank is the sum over fluid-wall pairs of `x_w x F_w`,
//! `F_w` the force on the wall particle, summed per fluid particle in parallel and
//! then over particles in index order, so results do not depend on the thread count.

use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

use crate::density_diffusion::DensityDiffusion;
use crate::eos::EquationOfState;
use crate::error::FluidError;
use crate::integrator::Integrator;
use crate::kernel::Kernel;
use crate::lanes::{self, arr, vector};
use crate::pair;
use crate::neighbours::{fill_rows, CellList, Grid, NeighbourList};
use crate::particles::{Particles, Rates};
use crate::sps::Sps;
use crate::tank::Tank;
use crate::viscosity::Viscosity;
use crate::wall::{WallBoundary, WallState};

/// Roll kinematics of the tank, varying linearly in time over a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kinematics {
    /// Time at which `value` holds \[s\].
    pub t0: f64,
    /// phi, phi', phi'' [rad, rad/s, rad/s^2] at t0.
    pub value: [f64; 3],
    /// Their rates of change [per s].
    pub slope: [f64; 3],
}

impl Kinematics {
    /// Held values.
    pub fn held(t0: f64, phi: f64, phi_dot: f64, phi_ddot: f64) -> Self {
        Self { t0, value: [phi, phi_dot, phi_ddot], slope: [0.0; 3] }
    }
    /// (phi, phi', phi'') at time t.
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 3] {
        let d = t - self.t0;
        [self.value[0] + self.slope[0] * d, self.value[1] + self.slope[1] * d, self.value[2] + self.slope[2] * d]
    }
}

/// Numerical settings that are not part of a physics trait.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The tank.
    pub tank: Tank,
    /// Particle spacing \[m\].
    pub dx: f64,
    /// Gravity [m/s^2].
    pub gravity: f64,
    /// The tank's depth \[m\]: in 2D the out-of-plane depth multiplying moments, masses
    /// and energies; in 3D the distance between the front and back walls, at
    /// `z = -depth/2` and `z = depth/2` (the moments are then the liquid's own).
    pub depth: f64,
    /// Courant number of the acoustic limit `dt <= cfl h / (c0 + v_max)`.
    pub cfl: f64,
    /// Neighbour-list skin beyond the kernel support \[m\]; the lists are rebuilt (and
    /// the particles re-sorted by cell) when a particle has moved half of it.
    pub skin: f64,
    /// A forced time step \[s\], checked against the limit; `None` = adaptive.
    pub fixed_dt: Option<f64>,
    /// Period of each coordinate \[m\] (x, y, z; only the first D are used), 0 = not
    /// periodic: x for the 2D channel, z for the 3D tank without front and back walls
    /// (free slip by symmetry), x and y for the 3D flow between two plates. A periodic
    /// coordinate's domain starts at the tank's left wall (x), its bottom (y) or
    /// `-depth/2` (z) and the particles are wrapped into it after every step.
    pub period: [f64; 3],
    /// A constant body force per unit mass added to gravity, in the tank frame [m/s^2].
    pub extra_body: [f64; 2],
    /// An oscillating body force per unit mass along x, `[F, omega]`: `F cos(omega t)`
    /// [m/s^2] is added to gravity at time t (the drive of the oscillatory plate flow,
    /// [`crate::plates`]); `F = 0` = off.
    pub body_oscillation: [f64; 2],
    /// Front/back wall friction `[lambda_d, lambda_m]`: damping rate [1/s] and added-mass
    /// fraction of the depth-averaged model ([`crate::depth_friction`]); zeros = off.
    pub depth_friction: [f64; 2],
    /// Height above the bottom that the liquid must stay below \[m\], because the wall
    /// particles beyond it were left out ([`crate::tank::box_wall_particles`]); a particle
    /// above it stops the run with [`FluidError::ReachExceeded`]. Infinite = every wall.
    pub reach: f64,
    /// The sub-particle-scale eddy viscosity ([`crate::sps`]); `None` = laminar only.
    pub turbulence: Option<Sps>,
}

/// Counters of the work done.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Time steps.
    pub steps: u64,
    /// Force evaluations.
    pub evaluations: u64,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
}

/// How the fluid-fluid terms of a force evaluation are evaluated. Both give the same
/// bits (checked by the tests): they add the same numbers in the same order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PairMode {
    /// Each particle gathers over its whole neighbour list, so every pair is evaluated
    /// twice, once from each side. No per-pair storage.
    #[default]
    Gather,
    /// Each unordered pair is evaluated once, in parallel, into a per-pair buffer (both
    /// particles' terms); each particle then adds its terms in its neighbour-list order.
    /// The separation, kernel gradient and pressure term are computed once per pair;
    /// costs `(3 D + 2) x 8` bytes per pair within the list radius and 4 bytes per list
    /// entry.
    PairsOnce,
}

/// How the gathers of a force evaluation run. All three give the same bits (checked by
/// the tests): the same IEEE operations in the same order; only the speed differs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Lanes {
    /// One neighbour at a time.
    Scalar,
    /// Blocks of four neighbours in [`lanes::F4`] lanes, compiled for the baseline CPU.
    Portable,
    /// Blocks of four, compiled for AVX2 where the CPU has it (chosen at run time), else
    /// as [`Lanes::Portable`].
    #[default]
    Native,
}

/// The terms of one fluid-fluid pair (i < j) for both particles: `p` the pressure term
/// of i (j's is `-p`); `d[s]`, `v[s]` the continuity-plus-diffusion and viscous terms of
/// i (s = 0) and j (s = 1).
#[derive(Clone, Copy, Debug)]
struct PairTerms<const D: usize> {
    p: SVector<f64, D>,
    v: [SVector<f64, D>; 2],
    d: [f64; 2],
}

impl<const D: usize> Default for PairTerms<D> {
    fn default() -> Self {
        Self { p: SVector::zeros(), v: [SVector::zeros(); 2], d: [0.0; 2] }
    }
}

/// Fluid particles per parallel piece of the gather. On two threads the loop ends when
/// the last piece does, and the other thread waits for it: in 2D a particle's gather
/// takes under a microsecond, so pieces of 32 keep that wait to some tens of microseconds
/// a loop (128 left up to a tenth of a millisecond, twice per step), while the cost of a
/// piece (a split and perhaps a steal) stays far below its work.
const FLUID_PIECE: usize = 32;

/// Wall particles per parallel piece of the wall-state loop (the 2850 walls of the 2D
/// comparison row made 11 pieces of 256, so the loop's last piece was long).
const WALL_PIECE: usize = 64;

/// The sign of the pressure term of the pair's first (0) and second (1) particle.
const SIDE_SIGN: [f64; 2] = [1.0, -1.0];

/// The physics parts and everything a force evaluation needs besides the particles.
struct Ctx<const D: usize, K, E, Dd, V, W> {
    kernel: K,
    eos: E,
    diffusion: Dd,
    viscosity: V,
    wall_bc: W,
    set: Settings,
    walls_x: Vec<SVector<f64, D>>,
    walls_vol: Vec<f64>,
    wall_state: Vec<WallState<D>>,
    p: Vec<f64>,
    /// Volumes m/rho of the fluid particles, per evaluation.
    vol: Vec<f64>,
    /// Body force per unit mass at each fluid particle, per evaluation.
    body: Vec<SVector<f64, D>>,
    qpart: Vec<f64>,
    ff: NeighbourList,
    /// How the fluid-fluid terms are evaluated.
    mode: PairMode,
    /// How the gathers run.
    lanes: Lanes,
    /// [`PairMode::PairsOnce`]: the entries j > i of each row of `ff`, in its order.
    half: NeighbourList,
    /// For each entry of `ff`: 2 x its pair's index in `half` + the side (0: i < j), or
    /// `u32::MAX` if the reverse entry is missing.
    pair_slot: Vec<u32>,
    /// The terms of each pair of `half`.
    pair_terms: Vec<PairTerms<D>>,
    fw: NeighbourList,
    wf: NeighbourList,
    kin: Kinematics,
    /// With the SPS closure: each fluid particle's `tau / rho^2` and eddy viscosity
    /// `nu_t` of the last evaluation (empty without it).
    tau: Vec<SMatrix<f64, D, D>>,
    nu_t: Vec<f64>,
    /// Moment (full depth) of each evaluation of the current step.
    q_evals: Vec<f64>,
    evaluations: u64,
}

/// Gravity turned into the tank frame, for D >= 2 (rotation about the third axis).
#[inline(always)]
fn g_tank<const D: usize>(g: f64, phi: f64) -> SVector<f64, D> {
    let mut v = SVector::<f64, D>::zeros();
    v[0] = -g * phi.sin();
    v[1] = -g * phi.cos();
    v
}

/// `e_z x r` in the plane of the roll.
#[inline(always)]
fn ez_cross<const D: usize>(r: &SVector<f64, D>) -> SVector<f64, D> {
    let mut v = SVector::<f64, D>::zeros();
    v[0] = -r[1];
    v[1] = r[0];
    v
}

/// The z component of `a x b` in the plane of the roll.
#[inline(always)]
fn cross_z<const D: usize>(a: &SVector<f64, D>, b: &SVector<f64, D>) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The minimum-image separation along the periodic coordinates.
#[inline(always)]
fn image<const D: usize>(mut r: SVector<f64, D>, period: &[f64; 3]) -> SVector<f64, D> {
    for k in 0..D {
        let p = period[k];
        if p > 0.0 {
            r[k] -= p * (r[k] / p).round();
        }
    }
    r
}

/// Where each coordinate's periodic domain starts: the left wall, the bottom, `-depth/2`.
fn period_origin(set: &Settings) -> [f64; 3] {
    [set.tank.lo().x, set.tank.bottom, -0.5 * set.depth]
}

/// Body force per unit mass in the tank frame at position r with velocity v.
#[inline(always)]
fn body<const D: usize>(g: &SVector<f64, D>, k: &[f64; 3], r: &SVector<f64, D>, v: &SVector<f64, D>) -> SVector<f64, D> {
    let (w, dw) = (k[1], k[2]);
    g - ez_cross(r) * dw + r * (w * w) - ez_cross(v) * (2.0 * w)
}

impl<const D: usize, K: Kernel<D>, E: EquationOfState, Dd: DensityDiffusion<D>, V: Viscosity<D>, W: WallBoundary<D>> Ctx<D, K, E, Dd, V, W> {
    /// The half list, each entry's pair slot and the pair buffer for
    /// [`PairMode::PairsOnce`] (emptied for [`PairMode::Gather`]), from `ff`.
    fn build_pairs(&mut self) {
        if self.mode != PairMode::PairsOnce {
            self.half = NeighbourList::default();
            self.pair_slot = Vec::new();
            self.pair_terms = Vec::new();
            return;
        }
        let ff = &self.ff;
        self.half = ff.filter_rows(|i, j| j as usize > i);
        let half = &self.half;
        let mut slot = vec![0u32; ff.len()];
        fill_rows(&ff.offset, &mut slot, |i, out| {
            let mut next = half.offset[i];
            for (o, &j) in out.iter_mut().zip(ff.of(i)) {
                let j = j as usize;
                *o = if j > i {
                    next += 1;
                    2 * (next - 1)
                } else {
                    match half.of(j).iter().position(|&ii| ii as usize == i) {
                        Some(pos) => 2 * (half.offset[j] + pos as u32) + 1,
                        None => u32::MAX,
                    }
                };
            }
        });
        self.pair_slot = slot;
        self.pair_terms.clear();
        self.pair_terms.resize(half.len(), PairTerms::default());
    }

    fn evaluate(&mut self, fl: &Particles<D>, rates: &mut Rates<D>, t: f64) -> Result<(), FluidError> {
        let kin = self.kin.at(t);
        let mut g = g_tank::<D>(self.set.gravity, kin[0]);
        g[0] += self.set.extra_body[0];
        g[1] += self.set.extra_body[1];
        let [f_osc, w_osc] = self.set.body_oscillation;
        if f_osc != 0.0 {
            g[0] += f_osc * (w_osc * t).cos();
        }
        let per = &self.set.period;
        let s2 = self.kernel.support() * self.kernel.support();
        let (x, v, rho) = (fl.x(), fl.v(), fl.rho());
        let m = fl.mass();
        let eos = &self.eos;
        // Per particle once: pressure, volume m/rho and body force (the pair loops read them).
        (self.p.par_iter_mut(), self.vol.par_iter_mut(), self.body.par_iter_mut()).into_par_iter().with_min_len(1024).enumerate().for_each(|(i, (pi, vi, bi))| {
            *pi = eos.pressure(rho[i]);
            *vi = m / rho[i];
            *bi = body(&g, &kin, &x[i], &v[i]);
        });
        let (p, vol, bodies) = (&self.p, &self.vol, &self.body);
        let kernel = &self.kernel;
        let (wall_bc, walls_x, wf) = (&self.wall_bc, &self.walls_x, &self.wf);
        let rho0 = eos.rho0();
        let periodic = per.iter().take(D).any(|&q| q > 0.0);
        let view = pair::View {
            x,
            v,
            rho,
            p,
            vol,
            bodies,
            walls_x,
            walls_vol: &self.walls_vol,
            kernel,
            diff: &self.diffusion,
            visc: &self.viscosity,
            m,
            s2,
            period: *per,
            periodic,
            width: match self.lanes {
                Lanes::Scalar => pair::Width::One,
                Lanes::Native if lanes::has_avx2() => pair::Width::FourAvx2,
                _ => pair::Width::Four,
            },
            tau: None,
        };
        let view = &view;
        self.wall_state.par_iter_mut().with_min_len(WALL_PIECE).enumerate().for_each(|(w, st)| {
            let xw = walls_x[w];
            let s = view.wall_sums(&xw, wf.of(w));
            let bw = body(&g, &kin, &xw, &SVector::zeros());
            *st = wall_bc.state(&s, &bw, &SVector::zeros(), |pp| eos.density(pp), rho0);
        });
        let (ff, fw, ws) = (&self.ff, &self.fw, &self.wall_state);
        if let Some(sps) = &self.set.turbulence {
            // The velocity gradient over the fluid and wall neighbours, then each
            // particle's stress (crate::sps), before the forces that read it.
            (self.tau.par_iter_mut(), self.nu_t.par_iter_mut()).into_par_iter().with_min_len(FLUID_PIECE).enumerate().for_each(|(i, (ti, ni))| {
                let g = view.velocity_gradient(i, ff.of(i), fw.of(i), ws);
                (*ti, *ni) = sps.stress(&g, rho[i]);
            });
        }
        // The gathers add the stress part where the closure is on.
        let view = &pair::View { tau: self.set.turbulence.is_some().then_some(&self.tau[..]), ..*view };
        let (diff, visc) = (&self.diffusion, &self.viscosity);
        let [lam_d, lam_m] = self.set.depth_friction;
        let friction = lam_d != 0.0 || lam_m != 0.0;
        // The terms of neighbour j on particle i, exactly as particle i's gather computes
        // them (`pair`'s formulas on one lane): the pressure part (subtracted), the
        // continuity plus diffusion part and the viscous part (added); `None` beyond the
        // support.
        let one_pair = |i: usize, j: usize| -> Option<([f64; D], f64, [f64; D])> {
            let r = pair::image(lanes::sub(&arr(&x[i]), &arr(&x[j])), per);
            let r2 = lanes::dot(&r, &r);
            if r2 >= s2 {
                return None;
            }
            let f = kernel.grad_factor(r2.sqrt());
            let vij = lanes::sub(&arr(&v[i]), &arr(&v[j]));
            let pr = pair::pressure(m, p[i], p[j], rho[i], rho[j], f, &r);
            let (d, vv) = pair::one_sided(diff, visc, m, f, &r, r2, &vij, rho[i], rho[j], vol[j], &arr(&bodies[i]));
            Some((pr, d, vv))
        };
        // With the SPS closure, the stress part of neighbour j on particle i, exactly as
        // the gather computes it (one lane), for the pairs-once path.
        let stress_of = |i: usize, j: usize| -> Option<[f64; D]> {
            let tau = view.tau?;
            let r = pair::image(lanes::sub(&arr(&x[i]), &arr(&x[j])), per);
            let r2 = lanes::dot(&r, &r);
            if r2 >= s2 {
                return None;
            }
            let f = kernel.grad_factor(r2.sqrt());
            let t: [[f64; D]; D] = std::array::from_fn(|p| std::array::from_fn(|q| tau[i][(p, q)] + tau[j][(p, q)]));
            Some(pair::stress(&t, &r, m * f))
        };
        let pairs_once = self.mode == PairMode::PairsOnce;
        if pairs_once {
            // Each unordered pair once (i < j, from i's side), both particles' terms: the
            // shared separation, kernel gradient and pressure part once, the one-sided
            // viscous and diffusive parts for each side with exactly the arguments of that
            // side's own gather (the separation seen from j is -r to the bit, as are the
            // velocity difference and the minimum image), so the gather below adds the
            // same numbers in the same order as the one-sided evaluation does.
            let half = &self.half;
            fill_rows(&half.offset, &mut self.pair_terms, |i, out| {
                let (xi, vi, ri, pi, voli, bi) = (arr(&x[i]), arr(&v[i]), rho[i], p[i], vol[i], arr(&bodies[i]));
                for (t, &j) in out.iter_mut().zip(half.of(i)) {
                    let j = j as usize;
                    let r = pair::image(lanes::sub(&xi, &arr(&x[j])), per);
                    let r2 = lanes::dot(&r, &r);
                    if r2 >= s2 {
                        // Adding zeros leaves every sum's bits unchanged (no sum is -0).
                        *t = PairTerms::default();
                        continue;
                    }
                    let f = kernel.grad_factor(r2.sqrt());
                    let (rj, volj) = (rho[j], vol[j]);
                    let vij = lanes::sub(&vi, &arr(&v[j]));
                    t.p = vector(&pair::pressure(m, pi, p[j], ri, rj, f, &r));
                    let (d0, v0) = pair::one_sided(diff, visc, m, f, &r, r2, &vij, ri, rj, volj, &bi);
                    let (rn, vji) = (r.map(|c| -c), vij.map(|c| -c));
                    let (d1, v1) = pair::one_sided(diff, visc, m, f, &rn, r2, &vji, rj, ri, voli, &arr(&bodies[j]));
                    (t.d, t.v) = ([d0, d1], [vector(&v0), vector(&v1)]);
                }
            });
        }
        let (terms, slot) = (&self.pair_terms, &self.pair_slot);
        (rates.a.par_iter_mut(), rates.drho.par_iter_mut(), self.qpart.par_iter_mut()).into_par_iter().with_min_len(FLUID_PIECE).enumerate().for_each(
            |(i, (ai, di, qi))| {
                let (xi, vi) = (x[i], v[i]);
                let bi = bodies[i];
                let mut a = SVector::<f64, D>::zeros();
                let mut d = 0.0;
                if pairs_once {
                    let (k0, k1) = (ff.offset[i] as usize, ff.offset[i + 1] as usize);
                    for (k, &j) in (k0..k1).zip(&ff.index[k0..k1]) {
                        let s = slot[k];
                        if s == u32::MAX {
                            // The reverse entry is missing (a periodic pair at the list's
                            // edge, beyond the support): the one-sided terms.
                            if let Some((pr, dd, vv)) = one_pair(i, j as usize) {
                                a -= vector(&pr);
                                d += dd;
                                a += vector(&vv);
                                if let Some(ts) = stress_of(i, j as usize) {
                                    a += vector(&ts);
                                }
                            }
                            continue;
                        }
                        let t = &terms[(s >> 1) as usize];
                        let side = (s & 1) as usize;
                        // From j's side the pressure part is -p: a - (-p) is a + p exactly.
                        a -= t.p * SIDE_SIGN[side];
                        d += t.d[side];
                        a += t.v[side];
                        if let Some(ts) = stress_of(i, j as usize) {
                            a += vector(&ts);
                        }
                    }
                } else {
                    view.fluid(i, ff.of(i), &mut a, &mut d);
                }
                let mut q = 0.0;
                view.walls(i, fw.of(i), ws, &mut a, &mut d, &mut q);
                let mut acc = a + bi;
                if friction {
                    // Depth-averaged front/back walls: (1 + lambda_m) a = a_2D - lambda_d v;
                    // the walls take m (lambda_d v + lambda_m a) at x_i (their moment on the tank).
                    acc = (acc - vi * lam_d) / (1.0 + lam_m);
                    q += cross_z(&xi, &(vi * lam_d + acc * lam_m));
                }
                *ai = acc;
                *di = d;
                *qi = q * m;
            },
        );
        let q2d: f64 = self.qpart.iter().sum();
        // In 2D the sum is per metre of depth; in 3D it is the moment itself.
        let scale = if D == 2 { self.set.depth } else { 1.0 };
        self.q_evals.push(q2d * scale);
        self.evaluations += 1;
        Ok(())
    }
}

/// A weakly-compressible SPH solver for the liquid in a rolling tank, generic over
/// its physics parts (static dispatch in the hot loops).
pub struct Solver<const D: usize, K, E, Dd, V, W, I> {
    ctx: Ctx<D, K, E, Dd, V, W>,
    integrator: I,
    fluid: Particles<D>,
    rates: Rates<D>,
    scratch: Particles<D>,
    x_build: Vec<SVector<f64, D>>,
    grid: Grid<D>,
    wall_cells: CellList,
    t: f64,
    q: f64,
    work: f64,
    impulse: f64,
    counters: Counters,
    last_dt: f64,
}

/// The complete state of a solver, for save/restore and checkpoints.
#[derive(Clone, Debug, PartialEq)]
pub struct SolverState<const D: usize> {
    fluid: Particles<D>,
    rates: Rates<D>,
    x_build: Vec<SVector<f64, D>>,
    kin: Kinematics,
    t: f64,
    q: f64,
    work: f64,
    impulse: f64,
    counters: Counters,
    last_dt: f64,
}

/// The parts of a solver.
pub struct Parts<K, E, Dd, V, W, I> {
    /// Kernel.
    pub kernel: K,
    /// Equation of state.
    pub eos: E,
    /// Density diffusion.
    pub diffusion: Dd,
    /// Viscosity.
    pub viscosity: V,
    /// Wall boundary.
    pub wall: W,
    /// Time integrator.
    pub integrator: I,
}

impl<const D: usize, K, E, Dd, V, W, I> Solver<D, K, E, Dd, V, W, I>
where
    K: Kernel<D>,
    E: EquationOfState,
    Dd: DensityDiffusion<D>,
    V: Viscosity<D>,
    W: WallBoundary<D>,
    I: Integrator<D>,
{
    /// A solver for `fluid` in a tank whose walls are the dummy particles `walls_x`
    /// (volumes `walls_vol`), at time `t0` with roll kinematics `kin`.
    pub fn new(parts: Parts<K, E, Dd, V, W, I>, set: Settings, fluid: Particles<D>, walls_x: Vec<SVector<f64, D>>, walls_vol: Vec<f64>, kin: Kinematics)
        -> Result<Self, FluidError> {
        let reach = parts.kernel.support() + set.skin;
        let mut lo = SVector::<f64, D>::repeat(f64::INFINITY);
        let mut hi = SVector::<f64, D>::repeat(f64::NEG_INFINITY);
        for p in &walls_x {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        // A periodic coordinate's images of a query lie up to the search radius beyond
        // the domain: the grid must hold them whatever the walls span (in 2D too: the
        // channel's walls, along x only, start half a cell short of the seam, so images
        // of particles near its right end fell outside the grid and their neighbours
        // across the seam went unseen while those neighbours saw them).
        let o = period_origin(&set);
        for k in 0..D {
            if set.period[k] > 0.0 {
                lo[k] = lo[k].min(o[k] - reach);
                hi[k] = hi[k].max(o[k] + set.period[k] + reach);
            }
        }
        let grid = Grid::new(lo, hi, reach);
        let (_, perm) = CellList::build(&grid, &walls_x).map_err(|i| FluidError::InvalidConfig {
            field: "walls".into(),
            value: i as f64,
            reason: "a wall particle lies outside the search grid".into(),
        })?;
        let walls_x: Vec<_> = perm.iter().map(|&i| walls_x[i as usize]).collect();
        let walls_vol: Vec<_> = perm.iter().map(|&i| walls_vol[i as usize]).collect();
        let (wall_cells, _) = CellList::build(&grid, &walls_x).expect("checked above");
        let n = fluid.len();
        let nw = walls_x.len();
        let ctx = Ctx {
            kernel: parts.kernel,
            eos: parts.eos,
            diffusion: parts.diffusion,
            viscosity: parts.viscosity,
            wall_bc: parts.wall,
            set,
            walls_x,
            walls_vol,
            wall_state: vec![WallState::default(); nw],
            p: vec![0.0; n],
            vol: vec![0.0; n],
            body: vec![SVector::zeros(); n],
            qpart: vec![0.0; n],
            ff: NeighbourList::default(),
            mode: PairMode::default(),
            lanes: Lanes::default(),
            half: NeighbourList::default(),
            pair_slot: Vec::new(),
            pair_terms: Vec::new(),
            fw: NeighbourList::default(),
            wf: NeighbourList::default(),
            kin,
            tau: if set.turbulence.is_some() { vec![SMatrix::zeros(); n] } else { Vec::new() },
            nu_t: if set.turbulence.is_some() { vec![0.0; n] } else { Vec::new() },
            q_evals: Vec::new(),
            evaluations: 0,
        };
        let mut s = Self {
            ctx,
            integrator: parts.integrator,
            scratch: fluid.clone(),
            rates: Rates::zeros(n),
            x_build: fluid.x().to_vec(),
            fluid,
            grid,
            wall_cells,
            t: kin.t0,
            q: 0.0,
            work: 0.0,
            impulse: 0.0,
            counters: Counters::default(),
            last_dt: 0.0,
        };
        s.rebuild(true)?;
        s.initialize(kin.t0)?;
        Ok(s)
    }

    /// Re-sorts the particles by cell (if `sort`) and rebuilds the neighbour lists from
    /// the positions `x_build` of the last sort.
    fn rebuild(&mut self, sort: bool) -> Result<(), FluidError> {
        let cells = if sort {
            let (unsorted, perm) = CellList::build(&self.grid, self.fluid.x()).map_err(|i| self.escaped(i))?;
            self.fluid.permute(&perm);
            self.rates.permute(&perm);
            self.x_build.clear();
            self.x_build.extend_from_slice(self.fluid.x());
            self.counters.rebuilds += 1;
            // The sorted particles' cell list without binning them again: the same cells
            // (each particle's, moved with it) and so the same cell starts.
            unsorted.permuted(&perm)
        } else {
            CellList::build(&self.grid, &self.x_build).map_err(|i| self.escaped(i))?.0
        };
        let reach = self.ctx.kernel.support() + self.ctx.set.skin;
        let xb = &self.x_build;
        let per = &self.ctx.set.period;
        self.ctx.ff = NeighbourList::build(&self.grid, &cells, xb, xb, reach, true, per);
        self.ctx.fw = NeighbourList::build(&self.grid, &self.wall_cells, &self.ctx.walls_x, xb, reach, false, per);
        self.ctx.wf = NeighbourList::build(&self.grid, &cells, xb, &self.ctx.walls_x, reach, false, per);
        self.ctx.build_pairs();
        Ok(())
    }

    /// Sets the oscillating body force along x from now on, `[F, omega]`: `F cos(omega t)`
    /// [m/s^2] (see [`Settings::body_oscillation`]). A tank swayed along x as
    /// `A (1 - cos(omega t))` is `F = -A omega^2` in its frame. The rates of the current
    /// state are re-evaluated with it.
    pub fn set_body_oscillation(&mut self, f: [f64; 2]) -> Result<(), FluidError> {
        if !(f[0].is_finite() && f[1].is_finite()) {
            return Err(FluidError::BadInput { name: "body_oscillation", value: if f[0].is_finite() { f[1] } else { f[0] } });
        }
        self.ctx.set.body_oscillation = f;
        self.initialize(self.t)
    }

    /// How the fluid-fluid terms are evaluated (the results are the same bits).
    pub fn pair_mode(&self) -> PairMode {
        self.ctx.mode
    }

    /// Chooses how the fluid-fluid terms are evaluated; the results do not change (to
    /// the bit), only the speed and the memory held.
    pub fn set_pair_mode(&mut self, mode: PairMode) -> Result<(), FluidError> {
        if mode != self.ctx.mode {
            self.ctx.mode = mode;
            self.ctx.build_pairs();
            // The rates of the current state stay those of the last evaluation: same bits.
        }
        Ok(())
    }

    /// How the gathers run (the results are the same bits).
    pub fn lanes(&self) -> Lanes {
        self.ctx.lanes
    }

    /// Chooses how the gathers run; the results do not change (to the bit), only the
    /// speed (a periodic axis's minimum image is taken lane by lane).
    pub fn set_lanes(&mut self, lanes: Lanes) {
        self.ctx.lanes = lanes;
    }

    fn escaped(&self, i: usize) -> FluidError {
        let x = self.fluid.x()[i];
        FluidError::ParticleEscaped { time: self.t, index: i, x: x[0], y: x[1] }
    }

    /// Sets the time and evaluates the rates of the current state (outputs valid).
    pub fn initialize(&mut self, t0: f64) -> Result<(), FluidError> {
        self.t = t0;
        self.ctx.q_evals.clear();
        self.ctx.evaluate(&self.fluid, &mut self.rates, t0)?;
        self.q = self.ctx.q_evals[0];
        Ok(())
    }

    /// Sets the roll kinematics from now on (values at the current time and slopes).
    pub fn set_kinematics(&mut self, value: [f64; 3], slope: [f64; 3]) -> Result<(), FluidError> {
        for (k, name) in slosh_coupler::interface::ROLL_INPUTS.iter().map(|v| v.name).enumerate() {
            if !value[k].is_finite() {
                return Err(FluidError::BadInput { name, value: value[k] });
            }
            if !slope[k].is_finite() {
                return Err(FluidError::BadInput { name, value: slope[k] });
            }
        }
        self.ctx.kin = Kinematics { t0: self.t, value, slope };
        Ok(())
    }

    /// The stability limit of the time step now, and which limit binds.
    pub fn time_step_limit(&self) -> (f64, &'static str) {
        let h = self.ctx.kernel.h();
        // Maxima are exact whatever the order: the same on any number of threads.
        // Both in one parallel pass (one fork-join fewer per step).
        let (v2, a2) = self.fluid.v().par_iter().zip(self.rates.a.par_iter()).with_min_len(2048).map(|(v, a)| (v.norm_squared(), a.norm_squared())).reduce(|| (0.0, 0.0), |p, q| (p.0.max(q.0), p.1.max(q.1)));
        let (vmax, amax) = (v2.sqrt(), a2.sqrt());
        let mut best = (self.ctx.set.cfl * h / (self.ctx.eos.c0() + vmax), "acoustic CFL");
        // With the SPS closure the largest eddy viscosity of the last evaluation adds
        // to the laminar one (the maximum is exact in any order).
        let nu_t = self.ctx.nu_t.par_iter().with_min_len(2048).copied().reduce(|| 0.0, f64::max);
        let nu = self.ctx.viscosity.nu_for_time_step() + nu_t;
        if nu > 0.0 {
            let dv = 0.125 * h * h / nu;
            if dv < best.0 {
                best = (dv, "viscous diffusion");
            }
        }
        if amax > 0.0 {
            let df = 0.25 * (h / amax).sqrt();
            if df < best.0 {
                best = (df, "body force");
            }
        }
        best
    }

    /// One time step of size `dt` (after checking the neighbour lists).
    fn step(&mut self, dt: f64) -> Result<(), FluidError> {
        let half_skin2 = (0.5 * self.ctx.set.skin).powi(2);
        let moved = self.fluid.x().par_iter().with_min_len(2048).zip(self.x_build.par_iter()).any(|(a, b)| (a - b).norm_squared() > half_skin2);
        if moved {
            self.rebuild(true)?;
        }
        let t = self.t;
        self.ctx.q_evals.clear();
        let ctx = &mut self.ctx;
        self.integrator.advance(&mut self.fluid, &mut self.rates, &mut self.scratch, t, dt, &mut |p, r, tt| ctx.evaluate(p, r, tt))?;
        let per = self.ctx.set.period;
        if per.iter().take(D).any(|&p| p > 0.0) {
            let o = period_origin(&self.ctx.set);
            for k in 0..D {
                let (p, lo) = (per[k], o[k]);
                if p > 0.0 {
                    self.fluid.x_mut().iter_mut().for_each(|x| x[k] = lo + (x[k] - lo).rem_euclid(p));
                }
            }
        }
        // Work of the moment on the roll, midpoint in time over the step.
        let ne = self.ctx.q_evals.len();
        let q_mid = if ne >= 2 { self.ctx.q_evals[ne - 2] } else { self.ctx.q_evals[0] };
        let w_mid = self.ctx.kin.at(t + 0.5 * dt)[1];
        self.work += q_mid * w_mid * dt;
        self.impulse += q_mid * dt;
        self.q = *self.ctx.q_evals.last().expect("an evaluation was made");
        self.t = t + dt;
        self.counters.steps += 1;
        self.last_dt = dt;
        self.check()
    }

    /// Every fluid particle finite and inside the tank, or at most half the kernel
    /// support inside a wall: the dummy layers are a support thick, so a particle that
    /// an impact has pushed into the wall up to there still has wall particles beyond
    /// it to push it back (a jet that hits the lid corner at 24 particles across does
    /// that); deeper, it is lost.
    fn check(&self) -> Result<(), FluidError> {
        let tank = &self.ctx.set.tank;
        let tol = 0.5 * self.ctx.kernel.support();
        let (depth, reach) = (self.ctx.set.depth, self.ctx.set.reach);
        let (xs, vs, rs) = (self.fluid.x(), self.fluid.v(), self.fluid.rho());
        // The first particle (by index) that fails a check, found in parallel; the serial
        // loop below then reports it (and only it) as before.
        let bad = (xs.par_iter(), vs.par_iter(), rs.par_iter()).into_par_iter().with_min_len(2048).position_first(|(x, v, r)| {
            !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite()) && r.is_finite())
                || !tank.contains(x[0], x[1], tol)
                || (D == 3 && x[D - 1].abs() > 0.5 * depth + tol)
                || x[1] > tank.bottom + reach
        });
        let first = bad.unwrap_or(xs.len());
        for (i, ((x, v), r)) in xs.iter().zip(vs).zip(rs).enumerate().skip(first) {
            if !(x[0].is_finite() && x[1].is_finite()) {
                return Err(FluidError::NonFinite { time: self.t, quantity: "position", index: i });
            }
            if !v.iter().all(|c| c.is_finite()) {
                return Err(FluidError::NonFinite { time: self.t, quantity: "velocity", index: i });
            }
            if !r.is_finite() {
                return Err(FluidError::NonFinite { time: self.t, quantity: "density", index: i });
            }
            if !tank.contains(x[0], x[1], tol) || (D == 3 && x[D - 1].abs() > 0.5 * self.ctx.set.depth + tol) {
                return Err(self.escaped(i));
            }
            if x[1] > tank.bottom + self.ctx.set.reach {
                return Err(FluidError::ReachExceeded { time: self.t, index: i, height: x[1] - tank.bottom, reach: self.ctx.set.reach });
            }
        }
        if !self.q.is_finite() {
            return Err(FluidError::NonFinite { time: self.t, quantity: "wall moment", index: 0 });
        }
        Ok(())
    }

    /// Advances to exactly `t_end` with as many steps as the stability limit needs
    /// (equal steps sized to land on `t_end`, re-planned after every step).
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), FluidError> {
        while t_end - self.t > 1e-12 * t_end.abs().max(1.0) {
            let rem = t_end - self.t;
            let (limit, which) = self.time_step_limit();
            let dt = match self.ctx.set.fixed_dt {
                Some(fdt) => {
                    if fdt > limit {
                        return Err(FluidError::TimeStepTooLarge { time: self.t, dt: fdt, limit, which });
                    }
                    fdt.min(rem)
                }
                None => rem / (rem / limit).ceil(),
            };
            let last = dt >= rem;
            self.step(dt)?;
            if last {
                self.t = t_end;
            }
        }
        Ok(())
    }

    /// Takes `n` steps at the stability limit (for benchmarks).
    pub fn run_steps(&mut self, n: usize) -> Result<(), FluidError> {
        for _ in 0..n {
            let (dt, _) = self.time_step_limit();
            self.step(dt)?;
        }
        Ok(())
    }

    /// Runs the liquid for `duration` with the tank held at `phi`, then sets every
    /// velocity to zero and the clock and work back: a settled start. The function set
    /// with [`set_settle_progress`] hears after each step how far it is.
    pub fn settle(&mut self, phi: f64, duration: f64) -> Result<(), FluidError> {
        let t0 = self.t;
        let kin = self.ctx.kin;
        self.ctx.kin = Kinematics::held(t0, phi, 0.0, 0.0);
        // Velocities relax with the time constant duration/20 while the particles find
        // their equilibrium arrangement (a damped start; nothing of it remains after).
        let tau = duration / 20.0;
        let t_end = t0 + duration;
        while t_end - self.t > 1e-12 {
            let rem = t_end - self.t;
            let (limit, _) = self.time_step_limit();
            let dt = rem / (rem / limit).ceil();
            self.step(dt)?;
            let f = (-dt / tau).exp();
            self.fluid.v_mut().par_iter_mut().for_each(|v| *v *= f);
            if let Some(report) = *SETTLE_PROGRESS.read().unwrap_or_else(|e| e.into_inner()) {
                report(self.t - t0, duration);
            }
        }
        self.fluid.v_mut().iter_mut().for_each(|v| *v = SVector::zeros());
        self.ctx.kin = Kinematics { t0, ..kin };
        self.work = 0.0;
        self.impulse = 0.0;
        self.initialize(t0)
    }

    /// The current time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The liquid's moment on the tank about O [N m], for the full depth, at the
    /// current time (from the last force evaluation).
    pub fn moment(&self) -> f64 {
        self.q
    }
    /// Work of the moment on the roll since the start, `integral Q phi' dt` \[J\].
    pub fn work(&self) -> f64 {
        self.work
    }
    /// Angular impulse of the moment since the start, `integral Q dt` [N m s], with the
    /// same mid-step moment per SPH step as [`Self::work`]: its change over a coupling
    /// step divided by the step is the step's mean moment.
    pub fn impulse(&self) -> f64 {
        self.impulse
    }
    /// The particles.
    pub fn particles(&self) -> &Particles<D> {
        &self.fluid
    }
    /// Pressures of the last evaluation \[Pa\].
    pub fn pressures(&self) -> &[f64] {
        &self.ctx.p
    }
    /// Wall particle positions.
    pub fn wall_positions(&self) -> &[SVector<f64, D>] {
        &self.ctx.walls_x
    }
    /// Wall particle volumes (per metre of depth in 2D) \[m^D\].
    pub fn wall_volumes(&self) -> &[f64] {
        &self.ctx.walls_vol
    }
    /// Bytes held by the solver's arrays (particles, rates, the integrator's copy,
    /// pressures, volumes and body forces, neighbour lists, wall particles and their
    /// states, with [`PairMode::PairsOnce`] the half list, the entries' pair slots
    /// and the per-pair terms, and with the SPS closure the stresses and eddy
    /// viscosities), by capacity.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        let v = size_of::<SVector<f64, D>>();
        let n = self.fluid.len();
        // x, v, rho in the particles and in the integrator's scratch; a, drho; x_build;
        // pressure and the per-particle moment.
        let fluid = 2 * n * (2 * v + 8) + n * (v + 8) + self.x_build.capacity() * v + (self.ctx.p.capacity() + self.ctx.qpart.capacity() + self.ctx.vol.capacity()) * 8 + self.ctx.body.capacity() * v;
        let lists = [&self.ctx.ff, &self.ctx.fw, &self.ctx.wf, &self.ctx.half].iter().map(|l| (l.offset.capacity() + l.index.capacity()) * 4).sum::<usize>();
        let pairs = self.ctx.pair_slot.capacity() * 4 + self.ctx.pair_terms.capacity() * size_of::<PairTerms<D>>();
        let walls = self.ctx.walls_x.capacity() * v + self.ctx.walls_vol.capacity() * 8 + self.ctx.wall_state.capacity() * size_of::<WallState<D>>();
        let cells = (self.wall_cells.start.capacity() + self.wall_cells.cells.capacity()) * 4;
        let sps = self.ctx.tau.capacity() * size_of::<SMatrix<f64, D, D>>() + self.ctx.nu_t.capacity() * 8;
        fluid + lists + pairs + walls + cells + sps
    }
    /// With the SPS closure ([`Settings::turbulence`]), each fluid particle's eddy
    /// viscosity `nu_t` of the last evaluation [m^2/s], in the particles' order; empty
    /// without it.
    pub fn eddy_viscosity(&self) -> &[f64] {
        &self.ctx.nu_t
    }
    /// Wall particle states of the last evaluation.
    pub fn wall_states(&self) -> &[WallState<D>] {
        &self.ctx.wall_state
    }
    /// Work counters.
    pub fn counters(&self) -> Counters {
        Counters { evaluations: self.ctx.evaluations, ..self.counters }
    }
    /// Force evaluations per step of the integrator.
    pub fn evaluations_per_step(&self) -> usize {
        self.integrator.evaluations()
    }
    /// Pairs in the fluid-fluid and fluid-wall lists (with the skin).
    pub fn pairs(&self) -> (usize, usize) {
        (self.ctx.ff.len(), self.ctx.fw.len())
    }
    /// Mean number of neighbours within the kernel support per fluid particle.
    pub fn neighbours_in_support(&self) -> f64 {
        let s2 = self.ctx.kernel.support().powi(2);
        let x = self.fluid.x();
        let mut n = 0usize;
        for i in 0..x.len() {
            let per = &self.ctx.set.period;
            n += self.ctx.ff.of(i).iter().filter(|&&j| image(x[i] - x[j as usize], per).norm_squared() < s2).count();
            n += self.ctx.fw.of(i).iter().filter(|&&w| image(x[i] - self.ctx.walls_x[w as usize], per).norm_squared() < s2).count();
        }
        n as f64 / x.len().max(1) as f64
    }
    /// The last step size \[s\].
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }
    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.ctx.set
    }
    /// The kinematics in force.
    pub fn kinematics(&self) -> Kinematics {
        self.ctx.kin
    }
    /// Largest particle speed relative to the tank [m/s].
    pub fn max_speed(&self) -> f64 {
        self.fluid.v().iter().map(|v| v.norm_squared()).fold(0.0, f64::max).sqrt()
    }
    /// Centre of mass in the tank frame \[m\].
    pub fn centre_of_mass(&self) -> SVector<f64, D> {
        let mut s = SVector::<f64, D>::zeros();
        for x in self.fluid.x() {
            s += x;
        }
        s / self.fluid.len().max(1) as f64
    }
    /// The liquid's energy in the inertial frame, full depth \[J\]: kinetic energy of the
    /// absolute velocity `v + phi' e_z x r` plus potential energy `m g y_world` with
    /// `y_world = x sin phi + y cos phi` measured from O.
    pub fn energy(&self) -> f64 {
        let k = self.ctx.kin.at(self.t);
        let (s, c) = k[0].sin_cos();
        let g = self.ctx.set.gravity;
        let mut e = 0.0;
        for (x, v) in self.fluid.x().iter().zip(self.fluid.v()) {
            let va = v + ez_cross(x) * k[1];
            e += 0.5 * va.norm_squared() + g * (x[0] * s + x[1] * c);
        }
        let scale = if D == 2 { self.ctx.set.depth } else { 1.0 };
        e * self.fluid.mass() * scale
    }

    /// A copy of the complete state.
    pub fn save(&self) -> SolverState<D> {
        SolverState {
            fluid: self.fluid.clone(),
            rates: self.rates.clone(),
            x_build: self.x_build.clone(),
            kin: self.ctx.kin,
            t: self.t,
            q: self.q,
            work: self.work,
            impulse: self.impulse,
            counters: self.counters(),
            last_dt: self.last_dt,
        }
    }

    /// Restores a state made by [`Solver::save`] (of a solver with the same particles).
    pub fn restore(&mut self, s: &SolverState<D>) -> Result<(), FluidError> {
        if s.fluid.len() != self.fluid.len() {
            return Err(FluidError::BadState(format!("{} particles, this solver has {}", s.fluid.len(), self.fluid.len())));
        }
        self.fluid.copy_from(&s.fluid);
        self.rates.clone_from(&s.rates);
        self.x_build.clone_from(&s.x_build);
        self.ctx.kin = s.kin;
        self.t = s.t;
        self.q = s.q;
        self.work = s.work;
        self.impulse = s.impulse;
        self.counters = s.counters;
        self.ctx.evaluations = s.counters.evaluations;
        self.last_dt = s.last_dt;
        // The lists are a function of x_build and the particle order: rebuilt identically.
        self.rebuild(false)
    }
}

const MAGIC: &[u8; 8] = b"SLOSHSPH";

impl<const D: usize> SolverState<D> {
    /// Exact bytes of the state (little-endian IEEE bit patterns).
    pub fn to_bytes(&self) -> Vec<u8> {
        let n = self.fluid.len();
        let mut b = Vec::with_capacity(64 + n * (4 * D + 2) * 8);
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&(D as u64).to_le_bytes());
        b.extend_from_slice(&(n as u64).to_le_bytes());
        let mut put = |x: f64| b.extend_from_slice(&x.to_le_bytes());
        put(self.fluid.mass());
        for x in [self.kin.t0, self.t, self.q, self.work, self.impulse, self.last_dt] {
            put(x);
        }
        for x in self.kin.value.iter().chain(&self.kin.slope) {
            put(*x);
        }
        for c in [self.counters.steps, self.counters.evaluations, self.counters.rebuilds] {
            put(f64::from_bits(c));
        }
        for arr in [self.fluid.x(), self.fluid.v(), &self.rates.a[..], &self.x_build[..]] {
            for v in arr {
                for k in 0..D {
                    put(v[k]);
                }
            }
        }
        for arr in [self.fluid.rho(), &self.rates.drho[..]] {
            for &x in arr {
                put(x);
            }
        }
        b
    }

    /// Reads bytes made by [`SolverState::to_bytes`].
    pub fn from_bytes(b: &[u8]) -> Result<Self, FluidError> {
        let bad = |m: &str| FluidError::BadState(m.to_string());
        if b.len() < 24 || &b[..8] != MAGIC {
            return Err(bad("not a fluid state (bad header)"));
        }
        let u = |k: usize| u64::from_le_bytes(b[k..k + 8].try_into().expect("8 bytes"));
        if u(8) as usize != D {
            return Err(bad("dimension differs"));
        }
        let n = u(16) as usize;
        let need = 24 + 8 * (1 + 6 + 6 + 3 + n * (4 * D + 2));
        if b.len() != need {
            return Err(FluidError::BadState(format!("{} bytes, expected {need} for {n} particles", b.len())));
        }
        let mut pos = 24;
        let mut get = || {
            let x = f64::from_le_bytes(b[pos..pos + 8].try_into().expect("8 bytes"));
            pos += 8;
            x
        };
        let mass = get();
        let (t0, t, q, work, impulse, last_dt) = (get(), get(), get(), get(), get(), get());
        let value = [get(), get(), get()];
        let slope = [get(), get(), get()];
        let counters = Counters { steps: get().to_bits(), evaluations: get().to_bits(), rebuilds: get().to_bits() };
        let mut vecs: Vec<Vec<SVector<f64, D>>> = Vec::new();
        for _ in 0..4 {
            vecs.push((0..n).map(|_| SVector::<f64, D>::from_fn(|_, _| get())).collect());
        }
        let rho: Vec<f64> = (0..n).map(|_| get()).collect();
        let drho: Vec<f64> = (0..n).map(|_| get()).collect();
        let x_build = vecs.pop().expect("4");
        let a = vecs.pop().expect("3");
        let v = vecs.pop().expect("2");
        let x = vecs.pop().expect("1");
        let mut fluid = Particles::new(x, rho, mass);
        fluid.v_mut().copy_from_slice(&v);
        Ok(Self { fluid, rates: Rates { a, drho }, x_build, kin: Kinematics { t0, value, slope }, t, q, work, impulse, counters, last_dt })
    }
}

/// Serialised as the bytes of [`SolverState::to_bytes`] (exact IEEE bit patterns), so
/// the one state encoding of the liquids carries a solver state to the bit.
impl<const D: usize> serde::Serialize for SolverState<D> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_bytes(&self.to_bytes())
    }
}

impl<'de, const D: usize> serde::Deserialize<'de> for SolverState<D> {
    fn deserialize<De: serde::Deserializer<'de>>(deserializer: De) -> Result<Self, De::Error> {
        struct Bytes<const D: usize>;
        impl<const D: usize> serde::de::Visitor<'_> for Bytes<D> {
            type Value = SolverState<D>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("the bytes of an SPH solver state")
            }
            fn visit_bytes<E: serde::de::Error>(self, b: &[u8]) -> Result<Self::Value, E> {
                SolverState::from_bytes(b).map_err(E::custom)
            }
        }
        deserializer.deserialize_bytes(Bytes::<D>)
    }
}

/// What hears how settling goes: called after each settling step with the time settled
/// so far and the settling time [s] (the program prints progress with it).
pub type SettleProgress = fn(f64, f64);

static SETTLE_PROGRESS: std::sync::RwLock<Option<SettleProgress>> = std::sync::RwLock::new(None);

/// Sets (or with `None` clears) the function that hears how settling goes, for every
/// solver of the process.
pub fn set_settle_progress(report: Option<SettleProgress>) {
    *SETTLE_PROGRESS.write().unwrap_or_else(|e| e.into_inner()) = report;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SphConfig, Tank};

    /// The pairs within the support that one particle's list holds and the other's
    /// does not (the fluid-fluid lists must be symmetric).
    fn one_sided_pairs<const D: usize, K: Kernel<D>, E: EquationOfState, Dd: DensityDiffusion<D>, V: Viscosity<D>, W: WallBoundary<D>, I: Integrator<D>>(
        s: &Solver<D, K, E, Dd, V, W, I>,
    ) -> usize {
        let (x, per) = (s.fluid.x(), &s.ctx.set.period);
        let s2 = s.ctx.kernel.support().powi(2);
        let ff = &s.ctx.ff;
        let mut missing = 0;
        for i in 0..x.len() {
            for &j in ff.of(i) {
                let j = j as usize;
                if image(x[i] - x[j], per).norm_squared() < s2 && !ff.of(j).contains(&(i as u32)) {
                    missing += 1;
                }
            }
        }
        missing
    }

    /// A channel periodic along x, full, without gravity, on the start lattice, with the
    /// velocity field `field` and the SPS closure on or off; the rates evaluated.
    fn channel_with(sps: bool, field: impl Fn(&SVector<f64, 2>) -> SVector<f64, 2>) -> (SphConfig, crate::TankSph) {
        let cfg = SphConfig {
            tank: Tank { length: 0.04, height: 0.1, bottom: 0.0 },
            fill: 0.1,
            periodic_x: true,
            gravity: 0.0,
            dx: 0.002,
            nu: 1e-6,
            alpha: 0.0,
            c0: 10.0,
            depth: 1.0,
            turbulence: if sps { crate::Turbulence::sps() } else { crate::Turbulence::none() },
            ..Default::default()
        };
        let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
        let x = s.fluid.x().to_vec();
        for (v, p) in s.fluid.v_mut().iter_mut().zip(&x) {
            *v = field(p);
        }
        s.initialize(0.0).unwrap();
        (cfg, s)
    }

    /// The particles two kernel supports from the walls (and, if `seam`, from the
    /// periodic seam), which see a full lattice of fluid neighbours whose own
    /// neighbours are fluid too.
    fn interior(cfg: &SphConfig, x: &SVector<f64, 2>, seam: bool) -> bool {
        let m = 2.0 * 2.0 * cfg.h();
        let (lo, hi) = (cfg.tank.lo().x, cfg.tank.lo().x + cfg.tank.length);
        x.y > m && x.y < cfg.tank.height - m && (!seam || (x.x > lo + m && x.x < hi - m))
    }

    /// Simple shear `u = gamma y` on the lattice: every interior particle's eddy
    /// viscosity is `(C_s dx)^2 gamma` (the formula, `|S| = gamma`) within 0.5% (the SPH
    /// gradient's lattice error); a rigid rotation has none (below 1e-9 of that scale).
    #[test]
    fn sps_eddy_viscosity_of_a_shear_and_a_rotation() {
        let gamma = 5.0;
        let (cfg, s) = channel_with(true, |p| SVector::<f64, 2>::new(gamma * p.y, 0.0));
        let scale = (0.12 * cfg.dx).powi(2) * gamma;
        let (mut n, mut worst) = (0, 0.0f64);
        for (x, nu_t) in s.fluid.x().iter().zip(s.eddy_viscosity()) {
            if interior(&cfg, x, false) {
                n += 1;
                worst = worst.max((nu_t / scale - 1.0).abs());
            }
        }
        assert!(n > 500, "{n} interior particles");
        eprintln!("SPS shear: {n} particles, worst {:.4}%; rotation next", 100.0 * worst);
        assert!(worst < 5e-3, "shear: worst eddy viscosity error {:.3}%", 100.0 * worst);
        let omega = 3.0;
        let (cfg, s) = channel_with(true, |p| SVector::<f64, 2>::new(-omega * (p.y - 0.05), omega * (p.x - 0.02)));
        let largest = s.fluid.x().iter().zip(s.eddy_viscosity()).filter(|(x, _)| interior(&cfg, x, true)).map(|(_, &nu)| nu).fold(0.0, f64::max);
        eprintln!("SPS rotation: largest nu_t {largest:e} vs scale {:e}", (0.12 * cfg.dx).powi(2) * omega);
        assert!(largest < 1e-9 * (0.12 * cfg.dx).powi(2) * omega, "rotation: eddy viscosity {largest:e}");
        assert!(s.eddy_viscosity().iter().all(|nu| nu.is_finite()));
    }

    /// The 3D closure on the start lattice (a box periodic along z, no gravity):
    /// a shear `u = gamma y` gives every interior particle the formula's eddy viscosity
    /// within 0.5%, and a shear across the depth `u = gamma z` the same.
    #[test]
    fn sps_eddy_viscosity_of_a_shear_3d() {
        let cfg = SphConfig {
            tank: Tank { length: 0.04, height: 0.05, bottom: 0.0 },
            fill: 0.04,
            depth: 0.04,
            periodic_z: true,
            gravity: 0.0,
            dx: 0.002,
            nu: 1e-6,
            alpha: 0.0,
            c0: 10.0,
            turbulence: crate::Turbulence::sps(),
            ..Default::default()
        };
        let gamma = 5.0;
        for axis in [1, 2] {
            let mut s = cfg.build_3d(Kinematics::held(0.0, 0.0, 0.0, 0.0), None).unwrap();
            let x = s.fluid.x().to_vec();
            for (v, p) in s.fluid.v_mut().iter_mut().zip(&x) {
                *v = SVector::<f64, 3>::new(gamma * p[axis], 0.0, 0.0);
            }
            s.initialize(0.0).unwrap();
            let m = 2.0 * 2.0 * cfg.h();
            let lo = cfg.tank.lo().x;
            let inside = |p: &SVector<f64, 3>| p.x > lo + m && p.x < lo + cfg.tank.length - m && p.y > m && p.y < cfg.fill - m;
            let scale = (0.12 * cfg.dx).powi(2) * gamma;
            let (mut n, mut worst) = (0, 0.0f64);
            for (p, nu_t) in s.fluid.x().iter().zip(s.eddy_viscosity()) {
                // Across the depth the field jumps at the periodic seam: away from it too.
                if inside(p) && (axis == 1 || (p.z.abs() < 0.5 * cfg.depth - m)) {
                    n += 1;
                    worst = worst.max((nu_t / scale - 1.0).abs());
                }
            }
            eprintln!("SPS 3D shear along axis {axis}: {n} particles, worst {:.4}%", 100.0 * worst);
            assert!(n > 50, "{n} interior particles");
            assert!(worst < 5e-3, "3D shear (axis {axis}): worst eddy viscosity error {:.3}%", 100.0 * worst);
        }
    }

    /// The SPS stress divergence of a parabolic shear `u = U (1 - (y - y_c)^2 / H^2)`:
    /// with `u' = -2 U (y - y_c) / H^2`, the closure gives `tau_xy / rho = (C_s dx)^2 |u'| u'`
    /// and `tau_yy / rho = tau_xx / rho = -(2/3) C_I dx^2 u'^2`, so
    /// `a_x = -8 (C_s dx)^2 U^2 |y - y_c| / H^4` and
    /// `a_y = -(16/3) C_I dx^2 U^2 (y - y_c) / H^4`. The difference of the rates with the
    /// closure on and off matches both at the interior particles (beyond two supports
    /// from the walls and from the centre line, where |u'| has its kink) within 3% of the
    /// largest value.
    #[test]
    fn sps_stress_divergence_of_a_parabolic_shear() {
        let (u, yc, hh) = (1.0, 0.05, 0.05);
        let field = |p: &SVector<f64, 2>| SVector::<f64, 2>::new(u * (1.0 - (p.y - yc).powi(2) / (hh * hh)), 0.0);
        let (cfg, on) = channel_with(true, field);
        let (_, off) = channel_with(false, field);
        assert_eq!(on.fluid.x(), off.fluid.x());
        let m = 2.0 * 2.0 * cfg.h();
        let (c2, ci) = ((0.12 * cfg.dx).powi(2), 0.0066 * cfg.dx * cfg.dx);
        let ax = |y: f64| -8.0 * c2 * u * u * (y - yc).abs() / hh.powi(4);
        let ay = |y: f64| -16.0 / 3.0 * ci * u * u * (y - yc) / hh.powi(4);
        let (sx, sy) = (ax(m).abs(), ay(m).abs());
        let (mut n, mut wx, mut wy) = (0, 0.0f64, 0.0f64);
        for (i, x) in on.fluid.x().iter().enumerate() {
            if interior(&cfg, x, false) && (x.y - yc).abs() > m {
                n += 1;
                let d = on.rates.a[i] - off.rates.a[i];
                wx = wx.max((d.x - ax(x.y)).abs() / sx);
                wy = wy.max((d.y - ay(x.y)).abs() / sy);
            }
        }
        assert!(n > 300, "{n} particles");
        eprintln!("SPS divergence: {n} particles, worst {:.3}% (x), {:.3}% (y)", 100.0 * wx, 100.0 * wy);
        assert!(wx < 0.03 && wy < 0.03, "stress divergence: worst errors {:.2}% (x), {:.2}% (y) of the largest", 100.0 * wx, 100.0 * wy);
    }

    /// A 2D channel periodic along x: a particle near the right end finds its neighbours
    /// across the seam (their images at `x - L`) as they find it, for several channel
    /// lengths and smoothing lengths, with every particle near the seam on both sides.
    #[test]
    fn periodic_channel_lists_are_symmetric_across_the_seam() {
        for (length, h_over_dx) in [(0.012, 1.3), (0.012, 1.6), (0.0135, 2.0), (0.02, 1.6)] {
            let cfg = SphConfig {
                tank: Tank { length, height: 0.02, bottom: 0.0 },
                fill: 0.02,
                periodic_x: true,
                gravity: 0.0,
                dx: 0.001,
                h_over_dx,
                c0: 1.0,
                ..Default::default()
            };
            let s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
            let x = s.fluid.x();
            let near = |a: f64| x.iter().filter(|p| (p[0] - a).abs() < 2.0 * cfg.h()).count();
            assert!(near(cfg.tank.lo().x) > 0 && near(cfg.tank.lo().x + length) > 0);
            assert_eq!(one_sided_pairs(&s), 0, "L = {length}, h = {h_over_dx} dx");
        }
    }
}

