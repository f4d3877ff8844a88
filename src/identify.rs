//! `slosh identify`: fits numbers of a case to the case's measured roll.
//!
//! The unknowns are groups of case keys; each group moves by one common factor on its
//! start values (`structure.params.I0+structure.params.S_G` scales the inertia and the
//! static moment together and so keeps omega_0). The misfit is the RMS difference
//! \[deg\] between the run's roll and the reference over a time window, minimised by
//! Nelder-Mead (the `argmin` crate) over the factors, which must stay positive (a
//! parameter keeps its sign). At the optimum a central-difference Jacobian of the
//! residual series gives the factors' correlations and, for each, how far it can move
//! (the others refitted) before the RMS rises by 10 %: the figures that say what the
//! record can and cannot tell apart.

use std::cell::RefCell;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;

use crate::record::Column;
use crate::case::Case;
use crate::reference::RollHistory;
use crate::run;

/// Keys that move by one common factor.
#[derive(Clone, Debug)]
pub struct Group {
    /// Case keys, as for `--set`.
    pub keys: Vec<String>,
    /// Their start values (the case's, after the overrides).
    pub start: Vec<f64>,
}

impl Group {
    /// The group's name, its keys joined by `+`.
    pub fn name(&self) -> String {
        self.keys.join("+")
    }

    /// `KEY=VALUE` overrides for a factor.
    fn overrides(&self, factor: f64) -> Vec<String> {
        self.keys.iter().zip(&self.start).map(|(k, s)| format!("{k}={}", s * factor)).collect()
    }
}

/// Reads `--param` specifications (`KEY` or `KEY+KEY+...`) against the case: every key
/// must hold a non-zero number, and no key may appear twice.
pub fn groups(case_file: &Path, overrides: &[String], params: &[String]) -> Result<Vec<Group>> {
    let doc = Case::document(case_file, overrides)?;
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for p in params {
        let mut g = Group { keys: Vec::new(), start: Vec::new() };
        for key in p.split('+').map(str::trim) {
            if key.is_empty() || key.contains('=') {
                bail!("--param `{p}`: expected case keys joined by `+`, such as `structure.params.K_df`");
            }
            if !seen.insert(key.to_string()) {
                bail!("--param `{p}`: `{key}` is named twice");
            }
            let value = doc.pointer(&format!("/{}", key.replace('.', "/"))).and_then(|v| v.as_f64());
            let Some(v) = value else {
                bail!("--param `{p}`: the case `{}` has no number at `{key}`", case_file.display());
            };
            if v == 0.0 || !v.is_finite() {
                bail!("--param `{p}`: `{key}` starts at {v}; a factor cannot move it, give a non-zero start with --set {key}=...");
            }
            g.keys.push(key.to_string());
            g.start.push(v);
        }
        out.push(g);
    }
    if out.is_empty() {
        bail!("give at least one --param");
    }
    Ok(out)
}

/// What to fit and how.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The case file.
    pub case_file: PathBuf,
    /// Overrides applied before the fitted values.
    pub overrides: Vec<String>,
    /// The unknowns.
    pub groups: Vec<Group>,
    /// The window of the misfit [s]; `None` takes the whole run within the record.
    pub window: Option<(f64, f64)>,
    /// The start simplex's step on each factor.
    pub step: f64,
    /// Stop when the standard deviation of the simplex's RMS values falls below this \[deg\].
    pub tol: f64,
    /// At most this many Nelder-Mead iterations.
    pub max_iterations: u64,
    /// Print each evaluation.
    pub verbose: bool,
}

/// One run of the fit.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Evaluation {
    /// The factors.
    pub factors: Vec<f64>,
    /// The RMS misfit \[deg\] (None if the run failed).
    pub rms_deg: Option<f64>,
    /// The error of a failed run.
    pub error: Option<String>,
}

/// The outcome.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Fit {
    /// The misfit window [s].
    pub window: (f64, f64),
    /// The best factors.
    pub factors: Vec<f64>,
    /// RMS at the start \[deg\].
    pub rms_start_deg: f64,
    /// RMS at the fitted factors \[deg\].
    pub rms_fitted_deg: f64,
    /// How far each factor moves, the others refitted, before the RMS rises by 10 %
    /// (from the Jacobian at the optimum); None where it cannot be computed.
    pub factor_range_10pct: Vec<Option<f64>>,
    /// The factors' correlation matrix (from the inverse of J^T J).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Nelder-Mead iterations.
    pub iterations: u64,
    /// Why it stopped.
    pub termination: String,
    /// Every evaluation, in order.
    pub evaluations: Vec<Evaluation>,
}

