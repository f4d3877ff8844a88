//! Four-lane arithmetic for the SPH pair loops, and the gathers of a force evaluation in
//! blocks of four neighbours.
//!
//! [`F4`] holds four f64 lanes; each operation is the IEEE operation lane by lane, which
//! the compiler emits as one vector instruction (AVX2: one register; SSE2: two). The
//! physics traits ([`Kernel`], [`Viscosity`], [`DensityDiffusion`]) have lane versions of
//! their pair functions, by default the scalar function per lane; the implementations
//! here override them with the same operations in the same order on four lanes.
//!
//! A block of up to four neighbours is gathered into lanes, its pair terms are computed
//! for all four (a branch becomes a [`M4`] select), and the terms are then added to the
//! particle's sums one neighbour at a time, in list order, skipping those beyond the
//! support (`r2 >= s2`, as the one-pair loop skips them, so a NaN is added there too). IEEE arithmetic gives the same result in a vector lane as in a scalar
//! register and no multiply-add is fused, so the sums are the one-pair loop's, bit for
//! bit. Not for periodic set-ups (the minimum image stays in the one-pair loop).
//!
//! On x86-64 the blocks are also compiled for AVX2, chosen at run time.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::SVector;

use crate::density_diffusion::DensityDiffusion;
use crate::kernel::Kernel;
use crate::viscosity::Viscosity;
use crate::wall::{WallState, WallSums};

/// Four f64 lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

/// A lane mask: all bits set where true.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct M4(pub [u64; 4]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> F4 {
        F4([x; 4])
    }
    /// Lane l is `f(l)`.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> f64) -> F4 {
        F4([f(0), f(1), f(2), f(3)])
    }
    /// The square root of every lane.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        let a = self.0;
        F4([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }
    /// Where `self < o`.
    #[inline(always)]
    pub fn lt(self, o: F4) -> M4 {
        let (a, b) = (self.0, o.0);
        let m = |l: usize| 0u64.wrapping_sub((a[l] < b[l]) as u64);
        M4([m(0), m(1), m(2), m(3)])
    }
    /// Where `self >= o`.
    #[inline(always)]
    pub fn ge(self, o: F4) -> M4 {
        let (a, b) = (self.0, o.0);
        let m = |l: usize| 0u64.wrapping_sub((a[l] >= b[l]) as u64);
        M4([m(0), m(1), m(2), m(3)])
    }
    /// `yes` where `m`, else `no`, bit for bit.
    #[inline(always)]
    pub fn select(m: M4, yes: F4, no: F4) -> F4 {
        let (m, y, n) = (m.0, yes.0, no.0);
        let s = |l: usize| f64::from_bits((y[l].to_bits() & m[l]) | (n[l].to_bits() & !m[l]));
        F4([s(0), s(1), s(2), s(3)])
    }
}

impl M4 {
    /// Whether lane l is set.
    #[inline(always)]
    pub fn get(&self, l: usize) -> bool {
        self.0[l] != 0
    }
}

/// The dot product of two lane vectors, summed in component order as nalgebra's `dot`
/// does for two and three components: `(a0 b0 + a1 b1) + a2 b2`.
#[inline(always)]
pub fn dot<const D: usize>(a: &[F4; D], b: &[F4; D]) -> F4 {
    let mut s = a[0] * b[0];
    for k in 1..D {
        s = s + a[k] * b[k];
    }
    s
}

/// Lane l of a lane vector, as a vector.
#[inline(always)]
pub fn lane<const D: usize>(a: &[F4; D], l: usize) -> SVector<f64, D> {
    SVector::from_fn(|k, _| a[k].0[l])
}

/// The lanes of a vector held in every lane.
#[inline(always)]
pub fn splat_vec<const D: usize>(x: &SVector<f64, D>) -> [F4; D] {
    std::array::from_fn(|k| F4::splat(x[k]))
}

/// Neighbours per block: one AVX2 vector of f64.
const LANES: usize = 4;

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
    /// Whether the AVX2 copies may run.
    pub avx2: bool,
}

