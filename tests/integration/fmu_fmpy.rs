//! Cross-checks of the exported roll FMU and of the importer against fmpy (FMI's
//! reference Python tool), with the Python side in `tests/python/fmpy_check.py`.

use crate::fmu_common::*;

#[test]
fn fmpy_validate_finds_no_problem() {
    for fmu in [exported_fmu(), exported_fmu3()] {
        let problems: Vec<String> = serde_json::from_str(&fmpy(&["validate", fmu.to_str().unwrap()])).unwrap();
        assert!(problems.is_empty(), "fmpy validate found in {}: {problems:#?}", fmu.display());
    }
}

/// fmpy runs the FMU of the empty tank (Q_fluid = 0, the measured mass motion) for the
/// whole case; the roll matches `slosh run cases/spheric9_empty.json` at every 1 ms point.
/// Not to the bit: simulate_fmu's steps are `(n+1) h - n h`, not exactly `h`, so the mass
/// law is sampled at times a few ulps apart (about 1e-11 rad after 31.5 s).
#[test]
fn fmpy_empty_tank_matches_native_run() {
    empty_tank_through_fmpy(&exported_fmu(), "fmpy-empty");
}

/// The same with the FMI 3.0 FMU (the same library behind fmi3* functions).
#[test]
fn fmpy_empty_tank_matches_native_run_fmi3() {
    empty_tank_through_fmpy(&exported_fmu3(), "fmpy-empty-fmi3");
}

fn empty_tank_through_fmpy(fmu: &std::path::Path, name: &str) {
    let dir = scratch(name);
    let native = run_case(&root().join("cases/spheric9_empty.json"), &dir.join("native"));
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad", "phi_dot_rad_s", "xi_m"]);
    let out = dir.join("fmpy.csv");
    fmpy(&["simulate", fmu.to_str().unwrap(), out.to_str().unwrap(), "31.5", "0.001"]);
    let f = columns(&out, &["time", "phi", "phi_dot", "xi"]);
    assert_eq!(n[0].len(), 31501);
    let d_phi = max_diff(&n[0], &n[1], &f[0], &f[1]);
    let d_dot = max_diff(&n[0], &n[2], &f[0], &f[2]);
    let d_xi = max_diff(&n[0], &n[3], &f[0], &f[3]);
    println!("fmpy ({name}) vs native, empty tank: max |dphi| = {d_phi:e} rad, |dphi_dot| = {d_dot:e} rad/s, |dxi| = {d_xi:e} m");
    assert!(d_phi <= 1e-9 && d_dot <= 1e-9 && d_xi <= 1e-9);
    // Not a trivial agreement: the tank rolls by tens of degrees.
    let peak = n[1].iter().fold(0.0f64, |m, x| m.max(x.abs())).to_degrees();
    assert!(peak > 30.0, "peak roll {peak} deg");
}

/// The table law played at another mean period (`table_period`, the case file's
/// `structure.mass_motion.period`, as the liquid cases drive): fmpy's run of the FMU with
/// it matches `slosh run` of the empty tank with the same period, and differs from the
/// run as recorded (the parameter is not ignored).
#[test]
fn fmpy_plays_the_table_at_the_liquid_runs_period() {
    let dir = scratch("fmpy-period");
    let native = dir.join("native");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(["run", "cases/spheric9_empty.json", "--quiet", "--set", "structure.mass_motion.period=1.9449", "--set", "end_time=31", "--out"])
        .arg(&native)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad", "xi_m"]);
    for (fmu, tag) in [(exported_fmu(), "2"), (exported_fmu3(), "3")] {
        let out = dir.join(format!("fmpy{tag}.csv"));
        fmpy(&["simulate", fmu.to_str().unwrap(), out.to_str().unwrap(), "31", "0.001", "--start", "table_period=1.9449"]);
        let f = columns(&out, &["time", "phi", "xi"]);
        let (d_phi, d_xi) = (max_diff(&n[0], &n[1], &f[0], &f[1]), max_diff(&n[0], &n[2], &f[0], &f[2]));
        println!("fmpy (FMI {tag}) at table_period 1.9449 s vs native: max |dphi| = {d_phi:e} rad, |dxi| = {d_xi:e} m");
        assert!(d_phi <= 1e-9 && d_xi <= 1e-9, "FMI {tag}: {d_phi} {d_xi}");
    }
    let recorded = run_case(&root().join("cases/spheric9_empty.json"), &dir.join("recorded"));
    let r = columns(&recorded.join("timeseries.csv"), &["t_s", "phi_rad"]);
    let k = n[0].len();
    assert!(max_diff(&n[0], &n[1], &r[0][..k], &r[1][..k]) > 1e-2, "the period changed nothing");
}

