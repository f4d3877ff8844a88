//! The shallow-water liquid through the program: the static tilt case stays at rest with
//! the liquid polygon's moment, a short coupled run of the water case, `slosh check`
//! naming a bad shallow-water field, and the thin-layer friction against the SPEC's
//! independent shallow-water model over glycerin's viscosity series.

use crate::common::*;

/// The coupled shallow-water case of `liquid`, run to `end_time`, with its data files'
/// paths made absolute (the run's case lives in a temporary folder) and no plot.
fn coupled_sw_case(liquid: &str, end_time: f64) -> serde_json::Value {
    let case = std::fs::read_to_string(root().join(format!("cases/spheric9_{liquid}_sw.json"))).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&case).unwrap();
    let record = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    v["end_time"] = serde_json::json!(end_time);
    v["structure"]["mass_motion"]["file"] = record;
    // The recorded drive: the SPEC's independent shallow-water figures were made with it.
    v["structure"]["mass_motion"]["period"] = serde_json::Value::Null;
    if let Some(f) = v.get("reference").and_then(|r| r["file"].as_str()).map(str::to_string) {
        v["reference"]["file"] = serde_json::json!(root().join("cases").join(f));
    }
    v["output"]["plot"] = serde_json::json!(false);
    v
}

#[test]
fn static_tilt_5deg_sw_gives_the_exact_moment() {
    let dir = tempfile::tempdir().unwrap();
    let out = slosh(&["run", "cases/verify/static_tilt_5deg_sw.json", "--quiet", "--out", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c = columns(&dir.path().join("timeseries.csv"), &["t_s", "q_fluid_nm"]);
    // Every row against the liquid polygon (the trapezoid under h0 - x tan(5 deg) in the
    // 0.9 m tank, 0.47 m below O, 62 mm deep), by the at-rest harness's bound.
    let th = 5f64.to_radians();
    let rows: Vec<(f64, f64)> = c[0].iter().copied().zip(c[1].iter().copied()).collect();
    let r = crate::at_rest::check(crate::at_rest::bound("shallow_water"), "slosh run static tilt 5 deg", &crate::at_rest::tank(), th, &rows);
    assert!((r.exact - 1.369).abs() < 5e-4);
    assert_eq!(rows.len(), 201);
}

#[test]
fn a_short_coupled_water_run_is_finite_and_rolls() {
    let dir = tempfile::tempdir().unwrap();
    let v = coupled_sw_case("water", 3.0);
    let p = dir.path().join("c.json");
    std::fs::write(&p, v.to_string()).unwrap();
    let out = slosh(&["run", p.to_str().unwrap(), "--quiet", "--out", dir.path().join("o").to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&dir.path().join("o/summary.json"));
    let max = s["max_abs_phi_deg"]["all"].as_f64().unwrap();
    eprintln!("water, shallow water, 0-3 s: max |phi| {max:.3} deg");
    // The measured water roll reaches about 2 deg by 3 s; the empty tank a little more.
    assert!(max > 0.5 && max < 6.0, "{max}");
}

#[test]
fn check_names_bad_shallow_water_fields() {
    let dir = tempfile::tempdir().unwrap();
    let base: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(root().join("cases/verify/static_tilt_5deg_sw.json")).unwrap()).unwrap();
    for (field, value, needle) in [("cells", serde_json::json!(2), "fluid.cells"), ("cfl", serde_json::json!(1.5), "fluid.cfl"), ("friction", serde_json::json!("sticky"), "sticky")] {
        let mut v = base.clone();
        v["fluid"][field] = value;
        let p = dir.path().join(format!("{field}.json"));
        std::fs::write(&p, v.to_string()).unwrap();
        assert_fails_with(&slosh(&["check", p.to_str().unwrap()]), &[needle]);
    }
}

#[test]
fn a_resumed_shallow_water_run_matches_a_straight_one_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let case = std::fs::read_to_string(root().join("cases/spheric9_water_sw.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&case).unwrap();
    v["end_time"] = serde_json::json!(2.0);
    v["fluid"]["cells"] = serde_json::json!(100);
    v["structure"]["mass_motion"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    v["reference"]["file"] = serde_json::json!(root().join("cases/data/spheric9_T1-94_A100mm.csv"));
    v["output"]["plot"] = serde_json::json!(false);
    let p = dir.path().join("c.json");
    std::fs::write(&p, v.to_string()).unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let run = |args: &[&str]| {
        let out = slosh(args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    run(&["run", p.to_str().unwrap(), "--quiet", "--out", a.to_str().unwrap()]);
    run(&["run", p.to_str().unwrap(), "--quiet", "--out", b.to_str().unwrap(), "--until", "1.0"]);
    run(&["run", "--resume", b.to_str().unwrap(), "--quiet"]);
    let (ca, cb) = (columns(&a.join("timeseries.csv"), &["t_s", "phi_rad", "q_fluid_nm"]), columns(&b.join("timeseries.csv"), &["t_s", "phi_rad", "q_fluid_nm"]));
    assert_eq!(ca[0].last(), cb[0].last());
    for k in 1..3 {
        assert_eq!(ca[k].last().unwrap().to_bits(), cb[k].last().unwrap().to_bits(), "column {k}");
    }
}

/// `slosh bench --shallow-water`: the rows' counts are the liquid's own (three
/// evaluations per Runge-Kutta step plus at most one at each coupling step's start, the
/// RK steps those the CFL limit of 2 ms coupling steps needs), no timing asserted.
#[test]
fn the_bench_rows_count_the_liquids_steps_and_evaluations() {
    let dir = tempfile::tempdir().unwrap();
    let j = dir.path().join("bench.json");
    let out = slosh(&["bench", "--shallow-water", "--sw-end-time", "0.5", "--seconds", "0", "--json", j.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json(&j);
    assert_eq!(v["released"].as_array().map(|a| a.len()), Some(0));
    assert_eq!(v["driven"].as_array().map(|a| a.len()), Some(0));
    let rows = v["shallow_water"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, scheme) in rows.iter().zip(["ssp_rk3", "ssp_rk32"]) {
        let f = |k: &str| r[k].as_f64().unwrap_or_else(|| panic!("no {k} in {r}"));
        assert_eq!(r["time_scheme"], scheme);
        assert_eq!((f("cells"), f("coupling_steps"), f("simulated_s"), f("runs")), (200.0, 250.0, 0.5, 3.0));
        let (steps, evals) = (f("coupling_steps"), f("evaluations"));
        let rk = f("rk_steps_per_coupling_step") * steps;
        assert_eq!(f("evaluations_per_coupling_step"), evals / steps);
        assert!(evals >= 3.0 * rk && evals <= 3.0 * rk + steps, "{scheme}: {evals} evaluations, {rk} RK steps");
        // At rest and at small roll the fastest wave is sqrt(g h) = 0.95 m/s: a step of
        // 0.45 dx / 0.95 = 2.1 ms (SSP-RK3) or twice that (SSP-RK(3,2)) covers a
        // coupling step, and none takes more than two.
        assert!(rk >= steps && rk <= 2.0 * steps, "{scheme}: {rk}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.contains(&format!("| cases/spheric9_water_sw.json | {scheme} | 200 | 0.5 | 250 | 3 |")), "{text}");
    }
    // SSP-RK(3,2): one step a coupling step, its two later stages, its end and the
    // coupling step's start (the fluid steps first, on the predicted roll, so the start
    // is a new roll): four evaluations
    let r = &rows[1];
    assert_eq!(r["rk_steps_per_coupling_step"].as_f64(), Some(1.0));
    // (fewer while the tank sticks at rest: a start of the same roll is not repeated).
    let e = r["evaluations_per_coupling_step"].as_f64().unwrap();
    assert!(e > 3.5 && e <= 4.0, "{r}");
}

/// The `thin_layer` friction is the boundary-layer friction of the SPEC's independent
/// shallow-water model (written outside the project): with it, the coupled cases land
/// where that model does, over 0-30 s, water 11.54, oil 12.22 and glycerin 11.00 deg, and
/// glycerin at two, three and five times its viscosity 12.05, 12.82 and 13.97 (the SPEC). Without the
/// friction the two models agree to 1.1-1.7 %; with the thin layers they must agree as
/// closely (3 %). The case's own `laminar` friction, the exact channel coefficient, must
/// answer glycerin's viscosity far more strongly than the thin layers' `sqrt(nu)`.
#[test]
fn thin_layer_friction_reproduces_the_independent_shallow_water_models_viscosity_series() {
    let dir = tempfile::tempdir().unwrap();
    let run = |liquid: &str, friction: &str, mu_factor: f64| -> f64 {
        let mut v = coupled_sw_case(liquid, 30.0);
        v["fluid"]["friction"] = serde_json::json!(friction);
        if mu_factor != 1.0 {
            v["fluid"]["liquid"] = serde_json::json!({"density": 1261.0, "dynamic_viscosity": 0.934 * mu_factor});
        }
        let tag = format!("{liquid}_{friction}_{mu_factor}");
        let p = dir.path().join(format!("{tag}.json"));
        std::fs::write(&p, v.to_string()).unwrap();
        let out = slosh(&["run", p.to_str().unwrap(), "--quiet", "--out", dir.path().join(&tag).to_str().unwrap()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        json(&dir.path().join(&tag).join("summary.json"))["max_abs_phi_deg"]["0-30"].as_f64().unwrap()
    };
    for (liquid, factor, independent) in [("water", 1.0, 11.54), ("oil", 1.0, 12.22), ("glycerin", 1.0, 11.00), ("glycerin", 2.0, 12.05), ("glycerin", 3.0, 12.82), ("glycerin", 5.0, 13.97)] {
        let ours = run(liquid, "thin_layer", factor);
        let e = ours / independent - 1.0;
        eprintln!("{liquid} x{factor} viscosity, thin layers: {ours:.2} deg against the independent model's {independent} ({:+.1} %)", 100.0 * e);
        assert!(e.abs() < 0.03, "{liquid} x{factor}: {ours} against {independent}");
    }
    // The exact channel coefficient: glycerin's roll answers doubling the viscosity by far
    // more than the thin layers do (the SPEC's 11.00 -> 12.05, +1.05 deg).
    let (l1, l2) = (run("glycerin", "laminar", 1.0), run("glycerin", "laminar", 2.0));
    eprintln!("glycerin, exact layers: {l1:.2} deg, at twice the viscosity {l2:.2} deg");
    assert!(l2 - l1 > 3.0, "{l1} -> {l2}");
}