impl<const D: usize, K: Kernel<D>, Dd: DensityDiffusion<D>, V: Viscosity<D>> View<'_, D, K, Dd, V> {
    /// Fluid particle i's fluid-fluid sums over `js`: `a -= pressure part; d += continuity
    /// and diffusion; a += viscous part`, per neighbour in list order.
    #[inline]
    pub fn fluid(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the CPU has been found to have AVX2.
            return unsafe { self.fluid_avx2(i, js, a, d) };
        }
        self.fluid_body(i, js, a, d)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fluid_avx2(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        self.fluid_body(i, js, a, d)
    }

    #[inline(always)]
    fn fluid_body(&self, i: usize, js: &[u32], a: &mut SVector<f64, D>, d: &mut f64) {
        let (xi, vi, ri, pi, bi) = (self.x[i], self.v[i], self.rho[i], self.p[i], self.bodies[i]);
        let (m, s2, kernel, diff, visc) = (self.m, self.s2, self.kernel, self.diff, self.visc);
        for block in js.chunks(LANES) {
            let n = block.len();
            let mut xj = [[0.0; LANES]; D];
            let mut vj = [[0.0; LANES]; D];
            let (mut rj, mut pj, mut volj) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                // The lanes past the block's end repeat its last neighbour; never added.
                let j = block[l.min(n - 1)] as usize;
                for k in 0..D {
                    xj[k][l] = self.x[j][k];
                    vj[k][l] = self.v[j][k];
                }
                rj[l] = self.rho[j];
                pj[l] = self.p[j];
                volj[l] = self.vol[j];
            }
            let xj: [F4; D] = std::array::from_fn(|k| F4(xj[k]));
            let vj: [F4; D] = std::array::from_fn(|k| F4(vj[k]));
            let (rj, pj, volj) = (F4(rj), F4(pj), F4(volj));
            let r: [F4; D] = std::array::from_fn(|k| F4::splat(xi[k]) - xj[k]);
            let r2 = dot(&r, &r);
            let beyond = r2.ge(F4::splat(s2));
            let f = kernel.grad_factor_lanes(r2.sqrt());
            let vij: [F4; D] = std::array::from_fn(|k| F4::splat(vi[k]) - vj[k]);
            let sp = F4::splat(m) * (F4::splat(pi) + pj) / (F4::splat(ri) * rj) * f;
            let tp: [F4; D] = std::array::from_fn(|k| r[k] * sp);
            let td = (F4::splat(m) * f * dot(&vij, &r) + diff.term_lanes(ri, rj, volj, &r, f, &bi)).0;
            let tv = visc.accel_lanes(&vij, &r, r2, f, ri, rj, volj);
            for l in 0..n {
                if !beyond.get(l) {
                    for k in 0..D {
                        a[k] -= tp[k].0[l];
                    }
                    *d += td[l];
                    for k in 0..D {
                        a[k] += tv[k].0[l];
                    }
                }
            }
        }
    }

    /// Fluid particle i's fluid-wall sums over the wall particles `ws` with states
    /// `states`: `d += continuity; a += pressure and viscous part a_w; q -= x_w x a_w`.
    #[inline]
    pub fn walls(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the CPU has been found to have AVX2.
            return unsafe { self.walls_avx2(i, ws, states, a, d, q) };
        }
        self.walls_body(i, ws, states, a, d, q)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn walls_avx2(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        self.walls_body(i, ws, states, a, d, q)
    }

    #[inline(always)]
    fn walls_body(&self, i: usize, ws: &[u32], states: &[WallState<D>], a: &mut SVector<f64, D>, d: &mut f64, q: &mut f64) {
        let (xi, vi, ri, pi) = (self.x[i], self.v[i], self.rho[i], self.p[i]);
        let (s2, kernel, visc) = (self.s2, self.kernel, self.visc);
        for block in ws.chunks(LANES) {
            let n = block.len();
            let mut xw = [[0.0; LANES]; D];
            let mut vw = [[0.0; LANES]; D];
            let (mut rw, mut pw, mut volw) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let w = block[l.min(n - 1)] as usize;
                let st = &states[w];
                for k in 0..D {
                    xw[k][l] = self.walls_x[w][k];
                    vw[k][l] = st.v[k];
                }
                rw[l] = st.rho;
                pw[l] = st.p;
                volw[l] = self.walls_vol[w];
            }
            let xw: [F4; D] = std::array::from_fn(|k| F4(xw[k]));
            let vw: [F4; D] = std::array::from_fn(|k| F4(vw[k]));
            let (rw, pw, volw) = (F4(rw), F4(pw), F4(volw));
            let r: [F4; D] = std::array::from_fn(|k| F4::splat(xi[k]) - xw[k]);
            let r2 = dot(&r, &r);
            let beyond = r2.ge(F4::splat(s2));
            let f = kernel.grad_factor_lanes(r2.sqrt());
            // Pressure with m_w = rho_w V_w; the wall itself is at rest in this frame.
            let sp = -volw * (F4::splat(pi) + pw) / F4::splat(ri) * f;
            let td = (rw * volw * f * dot(&splat_vec(&vi), &r)).0;
            let vr: [F4; D] = std::array::from_fn(|k| F4::splat(vi[k]) - vw[k]);
            let visc_w = visc.accel_lanes(&vr, &r, r2, f, ri, rw, volw);
            let ta: [F4; D] = std::array::from_fn(|k| r[k] * sp + visc_w[k]);
            // The wall feels -m a_w at x_w.
            let tq = (xw[0] * ta[1] - xw[1] * ta[0]).0;
            for l in 0..n {
                if !beyond.get(l) {
                    *d += td[l];
                    for k in 0..D {
                        a[k] += ta[k].0[l];
                    }
                    *q -= tq[l];
                }
            }
        }
    }

    /// A wall particle's sums at `xw` over its fluid neighbours `fs`, per neighbour in
    /// list order.
    #[inline]
    pub fn wall_sums(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only when the CPU has been found to have AVX2.
            return unsafe { self.wall_sums_avx2(xw, fs) };
        }
        self.wall_sums_body(xw, fs)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn wall_sums_avx2(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        self.wall_sums_body(xw, fs)
    }

    #[inline(always)]
    fn wall_sums_body(&self, xw: &SVector<f64, D>, fs: &[u32]) -> WallSums<D> {
        let (s2, kernel) = (self.s2, self.kernel);
        let mut s = WallSums::<D>::default();
        for block in fs.chunks(LANES) {
            let n = block.len();
            let mut xf = [[0.0; LANES]; D];
            let mut vf = [[0.0; LANES]; D];
            let (mut rf, mut pf) = ([0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let f = block[l.min(n - 1)] as usize;
                for k in 0..D {
                    xf[k][l] = self.x[f][k];
                    vf[k][l] = self.v[f][k];
                }
                rf[l] = self.rho[f];
                pf[l] = self.p[f];
            }
            let xf: [F4; D] = std::array::from_fn(|k| F4(xf[k]));
            let (rf, pf) = (F4(rf), F4(pf));
            let r: [F4; D] = std::array::from_fn(|k| F4::splat(xw[k]) - xf[k]);
            let r2 = dot(&r, &r);
            let beyond = r2.ge(F4::splat(s2));
            let wk = kernel.w_lanes(r2.sqrt());
            let (tw, tpw) = (wk.0, (pf * wk).0);
            let rwk = rf * wk;
            let tr: [F4; D] = std::array::from_fn(|k| r[k] * rwk);
            let tvw: [F4; D] = std::array::from_fn(|k| F4(vf[k]) * wk);
            for l in 0..n {
                if !beyond.get(l) {
                    s.w += tw[l];
                    s.pw += tpw[l];
                    for k in 0..D {
                        s.rho_r[k] += tr[k].0[l];
                        s.vw[k] += tvw[k].0[l];
                    }
                }
            }
        }
        s
    }
}

/// Whether the CPU has AVX2 (checked once; the result is cached by the standard library).
#[inline]
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
