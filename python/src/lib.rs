//! `slosh._slosh`: the native part of the Python package `slosh` (python/slosh/ is the
//! rest; docs/python.md the guide). The Python side passes cases as a path or a JSON
//! text and gets summaries and tables back as JSON text and columns as bytes of native
//! f64, so no Python object crosses into the run but the components written in Python
//! ([`component::PyComponent`]). Every run and study releases the GIL while Rust works.
#![warn(missing_docs)]

mod component;

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use slosh::build::{Slots, FLUID, STRUCTURE};
use slosh::case::{Case, StructureConfig};
use slosh::record::Record;
use slosh::run::{Observer, RunOptions, INTERRUPTED};

use component::{PyComponent, PythonErrors};

/// A case as the Python side hands it over: a file (with `--set` overrides), or a JSON
/// document whose relative paths are relative to `base`.
fn load(path: Option<String>, document: Option<String>, base: Option<String>, overrides: &[String]) -> PyResult<Case> {
    let err = |e: anyhow::Error| PyValueError::new_err(format!("{e:#}"));
    match (path, document) {
        (Some(p), _) => Case::load_with(Path::new(&p), overrides).map_err(err),
        (None, Some(doc)) => {
            let v: serde_json::Value = serde_json::from_str(&doc).map_err(|e| PyValueError::new_err(format!("the case is not JSON: {e}")))?;
            let dir = base.map(PathBuf::from).unwrap_or_default();
            slosh::embed::case_from_document(v, &dir, overrides).map_err(err)
        }
        (None, None) => Err(PyValueError::new_err("give a case: a path or a dict")),
    }
}

/// A record's columns as bytes of native f64, one `bytes` per column.
fn columns<'py>(py: Python<'py>, r: &Record) -> PyResult<(Vec<String>, Vec<Bound<'py, PyBytes>>)> {
    let mut data = Vec::with_capacity(r.names().len());
    for n in r.names() {
        let c = r.column(n).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let bytes: Vec<u8> = c.iter().flat_map(|x| x.to_ne_bytes()).collect();
        data.push(PyBytes::new(py, &bytes));
    }
    Ok((r.names().to_vec(), data))
}

/// The observer that lets Python's signal handlers run while Rust works (the GIL is
/// released, so they would wait for the run's end otherwise), every 20 ms: the package's
/// SIGINT handler sets [`INTERRUPTED`], and the run stops after its step with the summary
/// `interrupted`, as `slosh run` does on Ctrl-C. A handler that raises (Python's own
/// SIGINT handler where the package's is not installed) stops it likewise.
struct Signals {
    last: Instant,
    raised: Option<PyErr>,
}

impl Observer for Signals {
    fn on_step(&mut self, _: &slosh::run::Step) -> anyhow::Result<()> {
        if self.last.elapsed() < Duration::from_millis(20) {
            return Ok(());
        }
        self.last = Instant::now();
        if let Err(e) = Python::with_gil(|py| py.check_signals()) {
            INTERRUPTED.store(true, Ordering::SeqCst);
            self.raised.get_or_insert(e);
        }
        Ok(())
    }
    fn on_finish(&mut self, _: &slosh::run::Finish) -> anyhow::Result<()> {
        Ok(())
    }
}

