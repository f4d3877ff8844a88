//! A check no one here wrote: the Modelica Association's Reference FMUs
//! (github.com/modelica/Reference-FMUs), built from their public source for FMI 2.0 and
//! 3.0, import and run, and match fmpy's own simulation of them exactly; beside a liquid
//! they initialise in the FMI order; their statuses and types are named right.
//!
//! CI cannot fetch them, so the tests are ignored; run them with the folder of the built
//! FMUs (`<dir>/2.0/*.fmu`, `<dir>/3.0/*.fmu`):
//!
//! ```text
//! SLOSH_REFERENCE_FMUS=/work/ext/reference-fmus/fmus SLOSH_PYTHON=$PWD/.venv/bin/python \
//!     cargo test --release --test integration reference_fmus -- --ignored --nocapture
//! ```
//!
//! docs/results/reference_fmus.md records how they were built and what this printed.

use std::path::{Path, PathBuf};

use crate::fmu_common::*;
use serde_json::json;
use slosh_fluid::{LiquidComponent, RigidLiquid, RigidLiquidParams};
use slosh_coupler::{Causality, CoSimulation, Component, Scheme, System};
use slosh_fmu::{FmuComponent, ImportOptions};

fn reference(version: &str, model: &str) -> PathBuf {
    let dir = std::env::var_os("SLOSH_REFERENCE_FMUS")
        .expect("SLOSH_REFERENCE_FMUS is not set: the folder with 2.0/<Model>.fmu and 3.0/<Model>.fmu");
    let p = Path::new(&dir).join(version).join(format!("{model}.fmu"));
    assert!(p.is_file(), "{} does not exist", p.display());
    p
}

/// Simulates `fmu` alone through the importer: `steps` steps of about `h` from t = 0 with the
/// inputs at their start values; the real outputs at every communication point.
fn slosh_simulation(fmu: &Path, steps: usize, h: f64) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut c = FmuComponent::new("ref", fmu, &ImportOptions::default()).unwrap();
    let outs: Vec<(String, u32)> =
        c.variables().iter().filter(|v| v.causality == Causality::Output).map(|v| (v.name.clone(), v.value_ref)).collect();
    c.enter_initialization(0.0).unwrap();
    c.initialize(0.0).unwrap();
    let mut rows = Vec::new();
    let read = |c: &mut FmuComponent, t: f64| {
        let mut r = vec![t];
        for (_, vr) in &outs {
            r.push(c.get_real(*vr).unwrap());
        }
        r
    };
    rows.push(read(&mut c, 0.0));
    for k in 0..steps {
        // fmpy's grid: t_k = k h, each step the difference t_{k+1} - t_k (not h itself,
        // which differs from it in the last bit now and then; Roberts, with 10^4 fixed
        // internal steps per communication step, takes one more or fewer on such a
        // step and differs by 4e-8 with steps of exactly h).
        let t = k as f64 * h;
        let dt = (k + 1) as f64 * h - t;
        c.do_step(t, dt).unwrap_or_else(|e| panic!("{}: step at t = {t}: {e}", fmu.display()));
        rows.push(read(&mut c, (k + 1) as f64 * h));
    }
    (outs.into_iter().map(|(n, _)| n).collect(), rows)
}

/// Each model, both FMI versions: the importer's outputs against fmpy's `simulate_fmu`
/// with the same step; the largest deviation must be zero.
#[test]
#[ignore = "needs the Reference FMUs: SLOSH_REFERENCE_FMUS=<dir>"]
fn reference_fmus_match_fmpy_exactly() {
    let dir = scratch("reference");
    let cases: [(&str, &str, f64, usize); 9] = [
        ("2.0", "Dahlquist", 0.1, 100),
        ("2.0", "VanDerPol", 0.01, 2000),
        ("2.0", "BouncingBall", 0.01, 300),
        ("2.0", "Feedthrough", 0.1, 20),
        ("3.0", "Dahlquist", 0.1, 100),
        ("3.0", "VanDerPol", 0.01, 2000),
        ("3.0", "BouncingBall", 0.01, 300),
        ("3.0", "Feedthrough", 0.1, 20),
        ("3.0", "Roberts", 0.01, 100),
    ];
    let mut report = String::new();
    for (v, model, h, steps) in cases {
        let fmu = reference(v, model);
        let (names, rows) = slosh_simulation(&fmu, steps, h);
        let out = dir.join(format!("{model}-{v}.csv"));
        let stop = format!("{}", steps as f64 * h);
        fmpy(&["simulate", fmu.to_str().unwrap(), out.to_str().unwrap(), &stop, &format!("{h}")]);
        let mut cols: Vec<&str> = vec!["time"];
        cols.extend(names.iter().map(String::as_str));
        let f = columns(&out, &cols);
        assert_eq!(f[0].len(), rows.len(), "{model} {v}: fmpy gave {} points, slosh {}", f[0].len(), rows.len());
        let mut dev = 0.0f64;
        for (i, row) in rows.iter().enumerate() {
            assert!((f[0][i] - row[0]).abs() < 1e-9, "{model} {v}: time {} vs {}", f[0][i], row[0]);
            for k in 1..cols.len() {
                dev = dev.max((f[k][i] - row[k]).abs());
            }
        }
        let line = format!("FMI {v} {model}: {} points, outputs {:?}: max |slosh - fmpy| = {dev:e}\n", rows.len(), names);
        print!("{line}");
        report.push_str(&line);
        assert!(dev == 0.0, "{model} {v}: slosh and fmpy differ by {dev:e}");
    }
    let _ = std::fs::write(dir.join("report.txt"), report);
}

