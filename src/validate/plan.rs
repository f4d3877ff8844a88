//! The study's plan: the rig and the calibration it takes, and every sample (a case, its
//! overrides, its role) per liquid and model.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::identify;
use super::data::{FILL_U_M, Stored, StoredSample};
use super::{Drive, Settings, SphSamples};

/// Whether the 2D SPH (with the wall friction, 12 across) is spot-checked on the input of
/// this role (the cheap models' sample with the same overrides): every input moved one
/// at a time (the fill, the viscosity, each rig group, the fitted rig) except the raw
/// mass motion, an experimental component the shallow water gives.
fn sph_spot_checked(role: &str) -> bool {
    role != "drive_raw"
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

/// The role of resolution level `k` of a series whose nominal is level `nominal`.
pub(super) fn level_role(k: usize, nominal: usize, h: f64) -> String {
    if k == nominal {
        "nominal".to_string()
    } else {
        format!("res{}", (1.0 / h).round() as u32)
    }
}

/// The override that plays the record at period `p` (rounded as the shipped cases carry it).
fn period_override(p: f64) -> String {
    format!("structure.mass_motion.period={}", crate::drive::rounded(p))
}

/// The override that sets a liquid sample's drive: its estimated period with the
/// `estimated` drive, the motion as recorded otherwise.
pub(super) fn drive_override(drive: &str, estimate: Option<&crate::drive::DriveEstimate>) -> String {
    match (drive, estimate) {
        ("estimated", Some(d)) => period_override(d.period_s),
        _ => "structure.mass_motion.period=null".to_string(),
    }
}

fn case_file(cases: &Path, liquid: &str, model: &str) -> PathBuf {
    match model {
        "empty" => cases.join("spheric9_empty.json"),
        "linear" => cases.join("spheric9_water_linear.json"),
        "sw" => cases.join(format!("spheric9_{liquid}_sw.json")),
        _ => cases.join(format!("spheric9_{liquid}.json")),
    }
}

/// The override that turns the SPS closure on with its published constants.
const SPS: &str = "fluid.turbulence={\"model\":\"sps\"}";

/// The model's own overrides (the liquid for the linear case, the friction off, 3D, the
/// SPS closure).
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
        // The published closure with its published constants (none tuned).
        "sph_sps" => vec![SPS.into()],
        "sph3d_sps" => vec![
            "fluid.dimension=3".into(),
            "fluid.depth_friction={\"enabled\":false}".into(),
            "fluid.resolution={\"particles_across_depth\":16}".into(),
            SPS.into(),
        ],
        _ => vec![],
    }
}

/// The resolution series: (spacing, overrides), finest first, and the nominal's index.
pub(super) fn resolutions(model: &str) -> (Vec<(f64, Vec<String>)>, usize, f64) {
    let across = |n: u32| (1.0 / n as f64, vec![format!("fluid.resolution={{\"particles_across_depth\":{n}}}")]);
    match model {
        // The coupling step: the linear model's only discretisation that matters (32 modes).
        "linear" => (vec![(0.001, vec!["coupling.dt=0.001".into()]), (0.002, vec![]), (0.004, vec!["coupling.dt=0.004".into()])], 1, 2.0),
        "sw" => (vec![(1.0 / 400.0, vec!["fluid.cells=400".into()]), (1.0 / 200.0, vec![]), (1.0 / 100.0, vec!["fluid.cells=100".into()])], 1, 2.0),
        "sph" | "sph_nofriction" => (vec![across(48), across(36), across(24), across(16), (1.0 / 12.0, vec![])], 4, 1.0),
        // The closure's eddy viscosity scales with the spacing squared: 12 and 24 across.
        "sph_sps" => (vec![across(24), (1.0 / 12.0, vec![])], 1, 1.0),
        "sph3d_sps" => (vec![(1.0 / 16.0, vec![])], 0, 1.0),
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
    let overrides = vec![drive.to_string(), format!("fluid.tank.fill={}", slosh_spheric9::data().fill), "output.plot=false".to_string()];
    let params = ["fluid.tank.fill".to_string(), "structure.params.K_df+structure.params.B_phi".to_string()];
    let groups = identify::groups(&case_file, &overrides, &params)?;
    let s = identify::Settings { case_file, overrides, groups, window: Some((0.0, 30.0)), step: 0.05, tol: 1e-4, max_iterations: 60, verbose };
    let fit = identify::identify(&s, &out.join("calibrate_water")).context("calibrating on the water record")?;
    Ok(Calibration {
        fill_m: slosh_spheric9::data().fill * fit.factors[0],
        fill_range_m: fit.factor_range_10pct[0].map(|r| r * slosh_spheric9::data().fill),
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
    let drives: Vec<crate::drive::DriveEstimate> = s.liquids.iter().map(|l| crate::drive::estimate(&s.cases, l)).collect::<Result<_>>()?;
    let drive_of = |liquid: &str| drives.iter().find(|d| d.liquid == liquid);
    let drive_override = |liquid: &str| drive_override(s.drive.as_str(), drive_of(liquid));
    let stored_all = StoredSample::load_all(&s.cases, s.drive.as_str())?;
    let data = slosh_spheric9::data();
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
            let ov = vec![format!("structure.params.K_df={}", slosh_spheric9::data().rig.k_df * f), format!("structure.params.B_phi={}", slosh_spheric9::data().rig.b_phi * f), quiet.clone()];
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
            let runs = !sph || s.sph == SphSamples::Run;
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
                inputs.push((format!("fill{tag}"), vec![format!("fluid.tank.fill={}", slosh_spheric9::data().fill + sign * FILL_U_M)], "empty_nominal".into()));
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
            if let (Some(d), Drive::Estimated) = (drive_of(liquid), s.drive) {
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
                let extra = vec![format!("fluid.tank.fill={}", c.fill_m), format!("structure.params.K_df={}", slosh_spheric9::data().rig.k_df * f), format!("structure.params.B_phi={}", slosh_spheric9::data().rig.b_phi * f)];
                samples.push(mk("calibrated", extra, None, &calibrated_empty(liquid), true));
            }
        }
    }
    // Every sample must load before anything runs; the error names it.
    for smp in &samples {
        crate::case::Case::load_with(&smp.case, &smp.overrides).with_context(|| format!("sample `{}`", smp.id))?;
    }
    Ok(Plan { liquids: s.liquids.clone(), models: s.models.clone(), rig, calibration, samples, record, drive: s.drive.as_str().to_string(), drives })
}
