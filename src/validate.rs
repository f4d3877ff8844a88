//! `slosh validate spheric9`: an ASME V&V 20 validation of each liquid model against
//! the SPHERIC Test 9 record, with its numerical, input and experimental uncertainties.
//!
//! A study is a list of samples, each an independent `slosh run` of a case with
//! overrides (a resolution, an input moved by its standard uncertainty, the raw mass
//! motion, ...), planned first ([`plan`]), then run in parallel child processes
//! (`--jobs`) or written out as a job array (`--write-jobs`) and merged back later
//! (`--merge`). The merge ([`merge`]) turns the samples into, per liquid, model and
//! quantity: `S`, `u_num` (GCI from three resolutions, [`crate::vv`]), `u_input`
//! (sensitivity coefficients from central differences, the rig's correlations from
//! `slosh identify` on the empty record), `u_D`, `E = S - D`, `u_val` and the verdict.
//! The formulas and their sources: `docs/validation.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::record::Column;
use crate::identify;
use crate::vv::{self, Level};

/// The liquids, in order.
pub const LIQUIDS: [&str; 3] = ["water", "oil", "glycerin"];
/// The models, in order.
pub const MODELS: [&str; 5] = ["linear", "sw", "sph", "sph_nofriction", "sph3d"];

/// The benchmark's data file, relative to the `cases/` folder: the liquids' properties,
/// their viscosities' uncertainties and the measured maxima the record does not hold.
pub const BENCHMARK_DATA: &str = "data/spheric9.json";

/// One liquid of the benchmark's data file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LiquidData {
    /// Density [kg/m^3].
    pub density: f64,
    /// Dynamic viscosity [Pa s].
    pub dynamic_viscosity: f64,
    /// The viscosity's relative standard uncertainty.
    pub viscosity_u_rel: f64,
    /// The measured max |phi| by window (`0-20`, `0-30`) [deg], where the record holds
    /// no history to take it from.
    #[serde(default)]
    pub measured_max_deg: Option<BTreeMap<String, f64>>,
}

/// The benchmark's data file.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BenchmarkData {
    /// Where the figures come from.
    #[serde(rename = "_source")]
    pub source: String,
    /// The liquids by name.
    pub liquids: BTreeMap<String, LiquidData>,
}

impl BenchmarkData {
    /// Reads `cases/data/spheric9.json`.
    pub fn load(cases: &Path) -> Result<Self> {
        let f = cases.join(BENCHMARK_DATA);
        let text = std::fs::read_to_string(&f).with_context(|| format!("cannot read the benchmark data `{}`", f.display()))?;
        serde_json::from_str(&text).map_err(|e| anyhow!("`{}`: {e}", f.display()))
    }

    /// A liquid's data; an unknown liquid is an error naming the known ones.
    pub fn liquid(&self, name: &str) -> Result<&LiquidData> {
        self.liquids.get(name).ok_or_else(|| anyhow!("the benchmark data has no liquid `{name}` (known: {})", self.liquids.keys().cloned().collect::<Vec<_>>().join(", ")))
    }

    /// A liquid's measured maxima over 0-20 and 0-30 s from the data file, if it has them.
    pub fn measured_max(&self, name: &str) -> Option<[f64; 2]> {
        let m = self.liquids.get(name)?.measured_max_deg.as_ref()?;
        Some([*m.get("0-20")?, *m.get("0-30")?])
    }
}

/// The encoder's step [deg] (benchmark document): a uniform quantisation error.
pub const ENCODER_STEP_DEG: f64 = 0.018;
/// The fill's standard uncertainty [m]: 92 +- 1 mm (the document's videos say h93).
pub const FILL_U_M: f64 = 0.001;

/// Whether the 2D SPH (with the wall friction, 12 across) is spot-checked on the input of
/// this role (the cheap models' sample with the same overrides): every input moved one
/// at a time (the fill, the viscosity, each rig group, the fitted rig) except the raw
/// mass motion, an experimental component the shallow water gives.
fn sph_spot_checked(role: &str) -> bool {
    role != "drive_raw"
}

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
    pub summary: Option<serde_json::Value>,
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

/// One independent run of a study.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Sample {
    /// Unique id, also its folder name under `samples/`.
    pub id: String,
    /// `water`, `oil`, `glycerin` or `empty`.
    pub liquid: String,
    /// A model name, or `empty`.
    pub model: String,
    /// What it is for: `nominal`, `res`, `fill+`, `visc-`, `rig0+` (rig group 0),
    /// `rig_fitted`, `drive_raw`, `calibrated`.
    pub role: String,
    /// The representative spacing of a resolution sample.
    pub spacing: Option<f64>,
    /// The case file.
    pub case: PathBuf,
    /// Overrides.
    pub overrides: Vec<String>,
    /// Whether `slosh validate` runs it (the SPH samples only with `--sph run`).
    pub run: bool,
    /// Figures from a stored result, used when the sample has not been run.
    pub stored: Option<Stored>,
    /// The empty-tank sample with the same rig and drive (for the damping indicator).
    pub empty: Option<String>,
    /// `--checkpoint-every` for the job (long SPH runs).
    pub checkpoint_every: Option<f64>,
}

/// The rig's uncertainty from `slosh identify` on the empty record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RigUncertainty {
    /// The groups' keys (`structure.params.I0+structure.params.S_G`).
    pub groups: Vec<String>,
    /// The groups' start values (the document's rig).
    pub start: Vec<Vec<f64>>,
    /// Fitted factors.
    pub fitted_factor: Vec<f64>,
    /// Standard uncertainty of each factor (the 10 %-RMS range).
    pub factor_u: Vec<f64>,
    /// Correlation of the factors.
    pub correlation: Vec<Vec<f64>>,
    /// RMS against the empty record, document rig and fitted [deg].
    pub rms_start_deg: f64,
    /// Fitted.
    pub rms_fitted_deg: f64,
}

/// The water calibration of the fast model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Calibration {
    /// The fitted fill [m].
    pub fill_m: f64,
    /// Its 10 %-RMS range [m].
    pub fill_range_m: Option<f64>,
    /// The friction factor on K_df and B_phi with water aboard.
    pub friction_factor: f64,
    /// Its 10 %-RMS range.
    pub friction_range: Option<f64>,
    /// Correlation of fill and friction factor.
    pub correlation: Option<f64>,
    /// RMS against the measured water roll over the window, start and fitted [deg].
    pub rms_start_deg: f64,
    /// Fitted.
    pub rms_fitted_deg: f64,
    /// Fit window [s].
    pub window: (f64, f64),
    /// Evaluations.
    pub evaluations: usize,
}

/// A study: what to run and what it needs to be merged.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Plan {
    /// Liquids.
    pub liquids: Vec<String>,
    /// Models.
    pub models: Vec<String>,
    /// The rig from `identify`.
    pub rig: RigUncertainty,
    /// The water calibration, when asked for.
    pub calibration: Option<Calibration>,
    /// The samples.
    pub samples: Vec<Sample>,
    /// The measured record [path].
    pub record: PathBuf,
    /// The drive of the liquid samples: `estimated` (each liquid at its estimated
    /// period, `crate::drive`) or `recorded` (the mass motion as recorded).
    #[serde(default = "recorded")]
    pub drive: String,
    /// The liquids' estimated drives (their periods are the liquid samples' with the
    /// `estimated` drive; their uncertainties are an input of every model).
    #[serde(default)]
    pub drives: Vec<crate::drive::DriveEstimate>,
}

fn recorded() -> String {
    "recorded".into()
}

/// The drive names `--drive` takes.
pub const DRIVES: [&str; 2] = ["estimated", "recorded"];

/// What a sample gave.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Outcome {
    /// The sample's id.
    pub id: String,
    /// `completed`, `stored`, `not_run`, `failed`.
    pub status: String,
    /// Max |phi| 0-20 and 0-30 s [deg].
    pub max_deg: [Option<f64>; 2],
    /// RMS vs the measured water roll 0-20, 0-30 s [deg] (water only).
    pub rms_deg: [Option<f64>; 2],
    /// Phase lag behind the measured roll of its liquid over 0-10, 10-20, 20-30 s [s]
    /// (`crate::reference::phase_lag`).
    #[serde(default)]
    pub lag_s: [Option<f64>; 3],
    /// Wall time [s].
    pub wall_s: Option<f64>,
    /// The error of a failed run.
    pub error: Option<String>,
}

/// Command-line settings.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Models (names of [`MODELS`]).
    pub models: Vec<String>,
    /// Liquids.
    pub liquids: Vec<String>,
    /// Parallel processes.
    pub jobs: usize,
    /// Write the job array here instead of running.
    pub write_jobs: Option<PathBuf>,
    /// Merge a study's folder instead of planning.
    pub merge: Option<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// `stored` or `run` for the SPH samples.
    pub sph: String,
    /// `estimated` or `recorded` ([`DRIVES`]).
    pub drive: String,
    /// Fit the water record with the shallow-water model and predict the others.
    pub calibrate: bool,
    /// Take the rig (and the calibration) from this earlier study's `plan.json`
    /// instead of identifying (fitting) them again.
    pub rig_from: Option<PathBuf>,
    /// The `cases/` folder.
    pub cases: PathBuf,
    /// Print progress.
    pub verbose: bool,
}