/// Feedthrough (2.0 and 3.0) beside `rigid_liquid`, connected by name: before the FMI
/// initialisation order it gave `fmi2GetReal: Illegal call sequence`. Through the
/// library it runs; `slosh check` refuses the case (it has no `phi` for the run to
/// record) with that reason, not a failure inside the run.
#[test]
#[ignore = "needs the Reference FMUs: SLOSH_REFERENCE_FMUS=<dir>"]
fn feedthrough_beside_a_liquid_initialises_in_order() {
    for v in ["2.0", "3.0"] {
        let fmu = reference(v, "Feedthrough");
        let mut sys = System::new();
        // Off-centre, so that the moment is not zero at rest and goes round the loop.
        let p = RigidLiquidParams { added_inertia: 1.0, mass: 5.0, com_x: 0.001, com_y: -0.2, g: 9.81 };
        sys.add(Box::new(LiquidComponent::new("fluid", RigidLiquid::new(p).unwrap()))).unwrap();
        sys.add(Box::new(FmuComponent::new("structure", &fmu, &ImportOptions::default()).unwrap())).unwrap();
        sys.connect("fluid.Q_fluid", "structure.Float64_continuous_input").unwrap();
        sys.connect("structure.Float64_continuous_output", "fluid.phi").unwrap();
        let mut sim = CoSimulation::new(sys, Scheme::ExplicitSerial, 0.0, 0.01).unwrap();
        for _ in 0..100 {
            sim.step().unwrap_or_else(|e| panic!("Feedthrough {v} beside rigid_liquid: {e}"));
        }
        let q = sim.system_mut().get("fluid.Q_fluid").unwrap();
        let out = sim.system_mut().get("structure.Float64_continuous_output").unwrap();
        println!("Feedthrough {v} + rigid_liquid, 1 s: Q_fluid = {q:e}, Float64_continuous_output = {out:e}");
        assert!(q.is_finite() && out.is_finite() && q != 0.0);
        // Feedthrough passes its input on: what the fluid returned last is what it sees.
        assert_eq!(out, q, "Feedthrough {v}: the output is not the input");

        let dir = scratch(&format!("feedthrough-{v}"));
        let case = json!({
            "name": "feedthrough", "end_time": 1.0, "coupling": { "dt": 0.01 },
            "structure": { "model": "fmu", "file": fmu },
            "fluid": { "model": "rigid_liquid", "added_inertia": 1.0, "mass": 5.0, "com_x": 0.0, "com_y": -0.2, "g": 9.81 },
            "connections": [["fluid.Q_fluid", "structure.Float64_continuous_input"], ["structure.Float64_continuous_output", "fluid.phi"]]
        });
        let p = dir.join("c.json");
        std::fs::write(&p, case.to_string()).unwrap();
        let o = slosh().arg("check").arg(&p).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        println!("slosh check (Feedthrough {v} + rigid_liquid): {}", e.trim());
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(e.contains("structure.phi") && e.contains("Float64_continuous_output"), "{e}");
    }
}

/// Stair counts to 10 and then stops: FMI 2.0's `fmi2Discard` comes with the reason
/// (`fmi2Terminated`), FMI 3.0's `terminateSimulation` too; its Int32 `counter` (and
/// Feedthrough's Float32) is named with its type when connected.
#[test]
#[ignore = "needs the Reference FMUs: SLOSH_REFERENCE_FMUS=<dir>"]
fn stair_stops_with_a_reason_and_types_are_named() {
    for v in ["2.0", "3.0"] {
        let mut c = FmuComponent::new("stair", &reference(v, "Stair"), &ImportOptions::default()).unwrap();
        c.enter_initialization(0.0).unwrap();
        c.initialize(0.0).unwrap();
        let mut err = None;
        for k in 0..200 {
            if let Err(e) = c.do_step(k as f64 * 0.1, 0.1) {
                err = Some(e.to_string());
                break;
            }
        }
        let e = err.expect("Stair never stopped");
        println!("Stair {v}: {e}");
        if v == "2.0" {
            assert!(e.contains("fmi2Discard") && e.contains("fmi2Terminated") && e.contains("end the simulation"), "{e}");
        } else {
            assert!(e.contains("terminate") && !e.contains("fmi2"), "{e}");
        }
        let mut sys = System::new();
        let p = RigidLiquidParams { added_inertia: 1.0, mass: 5.0, com_x: 0.0, com_y: -0.2, g: 9.81 };
        sys.add(Box::new(LiquidComponent::new("fluid", RigidLiquid::new(p).unwrap()))).unwrap();
        sys.add(Box::new(FmuComponent::new("structure", &reference(v, "Stair"), &ImportOptions::default()).unwrap())).unwrap();
        let e = sys.connect("structure.counter", "fluid.phi").unwrap_err().to_string();
        println!("Stair {v} counter: {e}");
        let ty = if v == "2.0" { "Integer" } else { "Int32" };
        assert!(e.contains(&format!("of type {ty}")) && !e.contains("has no variable"), "{e}");
    }
    let mut sys = System::new();
    sys.add(Box::new(FmuComponent::new("structure", &reference("3.0", "Feedthrough"), &ImportOptions::default()).unwrap())).unwrap();
    let p = RigidLiquidParams { added_inertia: 1.0, mass: 5.0, com_x: 0.0, com_y: -0.2, g: 9.81 };
    sys.add(Box::new(LiquidComponent::new("fluid", RigidLiquid::new(p).unwrap()))).unwrap();
    let e = sys.connect("structure.Float32_continuous_output", "fluid.phi").unwrap_err().to_string();
    println!("Feedthrough 3.0 Float32: {e}");
    assert!(e.contains("of type Float32"), "{e}");
}
