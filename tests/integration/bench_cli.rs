//! `slosh bench --rows driven`, coarse and short: the driven rows' 1- and 2-thread runs,
//! both pair modes and the gathers one neighbour at a time and in blocks of four end in
//! the same state to the bit, and the rows carry what the
//! table states (not the timings, which depend on the machine).

use std::process::Command;

#[test]
fn driven_rows_are_bit_identical_across_threads_and_pair_modes() {
    let dir = std::env::temp_dir().join(format!("slosh_bench_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("bench.json");
    let out = Command::new(env!("CARGO_BIN_EXE_slosh"))
        .args(["bench", "--rows", "driven", "--warm-up", "0.02", "--steps", "20", "--repeats", "1", "--driven-dx", "0.0092", "0.0115", "--lanes", "scalar,native", "--json"])
        .arg(&json)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}\n{}", String::from_utf8_lossy(&out.stderr));
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(t["released"].as_array().unwrap().len(), 0);
    let rows = t["driven"].as_array().unwrap();
    assert_eq!(rows.len(), 12, "2D, 3D and 2D without skin, each in both pair modes and both lanes");
    for r in rows {
        assert_eq!(r["identical"], true, "1 and 2 threads must end in the same state: {r}");
        assert_eq!(r["steps"], 20);
        assert!(r["fluid_particles"].as_u64().unwrap() > 500 && r["wall_particles"].as_u64().unwrap() > 0, "{r}");
        let rb = r["rebuilds_per_step"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rb), "{r}");
        assert!(r["ms_per_step_1"].as_f64().unwrap() > 0.0 && r["efficiency_2"].as_f64().unwrap() > 0.0, "{r}");
    }
    for four in rows.chunks(4) {
        let (g, p) = (&four[0], &four[2]);
        let modes: Vec<_> = four.iter().map(|r| (r["mode"].as_str().unwrap(), r["lanes"].as_str().unwrap())).collect();
        assert_eq!(modes, [("gather", "scalar"), ("gather", "native"), ("pairs_once", "scalar"), ("pairs_once", "native")]);
        for r in four {
            assert_eq!(g["dimension"], r["dimension"]);
            assert_eq!(g["state_hash"], r["state_hash"], "each pair once and the lane blocks must give the scalar gather's bits: {r}");
        }
        // The per-pair buffer costs memory.
        assert!(p["bytes_per_particle"].as_f64().unwrap() > g["bytes_per_particle"].as_f64().unwrap());
    }
    assert_eq!(rows[0]["dimension"], 2);
    assert_eq!(rows[4]["dimension"], 3);
    // Without a skin every step rebuilds the lists.
    assert_eq!(rows[8]["rebuilds_per_step"], 1.0, "{}", rows[8]);
    assert!(text.contains("| 2D comparison, h = 1.3 dx | 2 |") && text.contains("pairs_once"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shipped per-step costs read as the code's former literals would (to the bit), say
/// how each figure was measured, and are what an estimate without a calibration takes.
#[test]
fn shipped_costs_read_exactly_and_are_the_fallback() {
    slosh_spheric9::numbers_read_exactly(slosh::limits::MACHINE_COSTS_JSON).unwrap();
    let m = slosh::limits::shipped();
    let fields: serde_json::Value = serde_json::from_str(slosh::limits::MACHINE_COSTS_JSON).unwrap();
    for k in fields.as_object().unwrap().keys().filter(|k| !k.starts_with('_')) {
        assert!(m.notes.contains_key(k), "no note for `{k}`");
    }
    let c = slosh::calibration::Costs::constants("test");
    assert_eq!((c.coupling_step_s, c.sph2_particle_step_s[0], c.base_memory_bytes), (m.coupling_step_s, m.sph2_particle_step_s, m.base_memory_bytes));
    assert!(c.source.contains("cases/data/machine_costs.json") && !c.calibrated, "{}", c.source);
}