/// Stops the runs under way after their step, as Ctrl-C stops `slosh run` (what the
/// package's SIGINT handler calls).
#[pyfunction]
fn interrupt() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Runs a case (see `slosh.run`): returns a dict with `summary` (JSON text), `columns`
/// and `data` (the time series, a bytes of f64 per column), `coupling_columns` and
/// `coupling_data` (implicit schemes), `interrupted`, `out`, and for a run that failed
/// after its first step `failure` (the message) and `python_error` (the exception a
/// Python component raised, if that was the cause). A case that cannot run raises
/// ValueError with the program's message, or the exception of a Python component that
/// failed before the first step, with the message as its note.
#[pyfunction]
#[pyo3(signature = (path, document, base, overrides, out, overwrite, force, progress, structure, fluid))]
fn run<'py>(
    py: Python<'py>,
    path: Option<String>,
    document: Option<String>,
    base: Option<String>,
    overrides: Vec<String>,
    out: Option<String>,
    overwrite: bool,
    force: bool,
    progress: bool,
    structure: Option<Py<PyAny>>,
    fluid: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let case = load(path, document, base, &overrides)?;
    let errors: PythonErrors = Arc::new(Mutex::new(None));
    let mut slots = Slots::default();
    if let Some(s) = structure {
        slots.structure = Some(Box::new(PyComponent::new(py, STRUCTURE, s, errors.clone())?));
    }
    if let Some(f) = fluid {
        slots.fluid = Some(Box::new(PyComponent::new(py, FLUID, f, errors.clone())?));
    }
    // Into a folder, the case's checkpoint interval as `slosh run` takes it (a Python
    // component's state cannot be written, so not with one); in memory, none.
    let python = slots.structure.is_some() || slots.fluid.is_some();
    let checkpoint_every = if out.is_some() && !python { case.output.checkpoint_every } else { None };
    let opts = RunOptions { progress, overwrite, force, record: true, checkpoint_every, ..Default::default() };
    INTERRUPTED.store(false, Ordering::SeqCst);
    let (result, raised) = py.allow_threads(|| {
        let mut signals = Signals { last: Instant::now(), raised: None };
        let r = slosh::run::run_embedded(&case, out.as_deref().map(Path::new), &opts, slots, &mut [&mut signals]);
        (r, signals.raised)
    });
    INTERRUPTED.store(false, Ordering::SeqCst);
    let python_error = errors.lock().map(|mut e| e.take()).unwrap_or(None);
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            let msg = format!("{e:#}");
            return Err(match python_error {
                Some(pe) => {
                    let _ = pe.value(py).call_method1("add_note", (msg,));
                    pe
                }
                None => PyValueError::new_err(msg),
            });
        }
    };
    let d = PyDict::new(py);
    d.set_item("summary", serde_json::to_string(&r.summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?)?;
    let empty = Record::new(&slosh::run::COLUMNS);
    let (names, data) = columns(py, r.record.as_ref().unwrap_or(&empty))?;
    d.set_item("columns", names)?;
    d.set_item("data", data)?;
    if let Some(c) = &r.coupling {
        let (names, data) = columns(py, c)?;
        d.set_item("coupling_columns", names)?;
        d.set_item("coupling_data", data)?;
    }
    d.set_item("interrupted", r.interrupted)?;
    d.set_item("out", out)?;
    if let Some(f) = &r.failure {
        d.set_item("failure", format!("{f:#}"))?;
    }
    if let Some(pe) = python_error.or(raised) {
        d.set_item("python_error", pe.into_value(py))?;
    }
    Ok(d)
}

/// Checks a case as `slosh check` does (see `slosh.check`): the check as JSON text, or
/// ValueError with the program's message.
#[pyfunction]
#[pyo3(signature = (path, document, base, overrides, force))]
fn check(py: Python<'_>, path: Option<String>, document: Option<String>, base: Option<String>, overrides: Vec<String>, force: bool) -> PyResult<String> {
    let case = load(path, document, base, &overrides)?;
    let v = py.allow_threads(|| slosh::embed::check(&case, force)).map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    Ok(v.to_string())
}

/// The folder a study writes into: the one given, or a temporary one removed afterwards.
fn study_folder(out: Option<String>) -> PyResult<(PathBuf, Option<tempfile::TempDir>)> {
    match out {
        Some(o) => Ok((PathBuf::from(o), None)),
        None => {
            let t = tempfile::tempdir().map_err(|e| PyRuntimeError::new_err(format!("cannot create a temporary folder: {e}")))?;
            Ok((t.path().to_path_buf(), Some(t)))
        }
    }
}

/// `slosh stability` (see `slosh.stability`): one row per value as JSON text.
#[pyfunction]
#[pyo3(signature = (path, document, base, overrides, param, values, out, growth_tol, windows, end_time))]
fn stability(
    py: Python<'_>,
    path: Option<String>,
    document: Option<String>,
    base: Option<String>,
    overrides: Vec<String>,
    param: String,
    values: Vec<String>,
    out: Option<String>,
    growth_tol: f64,
    windows: usize,
    end_time: Option<f64>,
) -> PyResult<String> {
    let mut case = load(path, document, base, &overrides)?;
    if let Some(t) = end_time {
        case.end_time = t;
        case.validate().map_err(|e| PyValueError::new_err(format!("end_time: {e:#}")))?;
    }
    let (dir, _tmp) = study_folder(out)?;
    let points = py
        .allow_threads(|| slosh::stability::sweep(&case, &param, &values, &dir, growth_tol, windows))
        .map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    let num = |x: f64| if x.is_finite() { serde_json::json!(x) } else { serde_json::Value::Null };
    let rows: Vec<serde_json::Value> = points
        .iter()
        .map(|p| {
            let a = &p.assessment;
            serde_json::json!({
                "value": p.value, "x": p.x, "stable": a.stable, "growth_rate_1_s": num(a.growth_rate),
                "growth_phi_1_s": a.signal_growth.first().copied().map(num), "growth_phi_ddot_1_s": a.signal_growth.get(1).copied().map(num),
                "mean_iterations": num(a.mean_iterations), "max_iterations": a.max_iterations,
                "nonconverged_steps": a.nonconverged_steps, "steps": a.steps, "work_difference_j": num(a.work_difference),
                "error": a.error,
            })
        })
        .collect();
    Ok(serde_json::Value::Array(rows).to_string())
}

