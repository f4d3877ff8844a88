//! The sub-particle-scale (SPS) eddy viscosity of Dalrymple & Rogers (Coastal
//! Engineering 53, 2006), a Smagorinsky closure written for SPH, with the constants
//! DualSPHysics applies by default.
//!
//! From the SPH velocity gradient of fluid particle i,
//! `G_i = sum_j V_j (v_j - v_i) (x) grad_i W_ij` over its fluid and wall neighbours (a
//! wall neighbour with the velocity the viscous term sees, [`crate::wall::WallState`]),
//! the strain rate `S = (G + G^T) / 2`, its magnitude `|S| = sqrt(2 S:S)`, the eddy
//! viscosity `nu_t = (C_s Delta)^2 |S|` and the sub-particle stress per density
//!
//! `tau / rho = 2 nu_t S - (2/3) nu_t tr(S) I - (2/3) C_I Delta^2 |S|^2 I`,
//!
//! with `Delta` the particle spacing. The stress enters the momentum equation as
//! `a_i += sum_j m_j (tau_i / rho_i^2 + tau_j / rho_j^2) grad_i W_ij` over the fluid
//! neighbours, and `m_w (tau_i / rho_i^2) grad_i W_iw` over the wall neighbours (a wall
//! particle carries no stress of its own, as in DualSPHysics); the wall's share is part
//! of the moment on the tank. The same formulas serve 2D (the third row and column
//! zero) and 3D, as in the published model.
//!
//! Two differences from DualSPHysics, both on purpose: the gradient and the stress are
//! those of the same force evaluation (a pass over the neighbours before the forces),
//! where DualSPHysics uses the stress of the previous evaluation; so the closure holds
//! no state and a restored run continues to the bit. And the walls are this solver's
//! (extrapolated dummy particles, whose no-slip velocity enters the gradient), not
//! DualSPHysics' dynamic boundary particles.

use nalgebra::SMatrix;

use crate::error::FluidError;

/// The turbulence closure of the SPH liquid: its model and the SPS constants (used by
/// [`TurbulenceModel::Sps`] only). A struct with a unit-variant model, so that it reads as
/// `{"model": "sps", "smagorinsky": 0.12}` in a case file and encodes in the liquids'
/// binary state format too.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turbulence {
    /// `none` (the default) or `sps`.
    #[serde(default)]
    pub model: TurbulenceModel,
    /// Smagorinsky constant `C_s` (0.12 by default, as in DualSPHysics).
    #[serde(default = "default_smagorinsky")]
    pub smagorinsky: f64,
    /// Isotropic (Blin) constant `C_I` (0.0066 by default, as in DualSPHysics).
    #[serde(default = "default_isotropic")]
    pub isotropic: f64,
}

/// Which turbulence closure.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceModel {
    /// None: the laminar viscosity only.
    #[default]
    None,
    /// The sub-particle-scale eddy viscosity ([`Sps`]).
    Sps,
}

fn default_smagorinsky() -> f64 {
    Sps::SMAGORINSKY
}
fn default_isotropic() -> f64 {
    Sps::ISOTROPIC
}

impl Default for Turbulence {
    /// No closure (the published SPS constants held for when one is chosen).
    fn default() -> Self {
        Self::none()
    }
}

impl Turbulence {
    /// No closure.
    pub fn none() -> Self {
        Self { model: TurbulenceModel::None, smagorinsky: Sps::SMAGORINSKY, isotropic: Sps::ISOTROPIC }
    }

    /// The SPS closure with its published constants.
    pub fn sps() -> Self {
        Self { model: TurbulenceModel::Sps, ..Self::none() }
    }

    /// Whether a closure is on.
    pub fn is_on(&self) -> bool {
        self.model != TurbulenceModel::None
    }

    /// The closure for particle spacing `dx` (`None` without one); an error names a
    /// constant that is negative or not finite.
    pub fn closure(&self, dx: f64) -> Result<Option<Sps>, FluidError> {
        match self.model {
            TurbulenceModel::None => Ok(None),
            TurbulenceModel::Sps => {
                for (field, v) in [("turbulence.smagorinsky", self.smagorinsky), ("turbulence.isotropic", self.isotropic)] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(FluidError::InvalidConfig { field: field.into(), value: v, reason: "must be a finite number >= 0".into() });
                    }
                }
                Ok(Some(Sps::new(self.smagorinsky, self.isotropic, dx)))
            }
        }
    }
}

/// The SPS closure for one particle spacing: `(C_s Delta)^2` and `(2/3) C_I Delta^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sps {
    smag: f64,
    blin: f64,
}

