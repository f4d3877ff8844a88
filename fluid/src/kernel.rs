//! The smoothing kernel trait.

use crate::lanes::Real;

/// A radially symmetric SPH smoothing kernel in `D` dimensions.
///
/// `grad_factor(r)` returns `F` with `grad_i W(r_ij) = F * (x_i - x_j)`, so the hot
/// loops never divide by `r` twice. The pair functions are written once over the lane
/// type ([`Real`]: one neighbour or four); `w` and `grad_factor` are their one-lane use.
pub trait Kernel<const D: usize>: Clone + Send + Sync {
    /// The smoothing length h \[m\].
    fn h(&self) -> f64;
    /// The support radius (W = 0 beyond it) \[m\].
    fn support(&self) -> f64;
    /// W(r) [1/m^D], in every lane.
    fn w_of<T: Real>(&self, r: T) -> T;
    /// F(r) = W'(r) / r [1/m^(D+2)], in every lane.
    fn grad_factor_of<T: Real>(&self, r: T) -> T;
    /// W(r) [1/m^D].
    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        self.w_of(r)
    }
    /// F(r) = W'(r) / r [1/m^(D+2)].
    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        self.grad_factor_of(r)
    }
}
