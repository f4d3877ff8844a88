//! Laws that move the mass along the rail: `xi(t)`, `xi'(t)`, `xi''(t)`.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use crate::error::{check_param, StructureError};

/// Position, velocity and acceleration of the moving mass along the rail.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MassState {
    /// Position along the rail from O \[m\], positive to the right (tank frame).
    pub xi: f64,
    /// Velocity [m/s].
    pub xi_dot: f64,
    /// Acceleration [m/s^2].
    pub xi_ddot: f64,
}

/// A prescribed motion of the mass along the rail.
pub trait MassMotion: Send + Sync + std::fmt::Debug {
    /// The mass's state at time `t` \[s\].
    fn at(&self, t: f64) -> MassState;
}

/// The mass held at a fixed position.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Still {
    /// The fixed position \[m\].
    pub xi: f64,
}

impl MassMotion for Still {
    fn at(&self, _t: f64) -> MassState {
        MassState { xi: self.xi, xi_dot: 0.0, xi_ddot: 0.0 }
    }
}

/// `xi(t) = r(t) A sin(2 pi t / T + phase)`, with an optional smooth ramp
/// `r(t) = (1 - cos(pi t / t_r)) / 2` for `t < t_r` (1 afterwards), differentiated exactly.
///
/// A negative amplitude starts the mass towards -x, as the measured law does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    amplitude: f64,
    omega: f64,
    phase: f64,
    ramp: f64,
}

impl Sinusoid {
    /// A sinusoid of `amplitude` \[m\] and `period` \[s\], phase \[rad\], ramp time \[s\] (0: none).
    pub fn new(amplitude: f64, period: f64, phase: f64, ramp: f64) -> Result<Self, StructureError> {
        check_param("amplitude", amplitude, true, "")?;
        check_param("period", period, period > 0.0, "must be positive")?;
        check_param("phase", phase, true, "")?;
        check_param("ramp", ramp, ramp >= 0.0, "must not be negative")?;
        Ok(Self { amplitude, omega: 2.0 * PI / period, phase, ramp })
    }
}

impl MassMotion for Sinusoid {
    fn at(&self, t: f64) -> MassState {
        let w = self.omega;
        let a = self.amplitude;
        let th = w * t + self.phase;
        let (s0, s1, s2) = (a * th.sin(), a * w * th.cos(), -a * w * w * th.sin());
        let (r0, r1, r2) = if self.ramp > 0.0 && t < self.ramp {
            let k = PI / self.ramp;
            let t = t.max(0.0);
            (0.5 * (1.0 - (k * t).cos()), 0.5 * k * (k * t).sin(), 0.5 * k * k * (k * t).cos())
        } else {
            (1.0, 0.0, 0.0)
        };
        MassState { xi: r0 * s0, xi_dot: r1 * s0 + r0 * s1, xi_ddot: r2 * s0 + 2.0 * r1 * s1 + r0 * s2 }
    }
}

/// Names of the columns of a mass-motion table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableColumns {
    /// Time \[s\].
    pub t: String,
    /// Position \[m\].
    pub xi: String,
    /// Velocity [m/s].
    pub xi_dot: String,
    /// Acceleration [m/s^2].
    pub xi_ddot: String,
}

impl Default for TableColumns {
    /// The columns of the measured SPHERIC record shipped in `cases/data/`.
    fn default() -> Self {
        Self {
            t: "t_s".into(),
            xi: "xi_m".into(),
            xi_dot: "dxi_dt_m_s".into(),
            xi_ddot: "d2xi_dt2_m_s2".into(),
        }
    }
}

/// A tabulated mass motion (for instance the measured record), interpolated.
///
/// Position and velocity use cubic Hermite interpolation (each with its tabulated
/// derivative), the acceleration is linear. Before the first row the first row holds;
/// after the last row the mass stays at its last position, at rest.
#[derive(Clone, Debug)]
pub struct Tabulated {
    t: Vec<f64>,
    xi: Vec<f64>,
    xi_dot: Vec<f64>,
    xi_ddot: Vec<f64>,
    /// Rows per second on average, for a first guess of a time's row.
    rate: f64,
}

