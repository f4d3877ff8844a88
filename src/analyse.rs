//! `slosh analyse`: the liquid's moment and the roll's energy budget, window by window,
//! for runs and for the case's measured roll.
//!
//! For each time window and each source it gives the roll's amplitude, the equivalent
//! linear stiffness and damping of the liquid's moment (a least-squares fit
//! `Q ~ offset - k phi - c phi'`, [`EquivalentLinear`]) and the works on the roll: the
//! liquid's, the moving mass's and the bearing friction's, with the change of the
//! roll's energy they must add up to ([`slosh_structure::RollParams::powers`]). The
//! measured roll has no moment of its own: the moment is inferred by reading the
//! case's roll model backwards ([`slosh_structure::RollParams::inferred_moment`]), with
//! the rates from local least-squares parabolas over +-0.05 s of the record. So the
//! inferred figures carry the roll model's own error, which its empty tank measures
//! (within 0.5 deg RMS of the measured empty roll over 30 s).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{anyhow, bail, Context, Result};
use plotters::prelude::*;
use slosh_structure::{local_quadratic_fit, EquivalentLinear, MassMotion, RollParams};

use crate::record::Column;
use crate::case::{Case, StructureConfig};
use crate::record::Record;
use crate::reference::RollHistory;

/// Half-width of the derivative window on the measured record [s].
const DERIVATIVE_HALF_WINDOW: f64 = 0.05;

/// A roll history with the liquid's moment on it.
#[derive(Clone, Debug)]
pub struct MomentSeries {
    /// Label in tables and plots.
    pub label: String,
    /// Times [s].
    pub t: Vec<f64>,
    /// Roll [rad].
    pub phi: Vec<f64>,
    /// Roll rate [rad/s].
    pub phi_dot: Vec<f64>,
    /// The liquid's moment on the tank [N m].
    pub q: Vec<f64>,
}

/// The figures of one source over one window.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WindowFigures {
    /// The source's label.
    pub source: String,
    /// Window start [s].
    pub t_start: f64,
    /// Window end [s].
    pub t_end: f64,
    /// Largest |phi| in the window [deg].
    pub amplitude_deg: f64,
    /// Equivalent stiffness of the liquid's moment, restoring positive [N m/rad].
    pub stiffness_nm_rad: f64,
    /// Equivalent damping, dissipative positive [N m s/rad].
    pub damping_nm_s_rad: f64,
    /// RMS of the moment's part that the linear fit leaves [N m].
    pub residual_rms_nm: f64,
    /// Work of the liquid's moment on the roll [J] (negative: the liquid takes energy).
    pub work_liquid_j: f64,
    /// Work of the moving mass on the roll [J].
    pub work_drive_j: f64,
    /// Work of the bearing friction [J].
    pub work_friction_j: f64,
    /// Change of the roll's energy over the window [J].
    pub energy_change_j: f64,
    /// `energy_change - (work_liquid + work_drive + work_friction)` [J].
    pub balance_error_j: f64,
    /// A run against the measured roll over the window: the time by which the run's
    /// roll is late (negative: early) \[s\], from the least-squares best match of
    /// `run(t + lag) ~ ratio * measured(t)` over lags within a quarter period. Empty
    /// for the measured roll itself, or without a reference.
    pub lag_vs_measured_s: Option<f64>,
    /// The `ratio` of that match: the run's roll amplitude relative to the measured one.
    pub amplitude_ratio_vs_measured: Option<f64>,
}

/// Largest lag [`match_measured`] searches, about a quarter of the roll period \[s\].
pub const MAX_LAG: f64 = 0.45;

