//! End-to-end tests of `slosh analyse`: the energy budget of a coupled run closes, the
//! moment inferred from the measured empty-tank roll is nearly zero (the roll model is
//! right without a liquid), the measured water roll's figures, and bad input.

use crate::common::{command, root};

use std::path::Path;
use std::process::Command;

fn run(cmd: &mut Command) -> (bool, String) {
    let out = cmd.output().expect("slosh runs");
    (out.status.success(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

/// The rows of `analysis.csv` of one source.
fn rows(dir: &Path, source: &str) -> Vec<csv::StringRecord> {
    let mut rdr = csv::Reader::from_path(dir.join("analysis.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    assert_eq!(&h[0], "source");
    rdr.records().map(|r| r.unwrap()).filter(|r| &r[0] == source).collect()
}

fn col(dir: &Path, name: &str) -> usize {
    let mut rdr = csv::Reader::from_path(dir.join("analysis.csv")).unwrap();
    rdr.headers().unwrap().iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"))
}

fn num(r: &csv::StringRecord, i: usize) -> f64 {
    r[i].parse().unwrap()
}

#[test]
fn a_coupled_runs_budget_closes_and_the_measured_water_roll_is_read_back() {
    let tmp = tempfile::tempdir().unwrap();
    let case = root().join("cases/spheric9_water_linear.json");
    let run_dir = tmp.path().join("linear");
    let (ok, text) = run(command().arg("run").arg(&case).arg("--out").arg(&run_dir).arg("--quiet"));
    assert!(ok, "{text}");
    let out = tmp.path().join("analysis");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--run").arg(&run_dir).arg("--out").arg(&out));
    assert!(ok, "{text}");
    println!("{text}");
    for f in ["analysis.csv", "analysis.json", "analysis.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let (amp, wl, wd, wf, de, err) =
        (col(&out, "amplitude_deg"), col(&out, "work_liquid_j"), col(&out, "work_drive_j"), col(&out, "work_friction_j"), col(&out, "energy_change_j"), col(&out, "balance_error_j"));
    // The coupled run: the roll's energy changes by exactly the work done on it.
    let lin = rows(&out, "linear");
    assert_eq!(lin.len(), 8, "4 s windows over 31.5 s");
    for r in &lin {
        let scale = num(r, wd).abs().max(num(r, wl).abs()).max(0.05);
        assert!(num(r, err).abs() < 1e-3 * scale, "budget of {:?} misses {} J", &r, num(r, err));
        assert!(num(r, wf) < 0.0);
    }
    // The measured water roll: the windows' amplitudes are the record's, and the
    // liquid takes energy out of the roll in every window.
    let meas = rows(&out, "measured, water (moment inferred)");
    assert_eq!(meas.len(), 8);
    let max20 = meas.iter().filter(|r| num(r, 1) < 19.9).map(|r| num(r, amp)).fold(0.0, f64::max);
    let max_all = meas.iter().map(|r| num(r, amp)).fold(0.0, f64::max);
    assert!((max20 - 7.94).abs() < 0.01 && (max_all - 9.47).abs() < 0.01, "record maxima {max20} {max_all} (SPEC: 7.94, 9.47)");
    for r in &meas {
        assert!(num(r, wl) < -0.3, "the water must damp the roll: {:?}", r);
        // The inferred moment closes the budget up to the derivatives' smoothing.
        assert!(num(r, err).abs() < 0.01 * num(r, wd).abs() + 0.005, "inferred budget off by {} J", num(r, err));
        let _ = num(r, de);
    }
}

#[test]
fn the_roll_model_needs_almost_no_moment_to_follow_the_measured_empty_tank() {
    // SPEC: the model lands within about 0.5 deg RMS of the measured empty roll; read
    // backwards, the moment it needs besides its own does a few per cent of the drive's
    // work, and its equivalent stiffness and damping are small against the water's
    // (k_eq about 15 N m/rad and c_eq 5-10 N m s/rad in the same analysis).
    let tmp = tempfile::tempdir().unwrap();
    let case = root().join("cases/spheric9_empty.json");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--out").arg(tmp.path()).arg("--window").arg("5"));
    assert!(ok, "{text}");
    println!("{text}");
    let (wl, wd) = (col(tmp.path(), "work_liquid_j"), col(tmp.path(), "work_drive_j"));
    let (k, c) = (col(tmp.path(), "stiffness_nm_rad"), col(tmp.path(), "damping_nm_s_rad"));
    let meas = rows(tmp.path(), "measured, empty tank (moment inferred)");
    assert_eq!(meas.len(), 7);
    for r in &meas {
        let share = num(r, wl) / num(r, wd);
        assert!(share.abs() < 0.04, "the empty tank needs {:.1}% of the drive's work besides the model", 100.0 * share);
        assert!(num(r, k).abs() < 1.5 && num(r, c).abs() < 0.6, "empty tank k_eq {} c_eq {}", num(r, k), num(r, c));
    }
}

#[test]
fn bad_analyses_are_refused_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let case = root().join("cases/spheric9_water_linear.json");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--window").arg("0").arg("--out").arg(tmp.path()));
    assert!(!ok && text.contains("--window"), "{text}");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--run").arg(tmp.path().join("nowhere")).arg("--out").arg(tmp.path()));
    assert!(!ok && text.contains("nowhere") && text.contains("timeseries.csv"), "{text}");
    let forced = root().join("cases/verify/forced_roll_water_31s.json");
    let (ok, text) = run(command().arg("analyse").arg(&forced).arg("--out").arg(tmp.path()));
    assert!(!ok && text.contains("structure.model"), "{text}");
    assert!(!text.contains("panicked"), "{text}");
}

#[test]
fn a_runs_lag_and_amplitude_against_the_measured_roll_are_recovered() {
    // A made-up run: the measured water roll, 60 ms late and 25% larger.
    let (lag, ratio) = (0.060, 1.25);
    let c = crate::common::columns(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &["t_s", "roll_water_deg"]);
    let (t, phi) = (&c[0], &c[1]);
    let shift = (lag / 1e-3f64).round() as usize;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("late");
    std::fs::create_dir_all(&dir).unwrap();
    let mut w = csv::Writer::from_path(dir.join("timeseries.csv")).unwrap();
    w.write_record(["t_s", "phi_rad", "phi_dot_rad_s", "q_fluid_nm"]).unwrap();
    let p = |i: usize| if i >= shift { ratio * phi[i - shift].to_radians() } else { 0.0 };
    for i in 0..t.len() {
        let d = if i + 1 < t.len() && i > 0 { (p(i + 1) - p(i - 1)) / (t[i + 1] - t[i - 1]) } else { 0.0 };
        w.write_record([t[i].to_string(), p(i).to_string(), d.to_string(), "0".into()]).unwrap();
    }
    w.flush().unwrap();
    let out = tmp.path().join("analysis");
    let case = root().join("cases/spheric9_water.json");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--run").arg(&dir).arg("--out").arg(&out));
    assert!(ok, "{text}");
    let (l, r) = (col(&out, "lag_vs_measured_s"), col(&out, "amplitude_ratio_vs_measured"));
    let late = rows(&out, "late");
    assert_eq!(late.len(), 8);
    for row in &late {
        assert!((num(row, l) - lag).abs() < 2e-4, "lag {} s, made {lag} s", num(row, l));
        assert!((num(row, r) - ratio).abs() < 2e-3, "ratio {}, made {ratio}", num(row, r));
    }
    // The measured roll has no lag against itself: the cells are empty.
    assert!(rows(&out, "measured, water (moment inferred)").iter().all(|row| row[l].is_empty()));
}

#[test]
fn the_simulated_empty_tank_keeps_in_phase_with_the_measured_one() {
    let tmp = tempfile::tempdir().unwrap();
    let case = root().join("cases/spheric9_empty.json");
    let run_dir = tmp.path().join("empty");
    let (ok, text) = run(command().arg("run").arg(&case).arg("--out").arg(&run_dir).arg("--quiet"));
    assert!(ok, "{text}");
    let out = tmp.path().join("analysis");
    let (ok, text) = run(command().arg("analyse").arg(&case).arg("--run").arg(&run_dir).arg("--window").arg("5").arg("--out").arg(&out));
    assert!(ok, "{text}");
    let (l, r) = (col(&out, "lag_vs_measured_s"), col(&out, "amplitude_ratio_vs_measured"));
    let rs = rows(&out, "empty");
    assert_eq!(rs.len(), 7);
    for row in &rs {
        // SPEC: the roll model follows the measured empty roll within about 0.5 deg RMS.
        assert!(num(row, l).abs() < 0.005, "the empty tank is {} ms late", 1e3 * num(row, l));
        assert!((num(row, r) - 1.0).abs() < 0.08, "the empty tank's amplitude ratio {}", num(row, r));
    }
}
