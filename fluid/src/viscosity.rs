//! Viscous forces trait.

use nalgebra::SVector;

use crate::lanes::{lane, F4};

/// The viscous acceleration of particle i due to neighbour j.
pub trait Viscosity<const D: usize>: Clone + Send + Sync {
    /// `v_ij = v_i - v_j`, `r_ij = x_i - x_j`, `r2 = |r_ij|^2`, `f` the kernel gradient
    /// factor, `vol_j` the neighbour's volume.
    fn accel(&self, v_ij: &SVector<f64, D>, r_ij: &SVector<f64, D>, r2: f64, f: f64, rho_i: f64, rho_j: f64, vol_j: f64)
        -> SVector<f64, D>;
    /// The kinematic viscosity that limits the time step [m^2/s].
    fn nu_for_time_step(&self) -> f64;
    /// [`Viscosity::accel`] of four neighbours in lanes, particle i's `rho_i` in all of
    /// them (by default lane by lane; an override must give the same bits).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn accel_lanes(&self, v_ij: &[F4; D], r_ij: &[F4; D], r2: F4, f: F4, rho_i: f64, rho_j: F4, vol_j: F4) -> [F4; D] {
        let mut out = [F4::default(); D];
        for l in 0..4 {
            let a = self.accel(&lane(v_ij, l), &lane(r_ij, l), r2.0[l], f.0[l], rho_i, rho_j.0[l], vol_j.0[l]);
            for k in 0..D {
                out[k].0[l] = a[k];
            }
        }
        out
    }
}
