//! `slosh benchmark spheric9`, coarse and short: the table's figures are the runs' own,
//! the indicator is computed against the empty tank, and the water run is analysed
//! against the measured roll.

use crate::common::{command, root};

#[test]
fn a_coarse_short_benchmark_writes_its_table_plot_and_analysis() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("bm");
    // The coarse, short benchmark of empty and water, with `extra` arguments; its output.
    let benchmark = |extra: &[&str]| {
        let o = command()
            .current_dir(root())
            .args(["benchmark", "spheric9", "--only", "empty,water", "--quiet", "--set", "end_time=2.0", "--set"])
            .arg(r#"fluid.resolution={"particles_across_depth": 8}"#)
            .args(extra)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
        assert!(o.status.success(), "{text}");
        text
    };
    let text = benchmark(&[]);
    for f in ["benchmark.json", "benchmark.md", "roll_all.png", "water/timeseries.csv", "water/analysis/analysis.csv", "empty/summary.json"] {
        assert!(out.join(f).is_file(), "{f} missing:\n{text}");
    }
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("benchmark.json")).unwrap()).unwrap();
    let rows = t["conditions"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let (empty, water) = (&rows[0], &rows[1]);
    assert_eq!((empty["condition"].as_str(), water["condition"].as_str()), (Some("empty"), Some("water")));
    // Each row's maxima are its run's summary's.
    for (r, dir) in [(empty, "empty"), (water, "water")] {
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join(dir).join("summary.json")).unwrap()).unwrap();
        assert_eq!(r["max_abs_phi_deg"]["all"], s["max_abs_phi_deg"]["all"]);
    }
    // The 0-20 and 0-30 windows were not reached in 2 s; the whole run's indicator is
    // 1 - water / empty, and the water damps the first two seconds' roll a little.
    assert!(water["max_abs_phi_deg"]["0-20"].is_null());
    let (e, w) = (empty["max_abs_phi_deg"]["all"].as_f64().unwrap(), water["max_abs_phi_deg"]["all"].as_f64().unwrap());
    let ind = water["damping_indicator"]["all"].as_f64().unwrap();
    assert!((ind - (1.0 - w / e)).abs() < 1e-12);
    assert!(ind > 0.0 && ind < 0.2 && w > 1.0, "2 s of roll: empty {e} deg, water {w} deg");
    assert_eq!(water["document_indicator"].as_f64(), Some(0.76));
    assert!(water["particles"].as_f64().unwrap() > 500.0);
    // The water run against the measured water roll, window by window.
    let a = std::fs::read_to_string(out.join("water/analysis/analysis.csv")).unwrap();
    assert!(a.lines().any(|l| l.starts_with("\"measured, water (moment inferred)\"") || l.starts_with("measured, water")), "{a}");
    assert!(a.lines().any(|l| l.starts_with("water,")), "{a}");
    // --resume: a completed condition is kept, a stopped one continued from its
    // checkpoint to the same figures (the empty tank stopped at 1 s by `slosh run`).
    let before = t.clone();
    let o = command()
        .current_dir(root())
        .args(["run", "cases/spheric9_empty.json", "--quiet", "--overwrite", "--set", "end_time=2.0", "--until", "1", "--out"])
        .arg(out.join("empty"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = benchmark(&["--resume"]);
    assert!(text.contains("resuming empty") && text.contains("water already completed"), "{text}");
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("benchmark.json")).unwrap()).unwrap();
    for k in 0..2 {
        assert_eq!(t["conditions"][k]["max_abs_phi_deg"], before["conditions"][k]["max_abs_phi_deg"], "{text}");
    }
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("empty/summary.json")).unwrap()).unwrap();
    assert!(s["resumed_at_step"].as_u64().unwrap() > 0 && s["status"] == "completed", "{s}");
    assert!(s["peak_memory_mb"].as_f64().unwrap() > 1.0, "{s}");
    // A condition the benchmark does not know.
    let o = command().current_dir(root()).args(["benchmark", "spheric9", "--only", "honey"]).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("honey"));
}