/// The role of resolution level `k` of a series whose nominal is level `nominal`.
fn level_role(k: usize, nominal: usize, h: f64) -> String {
    if k == nominal {
        "nominal".to_string()
    } else {
        format!("res{}", (1.0 / h).round() as u32)
    }
}

/// The numerical uncertainty of the nominal from the levels that have a value (finest
/// first, each with its index in the series): the three finest (or two) set the
/// convergence, the order and the extrapolated value; the uncertainty is that of the
/// nominal's value, among them or coarser than them (docs/validation.md).
fn numerical_of(lv: &[(usize, Level)], nominal: usize, p_formal: f64) -> Option<vv::NumericalUncertainty> {
    let fine: Vec<Level> = lv.iter().take(3).map(|p| p.1).collect();
    match lv.iter().position(|(k, _)| *k == nominal) {
        Some(np) if np < fine.len() && fine.len() >= 2 => vv::numerical_uncertainty(&fine, np, p_formal).ok(),
        Some(np) if fine.len() >= 2 => vv::numerical_uncertainty_of_coarser(&fine, lv[np].1, p_formal).ok(),
        _ => None,
    }
}

/// The override that plays the record at period `p` (rounded as the shipped cases carry it).
fn period_override(p: f64) -> String {
    format!("structure.mass_motion.period={}", crate::drive::rounded(p))
}

/// The override that sets a liquid sample's drive: its estimated period with the
/// `estimated` drive, the motion as recorded otherwise.
fn drive_override(drive: &str, estimate: Option<&crate::drive::DriveEstimate>) -> String {
    match (drive, estimate) {
        ("estimated", Some(d)) => period_override(d.period_s),
        _ => "structure.mass_motion.period=null".to_string(),
    }
}

/// Parses a comma list against the known names; the error names the option.
pub fn names(option: &str, list: &[String], known: &[&str]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for n in list.iter().flat_map(|s| s.split(',')).map(str::trim) {
        if !known.contains(&n) {
            bail!("{option}: unknown name `{n}` (known: {})", known.join(", "));
        }
        if !out.iter().any(|o: &String| o == n) {
            out.push(n.to_string());
        }
    }
    if out.is_empty() {
        bail!("{option}: give at least one of {}", known.join(", "));
    }
    Ok(out)
}

fn case_file(cases: &Path, liquid: &str, model: &str) -> PathBuf {
    match model {
        "empty" => cases.join("spheric9_empty.json"),
        "linear" => cases.join("spheric9_water_linear.json"),
        "sw" => cases.join(format!("spheric9_{liquid}_sw.json")),
        _ => cases.join(format!("spheric9_{liquid}.json")),
    }
}

/// The model's own overrides (the liquid for the linear case, the friction off, 3D).
fn model_overrides(liquid: &str, model: &str) -> Vec<String> {
    match model {
        "linear" => vec![format!("fluid.liquid=\"{liquid}\"")],
        "sph_nofriction" => vec!["fluid.depth_friction={\"enabled\":false}".into()],
        // The `3d` preset: every wall particle kept (the coupled water splashes past
        // 0.3 m above the bottom at 8 s), no depth friction (the walls are real).
        "sph3d" => vec![
            "fluid.dimension=3".into(),
            "fluid.depth_friction={\"enabled\":false}".into(),
            "fluid.resolution={\"particles_across_depth\":8}".into(),
        ],
        _ => vec![],
    }
}

/// The resolution series: (spacing, overrides), finest first, and the nominal's index.
fn resolutions(model: &str) -> (Vec<(f64, Vec<String>)>, usize, f64) {
    let across = |n: u32| (1.0 / n as f64, vec![format!("fluid.resolution={{\"particles_across_depth\":{n}}}")]);
    match model {
        // The coupling step: the linear model's only discretisation that matters (32 modes).
        "linear" => (vec![(0.001, vec!["coupling.dt=0.001".into()]), (0.002, vec![]), (0.004, vec!["coupling.dt=0.004".into()])], 1, 2.0),
        "sw" => (vec![(1.0 / 400.0, vec!["fluid.cells=400".into()]), (1.0 / 200.0, vec![]), (1.0 / 100.0, vec!["fluid.cells=100".into()])], 1, 2.0),
        "sph" | "sph_nofriction" => (vec![across(48), across(36), across(24), across(16), (1.0 / 12.0, vec![])], 4, 1.0),
        _ => (vec![(1.0 / 8.0, vec![])], 0, 1.0),
    }
}

fn rig_overrides(rig: &RigUncertainty, factors: &[f64]) -> Vec<String> {
    let mut o = Vec::new();
    for (k, g) in rig.groups.iter().enumerate() {
        for (key, start) in g.split('+').zip(&rig.start[k]) {
            o.push(format!("{key}={}", start * factors[k]));
        }
    }
    o
}

/// Runs `slosh identify` on the empty record (K_df, B_phi, I0+S_G over 0-30 s).
fn identify_rig(cases: &Path, out: &Path, verbose: bool) -> Result<RigUncertainty> {
    let case_file = cases.join("spheric9_empty.json");
    let params = ["structure.params.K_df".to_string(), "structure.params.B_phi".to_string(), "structure.params.I0+structure.params.S_G".to_string()];
    let groups = identify::groups(&case_file, &[], &params)?;
    let s = identify::Settings { case_file, overrides: vec![], groups: groups.clone(), window: Some((0.0, 30.0)), step: 0.05, tol: 1e-5, max_iterations: 200, verbose };
    let fit = identify::identify(&s, &out.join("identify_rig")).context("identifying the rig on the empty record")?;
    let n = groups.len();
    let factor_u: Vec<f64> = fit.factor_range_10pct.iter().map(|r| r.ok_or_else(|| anyhow!("identify gave no range for the rig"))).collect::<Result<_>>()?;
    let correlation = (0..n).map(|i| (0..n).map(|j| fit.correlation[i][j].unwrap_or(if i == j { 1.0 } else { 0.0 })).collect()).collect();
    Ok(RigUncertainty {
        groups: groups.iter().map(|g| g.name()).collect(),
        start: groups.iter().map(|g| g.start.clone()).collect(),
        fitted_factor: fit.factors.clone(),
        factor_u,
        correlation,
        rms_start_deg: fit.rms_start_deg,
        rms_fitted_deg: fit.rms_fitted_deg,
    })
}

/// Fits the fill and one friction factor on K_df and B_phi to the measured water roll
/// with the shallow-water model (0-30 s).
fn calibrate_water(cases: &Path, out: &Path, drive: &str, verbose: bool) -> Result<Calibration> {
    let case_file = cases.join("spheric9_water_sw.json");
    let overrides = vec![drive.to_string(), "fluid.tank.fill=0.092".to_string(), "output.plot=false".to_string()];
    let params = ["fluid.tank.fill".to_string(), "structure.params.K_df+structure.params.B_phi".to_string()];
    let groups = identify::groups(&case_file, &overrides, &params)?;
    let s = identify::Settings { case_file, overrides, groups, window: Some((0.0, 30.0)), step: 0.05, tol: 1e-4, max_iterations: 60, verbose };
    let fit = identify::identify(&s, &out.join("calibrate_water")).context("calibrating on the water record")?;
    Ok(Calibration {
        fill_m: 0.092 * fit.factors[0],
        fill_range_m: fit.factor_range_10pct[0].map(|r| r * 0.092),
        friction_factor: fit.factors[1],
        friction_range: fit.factor_range_10pct[1],
        correlation: fit.correlation[0][1],
        rms_start_deg: fit.rms_start_deg,
        rms_fitted_deg: fit.rms_fitted_deg,
        window: fit.window,
        evaluations: fit.evaluations.len(),
    })
}

/// The friction factor for a liquid from the water's: the extra friction scales with
/// the liquid's weight on the bearings (the same fill, its density).
pub fn friction_factor_for(rho: f64, rho_water: f64, water_factor: f64) -> f64 {
    1.0 + (water_factor - 1.0) * rho / rho_water
}

