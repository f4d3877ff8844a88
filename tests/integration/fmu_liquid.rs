//! The liquid FMUs of `slosh fmu export CASE.json --slot fluid`: fmpy validates every one
//! (each liquid model, FMI 2.0 and 3.0); fmpy as the master (`tests/python/fmpy_master.py`,
//! fmpy's own instantiate_fmu / doStep / getFMUstate / setFMUstate) couples the exported
//! roll FMU with a liquid FMU and its roll agrees with `slosh run` of the same case; a
//! liquid FMU in the case's fluid slot runs as the built-in liquid does.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fmu_common::*;

/// `slosh fmu export CASE --slot fluid --out DIR [--set ...]`: the two FMUs' paths.
fn export_liquid(case: &Path, dir: &Path, sets: &[&str]) -> (PathBuf, PathBuf) {
    let mut cmd = slosh();
    cmd.args(["fmu", "export"]).arg(case).args(["--slot", "fluid", "--out"]).arg(dir);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let out = cmd.current_dir(root()).output().unwrap();
    assert!(out.status.success(), "slosh fmu export --slot fluid failed: {}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (dir.join("SloshLiquid.fmu"), dir.join("SloshLiquid-fmi3.fmu"));
    assert!(a.is_file() && b.is_file());
    (a, b)
}

/// `slosh run CASE --set ...` into `out` with every step recorded; the run's folder.
fn run_with(case: &Path, out: &Path, sets: &[&str]) -> PathBuf {
    let mut cmd = slosh();
    cmd.arg("run").arg(case).arg("--out").arg(out).args(["--set", "output.every=1", "--set", "output.plot=false"]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd.current_dir(root()).output().unwrap();
    assert!(o.status.success(), "slosh run failed: {}", String::from_utf8_lossy(&o.stderr));
    out.to_path_buf()
}

/// fmpy_master.py over the roll and liquid FMUs; the CSV it wrote.
fn master(roll: &Path, liquid: &Path, out: &Path, args: &[&str]) -> PathBuf {
    let script = root().join("tests/python/fmpy_master.py");
    let o = Command::new(python()).arg(&script).arg(roll).arg(liquid).arg(out).args(args).output().expect("cannot run fmpy_master.py");
    assert!(o.status.success(), "fmpy_master.py {args:?} failed:\n{}\n{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    println!("fmpy_master.py {args:?}: {}", String::from_utf8_lossy(&o.stdout).trim());
    out.to_path_buf()
}

/// The largest |phi| difference between the native time series and fmpy's at the same
/// times, the number of points compared and the peak |phi| of the native run.
fn compare(native: &Path, fmpy: &Path) -> (f64, usize, f64) {
    let n = columns(&native.join("timeseries.csv"), &["t_s", "phi_rad"]);
    let f = columns(fmpy, &["t_s", "phi_rad"]);
    assert_eq!(n[0].len(), f[0].len(), "the native run and fmpy have different numbers of points");
    let mut worst = 0.0f64;
    for k in 0..n[0].len() {
        assert!((n[0][k] - f[0][k]).abs() < 1e-12, "times differ at row {k}: {} vs {}", n[0][k], f[0][k]);
        worst = worst.max((n[1][k] - f[1][k]).abs());
    }
    let peak = n[1].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    (worst, n[0].len(), peak)
}

/// A copy of `case` in `dir` whose tank is driven as the exported roll FMU drives it:
/// by the measured record at its own period (the SPHERIC cases play it at the period
/// estimated for their liquid, `structure.mass_motion.period`, since 6509b59, which the
/// roll FMU has no parameter for), the record named by its full path.
fn driven_as_recorded(case: &Path, dir: &Path) -> PathBuf {
    let mut doc = json(case);
    let mm = doc["structure"]["mass_motion"].as_object_mut().unwrap();
    mm.remove("period");
    mm.insert("file".into(), serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv")));
    if doc["reference"].is_object() {
        doc["reference"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    }
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(case.file_name().unwrap());
    std::fs::write(&p, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    p
}

const COARSE_SPH: &str = r#"fluid.resolution={"particles_across_depth": 8}"#;

/// fmpy validate finds nothing in the FMI 2.0 and 3.0 FMU of every liquid model: SPH in
/// 2D and 3D (coarse), linear sloshing, shallow water, the rigid liquid.
#[test]
fn fmpy_validates_the_fmus_of_every_liquid() {
    let dir = scratch("validate");
    let cases: [(&str, &[&str]); 5] = [
        ("cases/spheric9_water_linear.json", &[]),
        ("cases/spheric9_water.json", &[COARSE_SPH]),
        ("cases/spheric9_water.json", &[COARSE_SPH, "fluid.dimension=3", "fluid.wall_reach=0.15", "fluid.depth_friction.enabled=false"]),
        ("cases/spheric9_water_sw.json", &[]),
        ("cases/verify/spheric9_rigid_water.json", &[]),
    ];
    for (k, (case, sets)) in cases.iter().enumerate() {
        let (v2, v3) = export_liquid(&root().join(case), &dir.join(k.to_string()), sets);
        for fmu in [v2, v3] {
            let problems: Vec<String> = serde_json::from_str(&fmpy(&["validate", fmu.to_str().unwrap()])).unwrap();
            assert!(problems.is_empty(), "fmpy validate found in {} ({case} {sets:?}): {problems:#?}", fmu.display());
        }
        let md = zip::ZipArchive::new(std::fs::File::open(dir.join(k.to_string()).join("SloshLiquid.fmu")).unwrap())
            .unwrap()
            .by_name("modelDescription.xml")
            .map(|mut f| {
                let mut s = String::new();
                std::io::Read::read_to_string(&mut f, &mut s).unwrap();
                s
            })
            .unwrap();
        for name in ["\"phi\"", "\"phi_dot\"", "\"phi_ddot\"", "\"Q_fluid\"", "canGetAndSetFMUstate=\"true\""] {
            assert!(md.contains(name), "{case}: modelDescription.xml lacks {name}");
        }
    }
}

/// The linear-sloshing liquid (`cases/spheric9_water_linear.json`, constant predictor):
/// fmpy's explicit serial master over the roll FMU and the liquid FMU gives the roll of
/// `slosh run` within 1e-9 rad over 10 s, and fmpy's implicit fixed-point iteration with
/// rollback that of `slosh run` with the implicit scheme (constant relaxation 1) over
/// 3 s. The two schemes differ by far more than that, so the comparison tells them apart.
#[test]
fn fmpy_master_with_the_linear_sloshing_fmu_matches_slosh_run() {
    let dir = scratch("linear");
    let case = driven_as_recorded(&root().join("cases/spheric9_water_linear.json"), &dir);
    let (liquid, _) = export_liquid(&case, &dir.join("fmu"), &[]);
    let roll = exported_fmu();
    let explicit = ["coupling.predictor=\"constant\"", "end_time=10"];
    let native = run_with(&case, &dir.join("native"), &explicit);
    let f = master(&roll, &liquid, &dir.join("explicit.csv"), &["--end", "10", "--dt", "0.002", "--scheme", "explicit"]);
    let (d, n, peak) = compare(&native, &f);
    println!("linear sloshing, explicit serial: max |dphi| = {d:e} rad over {n} points (peak |phi| {peak} rad)");
    assert!(d <= 1e-9 && n == 5001 && peak > 0.05, "explicit: {d:e} rad, {n} points, peak {peak}");

    let implicit = [
        "coupling.predictor=\"constant\"",
        "coupling.scheme=\"implicit\"",
        r#"coupling.implicit.accelerator={"method": "constant_relaxation", "omega": 1.0}"#,
        "end_time=3",
    ];
    let native_i = run_with(&case, &dir.join("native_implicit"), &implicit);
    let fi = master(&roll, &liquid, &dir.join("implicit.csv"), &["--end", "3", "--dt", "0.002", "--scheme", "implicit", "--omega", "1.0"]);
    let (di, ni, _) = compare(&native_i, &fi);
    println!("linear sloshing, implicit: max |dphi| = {di:e} rad over {ni} points");
    assert!(di <= 1e-9 && ni == 1501, "implicit: {di:e} rad, {ni} points");
    // The implicit and explicit solutions differ (the check is not blind to the scheme).
    let (dx, _, _) = compare(&run_with(&case, &dir.join("native_explicit3"), &["coupling.predictor=\"constant\"", "end_time=3"]), &fi);
    assert!(dx > 1e-7, "implicit and explicit agree to {dx:e} rad: the schemes are not told apart");
}

/// The coarsest SPH liquid (8 particles across the fill, 0.5 s of settling, then 0.5 s
/// of the measured mass motion): fmpy's explicit serial master over the roll FMU and
/// the SPH liquid FMU gives the roll of `slosh run` within 1e-9 rad over 0.5 s.
#[test]
fn fmpy_master_with_the_coarse_sph_fmu_matches_slosh_run() {
    let dir = scratch("sph");
    let case = driven_as_recorded(&root().join("cases/spheric9_water.json"), &dir);
    let (liquid, _) = export_liquid(&case, &dir.join("fmu"), &[COARSE_SPH]);
    let native = run_with(&case, &dir.join("native"), &[COARSE_SPH, "coupling.predictor=\"constant\"", "end_time=0.5"]);
    let f = master(&exported_fmu(), &liquid, &dir.join("explicit.csv"), &["--end", "0.5", "--dt", "0.002", "--scheme", "explicit"]);
    let (d, n, peak) = compare(&native, &f);
    println!("coarse SPH, explicit serial: max |dphi| = {d:e} rad over {n} points (peak |phi| {peak} rad)");
    assert!(d <= 1e-9 && n == 251 && peak > 1e-3, "{d:e} rad, {n} points, peak {peak}");
}

/// A liquid FMU in the fluid slot (`"fluid": {"model": "fmu", ...}`): `slosh check`
/// accepts the case and `slosh run` gives the roll of the built-in liquid to the bit
/// (the same spec, the same code, through the FMI 2.0 importer); a missing file is
/// refused by `check` naming the field; a case without a liquid of its own cannot be
/// exported as a liquid FMU, and `--slot fluid` without a case says what is missing.
#[test]
fn a_liquid_fmu_fills_the_fluid_slot() {
    let dir = scratch("slot");
    let case = root().join("cases/spheric9_water_linear.json");
    let (liquid, _) = export_liquid(&case, &dir.join("fmu"), &[]);
    let mut doc = json(&case);
    doc["fluid"] = serde_json::json!({ "model": "fmu", "file": liquid });
    doc["structure"]["mass_motion"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    doc["reference"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    let fmu_case = dir.join("fmu_case.json");
    std::fs::write(&fmu_case, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    let check = slosh().arg("check").arg(&fmu_case).output().unwrap();
    assert!(check.status.success(), "{}", String::from_utf8_lossy(&check.stderr));
    let a = run_with(&fmu_case, &dir.join("fmu_run"), &["end_time=3"]);
    let b = run_with(&case, &dir.join("native_run"), &["end_time=3"]);
    let (fa, fb) = (columns(&a.join("timeseries.csv"), &["phi_rad", "q_fluid_nm"]), columns(&b.join("timeseries.csv"), &["phi_rad", "q_fluid_nm"]));
    assert_eq!(fa[0].len(), 1501);
    for k in 0..2 {
        assert!(fa[k].iter().zip(&fb[k]).all(|(x, y)| x.to_bits() == y.to_bits()), "column {k} differs");
    }
    assert!(fb[0].iter().any(|p| p.abs() > 0.05), "the tank did not roll");

    doc["fluid"]["file"] = serde_json::json!("/no/such/liquid.fmu");
    std::fs::write(&fmu_case, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    assert_fails_with(&slosh().arg("check").arg(&fmu_case).output().unwrap(), &["fluid.file", "/no/such/liquid.fmu"]);
    let empty = slosh().args(["fmu", "export"]).arg(root().join("cases/spheric9_empty.json")).args(["--slot", "fluid", "--out"]).arg(dir.join("x")).output().unwrap();
    assert_fails_with(&empty, &["spheric9_empty.json", "fluid.model", "no fluid"]);
    assert!(!dir.join("x").exists(), "a refused export wrote its folder");
    let none = slosh().args(["fmu", "export", "--slot", "fluid", "--out"]).arg(dir.join("y")).output().unwrap();
    assert_fails_with(&none, &["--slot fluid", "CASE.json"]);
}

/// FMI conformance of the liquid FMUs, seen by fmpy's FMI 2.0 and 3.0 slaves
/// (`fmpy_check.py conformance`): the default experiment is the case's (start 0, stop
/// 31 s, step 2 ms, not 1 s at 1 ms); a step up to a defined stopTime is OK, one past
/// it an error that says so (the FMUs stepped to 0.012 s after stopTime = 0.01 with OK);
/// a serialised state with one byte flipped is refused naming its checksum (it was
/// taken, and the moment became garbage); a NaN input derivative names `phi` (it said
/// "variable 0"); a call with another FMU's instance, and one with a freed instance,
/// is an error (FMI 2.0 crashed, FMI 3.0 corrupted the heap); a failing call logs its
/// failure and no OK before it.
#[test]
fn the_liquid_fmus_refuse_misuse_with_errors() {
    let dir = scratch("conformance");
    let case = root().join("cases/spheric9_water_linear.json");
    let (v2, v3) = export_liquid(&case, &dir.join("fmu"), &[]);
    for (fmu, other) in [(&v2, exported_fmu()), (&v3, exported_fmu3())] {
        let r: serde_json::Value = serde_json::from_str(&fmpy(&["conformance", fmu.to_str().unwrap(), other.to_str().unwrap()])).unwrap();
        println!("{}: {r:#}", fmu.display());
        let msgs = |k: &str| r[k]["messages"].as_array().unwrap().iter().map(|m| m.as_str().unwrap().to_string()).collect::<Vec<_>>();
        let status = |k: &str| r[k]["status"].as_str().unwrap().to_string();
        assert_eq!(r["default_experiment"], serde_json::json!([0.0, 31.0, 0.002]), "{}", fmu.display());
        assert_eq!(r["steps_to_stop"], serde_json::json!(["ok", "ok", "ok", "ok", "ok"]));
        assert_eq!(r["ok_logged_by_a_step"], true, "the calls are not logged, so the check below would be empty");
        assert_eq!(status("past_stop"), "error");
        let past = msgs("past_stop");
        assert!(past.iter().any(|m| m.starts_with("[ERROR]") && m.contains("past the stopTime = 0.01")), "{past:?}");
        assert!(!past.iter().any(|m| m.starts_with("[OK]")), "a failing call logged OK: {past:?}");
        assert!(r["q_at_stop"].as_f64().unwrap().abs() < 1e3);
        assert_eq!(status("intact_state"), "ok");
        assert_eq!(status("flipped_state"), "error", "a state with a flipped byte was accepted: {r:#}");
        let flipped = msgs("flipped_state");
        assert!(flipped.iter().any(|m| m.starts_with("[ERROR]") && m.contains("checksum does not match")), "{flipped:?}");
        assert_eq!(r["q_after_flipped"].as_f64().unwrap().to_bits(), r["q_at_stop"].as_f64().unwrap().to_bits(), "the refused state changed the FMU");
        if r["fmi"] == "2.0" {
            assert_eq!(status("nan_derivative"), "error");
            let nan = msgs("nan_derivative");
            assert!(nan.iter().any(|m| m.starts_with("[ERROR]") && m.contains("derivative of phi = NaN")), "{nan:?}");
        }
        for k in ["foreign_instance", "freed_instance", "freed_get"] {
            assert_eq!(status(k), "error", "{k}: {r:#}");
        }
        assert_eq!(r["survived"], true);
    }
}

fn assert_fails_with(out: &std::process::Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, got success; stderr: {err}");
    assert!(!err.contains("panicked"), "panic instead of an error: {err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks {n:?}: {err}");
    }
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}
