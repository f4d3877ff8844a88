//! The drive of the liquid runs: the mean period at which each run's mass was driven,
//! estimated from its measured roll over the first 16 s only.
//!
//! The record holds one mass motion, that of the empty run, and the empty tank's roll
//! follows it. A forced roll locks to its drive, so a liquid run's roll over a window
//! has the period of its own drive there. The estimate therefore scales the record's
//! mean drive period `T_rec` by the ratio of the liquid's roll period to the empty
//! roll's over the same window: `T = T_rec * T_liquid(w) / T_empty(w)`. The window
//! 4-16 s leaves out the first cycle, the start from rest; the 0-16 s window and the
//! period the record's file name gives (`T1-94`: 1.94 s) are the other two estimators,
//! and half their spread about the estimate is its standard uncertainty. The 16-31.5 s
//! of the oil and glycerin records are held back, so nothing after 16 s enters.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::reference::{mean_period, upcrossings};

/// The window of the estimate [s].
pub const WINDOW: (f64, f64) = (4.0, 16.0);
/// The second estimator's window [s].
pub const WINDOW_FULL: (f64, f64) = (0.0, 16.0);
/// The end of what the estimate may read [s]: the oil and glycerin records are given to
/// 16 s, the rest held back to judge predictions.
pub const ESTIMATE_END: f64 = 16.0;

/// The measured record of the benchmark, relative to the `cases/` folder.
pub const RECORD: &str = "data/spheric9_T1-94_A100mm.csv";
/// The oil and glycerin rolls of 0-16 s, relative to the `cases/` folder.
pub const RECORD_OIL_GLYCERIN: &str = "data/spheric9_oil_glycerin_0-16s.csv";

/// One estimator of a drive period.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Estimator {
    /// What it is.
    pub name: String,
    /// Its period [s].
    pub period_s: f64,
}

/// A liquid run's estimated drive.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DriveEstimate {
    /// The liquid.
    pub liquid: String,
    /// The estimate: the mean period to play the recorded mass motion at [s].
    pub period_s: f64,
    /// Its standard uncertainty [s].
    pub u_s: f64,
    /// The recorded mass motion's own mean period [s].
    pub record_period_s: f64,
    /// Every estimator, the estimate first.
    pub estimators: Vec<Estimator>,
}

/// The period the record's file name states, `T1-94` for 1.94 s, if it has one.
pub fn named_period(file: &Path) -> Option<f64> {
    let name = file.file_stem()?.to_str()?;
    let i = name.find("_T")? + 2;
    let rest = &name[i..];
    let end = rest.find('_').unwrap_or(rest.len());
    rest[..end].replace('-', ".").parse::<f64>().ok().filter(|p| p.is_finite() && *p > 0.0)
}

fn column(path: &Path, name: &str) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut c = slosh_structure::read_csv_columns(path, &["t_s", name]).with_context(|| format!("the drive estimate reads `{}`", path.display()))?;
    let y = c.pop().unwrap_or_default();
    let t = c.pop().unwrap_or_default();
    let n = t.partition_point(|t| *t <= ESTIMATE_END + 1e-9);
    Ok((t[..n].to_vec(), y[..n].to_vec()))
}

/// Where a liquid's measured roll is: the file and its column.
pub fn measured_roll(cases: &Path, liquid: &str) -> Result<(PathBuf, String)> {
    match liquid {
        "water" => Ok((cases.join(RECORD), "roll_water_deg".into())),
        "oil" | "glycerin" => Ok((cases.join(RECORD_OIL_GLYCERIN), format!("roll_{liquid}_deg"))),
        _ => bail!("no measured roll for the liquid `{liquid}` (known: water, oil, glycerin)"),
    }
}

/// Estimates the drive of a liquid's run from the records in `cases/data/`.
pub fn estimate(cases: &Path, liquid: &str) -> Result<DriveEstimate> {
    let record = cases.join(RECORD);
    let xi = slosh_structure::read_csv_columns(&record, &["t_s", "xi_m"]).with_context(|| format!("the drive estimate reads `{}`", record.display()))?;
    let t_rec = slosh_structure::mean_upcrossing_period(&xi[0], &xi[1]).ok_or_else(|| anyhow!("`{}`: the mass motion has no period", record.display()))?;
    let (te, ye) = column(&record, "roll_empty_deg")?;
    let (file, col) = measured_roll(cases, liquid)?;
    let (tl, yl) = column(&file, &col)?;
    let (ce, cl) = (upcrossings(&te, &ye), upcrossings(&tl, &yl));
    let ratio = |w: (f64, f64)| -> Result<f64> {
        let pe = mean_period(&ce, w.0, w.1).ok_or_else(|| anyhow!("the empty roll has fewer than two up-crossings in {}-{} s", w.0, w.1))?;
        let pl = mean_period(&cl, w.0, w.1).ok_or_else(|| anyhow!("the {liquid} roll has fewer than two up-crossings in {}-{} s", w.0, w.1))?;
        Ok(t_rec * pl / pe)
    };
    let main = ratio(WINDOW)?;
    let mut estimators = vec![
        Estimator { name: format!("roll period ratio to the empty roll, {}-{} s", WINDOW.0, WINDOW.1), period_s: main },
        Estimator { name: format!("roll period ratio to the empty roll, {}-{} s", WINDOW_FULL.0, WINDOW_FULL.1), period_s: ratio(WINDOW_FULL)? },
    ];
    if let Some(p) = named_period(&record) {
        estimators.push(Estimator { name: "the record's file name".into(), period_s: p });
    }
    let (lo, hi) = estimators.iter().fold((main, main), |(a, b), e| (a.min(e.period_s), b.max(e.period_s)));
    Ok(DriveEstimate { liquid: liquid.to_string(), period_s: main, u_s: 0.5 * (hi - lo), record_period_s: t_rec, estimators })
}

/// The estimate rounded as the shipped cases carry it (0.1 ms).
pub fn rounded(period_s: f64) -> f64 {
    (period_s * 1e4).round() / 1e4
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_name_states_its_period() {
        assert_eq!(named_period(Path::new("cases/data/spheric9_T1-94_A100mm.csv")), Some(1.94));
        assert_eq!(named_period(Path::new("x_T2-5.csv")), Some(2.5));
        assert_eq!(named_period(Path::new("record.csv")), None);
    }
}
