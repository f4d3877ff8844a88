//! End-to-end tests of the coupling features of the program: checkpoints and resume,
//! `slosh stability`, and case-file errors of the coupling section.

use crate::common::{command, root};

use std::path::{Path, PathBuf};
use std::process::Command;

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().expect("slosh runs");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "slosh failed:\n{text}");
    text
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A SPHERIC roll model driven by the measured mass motion, with a frozen
/// water-like liquid (coarse: 3 s at a 2 ms coupling step), a linear roll with
/// an implicit IQN-ILS coupling whose accelerator carries state across steps, and the
/// SPHERIC roll with the SPH and the linear modal liquids.
fn cases(dir: &Path) -> Vec<PathBuf> {
    let data = root().join("cases/data/spheric9_T1-94_A100mm.csv");
    let spheric = serde_json::json!({
        "name": "resume_spheric",
        "end_time": 3.0,
        "coupling": { "scheme": "explicit_serial", "dt": 0.002, "predictor": "linear" },
        "structure": { "model": "spheric_roll", "mass_motion": { "law": "table", "file": data }, "max_substep": 0.0005 },
        "fluid": { "model": "rigid_liquid", "added_inertia": 0.5, "mass": 5.1, "com_x": 0.0, "com_y": -0.424 },
        "reference": { "file": data, "column": "roll_water_deg" },
        "output": { "every": 3, "plot": false }
    });
    let linear = serde_json::json!({
        "name": "resume_linear",
        "end_time": 2.0,
        "coupling": { "scheme": "implicit", "dt": 0.005, "predictor": "quadratic",
                      "implicit": { "accelerator": { "method": "iqn_ils", "reuse": 3 } } },
        "structure": { "model": "linear_roll", "params": { "inertia": 1.0, "damping": 0.05, "stiffness": 10.0 },
                       "initial": { "phi_deg": 5.0 } },
        "fluid": { "model": "rigid_liquid", "added_inertia": 2.0, "mass": 2.0, "com_x": 0.01, "com_y": -0.2 },
        "output": { "every": 1, "plot": false }
    });
    // The SPH liquid (coarse: 8 particles across, 1.5 s) with front/back wall friction,
    // and the linear modal liquid, both coupled to the SPHERIC roll model.
    let sph = serde_json::json!({
        "name": "resume_sph",
        "end_time": 1.5,
        "coupling": { "scheme": "explicit_serial", "dt": 0.005, "predictor": "linear" },
        "structure": { "model": "spheric_roll", "mass_motion": { "law": "table", "file": data }, "max_substep": 0.0005 },
        "fluid": { "model": "sph", "liquid": "water", "resolution": { "particles_across_depth": 8 }, "settling_time": 0.1,
                   "depth_friction": { "enabled": true } },
        "output": { "every": 2, "plot": false }
    });
    let modal = serde_json::json!({
        "name": "resume_modal",
        "end_time": 3.0,
        "coupling": { "scheme": "explicit_serial", "dt": 0.002, "predictor": "linear" },
        "structure": { "model": "spheric_roll", "mass_motion": { "law": "table", "file": data }, "max_substep": 0.0005 },
        "fluid": { "model": "linear_sloshing", "liquid": "water" },
        "output": { "every": 1, "plot": false }
    });
    [spheric, linear, sph, modal]
        .iter()
        .map(|c| {
            let p = dir.join(format!("{}.json", c["name"].as_str().unwrap()));
            std::fs::write(&p, serde_json::to_string_pretty(c).unwrap()).unwrap();
            p
        })
        .collect()
}

#[test]
fn a_resumed_run_gives_the_same_results_as_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    for case in cases(tmp.path()) {
        let whole = tmp.path().join("whole");
        let parts = tmp.path().join("parts");
        // The linear case also goes through a `--set` override, which the checkpoint keeps.
        let set: &[&str] = if case.to_string_lossy().contains("linear") { &["--set", "coupling.dt=0.004"] } else { &[] };
        run_ok(command().arg("run").arg(&case).arg("--out").arg(&whole).arg("--quiet").args(set));
        // Interrupted at 1.2 s (checkpoints every 0.5 s and at the stop), then resumed.
        let text = run_ok(
            command().arg("run").arg(&case).arg("--out").arg(&parts).args(["--quiet", "--checkpoint-every", "0.5", "--until", "1.2"]).args(set),
        );
        assert!(text.contains("stopped"), "{text}");
        let s = summary(&parts);
        assert!((s["end_time_s"].as_f64().unwrap() - 1.2).abs() < 1e-9, "{s}");
        assert!(parts.join("checkpoint/master.json").is_file());
        run_ok(command().arg("run").arg("--resume").arg(&parts).arg("--quiet"));
        let s = summary(&parts);
        assert_eq!(s["status"], "completed");
        assert!(s["resumed_at_step"].as_u64().unwrap() > 0);
        let files: &[&str] = if case.to_string_lossy().contains("linear") { &["timeseries.csv", "coupling.csv"] } else { &["timeseries.csv"] };
        for f in files {
            let (a, b) = (std::fs::read(whole.join(f)).unwrap(), std::fs::read(parts.join(f)).unwrap());
            assert!(a == b, "{}: {f} differs after resume ({} vs {} bytes)", case.display(), a.len(), b.len());
        }
        let (a, b) = (summary(&whole), s);
        assert_eq!(a["max_abs_phi_deg"], b["max_abs_phi_deg"], "{}", case.display());
        assert_eq!(a["interface_work_j"], b["interface_work_j"]);
        assert_eq!(a["coupling"], b["coupling"]);
        if a.get("reference").is_some() {
            assert_eq!(a["reference"], b["reference"]);
        }
        std::fs::remove_dir_all(&whole).unwrap();
        std::fs::remove_dir_all(&parts).unwrap();
    }
}

