//! The importer: the exported roll FMU in the structure slot gives the native numbers
//! to the bit; saved states; clear errors for malformed FMUs.

use std::io::Write;
use std::path::Path;

use crate::fmu_common::*;
use slosh_structure::StructureComponent;
use slosh_coupler::Component;
use slosh_fmu::{FmuComponent, FmuError, ImportOptions};
use slosh_structure::{RollParams, SphericRoll, TableColumns, Tabulated};

fn fmu_case(dir: &Path, fmu: &Path, params: serde_json::Value) -> std::path::PathBuf {
    let case = serde_json::json!({
        "name": "fmu_empty", "end_time": 31.5,
        "coupling": { "scheme": "explicit_serial", "dt": 0.001 },
        "structure": { "model": "fmu", "file": fmu, "parameters": params },
        "output": { "every": 1, "plot": false }
    });
    let p = dir.join("fmu_case.json");
    std::fs::write(&p, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    p
}

/// `slosh run` with `fmu` in the structure slot must write the same roll history, bit
/// for bit, as the native empty-tank case.
fn assert_run_matches_native(fmu: &Path, scratch_name: &str) {
    let dir = scratch(scratch_name);
    let native = run_case(&root().join("cases/spheric9_empty.json"), &dir.join("native"));
    let case = fmu_case(&dir, fmu, serde_json::json!({ "K_df": 0.54, "mass_motion": 1 }));
    let imported = run_case(&case, &dir.join("fmu"));
    let cols = ["t_s", "xi_m", "phi_rad", "phi_dot_rad_s", "phi_ddot_rad_s2", "work_structure_j"];
    let a = columns(&native.join("timeseries.csv"), &cols);
    let b = columns(&imported.join("timeseries.csv"), &cols);
    assert_eq!(a[0].len(), 31501);
    for (k, name) in cols.iter().enumerate() {
        let same = a[k].iter().zip(&b[k]).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "column {name} differs between the native and the imported run of {}", fmu.display());
    }
    let peak = a[2].iter().fold(0.0f64, |m, x| m.max(x.abs())).to_degrees();
    assert!(peak > 30.0);
}

/// The exported FMI 2.0 FMU in the structure slot gives the native run.
#[test]
fn importer_runs_exported_fmu_identical_to_native() {
    assert_run_matches_native(&exported_fmu(), "import-empty");
}

/// The same with the FMI 3.0 FMU: its enumeration `mass_motion` is an Int64.
#[test]
fn importer_runs_exported_fmi3_fmu_identical_to_native() {
    assert_run_matches_native(&exported_fmu3(), "import-empty-fmi3");
}

fn native_component() -> StructureComponent<SphericRoll> {
    let table = Tabulated::from_csv(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &TableColumns::default()).unwrap();
    let model = SphericRoll::new(RollParams::default(), std::sync::Arc::new(table), 0.0, 0.0, 0.0, 5e-4).unwrap();
    StructureComponent::new("native", model)
}

fn outputs(c: &mut dyn Component) -> Vec<u64> {
    (1..=5).map(|vr| c.get_real(vr).unwrap().to_bits()).collect()
}