impl Tabulated {
    /// A table from columns; `t` must be strictly increasing.
    pub fn from_columns(t: Vec<f64>, xi: Vec<f64>, xi_dot: Vec<f64>, xi_ddot: Vec<f64>) -> Result<Self, StructureError> {
        let n = t.len();
        if n < 2 || xi.len() != n || xi_dot.len() != n || xi_ddot.len() != n {
            return Err(StructureError::InvalidStep(format!(
                "a mass-motion table needs at least two rows and columns of equal length (got {n})"
            )));
        }
        for i in 1..n {
            if !(t[i] > t[i - 1]) {
                return Err(StructureError::Table {
                    path: PathBuf::from("<memory>"),
                    line: i as u64 + 2,
                    message: format!("time {} is not after the previous time {}", t[i], t[i - 1]),
                });
            }
        }
        let rate = (n - 1) as f64 / (t[n - 1] - t[0]);
        Ok(Self { t, xi, xi_dot, xi_ddot, rate })
    }

    /// The index `i` of the interval `[t_i, t_{i+1})` holding `t` (`t_0 < t < t_{n-1}`):
    /// the row a uniform spacing predicts when it holds `t` (a measured record's rows
    /// are evenly spaced), else a binary search; the same index either way.
    fn interval(&self, t: f64) -> usize {
        let last = self.t.len() - 2;
        let guess = (((t - self.t[0]) * self.rate) as usize).min(last);
        for i in [guess, guess.saturating_sub(1), (guess + 1).min(last)] {
            if self.t[i] <= t && t < self.t[i + 1] {
                return i;
            }
        }
        self.t.partition_point(|&ti| ti <= t) - 1
    }

    /// Reads a comma-separated table with a header row, taking the named columns.
    ///
    /// Errors name the file and line of the first bad row: a missing column, a value
    /// that is not a finite number, or a time that does not increase.
    pub fn from_csv(path: &Path, columns: &TableColumns) -> Result<Self, StructureError> {
        let cols = [columns.t.as_str(), &columns.xi, &columns.xi_dot, &columns.xi_ddot];
        let data = read_csv_columns(path, &cols)?;
        let mut it = data.into_iter();
        let (t, xi, xd, xdd) = (it.next().unwrap(), it.next().unwrap(), it.next().unwrap(), it.next().unwrap());
        Self::from_columns(t, xi, xd, xdd).map_err(|e| match e {
            StructureError::Table { line, message, .. } => StructureError::Table { path: path.to_path_buf(), line, message },
            StructureError::InvalidStep(m) => StructureError::Table { path: path.to_path_buf(), line: 1, message: m },
            other => other,
        })
    }

    /// The first and last tabulated times.
    pub fn time_range(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }

    /// The mean period of the tabulated motion [s]: the mean interval between the
    /// up-crossings of `xi` through zero ([`mean_upcrossing_period`]); `None` with
    /// fewer than two up-crossings.
    pub fn mean_period(&self) -> Option<f64> {
        mean_upcrossing_period(&self.t, &self.xi)
    }

    /// The same motion played at the mean period `period` [s]: time is stretched about
    /// the first tabulated time by `s = period / T`, `T` the table's own mean period
    /// ([`Tabulated::mean_period`]), the shape kept, the velocity divided by `s` and the
    /// acceleration by `s^2`, so that the interpolant is the original one in stretched
    /// time (exactly: the Hermite slopes `h xi'` do not change).
    ///
    /// Errors: `period` not finite and positive, or a table with fewer than two
    /// up-crossings of `xi` through zero (no period to rescale).
    pub fn played_at_period(mut self, period: f64) -> Result<Self, StructureError> {
        check_param("period", period, period > 0.0, "must be positive")?;
        let own = self.mean_period().ok_or_else(|| {
            StructureError::InvalidStep("the mass-motion table has fewer than two up-crossings of xi through zero: it has no period to play at another".into())
        })?;
        let s = period / own;
        let t0 = self.t[0];
        for t in &mut self.t {
            *t = t0 + (*t - t0) * s;
        }
        for v in &mut self.xi_dot {
            *v /= s;
        }
        for a in &mut self.xi_ddot {
            *a /= s * s;
        }
        self.rate /= s;
        Ok(self)
    }
}

