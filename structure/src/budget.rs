//! The roll model read backwards, and its energy budget.
//!
//! Given a roll history `phi(t)` (measured, or from a run), the SPEC's equation solved
//! for the external moment gives the liquid moment that the model needs to produce that
//! history:
//!
//! ```text
//! Q = [I0 + m xi^2] phi'' + 2 m xi xi' phi' - g S_G sin(phi) + m g xi cos(phi)
//!     + K_df sign(phi') + B_phi phi'
//! ```
//!
//! and the equation multiplied by `phi'` is the budget of the roll's energy
//! `E = [I0 + m xi^2] phi'^2 / 2 - g S_G (1 - cos(phi))`:
//!
//! ```text
//! dE/dt = P_drive + P_friction + Q phi',
//! P_drive = -m g xi cos(phi) phi' - m xi xi' phi'^2,
//! P_friction = -K_df |phi'| - B_phi phi'^2,
//! ```
//!
//! where `P_drive` is what the moving mass puts into the roll (its weight's moment and
//! the change of the inertia as it moves) and `Q phi'` is the liquid's share (negative
//! when the liquid takes energy out). A sampled record needs `phi'` and `phi''`:
//! [`local_quadratic_derivatives`] gives them from a least-squares parabola over a
//! window of samples (Savitzky-Golay smoothing of order two).

use crate::error::StructureError;
use crate::mass_motion::MassState;
use crate::spheric_roll::RollParams;

/// The power that the mass and the friction put into the roll [W].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RollPowers {
    /// `-m g xi cos(phi) phi' - m xi xi' phi'^2`: from the moving mass.
    pub drive: f64,
    /// `-K_df |phi'| - B_phi phi'^2`: from the bearing (never positive).
    pub friction: f64,
}

impl RollParams {
    /// The external (liquid) moment [N m] for which the roll model has the acceleration
    /// `phi_ddot` at `(phi, phi_dot)` with the mass at `mass`. At `phi_dot = 0` the dry
    /// friction is indeterminate (anything within `K_df`) and is taken as zero.
    pub fn inferred_moment(&self, mass: &MassState, phi: f64, phi_dot: f64, phi_ddot: f64) -> f64 {
        let MassState { xi, xi_dot, .. } = *mass;
        let friction = if phi_dot > 0.0 {
            self.k_df
        } else if phi_dot < 0.0 {
            -self.k_df
        } else {
            0.0
        };
        (self.i0 + self.m * xi * xi) * phi_ddot + 2.0 * self.m * xi * xi_dot * phi_dot - self.g * self.s_g * phi.sin()
            + self.m * self.g * xi * phi.cos()
            + friction
            + self.b_phi * phi_dot
    }

    /// The roll's kinetic plus potential energy [J], zero at rest upright:
    /// `[I0 + m xi^2] phi'^2 / 2 - g S_G (1 - cos(phi))`.
    pub fn energy(&self, xi: f64, phi: f64, phi_dot: f64) -> f64 {
        0.5 * (self.i0 + self.m * xi * xi) * phi_dot * phi_dot - self.g * self.s_g * (1.0 - phi.cos())
    }

    /// The power of the mass and of the friction on the roll [W].
    pub fn powers(&self, mass: &MassState, phi: f64, phi_dot: f64) -> RollPowers {
        let MassState { xi, xi_dot, .. } = *mass;
        RollPowers {
            drive: -self.m * self.g * xi * phi.cos() * phi_dot - self.m * xi * xi_dot * phi_dot * phi_dot,
            friction: -self.k_df * phi_dot.abs() - self.b_phi * phi_dot * phi_dot,
        }
    }
}

