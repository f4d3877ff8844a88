//! Density diffusion (delta-SPH family) trait.

use crate::lanes::Real;

/// A diffusive term added to the continuity equation between two fluid particles,
/// written once over the lane type ([`Real`]: one neighbour or four).
pub trait DensityDiffusion<const D: usize>: Clone + Send + Sync {
    /// Contribution of neighbour j to `d rho_i / dt` [kg/m^3/s].
    ///
    /// `r_ij = x_i - x_j`, `f` the kernel's gradient factor at |r_ij|, `vol_j` the
    /// neighbour's volume, `body_i` the body force per unit mass at particle i.
    fn term<T: Real>(&self, rho_i: T, rho_j: T, vol_j: T, r_ij: &[T; D], f: T, body_i: &[T; D]) -> T;
}
