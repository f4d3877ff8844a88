//! End-to-end runs of the fluid verification cases in `cases/verify/` (coarse).

use crate::at_rest;
use crate::common::{command, root};

use std::path::Path;

/// Runs `slosh run` on a case and returns its time series (t, phi, q) and stderr.
fn run_case(case: &Path, out: &Path) -> (bool, Vec<(f64, f64, f64)>, String) {
    let args = ["run", case.to_str().unwrap(), "--quiet", "--out", out.to_str().unwrap()];
    let o = command()
        .args(args)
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

/// The program's run of `cases/verify/static_tilt_<deg>deg.json`: the liquid at rest,
/// its moment (the mean over the last 0.5 s, once settled) against the liquid polygon's
/// by the at-rest harness's bound for the 2D SPH liquid ([`crate::at_rest`]), and the
/// particle counts of the summary.
fn tilt(deg: f64) {
    let case = root().join(format!("cases/verify/static_tilt_{}deg.json", deg as i32));
    let dir = tempfile::tempdir().unwrap();
    let (ok, rows, err) = run_case(&case, dir.path());
    assert!(ok, "{err}");
    let q: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.2)).collect();
    at_rest::check(at_rest::bound("sph_2d"), &format!("slosh run static tilt {deg} deg"), &at_rest::tank(), deg.to_radians(), &q);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let n = summary["fluid"]["particles"].as_f64().expect("summary.fluid.particles");
    assert_lattice(&case, n, summary["fluid"]["wall_particles"].as_f64().unwrap());
}

/// The particle count of a case's SPH liquid: the fill's area over dx^2, to a row; and
/// some wall particles.
fn assert_lattice(case: &Path, n: f64, wall: f64) {
    let case_json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(case).unwrap()).unwrap();
    let across = case_json["fluid"]["resolution"]["particles_across_depth"].as_f64().unwrap();
    let dx = 0.092 / across;
    let lattice = 0.9 * 0.092 / (dx * dx);
    assert!((n - lattice).abs() < 0.9 / dx + 1.0, "{n} particles vs {lattice} on the lattice");
    assert!(wall > 0.0);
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
/// pec`), to the same bound: the same cases' liquid, built as the program builds it, held
/// by the at-rest harness over the [`slosh_fluid::Liquid`] interface (the program's path
/// is the tests above), with the same particle counts.
#[test]
fn static_tilts_match_the_liquid_polygon_pec() {
    use slosh_fluid::Liquid;
    for deg in [5, 10] {
        let case = format!("cases/verify/static_tilt_{deg}deg.json");
        let (end, dt) = at_rest::times_of(&case);
        let mut liquid = at_rest::sph_2d_of(&case, &["fluid.time_scheme=\"pec\""]);
        at_rest::at_rest(&mut liquid, at_rest::bound("sph_2d"), &format!("{case}, pec"), &at_rest::tank(), f64::from(deg).to_radians(), end, dt);
        let var = |name: &str| liquid.variable(liquid.variables().iter().position(|v| v.name == name).unwrap());
        assert_lattice(&root().join(&case), var(slosh_fluid::PARTICLES), var(slosh_fluid::WALL_PARTICLES));
    }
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