#[test]
fn a_changed_case_is_not_resumed() {
    let tmp = tempfile::tempdir().unwrap();
    let case = cases(tmp.path()).swap_remove(1);
    let out = tmp.path().join("o");
    run_ok(command().arg("run").arg(&case).arg("--out").arg(&out).args(["--quiet", "--until", "0.5"]));
    let text = std::fs::read_to_string(&case).unwrap().replace("\"stiffness\": 10.0", "\"stiffness\": 11.0");
    std::fs::write(&case, text).unwrap();
    let o = command().arg("run").arg("--resume").arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("changed since the checkpoint"), "{err}");
}

#[test]
fn stability_sweep_finds_the_explicit_limit_of_the_rigid_liquid() {
    let tmp = tempfile::tempdir().unwrap();
    let case = root().join("cases/verify/rigid_liquid_linear.json");
    // r = I_a / I_s around the constant predictor's closed-form limit 1.
    run_ok(command().arg("stability").arg(&case).args(["--param", "ratio", "--values", "0.9,1.1", "--end-time", "3", "--out"]).arg(tmp.path()));
    let mut rd = csv::Reader::from_path(tmp.path().join("stability.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    let h = rd.headers().unwrap().clone();
    let col = |r: &csv::StringRecord, name: &str| r[h.iter().position(|x| x == name).unwrap()].to_string();
    assert_eq!(rows.len(), 2);
    assert_eq!(col(&rows[0], "stable"), "true");
    assert_eq!(col(&rows[1], "stable"), "false");
    assert!(col(&rows[0], "growth_rate_1_s").parse::<f64>().unwrap() < 0.5);
    assert!(tmp.path().join("stability.png").is_file());
    // The relaxation factor of the implicit scheme (constant relaxation in this case):
    // limit 2 / (1 + r) = 4/3 at r = 0.5.
    let implicit = std::fs::read_to_string(&case).unwrap().replace("\"scheme\": \"explicit_serial\"", "\"scheme\": \"implicit\"");
    assert!(implicit.contains("\"implicit\", \"dt\""), "the case must switch to the implicit scheme");
    let case2 = tmp.path().join("implicit.json");
    std::fs::write(&case2, implicit).unwrap();
    let out2 = tmp.path().join("omega");
    run_ok(command().arg("stability").arg(&case2).args(["--param", "omega", "--values", "1.2,1.45", "--end-time", "0.05", "--out"]).arg(&out2));
    let mut rd = csv::Reader::from_path(out2.join("stability.csv")).unwrap();
    let h = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    let col = |r: &csv::StringRecord, name: &str| r[h.iter().position(|x| x == name).unwrap()].to_string();
    assert_eq!(col(&rows[0], "stable"), "true");
    assert!(col(&rows[0], "mean_iterations").parse::<f64>().unwrap() > 5.0);
    assert_eq!(col(&rows[1], "stable"), "false");
    assert!(col(&rows[1], "error").contains("did not converge"), "{:?}", rows[1]);
    let o = command().arg("stability").arg(&case).args(["--param", "nonsense", "--values", "1"]).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("unknown --param `nonsense`"));
}

#[test]
fn bad_coupling_settings_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("cases/verify/rigid_liquid_linear.json")).unwrap();
    for (from, to, expect) in [
        ("\"scheme\": \"explicit_serial\"", "\"scheme\": \"implicit\"", None),
        ("\"omega\": 1.0", "\"omega\": -1.0", Some("coupling.implicit.accelerator")),
        ("\"predictor\": \"constant\"", "\"predictor\": \"cubic\"", Some("unknown variant `cubic`")),
        ("\"added_inertia\": 0.5", "\"added_inertia\": -0.5", Some("fluid.added_inertia")),
    ] {
        let mut text = base.clone();
        if expect.is_some() {
            text = text.replace("\"scheme\": \"explicit_serial\"", "\"scheme\": \"implicit\"");
        }
        let text = text.replace(from, to);
        let p = tmp.path().join("c.json");
        std::fs::write(&p, text).unwrap();
        let o = command().arg("check").arg(&p).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        match expect {
            None => assert!(o.status.success(), "{err}"),
            Some(e) => assert!(!o.status.success() && err.contains(e), "expected `{e}` in: {err}"),
        }
    }
}