struct Problem<'a> {
    s: &'a Settings,
    reference: RollHistory,
    window: (f64, f64),
    scratch: PathBuf,
    log: RefCell<Vec<Evaluation>>,
}

impl Problem<'_> {
    fn case(&self, factors: &[f64], plot: bool) -> Result<Case> {
        let mut o = self.s.overrides.clone();
        for (g, f) in self.s.groups.iter().zip(factors) {
            o.extend(g.overrides(*f));
        }
        if !plot {
            o.push("output.plot=false".into());
        }
        Case::load_with(&self.s.case_file, &o)
    }

    /// Runs the case at `factors` into `dir`; the residuals (run - reference) \[deg\] at
    /// the run's samples inside the window.
    fn residuals_in(&self, factors: &[f64], dir: &Path, plot: bool) -> Result<Vec<f64>> {
        if let Some(f) = factors.iter().find(|f| !(**f > 0.0) || !f.is_finite()) {
            bail!("factor {f} is not positive: a parameter keeps its sign");
        }
        let case = self.case(factors, plot)?;
        let r = run::run(&case, dir, false)?;
        let c = r.record.context("a study's run keeps its record")?.columns(&[Column::Time.name(), Column::Phi.name()])?;
        let (t0, t1) = self.window;
        let r: Vec<f64> = c[0]
            .iter()
            .zip(&c[1])
            .filter(|(t, _)| **t >= t0 - 1e-9 && **t <= t1 + 1e-9)
            .filter_map(|(t, p)| self.reference.at(*t).map(|m| p.to_degrees() - m))
            .collect();
        if r.is_empty() {
            bail!("the run has no samples inside the window {t0}-{t1} s");
        }
        Ok(r)
    }

    fn residuals(&self, factors: &[f64]) -> Result<Vec<f64>> {
        self.residuals_in(factors, &self.scratch, false)
    }
}

fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> std::result::Result<f64, argmin::core::Error> {
        // A point already run (the start, which is checked before the fit and is also a
        // vertex of the first simplex) is not run again.
        if let Some(e) = self.log.borrow().iter().find(|e| e.factors == *p) {
            return Ok(e.rms_deg.unwrap_or(f64::INFINITY));
        }
        let (rms_deg, error) = match self.residuals(p) {
            Ok(r) => (Some(rms(&r)), None),
            Err(e) => (None, Some(format!("{e:#}"))),
        };
        let mut log = self.log.borrow_mut();
        if self.s.verbose {
            let values: Vec<String> =
                self.s.groups.iter().zip(p).map(|(g, f)| format!("{} x {f:.5}", g.name())).collect();
            match (rms_deg, &error) {
                (Some(r), _) => eprintln!("identify: {:3}  {}  RMS {r:.4} deg", log.len() + 1, values.join(", ")),
                (None, Some(e)) => eprintln!("identify: {:3}  {}  failed: {e}", log.len() + 1, values.join(", ")),
                _ => {}
            }
        }
        log.push(Evaluation { factors: p.clone(), rms_deg, error });
        // A point that cannot run is never taken.
        Ok(rms_deg.unwrap_or(f64::INFINITY))
    }
}

/// The misfit window: the one asked for, checked against the run and the record, or
/// the overlap of the two.
fn window(case: &Case, reference: &RollHistory, asked: Option<(f64, f64)>) -> Result<(f64, f64)> {
    let rec = (reference.t.first().copied().unwrap_or(0.0), reference.t.last().copied().unwrap_or(0.0));
    let run = (case.start_time, case.end_time);
    let (t0, t1) = asked.unwrap_or((run.0.max(rec.0), run.1.min(rec.1)));
    if !(t1 > t0) {
        bail!("--window {t0},{t1}: the end must come after the start");
    }
    if t0 < run.0 - 1e-9 || t1 > run.1 + 1e-9 {
        bail!("--window {t0},{t1} is outside the run ({}-{} s)", run.0, run.1);
    }
    if t0 < rec.0 - 1e-9 || t1 > rec.1 + 1e-9 {
        bail!("--window {t0},{t1} is outside the measured record ({}-{} s)", rec.0, rec.1);
    }
    Ok((t0, t1))
}

