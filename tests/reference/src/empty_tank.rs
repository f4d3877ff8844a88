//! The SPHERIC Test 9 rig with an empty tank, driven by the measured mass motion: the
//! roll by an independent integration of the SPEC's equation.

use std::path::{Path, PathBuf};

/// The rig's roll equation with an empty tank (SPEC), in SI units:
///
/// ```text
/// (I0 + m xi^2) phi'' = -2 m xi xi' phi' + g S_G sin(phi) - m g xi cos(phi) - B_phi phi' - K_df sign(phi')
/// ```
///
/// the dry friction `K_df` a set-valued moment that holds the tank while the other
/// moments are smaller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmptyTank {
    /// Moment of inertia of the rig about the roll axis [kg m^2].
    pub i0: f64,
    /// Mass of the moving mass [kg].
    pub m: f64,
    /// Static moment of the rig, `S_G` [kg m] (negative: the centre of gravity below the axis).
    pub s_g: f64,
    /// Linear damping `B_phi` [N m s/rad].
    pub b_phi: f64,
    /// Dry friction moment `K_df` [N m].
    pub k_df: f64,
    /// Gravity [m/s^2].
    pub g: f64,
}

impl EmptyTank {
    /// How close another integration of the same equation with the same drive must come
    /// to [`EmptyTank::roll`] [deg], at every sample (RMS) and in the largest |phi|: the
    /// integrator's own error at its 10 microsecond step is far below this; what is
    /// left is the other integrator's (a step of 0.5 ms or less, with the drive sampled
    /// at 1 ms) and its dry friction's sticking, over a roll of up to 36 deg.
    pub const TOLERANCE_DEG: f64 = 0.02;

    /// The SPEC's rig: `I0 = 26.9 kg m^2`, `m = 4.978 kg`, `S_G = -29.2 kg m`,
    /// `B_phi = 0.326 N m s/rad`, `K_df = 0.540 N m`, `g = 9.81 m/s^2`.
    pub fn spheric9() -> Self {
        Self { i0: 26.9, m: 4.978, s_g: -29.2, b_phi: 0.326, k_df: 0.540, g: crate::G }
    }

    /// The roll driven by `motion` from rest at `phi = 0` to `t_end` [s]: Moreau-Jean time
    /// stepping (semi-implicit Euler with the dry friction as a set-valued force, which
    /// sticks exactly) at a step of 10 microseconds, the mass motion interpolated
    /// linearly between its samples. Samples `(t [s], phi [deg])` every millisecond.
    pub fn roll(&self, motion: &MassMotion, t_end: f64) -> Vec<(f64, f64)> {
        let (tt, xi, xd) = (&motion.t, &motion.xi, &motion.xi_dot);
        let (i0, m, s_g, g, b, k_df) = (self.i0, self.m, self.s_g, self.g, self.b_phi, self.k_df);
        let h = 1e-5;
        let n = (t_end / h).round() as usize;
        let dt_table = tt[1] - tt[0];
        let (mut phi, mut v) = (0.0f64, 0.0f64);
        let mut out = Vec::new();
        for k in 0..n {
            let t = (k as f64 + 0.5) * h;
            let j = ((t / dt_table) as usize).min(tt.len() - 2);
            let s = (t - tt[j]) / dt_table;
            let x = xi[j] + s * (xi[j + 1] - xi[j]);
            let xdot = xd[j] + s * (xd[j + 1] - xd[j]);
            let inertia = i0 + m * x * x;
            // Moment without friction at the mid-step position.
            let phi_mid = phi + 0.5 * h * v;
            let mom = -2.0 * m * x * xdot * v + g * s_g * phi_mid.sin() - m * g * x * phi_mid.cos() - b * v;
            let v_free = v + h * mom / inertia;
            let dv_friction = h * k_df / inertia;
            v = if v_free.abs() <= dv_friction { 0.0 } else { v_free - dv_friction * v_free.signum() };
            phi = phi_mid + 0.5 * h * v;
            if (k + 1) % 100 == 0 {
                out.push(((k + 1) as f64 * h, phi.to_degrees()));
            }
        }
        out
    }
}