/// The time `lag` and factor `ratio` that best match `run(t + lag) ~ ratio * measured(t)`
/// in least squares over the measured samples in `[t0, t1]`: a search over lags in
/// 1 ms steps within +-[`MAX_LAG`], refined by a parabola through the best three. The
/// window is trimmed to the measured samples that every shift keeps inside the run.
/// `None` when too few samples are left or the measured roll is zero there.
pub fn match_measured(run: &RollHistory, meas: &RollHistory, t0: f64, t1: f64) -> Option<(f64, f64)> {
    let (Some(&first), Some(&last)) = (run.t.first(), run.t.last()) else { return None };
    // Only measured samples whose every shifted time lies in the run.
    let lo = meas.t.partition_point(|&x| x < t0.max(first + MAX_LAG));
    let hi = meas.t.partition_point(|&x| x <= t1.min(last - MAX_LAG));
    if hi < lo + 10 || run.t.len() < 2 {
        return None;
    }
    let mm: f64 = (lo..hi).map(|i| meas.phi_deg[i].powi(2)).sum();
    if !(mm > 0.0) {
        return None;
    }
    // For each lag: the best ratio, and the misfit it leaves.
    let fit = |lag: f64| -> Option<(f64, f64)> {
        let (mut rm, mut rr) = (0.0, 0.0);
        for i in lo..hi {
            let r = run.at(meas.t[i] + lag)?;
            rm += r * meas.phi_deg[i];
            rr += r * r;
        }
        Some((rm / mm, rr - rm * rm / mm))
    };
    let steps = (MAX_LAG / 1e-3).round() as i64;
    let misfit: Vec<f64> = (-steps..=steps).map(|k| fit(k as f64 * 1e-3).map(|f| f.1)).collect::<Option<_>>()?;
    let best = (0..misfit.len()).min_by(|&a, &b| misfit[a].total_cmp(&misfit[b]))?;
    let mut lag = (best as i64 - steps) as f64 * 1e-3;
    if best > 0 && best + 1 < misfit.len() {
        let (a, b, c) = (misfit[best - 1], misfit[best], misfit[best + 1]);
        let d = a - 2.0 * b + c;
        if d > 0.0 {
            lag += 0.5 * (a - c) / d * 1e-3;
        }
    }
    let (ratio, _) = fit(lag)?;
    Some((lag, ratio))
}

/// The roll model and mass motion of a case (which must use the SPHERIC roll model).
pub(crate) fn roll_model(case: &Case) -> Result<(RollParams, Arc<dyn MassMotion>)> {
    match &case.structure {
        StructureConfig::SphericRoll { params, mass_motion, .. } => Ok((*params, crate::build::mass_motion(case, mass_motion)?)),
        _ => bail!("structure.model: `slosh analyse` needs the case's `spheric_roll` model (its parameters and mass motion make the budget)"),
    }
}

/// The moment inferred from the case's measured roll through its roll model, or
/// `None` when the case names no reference.
pub fn inferred_from_reference(case: &Case) -> Result<Option<MomentSeries>> {
    let Some(r) = &case.reference else { return Ok(None) };
    let (params, motion) = roll_model(case)?;
    let h = RollHistory::load(case, r)?;
    let n = h.t.len();
    if n < 3 {
        bail!("reference `{}`: too few samples", r.file.display());
    }
    let phi: Vec<f64> = h.phi_deg.iter().map(|p| p.to_radians()).collect();
    let fit = local_quadratic_fit(&h.t, &phi, DERIVATIVE_HALF_WINDOW).with_context(|| format!("reference `{}`", r.file.display()))?;
    // The one-sided parabolas at the ends are left out.
    let (t_lo, t_hi) = (h.t[0] + DERIVATIVE_HALF_WINDOW, h.t[n - 1] - DERIVATIVE_HALF_WINDOW);
    let keep: Vec<usize> = (0..n).filter(|&i| h.t[i] >= t_lo && h.t[i] <= t_hi).collect();
    if keep.len() < 3 {
        bail!("reference `{}`: shorter than the smoothing window", r.file.display());
    }
    Ok(Some(MomentSeries {
        label: format!("{} (moment inferred)", r.label.clone().unwrap_or_else(|| r.column.clone())),
        t: keep.iter().map(|&i| h.t[i]).collect(),
        phi: keep.iter().map(|&i| fit[i][0]).collect(),
        phi_dot: keep.iter().map(|&i| fit[i][1]).collect(),
        q: keep.iter().map(|&i| params.inferred_moment(&motion.at(h.t[i]), fit[i][0], fit[i][1], fit[i][2])).collect(),
    }))
}

/// A run's `timeseries.csv` in `dir`.
pub fn run_series(dir: &Path) -> Result<MomentSeries> {
    run_series_of(dir, None)
}

/// A run's moment series from its `record` in memory, or, without one, from the
/// `timeseries.csv` in `dir` (which names the run either way).
pub fn run_series_of(dir: &Path, record: Option<&Record>) -> Result<MomentSeries> {
    let file = dir.join("timeseries.csv");
    let names = crate::record::names(&[Column::Time, Column::Phi, Column::PhiDot, Column::QFluid]);
    let mut c = match record {
        Some(r) => r.columns(&names)?,
        None => {
            if !file.is_file() {
                bail!("run `{}` has no timeseries.csv", dir.display());
            }
            crate::record::read_columns(&file, &names)?
        }
    };
    let q = c.pop().unwrap_or_default();
    let phi_dot = c.pop().unwrap_or_default();
    let phi = c.pop().unwrap_or_default();
    let t = c.pop().unwrap_or_default();
    if let Some(i) = (0..t.len()).find(|&i| !(t[i].is_finite() && phi[i].is_finite() && phi_dot[i].is_finite() && q[i].is_finite())) {
        match record {
            None => bail!("`{}`, line {}: a value is missing or not a number", file.display(), i + 2),
            Some(_) => bail!("run `{}`, row {}: a value is missing or not a number", dir.display(), i + 1),
        }
    }
    let label = dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| dir.display().to_string());
    Ok(MomentSeries { label, t, phi, phi_dot, q })
}

