//! Viscous forces trait.

use crate::lanes::Real;

/// The viscous acceleration of particle i due to neighbour j, written once over the lane
/// type ([`Real`]: one neighbour or four).
pub trait Viscosity<const D: usize>: Clone + Send + Sync {
    /// `v_ij = v_i - v_j`, `r_ij = x_i - x_j`, `r2 = |r_ij|^2`, `f` the kernel gradient
    /// factor, `vol_j` the neighbour's volume.
    #[allow(clippy::too_many_arguments)]
    fn accel<T: Real>(&self, v_ij: &[T; D], r_ij: &[T; D], r2: T, f: T, rho_i: T, rho_j: T, vol_j: T) -> [T; D];
    /// The kinematic viscosity that limits the time step [m^2/s].
    fn nu_for_time_step(&self) -> f64;
}