/// Plans a study: the rig from `identify`, the calibration if asked, every sample.
pub fn plan(s: &Settings) -> Result<Plan> {
    if !(s.sph == "stored" || s.sph == "run") {
        bail!("--sph `{}`: expected `stored` (take the SPH figures of docs/results) or `run`", s.sph);
    }
    if !DRIVES.contains(&s.drive.as_str()) {
        bail!("--drive `{}`: expected `estimated` (each liquid at its estimated period, `slosh drive spheric9`) or `recorded`", s.drive);
    }
    let drives: Vec<crate::drive::DriveEstimate> = s.liquids.iter().map(|l| crate::drive::estimate(&s.cases, l)).collect::<Result<_>>()?;
    let drive_of = |liquid: &str| drives.iter().find(|d| d.liquid == liquid);
    let drive_override = |liquid: &str| drive_override(&s.drive, drive_of(liquid));
    let stored_all = StoredSample::load_all(&s.cases, &s.drive)?;
    let data = BenchmarkData::load(&s.cases)?;
    let rho_water = data.liquid("water")?.density;
    for l in &s.liquids {
        data.liquid(l)?;
    }
    std::fs::create_dir_all(&s.out).with_context(|| format!("cannot create `{}`", s.out.display()))?;
    let cases = &s.cases;
    let record = cases.join("data/spheric9_T1-94_A100mm.csv");
    if !record.is_file() {
        bail!("the measured record `{}` is missing", record.display());
    }
    // An earlier study's plan.json, or any JSON object with its `rig` (and `calibration`).
    let earlier: Option<(RigUncertainty, Option<Calibration>)> = match &s.rig_from {
        Some(f) => {
            let text = std::fs::read_to_string(f).with_context(|| format!("--rig-from: cannot read `{}`", f.display()))?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow!("--rig-from `{}`: {e}", f.display()))?;
            let rig: RigUncertainty = serde_json::from_value(v["rig"].clone()).map_err(|e| anyhow!("--rig-from `{}`: field `rig`: {e}", f.display()))?;
            let n = rig.groups.len();
            if rig.start.len() != n || rig.fitted_factor.len() != n || rig.factor_u.len() != n || rig.correlation.len() != n || rig.correlation.iter().any(|r| r.len() != n) {
                bail!("--rig-from `{}`: field `rig`: its groups, start, fitted_factor, factor_u and correlation must all have {n} entries", f.display());
            }
            let cal = if v["calibration"].is_null() {
                None
            } else {
                Some(serde_json::from_value(v["calibration"].clone()).map_err(|e| anyhow!("--rig-from `{}`: field `calibration`: {e}", f.display()))?)
            };
            Some((rig, cal))
        }
        None => None,
    };
    let rig = match &earlier {
        Some(p) => p.0.clone(),
        None => identify_rig(cases, &s.out, s.verbose)?,
    };
    let calibration = match (s.calibrate, earlier.as_ref().and_then(|p| p.1.clone())) {
        (false, _) => None,
        (true, Some(c)) => Some(c),
        (true, None) => Some(calibrate_water(cases, &s.out, &drive_override("water"), s.verbose)?),
    };
    let ng = rig.groups.len();
    let ones = vec![1.0; ng];

    // Variants of the rig and drive shared by every liquid, each with its empty tank.
    let mut variants: Vec<(String, Vec<String>)> = vec![("nominal".into(), vec![])];
    for k in 0..ng {
        for (sign, tag) in [(1.0, '+'), (-1.0, '-')] {
            let mut f = ones.clone();
            f[k] += sign * rig.factor_u[k];
            variants.push((format!("rig{k}{tag}"), rig_overrides(&rig, &f)));
        }
    }
    variants.push(("rig_fitted".into(), rig_overrides(&rig, &rig.fitted_factor)));
    variants.push((
        "drive_raw".into(),
        vec![r#"structure.mass_motion.columns={"t":"t_s","xi":"xi_raw_m","xi_dot":"dxi_dt_m_s","xi_ddot":"d2xi_dt2_m_s2"}"#.into()],
    ));
    let mut samples = Vec::new();
    let quiet = "output.plot=false".to_string();
    for (tag, o) in &variants {
        let mut ov = o.clone();
        ov.push(quiet.clone());
        samples.push(Sample { id: format!("empty_{tag}"), liquid: "empty".into(), model: "empty".into(), role: tag.clone(), spacing: None, case: case_file(cases, "", "empty"), overrides: ov, run: true, stored: None, empty: None, checkpoint_every: None });
    }
    let calibrated_empty = |liquid: &str| format!("empty_calibrated_{liquid}");
    if let Some(c) = &calibration {
        for liquid in &s.liquids {
            let f = friction_factor_for(data.liquid(liquid)?.density, rho_water, c.friction_factor);
            let ov = vec![format!("structure.params.K_df={}", 0.54 * f), format!("structure.params.B_phi={}", 0.326 * f), quiet.clone()];
            samples.push(Sample { id: calibrated_empty(liquid), liquid: "empty".into(), model: "empty".into(), role: format!("calibrated_{liquid}"), spacing: None, case: case_file(cases, "", "empty"), overrides: ov, run: true, stored: None, empty: None, checkpoint_every: None });
        }
    }
    for liquid in &s.liquids {
        let ld = data.liquid(liquid)?;
        let (rho, mu, u_mu) = (ld.density, ld.dynamic_viscosity, ld.viscosity_u_rel);
        for model in &s.models {
            let case = case_file(cases, liquid, model);
            let mut base = vec![drive_override(liquid)];
            base.extend(model_overrides(liquid, model));
            let sph = model.starts_with("sph");
            let runs = !sph || s.sph == "run";
            let chk = sph.then_some(1.0);
            let id = |role: &str| format!("{liquid}_{model}_{role}");
            // A stored figure is used only for the same sample: its id, case and
            // overrides (a sample planned otherwise is run or listed instead).
            let mk = |role: &str, extra: Vec<String>, spacing: Option<f64>, empty: &str, run: bool| {
                let mut ov = base.clone();
                ov.extend(extra);
                ov.push(quiet.clone());
                let sid = id(role);
                let stored = stored_all
                    .iter()
                    .find(|st| sph && st.id == sid && st.overrides == ov && case.file_name() == st.case.file_name())
                    .map(StoredSample::stored);
                Sample { id: sid, liquid: liquid.clone(), model: model.clone(), role: role.to_string(), spacing, case: case.clone(), overrides: ov, run, stored, empty: Some(empty.to_string()), checkpoint_every: chk }
            };
            // Resolutions (the nominal among them).
            let (levels, nominal, _) = resolutions(model);
            for (k, (h, extra)) in levels.iter().enumerate() {
                let role = level_role(k, nominal, *h);
                // SPH beyond the stored levels is listed (for a cluster) but not run here
                // unless --sph run: 36 and 48 across are hours each on two cores.
                samples.push(mk(&role, extra.clone(), Some(*h), "empty_nominal", runs));
            }
            // The inputs moved one at a time: (role, overrides, its empty tank).
            let mut inputs: Vec<(String, Vec<String>, String)> = Vec::new();
            for (sign, tag) in [(1.0, '+'), (-1.0, '-')] {
                inputs.push((format!("fill{tag}"), vec![format!("fluid.tank.fill={}", 0.092 + sign * FILL_U_M)], "empty_nominal".into()));
                inputs.push((
                    format!("visc{tag}"),
                    vec![format!("fluid.liquid={{\"density\":{rho},\"dynamic_viscosity\":{}}}", mu * (1.0 + sign * u_mu))],
                    "empty_nominal".into(),
                ));
            }
            for (tag, o) in variants.iter().skip(1) {
                inputs.push((tag.clone(), o.clone(), format!("empty_{tag}")));
            }
            // The drive period moved by its uncertainty (the estimated drive only).
            if let (Some(d), "estimated") = (drive_of(liquid), s.drive.as_str()) {
                for (sign, tag) in [(1.0, '+'), (-1.0, '-')] {
                    inputs.push((format!("drive{tag}"), vec![period_override(d.period_s + sign * d.u_s)], "empty_nominal".into()));
                }
            }
            if sph {
                // The inputs' effects come from the cheap models (docs/validation.md); the
                // 2D SPH with the friction is spot-checked on a few of them, each listed
                // (a job for `--write-jobs`, run with `--sph run`) and taken from its stored
                // run where one exists.
                if model == "sph" {
                    for (role, extra, empty) in inputs.iter().filter(|i| sph_spot_checked(&i.0)) {
                        samples.push(mk(role, extra.clone(), None, empty, runs));
                    }
                }
                continue;
            }
            for (role, extra, empty) in &inputs {
                samples.push(mk(role, extra.clone(), None, empty, true));
            }
            if let Some(c) = &calibration {
                let f = friction_factor_for(data.liquid(liquid)?.density, rho_water, c.friction_factor);
                let extra = vec![format!("fluid.tank.fill={}", c.fill_m), format!("structure.params.K_df={}", 0.54 * f), format!("structure.params.B_phi={}", 0.326 * f)];
                samples.push(mk("calibrated", extra, None, &calibrated_empty(liquid), true));
            }
        }
    }
    // Every sample must load before anything runs; the error names it.
    for smp in &samples {
        crate::case::Case::load_with(&smp.case, &smp.overrides).with_context(|| format!("sample `{}`", smp.id))?;
    }
    Ok(Plan { liquids: s.liquids.clone(), models: s.models.clone(), rig, calibration, samples, record, drive: s.drive.clone(), drives })
}