/// A mass motion sampled at a fixed interval: time, position `xi` and velocity `xi'`.
#[derive(Clone, Debug, PartialEq)]
pub struct MassMotion {
    /// Times [s], evenly spaced from the first.
    pub t: Vec<f64>,
    /// Position of the mass along the rail [m].
    pub xi: Vec<f64>,
    /// Its velocity [m/s].
    pub xi_dot: Vec<f64>,
}

impl MassMotion {
    /// The measured mass motion of the SPEC's record (`cases/data/spheric9_T1-94_A100mm.csv`,
    /// columns `t_s`, `xi_m`, `dxi_dt_m_s`).
    pub fn spheric9() -> Self {
        let path = Self::spheric9_record();
        Self::read_csv(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    /// Where the SPEC's record is in this repository.
    pub fn spheric9_record() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/data/spheric9_T1-94_A100mm.csv")
    }

    /// Reads the columns `t_s`, `xi_m` and `dxi_dt_m_s` of a comma-separated file with a
    /// header line; a cell that is not a number reads as NaN.
    pub fn read_csv(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().ok_or("no header line")?.split(',').map(str::trim).collect();
        let col = |name: &str| header.iter().position(|h| *h == name).ok_or(format!("no column {name}"));
        let (ct, cx, cv) = (col("t_s")?, col("xi_m")?, col("dxi_dt_m_s")?);
        let mut m = Self { t: Vec::new(), xi: Vec::new(), xi_dot: Vec::new() };
        for line in lines.filter(|l| !l.trim().is_empty()) {
            let cells: Vec<&str> = line.split(',').collect();
            let cell = |k: usize| cells.get(k).and_then(|c| c.trim().parse::<f64>().ok()).unwrap_or(f64::NAN);
            m.t.push(cell(ct));
            m.xi.push(cell(cx));
            m.xi_dot.push(cell(cv));
        }
        if m.t.len() < 2 {
            return Err("fewer than two samples".into());
        }
        Ok(m)
    }
}

/// The empty tank of the SPEC's rig driven by the measured mass motion, with dry friction
/// `k_df` [N m] ([`EmptyTank::spheric9`], [`MassMotion::spheric9`], [`EmptyTank::roll`]):
/// samples `(t [s], phi [deg])` every millisecond to `t_end` [s].
pub fn independent_empty_tank(t_end: f64, k_df: f64) -> Vec<(f64, f64)> {
    independent_empty_tank_with(t_end, k_df, EmptyTank::spheric9().b_phi)
}

/// [`independent_empty_tank`] with the linear damping `b_phi` [N m s/rad] too.
pub fn independent_empty_tank_with(t_end: f64, k_df: f64, b_phi: f64) -> Vec<(f64, f64)> {
    EmptyTank { k_df, b_phi, ..EmptyTank::spheric9() }.roll(&MassMotion::spheric9(), t_end)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without a drive and without friction the rig is a damped pendulum (S_G < 0): a
    /// tank started at rest stays at rest; with the measured drive it rolls up to tens of
    /// degrees within 30 s, less with more friction, and sticks exactly when the friction
    /// outweighs every other moment.
    #[test]
    fn the_rig_rests_undriven_and_rolls_less_with_more_friction() {
        let still = MassMotion { t: vec![0.0, 1.0, 2.0], xi: vec![0.0; 3], xi_dot: vec![0.0; 3] };
        assert!(EmptyTank::spheric9().roll(&still, 2.0).iter().all(|p| p.1 == 0.0));
        let motion = MassMotion::spheric9();
        let max = |k_df: f64| EmptyTank { k_df, ..EmptyTank::spheric9() }.roll(&motion, 10.0).iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
        let (a, b) = (max(0.0), max(0.54));
        assert!(a > b && b > 1.0, "{a} {b}");
        // A friction above the largest drive moment, m g |xi| <= 4.978 * 9.81 * 0.1 N m.
        assert_eq!(max(10.0), 0.0);
    }
}
