//! `slosh identify` end to end: it recovers the friction of a record made by an
//! independent integration, fits the measured empty tank better than the document's
//! values (and says which parameters the record cannot tell apart), and refuses bad
//! input with errors that name it.

use std::path::Path;

use crate::common::*;

use slosh_reference::empty_tank::independent_empty_tank_with;

/// A copy of the empty-tank case whose reference is `record` (columns t_s, phi_deg).
fn case_with_record(dir: &Path, record: &[(f64, f64)], end_time: f64) -> std::path::PathBuf {
    let csv_path = dir.join("record.csv");
    let mut w = csv::Writer::from_path(&csv_path).unwrap();
    w.write_record(["t_s", "phi_deg"]).unwrap();
    w.write_record(["0", "0"]).unwrap();
    for (t, p) in record {
        w.write_record([t.to_string(), p.to_string()]).unwrap();
    }
    w.flush().unwrap();
    let mut case = json(&root().join("cases/spheric9_empty.json"));
    case["end_time"] = serde_json::json!(end_time);
    case["structure"]["mass_motion"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    case["reference"] = serde_json::json!({ "file": csv_path, "column": "phi_deg" });
    let path = dir.join("case.json");
    std::fs::write(&path, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    path
}

/// Runs `slosh identify ARGS --out OUT`, asserts it succeeds, and returns its
/// `identify.json` and what it printed.
fn fit(args: &[&str], out: &Path) -> (serde_json::Value, String) {
    let mut a = vec!["identify"];
    a.extend_from_slice(args);
    a.extend(["--out", out.to_str().unwrap()]);
    let o = slosh(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (json(&out.join("identify.json")), String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn recovers_the_friction_of_an_independent_integration() {
    let dir = tempfile::tempdir().unwrap();
    // The truth: more dry and less viscous friction than the document's (0.540, 0.326).
    let (k_df, b_phi) = (0.75, 0.20);
    let case = case_with_record(dir.path(), &independent_empty_tank_with(15.0, k_df, b_phi), 15.0);
    let out = dir.path().join("fit");
    let args = [case.to_str().unwrap(), "--param", "structure.params.K_df", "--param", "structure.params.B_phi", "--tol", "1e-7", "--quiet"];
    let (r, _) = fit(&args, &out);
    let fitted: Vec<f64> = r["params"].as_array().unwrap().iter().map(|p| p["fitted"][0].as_f64().unwrap()).collect();
    let (start, best) = (r["rms_start_deg"].as_f64().unwrap(), r["rms_fitted_deg"].as_f64().unwrap());
    eprintln!("start RMS {start} deg, fitted RMS {best} deg, K_df {}, B_phi {}", fitted[0], fitted[1]);
    assert!(start > 0.1, "the start must be visibly wrong: {start} deg");
    assert!(best < 0.002, "fitted RMS {best} deg");
    assert!((fitted[0] - k_df).abs() < 0.005 * k_df, "K_df {} against {k_df}", fitted[0]);
    assert!((fitted[1] - b_phi).abs() < 0.01 * b_phi, "B_phi {} against {b_phi}", fitted[1]);
    assert_eq!(r["window_s"], serde_json::json!([0.0, 15.0]));
    // Every evaluation is a row of identify.csv, and the fitted run is kept.
    let c = columns(&out.join("identify.csv"), &["evaluation", "rms_deg"]);
    assert_eq!(c[0].len() as u64, r["evaluations"].as_u64().unwrap());
    assert!(c[1].iter().all(|x| *x >= best - 1e-12));
    let s = json(&out.join("fitted/summary.json"));
    assert!((s["max_abs_phi_deg"]["all"].as_f64().unwrap() - record_max(&independent_empty_tank_with(15.0, k_df, b_phi))).abs() < 0.02);
    assert!(!out.join("evaluation").exists(), "the scratch run is removed");
}

fn record_max(r: &[(f64, f64)]) -> f64 {
    r.iter().fold(0.0f64, |m, q| m.max(q.1.abs()))
}

#[test]
fn fits_the_measured_empty_tank_and_shows_dry_and_viscous_friction_trade_off() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let args = ["cases/spheric9_empty.json", "--param", "structure.params.K_df", "--param", "structure.params.B_phi", "--window", "0,30"];
    let (r, stdout) = fit(&args, &out);
    let (start, best) = (r["rms_start_deg"].as_f64().unwrap(), r["rms_fitted_deg"].as_f64().unwrap());
    // The start is the document's rig, within the SPEC's 0.5 deg of the record.
    assert!(start < 0.5, "{start}");
    // The fitted run's own summary measures the same RMS over 0-30 s.
    let s = json(&out.join("fitted/summary.json"));
    assert!((s["reference"]["rms_error_deg_0_30"].as_f64().unwrap() - best).abs() < 1e-3);
    assert!(out.join("fitted/roll.png").is_file());
    assert!(best < 0.6 * start, "fitted {best} deg against {start} deg at the start");
    // The large roll of the empty tank cannot tell dry from viscous friction apart:
    // along the fit's valley more of one does for less of the other.
    let corr = r["factor_correlation"][0][1].as_f64().unwrap();
    assert!(corr < -0.9, "correlation {corr}");
    assert!(stdout.contains("fitted: --set structure.params.K_df="), "{stdout}");
}

#[test]
fn bad_input_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let o = out.to_str().unwrap();
    let e = "cases/spheric9_empty.json";
    assert_fails_with(&slosh(&["identify", e, "--param", "structure.params.K_dff", "--out", o]), &["structure.params.K_dff", "has no number"]);
    assert_fails_with(
        &slosh(&["identify", e, "--param", "structure.params.B_phi", "--set", "structure.params.B_phi=0", "--out", o]),
        &["structure.params.B_phi", "starts at 0"],
    );
    assert_fails_with(
        &slosh(&["identify", e, "--param", "structure.params.I0+structure.params.I0", "--out", o]),
        &["named twice"],
    );
    assert_fails_with(&slosh(&["identify", e, "--param", "structure.params.K_df", "--window", "0,40", "--out", o]), &["--window 0,40", "outside the run"]);
    assert_fails_with(&slosh(&["identify", e, "--param", "structure.params.K_df", "--window", "5,2", "--out", o]), &["end must come after"]);
    assert_fails_with(&slosh(&["identify", e, "--param", "structure.params.K_df", "--step", "1.5", "--out", o]), &["--step"]);
    let mut case = json(&root().join(e));
    case.as_object_mut().unwrap().remove("reference");
    case["structure"]["mass_motion"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    let bare = dir.path().join("bare.json");
    std::fs::write(&bare, case.to_string()).unwrap();
    assert_fails_with(&slosh(&["identify", bare.to_str().unwrap(), "--param", "structure.params.K_df", "--out", o]), &["no `reference`"]);
    assert!(!out.exists(), "nothing is written for refused input");
}

/// The reported range is what it says: moving the fitted dry friction by it raises the
/// RMS, measured by plain runs, by 10% on either side.
#[test]
fn the_reported_range_raises_the_rms_by_ten_percent() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit");
    let (r, _) = fit(&["cases/spheric9_empty.json", "--param", "structure.params.K_df", "--window", "0,30", "--quiet"], &out);
    let k = r["params"][0]["fitted"][0].as_f64().unwrap();
    let range = r["params"][0]["range_10pct"][0].as_f64().unwrap();
    let best = r["rms_fitted_deg"].as_f64().unwrap();
    assert!(range > 0.001 && range < 0.1 * k, "range {range} N m at K_df {k}");
    for kk in [k - range, k + range] {
        let run = dir.path().join("run");
        let o = slosh(&["run", "cases/spheric9_empty.json", "--set", &format!("structure.params.K_df={kk}"), "--out", run.to_str().unwrap(), "--quiet", "--overwrite"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let rms = json(&run.join("summary.json"))["reference"]["rms_error_deg_0_30"].as_f64().unwrap();
        assert!((rms / best - 1.1).abs() < 0.02, "K_df {kk}: RMS {rms} against the best {best}");
    }
}