fn sample_dir(out: &Path, id: &str) -> PathBuf {
    out.join("samples").join(id)
}

/// Single-quotes an argument for a POSIX shell.
fn shell_quote(a: &str) -> String {
    if !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+".contains(c)) {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', r"'\''"))
    }
}

/// The `slosh run` arguments of a sample.
fn run_args(smp: &Sample, out: &Path) -> Vec<String> {
    let mut a = vec!["run".to_string(), smp.case.display().to_string()];
    for o in &smp.overrides {
        a.push("--set".into());
        a.push(o.clone());
    }
    a.extend(["--out".to_string(), sample_dir(out, &smp.id).display().to_string(), "--quiet".into(), "--overwrite".into()]);
    if let Some(c) = smp.checkpoint_every {
        a.push("--checkpoint-every".into());
        a.push(c.to_string());
    }
    a
}

fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf())
    }
}

/// Makes the plan's paths absolute, so its commands run from any folder.
fn absolute_plan(mut p: Plan) -> Plan {
    p.record = absolute(&p.record);
    for s in &mut p.samples {
        s.case = absolute(&s.case);
    }
    p
}

fn write_plan(plan: &Plan, out: &Path) -> Result<()> {
    let f = out.join("plan.json");
    std::fs::write(&f, serde_json::to_string_pretty(plan)? + "\n").with_context(|| format!("cannot write `{}`", f.display()))
}

/// A sample already run for exactly this spec (its `sample.json` and a completed summary).
fn already_done(smp: &Sample, dir: &Path) -> bool {
    let same = std::fs::read_to_string(dir.join("sample.json")).ok().and_then(|t| serde_json::from_str::<Sample>(&t).ok()).is_some_and(|s| &s == smp);
    let done = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v["status"] == "completed");
    same && done
}

/// Writes the job array: `FILE` (one `slosh run` command a line, line k is task k),
/// `FILE.sbatch` (a Slurm array script running line `$SLURM_ARRAY_TASK_ID`), and the
/// plan in `out/plan.json` for `--merge out`.
pub fn write_jobs(plan: &Plan, out: &Path, file: &Path) -> Result<usize> {
    let plan = absolute_plan(plan.clone());
    let out = absolute(out);
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create `{}`", out.display()))?;
    write_plan(&plan, &out)?;
    let exe = program()?;
    let mut text = String::new();
    let mut n = 0;
    for smp in plan.samples.iter().filter(|s| s.run || s.stored.is_none()) {
        let dir = sample_dir(&out, &smp.id);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
        std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
        // A plain command, no JSON and no shell syntax on the line: `--run-sample` keeps
        // a completed run and continues an interrupted one from its checkpoint, so a task
        // run again (a resubmitted or requeued job) does not start over.
        let plan_file = out.join("plan.json");
        text += &format!("{} validate spheric9 --run-sample {} {}\n", shell_quote(&exe.display().to_string()), shell_quote(&plan_file.display().to_string()), shell_quote(&smp.id));
        n += 1;
    }
    std::fs::write(file, &text).with_context(|| format!("cannot write `{}`", file.display()))?;
    let sbatch = format!(
        "#!/bin/sh\n# A Slurm job array of the {n} samples of `slosh validate spheric9`; then `slosh validate spheric9 --merge {}`.\n#SBATCH --array=1-{n}\n#SBATCH --cpus-per-task=2\n#SBATCH --job-name=slosh-validate\nsed -n \"${{SLURM_ARRAY_TASK_ID}}p\" {} | sh\n",
        out.display(),
        shell_quote(&absolute(file).display().to_string())
    );
    let sb = PathBuf::from(format!("{}.sbatch", file.display()));
    std::fs::write(&sb, sbatch).with_context(|| format!("cannot write `{}`", sb.display()))?;
    Ok(n)
}

/// Runs one sample of a written plan (a line of `--write-jobs`): kept when it completed
/// with the same spec, continued from its checkpoint when one is there, else run.
/// Returns what it did (`kept`, `resumed`, `ran`).
pub fn run_sample(plan_file: &Path, id: &str) -> Result<&'static str> {
    let text = std::fs::read_to_string(plan_file).with_context(|| format!("--run-sample: cannot read the plan `{}`", plan_file.display()))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| anyhow!("--run-sample: `{}`: {e}", plan_file.display()))?;
    let smp = plan.samples.iter().find(|s| s.id == id).ok_or_else(|| anyhow!("--run-sample: the plan `{}` has no sample `{id}`", plan_file.display()))?;
    let out = plan_file.parent().map(Path::to_path_buf).unwrap_or_default();
    let dir = sample_dir(&out, id);
    if already_done(smp, &dir) {
        return Ok("kept");
    }
    let exe = program()?;
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    let (args, what) = if dir.join("checkpoint").is_dir() {
        (vec!["run".to_string(), "--resume".into(), dir.display().to_string(), "--quiet".into()], "resumed")
    } else {
        std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
        (run_args(smp, &out), "ran")
    };
    let st = Command::new(&exe).args(&args).status().with_context(|| format!("cannot start `{}` for sample `{id}`", exe.display()))?;
    if !st.success() {
        bail!("sample `{id}` failed ({st}); its folder: `{}`", dir.display());
    }
    Ok(what)
}

/// The `slosh` program the samples run as: `$SLOSH_PROGRAM` where set (a program that
/// embeds the library, such as the Python package, is not `slosh` itself), else this one.
pub fn program() -> Result<PathBuf> {
    match std::env::var_os("SLOSH_PROGRAM") {
        Some(p) => Ok(PathBuf::from(p)),
        None => std::env::current_exe().context("the program's own path"),
    }
}

