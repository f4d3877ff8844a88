//! The Wendland C2 kernel (Wendland 1995; normalisation as in Dehnen & Aly 2012).
//!
//! Chosen over the cubic spline because it has no pairing instability and a positive
//! Fourier transform, which keeps a low fill at rest free of particle clumping.

use crate::kernel::Kernel;
use crate::lanes::Real;

/// Wendland C2: `W = alpha_D (1 - q/2)^4 (2 q + 1)` for `q = r/h < 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WendlandC2<const D: usize> {
    h: f64,
    alpha: f64,
    inv_h: f64,
}

impl<const D: usize> WendlandC2<D> {
    /// The kernel for smoothing length `h` (support 2h). Only D = 2 and 3.
    pub fn new(h: f64) -> Self {
        let alpha = match D {
            2 => 7.0 / (4.0 * std::f64::consts::PI * h * h),
            3 => 21.0 / (16.0 * std::f64::consts::PI * h * h * h),
            _ => panic!("WendlandC2 is defined for D = 2 and 3"),
        };
        Self { h, alpha, inv_h: 1.0 / h }
    }
}

impl<const D: usize> Kernel<D> for WendlandC2<D> {
    #[inline(always)]
    fn h(&self) -> f64 {
        self.h
    }
    #[inline(always)]
    fn support(&self) -> f64 {
        2.0 * self.h
    }
    #[inline(always)]
    fn w_of<T: Real>(&self, r: T) -> T {
        let q = r * T::splat(self.inv_h);
        let a = T::splat(1.0) - T::splat(0.5) * q;
        let a2 = a * a;
        let w = T::splat(self.alpha) * a2 * a2 * (T::splat(2.0) * q + T::splat(1.0));
        T::select(q.ge(T::splat(2.0)), T::splat(0.0), w)
    }
    #[inline(always)]
    fn grad_factor_of<T: Real>(&self, r: T) -> T {
        let q = r * T::splat(self.inv_h);
        let a = T::splat(1.0) - T::splat(0.5) * q;
        let ih = T::splat(self.inv_h);
        // dW/dr = -5 alpha q a^3 / h, divided by r = q h.
        T::select(q.ge(T::splat(2.0)), T::splat(0.0), T::splat(-5.0 * self.alpha) * a * a * a * ih * ih)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integral of W over the plane by a fine midpoint rule.
    #[test]
    fn integrates_to_one_in_2d_and_3d() {
        let h = 0.01;
        let k2 = WendlandC2::<2>::new(h);
        let n = 400;
        let d = 4.0 * h / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = -2.0 * h + (i as f64 + 0.5) * d;
                let y = -2.0 * h + (j as f64 + 0.5) * d;
                s += k2.w((x * x + y * y).sqrt()) * d * d;
            }
        }
        assert!((s - 1.0).abs() < 1e-4, "2D integral {s}");
        let k3 = WendlandC2::<3>::new(h);
        // Radial quadrature in 3D: 4 pi r^2 W dr.
        let m = 20000;
        let dr = 2.0 * h / m as f64;
        let s3: f64 = (0..m).map(|i| (i as f64 + 0.5) * dr).map(|r| 4.0 * std::f64::consts::PI * r * r * k3.w(r) * dr).sum();
        assert!((s3 - 1.0).abs() < 1e-6, "3D integral {s3}");
    }

    #[test]
    fn zero_beyond_support_and_gradient_consistent() {
        let k = WendlandC2::<2>::new(0.013);
        for r in [0.026 * (1.0 + 1e-12), 0.0261, 0.05, 1.0] {
            assert_eq!(k.w(r), 0.0);
            assert_eq!(k.grad_factor(r), 0.0);
        }
        // At the support radius itself W vanishes to rounding (fourth-order contact).
        assert!(k.w(0.026) <= 1e-40 * k.w(0.0));
        assert!(k.w(0.02599) > 0.0);
        // F r = dW/dr by central differences, across the support.
        for i in 1..50 {
            let r = 0.026 * i as f64 / 50.0;
            let e = 1e-7;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let an = k.grad_factor(r) * r;
            assert!((fd - an).abs() <= 1e-6 * an.abs().max(1e-3 * k.w(0.0) / 0.013), "r = {r}: {fd} vs {an}");
        }
        // Monotone decreasing from the centre.
        assert!(k.w(0.0) > k.w(0.005) && k.w(0.005) > k.w(0.02));
    }

    /// The 3D kernel: zero beyond the support, its gradient the derivative of W, and
    /// its integral 1 also by a Cartesian midpoint rule (not only the radial one).
    #[test]
    fn three_d_zero_beyond_support_gradient_and_cartesian_integral() {
        let h = 0.013;
        let k = WendlandC2::<3>::new(h);
        for r in [0.026 * (1.0 + 1e-12), 0.0261, 0.05, 1.0] {
            assert_eq!(k.w(r), 0.0);
            assert_eq!(k.grad_factor(r), 0.0);
        }
        assert!(k.w(0.02599) > 0.0);
        for i in 1..50 {
            let r = 0.026 * i as f64 / 50.0;
            let e = 1e-7;
            let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
            let an = k.grad_factor(r) * r;
            assert!((fd - an).abs() <= 1e-6 * an.abs().max(1e-3 * k.w(0.0) / h), "r = {r}: {fd} vs {an}");
        }
        let n = 120;
        let d = 4.0 * h / n as f64;
        let mut s = 0.0;
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    let c = |m: usize| -2.0 * h + (m as f64 + 0.5) * d;
                    let (x, y, z) = (c(i), c(j), c(l));
                    s += k.w((x * x + y * y + z * z).sqrt()) * d * d * d;
                }
            }
        }
        assert!((s - 1.0).abs() < 1e-4, "3D Cartesian integral {s}");
    }
}
