//! `slosh sweep` end to end: each point is the run its value describes (checked
//! against an independent integration), a failing point is recorded and the others
//! kept, and a bad value is refused before anything runs.

use crate::common::*;

use slosh_reference::empty_tank::{independent_empty_tank, EmptyTank};

#[test]
fn a_dry_friction_sweep_of_the_empty_tank_matches_independent_integrations() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = slosh(&[
        "sweep",
        "cases/spheric9_empty.json",
        "--param",
        "structure.params.K_df",
        "--values",
        "0, 0.54,1.08",
        "--set",
        "end_time=20",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let table = json(&out.join("sweep.json"));
    assert_eq!(table["param"], "structure.params.K_df");
    // The measured empty roll's maximum over 0-20 s (SPEC: 24.62 deg), read from the record.
    assert!((table["measured_max_abs_phi_deg"]["0-20"].as_f64().unwrap() - 24.62).abs() < 0.01);
    assert!(table["measured_max_abs_phi_deg"]["0-30"].is_null(), "the runs end at 20 s");

    let points = table["points"].as_array().unwrap();
    assert_eq!(points.len(), 3);
    let mut maxima = Vec::new();
    for (p, k_df) in points.iter().zip([0.0, 0.54, 1.08]) {
        assert_eq!(p["status"], "completed");
        let max20 = p["max_abs_phi_deg"][0].as_f64().unwrap();
        let reference = independent_empty_tank(20.0, k_df);
        let ref_max = reference.iter().fold(0.0f64, |m, q| m.max(q.1.abs()));
        assert!((max20 - ref_max).abs() < EmptyTank::TOLERANCE_DEG, "K_df = {k_df}: sweep {max20} deg, independent {ref_max} deg");
        // Each point's own run folder holds its time series.
        let dir = std::path::PathBuf::from(p["dir"].as_str().unwrap());
        assert!(dir.join("timeseries.csv").is_file() && dir.join("summary.json").is_file());
        maxima.push(max20);
    }
    // More friction, less roll (the SPEC's values in the middle: within 0.5 deg RMS of the record).
    assert!(maxima[0] > maxima[1] && maxima[1] > maxima[2], "{maxima:?}");
    assert!(points[1]["rms_vs_measured_deg"].as_f64().unwrap() < 0.5);

    let c = columns(&out.join("sweep.csv"), &["max_abs_phi_deg_0_20", "wall_time_s"]);
    assert_eq!(c[0].len(), 3);
    for (a, p) in c[0].iter().zip(points) {
        assert!((a - p["max_abs_phi_deg"][0].as_f64().unwrap()).abs() < 1e-12);
    }
    assert!(std::fs::read_to_string(out.join("sweep.md")).unwrap().contains("| 0.54 | completed | "));
    assert!(out.join("roll_all.png").metadata().unwrap().len() > 1000);
}

#[test]
fn a_failing_point_is_recorded_and_the_others_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    // One iteration cannot converge an implicit step of the rigid-liquid model problem;
    // the case stops on non-convergence.
    let o = slosh(&[
        "sweep",
        "cases/verify/rigid_liquid_linear.json",
        "--param",
        "coupling.implicit.max_iterations",
        "--values",
        "200,1",
        "--set",
        "coupling.scheme=implicit",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_fails_with(&o, &["1 of 2 sweep points failed", "coupling.implicit.max_iterations = 1"]);
    let table = json(&out.join("sweep.json"));
    let points = table["points"].as_array().unwrap();
    assert_eq!(points[0]["status"], "completed");
    // A free oscillation from 5 deg with light damping: its largest angle is the start.
    assert!((points[0]["max_abs_phi_deg"][2].as_f64().unwrap() - 5.0).abs() < 1e-9);
    assert_eq!(points[1]["status"], "failed");
    assert!(points[1]["error"].as_str().unwrap().contains("did not converge"), "{}", points[1]["error"]);
}

#[test]
fn bad_values_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = slosh(&[
        "sweep",
        "cases/spheric9_empty.json",
        "--param",
        "structure.params.K_df",
        "--values",
        "0.54,-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_fails_with(&o, &["sweep point `structure.params.K_df` = -1", "K_df"]);
    assert!(!out.exists(), "no point ran");
    let o = slosh(&["sweep", "cases/spheric9_empty.json", "--param", "structure.params.K_df", "--values", "0.5,,1"]);
    assert_fails_with(&o, &["value 2 is empty"]);
    let o = slosh(&["sweep", "cases/spheric9_empty.json", "--param", "structure.params.no_such", "--values", "1"]);
    assert_fails_with(&o, &["no_such"]);
}
