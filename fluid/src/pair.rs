//! The pair physics of a force evaluation, written once: the fluid-fluid, fluid-wall and
//! wall-sum terms, and the gathers that add them up, generic over the lane type
//! ([`Real`]: `f64` one neighbour at a time, [`F4`] four at once).
//!
//! A gather takes a particle's neighbour list in blocks of `T::WIDTH`, loads the block's
//! neighbours into lanes (the lanes past the block's end repeat its last neighbour and
//! are never added), computes the pair terms for the whole block (a branch is a mask and
//! a select), and adds them to the particle's sums one neighbour at a time, in list
//! order, skipping those beyond the support (`r2 >= s2`; so a NaN beyond the support is
//! never added either). IEEE arithmetic gives the same result in a vector lane as in a
//! scalar register and no multiply-add is fused, so each sum is the same bits on either
//! lane type (checked by the tests: one lane, portable four, AVX2 four; gather and
//! pairs-once). On x86-64 the four-lane gathers are also compiled for AVX2, chosen at run
//! time. On a periodic axis the separation is the minimum image, lane by lane.

use nalgebra::{SMatrix, SVector};

use crate::density_diffusion::DensityDiffusion;
use crate::kernel::Kernel;
use crate::lanes::{dot, scale, splat_vec, sub, Real, F4};
use crate::viscosity::Viscosity;
use crate::wall::{WallState, WallSums};

/// The minimum-image separation along the periodic coordinates (`period[k] > 0`).
#[inline(always)]
pub(crate) fn image<T: Real, const D: usize>(mut r: [T; D], period: &[f64; 3]) -> [T; D] {
    for k in 0..D {
        let p = period[k];
        if p > 0.0 {
            r[k] = r[k] - T::splat(p) * (r[k] / T::splat(p)).round();
        }
    }
    r
}

/// The pressure part of a fluid-fluid pair on particle i (subtracted from its
/// acceleration; j's is its negative): `m (p_i + p_j) / (rho_i rho_j) F r_ij`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pressure<T: Real, const D: usize>(m: T, p_i: T, p_j: T, rho_i: T, rho_j: T, f: T, r: &[T; D]) -> [T; D] {
    scale(r, m * (p_i + p_j) / (rho_i * rho_j) * f)
}

/// The one-sided parts of a fluid-fluid pair on particle i: the continuity plus density
/// diffusion term of `d rho_i/dt` and the viscous acceleration (both added).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn one_sided<T: Real, const D: usize, Dd: DensityDiffusion<D>, V: Viscosity<D>>(
    diff: &Dd, visc: &V, m: T, f: T, r: &[T; D], r2: T, v_ij: &[T; D], rho_i: T, rho_j: T, vol_j: T, body_i: &[T; D],
) -> (T, [T; D]) {
    let d = m * f * dot(v_ij, r) + diff.term(rho_i, rho_j, vol_j, r, f, body_i);
    (d, visc.accel(v_ij, r, r2, f, rho_i, rho_j, vol_j))
}

/// A fluid particle's terms from a wall particle w (whose state is `p_w`, `rho_w`,
/// `v_w`, volume `vol_w`): the continuity term (added) and the acceleration `a_w` (added;
/// the wall feels `-m a_w` at x_w). Pressure with `m_w = rho_w V_w`; the wall itself is
/// at rest in the tank frame.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn from_wall<T: Real, const D: usize, V: Viscosity<D>>(
    visc: &V, f: T, r: &[T; D], r2: T, v_i: &[T; D], rho_i: T, p_i: T, p_w: T, rho_w: T, v_w: &[T; D], vol_w: T,
) -> (T, [T; D]) {
    let sp = -vol_w * (p_i + p_w) / rho_i * f;
    let d = rho_w * vol_w * f * dot(v_i, r);
    let visc_w = visc.accel(&sub(v_i, v_w), r, r2, f, rho_i, rho_w, vol_w);
    (d, std::array::from_fn(|k| r[k] * sp + visc_w[k]))
}

