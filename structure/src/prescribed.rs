//! A prescribed roll motion in the structure slot: the tank held at an angle, rolled
//! as a sinusoid, or moved along a table phi(t).
//!
//! Outputs `phi`, `phi_dot`, `phi_ddot`; input `Q_fluid` (recorded, not acted upon);
//! local `work_fluid`, the work of the recorded `Q_fluid` on the prescribed roll.
//!
//! A table is differentiated by local quadratic least squares (a Savitzky-Golay
//! filter on the raw samples): at each sample a parabola is fitted to the samples
//! within +-`half_window` seconds, and its value, slope and curvature give phi, phi'
//! and phi''. Between samples the three are interpolated linearly. This smooths the
//! measurement noise that plain finite differences would amplify into phi''.

use slosh_coupler::interface::{PHI, PHI_DDOT, PHI_DOT, Q_FLUID, WORK_FLUID};
use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

/// The prescribed law.
#[derive(Clone, Debug)]
pub enum PrescribedMotion {
    /// Held at `phi` \[rad\].
    Fixed {
        /// Angle \[rad\].
        phi: f64,
    },
    /// `phi = amplitude * r(t) * sin(2 pi t / period + phase)`, with the smooth ramp
    /// `r = (1 - cos(pi t / ramp)) / 2` for `t < ramp`, then 1.
    Sinusoid {
        /// Amplitude \[rad\].
        amplitude: f64,
        /// Period \[s\].
        period: f64,
        /// Phase \[rad\].
        phase: f64,
        /// Ramp time \[s\].
        ramp: f64,
    },
    /// Smoothed samples: times and phi, phi', phi'' at each.
    Table {
        /// Sample times \[s\].
        t: Vec<f64>,
        /// phi, phi', phi'' per sample.
        k: Vec<[f64; 3]>,
    },
}

impl PrescribedMotion {
    /// A table law from raw samples `phi(t)` \[rad\], differentiated by local quadratic
    /// least squares over +-`half_window` seconds.
    pub fn from_samples(t: Vec<f64>, phi: &[f64], half_window: f64) -> Result<Self, String> {
        let k = crate::local_quadratic_fit(&t, phi, half_window).map_err(|e| e.to_string())?;
        Ok(Self::Table { t, k })
    }

    /// (phi, phi', phi'') at time t.
    pub fn at(&self, t: f64) -> [f64; 3] {
        match self {
            Self::Fixed { phi } => [*phi, 0.0, 0.0],
            Self::Sinusoid { amplitude, period, phase, ramp } => {
                let w = 2.0 * std::f64::consts::PI / period;
                let (s, c) = (w * t + phase).sin_cos();
                let (r, dr, ddr) = if *ramp > 0.0 && t < *ramp {
                    let a = std::f64::consts::PI / ramp;
                    let tt = t.max(0.0);
                    (0.5 * (1.0 - (a * tt).cos()), 0.5 * a * (a * tt).sin(), 0.5 * a * a * (a * tt).cos())
                } else {
                    (1.0, 0.0, 0.0)
                };
                let (f, df, ddf) = (s, w * c, -w * w * s);
                [amplitude * r * f, amplitude * (dr * f + r * df), amplitude * (ddr * f + 2.0 * dr * df + r * ddf)]
            }
            Self::Table { t: ts, k } => {
                if t <= ts[0] {
                    return [k[0][0], 0.0, 0.0];
                }
                let n = ts.len();
                if t >= ts[n - 1] {
                    return [k[n - 1][0], 0.0, 0.0];
                }
                let i = ts.partition_point(|&x| x <= t) - 1;
                let f = (t - ts[i]) / (ts[i + 1] - ts[i]);
                let mut o = [0.0; 3];
                for q in 0..3 {
                    o[q] = k[i][q] + f * (k[i + 1][q] - k[i][q]);
                }
                o
            }
        }
    }
}

/// The prescribed roll as a component.
#[derive(Clone, Debug)]
pub struct PrescribedRoll {
    name: String,
    motion: PrescribedMotion,
    variables: Vec<Variable>,
    t: f64,
    q: f64,
    work: f64,
}

#[derive(Clone, Copy)]
struct Saved {
    t: f64,
    q: f64,
    work: f64,
}

impl PrescribedRoll {
    /// The component for `motion`.
    pub fn new(name: &str, motion: PrescribedMotion) -> Self {
        let variables = vec![
            Q_FLUID.variable(0, Causality::Input, "moment of the liquid (recorded only)"),
            PHI.variable(1, Causality::Output, "prescribed roll angle"),
            PHI_DOT.variable(2, Causality::Output, "prescribed roll rate"),
            PHI_DDOT.variable(3, Causality::Output, "prescribed roll acceleration"),
            WORK_FLUID.variable(4, Causality::Local, "work of the recorded Q_fluid on the roll"),
        ];
        Self { name: name.into(), motion, variables, t: 0.0, q: 0.0, work: 0.0 }
    }
}

