//! Laminar viscosity after Morris, Fox & Zhu (JCP 136, 1997), with an optional
//! artificial term after Monaghan (1992).
//!
//! The Morris term is the SPH Laplacian of velocity scaled by the liquid's real
//! kinematic viscosity, so oil and glycerin differ from water for the physical reason.
//! The artificial term acts only between approaching particles and is off by default;
//! its effective viscosity is about `alpha h c0 / 8` in 2D, so it is small only for
//! small `alpha` (0.01 at h = 3.9 mm and c0 = 25 m/s is 1.2e-4 m^2/s, a hundred times
//! water's viscosity).

use nalgebra::SVector;

use crate::lanes::{dot, F4};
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
    fn accel(&self, v_ij: &SVector<f64, D>, r_ij: &SVector<f64, D>, r2: f64, f: f64, rho_i: f64, rho_j: f64, vol_j: f64)
        -> SVector<f64, D> {
        let inv = 1.0 / (r2 + self.eta2);
        // m_j (mu_i + mu_j) / (rho_i rho_j) (r . grad W) / (r^2 + eta^2) v_ij, mu = rho nu.
        let lam = vol_j * self.nu * (rho_i + rho_j) / rho_i * f * r2 * inv;
        let mut a = v_ij * lam;
        if self.art > 0.0 {
            let vr = v_ij.dot(r_ij);
            if vr < 0.0 {
                let mu = vr * inv;
                // -m_j Pi_ij grad W with Pi = -alpha h c0 mu / rho_mean.
                let c = vol_j * rho_j * self.art * mu / (0.5 * (rho_i + rho_j)) * f;
                a += r_ij * c;
            }
        }
        a
    }
    fn nu_for_time_step(&self) -> f64 {
        self.nu
    }
    #[inline(always)]
    fn accel_lanes(&self, v_ij: &[F4; D], r_ij: &[F4; D], r2: F4, f: F4, rho_i: f64, rho_j: F4, vol_j: F4) -> [F4; D] {
        let inv = F4::splat(1.0) / (r2 + F4::splat(self.eta2));
        let ri = F4::splat(rho_i);
        let lam = vol_j * F4::splat(self.nu) * (ri + rho_j) / ri * f * r2 * inv;
        let mut a: [F4; D] = std::array::from_fn(|k| v_ij[k] * lam);
        if self.art > 0.0 {
            let vr = dot(v_ij, r_ij);
            let mu = vr * inv;
            let c = vol_j * rho_j * F4::splat(self.art) * mu / (F4::splat(0.5) * (ri + rho_j)) * f;
            let approaching = vr.lt(F4::splat(0.0));
            for k in 0..D {
                a[k] = F4::select(approaching, a[k] + r_ij[k] * c, a[k]);
            }
        }
        a
    }
}
