//! End-to-end runs of the fluid verification cases in `cases/verify/` (coarse).

use crate::common::{command, root};

use std::path::Path;

/// Runs `slosh run` on a case and returns its time series (t, phi, q) and stderr.
fn run_case(case: &Path, out: &Path) -> (bool, Vec<(f64, f64, f64)>, String) {
    run_case_with(case, out, &[])
}

/// [`run_case`] with `--set` overrides.
fn run_case_with(case: &Path, out: &Path, sets: &[&str]) -> (bool, Vec<(f64, f64, f64)>, String) {
    let mut args = vec!["run", case.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = command()
        .args(&args)
        .output()
        .expect("slosh runs");
    let mut rows = Vec::new();
    if let Ok(mut r) = csv::Reader::from_path(out.join("timeseries.csv")) {
        let h = r.headers().unwrap().clone();
        let col = |n: &str| h.iter().position(|x| x == n).unwrap();
        let (ct, cp, cq) = (col("t_s"), col("phi_rad"), col("q_fluid_nm"));
        for rec in r.records() {
            let rec = rec.unwrap();
            rows.push((rec[ct].parse().unwrap(), rec[cp].parse().unwrap(), rec[cq].parse().unwrap()));
        }
    }
    (o.status.success(), rows, String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The exact moment of the liquid on the tank held at `theta`: the SPEC's tank (900 x
/// 508 mm, bottom 0.47 m below O) with 92 mm of water, the liquid polygon's weight moment
/// for the 62 mm depth (`slosh_reference::tank`, independent of the solver).
fn exact_tilt_moment(theta: f64) -> f64 {
    slosh_reference::tank::TiltedTank::spheric9_water().moment(theta)
}

fn tilt(deg: f64) {
    tilt_with(deg, &[]);
}

fn tilt_with(deg: f64, sets: &[&str]) {
    let case = root().join(format!("cases/verify/static_tilt_{}deg.json", deg as i32));
    let dir = tempfile::tempdir().unwrap();
    let (ok, rows, err) = run_case_with(&case, dir.path(), sets);
    assert!(ok, "{err}");
    let exact = exact_tilt_moment(deg.to_radians());
    // SPEC: destabilising, the same sign as theta.
    assert!(exact > 0.0);
    // Mean over the last 0.5 s (the liquid has settled).
    let tail: Vec<f64> = rows.iter().filter(|r| r.0 >= 1.5 - 1e-9).map(|r| r.2).collect();
    let q = tail.iter().sum::<f64>() / tail.len() as f64;
    let rel = (q - exact) / exact;
    eprintln!("static tilt {deg} deg {sets:?}: Q_fluid {q:.5} N m, exact {exact:.5} N m, error {:.3}%", 100.0 * rel);
    assert!(rel.abs() < 0.02, "tilt {deg} deg: Q_fluid {q} N m vs exact {exact} N m ({:.2}%)", 100.0 * rel);
    // The summary names the particle count: the fill's area over dx^2, to a row.
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let n = summary["fluid"]["particles"].as_f64().expect("summary.fluid.particles");
    let case_json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&case).unwrap()).unwrap();
    let across = case_json["fluid"]["resolution"]["particles_across_depth"].as_f64().unwrap();
    let dx = 0.092 / across;
    let lattice = 0.9 * 0.092 / (dx * dx);
    assert!((n - lattice).abs() < 0.9 / dx + 1.0, "{n} particles vs {lattice} on the lattice");
    assert!(summary["fluid"]["wall_particles"].as_f64().unwrap() > 0.0);
}

#[test]
fn static_tilt_5deg_matches_the_liquid_polygon() {
    tilt(5.0);
}

#[test]
fn static_tilt_10deg_matches_the_liquid_polygon() {
    tilt(10.0);
}

/// The 5 and 10 deg tilts with one force evaluation per step (`fluid.time_scheme =
/// pec`), to the same bound.
#[test]
fn static_tilts_match_the_liquid_polygon_pec() {
    tilt_with(5.0, &["fluid.time_scheme=\"pec\""]);
    tilt_with(10.0, &["fluid.time_scheme=\"pec\""]);
}

#[test]
fn exact_tilt_moment_is_destabilising_and_small_angle_consistent() {
    // Small angle: M = rho g d (L^3/12 - L h (y_c) ...) theta; check sign and linearity only.
    let (a, b) = (exact_tilt_moment(0.01), exact_tilt_moment(0.02));
    assert!(a > 0.0 && (b / a - 2.0).abs() < 0.01, "{a} {b}");
    // Free-surface lever: L^3/12 d rho g theta against the frozen-liquid restoring
    // rho g L h d |y_c| theta, with y_c = -0.47 + 0.046 below O.
    let lin = 998.0 * 9.81 * 0.062 * (0.9f64.powi(3) / 12.0 - 0.9 * 0.092 * 0.424) * 0.01;
    assert!((a - lin).abs() < 0.01 * lin.abs(), "{a} vs {lin}");
}

/// A case asking for too few particles across the depth, a negative viscosity, or a
/// fill deeper than the tank is refused by `slosh check` with the field named.
#[test]
fn bad_fluid_cases_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("cases/verify/static_tilt_5deg.json")).unwrap();
    for (from, to, expect) in [
        ("\"particles_across_depth\": 12", "\"particles_across_depth\": 6", "at least 8"),
        ("\"liquid\": \"water\"", "\"liquid\": { \"density\": 998, \"dynamic_viscosity\": -1 }", "dynamic_viscosity"),
        ("\"liquid\": \"water\"", "\"liquid\": { \"density\": -998, \"dynamic_viscosity\": 1e-3 }", "density"),
        ("\"liquid\": \"water\"", "\"liquid\": \"water\", \"tank\": { \"fill\": 0.6 }", "deeper than the tank"),
        ("\"liquid\": \"water\"", "\"liquid\": \"mercury\"", "unknown preset"),
    ] {
        let p = dir.path().join("bad.json");
        std::fs::write(&p, base.replace(from, to)).unwrap();
        let o = command().args(["check", p.to_str().unwrap()]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(expect), "expected `{expect}` in: {err}");
    }
    // A forced time step above the acoustic limit is refused, naming the field.
    let p = dir.path().join("dt.json");
    std::fs::write(&p, base.replace("\"settling_time\": 1.0", "\"time_step\": 0.002")).unwrap();
    let o = command().args(["check", p.to_str().unwrap()]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("time_step") && err.contains("acoustic"), "{err}");
    // One that breaks the viscous limit (a very viscous liquid) fails during the run,
    // naming the time; the time series written so far is kept.
    let liquid = "\"liquid\": { \"density\": 1000, \"dynamic_viscosity\": 1000 }";
    std::fs::write(&p, base.replace("\"settling_time\": 1.0", "\"time_step\": 0.0001").replace("\"liquid\": \"water\"", liquid)).unwrap();
    let out = dir.path().join("out");
    let (ok, _rows, err) = run_case(&p, &out);
    assert!(!ok && err.contains("exceeds the stability limit") && err.contains("viscous") && err.contains("t = 0"), "{err}");
    assert!(out.join("timeseries.csv").is_file());
}