/// Runs the plan's runnable samples, `jobs` at a time, each as a `slosh run` child
/// process ([`program`]); a sample already run with the same spec is kept. Returns the failures.
pub fn run_samples(plan: &Plan, out: &Path, jobs: usize, verbose: bool) -> Result<Vec<String>> {
    let plan = absolute_plan(plan.clone());
    let out = absolute(out);
    write_plan(&plan, &out)?;
    let exe = program()?;
    let todo: Vec<&Sample> = plan.samples.iter().filter(|s| s.run).collect();
    let mut queue = todo.iter().copied().filter(|s| !already_done(s, &sample_dir(&out, &s.id))).collect::<std::collections::VecDeque<_>>();
    if verbose {
        eprintln!("validate: {} samples to run ({} kept from an earlier run), {jobs} at a time", queue.len(), todo.len() - queue.len());
    }
    let total = queue.len();
    let mut running: Vec<(String, std::process::Child)> = Vec::new();
    let mut failed = Vec::new();
    let mut finished = 0;
    while !queue.is_empty() || !running.is_empty() {
        while running.len() < jobs.max(1) {
            let Some(smp) = queue.pop_front() else { break };
            if crate::run::INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
                queue.clear();
                break;
            }
            let dir = sample_dir(&out, &smp.id);
            std::fs::create_dir_all(&dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
            std::fs::write(dir.join("sample.json"), serde_json::to_string_pretty(smp)?)?;
            let log = std::fs::File::create(dir.join("run.log"))?;
            let child = Command::new(&exe)
                .args(run_args(smp, &out))
                .stdout(log.try_clone()?)
                .stderr(log)
                .spawn()
                .with_context(|| format!("cannot start `{}` for sample `{}`", exe.display(), smp.id))?;
            running.push((smp.id.clone(), child));
        }
        let mut k = 0;
        while k < running.len() {
            if let Some(st) = running[k].1.try_wait()? {
                let (id, _) = running.swap_remove(k);
                finished += 1;
                if !st.success() {
                    failed.push(id.clone());
                }
                if verbose {
                    eprintln!("validate: {finished}/{total} {id} {}", if st.success() { "done" } else { "FAILED (see its run.log)" });
                }
            } else {
                k += 1;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Ok(failed)
}

/// Reads a sample's outcome from its folder (or its stored figures).
/// The figures of a completed run's folder (its `summary.json` and `timeseries.csv`)
/// against the measured roll of its liquid: maxima, RMS (water), phase lags.
pub fn figures_of_run(dir: &Path, liquid: &str, measured: &BTreeMap<String, crate::reference::RollHistory>) -> Option<(StoredFigures, Option<f64>)> {
    let smp = Sample { id: String::new(), liquid: liquid.into(), model: String::new(), role: String::new(), spacing: None, case: PathBuf::new(), overrides: vec![], run: true, stored: None, empty: None, checkpoint_every: None };
    let o = outcome_in(&smp, dir, measured);
    if o.status != "completed" {
        return None;
    }
    let f = StoredFigures { max_0_20: o.max_deg[0], max_0_30: o.max_deg[1], rms_0_20: o.rms_deg[0], rms_0_30: o.rms_deg[1], lag_0_10: o.lag_s[0], lag_10_20: o.lag_s[1], lag_20_30: o.lag_s[2] };
    Some((f, o.wall_s))
}

fn outcome(smp: &Sample, out: &Path, measured: &BTreeMap<String, crate::reference::RollHistory>) -> Outcome {
    outcome_in(smp, &sample_dir(out, &smp.id), measured)
}

fn outcome_in(smp: &Sample, dir: &Path, measured: &BTreeMap<String, crate::reference::RollHistory>) -> Outcome {
    let summary = std::fs::read_to_string(dir.join("summary.json")).ok().and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
    let mut o = Outcome { id: smp.id.clone(), status: "not_run".into(), max_deg: [None, None], rms_deg: [None, None], lag_s: [None; 3], wall_s: None, error: None };
    match summary {
        Some(s) if s["status"] == "completed" => {
            o.status = "completed".into();
            o.max_deg = [s["max_abs_phi_deg"]["0-20"].as_f64(), s["max_abs_phi_deg"]["0-30"].as_f64()];
            o.wall_s = s["wall_time_s"].as_f64();
            let c = crate::record::read_columns(&dir.join("timeseries.csv"), &[Column::Time.name(), Column::Phi.name()]).ok();
            if let (Some(c), Some(m)) = (&c, measured.get(&smp.liquid)) {
                let deg: Vec<f64> = c[1].iter().map(|p| p.to_degrees()).collect();
                let run = crate::reference::upcrossings(&c[0], &deg);
                let meas = m.upcrossings();
                let (re, me) = (c[0].last().copied().unwrap_or(f64::NEG_INFINITY), m.t.last().copied().unwrap_or(f64::NEG_INFINITY));
                for (k, (a, b)) in crate::reference::LAG_WINDOWS.iter().enumerate() {
                    o.lag_s[k] = crate::reference::phase_lag(&run, re, &meas, me, *a, *b);
                }
            }
            if smp.liquid == "water" {
                let water = &measured["water"];
                if let Some(c) = c {
                    let rms = |t_end: f64| {
                        let (mut sum, mut n) = (0.0, 0usize);
                        for (t, p) in c[0].iter().zip(&c[1]) {
                            if *t <= t_end + 1e-9 {
                                if let Some(m) = water.at(*t) {
                                    sum += (p.to_degrees() - m).powi(2);
                                    n += 1;
                                }
                            }
                        }
                        (n > 0 && c[0].last().is_some_and(|l| *l >= t_end - 1e-9)).then(|| (sum / n as f64).sqrt())
                    };
                    o.rms_deg = [rms(20.0), rms(30.0)];
                }
            }
        }
        Some(s) => {
            o.status = "failed".into();
            o.error = Some(format!("run status `{}`", s["status"].as_str().unwrap_or("?")));
        }
        None if dir.join("run.log").is_file() => {
            o.status = "failed".into();
            o.error = std::fs::read_to_string(dir.join("run.log")).ok().map(|t| t.lines().rev().find(|l| l.contains("error")).unwrap_or("no summary.json").to_string());
        }
        None => {}
    }
    if o.status != "completed" {
        if let Some(st) = &smp.stored {
            o.status = "stored".into();
            o.max_deg = st.max_deg;
            o.rms_deg = st.rms_deg;
            o.lag_s = st.lag_s;
            o.error = None;
        }
    }
    o
}

/// The quantities compared.
pub const QUANTITIES: [&str; 9] = ["max_0_20", "max_0_30", "indicator_0_20", "indicator_0_30", "rms_0_20", "rms_0_30", "lag_0_10", "lag_10_20", "lag_20_30"];

fn quantity(q: usize, o: &Outcome, empty: Option<&Outcome>) -> Option<f64> {
    match q {
        0 | 1 => o.max_deg[q],
        2 | 3 => {
            let e = empty?.max_deg[q - 2]?;
            Some(100.0 * (1.0 - o.max_deg[q - 2]? / e))
        }
        4 | 5 => o.rms_deg[q - 4],
        _ => o.lag_s[q - 6],
    }
}

/// One row of the verdict: a liquid, a model, a quantity.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// Liquid.
    pub liquid: String,
    /// Model.
    pub model: String,
    /// Quantity ([`QUANTITIES`]).
    pub quantity: String,
    /// The comparison, when S and D exist.
    pub comparison: Option<vv::Comparison>,
    /// S alone (when D does not exist, the RMS).
    pub s: Option<f64>,
    /// The numerical uncertainty.
    pub numerical: Option<vv::NumericalUncertainty>,
    /// Input components: name -> standard uncertainty.
    pub input_components: BTreeMap<String, f64>,
    /// Where the input uncertainty comes from (`sampled`, `from sw`).
    pub input_source: String,
    /// Experimental components.
    pub experimental_components: BTreeMap<String, f64>,
    /// The calibrated prediction (water fit), S.
    pub calibrated: Option<f64>,
    /// Notes.
    pub note: String,
}

/// Energy the liquid takes from the roll per drive cycle in 4 s windows [J].
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EnergyRow {
    /// Source label.
    pub source: String,
    /// Window starts [s].
    pub windows: Vec<(f64, f64)>,
    /// Energy taken per cycle [J] (positive: the liquid takes it).
    pub per_cycle_j: Vec<f64>,
}

fn energy(case_file: &Path, overrides: &[String], dir: Option<&Path>, label: &str) -> Result<EnergyRow> {
    let case = crate::case::Case::load_with(case_file, overrides)?;
    let (params, motion) = crate::analyse::roll_model(&case)?;
    let series = match dir {
        Some(d) => crate::analyse::run_series(d)?,
        None => crate::analyse::inferred_from_reference(&case)?.ok_or_else(|| anyhow!("`{}` has no reference", case_file.display()))?,
    };
    let w = crate::analyse::windows(&series, &params, motion.as_ref(), 4.0);
    let w: Vec<_> = w.into_iter().filter(|r| r.t_end <= 30.0 + 0.1).collect();
    // Per cycle of the run's own drive: the mass motion's mean period as played.
    let period = match &case.structure {
        crate::case::StructureConfig::SphericRoll { mass_motion: crate::case::MassMotionConfig::Table { file, columns, period, .. }, .. } => {
            crate::build::mass_table(&case, file, columns.as_ref(), *period)?.mean_period()
        }
        crate::case::StructureConfig::SphericRoll { mass_motion: crate::case::MassMotionConfig::Sinusoid { period, .. }, .. } => Some(*period),
        _ => None,
    }
    .ok_or_else(|| anyhow!("`{}`: its mass motion has no period", case_file.display()))?;
    Ok(EnergyRow {
        source: label.to_string(),
        windows: w.iter().map(|r| (r.t_start, r.t_end)).collect(),
        per_cycle_j: w.iter().map(|r| -r.work_liquid_j * period / (r.t_end - r.t_start)).collect(),
    })
}

/// The merged study.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// The plan.
    pub plan: Plan,
    /// Every sample's outcome.
    pub outcomes: Vec<Outcome>,
    /// The verdict rows.
    pub rows: Vec<Row>,
    /// Energy per cycle.
    pub energy: Vec<EnergyRow>,
    /// The measured maxima: liquid -> [0-20, 0-30] [deg] (empty and water from the record).
    pub measured: BTreeMap<String, [f64; 2]>,
}

/// Reads `dir/plan.json` and the samples' folders, writes `validation.json`,
/// `validation.md` and `validation.png` into `out`.
pub fn merge(dir: &Path, out: &Path) -> Result<Report> {
    let pf = dir.join("plan.json");
    let text = std::fs::read_to_string(&pf).with_context(|| format!("--merge: cannot read `{}` (the plan `slosh validate --write-jobs` or a run writes)", pf.display()))?;
    let plan: Plan = serde_json::from_str(&text).map_err(|e| anyhow!("`{}`: {e}", pf.display()))?;
    let rec = crate::record::read_columns(&plan.record, &["t_s", "roll_empty_deg", "roll_water_deg"]).with_context(|| format!("the record `{}`", plan.record.display()))?;
    let hist = |col: usize| crate::reference::RollHistory { t: rec[0].clone(), phi_deg: rec[col].clone() };
    let (empty_m, water_m) = (hist(1), hist(2));
    let mut measured = BTreeMap::new();
    measured.insert("empty".to_string(), [empty_m.max_abs(20.0), empty_m.max_abs(30.0)]);
    measured.insert("water".to_string(), [water_m.max_abs(20.0), water_m.max_abs(30.0)]);
    let cases_dir = plan.record.parent().and_then(Path::parent).map(Path::to_path_buf).unwrap_or_default();
    let data = BenchmarkData::load(&cases_dir)?;
    for l in &plan.liquids {
        if l != "water" {
            let m = data.measured_max(l).ok_or_else(|| anyhow!("`{}`: no measured maxima for `{l}`", cases_dir.join(BENCHMARK_DATA).display()))?;
            measured.insert(l.to_string(), m);
        }
    }
    let rolls = measured_rolls(&plan.record, water_m.clone());
    // The recorded drive's stored figures, for the levels a study at the estimated drive
    // has not run.
    let recorded_all = if plan.drive == "estimated" { StoredSample::load_all(&cases_dir, "recorded").unwrap_or_default() } else { Vec::new() };
    let recorded: BTreeMap<&str, &StoredFigures> = recorded_all.iter().map(|s| (s.id.as_str(), &s.figures)).collect();
    let outcomes: Vec<Outcome> = plan.samples.iter().map(|s| outcome(s, dir, &rolls)).collect();
    let by_id: BTreeMap<&str, (&Sample, &Outcome)> = plan.samples.iter().zip(&outcomes).map(|(s, o)| (s.id.as_str(), (s, o))).collect();
    let get = |id: &str, q: usize| -> Option<f64> {
        let (s, o) = by_id.get(id)?;
        quantity(q, o, s.empty.as_deref().and_then(|e| by_id.get(e)).map(|x| x.1))
    };
    let u_enc = ENCODER_STEP_DEG / 12f64.sqrt();
    let mut rows = Vec::new();
    for liquid in &plan.liquids {
        for model in &plan.models {
            let id = |role: &str| format!("{liquid}_{model}_{role}");
            let sph = model.starts_with("sph");
            for q in 0..QUANTITIES.len() {
                let is_rms = q == 4 || q == 5;
                let is_lag = q >= 6;
                if is_rms && liquid != "water" {
                    continue;
                }
                // A lag needs the liquid's measured roll over its window (oil's and
                // glycerin's end at 16 s: their 10-20 and 20-30 s are held back).
                let lag_window = is_lag.then(|| crate::reference::LAG_WINDOWS[q - 6]);
                if let Some((_, b)) = lag_window {
                    if !rolls.get(liquid.as_str()).is_some_and(|m| m.covers(b)) {
                        continue;
                    }
                }
                let s = get(&id("nominal"), q);
                // Numerical: the levels that have a value, finest first.
                let (levels, nominal, p_formal) = resolutions(model);
                let lv: Vec<(usize, Level)> = levels
                    .iter()
                    .enumerate()
                    .filter_map(|(k, (h, _))| get(&id(&level_role(k, nominal, *h)), q).map(|v| (k, Level { h: *h, value: v })))
                    .collect();
                let numerical = numerical_of(&lv, nominal, p_formal);
                let mut note = String::new();
                // At the estimated drive with fewer than two levels run: the same model's
                // levels at the recorded drive (stored), whose spacing differs by nothing and
                // whose drive by 0.6-1.2 % of the period; the row says so.
                let from_recorded = if numerical.is_none() && sph && plan.drive == "estimated" {
                    let lv: Vec<(usize, Level)> = levels
                        .iter()
                        .enumerate()
                        .filter_map(|(k, (h, _))| {
                            let f = recorded.get(id(&level_role(k, nominal, *h)).as_str())?;
                            let v = match q {
                                0 => f.max_0_20,
                                1 => f.max_0_30,
                                2 | 3 => {
                                    let e = get("empty_nominal", q - 2)?;
                                    let m = if q == 2 { f.max_0_20 } else { f.max_0_30 }?;
                                    Some(100.0 * (1.0 - m / e))
                                }
                                4 => f.rms_0_20,
                                5 => f.rms_0_30,
                                _ => None,
                            }?;
                            Some((k, Level { h: *h, value: v }))
                        })
                        .collect();
                    numerical_of(&lv, nominal, p_formal)
                } else {
                    None
                };
                if from_recorded.is_some() {
                    note += "u_num from the same model's levels at the recorded drive (stored); ";
                }
                // One resolution only (the SPH without the wall friction): its u_num is
                // taken from the same liquid's SPH with it, which differs only by the
                // friction term, and the row says so.
                let borrowed = if numerical.is_none() && from_recorded.is_none() && model == "sph_nofriction" {
                    rows.iter().find(|r: &&Row| &r.liquid == liquid && r.model == "sph" && r.quantity == QUANTITIES[q]).and_then(|r| r.numerical.clone())
                } else {
                    from_recorded
                };
                if borrowed.is_some() && model == "sph_nofriction" && !note.contains("recorded drive") {
                    note += "u_num borrowed from the sph row (one resolution run); ";
                }
                let u_num_used = numerical.as_ref().or(borrowed.as_ref()).map(|n| n.standard);
                // Input components.
                let mut input = BTreeMap::new();
                let mut exp = BTreeMap::new();
                // An SPH row takes an input's effect from its own spot-checks where they
                // exist (the pair, or the variant and its nominal), else from the
                // shallow-water samples, and says which.
                let input_model = if sph { "sw" } else { model.as_str() };
                let iid = |m: &str, role: &str| format!("{liquid}_{m}_{role}");
                let (mut own, mut borrowed_inputs) = (Vec::new(), Vec::new());
                // The figure from the first model that has it (the SPH's own runs, then
                // the shallow water's), the input's name booked under where it came from.
                let mut effect = |name: &str, f: &dyn Fn(&str) -> Option<(f64, bool)>| -> Option<(f64, bool)> {
                    if sph {
                        if let Some(v) = f(model) {
                            own.push(name.to_string());
                            return Some(v);
                        }
                    }
                    let v = f(input_model);
                    if sph && v.is_some() {
                        borrowed_inputs.push(name.to_string());
                    }
                    v
                };
                let plain = |v: Option<f64>| v.map(|v| (v, false));
                let half = |m: &str, a: &str, b: &str| Some((get(&iid(m, a), q)? - get(&iid(m, b), q)?) / 2.0);
                // An input moved by +-u: half the difference of the two runs, unless both
                // move the result the same way (a response that is not monotone over the
                // interval, where the central difference says nothing about its size):
                // then the larger of the two changes, flagged.
                let one_input = |m: &str, plus: &str, minus: &str| -> Option<(f64, bool)> {
                    let (p, n) = (get(&iid(m, plus), q)?, get(&iid(m, minus), q)?);
                    match get(&iid(m, "nominal"), q) {
                        Some(c) if (p - c) * (n - c) > 0.0 => Some(((p - c).abs().max((n - c).abs()), true)),
                        _ => Some(((p - n).abs() / 2.0, false)),
                    }
                };
                let mut not_monotone = Vec::new();
                for (name, key, plus, minus) in [("fill", "fill +-1 mm", "fill+", "fill-"), ("viscosity", "viscosity", "visc+", "visc-")] {
                    if let Some((v, nm)) = effect(name, &|m| one_input(m, plus, minus)) {
                        input.insert(key.to_string(), v);
                        if nm {
                            not_monotone.push(name);
                        }
                    }
                }
                let ng = plan.rig.groups.len();
                let rig = |m: &str| {
                    let e: Option<Vec<f64>> = (0..ng).map(|k| half(m, &format!("rig{k}+"), &format!("rig{k}-"))).collect();
                    e.map(|e| vv::correlated_sum(&e, &plan.rig.correlation))
                };
                if let Some((v, _)) = effect("rig", &|m| plain(rig(m))) {
                    input.insert("rig (K_df, B_phi, I0+S_G, correlated)".to_string(), v);
                }
                let fitted = |m: &str| Some((get(&iid(m, "rig_fitted"), q)? - get(&iid(m, "nominal"), q)?).abs() / 3f64.sqrt());
                if let Some((v, _)) = effect("rig fitted", &|m| plain(fitted(m))) {
                    input.insert("rig: document vs fitted (|d|/sqrt 3)".to_string(), v);
                }
                if let Some((v, nm)) = effect("drive", &|m| one_input(m, "drive+", "drive-")) {
                    input.insert("drive period".to_string(), v);
                    if nm {
                        not_monotone.push("drive");
                    }
                }
                let s_in = get(&iid(input_model, "nominal"), q);
                let iid = |role: &str| iid(input_model, role);
                if let (Some(a), Some(b)) = (get(&iid("drive_raw"), q), s_in) {
                    exp.insert("mass motion raw vs fitted (|d|/sqrt 3)".to_string(), (a - b).abs() / 3f64.sqrt());
                }
                let d: Option<f64> = if is_rms {
                    None
                } else if let Some((a, b)) = lag_window {
                    // The measured crossings define zero lag; their timing carries the
                    // encoder's step over the roll's slope there.
                    exp.insert("encoder step over the slope at the measured crossings".to_string(), lag_timing_u(&rolls[liquid.as_str()], a, b, u_enc));
                    Some(0.0)
                } else {
                    let m = measured[liquid.as_str()][q % 2];
                    match q {
                        0 | 1 => {
                            exp.insert("encoder step 0.018 deg / sqrt 12".to_string(), u_enc);
                            if liquid != "water" {
                                exp.insert("SPEC rounding 0.005 / sqrt 3".to_string(), 0.005 / 3f64.sqrt());
                            }
                            Some(m)
                        }
                        _ => {
                            let e = measured["empty"][q % 2];
                            // Both maxima carry the encoder's step.
                            let u = 100.0 * ((u_enc / e).powi(2) + (m * u_enc / (e * e)).powi(2)).sqrt();
                            exp.insert("encoder step, both maxima".to_string(), u);
                            Some(100.0 * (1.0 - m / e))
                        }
                    }
                };
                if is_rms {
                    exp.insert("encoder step 0.018 deg / sqrt 12".to_string(), u_enc);
                }
                exp.insert("repeatability (document: high, not assessed)".to_string(), 0.0);
                let rss = |m: &BTreeMap<String, f64>| m.values().map(|v| v * v).sum::<f64>().sqrt();
                let (u_input, u_d) = (rss(&input), rss(&exp));
                for name in &not_monotone {
                    note += &format!("{name}: not monotone over +-u, the larger one-sided change taken; ");
                }
                let input_source = match (sph, own.is_empty()) {
                    (false, _) => "sampled".to_string(),
                    (true, true) => "sw samples".to_string(),
                    (true, false) => format!("own spot-checks: {}; sw samples: {}", own.join(", "), if borrowed_inputs.is_empty() { "-".to_string() } else { borrowed_inputs.join(", ") }),
                };
                if sph && own.is_empty() {
                    note += "inputs' effects from the shallow-water samples; ";
                } else if sph {
                    note += &format!("inputs' effects from its own spot-checks ({}) and the shallow-water samples; ", own.join(", "));
                }
                if u_num_used.is_none() {
                    note += "u_num not estimable (fewer than two resolutions with figures), taken as 0; ";
                    if model == "sph3d" {
                        note += "at 8 across the 3D moment is not converged on a short forced roll (docs/results/sph_3d.md); ";
                    }
                }
                let comparison = match (s, d) {
                    (Some(s), Some(d)) => Some(vv::compare(s, d, u_num_used.unwrap_or(0.0), u_input, u_d)),
                    _ => None,
                };
                if s.is_none() {
                    note += "not run; ";
                }
                rows.push(Row {
                    liquid: liquid.clone(),
                    model: model.clone(),
                    quantity: QUANTITIES[q].to_string(),
                    comparison,
                    s,
                    numerical: numerical.or(borrowed),
                    input_components: input,
                    input_source,
                    experimental_components: exp,
                    calibrated: get(&id("calibrated"), q),
                    note: note.trim_end_matches("; ").to_string(),
                });
            }
        }
    }
    // Energy per cycle: the measured water roll read back, and each run model's nominal.
    let mut energy_rows = Vec::new();
    if plan.liquids.iter().any(|l| l == "water") {
        // Read back through the roll model with the water run's drive of this study.
        let drive = drive_override(&plan.drive, plan.drives.iter().find(|d| d.liquid == "water"));
        if let Ok(e) = energy(&cases_dir.join("spheric9_water_sw.json"), &[drive], None, "measured water roll, read back") {
            energy_rows.push(e);
        }
    }
    for (smp, o) in plan.samples.iter().zip(&outcomes) {
        if smp.role == "nominal" && smp.liquid != "empty" && o.status == "completed" {
            if let Ok(e) = energy(&smp.case, &smp.overrides, Some(&sample_dir(dir, &smp.id)), &format!("{} {}", smp.liquid, smp.model)) {
                energy_rows.push(e);
            }
        }
    }
    let report = Report { plan, outcomes, rows, energy: energy_rows, measured };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    std::fs::write(out.join("validation.json"), serde_json::to_string_pretty(&report)? + "\n")?;
    std::fs::write(out.join("validation.md"), markdown(&report))?;
    plot(&out.join("validation.png"), &report)?;
    Ok(report)
}

/// The measured rolls by liquid: water from the record, oil and glycerin from their
/// 0-16 s record beside it (when it is there).
fn measured_rolls(record: &Path, water: crate::reference::RollHistory) -> BTreeMap<String, crate::reference::RollHistory> {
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

/// The standard uncertainty of a mean lag over `[a, b)` from the measured crossings'
/// timing: the encoder's step `u_enc` [deg] over the roll's slope at each crossing
/// (over +-10 ms), combined over the crossings as a mean of independent errors.
fn lag_timing_u(m: &crate::reference::RollHistory, a: f64, b: f64, u_enc: f64) -> f64 {
    let c: Vec<f64> = m.upcrossings().into_iter().filter(|c| *c >= a && *c < b).collect();
    if c.is_empty() {
        return 0.0;
    }
    let sq: f64 = c
        .iter()
        .map(|&tc| {
            let slope = match (m.at(tc - 0.01), m.at(tc + 0.01)) {
                (Some(p0), Some(p1)) => (p1 - p0) / 0.02,
                _ => f64::NAN,
            };
            let u = u_enc / slope.abs();
            if u.is_finite() { u * u } else { 0.0 }
        })
        .sum();
    sq.sqrt() / c.len() as f64
}

fn c2(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into())
}

/// The report as Markdown.
pub fn markdown(r: &Report) -> String {
    let mut s = String::from("# Validation, SPHERIC Test 9 (ASME V&V 20)\n\n");
    match r.plan.drive.as_str() {
        "estimated" => {
            s += "Drive: each liquid's mass motion is the recorded one played at the liquid run's estimated mean period (`slosh drive spheric9`, from the measured roll of 0-16 s; the uncertainty is an input of every model):\n\n| liquid | period [s] | u [s] |\n|---|---|---|\n";
            for d in &r.plan.drives {
                s += &format!("| {} | {:.4} | {:.4} |\n", d.liquid, crate::drive::rounded(d.period_s), d.u_s);
            }
            s += &format!("\nThe recorded mass motion's own mean period: {:.4} s (the empty run's drive).\n\n", r.plan.drives.first().map_or(f64::NAN, |d| d.record_period_s));
        }
        _ => s += "Drive: the mass motion as recorded (the empty run's) for every liquid.\n\n",
    }
    s += "Standard uncertainties; `E = S - D`; `u_val = sqrt(u_num^2 + u_input^2 + u_D^2)`; within when |E| <= u_val, else a model-form error of at least |E| - u_val. Method: docs/validation.md.\n\n";
    s += "## Verdict\n\n| liquid | model | quantity | S | D | E | u_num | u_input | u_D | u_val | verdict | convergence | calibrated S |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for row in &r.rows {
        let conv = row.numerical.as_ref().map(|n| format!("{:?}", n.convergence).to_lowercase()).unwrap_or_else(|| "-".into());
        match &row.comparison {
            Some(c) => {
                let mut verdict = if c.within { "within".to_string() } else { format!("model error >= {:.2}", c.model_error_at_least) };
                if !row.note.is_empty() {
                    verdict += &format!(" ({})", row.note);
                }
                // Lags in s to the ms, the rest to 0.01.
                let p = if row.quantity.starts_with("lag") { 3 } else { 2 };
                s += &format!(
                    "| {} | {} | {} | {:.p$} | {:.p$} | {:+.p$} | {:.p$} | {:.p$} | {:.3} | {:.p$} | {} | {} | {} |\n",
                    row.liquid, row.model, row.quantity, c.s, c.d, c.e, c.u_num, c.u_input, c.u_d, c.u_val, verdict, conv, c2(row.calibrated)
                );
            }
            None if row.s.is_none() => {}
            None => {
                let un = row.numerical.as_ref().map(|n| n.standard);
                let ui = row.input_components.values().map(|v| v * v).sum::<f64>().sqrt();
                let note = if row.s.is_some() { "target < 1 deg".to_string() } else { row.note.clone() };
                s += &format!("| {} | {} | {} | {} | - | - | {} | {:.2} | - | - | {} | {} | {} |\n", row.liquid, row.model, row.quantity, c2(row.s), c2(un), ui, note, conv, c2(row.calibrated));
            }
        }
    }
    let missing: Vec<String> = r.rows.iter().filter(|x| x.s.is_none()).map(|x| format!("{} {} {}", x.liquid, x.model, x.quantity)).collect();
    if !missing.is_empty() {
        s += &format!("\nNo figures (not run, no stored result): {}.\n", missing.join(", "));
    }
    s += "\nMaxima and RMS in deg, indicators in % (against each model's own empty tank for S, the measured empty tank for D), lags in s (the mean delay of the run's up-crossings behind the measured ones in the window; D = 0; oil's and glycerin's records end at 16 s, so they have the 0-10 s lag only).\n\n";
    s += "## Numerical uncertainty\n\n| liquid | model | quantity | levels (spacing: value), finest first | convergence | observed order | Fs | extrapolated | U (95 %) | method |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for row in &r.rows {
        if let Some(n) = &row.numerical {
            let lv: Vec<String> = n.levels.iter().map(|l| format!("{:.4}: {:.3}", l.h, l.value)).collect();
            s += &format!(
                "| {} | {} | {} | {} | {:?} | {} | {} | {} | {:.3} | {} |\n",
                row.liquid, row.model, row.quantity, lv.join("; "), n.convergence, c2(n.observed_order), c2(n.safety_factor), c2(n.extrapolated), n.expanded, n.method
            );
        }
    }
    s += "\n## Input and experimental components (standard uncertainties)\n\n| liquid | model | quantity | source | inputs | experimental |\n|---|---|---|---|---|---|\n";
    for row in r.rows.iter().filter(|x| x.quantity.starts_with("max") || x.quantity == "rms_0_30" || x.quantity.starts_with("lag")) {
        let f = |m: &BTreeMap<String, f64>| m.iter().map(|(k, v)| format!("{k}: {v:.3}")).collect::<Vec<_>>().join("; ");
        s += &format!("| {} | {} | {} | {} | {} | {} |\n", row.liquid, row.model, row.quantity, row.input_source, f(&row.input_components), f(&row.experimental_components));
    }
    let rig = &r.plan.rig;
    s += &format!("\n## The rig from `slosh identify` on the empty record (0-30 s)\n\nRMS {:.3} deg with the document's rig, {:.3} fitted.\n\n| group | start | fitted factor | u (10 %-RMS range, factor) |\n|---|---|---|---|\n", rig.rms_start_deg, rig.rms_fitted_deg);
    for (k, g) in rig.groups.iter().enumerate() {
        s += &format!("| {g} | {:?} | {:.4} | {:.4} |\n", rig.start[k], rig.fitted_factor[k], rig.factor_u[k]);
    }
    s += &format!("\nCorrelation: {}\n", rig.correlation.iter().map(|row| format!("[{}]", row.iter().map(|v| format!("{v:+.3}")).collect::<Vec<_>>().join(", "))).collect::<Vec<_>>().join(" "));
    if let Some(c) = &r.plan.calibration {
        s += &format!(
            "\n## Calibrated on water, predicting oil and glycerin\n\nShallow-water model fitted to the measured water roll over {:.0}-{:.0} s ({} runs): fill {:.2} mm (range +-{} mm), friction factor on K_df and B_phi {:.3} (range +-{}), correlation {}; RMS {:.3} -> {:.3} deg. Oil and glycerin: the same fill, the friction's excess scaled by the liquid's weight (factor 1 + (f - 1) rho/998).\n\n| liquid | model | max 0-20 calibrated | D | max 0-30 calibrated | D |\n|---|---|---|---|---|---|\n",
            c.window.0, c.window.1, c.evaluations, c.fill_m * 1e3, c.fill_range_m.map(|v| format!("{:.2}", v * 1e3)).unwrap_or("-".into()), c.friction_factor,
            c.friction_range.map(|v| format!("{v:.3}")).unwrap_or("-".into()), c.correlation.map(|v| format!("{v:+.3}")).unwrap_or("-".into()), c.rms_start_deg, c.rms_fitted_deg
        );
        for liquid in &r.plan.liquids {
            for model in &r.plan.models {
                let f = |q: &str| r.rows.iter().find(|x| &x.liquid == liquid && &x.model == model && x.quantity == q).and_then(|x| x.calibrated);
                if f("max_0_30").is_some() {
                    let m = r.measured[liquid.as_str()];
                    s += &format!("| {liquid} | {model} | {} | {:.2} | {} | {:.2} |\n", c2(f("max_0_20")), m[0], c2(f("max_0_30")), m[1]);
                }
            }
        }
    }
    if !r.energy.is_empty() {
        s += "\n## Energy the liquid takes per drive cycle (each run's own drive period), 4 s windows [J]\n\n| source |";
        let w = &r.energy[0].windows;
        for (a, b) in w {
            s += &format!(" {a:.0}-{b:.0} s |");
        }
        s += "\n|---|";
        s += &"---|".repeat(w.len());
        s += "\n";
        for e in &r.energy {
            s += &format!("| {} | {} |\n", e.source, e.per_cycle_j.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>().join(" | "));
        }
    }
    s += "\n## Samples\n\n| id | status | max 0-20 | max 0-30 | RMS 0-30 | lag 0-10 | lag 10-20 | lag 20-30 | wall [s] |\n|---|---|---|---|---|---|---|---|---|\n";
    let c3 = |v: Option<f64>| v.map(|x| format!("{x:+.3}")).unwrap_or_else(|| "-".into());
    for o in &r.outcomes {
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            o.id, o.status, c2(o.max_deg[0]), c2(o.max_deg[1]), c2(o.rms_deg[1]), c3(o.lag_s[0]), c3(o.lag_s[1]), c3(o.lag_s[2]), o.wall_s.map(|w| format!("{w:.1}")).unwrap_or("-".into())
        );
    }
    s
}