impl Component for PrescribedRoll {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if vr != 0 {
            return Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "is not settable".into() });
        }
        if !value.is_finite() {
            return Err(ComponentError::Failed { component: self.name.clone(), message: format!("input Q_fluid = {value} is not finite") });
        }
        self.q = value;
        Ok(())
    }
    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        let k = self.motion.at(self.t);
        Ok(match vr {
            0 => self.q,
            1..=3 => k[vr as usize - 1],
            4 => self.work,
            _ => return Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "does not exist".into() }),
        })
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        self.t = start_time;
        Ok(())
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        // Work of the held moment over the step, trapezoidal in phi'.
        let w0 = self.motion.at(t)[1];
        let w1 = self.motion.at(t + dt)[1];
        self.work += self.q * 0.5 * (w0 + w1) * dt;
        self.t = t + dt;
        Ok(())
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        Ok(SavedState::new(Saved { t: self.t, q: self.q, work: self.work }))
    }
    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        let s = state
            .downcast_ref::<Saved>()
            .ok_or_else(|| ComponentError::Failed { component: self.name.clone(), message: "restore_state: not a state of this component".into() })?;
        self.t = s.t;
        self.q = s.q;
        self.work = s.work;
        Ok(())
    }
    /// A version byte, then the time, the held moment and the recorded work as
    /// little-endian f64 (the law itself is the case's, rebuilt from it).
    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        let s = state
            .downcast_ref::<Saved>()
            .ok_or_else(|| ComponentError::Failed { component: self.name.clone(), message: "serialize_state: not a state of this component".into() })?;
        let mut b = Vec::with_capacity(25);
        b.push(STATE_VERSION);
        for x in [s.t, s.q, s.work] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        Ok(b)
    }
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        if bytes.len() != 25 || bytes[0] != STATE_VERSION {
            return Err(ComponentError::Failed {
                component: self.name.clone(),
                message: format!("deserialize_state: expected a version {STATE_VERSION} state of 25 bytes, got {} bytes (version {:?})", bytes.len(), bytes.first()),
            });
        }
        let f = |k: usize| f64::from_le_bytes(bytes[1 + 8 * k..9 + 8 * k].try_into().expect("8 bytes"));
        Ok(SavedState::new(Saved { t: f(0), q: f(1), work: f(2) }))
    }
}

/// Version of [`PrescribedRoll`]'s serialised state.
const STATE_VERSION: u8 = 1;

#[cfg(test)]
mod tests {
    use super::*;

    /// A checkpoint's bytes bring back the time, the held moment and the recorded work, so
    /// a resumed run goes on exactly; bytes of another length or version are refused.
    #[test]
    fn serialised_state_round_trips_and_bad_bytes_are_refused() {
        let m = PrescribedMotion::Sinusoid { amplitude: 0.1, period: 1.9, phase: 0.3, ramp: 1.0 };
        let mut a = PrescribedRoll::new("s", m.clone());
        a.initialize(0.0).unwrap();
        a.set_real(0, 1.5).unwrap();
        a.do_step(0.0, 0.1).unwrap();
        let st = a.save_state().unwrap();
        let bytes = a.serialize_state(&st).unwrap();
        let mut b = PrescribedRoll::new("s", m);
        let back = b.deserialize_state(&bytes).unwrap();
        b.restore_state(&back).unwrap();
        for vr in 0..5 {
            assert_eq!(a.get_real(vr).unwrap().to_bits(), b.get_real(vr).unwrap().to_bits(), "value reference {vr}");
        }
        assert!(a.get_real(4).unwrap() != 0.0);
        let e = b.deserialize_state(&bytes[..24]).unwrap_err().to_string();
        assert!(e.contains("25 bytes") && e.contains("24 bytes"), "{e}");
        let mut other = bytes.clone();
        other[0] = 9;
        assert!(b.deserialize_state(&other).is_err());
    }

    #[test]
    fn sinusoid_derivatives_match_finite_differences() {
        let m = PrescribedMotion::Sinusoid { amplitude: 0.1, period: 1.9, phase: 0.3, ramp: 1.0 };
        for t in [0.2, 0.7, 1.5, 3.0] {
            let e = 1e-5;
            let (a, b, c) = (m.at(t - e), m.at(t), m.at(t + e));
            assert!(((c[0] - a[0]) / (2.0 * e) - b[1]).abs() < 1e-6);
            assert!(((c[1] - a[1]) / (2.0 * e) - b[2]).abs() < 1e-5);
        }
    }

    #[test]
    fn table_recovers_a_smooth_signal_and_its_derivatives() {
        // phi = 0.1 sin(3 t) sampled at 1 kHz with +-1e-4 rad of deterministic noise.
        let t: Vec<f64> = (0..4000).map(|i| i as f64 * 1e-3).collect();
        let phi: Vec<f64> = t.iter().enumerate().map(|(i, &x)| 0.1 * (3.0 * x).sin() + 1e-4 * if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
        let m = PrescribedMotion::from_samples(t, &phi, 0.05).unwrap();
        for x in [0.5, 1.2345, 2.5] {
            let k = m.at(x);
            assert!((k[0] - 0.1 * (3.0f64 * x).sin()).abs() < 2e-4, "phi at {x}");
            assert!((k[1] - 0.3 * (3.0f64 * x).cos()).abs() < 3e-3, "phi' at {x}");
            assert!((k[2] + 0.9 * (3.0f64 * x).sin()).abs() < 2e-2, "phi'' at {x}: {} vs {}", k[2], -0.9 * (3.0f64 * x).sin());
        }
    }
}
