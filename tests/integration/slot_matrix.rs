//! The whole matrix of slot fillings, not one cell: structure {native `spheric_roll`,
//! exported FMI 2.0 FMU, exported FMI 3.0 FMU, a PythonFMU roll and its native twin
//! `linear_roll`} x liquid {none, `table`, `rigid_liquid`, `linear_sloshing`, SPH at the
//! coarsest resolution} x scheme {explicit serial, explicit parallel, implicit}.
//!
//! Every cell either runs or is refused by `slosh check` with its reason. The exported
//! FMU rows agree with the native `spheric_roll` row, the PythonFMU roll with
//! `linear_roll`, to 1e-12 rad wherever the two sides compute the same thing; where
//! they cannot, the test says why and bounds the difference instead:
//!
//! * an FMI 3.0 FMU has no input derivatives, so it holds `Q_fluid` over a step where
//!   the native roll follows the ramp from the step's start to the moment the liquid
//!   returned (explicit serial and implicit schemes with a liquid whose moment changes);
//!   `slosh run` notes on stderr, in exactly those cells, that the FMI 3.0 FMU cannot
//!   take the ramp. With `coupling.input_derivatives = false` no component gets a
//!   ramp (the liquid neither): the FMI 3.0 FMU so run (`fmu3_held`) and the native
//!   roll so run (`spheric_roll_held`) agree to 1e-12 rad in every cell, with no note
//!   (and the held and the ramped native rolls differ where a ramp exists, so the
//!   switch is seen);
//! * the PythonFMU roll (tests/python/LinearRollPy.py) holds its input and steps with
//!   the closed form, its twin ramps the input and integrates with RK4 sub-steps: the
//!   same O(dt) input difference, plus the RK4 truncation error.
//!
//! The mission bug this matrix was written for: before the master followed the FMI
//! initialisation protocol, every FMU row with a liquid failed with `fmi2GetReal ... of a
//! calculated variable is not allowed in state Instantiated`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::fmu_common::*;
use serde_json::{json, Value};

const SCHEMES: [&str; 3] = ["explicit_serial", "explicit_parallel", "implicit"];
const LIQUIDS: [&str; 5] = ["none", "table", "rigid_liquid", "linear_sloshing", "sph"];

/// The linear roll of the PythonFMU and of its native twin: a constant moment starts it.
const LINEAR: (f64, f64, f64, f64) = (26.9, 0.326, 286.452, 5.0);

fn structure(name: &str) -> Value {
    let (i, c, k, m0) = LINEAR;
    match name {
        // The exported FMU's defaults are this structure (the benchmark's roll, driven by
        // the measured record).
        "spheric_roll" => json!({
            "model": "spheric_roll",
            "params": { "I0": 26.9, "m": 4.978, "S_G": -29.2, "K_df": 0.54, "B_phi": 0.326, "g": 9.81 },
            "mass_motion": { "law": "table", "file": root().join("cases/data/spheric9_T1-94_A100mm.csv") },
            "max_substep": 0.0005
        }),
        "spheric_roll_held" => structure("spheric_roll"),
        "fmu3_held" => structure("fmu3"),
        "fmu2" => json!({ "model": "fmu", "file": exported_fmu() }),
        "fmu3" => json!({ "model": "fmu", "file": exported_fmu3() }),
        "pythonfmu" => json!({
            "model": "fmu", "file": python_fmu(),
            "parameters": { "inertia": i, "damping": c, "stiffness": k, "moment": m0, "phi_start": 0.0 }
        }),
        "linear_roll" => json!({
            "model": "linear_roll",
            "params": { "inertia": i, "damping": c, "stiffness": k, "moment": m0 },
            "max_substep": 1e-4
        }),
        _ => unreachable!(),
    }
}

fn liquid(name: &str, dir: &Path) -> Option<Value> {
    match name {
        "none" => None,
        "table" => {
            let p = dir.join("moment.csv");
            if !p.is_file() {
                let mut s = String::from("t,Q\n");
                for k in 0..=1000 {
                    let t = k as f64 * 0.01;
                    s.push_str(&format!("{t},{}\n", 3.0 * (3.0 * t).sin()));
                }
                std::fs::write(&p, s).unwrap();
            }
            Some(json!({ "model": "table", "file": p, "time_column": "t", "column": "Q" }))
        }
        "rigid_liquid" => Some(json!({ "model": "rigid_liquid", "added_inertia": 1.2, "mass": 5.0, "com_x": 0.0, "com_y": -0.2, "g": 9.81 })),
        "linear_sloshing" => Some(json!({ "model": "linear_sloshing", "liquid": "water", "modes": 8, "damping": { "model": "boundary_layer" } })),
        "sph" => Some(json!({
            "model": "sph", "liquid": "water", "resolution": { "particles_across_depth": 8 }, "settling_time": 0.1
        })),
        _ => unreachable!(),
    }
}

