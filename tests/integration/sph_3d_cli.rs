//! The 3D SPH liquid through the program: a 0.5 s coupled run of the SPHERIC water case
//! at the coarsest 3D resolution (the CI smoke run), with its VTK series, and the 3D
//! verification cases accepted by `slosh check`.

use crate::common::{command, root};

/// The overrides of `cases/presets/3d.json`, as `--set` arguments.
fn preset_3d() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("cases/presets/3d.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object().unwrap().iter().filter(|(k, _)| !k.starts_with('_')).flat_map(|(k, v)| ["--set".to_string(), format!("{k}={v}")]).collect()
}

/// 0.5 s of SPHERIC Test 9 with water in 3D (8 particles across the fill, 3120 fluid
/// particles), coupled to the roll model by the measured mass motion: the run succeeds,
/// names its particles, gives a finite moment and a roll that has begun (the mass moves
/// off at once), and writes the `.pvd` series with its walls.
#[test]
fn coupled_3d_smoke_run() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["run".to_string(), root().join("cases/spheric9_water.json").to_str().unwrap().into(), "--quiet".into()];
    args.extend(preset_3d());
    for s in ["end_time=0.5", "fluid.settling_time=0.1", "fluid.vtk_interval=0.25"] {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    args.extend(["--out".to_string(), dir.path().to_str().unwrap().into()]);
    let o = command().current_dir(root()).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["fluid"]["particles"].as_f64(), Some(3120.0), "{summary}");
    assert!(summary["fluid"]["wall_particles"].as_f64().unwrap() > 10000.0);
    let mut r = csv::Reader::from_path(dir.path().join("timeseries.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (ct, cp, cq) = (col("t_s"), col("phi_rad"), col("q_fluid_nm"));
    let rows: Vec<(f64, f64, f64)> =
        r.records().map(|x| x.unwrap()).map(|x| (x[ct].parse().unwrap(), x[cp].parse().unwrap(), x[cq].parse().unwrap())).collect();
    let last = rows.last().unwrap();
    assert!((last.0 - 0.5).abs() < 1e-9, "{last:?}");
    assert!(rows.iter().all(|r| r.1.is_finite() && r.2.is_finite()));
    let phi_max = rows.iter().fold(0.0f64, |m, r| m.max(r.1.abs()));
    let q_max = rows.iter().fold(0.0f64, |m, r| m.max(r.2.abs()));
    eprintln!("3D coupled 0.5 s: max |phi| {:.4} deg, max |Q_fluid| {q_max:.4} N m", phi_max.to_degrees());
    assert!(phi_max > 1e-4 && phi_max < 0.05, "{phi_max}");
    assert!(q_max < 5.0, "{q_max}");
    let vtk = dir.path().join("vtk");
    let pvd = std::fs::read_to_string(vtk.join("sph.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 6, "{pvd}");
    for f in ["walls.vtp", "sph_00000.vtp", "sph_00001.vtp", "sph_00002.vtp"] {
        let t = std::fs::read_to_string(vtk.join(f)).unwrap();
        assert!(t.starts_with("<?xml") && t.contains("<VTKFile type=\"PolyData\"") && t.trim_end().ends_with("</VTKFile>"), "{f}");
        assert!(pvd.contains(f), "{f} not in the collection");
    }
    assert!(std::fs::read_to_string(vtk.join("sph_00001.vtp")).unwrap().contains("NumberOfPoints=\"3120\""));
}

/// The 3D verification cases pass `slosh check`; a 3D case with the 2D depth-friction
/// model, or a wall reach in 2D, is refused by name.
#[test]
fn three_d_cases_check_and_bad_ones_are_refused() {
    for c in ["static_tilt_5deg_3d", "static_tilt_10deg_3d", "hydrostatic_3d", "forced_roll_3d_convergence"] {
        let o = command().current_dir(root()).args(["check", &format!("cases/verify/{c}.json")]).output().unwrap();
        assert!(o.status.success(), "{c}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // The moment's convergence study runs that case at 10 and 12 across as well; 6 across
    // is too coarse for the 3D box (docs/results/sph_3d.md).
    for (n, ok) in [(10, true), (12, true), (6, false)] {
        let set = format!("fluid.resolution.particles_across_depth={n}");
        let o = command().current_dir(root()).args(["check", "cases/verify/forced_roll_3d_convergence.json", "--set", &set]).output().unwrap();
        assert_eq!(o.status.success(), ok, "{n} across: {}", String::from_utf8_lossy(&o.stderr));
    }
    let bad = |sets: &[&str]| {
        let mut a = vec!["check".to_string(), "cases/spheric9_water.json".into()];
        for s in sets {
            a.extend(["--set".to_string(), s.to_string()]);
        }
        let o = command().current_dir(root()).args(&a).output().unwrap();
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    // `check` counts the 3D box's particles as the solver lays them (docs/results/sph_3d.md:
    // 3120 fluid, 40976 wall particles with every wall kept, the preset's) and prices a 3D
    // step so.
    let mut a = vec!["check".to_string(), "cases/spheric9_water.json".into()];
    for s in preset_3d() {
        a.push(s);
    }
    let o = command().current_dir(root()).args(&a).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
    assert!(text.contains("3120 fluid + 40976 wall"), "{text}");
    let wall = text.lines().find(|l| l.trim_start().starts_with("wall time:")).unwrap_or_else(|| panic!("{text}"));
    // A whole coupled 3D run at 8 across is a long job: over half an hour on any machine
    // here (the calibrated estimate on the project's two-core machine: 102 min on
    // 2026-12-24), whether the costs are this machine's calibration or the constants.
    let minutes = if wall.contains(" h") {
        60.0
    } else {
        wall.split_whitespace().find_map(|w| w.parse::<f64>().ok()).filter(|_| wall.contains("min")).unwrap_or(0.0)
    };
    assert!(minutes >= 30.0, "a 31 s 3D run takes more than half an hour: {wall}");
    let e = bad(&["fluid.dimension=3"]);
    assert!(e.contains("depth_friction") && e.contains("3D"), "{e}");
    let e = bad(&["fluid.wall_reach=0.3"]);
    assert!(e.contains("wall_reach") && e.contains("dimension"), "{e}");
    let e = bad(&["fluid.dimension=4"]);
    assert!(e.contains("dimension"), "{e}");
}
