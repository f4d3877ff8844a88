//! Density diffusion of Fourtakas, Dominguez, Vacondio & Rogers (Computers & Fluids
//! 190, 2019): the delta-SPH Laplacian of density applied to its dynamic part only.
//!
//! The plain Molteni-Colagrossi term diffuses the hydrostatic density gradient too,
//! which drives a tank at rest into motion (the liquid drifts and the bottom pressure
//! sinks). Subtracting the hydrostatic density difference, here from the local body
//! force (gravity in the tank frame plus the frame accelerations), removes that drift at
//! the cost of nothing: no extra pass over the particles, unlike Antuono's renormalised
//! gradient.

use crate::density_diffusion::DensityDiffusion;
use crate::lanes::{dot, Real};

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
    fn term<T: Real>(&self, rho_i: T, rho_j: T, vol_j: T, r_ij: &[T; D], f: T, body_i: &[T; D]) -> T {
        // Hydrostatic: p_i - p_j = rho0 b . r_ij, so rho_i^H - rho_j^H = rho0 b . r_ij / c0^2.
        let hydro = T::splat(self.rho0_over_c2) * dot(body_i, r_ij);
        T::splat(self.coef) * vol_j * (rho_i - rho_j - hydro) * f
    }
}