/// The measured maximum over 0-30 s per liquid with its u_D, and each model's S with +-u_val.
fn plot(path: &Path, r: &Report) -> Result<()> {
    use plotters::prelude::*;
    crate::plot::register_font();
    let root = BitMapBackend::new(path, (1000, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let rows: Vec<&Row> = r.rows.iter().filter(|x| x.quantity == "max_0_30" && x.comparison.is_some()).collect();
    let hi = rows.iter().map(|x| x.comparison.as_ref().map_or(0.0, |c| c.s.max(c.d) + c.u_val)).fold(10.0f64, f64::max) * 1.1;
    let nl = r.plan.liquids.len() as f64;
    let nm = r.plan.models.len() as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption("SPHERIC Test 9: max |phi| over 0-30 s, measured and each model +- u_val", ("sans-serif", 20))
        .margin(14)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-0.5..(nl - 0.5), 0.0..hi)
        .map_err(|e| anyhow!("{e}"))?;
    let liquids = r.plan.liquids.clone();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(liquids.len())
        .x_label_formatter(&|x| liquids.get(x.round() as usize).filter(|_| (x - x.round()).abs() < 0.01).cloned().unwrap_or_default())
        .y_desc("max |phi|, 0-30 s [deg]")
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let width = 0.8 / (nm + 1.0);
    for (li, liquid) in r.plan.liquids.iter().enumerate() {
        let x0 = li as f64 - 0.4 + 0.5 * width;
        let d = r.measured[liquid.as_str()][1];
        let first = li == 0;
        let s = chart.draw_series([Circle::new((x0, d), 6, BLACK.filled())]).map_err(|e| anyhow!("{e}"))?;
        if first {
            s.label("measured").legend(|(x, y)| Circle::new((x, y), 5, BLACK.filled()));
        }
        for (mi, model) in r.plan.models.iter().enumerate() {
            let Some(c) = rows.iter().find(|x| &x.liquid == liquid && &x.model == model).and_then(|x| x.comparison.as_ref()) else { continue };
            let x = x0 + (mi + 1) as f64 * width;
            let col = crate::plot::color(mi);
            chart.draw_series([PathElement::new(vec![(x, c.s - c.u_val), (x, c.s + c.u_val)], col.stroke_width(3))]).map_err(|e| anyhow!("{e}"))?;
            let s = chart.draw_series([Circle::new((x, c.s), 5, col.filled())]).map_err(|e| anyhow!("{e}"))?;
            if first {
                s.label(model.clone()).legend(move |(x, y)| Circle::new((x, y), 5, col.filled()));
            }
        }
        chart.draw_series([PathElement::new(vec![(li as f64 - 0.45, d), (li as f64 + 0.45, d)], BLACK.mix(0.3).stroke_width(1))]).map_err(|e| anyhow!("{e}"))?;
    }
    chart.configure_series_labels().border_style(BLACK).background_style(WHITE.mix(0.9)).position(SeriesLabelPosition::UpperLeft).draw().map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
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
        let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(sd.join("summary.json"))?)?;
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

/// The command: plan and run (or write the job array), or merge.
/// Returns the merged report, or `None` when a job array was written (nothing is merged
/// before `--merge`).
pub fn validate(s: &Settings) -> Result<Option<Report>> {
    if s.jobs == 0 {
        bail!("--jobs 0: give at least one parallel process");
    }
    if let Some(dir) = &s.merge {
        return merge(dir, &s.out).map(Some);
    }
    let plan = plan(s)?;
    if let Some(file) = &s.write_jobs {
        let n = write_jobs(&plan, &s.out, file)?;
        eprintln!("validate: {n} jobs written to `{}` (and `{}.sbatch`); run them, then `slosh validate spheric9 --merge {}`", file.display(), file.display(), s.out.display());
        return Ok(None);
    }
    let failed = run_samples(&plan, &s.out, s.jobs, s.verbose)?;
    let report = merge(&s.out, &s.out)?;
    if !failed.is_empty() {
        bail!("{} sample(s) failed ({}); the others' figures are in `{}`", failed.len(), failed.join(", "), s.out.display());
    }
    Ok(Some(report))
}