/// The tank driven by the measured water roll record for 10 s (10 particles across the
/// depth): the run completes (no particle leaves the tank, nothing non-finite), the
/// moment stays bounded and is mostly the slow sloshing signal rather than noise, and
/// snapshots and the moment plot are written.
#[test]
fn forced_roll_by_the_measured_record_is_finite_and_smooth() {
    let case = root().join("cases/verify/forced_roll_water.json");
    let dir = tempfile::tempdir().unwrap();
    let (ok, rows, err) = run_case(&case, dir.path());
    assert!(ok, "{err}");
    assert!((rows.last().unwrap().0 - 10.0).abs() < 1e-9);
    let q: Vec<f64> = rows.iter().map(|r| r.2).collect();
    assert!(q.iter().all(|x| x.is_finite()));
    let n = q.len();
    let rms = |a: &[f64]| (a.iter().map(|x| x * x).sum::<f64>() / a.len() as f64).sqrt();
    // 0.2 s centred moving average = the sloshing part; the rest is noise.
    let w = 20;
    let smooth: Vec<f64> = (0..n).map(|i| {
        let (a, b) = (i.saturating_sub(w), (i + w + 1).min(n));
        q[a..b].iter().sum::<f64>() / (b - a) as f64
    }).collect();
    let noise: Vec<f64> = q.iter().zip(&smooth).map(|(a, b)| a - b).collect();
    let (qr, nr) = (rms(&q), rms(&noise));
    let qmax = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    eprintln!("forced roll: rms Q {qr:.3} N m, noise rms {nr:.3} N m, max |Q| {qmax:.3} N m");
    // The quasi-static moment at the record's largest angle (~6 deg) is ~1.7 N m;
    // sloshing at resonance amplifies it a few times, impacts add spikes: single samples
    // of a wall impact, +20.4 then -16.0 N m 5 ms apart at 7.9 s with the defaults
    // (h = 1.6 dx; 10.6 N m at h = 1.3 dx), whose net impulse is small.
    assert!(qr > 0.5 && qr < 5.0, "rms moment {qr}");
    assert!(qmax < 30.0, "max moment {qmax}");
    assert!(nr < 0.5 * qr, "noise rms {nr} against signal rms {qr}");
    assert!(dir.path().join("moment.png").is_file());
    let vtk = std::fs::read_to_string(dir.path().join("vtk/sph_00004.vtp")).unwrap();
    assert!(vtk.contains("Name=\"pressure\"") && vtk.contains("Name=\"velocity\"") && vtk.contains("Name=\"density\""));
    assert!(std::fs::read_to_string(dir.path().join("vtk/sph.pvd")).unwrap().contains("sph_00004.vtp"));
}