/// Steps the imported FMU and the native component in lock-step for 3 s with the same
/// input (ramped over each step when the FMU takes input derivatives, else held); every
/// 500 steps a saved, restored and serialised state must repeat the step to the bit, and
/// the two must agree to the bit after every step.
fn lockstep_with_native(fmu: &mut FmuComponent) {
    let mut nat = native_component();
    let ramp = fmu.accepts_input_derivatives();
    fmu.initialize(0.0).unwrap();
    nat.initialize(0.0).unwrap();
    let h = 1e-3;
    let q = |k: usize| 3.0 * (2.3 * k as f64 * h).sin();
    for k in 0..3000 {
        let t = k as f64 * h;
        let c: [&mut dyn Component; 2] = [&mut *fmu, &mut nat];
        for comp in c {
            comp.set_real(0, q(k)).unwrap();
            if ramp {
                comp.set_real_input_derivative(0, (q(k + 1) - q(k)) / h).unwrap();
            }
        }
        if k % 500 == 0 {
            let s = fmu.save_state().unwrap();
            fmu.do_step(t, h).unwrap();
            let first = outputs(fmu);
            let bytes = fmu.serialize_state(&s).unwrap();
            fmu.restore_state(&s).unwrap();
            fmu.do_step(t, h).unwrap();
            assert_eq!(outputs(fmu), first, "repeat after restore at t = {t}");
            let s2 = fmu.deserialize_state(&bytes).unwrap();
            fmu.do_step(t + h, h).unwrap();
            fmu.restore_state(&s2).unwrap();
            fmu.do_step(t, h).unwrap();
            assert_eq!(outputs(fmu), first, "repeat after deserialise at t = {t}");
        } else {
            fmu.do_step(t, h).unwrap();
        }
        nat.do_step(t, h).unwrap();
        assert_eq!(outputs(fmu), outputs(&mut nat), "imported (FMI {}) and native differ at t = {}", fmu.fmi_major_version(), t + h);
    }
    assert!(f64::from_bits(outputs(&mut nat)[0]).abs() > 0.01, "the roll must move");
}

/// Through the component interface: the imported FMU and the native component step in
/// lock-step with the same ramped input; saved, restored and serialised states repeat
/// steps to the bit; and the states are freed (many saved states, no leak of instances).
#[test]
fn importer_states_are_bit_identical_to_native() {
    let mut fmu = FmuComponent::new("fmu", &exported_fmu(), &ImportOptions::default()).unwrap();
    assert!(fmu.can_save_state() && fmu.accepts_input_derivatives());
    assert_eq!(fmu.fmi_major_version(), 2);
    lockstep_with_native(&mut fmu);
}

/// Through the component interface with FMI 3.0: inputs held over each step (FMI 3.0
/// has no input derivatives), the native component likewise; states repeat steps to the
/// bit; parameters of each type by name.
#[test]
fn fmi3_importer_states_are_bit_identical_to_native() {
    let mut fmu = FmuComponent::new("fmu3", &exported_fmu3(), &ImportOptions::default()).unwrap();
    assert_eq!(fmu.fmi_major_version(), 3);
    assert!(fmu.can_save_state() && !fmu.accepts_input_derivatives());
    assert!(fmu.set_real_input_derivative(0, 1.0).unwrap_err().to_string().contains("FMI 3.0"));
    fmu.set_parameter("K_df", &slosh_fmu::ParamValue::Number(0.54)).unwrap();
    fmu.set_parameter("mass_motion", &slosh_fmu::ParamValue::Number(1.0)).unwrap();
    assert_eq!(fmu.get_integer("mass_motion").unwrap(), 1);
    let e = fmu.set_parameter("mass_motion", &slosh_fmu::ParamValue::Number(1.5)).unwrap_err().to_string();
    assert!(e.contains("mass_motion"), "{e}");
    lockstep_with_native(&mut fmu);
}

