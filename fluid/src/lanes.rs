//! The lane types of the SPH pair loops: one formula, written once over [`Real`], runs on
//! one neighbour at a time (`f64`) or on four at once ([`F4`]).
//!
//! [`Real`] is what a pair formula needs of a number: the four IEEE operations, a square
//! root, rounding, comparisons that give a mask and a select. `f64` is one lane; [`F4`]
//! holds four f64 lanes, each operation the IEEE operation lane by lane, which the
//! compiler emits as one vector instruction (AVX2: one register; SSE2: two). IEEE
//! arithmetic gives the same result in a vector lane as in a scalar register and no
//! multiply-add is fused, so a formula gives the same bits on either type; the physics
//! traits ([`crate::Kernel`], [`crate::Viscosity`], [`crate::DensityDiffusion`]) write
//! their pair functions once, generic over it, and the gathers of [`crate::pair`] run
//! them on either.
//!
//! A vector of lanes is `[T; D]`, one lane type per component.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::SVector;

/// A number the pair formulas run on: one lane (`f64`) or several ([`F4`]).
///
/// Every operation is the IEEE operation lane by lane, so a formula written over `Real`
/// gives, in each lane, the bits it gives on `f64`.
pub trait Real: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> + Send + Sync {
    /// A lane mask: which lanes a comparison holds in.
    type Mask: Copy;
    /// Lanes.
    const WIDTH: usize;
    /// The same value in every lane.
    fn splat(x: f64) -> Self;
    /// Lane l is `f(l)`.
    fn from_lanes(f: impl Fn(usize) -> f64) -> Self;
    /// Lane l.
    fn lane(self, l: usize) -> f64;
    /// The lanes as an array (lanes past `WIDTH` zero): taken once before a loop over
    /// the lanes, so that the loop reads memory rather than extracting from a register
    /// on every pass.
    fn to_lanes(self) -> [f64; 4];
    /// The square root of every lane.
    fn sqrt(self) -> Self;
    /// Every lane rounded half away from zero ([`f64::round`]).
    fn round(self) -> Self;
    /// Where `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// Where `self >= o`.
    fn ge(self, o: Self) -> Self::Mask;
    /// `yes` where `m`, else `no`, bit for bit.
    fn select(m: Self::Mask, yes: Self, no: Self) -> Self;
    /// Whether lane l of `m` is set.
    fn holds(m: Self::Mask, l: usize) -> bool;
}

impl Real for f64 {
    type Mask = bool;
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn from_lanes(f: impl Fn(usize) -> f64) -> f64 {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _l: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; 4] {
        [self, 0.0, 0.0, 0.0]
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn round(self) -> f64 {
        f64::round(self)
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn ge(self, o: f64) -> bool {
        self >= o
    }
    #[inline(always)]
    fn select(m: bool, yes: f64, no: f64) -> f64 {
        if m {
            yes
        } else {
            no
        }
    }
    #[inline(always)]
    fn holds(m: bool, _l: usize) -> bool {
        m
    }
}

/// Four f64 lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub struct F4(pub [f64; 4]);

/// A lane mask of [`F4`]: all bits set where true.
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

impl Real for F4 {
    type Mask = M4;
    const WIDTH: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> F4 {
        F4([x; 4])
    }
    #[inline(always)]
    fn from_lanes(f: impl Fn(usize) -> f64) -> F4 {
        F4([f(0), f(1), f(2), f(3)])
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> F4 {
        let a = self.0;
        F4([a[0].sqrt(), a[1].sqrt(), a[2].sqrt(), a[3].sqrt()])
    }
    #[inline(always)]
    fn round(self) -> F4 {
        let a = self.0;
        F4([a[0].round(), a[1].round(), a[2].round(), a[3].round()])
    }
    #[inline(always)]
    fn lt(self, o: F4) -> M4 {
        let (a, b) = (self.0, o.0);
        let m = |l: usize| 0u64.wrapping_sub((a[l] < b[l]) as u64);
        M4([m(0), m(1), m(2), m(3)])
    }
    #[inline(always)]
    fn ge(self, o: F4) -> M4 {
        let (a, b) = (self.0, o.0);
        let m = |l: usize| 0u64.wrapping_sub((a[l] >= b[l]) as u64);
        M4([m(0), m(1), m(2), m(3)])
    }
    #[inline(always)]
    fn select(m: M4, yes: F4, no: F4) -> F4 {
        let (m, y, n) = (m.0, yes.0, no.0);
        let s = |l: usize| f64::from_bits((y[l].to_bits() & m[l]) | (n[l].to_bits() & !m[l]));
        F4([s(0), s(1), s(2), s(3)])
    }
    #[inline(always)]
    fn holds(m: M4, l: usize) -> bool {
        m.0[l] != 0
    }
}

/// The dot product of two lane vectors, summed in component order as nalgebra's `dot`
/// does for two and three components: `(a0 b0 + a1 b1) + a2 b2`.
#[inline(always)]
pub fn dot<T: Real, const D: usize>(a: &[T; D], b: &[T; D]) -> T {
    let mut s = a[0] * b[0];
    for k in 1..D {
        s = s + a[k] * b[k];
    }
    s
}

/// `a - b`, component by component.
#[inline(always)]
pub fn sub<T: Real, const D: usize>(a: &[T; D], b: &[T; D]) -> [T; D] {
    std::array::from_fn(|k| a[k] - b[k])
}

/// `a s`, component by component.
#[inline(always)]
pub fn scale<T: Real, const D: usize>(a: &[T; D], s: T) -> [T; D] {
    std::array::from_fn(|k| a[k] * s)
}

/// A vector held in every lane.
#[inline(always)]
pub fn splat_vec<T: Real, const D: usize>(x: &SVector<f64, D>) -> [T; D] {
    std::array::from_fn(|k| T::splat(x[k]))
}

/// A one-lane vector as an array.
#[inline(always)]
pub fn arr<const D: usize>(x: &SVector<f64, D>) -> [f64; D] {
    std::array::from_fn(|k| x[k])
}

/// A one-lane array as a vector.
#[inline(always)]
pub fn vector<const D: usize>(x: &[f64; D]) -> SVector<f64, D> {
    SVector::from_fn(|k, _| x[k])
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