/// The times at which `y` crosses zero upwards (from `< 0` to `>= 0`), linearly
/// interpolated between samples.
pub fn upcrossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    upcrossings_with_hysteresis(t, y, 0.0)
}

/// As [`upcrossings`], but after one up-crossing the next counts only once `y` has been
/// below `-hysteresis` (a quantised signal's noise about zero is no cycle).
pub fn upcrossings_with_hysteresis(t: &[f64], y: &[f64], hysteresis: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut armed = false;
    for i in 1..t.len().min(y.len()) {
        let (y0, y1) = (y[i - 1], y[i]);
        if y0 < -hysteresis {
            armed = true;
        }
        if armed && y0 < 0.0 && y1 >= 0.0 {
            out.push(t[i - 1] - y0 * (t[i] - t[i - 1]) / (y1 - y0));
            armed = false;
        }
    }
    out
}

/// The mean interval of a list of crossing times, `(last - first) / (n - 1)`; `None` with
/// fewer than two.
pub fn mean_interval(c: &[f64]) -> Option<f64> {
    (c.len() >= 2).then(|| (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64)
}

/// The mean period of `y(t)`: the mean interval of its up-crossings through zero
/// ([`upcrossings`]); `None` with fewer than two.
pub fn mean_upcrossing_period(t: &[f64], y: &[f64]) -> Option<f64> {
    mean_interval(&upcrossings(t, y))
}

/// Reads named columns of a comma-separated file with a header row as finite numbers.
///
/// The first named column is time and must increase strictly. Errors name the file
/// and the line: a missing column, a value that is not a finite number, a time that
/// does not increase, fewer than two rows.
pub fn read_csv_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, StructureError> {
    let file = std::fs::File::open(path).map_err(|source| StructureError::Io { path: path.to_path_buf(), source })?;
    // The header trimmed by the reader; each value trimmed as it is read, into one
    // record reused for every row (trimming whole records would copy each of them).
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::Headers).from_reader(std::io::BufReader::new(file));
    let table_err = |line: u64, message: String| StructureError::Table { path: path.to_path_buf(), line, message };
    let headers = rdr.headers().map_err(|e| table_err(1, e.to_string()))?.clone();
    let mut idx = Vec::with_capacity(names.len());
    for name in names {
        let i = headers.iter().position(|h| h == *name).ok_or_else(|| {
            table_err(1, format!("no column `{name}` (columns: {})", headers.iter().collect::<Vec<_>>().join(", ")))
        })?;
        idx.push(i);
    }
    let mut out = vec![Vec::new(); names.len()];
    let mut rec = csv::StringRecord::new();
    loop {
        let more = rdr.read_record(&mut rec).map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            table_err(line, e.to_string())
        })?;
        if !more {
            break;
        }
        let line = rec.position().map_or(0, |p| p.line());
        for (k, &i) in idx.iter().enumerate() {
            let field = rec.get(i).unwrap_or("").trim();
            let v: f64 = field
                .parse()
                .map_err(|_| table_err(line, format!("column `{}`: `{field}` is not a number", names[k])))?;
            if !v.is_finite() {
                return Err(table_err(line, format!("column `{}`: value {v} is not finite", names[k])));
            }
            out[k].push(v);
        }
        let n = out[0].len();
        if n > 1 && !(out[0][n - 1] > out[0][n - 2]) {
            return Err(table_err(
                line,
                format!("column `{}`: time {} does not increase (previous {})", names[0], out[0][n - 1], out[0][n - 2]),
            ));
        }
    }
    if out[0].len() < 2 {
        return Err(table_err(1, "the table needs at least two data rows".into()));
    }
    Ok(out)
}