/// `slosh sweep` (see `slosh.sweep`): one row per value as JSON text.
#[pyfunction]
#[pyo3(signature = (path, document, base, overrides, param, values, out, progress))]
fn sweep(
    py: Python<'_>,
    path: Option<String>,
    document: Option<String>,
    base: Option<String>,
    overrides: Vec<String>,
    param: String,
    values: Vec<String>,
    out: Option<String>,
    progress: bool,
) -> PyResult<String> {
    let err = |e: anyhow::Error| PyValueError::new_err(format!("{e:#}"));
    if values.is_empty() {
        return Err(PyValueError::new_err("give at least one value"));
    }
    let cases = match (&path, &document) {
        (Some(p), _) => slosh::sweep::cases(Path::new(p), &overrides, &param, &values).map_err(err)?,
        _ => values
            .iter()
            .map(|v| {
                let mut o = overrides.clone();
                o.push(format!("{param}={v}"));
                load(None, document.clone(), base.clone(), &o).map_err(|e| PyValueError::new_err(format!("sweep point `{param}` = {v}: {e}")))
            })
            .collect::<PyResult<Vec<Case>>>()?,
    };
    let temporary = out.is_none();
    let (dir, _tmp) = study_folder(out)?;
    let points = py.allow_threads(|| slosh::sweep::sweep(&cases, &param, &values, &dir, progress)).map_err(err)?;
    let rows: Vec<serde_json::Value> = points
        .iter()
        .map(|p| {
            serde_json::json!({
                "value": p.value, "status": p.status,
                "max_abs_phi_deg_0_20": p.max_abs_phi_deg[0], "max_abs_phi_deg_0_30": p.max_abs_phi_deg[1], "max_abs_phi_deg_all": p.max_abs_phi_deg[2],
                "rms_vs_measured_deg": p.rms_vs_measured_deg, "mean_iterations": p.mean_iterations,
                "interface_work_difference_j": p.interface_work_difference_j, "particles": p.particles,
                "end_time_s": p.end_time_s, "wall_time_s": p.wall_time_s, "error": p.error,
                "dir": if temporary { None } else { Some(p.dir.display().to_string()) },
            })
        })
        .collect();
    Ok(serde_json::Value::Array(rows).to_string())
}

/// `slosh validate` (see `slosh.validate`): the merged study (`validation.json`'s
/// content) as JSON text. Its samples run as `slosh run` processes of the program that
/// `$SLOSH_PROGRAM` names ([`slosh::validate::program`]).
#[pyfunction]
#[pyo3(signature = (models, liquids, jobs, out, merge, sph, drive, calibrate, rig_from, cases, verbose))]
fn validate(
    py: Python<'_>,
    models: Vec<String>,
    liquids: Vec<String>,
    jobs: usize,
    out: String,
    merge: Option<String>,
    sph: String,
    drive: String,
    calibrate: bool,
    rig_from: Option<String>,
    cases: String,
    verbose: bool,
) -> PyResult<String> {
    let err = |e: anyhow::Error| PyValueError::new_err(format!("{e:#}"));
    let v = slosh::validate::Settings {
        models: slosh::validate::names("models", &models, &slosh::validate::MODELS).map_err(err)?,
        liquids: slosh::validate::names("liquids", &liquids, &slosh::validate::LIQUIDS).map_err(err)?,
        jobs,
        write_jobs: None,
        merge: merge.map(PathBuf::from),
        out: PathBuf::from(out),
        sph: sph.parse().map_err(err)?,
        drive: drive.parse().map_err(err)?,
        calibrate,
        rig_from: rig_from.map(PathBuf::from),
        cases: PathBuf::from(cases),
        verbose,
    };
    let report = py.allow_threads(|| slosh::validate::validate(&v)).map_err(err)?;
    serde_json::to_string(&report).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The mass motion of a case's `spheric_roll` structure, as the built-in roll model
/// follows it: `at(t)` gives `(xi, xi_dot, xi_ddot)` [m, m/s, m/s2].
#[pyclass(frozen, module = "slosh._slosh")]
struct MassMotion {
    law: Arc<dyn slosh_structure::MassMotion>,
}

#[pymethods]
impl MassMotion {
    /// The mass's position, velocity and acceleration at `t` [s].
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let s = self.law.at(t);
        (s.xi, s.xi_dot, s.xi_ddot)
    }
}

/// The mass motion of a case (see [`MassMotion`]).
#[pyfunction]
#[pyo3(signature = (path, document, base, overrides))]
fn mass_motion(path: Option<String>, document: Option<String>, base: Option<String>, overrides: Vec<String>) -> PyResult<MassMotion> {
    let case = load(path, document, base, &overrides)?;
    let StructureConfig::SphericRoll { mass_motion, .. } = &case.structure else {
        return Err(PyValueError::new_err("the case's structure is not a spheric_roll: it has no mass motion"));
    };
    let law = slosh::build::mass_motion(&case, mass_motion).map_err(|e| PyValueError::new_err(format!("{e:#}")))?;
    Ok(MassMotion { law })
}

/// The module.
#[pymodule]
fn _slosh(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(mass_motion, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(interrupt, m)?)?;
    m.add_class::<MassMotion>()?;
    m.add("COLUMNS", slosh::run::COLUMNS.to_vec())?;
    Ok(())
}