/// A pair's term of the SPH velocity gradient of particle i (added):
/// `[a][b] = (v_j - v_i)[a] (r f)[b] V_j`, `r = x_i - x_j`, `f` the kernel gradient factor.
#[inline(always)]
pub(crate) fn gradient<T: Real, const D: usize>(dv: &[T; D], r: &[T; D], f: T, vol_j: T) -> [[T; D]; D] {
    std::array::from_fn(|a| std::array::from_fn(|b| dv[a] * (r[b] * f) * vol_j))
}

/// The sub-particle stress part of a pair on particle i (added, [`crate::sps`]):
/// `(t r) c`, with `t = tau_i/rho_i^2 + tau_j/rho_j^2` and `c = m f` from a fluid
/// neighbour, `t = tau_i/rho_i^2` and `c = rho_w V_w f` from a wall.
#[inline(always)]
pub(crate) fn stress<T: Real, const D: usize>(t: &[[T; D]; D], r: &[T; D], c: T) -> [T; D] {
    std::array::from_fn(|k| dot(&t[k], r) * c)
}

/// A particle's `tau/rho^2` in every lane.
#[inline(always)]
fn splat_mat<T: Real, const D: usize>(t: &SMatrix<f64, D, D>) -> [[T; D]; D] {
    std::array::from_fn(|a| std::array::from_fn(|b| T::splat(t[(a, b)])))
}

/// The neighbours of a block, lane by lane (the lanes past its end repeat the last one).
#[inline(always)]
fn lanes_of(block: &[u32]) -> [usize; 4] {
    let n = block.len();
    std::array::from_fn(|l| block[l.min(n - 1)] as usize)
}

/// What a particle's gather reads: the evaluation's per-particle arrays and the parts.
pub(crate) struct View<'a, const D: usize, K, Dd, V> {
    pub x: &'a [SVector<f64, D>],
    pub v: &'a [SVector<f64, D>],
    pub rho: &'a [f64],
    pub p: &'a [f64],
    pub vol: &'a [f64],
    pub bodies: &'a [SVector<f64, D>],
    pub walls_x: &'a [SVector<f64, D>],
    pub walls_vol: &'a [f64],
    pub kernel: &'a K,
    pub diff: &'a Dd,
    pub visc: &'a V,
    pub m: f64,
    pub s2: f64,
    /// Period of each coordinate (0 = not periodic).
    pub period: [f64; 3],
    /// Whether any coordinate is periodic.
    pub periodic: bool,
    /// How the gathers run: 1 lane, or 4 (portable, or AVX2 where the CPU has it).
    pub width: Width,
    /// With the SPS closure, each fluid particle's `tau/rho^2` of this evaluation: the
    /// fluid and wall gathers add the stress part ([`stress`]) after their other terms.
    pub tau: Option<&'a [SMatrix<f64, D, D>]>,
}

/// How a gather runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Width {
    /// One neighbour at a time.
    One,
    /// Four at a time, baseline CPU.
    Four,
    /// Four at a time, compiled for AVX2 (only when the CPU has it).
    FourAvx2,
}