/// Cubic Hermite interpolation on [0, 1] with end values and end slopes (already scaled by h).
fn hermite(s: f64, p0: f64, m0: f64, p1: f64, m1: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * p0 + (s3 - 2.0 * s2 + s) * m0 + (-2.0 * s3 + 3.0 * s2) * p1 + (s3 - s2) * m1
}

impl MassMotion for Tabulated {
    fn at(&self, t: f64) -> MassState {
        let n = self.t.len();
        if t <= self.t[0] {
            return MassState { xi: self.xi[0], xi_dot: self.xi_dot[0], xi_ddot: self.xi_ddot[0] };
        }
        if t >= self.t[n - 1] {
            return MassState { xi: self.xi[n - 1], xi_dot: 0.0, xi_ddot: 0.0 };
        }
        // Index of the interval [t_i, t_{i+1}) holding t.
        let i = self.interval(t);
        let h = self.t[i + 1] - self.t[i];
        let s = (t - self.t[i]) / h;
        let xi = hermite(s, self.xi[i], h * self.xi_dot[i], self.xi[i + 1], h * self.xi_dot[i + 1]);
        let xi_dot = hermite(s, self.xi_dot[i], h * self.xi_ddot[i], self.xi_dot[i + 1], h * self.xi_ddot[i + 1]);
        let xi_ddot = self.xi_ddot[i] + s * (self.xi_ddot[i + 1] - self.xi_ddot[i]);
        MassState { xi, xi_dot, xi_ddot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_derivatives_match_finite_differences() {
        let s = Sinusoid::new(-0.1, 1.957, 0.3, 2.0).unwrap();
        for &t in &[0.1, 0.7, 1.5, 1.999, 2.5, 7.3] {
            let h = 1e-5;
            let (a, b, c) = (s.at(t - h), s.at(t), s.at(t + h));
            assert!(((c.xi - a.xi) / (2.0 * h) - b.xi_dot).abs() < 1e-6, "xi' at {t}");
            assert!(((c.xi_dot - a.xi_dot) / (2.0 * h) - b.xi_ddot).abs() < 1e-5, "xi'' at {t}");
        }
        assert_eq!(s.at(0.0).xi, 0.0);
    }

    #[test]
    fn table_reproduces_a_cubic_exactly_and_holds_at_the_ends() {
        // xi = t^3: Hermite on (xi, xi') is exact for cubics, xi' (quadratic) too.
        let t: Vec<f64> = (0..11).map(|i| i as f64 * 0.1).collect();
        let tab = Tabulated::from_columns(
            t.clone(),
            t.iter().map(|t| t.powi(3)).collect(),
            t.iter().map(|t| 3.0 * t * t).collect(),
            t.iter().map(|t| 6.0 * t).collect(),
        )
        .unwrap();
        for &x in &[0.05, 0.333, 0.71, 0.999] {
            let m = tab.at(x);
            assert!((m.xi - x * x * x).abs() < 1e-14);
            assert!((m.xi_dot - 3.0 * x * x).abs() < 1e-14);
            assert!((m.xi_ddot - 6.0 * x).abs() < 1e-13);
        }
        assert_eq!(tab.at(5.0), MassState { xi: 1.0, xi_dot: 0.0, xi_ddot: 0.0 });
        assert_eq!(tab.at(-1.0).xi, 0.0);
    }

    #[test]
    fn interval_is_the_binary_search_s_on_even_and_uneven_tables() {
        // An even 1 kHz record and a table whose spacing grows: the first guess and the
        // binary search must name the same interval for every time, grid points included.
        let even: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-3).collect();
        let uneven: Vec<f64> = (0..300).map(|i| (i as f64).powf(1.7) * 1e-3).collect();
        for t in [even, uneven] {
            let n = t.len();
            let z = vec![0.0; n];
            let tab = Tabulated::from_columns(t.clone(), z.clone(), z.clone(), z).unwrap();
            let (t0, t1) = (t[0], t[n - 1]);
            let mut queries: Vec<f64> = t[1..n - 1].to_vec();
            queries.extend((1..5000).map(|k| t0 + (t1 - t0) * k as f64 / 5000.0));
            for q in queries {
                let expect = t.partition_point(|&ti| ti <= q) - 1;
                assert_eq!(tab.interval(q), expect, "t = {q}");
            }
        }
    }

    #[test]
    fn a_table_played_at_another_period_is_the_same_motion_in_stretched_time() {
        // xi = sin(2 pi t / T): played at T' it must be sin(2 pi t / T') with its
        // derivatives, and its own mean period must be T' (to the interpolation's error).
        let (tp, tq) = (2.0, 1.9);
        let w = 2.0 * PI / tp;
        let t: Vec<f64> = (0..4001).map(|i| i as f64 * 2e-3).collect();
        let tab = Tabulated::from_columns(
            t.clone(),
            t.iter().map(|t| -(w * t).sin()).collect(),
            t.iter().map(|t| -w * (w * t).cos()).collect(),
            t.iter().map(|t| w * w * (w * t).sin()).collect(),
        )
        .unwrap();
        assert!((tab.mean_period().unwrap() - tp).abs() < 1e-9);
        let fast = tab.clone().played_at_period(tq).unwrap();
        let wq = 2.0 * PI / tq;
        assert!((fast.mean_period().unwrap() - tq).abs() < 1e-9);
        assert!((fast.time_range().1 - 8.0 * tq / tp).abs() < 1e-12);
        for &x in &[0.013, 0.7, 3.333, 7.5] {
            let m = fast.at(x);
            assert!((m.xi + (wq * x).sin()).abs() < 1e-9, "xi at {x}");
            assert!((m.xi_dot + wq * (wq * x).cos()).abs() < 1e-8, "xi' at {x}");
            assert!((m.xi_ddot - wq * wq * (wq * x).sin()).abs() < 1e-4, "xi'' at {x} (linear between rows: h^2 w^4 / 8 = 5e-5)");
        }
        // Played at its own period it is the same table.
        let same = tab.clone().played_at_period(tp).unwrap();
        for &x in &[0.1, 4.567] {
            assert!((same.at(x).xi - tab.at(x).xi).abs() < 1e-12);
        }
        assert!(tab.clone().played_at_period(0.0).is_err());
        assert!(tab.clone().played_at_period(f64::NAN).is_err());
        let flat = Tabulated::from_columns(vec![0.0, 1.0], vec![1.0, 1.0], vec![0.0; 2], vec![0.0; 2]).unwrap();
        let e = flat.played_at_period(1.0).unwrap_err().to_string();
        assert!(e.contains("up-crossings"), "{e}");
    }

    #[test]
    fn upcrossings_are_interpolated_between_samples() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [-1.0, 1.0, -1.0, -0.5, 1.5];
        assert_eq!(upcrossings(&t, &y), vec![0.5, 3.25]);
        assert_eq!(mean_upcrossing_period(&t, &y), Some(2.75));
        assert_eq!(mean_upcrossing_period(&t[..2], &y[..2]), None);
    }

    #[test]
    fn non_increasing_time_is_rejected_with_its_line() {
        let dir = std::env::temp_dir().join(format!("slosh-mm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("bad.csv");
        std::fs::write(&p, "t_s,xi_m,dxi_dt_m_s,d2xi_dt2_m_s2\n0,0,0,0\n0.1,0,0,0\n0.1,0,0,0\n").unwrap();
        let e = Tabulated::from_csv(&p, &TableColumns::default()).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("does not increase"), "{e}");
        std::fs::write(&p, "t_s,xi_m,dxi_dt_m_s\n0,0,0\n").unwrap();
        let e = Tabulated::from_csv(&p, &TableColumns::default()).unwrap_err().to_string();
        assert!(e.contains("d2xi_dt2_m_s2"), "{e}");
        std::fs::write(&p, "t_s,xi_m,dxi_dt_m_s,d2xi_dt2_m_s2\n0,0,0,0\n0.1,x,0,0\n").unwrap();
        let e = Tabulated::from_csv(&p, &TableColumns::default()).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("`x` is not a number"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