/// What one cell did: its roll history and what `slosh run` said on stderr, or
/// `slosh check`'s refusal.
#[derive(Clone, Debug)]
enum Outcome {
    Ran { t: Vec<f64>, phi: Vec<f64>, stderr: String },
    Refused(String),
}

/// The note `slosh run` gives for an FMU that cannot take the input derivatives the
/// scheme would pass.
const NOTE: &str = "cannot take input derivatives";

fn run_cell(dir: &Path, s: &str, l: &str, scheme: &str) -> Outcome {
    let end = if l == "sph" { 1.0 } else { 3.0 };
    let mut case = json!({
        "name": format!("{s}-{l}-{scheme}"),
        "end_time": end,
        "coupling": { "scheme": scheme, "dt": 0.002 },
        "structure": structure(s),
        "output": { "every": 1, "plot": false }
    });
    if let Some(f) = liquid(l, dir) {
        case["fluid"] = f;
    }
    if s.ends_with("_held") {
        case["coupling"]["input_derivatives"] = json!(false);
    }
    let name = format!("{s}-{l}-{scheme}");
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    let check = slosh().arg("check").arg(&path).output().unwrap();
    if !check.status.success() {
        return Outcome::Refused(String::from_utf8_lossy(&check.stderr).into_owned());
    }
    let out = dir.join(&name);
    let o = slosh().arg("run").arg(&path).arg("--out").arg(&out).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "cell {name} passed `slosh check` but `slosh run` failed: {}", String::from_utf8_lossy(&o.stderr));
    let c = columns(&out.join("timeseries.csv"), &["t_s", "phi_rad"]);
    Outcome::Ran { t: c[0].clone(), phi: c[1].clone(), stderr: String::from_utf8_lossy(&o.stderr).into_owned() }
}

/// A cell: structure, liquid, scheme.
type Cell = (&'static str, &'static str, &'static str);

/// Runs every cell of `structures` x liquids x schemes, two at a time.
fn run_matrix(name: &str, structures: &[&'static str]) -> (PathBuf, Vec<Cell>, Vec<Outcome>) {
    let dir = scratch(name);
    // Export and build the FMUs once, before the workers need them.
    let _ = (exported_fmu(), exported_fmu3(), python_fmu());
    let cells: Vec<Cell> =
        structures.iter().flat_map(|s| LIQUIDS.iter().flat_map(move |l| SCHEMES.iter().map(move |k| (*s, *l, *k)))).collect();
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; cells.len()]);
    let next = AtomicUsize::new(0);
    std::thread::scope(|sc| {
        for _ in 0..2 {
            sc.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(&(s, l, k)) = cells.get(i) else { break };
                let r = run_cell(&dir, s, l, k);
                results.lock().unwrap()[i] = Some(r);
            });
        }
    });
    let results = results.into_inner().unwrap().into_iter().map(Option::unwrap).collect();
    (dir, cells, results)
}

/// The exported FMI 2.0 and 3.0 roll FMUs against the native `spheric_roll`, and both
/// sides with their inputs held (`coupling.input_derivatives = false`).
#[test]
fn exported_roll_fmus_with_every_liquid_and_scheme() {
    check_matrix(
        "matrix-exported",
        &["spheric_roll", "spheric_roll_held", "fmu2", "fmu3", "fmu3_held"],
        &[("fmu2", "spheric_roll"), ("fmu3", "spheric_roll"), ("fmu3_held", "spheric_roll_held")],
    );
}

/// The PythonFMU roll against its native twin `linear_roll`.
#[test]
fn pythonfmu_roll_with_every_liquid_and_scheme() {
    check_matrix("matrix-pythonfmu", &["pythonfmu", "linear_roll"], &[("pythonfmu", "linear_roll")]);
}

