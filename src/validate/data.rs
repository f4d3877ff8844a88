//! The benchmark's data (`cases/data/spheric9.json`) and the SPH samples stored as data
//! (`cases/data/validation/`): their format, reading them and storing a study's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::record::Column;
use crate::run::Summary;
use super::jobs::sample_dir;
use super::merge::figures_of_run;
use super::plan::Plan;

/// The benchmark's data file, relative to the `cases/` folder (embedded in the program by
/// [`slosh_spheric9`], whose one typed value every default, preset and study reads).
pub const BENCHMARK_DATA: &str = "data/spheric9.json";

pub use slosh_spheric9::{LiquidData, Spheric9 as BenchmarkData};

/// The encoder's step [deg] (benchmark document): a uniform quantisation error.
pub const ENCODER_STEP_DEG: f64 = 0.018;

/// The fill's standard uncertainty [m]: 92 +- 1 mm (the document's videos say h93).
pub const FILL_U_M: f64 = 0.001;

/// Figures of a sample taken from a stored result instead of a run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Stored {
    /// Max |phi| over 0-20 and 0-30 s [deg].
    pub max_deg: [Option<f64>; 2],
    /// RMS against the measured water roll over 0-20 and 0-30 s [deg].
    pub rms_deg: [Option<f64>; 2],
    /// Phase lags behind the measured roll over 0-10, 10-20, 20-30 s [s].
    #[serde(default)]
    pub lag_s: [Option<f64>; 3],
    /// Where the figures come from.
    pub source: String,
}

/// The folder of the stored samples, relative to the `cases/` folder: one JSON file a
/// sample ([`StoredSample`]), under a folder per drive (`recorded/`, `estimated/`).
pub const STORED_DIR: &str = "data/validation";

/// The figures of a stored sample, by the names of [`QUANTITIES`].
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct StoredFigures {
    /// Max |phi| over 0-20 s [deg].
    pub max_0_20: Option<f64>,
    /// Max |phi| over 0-30 s [deg].
    pub max_0_30: Option<f64>,
    /// RMS against the measured water roll over 0-20 s [deg].
    #[serde(default)]
    pub rms_0_20: Option<f64>,
    /// RMS against the measured water roll over 0-30 s [deg].
    pub rms_0_30: Option<f64>,
    /// Phase lag over 0-10 s [s].
    #[serde(default)]
    pub lag_0_10: Option<f64>,
    /// Phase lag over 10-20 s [s].
    #[serde(default)]
    pub lag_10_20: Option<f64>,
    /// Phase lag over 20-30 s [s].
    #[serde(default)]
    pub lag_20_30: Option<f64>,
}

/// The roll at a few times of a stored run, for re-running its start and checking that
/// the solver still gives the same numbers.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Fingerprint {
    /// Times [s] (rows of the run's `timeseries.csv`).
    pub t_s: Vec<f64>,
    /// The roll angle at those times [rad].
    pub phi_rad: Vec<f64>,
}

/// A stored sample: a run made earlier (hours of SPH), kept as data with what it was.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StoredSample {
    /// The sample's id in the study's plan.
    pub id: String,
    /// `recorded` or `estimated`.
    pub drive: String,
    /// The case file, relative to the `cases/` folder.
    pub case: PathBuf,
    /// The overrides it ran with (the plan's, which must match for the figures to be used).
    pub overrides: Vec<String>,
    /// The code's commit it ran at, when known.
    pub commit: Option<String>,
    /// Where the run and its figures are recorded.
    pub source: String,
    /// The figures.
    pub figures: StoredFigures,
    /// The run's `summary.json`, when it was kept.
    #[serde(default)]
    pub summary: Option<Summary>,
    /// The roll at a few early times, when kept.
    #[serde(default)]
    pub fingerprint: Option<Fingerprint>,
}

impl StoredSample {
    /// Reads every stored sample of a drive from `cases/data/validation/<drive>/`.
    pub fn load_all(cases: &Path, drive: &str) -> Result<Vec<StoredSample>> {
        let dir = cases.join(STORED_DIR).join(drive);
        let mut out = Vec::new();
        let Ok(entries) = std::fs::read_dir(&dir) else { return Ok(out) };
        let mut files: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "json")).collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).with_context(|| format!("cannot read `{}`", f.display()))?;
            let st: StoredSample = serde_json::from_str(&text).map_err(|e| anyhow!("stored sample `{}`: {e}", f.display()))?;
            if st.drive != drive {
                bail!("stored sample `{}`: its drive is `{}`, its folder's `{drive}`", f.display(), st.drive);
            }
            out.push(st);
        }
        Ok(out)
    }

    /// The figures as a sample's [`Stored`].
    pub fn stored(&self) -> Stored {
        let f = &self.figures;
        Stored { max_deg: [f.max_0_20, f.max_0_30], rms_deg: [f.rms_0_20, f.rms_0_30], lag_s: [f.lag_0_10, f.lag_10_20, f.lag_20_30], source: self.source.clone() }
    }
}