/// A PythonFMU FMU declares canGetAndSetFMUstate="false": the importer says so, and
/// refuses to save its state (which is what an implicit scheme would need).
#[test]
fn importer_refuses_state_of_fmu_without_get_set_state() {
    let mut fmu = FmuComponent::new("py", &python_fmu(), &ImportOptions::default()).unwrap();
    assert!(!fmu.can_save_state());
    let e = fmu.save_state().unwrap_err().to_string();
    assert!(e.contains("canGetAndSetFMUstate") && e.contains("implicit"), "{e}");
    // The embedded Python survives unloading and loading the FMU again in one process.
    drop(fmu);
    for _ in 0..2 {
        let mut fmu = FmuComponent::new("py", &python_fmu(), &ImportOptions::default()).unwrap();
        fmu.set_parameter("phi_start", &slosh_fmu::ParamValue::Number(0.1)).unwrap();
        fmu.initialize(0.0).unwrap();
        let vr = fmu.value_ref("phi").unwrap();
        for k in 0..10 {
            fmu.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        let phi = fmu.get_real(vr).unwrap();
        assert!(phi > 0.09 && phi < 0.1, "phi = {phi}");
    }
}

/// A status of error from the FMU comes back with the FMU's own message.
#[test]
fn fmu_error_status_carries_the_fmus_messages() {
    let mut fmu = FmuComponent::new("bad", &exported_fmu(), &ImportOptions::default()).unwrap();
    fmu.set_parameter("K_df", &slosh_fmu::ParamValue::Number(-1.0)).unwrap();
    let e = fmu.initialize(0.0).unwrap_err().to_string();
    assert!(e.contains("fmi2EnterInitializationMode") && e.contains("fmi2Error") && e.contains("K_df"), "{e}");
    // Through the program: a clear error, exit status 1, no crash.
    let dir = scratch("bad-param");
    let case = fmu_case(&dir, &exported_fmu(), serde_json::json!({ "mass_motion": 7 }));
    let o = slosh().arg("run").arg(&case).arg("--out").arg(dir.join("out")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("structure.parameters.mass_motion") && err.contains("is not a law"), "{err}");
    // FMI 3.0: the same, through the non-variadic logger.
    let mut fmu = FmuComponent::new("bad3", &exported_fmu3(), &ImportOptions::default()).unwrap();
    fmu.set_parameter("K_df", &slosh_fmu::ParamValue::Number(-1.0)).unwrap();
    let e = fmu.initialize(0.0).unwrap_err().to_string();
    assert!(e.contains("fmi3EnterInitializationMode") && e.contains("Error") && e.contains("K_df"), "{e}");
    let case = fmu_case(&dir, &exported_fmu3(), serde_json::json!({ "mass_motion": 7 }));
    let o = slosh().arg("run").arg(&case).arg("--out").arg(dir.join("out3")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("structure.parameters.mass_motion") && err.contains("is not a law"), "{err}");
}

/// The FMU's messages reach the importer by category: call tracing with loggingOn,
/// silenced through fmi2SetDebugLogging, while errors still come through.
#[test]
fn fmu_log_messages_honour_the_categories() {
    let opts = ImportOptions { logging_on: true, ..Default::default() };
    let mut fmu = FmuComponent::new("log", &exported_fmu(), &opts).unwrap();
    fmu.initialize(0.0).unwrap();
    fmu.do_step(0.0, 1e-3).unwrap();
    let m = fmu.take_messages();
    assert!(m.iter().any(|l| l == "[fmi2OK] [logCalls] fmi2DoStep"), "{m:?}");
    fmu.set_debug_logging(false, &["logCalls"]).unwrap();
    fmu.take_messages();
    fmu.do_step(1e-3, 1e-3).unwrap();
    assert!(fmu.take_messages().is_empty());
    let e = fmu.set_debug_logging(true, &["noSuchCategory"]).unwrap_err().to_string();
    assert!(e.contains("unknown log category `noSuchCategory`"), "{e}");
}

/// Rewrites the exported FMU with `edit` applied to each (name, bytes) entry.
fn rewrite(dir: &Path, name: &str, edit: impl Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)>) -> std::path::PathBuf {
    let src = std::fs::File::open(exported_fmu()).unwrap();
    let mut zin = zip::ZipArchive::new(src).unwrap();
    let p = dir.join(name);
    let mut zout = zip::ZipWriter::new(std::fs::File::create(&p).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let mut data = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut data).unwrap();
        let n = f.name().to_string();
        if let Some((n2, d2)) = edit(&n, data) {
            zout.start_file(n2.as_str(), zip::write::SimpleFileOptions::default()).unwrap();
            zout.write_all(&d2).unwrap();
        }
    }
    zout.finish().unwrap();
    p
}