/// The trapezoidal integral of `f(i)` over the samples `range` of times `t`.
fn trapezoid(t: &[f64], range: std::ops::Range<usize>, f: impl Fn(usize) -> f64) -> f64 {
    let mut s = 0.0;
    for i in range.start + 1..range.end {
        s += 0.5 * (t[i] - t[i - 1]) * (f(i) + f(i - 1));
    }
    s
}

/// The figures of `s` over windows of `window` seconds from its first sample, with the
/// budget from the case's roll model.
pub fn windows(s: &MomentSeries, params: &RollParams, motion: &dyn MassMotion, window: f64) -> Vec<WindowFigures> {
    let mut out = Vec::new();
    let (Some(&first), Some(&last)) = (s.t.first(), s.t.last()) else { return out };
    let mut a = (first / window).floor() * window;
    while a < last - 1e-9 {
        let b = a + window;
        let lo = s.t.partition_point(|&x| x < a - 1e-9);
        let hi = s.t.partition_point(|&x| x <= b + 1e-9);
        a = b;
        if hi < lo + 3 {
            continue;
        }
        let r = lo..hi;
        let Some(fit) = EquivalentLinear::fit(&s.phi[r.clone()], &s.phi_dot[r.clone()], &s.q[r.clone()]) else { continue };
        let res = r.clone().map(|i| s.q[i] - (fit.offset - fit.stiffness * s.phi[i] - fit.damping * s.phi_dot[i])).map(|e| e * e).sum::<f64>();
        let powers: Vec<_> = r.clone().map(|i| params.powers(&motion.at(s.t[i]), s.phi[i], s.phi_dot[i])).collect();
        let at = |i: usize| &powers[i - lo];
        let w_liquid = trapezoid(&s.t, r.clone(), |i| s.q[i] * s.phi_dot[i]);
        let w_drive = trapezoid(&s.t, r.clone(), |i| at(i).drive);
        let w_friction = trapezoid(&s.t, r.clone(), |i| at(i).friction);
        let energy = |i: usize| params.energy(motion.at(s.t[i]).xi, s.phi[i], s.phi_dot[i]);
        let de = energy(hi - 1) - energy(lo);
        out.push(WindowFigures {
            source: s.label.clone(),
            t_start: s.t[lo],
            t_end: s.t[hi - 1],
            amplitude_deg: r.clone().map(|i| s.phi[i].abs()).fold(0.0, f64::max).to_degrees(),
            stiffness_nm_rad: fit.stiffness,
            damping_nm_s_rad: fit.damping,
            residual_rms_nm: (res / (hi - lo) as f64).sqrt(),
            work_liquid_j: w_liquid,
            work_drive_j: w_drive,
            work_friction_j: w_friction,
            energy_change_j: de,
            balance_error_j: de - (w_liquid + w_drive + w_friction),
            lag_vs_measured_s: None,
            amplitude_ratio_vs_measured: None,
        });
    }
    out
}

/// Analyses the case's measured roll (if it names one) and the runs in the folders
/// `runs` (their `timeseries.csv`), writes `analysis.csv`, `analysis.json` and
/// `analysis.png` into `out`, and returns the rows.
pub fn analyse(case: &Case, runs: &[PathBuf], window: f64, out: &Path) -> Result<Vec<WindowFigures>> {
    let runs: Vec<(PathBuf, Option<&Record>)> = runs.iter().map(|d| (d.clone(), None)).collect();
    analyse_runs(case, &runs, window, out)
}