/// Fits the factors; writes `identify.csv` (every evaluation), `identify.json`, and the
/// fitted run in `out/fitted/` (with its `roll.png` against the record).
pub fn identify(s: &Settings, out: &Path) -> Result<Fit> {
    // The study's folder is its alone while it runs.
    let _hold = crate::lock::hold(out)?;
    let case = Case::load_with(&s.case_file, &s.overrides)?;
    let Some(rc) = &case.reference else {
        bail!("`{}` has no `reference`: there is no measured roll to fit", s.case_file.display());
    };
    if !(s.step > 0.0 && s.step < 1.0) {
        bail!("--step {}: must lie between 0 and 1 (a fraction of each start value)", s.step);
    }
    if !(s.tol > 0.0) {
        bail!("--tol {}: must be positive", s.tol);
    }
    let reference = RollHistory::load(&case, rc)?;
    let window = window(&case, &reference, s.window)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let scratch = out.join("evaluation");
    let problem = Problem { s, reference, window, scratch: scratch.clone(), log: RefCell::new(Vec::new()) };

    let n = s.groups.len();
    let start = vec![1.0; n];
    // The start run must work: a fit from a point that cannot run means nothing.
    problem.cost(&start).map_err(|e| anyhow::anyhow!("{e}"))?;
    let first = problem.log.borrow()[0].clone();
    let Some(rms_start) = first.rms_deg else {
        bail!("the run at the start values: {}", first.error.unwrap_or_default());
    };
    let mut simplex = vec![start.clone()];
    for k in 0..n {
        let mut v = start.clone();
        v[k] += s.step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(s.tol).map_err(|e| anyhow::anyhow!("{e}"))?;
    let res = Executor::new(problem, solver)
        .configure(|st| st.max_iters(s.max_iterations))
        .run()
        .map_err(|e| anyhow::anyhow!("the fit stopped: {e}"))?;
    let iterations = res.state().get_iter();
    let termination = format!("{:?}", res.state().get_termination_status());
    let problem = res.problem.problem.expect("the executor hands the problem back");
    let evaluations = problem.log.borrow().clone();
    let best = evaluations
        .iter()
        .filter(|e| e.rms_deg.is_some())
        .min_by(|a, b| a.rms_deg.partial_cmp(&b.rms_deg).expect("finite"))
        .expect("the start ran")
        .clone();

    // The fitted run, kept with its plot.
    let rb = problem.residuals_in(&best.factors, &out.join("fitted"), true).context("the fitted run")?;
    // Jacobian of the residuals by central differences on each factor.
    let h = 1e-3;
    let mut jac = Vec::with_capacity(n);
    let mut jac_ok = true;
    for k in 0..n {
        let (mut up, mut dn) = (best.factors.clone(), best.factors.clone());
        up[k] += h;
        dn[k] -= h;
        match (problem.residuals(&up), problem.residuals(&dn)) {
            (Ok(a), Ok(b)) if a.len() == rb.len() && b.len() == rb.len() => {
                jac.push(a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * h)).collect::<Vec<f64>>())
            }
            _ => jac_ok = false,
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    let ssr: f64 = rb.iter().map(|x| x * x).sum();
    let (factor_range_10pct, correlation) = match jac_ok.then(|| normal_inverse(&jac)).flatten() {
        Some(inv) => (
            (0..n).map(|k| Some((0.21 * ssr * inv[(k, k)]).sqrt())).collect(),
            (0..n)
                .map(|i| (0..n).map(|j| Some(inv[(i, j)] / (inv[(i, i)] * inv[(j, j)]).sqrt())).collect())
                .collect(),
        ),
        None => (vec![None; n], vec![vec![None; n]; n]),
    };
    let fit = Fit {
        window,
        factors: best.factors.clone(),
        rms_start_deg: rms_start,
        rms_fitted_deg: rms(&rb),
        factor_range_10pct,
        correlation,
        iterations,
        termination,
        evaluations,
    };
    write_outputs(s, &fit, out)?;
    Ok(fit)
}

/// `(J^T J)^-1` for the Jacobian's columns, or None if it is singular.
fn normal_inverse(jac: &[Vec<f64>]) -> Option<nalgebra::DMatrix<f64>> {
    let n = jac.len();
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| jac[i].iter().zip(&jac[j]).map(|(x, y)| x * y).sum());
    a.try_inverse().filter(|m| (0..n).all(|k| m[(k, k)] > 0.0))
}

