//! The smoothing kernel trait.

use crate::lanes::F4;

/// A radially symmetric SPH smoothing kernel in `D` dimensions.
///
/// `grad_factor(r)` returns `F` with `grad_i W(r_ij) = F * (x_i - x_j)`, so the hot
/// loops never divide by `r` twice.
pub trait Kernel<const D: usize>: Clone + Send + Sync {
    /// The smoothing length h \[m\].
    fn h(&self) -> f64;
    /// The support radius (W = 0 beyond it) \[m\].
    fn support(&self) -> f64;
    /// W(r) [1/m^D].
    fn w(&self, r: f64) -> f64;
    /// F(r) = W'(r) / r [1/m^(D+2)].
    fn grad_factor(&self, r: f64) -> f64;
    /// [`Kernel::w`] of four lanes (by default lane by lane; an override must give the
    /// same bits).
    #[inline(always)]
    fn w_lanes(&self, r: F4) -> F4 {
        F4::from_fn(|l| self.w(r.0[l]))
    }
    /// [`Kernel::grad_factor`] of four lanes (by default lane by lane; an override must
    /// give the same bits).
    #[inline(always)]
    fn grad_factor_lanes(&self, r: F4) -> F4 {
        F4::from_fn(|l| self.grad_factor(r.0[l]))
    }
}
