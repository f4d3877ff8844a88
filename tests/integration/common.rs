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

/// An independent integration of the SPEC's roll equation, sharing no code with the
/// project: Moreau-Jean time stepping (semi-implicit Euler with the dry friction as a
/// set-valued force, which sticks exactly) at a step of 10 microseconds, with the
/// measured mass motion interpolated linearly, with the SPEC's parameters (the
/// benchmark's data, `cases/data/spheric9.json`) and dry friction moment `k_df` [N m].
/// Samples (t [s], phi [deg]) every millisecond.
pub fn independent_empty_tank(t_end: f64, k_df: f64) -> Vec<(f64, f64)> {
    independent_empty_tank_with(t_end, k_df, slosh_spheric9::data().rig.b_phi)
}

/// [`independent_empty_tank`] with the linear damping `b_phi` [N m s/rad] too.
pub fn independent_empty_tank_with(t_end: f64, k_df: f64, b: f64) -> Vec<(f64, f64)> {
    let c = columns(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &["t_s", "xi_m", "dxi_dt_m_s"]);
    let (tt, xi, xd) = (&c[0], &c[1], &c[2]);
    let data = slosh_spheric9::data();
    let (i0, m, s_g, g) = (data.rig.i0, data.rig.m, data.rig.s_g, data.gravity);
    let h = 1e-5;
    let n = (t_end / h).round() as usize;
    let dt_table = tt[1] - tt[0];
    let (mut phi, mut v) = (0.0f64, 0.0f64);
    let mut out = Vec::new();
    for k in 0..n {
        let t = (k as f64 + 0.5) * h;
        let j = ((t / dt_table) as usize).min(tt.len() - 2);
        let s = (t - tt[j]) / dt_table;
        let x = xi[j] + s * (xi[j + 1] - xi[j]);
        let xdot = xd[j] + s * (xd[j + 1] - xd[j]);
        let inertia = i0 + m * x * x;
        // Moment without friction at the mid-step position.
        let phi_mid = phi + 0.5 * h * v;
        let mom = -2.0 * m * x * xdot * v + g * s_g * phi_mid.sin() - m * g * x * phi_mid.cos() - b * v;
        let v_free = v + h * mom / inertia;
        let dv_friction = h * k_df / inertia;
        v = if v_free.abs() <= dv_friction { 0.0 } else { v_free - dv_friction * v_free.signum() };
        phi = phi_mid + 0.5 * h * v;
        if (k + 1) % 100 == 0 {
            out.push(((k + 1) as f64 * h, phi.to_degrees()));
        }
    }
    out
}