/// A moment history `Q(t_k)` sampled at every communication point, written exactly.
fn write_q_table(path: &std::path::Path, end: f64, dt: f64) {
    let n = (end / dt).round() as usize;
    let mut s = String::from("t_s,Q_fluid\n");
    for k in 0..=n {
        let t = k as f64 * dt;
        let q = 4.0 * (2.1 * t).sin() + 1.5 * (7.3 * t).cos() - 0.5;
        s.push_str(&format!("{t:?},{q:?}\n"));
    }
    std::fs::write(path, s).unwrap();
}

fn q_case(dir: &std::path::Path, scheme: &str, end: f64) -> std::path::PathBuf {
    let case = serde_json::json!({
        "name": format!("q_{scheme}"),
        "end_time": end,
        "coupling": { "scheme": scheme, "dt": 0.001 },
        "structure": { "model": "spheric_roll",
            "mass_motion": { "law": "table", "file": root().join("cases/data/spheric9_T1-94_A100mm.csv") } },
        "fluid": { "model": "table", "file": dir.join("q.csv"), "column": "Q_fluid" },
        "output": { "every": 1, "plot": false }
    });
    let p = dir.join(format!("q_{scheme}.json"));
    std::fs::write(&p, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    p
}

/// The same with a time-varying Q_fluid. Natively the table feeds the structure through
/// the fluid slot; the staggered scheme gives the structure `Q(t_k)` and the slope to
/// `Q(t_k+1)` over each step. fmpy's FMU2Slave sets `Q(t_k)` and that same forward
/// slope through fmi2SetRealInputDerivatives before each step (see fmpy_check.py for
/// why not simulate_fmu), with the native master's times and steps. (Not quite to the
/// bit: the native table is read at `t_k + h`, a few ulps from the sample time `t_k+1`.)
#[test]
fn fmpy_time_varying_q_ramp_matches_native_staggered() {
    let dir = scratch("fmpy-q-ramp");
    write_q_table(&dir.join("q.csv"), 10.0, 0.001);
    let native = run_case(&q_case(&dir, "explicit_serial", 10.0), &dir.join("native"));
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad", "q_fluid_nm"]);
    let out = dir.join("fmpy.csv");
    let q = dir.join("q.csv");
    fmpy(&["simulate", exported_fmu().to_str().unwrap(), out.to_str().unwrap(), "10", "0.001", "--input", q.to_str().unwrap(), "--mode", "ramp"]);
    let f = columns(&out, &["time", "phi"]);
    let d = max_diff(&n[0], &n[1], &f[0], &f[1]);
    println!("fmpy vs native, Q ramped over steps: max |dphi| = {d:e} rad");
    assert!(d <= 1e-9);
    // The moment matters: without it the roll differs by far more than the tolerance.
    let empty = run_case(&root().join("cases/spheric9_empty.json"), &dir.join("empty"));
    let e = columns(&empty.join("timeseries.csv"), &["phi_rad"]);
    let effect = n[1].iter().zip(&e[0]).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(effect > 1e-3, "Q_fluid changed the roll by only {effect}");
}

/// Held input: Jacobi (explicit_parallel) natively holds `Q(t_k)` over the step, as
/// fmpy does with the plain samples and no input derivatives.
#[test]
fn fmpy_time_varying_q_held_matches_native_jacobi() {
    let dir = scratch("fmpy-q-held");
    write_q_table(&dir.join("q.csv"), 10.0, 0.001);
    let native = run_case(&q_case(&dir, "explicit_parallel", 10.0), &dir.join("native"));
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad"]);
    let out = dir.join("fmpy.csv");
    let q = dir.join("q.csv");
    fmpy(&["simulate", exported_fmu().to_str().unwrap(), out.to_str().unwrap(), "10", "0.001", "--input", q.to_str().unwrap(), "--mode", "held"]);
    let f = columns(&out, &["time", "phi"]);
    let d = max_diff(&n[0], &n[1], &f[0], &f[1]);
    println!("fmpy vs native, Q held over steps: max |dphi| = {d:e} rad");
    assert!(d <= 1e-9);
}

/// Rollback through fmpy: get state, step, set state, step again with the same input;
/// through a serialised copy; and across the stick/slip transitions.
#[test]
fn fmpy_rollback_is_bit_identical_across_stick_slip() {
    rollback_through_fmpy(&exported_fmu());
}

/// The same through fmpy's FMI 3.0 slave.
#[test]
fn fmpy_rollback_is_bit_identical_across_stick_slip_fmi3() {
    rollback_through_fmpy(&exported_fmu3());
}

fn rollback_through_fmpy(fmu: &std::path::Path) {
    let v: serde_json::Value = serde_json::from_str(&fmpy(&["rollback", fmu.to_str().unwrap()])).unwrap();
    println!("rollback ({}): {} checks, {} transitions, first ones {}", fmu.display(), v["checks"], v["n_transitions"], v["transitions"]);
    assert_eq!(v["mismatches"].as_array().unwrap().len(), 0, "mismatches: {}", v["mismatches"]);
    let checks = v["checks"].as_u64().unwrap();
    assert!(checks >= 24);
    // The restored state is really used: another input from it gives other numbers.
    assert_eq!(v["differs_with_other_input"].as_u64().unwrap(), checks);
    let tr = v["transitions"].as_array().unwrap();
    assert!(
        tr.iter().any(|t| t["phi_dot_before"].as_f64() == Some(0.0) && t["phi_dot_after"].as_f64() != Some(0.0)),
        "no stick -> slip transition was crossed: {tr:?}"
    );
    assert!(tr.iter().any(|t| t["phi_dot_before"].as_f64().unwrap() * t["phi_dot_after"].as_f64().unwrap() < 0.0), "no reversal crossed");
}

/// A third-party FMU, built with PythonFMU in the test: fmpy and the importer give the
/// same free decay, which also matches the closed form of the linear roll.
#[test]
fn pythonfmu_linear_roll_fmpy_and_importer_agree() {
    let dir = scratch("pythonfmu-run");
    let fmu = python_fmu();
    let out = dir.join("fmpy.csv");
    fmpy(&["simulate", fmu.to_str().unwrap(), out.to_str().unwrap(), "5", "0.001", "--start", "phi_start=0.2"]);
    let f = columns(&out, &["time", "phi"]);
    let case = serde_json::json!({
        "name": "pythonfmu", "end_time": 5.0, "coupling": { "dt": 0.001 },
        "structure": { "model": "fmu", "file": fmu, "parameters": { "phi_start": 0.2 } },
        "output": { "every": 1, "plot": false }
    });
    let p = dir.join("case.json");
    std::fs::write(&p, case.to_string()).unwrap();
    let native = run_case(&p, &dir.join("slosh"));
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad"]);
    let d = max_diff(&n[0], &n[1], &f[0], &f[1]);
    println!("PythonFMU linear roll, fmpy vs slosh importer: max |dphi| = {d:e} rad");
    assert!(d <= 1e-9);
    // Independent reference: the damped oscillator's closed form.
    let (i, c, k, phi0) = (26.9f64, 0.326f64, 286.452f64, 0.2f64);
    let s = c / (2.0 * i);
    let wd = (k / i - s * s).sqrt();
    let exact = |t: f64| phi0 * (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin());
    let e = n[0].iter().zip(&n[1]).fold(0.0f64, |m, (t, p)| m.max((p - exact(*t)).abs()));
    println!("PythonFMU linear roll vs closed form: max |dphi| = {e:e} rad");
    assert!(e < 1e-9);
}
