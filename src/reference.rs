//! A measured roll history and the figures that compare a run with it.

use anyhow::{Context, Result};

use crate::case::{Case, ReferenceConfig};

/// A roll history in degrees, sampled at increasing times.
#[derive(Clone, Debug)]
pub struct RollHistory {
    /// Times [s].
    pub t: Vec<f64>,
    /// Roll angles [deg].
    pub phi_deg: Vec<f64>,
}

impl RollHistory {
    /// Reads a case's reference.
    pub fn load(case: &Case, r: &ReferenceConfig) -> Result<Self> {
        let mut d = slosh_structure::read_csv_columns(&case.resolve(&r.file), &[&r.time_column, &r.column]).context("reference")?;
        let mut phi = d.pop().unwrap_or_default();
        let t = d.pop().unwrap_or_default();
        if r.unit == "rad" {
            phi.iter_mut().for_each(|p| *p = p.to_degrees());
        }
        Ok(Self { t, phi_deg: phi })
    }

    /// The angle at `t`, linearly interpolated (None outside the record).
    pub fn at(&self, t: f64) -> Option<f64> {
        let n = self.t.len();
        if n == 0 || t < self.t[0] || t > self.t[n - 1] {
            return None;
        }
        let i = self.t.partition_point(|&x| x <= t).clamp(1, n - 1) - 1;
        let s = (t - self.t[i]) / (self.t[i + 1] - self.t[i]);
        Some(self.phi_deg[i] + s * (self.phi_deg[i + 1] - self.phi_deg[i]))
    }

    /// Max |phi| over `t <= t_end` [deg].
    pub fn max_abs(&self, t_end: f64) -> f64 {
        self.t.iter().zip(&self.phi_deg).filter(|(t, _)| **t <= t_end + 1e-9).fold(0.0, |m, (_, p)| m.max(p.abs()))
    }

    /// Max |phi| over `t <= t_end` when the record reaches `t_end`, else `None` (a
    /// record that ends earlier has no maximum over that window).
    pub fn max_abs_within(&self, t_end: f64) -> Option<f64> {
        self.covers(t_end).then(|| self.max_abs(t_end))
    }

    /// Whether the record reaches `t` (within 1 ms, its sampling).
    pub fn covers(&self, t: f64) -> bool {
        self.t.last().is_some_and(|l| *l + 1e-3 >= t)
    }

    /// The up-crossings of the roll through zero ([`upcrossings`]).
    pub fn upcrossings(&self) -> Vec<f64> {
        upcrossings(&self.t, &self.phi_deg)
    }
}

/// How far below zero [deg] a roll must have gone since its last up-crossing for the
/// next one to count: the measured roll is quantised by the encoder's 0.018 deg step,
/// and a roll at rest or barely moving must not count its noise as cycles.
pub const UPCROSSING_HYSTERESIS_DEG: f64 = 0.05;

/// The times at which a roll crosses zero upwards [s], linearly interpolated between
/// the samples on either side; after one, the next counts only once the roll has been
/// below `-UPCROSSING_HYSTERESIS_DEG`.
pub fn upcrossings(t: &[f64], phi_deg: &[f64]) -> Vec<f64> {
    slosh_structure::upcrossings_with_hysteresis(t, phi_deg, UPCROSSING_HYSTERESIS_DEG)
}

/// The mean period of the up-crossings that fall in `[t0, t1]`: `(last - first) / (n - 1)`,
/// `None` with fewer than two.
pub fn mean_period(crossings: &[f64], t0: f64, t1: f64) -> Option<f64> {
    let c: Vec<f64> = crossings.iter().copied().filter(|c| *c >= t0 && *c <= t1).collect();
    slosh_structure::mean_interval(&c)
}

/// The phase-lag windows [s] that summaries and the validation report.
pub const LAG_WINDOWS: [(f64, f64); 3] = [(0.0, 10.0), (10.0, 20.0), (20.0, 30.0)];