impl Sps {
    /// The Smagorinsky constant DualSPHysics applies by default.
    pub const SMAGORINSKY: f64 = 0.12;
    /// The isotropic constant DualSPHysics applies by default.
    pub const ISOTROPIC: f64 = 0.0066;

    /// Constants `C_s`, `C_I` and the filter width `delta` (the particle spacing) \[m\].
    pub fn new(smagorinsky: f64, isotropic: f64, delta: f64) -> Self {
        Self { smag: (smagorinsky * delta).powi(2), blin: 2.0 / 3.0 * isotropic * delta * delta }
    }

    /// From a particle's velocity gradient `g` (`g[(a, b)] = d v_a / d x_b`) and its
    /// density: its stress over density squared `tau / rho^2` (symmetric) and its eddy
    /// viscosity `nu_t` [m^2/s].
    #[inline]
    pub fn stress<const D: usize>(&self, g: &SMatrix<f64, D, D>, rho: f64) -> (SMatrix<f64, D, D>, f64) {
        let s = (g + g.transpose()) * 0.5;
        let s2 = 2.0 * s.component_mul(&s).sum();
        let nu_t = self.smag * s2.sqrt();
        let iso = -(2.0 / 3.0 * nu_t * s.trace() + self.blin * s2);
        let mut t = s * (2.0 * nu_t);
        for k in 0..D {
            t[(k, k)] += iso;
        }
        (t / rho, nu_t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    /// Simple shear `u = gamma y`: `|S| = gamma`, `nu_t = (C_s dx)^2 gamma`, the shear
    /// stress `nu_t gamma` and the normal stresses the isotropic part only.
    #[test]
    fn simple_shear_gives_the_smagorinsky_viscosity() {
        let (gamma, dx, rho) = (3.0, 0.004, 1000.0);
        let sps = Sps::new(0.12, 0.0066, dx);
        let mut g = Matrix3::zeros();
        g[(0, 1)] = gamma;
        let (t, nu_t) = sps.stress(&g, rho);
        let expect = (0.12 * dx) * (0.12 * dx) * gamma;
        assert!((nu_t - expect).abs() < 1e-15 * expect.max(1.0), "{nu_t} vs {expect}");
        assert!((t[(0, 1)] * rho - nu_t * gamma).abs() < 1e-12 * nu_t * gamma);
        assert_eq!(t[(0, 1)], t[(1, 0)]);
        let iso = -2.0 / 3.0 * 0.0066 * dx * dx * gamma * gamma / rho;
        for k in 0..3 {
            assert!((t[(k, k)] - iso).abs() < 1e-15, "{}", t[(k, k)]);
        }
    }

    /// A rigid rotation has no strain: no eddy viscosity, no stress.
    #[test]
    fn rigid_rotation_has_no_stress() {
        let sps = Sps::new(0.12, 0.0066, 0.004);
        let mut g = Matrix3::zeros();
        g[(0, 1)] = -2.0;
        g[(1, 0)] = 2.0;
        let (t, nu_t) = sps.stress(&g, 998.0);
        assert_eq!(nu_t, 0.0);
        assert_eq!(t, Matrix3::zeros());
    }

    /// The case file's form: `{"model": "sps"}` takes the published constants, others
    /// may be given, an unknown field or model or a negative constant is refused by name;
    /// the binary state format (postcard, as the liquids' states and the liquid FMU's
    /// spec) carries it both ways.
    #[test]
    fn turbulence_reads_from_json_and_round_trips_in_postcard() {
        let t: Turbulence = serde_json::from_str(r#"{"model":"sps"}"#).unwrap();
        assert_eq!(t, Turbulence::sps());
        let t: Turbulence = serde_json::from_str(r#"{"model":"sps","smagorinsky":0.2}"#).unwrap();
        assert_eq!(t, Turbulence { smagorinsky: 0.2, ..Turbulence::sps() });
        assert_eq!(serde_json::from_str::<Turbulence>(r#"{"model":"none"}"#).unwrap(), Turbulence::none());
        assert!(serde_json::from_str::<Turbulence>(r#"{"model":"sps","cs":0.1}"#).is_err());
        assert!(serde_json::from_str::<Turbulence>(r#"{"model":"les"}"#).is_err());
        let e = Turbulence { smagorinsky: -0.1, ..Turbulence::sps() }.closure(0.01).unwrap_err();
        assert!(e.to_string().contains("turbulence.smagorinsky"), "{e}");
        for t in [Turbulence::none(), Turbulence { isotropic: 0.01, ..Turbulence::sps() }] {
            let b = postcard::to_stdvec(&t).unwrap();
            assert_eq!(postcard::from_bytes::<Turbulence>(&b).unwrap(), t);
        }
    }
}