/// First and second derivatives of uniformly sampled `values` (spacing `dt`), each from
/// the least-squares parabola through the `2 half_width + 1` samples around it (the
/// window is shifted inwards at the ends, so every point gets a full window). Exact for
/// a quadratic; for a signal of angular frequency `omega` the smoothing error of the
/// derivatives is of order `(omega half_width dt)^2 / 10` inside, and grows to order
/// `omega half_width dt` within `half_width` samples of either end (a one-sided
/// parabola), which an analysis should leave out.
pub fn local_quadratic_derivatives(values: &[f64], dt: f64, half_width: usize) -> Result<(Vec<f64>, Vec<f64>), StructureError> {
    let n = values.len();
    let width = 2 * half_width + 1;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(StructureError::InvalidParameter { name: "dt".into(), value: dt, reason: "the sample spacing must be positive".into() });
    }
    if half_width == 0 || n < width {
        return Err(StructureError::InvalidParameter {
            name: "half_width".into(),
            value: half_width as f64,
            reason: format!("needs at least 1 and at most ({n} samples - 1) / 2"),
        });
    }
    let (mut d1, mut d2) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let start = i.saturating_sub(half_width).min(n - width);
        // Normal equations of y = c0 + c1 u + c2 u^2 in u = (j - i), then scaled by dt.
        let mut s = [0.0f64; 5];
        let mut r = [0.0f64; 3];
        for (j, &y) in values.iter().enumerate().skip(start).take(width) {
            let u = j as f64 - i as f64;
            let mut p = 1.0;
            for sk in s.iter_mut() {
                *sk += p;
                p *= u;
            }
            r[0] += y;
            r[1] += u * y;
            r[2] += u * u * y;
        }
        let a = [[s[0], s[1], s[2]], [s[1], s[2], s[3]], [s[2], s[3], s[4]]];
        let c = solve3(a, r);
        d1[i] = c[1] / dt;
        d2[i] = 2.0 * c[2] / (dt * dt);
    }
    Ok((d1, d2))
}

/// The equivalent linear moment of a moment history: the least-squares fit
/// `Q ~ offset - stiffness phi - damping phi'` over a set of samples. A liquid that
/// adds restoring moment has a positive `stiffness`; one that takes energy out of the
/// roll, a positive `damping` (over a harmonic cycle of amplitude `A` at `omega` it
/// takes `pi damping omega A^2`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EquivalentLinear {
    /// Moment per radian of roll, restoring positive [N m / rad].
    pub stiffness: f64,
    /// Moment per radian per second of roll rate, dissipative positive [N m s / rad].
    pub damping: f64,
    /// The constant part [N m].
    pub offset: f64,
}

impl EquivalentLinear {
    /// The least-squares fit over the samples `(phi, phi_dot, q)`; `None` with fewer
    /// than three samples or when `phi` and `phi_dot` are not independent (a roll at
    /// rest).
    pub fn fit(phi: &[f64], phi_dot: &[f64], q: &[f64]) -> Option<Self> {
        let n = phi.len().min(phi_dot.len()).min(q.len());
        if n < 3 {
            return None;
        }
        // Columns 1, -phi, -phi'.
        let mut a = [[0.0f64; 3]; 3];
        let mut r = [0.0f64; 3];
        for i in 0..n {
            let row = [1.0, -phi[i], -phi_dot[i]];
            for j in 0..3 {
                r[j] += row[j] * q[i];
                for k in 0..3 {
                    a[j][k] += row[j] * row[k];
                }
            }
        }
        let x = solve3(a, r);
        x.iter().all(|v| v.is_finite()).then_some(Self { offset: x[0], stiffness: x[1], damping: x[2] })
    }
}