/// The mean delay [s] of a run's up-crossings behind the measured ones in `[t0, t1)`:
/// each measured up-crossing in the window is paired with the run's nearest one, which
/// must lie within half a cycle (the measured crossings' mean spacing) of it. Positive:
/// the run is behind. `None` when the run or the record ends before `t1`, or no crossing
/// pairs.
pub fn phase_lag(run: &[f64], run_end: f64, measured: &[f64], measured_end: f64, t0: f64, t1: f64) -> Option<f64> {
    if run_end + 1e-3 < t1 || measured_end + 1e-3 < t1 || measured.len() < 2 {
        return None;
    }
    let half = 0.5 * (measured[measured.len() - 1] - measured[0]) / (measured.len() - 1) as f64;
    let (mut sum, mut n) = (0.0, 0usize);
    for &m in measured.iter().filter(|m| **m >= t0 && **m < t1) {
        let k = run.partition_point(|r| *r < m);
        let near = [k.checked_sub(1), Some(k)].into_iter().flatten().filter_map(|j| run.get(j)).min_by(|a, b| (*a - m).abs().total_cmp(&(*b - m).abs()));
        if let Some(r) = near.filter(|r| (*r - m).abs() < half) {
            sum += r - m;
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// The phase lags of a run against a measured roll over [`LAG_WINDOWS`], in order [s]
/// (`None` where either history ends first).
pub fn phase_lags(run_t: &[f64], run_phi_deg: &[f64], measured: &RollHistory) -> [Option<f64>; 3] {
    let run = upcrossings(run_t, run_phi_deg);
    let meas = measured.upcrossings();
    let (re, me) = (run_t.last().copied().unwrap_or(f64::NEG_INFINITY), measured.t.last().copied().unwrap_or(f64::NEG_INFINITY));
    LAG_WINDOWS.map(|(a, b)| phase_lag(&run, re, &meas, me, a, b))
}

#[cfg(test)]
mod lag_tests {
    use super::*;

    #[test]
    fn a_shifted_sine_lags_by_its_shift_and_noise_does_not_count() {
        let t: Vec<f64> = (0..31001).map(|i| i as f64 * 1e-3).collect();
        let w = 2.0 * std::f64::consts::PI / 1.95;
        let m: Vec<f64> = t.iter().map(|t| 5.0 * (w * t).sin()).collect();
        let d = 0.037;
        let r: Vec<f64> = t.iter().map(|t| 5.0 * (w * (t - d)).sin()).collect();
        let (cm, cr) = (upcrossings(&t, &m), upcrossings(&t, &r));
        for (a, b) in LAG_WINDOWS {
            let lag = phase_lag(&cr, 31.0, &cm, 31.0, a, b).unwrap();
            assert!((lag - d).abs() < 1e-6, "{lag}");
        }
        assert!((mean_period(&cm, 0.0, 31.0).unwrap() - 1.95).abs() < 1e-6);
        // A run that ends at 25 s has no 20-30 s lag; a record that does neither.
        assert_eq!(phase_lag(&cr, 25.0, &cm, 31.0, 20.0, 30.0), None);
        assert_eq!(phase_lag(&cr, 31.0, &cm, 16.0, 10.0, 20.0), None);
        // Quantisation noise about zero is not a cycle.
        let noisy = [0.0, -0.018, 0.0, -0.018, 0.0, -0.3, 0.2];
        let tt: Vec<f64> = (0..noisy.len()).map(|i| i as f64).collect();
        assert_eq!(upcrossings(&tt, &noisy).len(), 1);
    }
}

/// Windowed maxima of |phi| while a run goes: "0-20", "0-30" and "all".
#[derive(Clone, Debug, Default)]
pub struct WindowMaxima {
    /// Over t <= 20 s.
    pub w20: f64,
    /// Over t <= 30 s.
    pub w30: f64,
    /// Over the whole run.
    pub all: f64,
}

impl WindowMaxima {
    /// Takes one sample.
    pub fn push(&mut self, t: f64, phi_deg: f64) {
        let a = phi_deg.abs();
        if t <= 20.0 + 1e-9 {
            self.w20 = self.w20.max(a);
        }
        if t <= 30.0 + 1e-9 {
            self.w30 = self.w30.max(a);
        }
        self.all = self.all.max(a);
    }
}