/// The times of a stored sample's fingerprint [s]: its roll over the first second (the test re-runs it).
pub const FINGERPRINT_TIMES: [f64; 4] = [0.25, 0.5, 0.75, 1.0];

/// Stores the completed SPH samples of a merged study `dir` as data in
/// `cases/data/validation/<drive>/<id>.json` ([`StoredSample`]): the case, the
/// overrides, the commit (`git describe --always --dirty` where git answers), the run's
/// `summary.json`, its figures and its roll at [`FINGERPRINT_TIMES`]. Returns the ids.
pub fn store_samples(dir: &Path, cases: &Path, source: &str) -> Result<Vec<String>> {
    let pf = dir.join("plan.json");
    let plan: Plan = serde_json::from_str(&std::fs::read_to_string(&pf).with_context(|| format!("cannot read `{}`", pf.display()))?).map_err(|e| anyhow!("`{}`: {e}", pf.display()))?;
    let rec = crate::record::read_columns(&plan.record, &["t_s", "roll_water_deg"]).with_context(|| format!("the record `{}`", plan.record.display()))?;
    let rolls = measured_rolls(&plan.record, crate::reference::RollHistory { t: rec[0].clone(), phi_deg: rec[1].clone() });
    let commit = Command::new("git").args(["describe", "--always", "--dirty"]).output().ok().filter(|o| o.status.success()).map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let folder = cases.join(STORED_DIR).join(&plan.drive);
    std::fs::create_dir_all(&folder).with_context(|| format!("cannot create `{}`", folder.display()))?;
    let mut ids = Vec::new();
    for smp in plan.samples.iter().filter(|s| s.model.starts_with("sph")) {
        let sd = sample_dir(dir, &smp.id);
        let Some((figures, _)) = figures_of_run(&sd, &smp.liquid, &rolls) else { continue };
        let summary = Summary::read(&sd.join("summary.json"))?;
        let c = crate::record::read_columns(&sd.join("timeseries.csv"), &[Column::Time.name(), Column::Phi.name()])?;
        let mut fp = Fingerprint { t_s: vec![], phi_rad: vec![] };
        for t in FINGERPRINT_TIMES {
            if let Some(i) = c[0].iter().position(|x| (x - t).abs() < 1e-9) {
                fp.t_s.push(c[0][i]);
                fp.phi_rad.push(c[1][i]);
            }
        }
        let st = StoredSample {
            id: smp.id.clone(),
            drive: plan.drive.clone(),
            case: PathBuf::from(smp.case.file_name().unwrap_or_default()),
            overrides: smp.overrides.clone(),
            commit: commit.clone(),
            source: source.to_string(),
            figures,
            summary: Some(summary),
            fingerprint: (!fp.t_s.is_empty()).then_some(fp),
        };
        let f = folder.join(format!("{}.json", smp.id));
        std::fs::write(&f, serde_json::to_string_pretty(&st)? + "\n").with_context(|| format!("cannot write `{}`", f.display()))?;
        ids.push(smp.id.clone());
    }
    Ok(ids)
}

/// The measured rolls by liquid: water from the record, oil and glycerin from their
/// 0-16 s record beside it (when it is there).
pub(super) fn measured_rolls(record: &Path, water: crate::reference::RollHistory) -> BTreeMap<String, crate::reference::RollHistory> {
    let mut m = BTreeMap::new();
    m.insert("water".to_string(), water);
    let og = record.with_file_name(Path::new(crate::drive::RECORD_OIL_GLYCERIN).file_name().unwrap_or_default());
    for l in ["oil", "glycerin"] {
        if let Ok(mut c) = crate::record::read_columns(&og, &["t_s", &format!("roll_{l}_deg")]) {
            let phi = c.pop().unwrap_or_default();
            let t = c.pop().unwrap_or_default();
            m.insert(l.to_string(), crate::reference::RollHistory { t, phi_deg: phi });
        }
    }
    m
}
