//! Laminar viscosity after Morris, Fox & Zhu (JCP 136, 1997), with an optional
//! artificial term after Monaghan (1992).
//!
//! The Morris term is the SPH Laplacian of velocity scaled by the liquid's real
//! kinematic viscosity, so oil and glycerin differ from water for the physical reason.
//! The artificial term acts only between approaching particles and is off by default;
//! its effective viscosity is about `alpha h c0 / 8` in 2D, so it is small only for
//! small `alpha` (0.01 at h = 3.9 mm and c0 = 25 m/s is 1.2e-4 m^2/s, a hundred times
//! water's viscosity).

use crate::lanes::{dot, scale, Real};
use crate::viscosity::Viscosity;

/// Morris laminar viscosity plus optional Monaghan artificial viscosity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Morris1997 {
    nu: f64,
    eta2: f64,
    art: f64,
}

impl Morris1997 {
    /// Kinematic viscosity `nu`, smoothing length `h`; artificial coefficient `alpha`
    /// with sound speed `c0` (alpha = 0: laminar only).
    pub fn new(nu: f64, h: f64, alpha: f64, c0: f64) -> Self {
        Self { nu, eta2: 0.01 * h * h, art: alpha * h * c0 }
    }
}

impl<const D: usize> Viscosity<D> for Morris1997 {
    #[inline(always)]
    fn accel<T: Real>(&self, v_ij: &[T; D], r_ij: &[T; D], r2: T, f: T, rho_i: T, rho_j: T, vol_j: T) -> [T; D] {
        let inv = T::splat(1.0) / (r2 + T::splat(self.eta2));
        // m_j (mu_i + mu_j) / (rho_i rho_j) (r . grad W) / (r^2 + eta^2) v_ij, mu = rho nu.
        let lam = vol_j * T::splat(self.nu) * (rho_i + rho_j) / rho_i * f * r2 * inv;
        let mut a = scale(v_ij, lam);
        if self.art > 0.0 {
            let vr = dot(v_ij, r_ij);
            let mu = vr * inv;
            // -m_j Pi_ij grad W with Pi = -alpha h c0 mu / rho_mean, between approaching
            // particles only.
            let c = vol_j * rho_j * T::splat(self.art) * mu / (T::splat(0.5) * (rho_i + rho_j)) * f;
            let approaching = vr.lt(T::splat(0.0));
            for k in 0..D {
                a[k] = T::select(approaching, a[k] + r_ij[k] * c, a[k]);
            }
        }
        a
    }
    fn nu_for_time_step(&self) -> f64 {
        self.nu
    }
}