/// The fitted `KEY=VALUE` overrides.
pub fn fitted_overrides(s: &Settings, fit: &Fit) -> Vec<String> {
    s.groups.iter().zip(&fit.factors).flat_map(|(g, f)| g.overrides(*f)).collect()
}

fn write_outputs(s: &Settings, fit: &Fit, out: &Path) -> Result<()> {
    let mut header = vec!["evaluation".to_string()];
    for g in &s.groups {
        header.push(format!("factor {}", g.name()));
        header.extend(g.keys.iter().cloned());
    }
    header.extend(["rms_deg".to_string(), "error".to_string()]);
    let path = out.join("identify.csv");
    let mut w = csv::Writer::from_path(&path).with_context(|| format!("cannot write `{}`", path.display()))?;
    w.write_record(&header)?;
    for (i, e) in fit.evaluations.iter().enumerate() {
        let mut row = vec![i.to_string()];
        for (g, f) in s.groups.iter().zip(&e.factors) {
            row.push(format!("{f}"));
            row.extend(g.start.iter().map(|v| format!("{}", v * f)));
        }
        row.push(e.rms_deg.map(|r| format!("{r}")).unwrap_or_default());
        row.push(e.error.clone().unwrap_or_default());
        w.write_record(&row)?;
    }
    w.flush()?;

    let params: Vec<serde_json::Value> = s
        .groups
        .iter()
        .enumerate()
        .map(|(k, g)| {
            serde_json::json!({
                "keys": g.keys,
                "start": g.start,
                "factor": fit.factors[k],
                "fitted": g.start.iter().map(|v| v * fit.factors[k]).collect::<Vec<f64>>(),
                "range_10pct": fit.factor_range_10pct[k].map(|r| g.start.iter().map(|v| (v * r).abs()).collect::<Vec<f64>>()),
            })
        })
        .collect();
    let j = serde_json::json!({
        "case": s.case_file,
        "overrides": s.overrides,
        "window_s": [fit.window.0, fit.window.1],
        "params": params,
        "rms_start_deg": fit.rms_start_deg,
        "rms_fitted_deg": fit.rms_fitted_deg,
        "factor_correlation": fit.correlation,
        "iterations": fit.iterations,
        "evaluations": fit.evaluations.len(),
        "termination": fit.termination,
        "fitted_overrides": fitted_overrides(s, fit),
        "fitted_run": out.join("fitted"),
    });
    let path = out.join("identify.json");
    std::fs::write(&path, serde_json::to_string_pretty(&j)? + "\n").with_context(|| format!("cannot write `{}`", path.display()))?;
    Ok(())
}

/// The result as a text table for the terminal.
pub fn report(s: &Settings, fit: &Fit) -> String {
    let mut t = format!(
        "window {}-{} s: RMS {:.4} deg at the start, {:.4} deg fitted ({} evaluations, {} iterations, {})\n",
        fit.window.0,
        fit.window.1,
        fit.rms_start_deg,
        fit.rms_fitted_deg,
        fit.evaluations.len(),
        fit.iterations,
        fit.termination
    );
    t += "| key | start | fitted | +- for RMS +10% (others refitted) |\n|---|---|---|---|\n";
    for (k, g) in s.groups.iter().enumerate() {
        for (key, v) in g.keys.iter().zip(&g.start) {
            let range = fit.factor_range_10pct[k].map(|r| format!("{:.4}", (v * r).abs())).unwrap_or_else(|| "-".into());
            t += &format!("| {key} | {v} | {:.5} | {range} |\n", v * fit.factors[k]);
        }
    }
    if s.groups.len() > 1 {
        t += "factor correlation:\n";
        for row in &fit.correlation {
            let cells: Vec<String> = row.iter().map(|c| c.map(|x| format!("{x:+.3}")).unwrap_or_else(|| "-".into())).collect();
            t += &format!("  {}\n", cells.join("  "));
        }
    }
    t
}
