//! Shared helpers of the end-to-end tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `slosh` program under test, to be given arguments.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slosh"))
}

/// Runs the `slosh` program with arguments.
pub fn slosh(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slosh")).args(args).current_dir(root()).output().expect("cannot start slosh")
}

/// Reads named columns of a CSV file.
pub fn columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let h = rdr.headers().unwrap().clone();
    let idx: Vec<usize> = names.iter().map(|n| h.iter().position(|x| x == *n).unwrap_or_else(|| panic!("no column {n}"))).collect();
    let mut out = vec![Vec::new(); names.len()];
    for r in rdr.records() {
        let r = r.unwrap();
        for (k, &i) in idx.iter().enumerate() {
            out[k].push(r[i].parse::<f64>().unwrap_or(f64::NAN));
        }
    }
    out
}

/// Reads a JSON file.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Asserts a failed run: non-zero exit, no panic, and every `needle` in stderr.
pub fn assert_fails_with(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, got success; stderr: {err}");
    assert!(!err.contains("panicked"), "panic instead of an error: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}