/// Runs the cells and checks refusals and twins.
fn check_matrix(name: &str, structures: &[&'static str], twins: &[(&str, &str)]) {
    let (dir, cells, results) = run_matrix(name, structures);
    let get = |s: &str, l: &str, k: &str| -> &Outcome {
        let i = cells.iter().position(|c| *c == (s, l, k)).unwrap();
        &results[i]
    };

    // Refusals: only where a component cannot save its state and the scheme is implicit.
    let mut table = String::new();
    for (i, (s, l, k)) in cells.iter().enumerate() {
        match &results[i] {
            Outcome::Refused(msg) => {
                table.push_str(&format!("{s:>12} {l:>16} {k:>17}: refused: {}\n", msg.trim()));
                assert_eq!(*k, "implicit", "cell {s}/{l}/{k} was refused: {msg}");
                assert!(msg.contains("cannot save its state"), "cell {s}/{l}/{k} refused without the reason: {msg}");
            }
            Outcome::Ran { phi, .. } => {
                let peak = phi.iter().fold(0.0f64, |m, p| m.max(p.abs()));
                assert!(phi.iter().all(|p| p.is_finite()), "cell {s}/{l}/{k}: non-finite roll");
                table.push_str(&format!("{s:>12} {l:>16} {k:>17}: ran, max |phi| = {peak:.6e} rad\n"));
            }
        }
    }
    // The exported roll FMU can save its state: all its cells run, as do the native ones.
    for s in structures.iter().filter(|s| **s != "pythonfmu") {
        for l in LIQUIDS {
            for k in SCHEMES {
                assert!(matches!(get(s, l, k), Outcome::Ran { .. }), "cell {s}/{l}/{k} did not run:\n{table}");
            }
        }
    }

    // The twins. `exact` says where the two sides compute the same numbers.
    let mut report = String::new();
    for &(row, twin) in twins {
        for l in LIQUIDS {
            for k in SCHEMES {
                let (Outcome::Ran { t: ta, phi: a, stderr }, Outcome::Ran { t: tb, phi: b, .. }) = (get(row, l, k), get(twin, l, k)) else {
                    // A refused PythonFMU cell: its twin ran, the refusal was checked above.
                    report.push_str(&format!("{row:>10} vs {twin:<12} {l:>16} {k:>17}: refused\n"));
                    continue;
                };
                let d = max_diff(ta, a, tb, b);
                let peak = b.iter().fold(0.0f64, |m, p| m.max(p.abs()));
                // Where the structure's input changes over a step and the scheme feeds it
                // forward, a side that holds its input (FMI 3.0, PythonFMU) differs from one
                // that follows the ramp by O(dt) in the moment.
                let moment_varies = l != "none";
                let held_differs = moment_varies && k != "explicit_parallel";
                let exact = match row {
                    "fmu2" | "fmu3_held" => true,
                    _ => !held_differs,
                };
                // The note: an FMI 3.0 FMU where the scheme would ramp its input, and
                // nowhere else (the FMI 2.0 FMU takes the ramp; the PythonFMU's note is
                // not checked, its twin is no exact comparison).
                match row {
                    "fmu3" => assert_eq!(stderr.contains(NOTE), held_differs, "{row}/{l}/{k}: note on stderr: {stderr}"),
                    "fmu2" | "fmu3_held" => assert!(!stderr.contains(NOTE), "{row}/{l}/{k}: a note where no input derivatives are lost: {stderr}"),
                    _ => {}
                }
                if let (true, Some(Outcome::Ran { t: tr, phi: ramped, .. })) = (row == "fmu3_held", cells.iter().position(|c| *c == ("spheric_roll", l, k)).map(|i| &results[i])) {
                    // The switch is seen: where the FMI 3.0 FMU differs from the ramped
                    // native roll, so does the held one.
                    let dr = max_diff(tr, ramped, tb, b);
                    report.push_str(&format!("{:>10} vs {:<12} {l:>16} {k:>17}: max |dphi| = {dr:.3e} rad (held vs ramped)\n", "held", "spheric_roll"));
                    if held_differs {
                        assert!(dr > 1e-9, "liquid {l}, scheme {k}: holding the inputs changed the native roll by only {dr:e} rad");
                    } else {
                        assert!(dr <= 1e-12, "liquid {l}, scheme {k}: nothing to hold, yet held and ramped differ by {dr:e} rad");
                    }
                }
                report.push_str(&format!("{row:>10} vs {twin:<12} {l:>16} {k:>17}: max |dphi| = {d:.3e} rad (peak {peak:.3e})\n"));
                assert!(peak > 1e-4, "{twin}/{l}/{k}: the roll hardly moves (peak {peak:e} rad); the comparison would be empty");
                if exact {
                    assert!(d <= 1e-12, "{row} vs {twin}, liquid {l}, scheme {k}: max |dphi| = {d:e} rad > 1e-12\n{report}");
                } else {
                    // O(dt) input difference: a few per mille of the motion at most.
                    assert!(d <= 5e-3 * peak, "{row} vs {twin}, liquid {l}, scheme {k}: max |dphi| = {d:e} rad\n{report}");
                }
            }
        }
    }
    println!("{table}\n{report}");
    let _ = std::fs::write(dir.join("matrix.txt"), format!("{table}\n{report}"));
}