/// `a x = r` by Cramer's rule (the normal matrix of distinct abscissae is regular).
fn solve3(a: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for row in 0..3 {
            m[row][k] = r[row];
        }
        *xk = det(m) / d;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parabola_is_differentiated_exactly_everywhere() {
        let dt = 0.01;
        let y: Vec<f64> = (0..40).map(|i| {
            let t = i as f64 * dt;
            1.0 - 2.0 * t + 3.0 * t * t
        }).collect();
        let (d1, d2) = local_quadratic_derivatives(&y, dt, 4).unwrap();
        for i in 0..40 {
            let t = i as f64 * dt;
            assert!((d1[i] - (-2.0 + 6.0 * t)).abs() < 1e-9, "d1[{i}] = {}", d1[i]);
            assert!((d2[i] - 6.0).abs() < 1e-7, "d2[{i}] = {}", d2[i]);
        }
    }

    #[test]
    fn a_sine_sampled_at_1_khz_keeps_its_derivatives_to_the_smoothing_error() {
        // The record's own sampling and the +-0.05 s window: (omega 0.05)^2 / 10 = 2.6e-3.
        let (dt, w) = (1e-3, 3.2);
        let y: Vec<f64> = (0..4000).map(|i| (w * i as f64 * dt).sin()).collect();
        let (d1, d2) = local_quadratic_derivatives(&y, dt, 50).unwrap();
        for i in (0..4000).step_by(97) {
            let t = i as f64 * dt;
            let interior = (50..3950).contains(&i);
            let tol = if interior { 3e-3 } else { 0.2 };
            assert!((d1[i] - w * (w * t).cos()).abs() < tol * w, "d1 at {t}: {}", d1[i]);
            assert!((d2[i] + w * w * (w * t).sin()).abs() < tol * w * w, "d2 at {t}: {}", d2[i]);
        }
    }

    #[test]
    fn the_equivalent_linear_moment_of_a_linear_moment_is_its_own() {
        let w = 3.2;
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let phi: Vec<f64> = t.iter().map(|t| 0.1 * (w * t).sin() * (1.0 + 0.1 * t)).collect();
        let pd: Vec<f64> = t.iter().map(|t| 0.1 * (w * (w * t).cos() * (1.0 + 0.1 * t) + 0.1 * (w * t).sin())).collect();
        let q: Vec<f64> = phi.iter().zip(&pd).map(|(p, v)| 0.7 - 15.0 * p - 4.0 * v).collect();
        let f = EquivalentLinear::fit(&phi, &pd, &q).unwrap();
        assert!((f.stiffness - 15.0).abs() < 1e-9 && (f.damping - 4.0).abs() < 1e-9 && (f.offset - 0.7).abs() < 1e-9, "{f:?}");
        assert!(EquivalentLinear::fit(&[0.0; 10], &[0.0; 10], &[1.0; 10]).is_none());
    }

    #[test]
    fn bad_windows_are_refused_with_the_field_named() {
        let e = local_quadratic_derivatives(&[0.0; 5], 0.01, 3).unwrap_err().to_string();
        assert!(e.contains("half_width"), "{e}");
        let e = local_quadratic_derivatives(&[0.0; 50], 0.0, 3).unwrap_err().to_string();
        assert!(e.contains("dt"), "{e}");
    }

    #[test]
    fn the_budget_closes_along_an_exact_free_oscillation() {
        // Mass still at O, no friction: E is conserved along the pendulum's motion, and
        // the inferred moment of its own acceleration is zero.
        let p = RollParams { k_df: 0.0, b_phi: 0.0, ..RollParams::default() };
        let mass = MassState::default();
        let (phi, phi_dot) = (0.2, 0.0);
        let acc = p.g * p.s_g * f64::sin(phi) / p.i0;
        assert!(p.inferred_moment(&mass, phi, phi_dot, acc).abs() < 1e-12);
        let e = p.energy(0.0, phi, phi_dot);
        assert!((e + p.g * p.s_g * (1.0 - phi.cos())).abs() < 1e-12 && e > 0.0);
        let pw = p.powers(&MassState { xi: 0.1, xi_dot: 0.3, xi_ddot: 0.0 }, 0.0, 1.0);
        assert!((pw.drive - (-p.m * p.g * 0.1 - p.m * 0.1 * 0.3)).abs() < 1e-12);
        assert_eq!(pw.friction, 0.0);
    }
}