/// Expands to the dispatch of a gather `$body::<T, P>` by [`Width`] and periodicity (a
/// set-up without a periodic axis compiles no minimum image), with its AVX2 copy.
macro_rules! dispatch {
    ($self:ident, $body:ident, $avx2:ident, ($($arg:ident),*)) => {{
        match ($self.width, $self.periodic) {
            (Width::One, false) => $self.$body::<f64, false>($($arg),*),
            (Width::One, true) => $self.$body::<f64, true>($($arg),*),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `FourAvx2` is chosen only when the CPU has been found to have AVX2.
            (Width::FourAvx2, false) => unsafe { $self.$avx2::<false>($($arg),*) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            (Width::FourAvx2, true) => unsafe { $self.$avx2::<true>($($arg),*) },
            (_, false) => $self.$body::<F4, false>($($arg),*),
            (_, true) => $self.$body::<F4, true>($($arg),*),
        }
    }};
}

impl<const D: usize, K: Kernel<D>, Dd: DensityDiffusion<D>, V: Viscosity<D>> View<'_, D, K, Dd, V> {
    /// The separation `x_i - x_j` of a block's lanes (the minimum image if periodic).
    #[inline(always)]
    fn separation<T: Real, const P: bool>(&self, xi: &SVector<f64, D>, xj: &[T; D]) -> [T; D] {
        let r = sub(&splat_vec(xi), xj);
        if P {
            image(r, &self.period)
        } else {
            r
        }
    }

    /// A block's lanes of a per-particle vector.
    #[inline(always)]
    fn load_vec<T: Real>(a: &[SVector<f64, D>], idx: &[usize; 4]) -> [T; D] {
        let rows: [&SVector<f64, D>; 4] = std::array::from_fn(|l| &a[idx[l]]);
        std::array::from_fn(|k| T::from_lanes(|l| rows[l][k]))
    }

    /// A block's lanes of a per-particle number.
    #[inline(always)]
    fn load<T: Real>(a: &[f64], idx: &[usize; 4]) -> T {
        T::from_lanes(|l| a[idx[l]])
    }

    /// Fluid particle i's fluid-fluid sums over `js`: `a -= pressure part; d += continuity
    /// and diffusion; a += viscous part`, per neighbour in list order.
    #[inline]
    pub fn fluid(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        dispatch!(self, fluid_body, fluid_avx2, (i, js, a, d))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fluid_avx2<const P: bool>(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        self.fluid_body::<F4, P>(i, js, a, d)
    }

    #[inline(always)]
    fn fluid_body<T: Real, const P: bool>(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        let (xi, vi_, bi_, ri_, pi_) = (self.x[i], self.v[i], self.bodies[i], self.rho[i], self.p[i]);
        for block in js.chunks(T::WIDTH) {
            // Particle i's values held in every lane, broadcast in the loop: hoisted, they
            // would hold registers the block's terms need (and spill them).
            let (ri, pi, m, s2) = (T::splat(ri_), T::splat(pi_), T::splat(self.m), T::splat(self.s2));
            let (vi, bi): ([T; D], [T; D]) = (splat_vec(&vi_), splat_vec(&bi_));
            // The block's neighbours into lanes, all arrays in one pass over the lanes.
            let n = block.len();
            let mut xl = [[0.0; 4]; D];
            let mut vl = [[0.0; 4]; D];
            let (mut rl, mut pl, mut voll) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            for l in 0..T::WIDTH {
                let j = block[l.min(n - 1)] as usize;
                for k in 0..D {
                    xl[k][l] = self.x[j][k];
                    vl[k][l] = self.v[j][k];
                }
                rl[l] = self.rho[j];
                pl[l] = self.p[j];
                voll[l] = self.vol[j];
            }
            let xj: [T; D] = std::array::from_fn(|k| T::from_lanes(|l| xl[k][l]));
            let vj: [T; D] = std::array::from_fn(|k| T::from_lanes(|l| vl[k][l]));
            let (rj, pj, volj) = (T::from_lanes(|l| rl[l]), T::from_lanes(|l| pl[l]), T::from_lanes(|l| voll[l]));
            let r = self.separation::<T, P>(&xi, &xj);
            let r2 = dot(&r, &r);
            let beyond = r2.ge(s2);
            if T::WIDTH == 1 && T::holds(beyond, 0) {
                continue;
            }
            let f = self.kernel.grad_factor_of(r2.sqrt());
            let vij = sub(&vi, &vj);
            let tp = pressure(m, pi, pj, ri, rj, f, &r);
            let (td, tv) = one_sided(self.diff, self.visc, m, f, &r, r2, &vij, ri, rj, volj, &bi);
            let (tp, td, tv): ([[f64; 4]; D], [f64; 4], [[f64; 4]; D]) = (tp.map(T::to_lanes), td.to_lanes(), tv.map(T::to_lanes));
            let ts: Option<[[f64; 4]; D]> = self.tau.map(|tau| {
                let ti = &tau[i];
                let t: [[T; D]; D] = std::array::from_fn(|p| std::array::from_fn(|q| T::splat(ti[(p, q)]) + T::from_lanes(|l| tau[block[l.min(n - 1)] as usize][(p, q)])));
                stress(&t, &r, m * f).map(T::to_lanes)
            });
            for l in 0..block.len() {
                if !T::holds(beyond, l) {
                    for k in 0..D {
                        a[k] -= tp[k][l];
                    }
                    *d += td[l];
                    for k in 0..D {
                        a[k] += tv[k][l];
                    }
                    if let Some(ts) = &ts {
                        for k in 0..D {
                            a[k] += ts[k][l];
                        }
                    }
                }
            }
        }
    }

    /// Fluid particle i's fluid-wall sums over the wall particles `ws` with states
    /// `states`: `d += continuity; a += pressure and viscous part a_w; q -= x_w x a_w`.
    #[inline]
    pub fn walls(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        dispatch!(self, walls_body, walls_avx2, (i, ws, states, a, d, q))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn walls_avx2<const P: bool>(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        self.walls_body::<F4, P>(i, ws, states, a, d, q)
    }

    #[inline(always)]
    fn walls_body<T: Real, const P: bool>(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        let (xi, vi_, ri_, pi_) = (self.x[i], self.v[i], self.rho[i], self.p[i]);
        for block in ws.chunks(T::WIDTH) {
            // Broadcast in the loop, as in the fluid gather.
            let (ri, pi, s2) = (T::splat(ri_), T::splat(pi_), T::splat(self.s2));
            let vi: [T; D] = splat_vec(&vi_);
            let n = block.len();
            let mut xl = [[0.0; 4]; D];
            let mut vl = [[0.0; 4]; D];
            let (mut rl, mut pl, mut voll) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            for l in 0..T::WIDTH {
                let w = block[l.min(n - 1)] as usize;
                let st = &states[w];
                for k in 0..D {
                    xl[k][l] = self.walls_x[w][k];
                    vl[k][l] = st.v[k];
                }
                rl[l] = st.rho;
                pl[l] = st.p;
                voll[l] = self.walls_vol[w];
            }
            let xw: [T; D] = std::array::from_fn(|k| T::from_lanes(|l| xl[k][l]));
            let vw: [T; D] = std::array::from_fn(|k| T::from_lanes(|l| vl[k][l]));
            let (rw, pw, volw) = (T::from_lanes(|l| rl[l]), T::from_lanes(|l| pl[l]), T::from_lanes(|l| voll[l]));
            let r = self.separation::<T, P>(&xi, &xw);
            let r2 = dot(&r, &r);
            let beyond = r2.ge(s2);
            if T::WIDTH == 1 && T::holds(beyond, 0) {
                continue;
            }
            let f = self.kernel.grad_factor_of(r2.sqrt());
            let (td, ta) = from_wall(self.visc, f, &r, r2, &vi, ri, pi, pw, rw, &vw, volw);
            // The wall feels -m a_w at x_w.
            let tq = xw[0] * ta[1] - xw[1] * ta[0];
            let (td, ta, tq): ([f64; 4], [[f64; 4]; D], [f64; 4]) = (td.to_lanes(), ta.map(T::to_lanes), tq.to_lanes());
            // The sub-particle stress from the wall (the wall feels its opposite at x_w).
            let ts: Option<([[f64; 4]; D], [f64; 4])> = self.tau.map(|tau| {
                let s = stress(&splat_mat::<T, D>(&tau[i]), &r, rw * volw * f);
                let sq = xw[0] * s[1] - xw[1] * s[0];
                (s.map(T::to_lanes), sq.to_lanes())
            });
            for l in 0..block.len() {
                if !T::holds(beyond, l) {
                    *d += td[l];
                    for k in 0..D {
                        a[k] += ta[k][l];
                    }
                    *q -= tq[l];
                    if let Some((ts, sq)) = &ts {
                        for k in 0..D {
                            a[k] += ts[k][l];
                        }
                        *q -= sq[l];
                    }
                }
            }
        }
    }

    /// Fluid particle i's SPH velocity gradient ([`gradient`]) over its fluid neighbours
    /// `js` and its wall neighbours `ws` (with the velocity of their `states`), per
    /// neighbour in list order, fluid first.
    #[inline]
    pub fn velocity_gradient(&self, i: usize, js: &[u32], ws: &[u32], states: &[WallState<D>]) -> SMatrix<f64, D, D> {
        dispatch!(self, gradient_body, gradient_avx2, (i, js, ws, states))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn gradient_avx2<const P: bool>(&self, i: usize, js: &[u32], ws: &[u32], states: &[WallState<D>]) -> SMatrix<f64, D, D> {
        self.gradient_body::<F4, P>(i, js, ws, states)
    }

    #[inline(always)]
    fn gradient_body<T: Real, const P: bool>(&self, i: usize, js: &[u32], ws: &[u32], states: &[WallState<D>]) -> SMatrix<f64, D, D> {
        let (xi, vi_) = (self.x[i], self.v[i]);
        let mut g = SMatrix::<f64, D, D>::zeros();
        // The block's terms added lane by lane, in list order.
        let mut add = |t: [[T; D]; D], beyond: T::Mask, n: usize| {
            let t: [[[f64; 4]; D]; D] = t.map(|row| row.map(T::to_lanes));
            for l in 0..n {
                if !T::holds(beyond, l) {
                    for a in 0..D {
                        for b in 0..D {
                            g[(a, b)] += t[a][b][l];
                        }
                    }
                }
            }
        };
        for block in js.chunks(T::WIDTH) {
            let s2 = T::splat(self.s2);
            let vi: [T; D] = splat_vec(&vi_);
            let idx = lanes_of(block);
            let r = self.separation::<T, P>(&xi, &Self::load_vec::<T>(self.x, &idx));
            let r2 = dot(&r, &r);
            let beyond = r2.ge(s2);
            if T::WIDTH == 1 && T::holds(beyond, 0) {
                continue;
            }
            let f = self.kernel.grad_factor_of(r2.sqrt());
            let dv = sub(&Self::load_vec::<T>(self.v, &idx), &vi);
            add(gradient(&dv, &r, f, Self::load::<T>(self.vol, &idx)), beyond, block.len());
        }
        for block in ws.chunks(T::WIDTH) {
            let s2 = T::splat(self.s2);
            let vi: [T; D] = splat_vec(&vi_);
            let idx = lanes_of(block);
            let r = self.separation::<T, P>(&xi, &Self::load_vec::<T>(self.walls_x, &idx));
            let r2 = dot(&r, &r);
            let beyond = r2.ge(s2);
            if T::WIDTH == 1 && T::holds(beyond, 0) {
                continue;
            }
            let f = self.kernel.grad_factor_of(r2.sqrt());
            let vw: [T; D] = std::array::from_fn(|k| T::from_lanes(|l| states[idx[l]].v[k]));
            add(gradient(&sub(&vw, &vi), &r, f, Self::load::<T>(self.walls_vol, &idx)), beyond, block.len());
        }
        g
    }

    /// A wall particle's sums at `xw` over its fluid neighbours `fs` (`r = x_w - x_f`),
    /// per neighbour in list order.
    #[inline]
    pub fn wall_sums(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        dispatch!(self, wall_sums_body, wall_sums_avx2, (xw, fs))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn wall_sums_avx2<const P: bool>(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        self.wall_sums_body::<F4, P>(xw, fs)
    }

    #[inline(always)]
    fn wall_sums_body<T: Real, const P: bool>(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        let s2 = T::splat(self.s2);
        let mut s = WallSums::<D>::default();
        for block in fs.chunks(T::WIDTH) {
            let idx = lanes_of(block);
            let r = self.separation::<T, P>(xw, &Self::load_vec::<T>(self.x, &idx));
            let r2 = dot(&r, &r);
            let beyond = r2.ge(s2);
            if T::WIDTH == 1 && T::holds(beyond, 0) {
                continue;
            }
            let wk = self.kernel.w_of(r2.sqrt());
            let (rf, pf) = (Self::load::<T>(self.rho, &idx), Self::load::<T>(self.p, &idx));
            let tpw = pf * wk;
            let tr = scale(&r, rf * wk);
            let vf = Self::load_vec::<T>(self.v, &idx);
            let tvw = scale(&vf, wk);
            let (tw, tpw, tr, tvw): ([f64; 4], [f64; 4], [[f64; 4]; D], [[f64; 4]; D]) = (wk.to_lanes(), tpw.to_lanes(), tr.map(T::to_lanes), tvw.map(T::to_lanes));
            for l in 0..block.len() {
                if !T::holds(beyond, l) {
                    s.w += tw[l];
                    s.pw += tpw[l];
                    for k in 0..D {
                        s.rho_r[k] += tr[k][l];
                        s.vw[k] += tvw[k][l];
                    }
                }
            }
        }
        s
    }
}
