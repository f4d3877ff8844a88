//! Density diffusion of Fourtakas, Dominguez, Vacondio & Rogers (Computers & Fluids
//! 190, 2019): the delta-SPH Laplacian of density applied to its dynamic part only.
//!
//! The plain Molteni-Colagrossi term diffuses the hydrostatic density gradient too,
//! which drives a tank at rest into motion (the liquid drifts and the bottom pressure
//! sinks). Subtracting the hydrostatic density difference, here from the local body
//! force (gravity in the tank frame plus the frame accelerations), removes that drift at
//! the cost of nothing: no extra pass over the particles, unlike Antuono's renormalised
//! gradient.

use nalgebra::SVector;

use crate::density_diffusion::DensityDiffusion;
use crate::lanes::{dot, splat_vec, F4};

/// `d rho_i/dt += 2 delta h c0 sum_j V_j (rho_ij - rho_ij^H) (r_ij . grad W)/r^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fourtakas2019 {
    coef: f64,
    rho0_over_c2: f64,
}

impl Fourtakas2019 {
    /// With coefficient `delta` (0.1 is the usual choice), smoothing length `h`,
    /// sound speed `c0` and reference density `rho0`.
    pub fn new(delta: f64, h: f64, c0: f64, rho0: f64) -> Self {
        Self { coef: 2.0 * delta * h * c0, rho0_over_c2: rho0 / (c0 * c0) }
    }
}

impl<const D: usize> DensityDiffusion<D> for Fourtakas2019 {
    #[inline(always)]
    fn term(&self, rho_i: f64, rho_j: f64, vol_j: f64, r_ij: &SVector<f64, D>, f: f64, body_i: &SVector<f64, D>) -> f64 {
        // Hydrostatic: p_i - p_j = rho0 b . r_ij, so rho_i^H - rho_j^H = rho0 b . r_ij / c0^2.
        let hydro = self.rho0_over_c2 * body_i.dot(r_ij);
        self.coef * vol_j * (rho_i - rho_j - hydro) * f
    }
    #[inline(always)]
    fn term_lanes(&self, rho_i: f64, rho_j: F4, vol_j: F4, r_ij: &[F4; D], f: F4, body_i: &SVector<f64, D>) -> F4 {
        let hydro = F4::splat(self.rho0_over_c2) * dot(&splat_vec(body_i), r_ij);
        F4::splat(self.coef) * vol_j * (F4::splat(rho_i) - rho_j - hydro) * f
    }
}
