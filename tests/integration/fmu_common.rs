//! Helpers shared by the FMU tests: the program, the Python of the cross-checks, the
//! exported FMU, CSV reading.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The repository root and the `slosh` program under test (the shared helpers).
pub use crate::common::{command as slosh, root};

/// The Python with fmpy and pythonfmu; the tests fail (not skip) without it.
pub fn python() -> PathBuf {
    let p = std::env::var_os("SLOSH_PYTHON").expect(
        "SLOSH_PYTHON is not set: run the tests with scripts/test.sh, which creates .venv with fmpy and pythonfmu and exports it",
    );
    let p = PathBuf::from(p);
    assert!(p.exists(), "SLOSH_PYTHON = {} does not exist", p.display());
    p
}

/// Runs `tests/python/fmpy_check.py` with `args`; returns its standard output.
pub fn fmpy(args: &[&str]) -> String {
    let script = root().join("tests/python/fmpy_check.py");
    let out = Command::new(python()).arg(&script).args(args).output().expect("cannot run the Python helper");
    assert!(
        out.status.success(),
        "fmpy_check.py {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A scratch folder for one test, emptied first (named after the test binary and the
/// test, so that runs do not pile up). The tests are threads of one process: a name
/// asked for twice in it panics, so that two tests never empty each other's folder.
pub fn scratch(name: &str) -> PathBuf {
    static TAKEN: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    {
        let mut taken = TAKEN.lock().unwrap_or_else(|e| e.into_inner());
        assert!(!taken.iter().any(|n| n == name), "the scratch folder {name} is another test's");
        taken.push(name.to_string());
    }
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The folder where `slosh fmu export` wrote its FMUs, once per test process.
fn export_dir() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("export");
        let out = slosh().args(["fmu", "export", "--out"]).arg(&dir).output().unwrap();
        assert!(out.status.success(), "slosh fmu export failed: {}", String::from_utf8_lossy(&out.stderr));
        dir
    })
    .clone()
}

/// `RollSdof.fmu` (FMI 2.0) exported with `slosh fmu export`.
pub fn exported_fmu() -> PathBuf {
    let p = export_dir().join("RollSdof.fmu");
    assert!(p.is_file());
    p
}

/// `RollSdof-fmi3.fmu` (FMI 3.0) exported with `slosh fmu export`.
pub fn exported_fmu3() -> PathBuf {
    let p = export_dir().join("RollSdof-fmi3.fmu");
    assert!(p.is_file());
    p
}

/// `LinearRollPy.fmu` built once per test process with `pythonfmu build`.
pub fn python_fmu() -> PathBuf {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let dir = scratch("pythonfmu");
        let out = Command::new(python())
            .args(["-m", "pythonfmu", "build", "-f"])
            .arg(root().join("tests/python/LinearRollPy.py"))
            .arg("-d")
            .arg(&dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "pythonfmu build failed: {}", String::from_utf8_lossy(&out.stderr));
        let p = dir.join("LinearRollPy.fmu");
        assert!(p.is_file());
        p
    })
    .clone()
}

/// Runs a case with `slosh run`; returns the output folder.
pub fn run_case(case: &Path, out: &Path) -> PathBuf {
    let o = slosh().arg("run").arg(case).arg("--out").arg(out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "slosh run {} failed: {}", case.display(), String::from_utf8_lossy(&o.stderr));
    out.to_path_buf()
}

/// Columns of a CSV file by name.
pub fn columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h = r.headers().unwrap().clone();
    let idx: Vec<usize> =
        names.iter().map(|n| h.iter().position(|x| x == *n).unwrap_or_else(|| panic!("{}: no column {n}", path.display()))).collect();
    let mut cols = vec![Vec::new(); names.len()];
    for rec in r.records() {
        let rec = rec.unwrap();
        for (k, &i) in idx.iter().enumerate() {
            cols[k].push(rec[i].parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// Largest |a - b| over paired series of equal times; panics if the times differ.
pub fn max_diff(t_a: &[f64], a: &[f64], t_b: &[f64], b: &[f64]) -> f64 {
    assert_eq!(t_a.len(), t_b.len(), "the two runs have different numbers of communication points");
    let mut m = 0.0f64;
    for i in 0..t_a.len() {
        assert!((t_a[i] - t_b[i]).abs() < 1e-12, "time {} vs {} at row {i}", t_a[i], t_b[i]);
        m = m.max((a[i] - b[i]).abs());
        assert!(a[i].is_finite() && b[i].is_finite(), "non-finite value at row {i}");
    }
    m
}
