//! Density diffusion (delta-SPH family) trait.

use nalgebra::SVector;

use crate::lanes::{lane, F4};

/// A diffusive term added to the continuity equation between two fluid particles.
pub trait DensityDiffusion<const D: usize>: Clone + Send + Sync {
    /// Contribution of neighbour j to `d rho_i / dt` [kg/m^3/s].
    ///
    /// `r_ij = x_i - x_j`, `f` the kernel's gradient factor at |r_ij|, `vol_j` the
    /// neighbour's volume, `body_i` the body force per unit mass at particle i.
    fn term(&self, rho_i: f64, rho_j: f64, vol_j: f64, r_ij: &SVector<f64, D>, f: f64, body_i: &SVector<f64, D>) -> f64;
    /// [`DensityDiffusion::term`] of four neighbours in lanes (by default lane by lane; an
    /// override must give the same bits).
    #[inline(always)]
    fn term_lanes(&self, rho_i: f64, rho_j: F4, vol_j: F4, r_ij: &[F4; D], f: F4, body_i: &SVector<f64, D>) -> F4 {
        F4::from_fn(|l| self.term(rho_i, rho_j.0[l], vol_j.0[l], &lane(r_ij, l), f.0[l], body_i))
    }
}
