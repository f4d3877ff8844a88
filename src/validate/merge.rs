//! The merge: every sample's outcome, and per liquid, model and quantity `S`, `u_num`,
//! `u_input`, `u_D`, `E` and `u_val`, into `validation.json`, `.md` and `.png`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context, Result};
use serde::{Deserialize, Serialize};

use crate::record::Column;
use crate::run::{Status, Summary};
use crate::vv::{self, Level};
use super::data::{BENCHMARK_DATA, ENCODER_STEP_DEG, StoredFigures, StoredSample, measured_rolls};
use super::jobs::sample_dir;
use super::plan::{Plan, Sample, drive_override, level_role, resolutions};
use super::report::{markdown, plot};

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
    let summary = Summary::in_folder(dir);
    let mut o = Outcome { id: smp.id.clone(), status: "not_run".into(), max_deg: [None, None], rms_deg: [None, None], lag_s: [None; 3], wall_s: None, error: None };
    match summary {
        Some(s) if s.status == Status::Completed => {
            o.status = "completed".into();
            let m = s.max_abs_phi_deg.unwrap_or_default();
            o.max_deg = [m.w0_20, m.w0_30];
            o.wall_s = Some(s.wall_time_s);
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
            o.error = Some(format!("run status `{}`", s.status));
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
    let data = slosh_spheric9::data();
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
                // One resolution only (the SPH without the wall friction, or with the SPS
                // closure): its u_num is taken from the same liquid's SPH, which differs
                // only by the friction term or the closure, and the row says so.
                let one_level_variant = model == "sph_nofriction" || model == "sph_sps";
                let borrowed = if numerical.is_none() && from_recorded.is_none() && one_level_variant {
                    rows.iter().find(|r: &&Row| &r.liquid == liquid && r.model == "sph" && r.quantity == QUANTITIES[q]).and_then(|r| r.numerical.clone())
                } else {
                    from_recorded
                };
                if borrowed.is_some() && one_level_variant && !note.contains("recorded drive") {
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