/// As [`analyse`], for runs each named by its folder and given by its [`Record`] in
/// memory (or, with None, by the folder's `timeseries.csv`).
pub fn analyse_runs(case: &Case, runs: &[(PathBuf, Option<&Record>)], window: f64, out: &Path) -> Result<Vec<WindowFigures>> {
    if !(window > 0.0 && window.is_finite()) {
        bail!("--window {window} must be a positive number of seconds");
    }
    let (params, motion) = roll_model(case)?;
    let mut sources = Vec::new();
    if let Some(s) = inferred_from_reference(case)? {
        sources.push(s);
    }
    for (r, record) in runs {
        let mut series = run_series_of(r, *record)?;
        // Two runs in folders of the same name keep apart by their paths.
        if sources.iter().any(|s: &MomentSeries| s.label == series.label) {
            series.label = r.display().to_string();
        }
        sources.push(series);
    }
    if sources.is_empty() {
        bail!("nothing to analyse: the case names no reference and no --run was given");
    }
    let measured = case.reference.as_ref().map(|r| RollHistory::load(case, r)).transpose()?;
    let n_inferred = usize::from(case.reference.is_some());
    let mut rows = Vec::new();
    let mut per_source = Vec::new();
    for (k, s) in sources.iter().enumerate() {
        let mut w = windows(s, &params, motion.as_ref(), window);
        if let (Some(m), true) = (&measured, k >= n_inferred) {
            let run = RollHistory { t: s.t.clone(), phi_deg: s.phi.iter().map(|p| p.to_degrees()).collect() };
            for r in &mut w {
                if let Some((lag, ratio)) = match_measured(&run, m, r.t_start, r.t_end) {
                    r.lag_vs_measured_s = Some(lag);
                    r.amplitude_ratio_vs_measured = Some(ratio);
                }
            }
        }
        per_source.push((s.label.clone(), w.clone()));
        rows.extend(w);
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mut wtr = csv::Writer::from_path(out.join("analysis.csv")).with_context(|| format!("cannot write into `{}`", out.display()))?;
    for r in &rows {
        wtr.serialize(r)?;
    }
    wtr.flush()?;
    std::fs::write(out.join("analysis.json"), serde_json::to_string_pretty(&rows)?)?;
    plot(&out.join("analysis.png"), &case.name, &per_source)?;
    Ok(rows)
}

/// The table printed by the command.
pub fn table(rows: &[WindowFigures]) -> String {
    let mut s = String::from(
        "| source | window [s] | max phi [deg] | k_eq [N m/rad] | c_eq [N m s/rad] | residual [N m] | W liquid [J] | W drive [J] | W friction [J] | dE [J] | balance error [J] | lag vs measured [ms] | amplitude vs measured |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let opt = |v: Option<f64>, scale: f64, digits: usize| v.map(|x| format!("{:.*}", digits, x * scale)).unwrap_or_else(|| "-".into());
    for r in rows {
        s += &format!(
            "| {} | {:.1}-{:.1} | {:.2} | {:.2} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.4} | {} | {} |\n",
            r.source, r.t_start, r.t_end, r.amplitude_deg, r.stiffness_nm_rad, r.damping_nm_s_rad, r.residual_rms_nm, r.work_liquid_j,
            r.work_drive_j, r.work_friction_j, r.energy_change_j, r.balance_error_j,
            opt(r.lag_vs_measured_s, 1e3, 1), opt(r.amplitude_ratio_vs_measured, 1.0, 3)
        );
    }
    s
}

/// Equivalent stiffness and damping against the window's amplitude, one line per source.
fn plot(path: &Path, title: &str, sources: &[(String, Vec<WindowFigures>)]) -> Result<()> {
    crate::plot::register_font();
    let root = BitMapBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let panels = root.split_evenly((1, 2));
    let a_max = sources.iter().flat_map(|s| s.1.iter().map(|r| r.amplitude_deg)).fold(1.0f64, f64::max) * 1.05;
    type Pick = fn(&WindowFigures) -> f64;
    let picks: [(&str, Pick); 2] =
        [("equivalent stiffness k_eq [N m/rad]", |r| r.stiffness_nm_rad), ("equivalent damping c_eq [N m s/rad]", |r| r.damping_nm_s_rad)];
    for (panel, (desc, pick)) in panels.iter().zip(picks) {
        let vals: Vec<f64> = sources.iter().flat_map(|s| s.1.iter().map(pick)).filter(|v| v.is_finite()).collect();
        let lo = vals.iter().copied().fold(0.0f64, f64::min);
        let hi = vals.iter().copied().fold(0.0f64, f64::max);
        let pad = 0.1 * (hi - lo).max(1e-3);
        let mut chart = ChartBuilder::on(panel)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..a_max, (lo - pad)..(hi + pad))
            .map_err(|e| anyhow!("{e}"))?;
        chart.configure_mesh().x_desc("largest |phi| in the window [deg]").y_desc(desc).draw().map_err(|e| anyhow!("{e}"))?;
        for (k, (label, rows)) in sources.iter().enumerate() {
            let c = crate::plot::color(k);
            let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.amplitude_deg, pick(r))).filter(|p| p.1.is_finite()).collect();
            crate::plot::labelled_line(&mut chart, pts.clone(), c, label)?;
            chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled()))).map_err(|e| anyhow!("{e}"))?;
        }
        crate::plot::legend(&mut chart)?;
    }
    root.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}