fn import_err(p: &Path) -> FmuError {
    FmuComponent::new("x", p, &ImportOptions::default()).map(|_| ()).unwrap_err()
}

#[test]
fn malformed_fmus_give_clear_errors() {
    let dir = scratch("malformed");
    // Truncated archive.
    let bytes = std::fs::read(exported_fmu()).unwrap();
    let cut = dir.join("truncated.fmu");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = import_err(&cut);
    assert!(matches!(e, FmuError::NotAZip { .. }), "{e}");
    assert!(e.to_string().contains("truncated.fmu") && e.to_string().contains("not an FMU"), "{e}");

    // Broken XML: an element left open on line 3.
    let broken = rewrite(&dir, "broken.fmu", |n, d| {
        if n == "modelDescription.xml" {
            let t = String::from_utf8(d).unwrap().replacen("</CoSimulation>", "</CoSimulationX>", 1);
            Some((n.into(), t.into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let e = import_err(&broken);
    assert!(matches!(e, FmuError::InvalidModelDescription { line: Some(_), .. }), "{e}");
    println!("{e}");

    // No modelDescription.xml.
    let none = rewrite(&dir, "nomd.fmu", |n, d| (n != "modelDescription.xml").then(|| (n.into(), d)));
    assert!(matches!(import_err(&none), FmuError::NoModelDescription { .. }));

    // An FMI version other than 2.0 and 3.x is refused.
    let v1 = rewrite(&dir, "v1.fmu", |n, d| {
        if n == "modelDescription.xml" {
            Some((n.into(), String::from_utf8(d).unwrap().replacen("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"", 1).into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let e = import_err(&v1);
    assert!(matches!(e, FmuError::UnsupportedVersion { .. }) && e.to_string().contains("\"1.0\""), "{e}");
    // An FMI 3.0 description looks for the FMI 3.0 platform folder.
    let v3 = rewrite(&dir, "v3.fmu", |n, d| {
        if n == "modelDescription.xml" {
            Some((n.into(), String::from_utf8(d).unwrap().replacen("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"", 1).into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let e = import_err(&v3);
    assert!(matches!(e, FmuError::NoBinary { .. }) && e.to_string().contains("binaries/x86_64-linux/RollSdof.so"), "{e}");

    // Model exchange only.
    let me = rewrite(&dir, "me.fmu", |n, d| {
        if n == "modelDescription.xml" {
            Some((n.into(), String::from_utf8(d).unwrap().replacen("<CoSimulation ", "<ModelExchange ", 1).replacen("</CoSimulation>", "</ModelExchange>", 1).into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let e = import_err(&me);
    assert!(matches!(e, FmuError::UnsupportedKind { .. }), "{e}");

    // No binary for linux64.
    let win = rewrite(&dir, "win.fmu", |n, d| Some((n.replace("linux64", "win64").replace(".so", ".dll"), d)));
    let e = import_err(&win);
    assert!(matches!(e, FmuError::NoBinary { .. }) && e.to_string().contains("binaries/linux64/RollSdof.so"), "{e}");

    // A shared library that lacks the FMI functions (the C maths library).
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .iter()
        .map(Path::new)
        .find(|p| p.is_file())
        .expect("no libm.so.6 found");
    let m = std::fs::read(libm).unwrap();
    let nosym = rewrite(&dir, "nosym.fmu", |n, d| Some((n.into(), if n.ends_with(".so") { m.clone() } else { d })));
    let e = import_err(&nosym);
    assert!(matches!(&e, FmuError::MissingSymbol { symbol, .. } if symbol == "fmi2GetTypesPlatform"), "{e}");

    // Through the program: an error message and status 1, not a crash.
    let case = fmu_case(&dir, &cut, serde_json::json!({}));
    let o = slosh().arg("run").arg(&case).arg("--out").arg(dir.join("out")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not an FMU"), "{err}");
}
