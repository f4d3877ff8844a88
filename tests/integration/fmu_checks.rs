//! What `slosh check` and `slosh fmu export` refuse from the files alone, and the words
//! the importer uses (issue 12: FMU items of sections 1, 4 and 5). Each test failed
//! before its fix.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::fmu_common::*;
use serde_json::json;
use slosh_coupler::Component;
use slosh_fmu::{FmuComponent, ImportOptions};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write_case(dir: &Path, name: &str, case: serde_json::Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(&case).unwrap()).unwrap();
    p
}

fn check(case: &Path) -> Output {
    slosh().arg("check").arg(case).output().unwrap()
}

/// A copy of `fmu` with `edit` applied to each (name, bytes) entry.
fn rewrite(src: &Path, dst: &Path, edit: impl Fn(&str, Vec<u8>) -> Option<(String, Vec<u8>)>) -> PathBuf {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let mut data = Vec::new();
        f.read_to_end(&mut data).unwrap();
        let n = f.name().to_string();
        if let Some((n2, d2)) = edit(&n, data) {
            zout.start_file(n2.as_str(), zip::write::SimpleFileOptions::default()).unwrap();
            zout.write_all(&d2).unwrap();
        }
    }
    zout.finish().unwrap();
    dst.to_path_buf()
}

fn member(fmu: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut f = z.by_name(name).unwrap_or_else(|_| panic!("{}: no {name}", fmu.display()));
    let mut d = Vec::new();
    f.read_to_end(&mut d).unwrap();
    d
}

/// A structure FMU without a `phi` output is refused at `check` (it passed, and `run`
/// then said "the roll angle became non-finite at t = 0.1 s").
#[test]
fn check_refuses_a_structure_fmu_without_phi() {
    let dir = scratch("nophi");
    let fmu = rewrite(&exported_fmu(), &dir.join("nophi.fmu"), |n, d| {
        if n == "modelDescription.xml" {
            let t = String::from_utf8(d).unwrap().replace("name=\"phi\"", "name=\"roll\"");
            Some((n.into(), t.into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let case = write_case(&dir, "c.json", json!({
        "name": "nophi", "end_time": 0.5, "coupling": { "dt": 0.01 },
        "structure": { "model": "fmu", "file": fmu }
    }));
    let o = check(&case);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("structure.phi") && e.contains("no variable `phi`") && e.contains("roll"), "{e}");
    let o = slosh().arg("run").arg(&case).arg("--out").arg(dir.join("out")).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("no variable `phi`") && !e.contains("non-finite"), "{e}");
}

/// A connection to an FMU variable of a type other than real says so (it said the
/// variable was missing: "has no variable `mass_motion` (it has: ...)"), in FMI 2.0
/// (an Enumeration) and FMI 3.0 (an Enumeration, the `time` Float64 aside).
#[test]
fn a_connection_to_a_non_real_variable_names_its_type() {
    let dir = scratch("wrongtype");
    for (k, fmu) in [exported_fmu(), exported_fmu3()].iter().enumerate() {
        let case = write_case(&dir, &format!("c{k}.json"), json!({
            "name": "wrongtype", "end_time": 0.5, "coupling": { "dt": 0.01 },
            "structure": { "model": "fmu", "file": fmu },
            "fluid": { "model": "rigid_liquid", "added_inertia": 1.0, "mass": 5.0, "com_x": 0.0, "com_y": -0.2, "g": 9.81 },
            "connections": [["fluid.Q_fluid", "structure.Q_fluid"], ["structure.mass_motion", "fluid.phi"]]
        }));
        let o = check(&case);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(e.contains("`mass_motion`") && e.contains("of type Enumeration") && e.contains("only real"), "{e}");
        assert!(!e.contains("has no variable"), "{e}");
    }
}

/// A missing `mass_motion_file` of the FMU is refused at `check` (it said ok and the
/// run failed at its start).
#[test]
fn check_refuses_a_missing_fmu_mass_motion_file() {
    let dir = scratch("nofile");
    for (k, fmu) in [exported_fmu(), exported_fmu3()].iter().enumerate() {
        let case = write_case(&dir, &format!("c{k}.json"), json!({
            "name": "nofile", "end_time": 0.5, "coupling": { "dt": 0.01 },
            "structure": { "model": "fmu", "file": fmu, "parameters": { "mass_motion": 1, "mass_motion_file": "/no/such/record.csv" } }
        }));
        let o = check(&case);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(e.contains("mass_motion_file") && e.contains("/no/such/record.csv"), "{e}");
    }
}

/// An implicit scheme with a component that cannot save its state is refused at
/// `check`, with the reason (it passed `check`; `run` refused).
#[test]
fn check_refuses_an_implicit_scheme_for_an_fmu_that_cannot_save_its_state() {
    let dir = scratch("nostate");
    let fmu = rewrite(&exported_fmu(), &dir.join("nostate.fmu"), |n, d| {
        if n == "modelDescription.xml" {
            let t = String::from_utf8(d).unwrap().replace("canGetAndSetFMUstate=\"true\"", "canGetAndSetFMUstate=\"false\"");
            Some((n.into(), t.into_bytes()))
        } else {
            Some((n.into(), d))
        }
    });
    let case = write_case(&dir, "c.json", json!({
        "name": "nostate", "end_time": 0.5, "coupling": { "scheme": "implicit", "dt": 0.01 },
        "structure": { "model": "fmu", "file": fmu },
        "fluid": { "model": "rigid_liquid", "added_inertia": 1.0, "mass": 5.0, "com_x": 0.0, "com_y": -0.2, "g": 9.81 }
    }));
    let o = check(&case);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot save its state") && e.contains("explicit"), "{e}");
}

/// FMI 3.0 statuses, messages, log categories and documentation speak of FMI 3.0 (they
/// said `fmi3SetFloat64 returned fmi2Error` and `fmi2SetReal`).
#[test]
fn the_fmi3_fmu_and_its_import_speak_fmi3() {
    let mut fmu = FmuComponent::new("s3", &exported_fmu3(), &ImportOptions::default()).unwrap();
    let e = fmu.set_real(0, f64::NAN).unwrap_err().to_string();
    assert!(e.contains("fmi3SetFloat64 returned fmi3Error"), "{e}");
    assert!(!e.contains("fmi2"), "{e}");
    fmu.initialize(0.0).unwrap();
    let e = fmu.set_real(100, 1.0).unwrap_err().to_string();
    assert!(!e.contains("fmi2"), "{e}");
    for name in ["documentation/index.html", "modelDescription.xml"] {
        let text = String::from_utf8(member(&exported_fmu3(), name)).unwrap();
        assert!(!text.contains("fmi2") && !text.contains("FMI 2.0"), "{name} of the FMI 3.0 FMU speaks of FMI 2.0:\n{text}");
    }
    let doc2 = String::from_utf8(member(&exported_fmu(), "documentation/index.html")).unwrap();
    assert!(doc2.contains("FMI 2.0") && doc2.contains("fmi2SetRealInputDerivatives"));
}

/// The library inside the exported FMUs has no debug information: under 4 MB (the
/// library with it is 16 MB in release with `debug = 1`; Cargo now builds the FMU
/// libraries without it, `strip = "debuginfo"` in their profiles, and the exporter
/// strips whatever `--lib` gives it).
#[test]
fn the_exported_library_is_stripped() {
    for (fmu, m) in [(exported_fmu(), "binaries/linux64/RollSdof.so"), (exported_fmu3(), "binaries/x86_64-linux/RollSdof.so")] {
        let lib = member(&fmu, m);
        println!("{m}: {} bytes", lib.len());
        assert!(lib.len() < 4_000_000, "{m} is {} bytes", lib.len());
        // (The text `.debug_info` itself stays: std's symboliser names the section.)
    }
}

/// The `slosh` program alone, copied into an empty folder and run there, exports the
/// roll FMUs and a case's liquid FMUs, which fmpy validates and steps: the FMU
/// libraries and the measured record are built into the program (it looked for
/// `libslosh_*_fmu.so` beside itself or in `deps/`, so a copied or installed program
/// could not export).
#[test]
fn a_copied_program_exports_the_fmus_with_nothing_beside_it() {
    let dir = scratch("copied");
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let exe = bin.join("slosh");
    std::fs::copy(env!("CARGO_BIN_EXE_slosh"), &exe).unwrap();
    assert_eq!(std::fs::read_dir(&bin).unwrap().count(), 1);
    let case = root().join("cases/spheric9_water_linear.json");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(&exe).args(args).current_dir(&dir).env_remove("CARGO_MANIFEST_DIR").output().unwrap();
        assert!(o.status.success(), "copied slosh {args:?}: {}", stderr(&o));
    };
    run(&["fmu", "export", "--out", "roll"]);
    run(&["fmu", "export", case.to_str().unwrap(), "--slot", "fluid", "--out", "liquid"]);
    for fmu in ["roll/RollSdof.fmu", "roll/RollSdof-fmi3.fmu", "liquid/SloshLiquid.fmu", "liquid/SloshLiquid-fmi3.fmu"] {
        let p = dir.join(fmu);
        let problems: Vec<String> = serde_json::from_str(&fmpy(&["validate", p.to_str().unwrap()])).unwrap();
        assert!(problems.is_empty(), "{fmu}: {problems:?}");
        let out = dir.join(format!("{}.csv", fmu.replace('/', "-")));
        fmpy(&["simulate", p.to_str().unwrap(), out.to_str().unwrap(), "0.2", "0.002"]);
        assert!(columns(&out, &["time"])[0].len() > 100, "{fmu}: fmpy did not step it");
    }
    // The roll FMU carries the whole measured record, as from the repository.
    let record = member(&dir.join("roll/RollSdof.fmu"), "resources/spheric9_T1-94_A100mm.csv");
    assert_eq!(record, std::fs::read(root().join("cases/data/spheric9_T1-94_A100mm.csv")).unwrap());
    // And it drives the tank: fmpy's roll from the copied program's FMU moves.
    let out = dir.join("roll-driven.csv");
    fmpy(&["simulate", dir.join("roll/RollSdof.fmu").to_str().unwrap(), out.to_str().unwrap(), "3", "0.001"]);
    let phi = &columns(&out, &["phi"])[0];
    assert!(phi.iter().any(|p| p.abs() > 0.01), "the roll FMU of the copied program does not roll");
}

/// `fmu export` into a folder that holds an earlier export asks for `--overwrite`
/// (it replaced the FMUs silently, where `run` asks), and leaves the earlier FMUs as
/// they were; with `--overwrite` it replaces them. For the roll and the liquid FMUs.
#[test]
fn fmu_export_over_an_earlier_export_asks_for_overwrite() {
    let dir = scratch("overwrite");
    let case = root().join("cases/spheric9_water_linear.json");
    let roll = |extra: &[&str]| slosh().args(["fmu", "export", "--out"]).arg(dir.join("roll")).args(extra).output().unwrap();
    let liquid = |extra: &[&str]| {
        slosh().args(["fmu", "export"]).arg(&case).args(["--slot", "fluid", "--out"]).arg(dir.join("liquid")).args(extra).output().unwrap()
    };
    for (export, files) in [(&roll as &dyn Fn(&[&str]) -> Output, ["roll/RollSdof.fmu", "roll/RollSdof-fmi3.fmu"]), (&liquid, ["liquid/SloshLiquid.fmu", "liquid/SloshLiquid-fmi3.fmu"])] {
        let o = export(&[]);
        assert!(o.status.success(), "{}", stderr(&o));
        // Mark the earlier export, to see whether it is replaced.
        for f in files {
            std::fs::write(dir.join(f), b"earlier").unwrap();
        }
        let o = export(&[]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(e.contains("--overwrite") && e.contains(files[0].split('/').nth(1).unwrap()) && e.contains("earlier export"), "{e}");
        for f in files {
            assert_eq!(std::fs::read(dir.join(f)).unwrap(), b"earlier", "{f} was replaced without --overwrite");
        }
        let o = export(&["--overwrite"]);
        assert!(o.status.success(), "{}", stderr(&o));
        for f in files {
            assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 100_000, "{f} was not replaced with --overwrite");
        }
    }
}

/// `slosh fmu --help` speaks of the liquid FMUs as well as of the roll FMU (it spoke of
/// the roll model only), and `slosh fmu export --help` of `--slot fluid` and `--overwrite`.
#[test]
fn fmu_help_speaks_of_the_liquid_fmus() {
    let o = slosh().args(["fmu", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    assert!(h.contains("liquid") && h.contains("SloshLiquid.fmu") && h.contains("RollSdof.fmu"), "{h}");
    let o = slosh().args(["fmu", "export", "--help"]).output().unwrap();
    let h = String::from_utf8_lossy(&o.stdout);
    assert!(h.contains("--slot fluid") && h.contains("--overwrite") && h.contains("built into this program"), "{h}");
}

/// `fmu export` checks its library for the FMI functions (it packed any file), and its
/// errors name the file at fault once (they blamed the library for a bad `--table` or
/// `--out` and repeated the OS error).
#[test]
fn fmu_export_refuses_bad_inputs_naming_them() {
    let dir = scratch("export-errors");
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .iter()
        .map(Path::new)
        .find(|p| p.is_file())
        .expect("no libm.so.6 found");
    let o = slosh().args(["fmu", "export", "--out"]).arg(dir.join("a")).arg("--lib").arg(libm).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("libm.so.6") && e.contains("does not export `fmi2"), "{e}");
    assert!(!dir.join("a/RollSdof.fmu").exists(), "an FMU was written from a library without FMI functions");

    let o = slosh().args(["fmu", "export", "--out"]).arg(dir.join("b")).arg("--table").arg("/no/such/table.csv").output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("/no/such/table.csv") && !e.contains("library"), "{e}");
    assert_eq!(e.matches("No such file or directory").count(), 1, "{e}");

    // A table the FMU would refuse at initialisation (time not increasing) is refused
    // at export, naming the file and the line (it was packed and failed in the run).
    let bad = dir.join("backwards.csv");
    std::fs::write(&bad, "t_s,xi_m,dxi_dt_m_s,d2xi_dt2_m_s2\n0,0,0,0\n0.1,0,0,0\n0.05,0,0,0\n").unwrap();
    let o = slosh().args(["fmu", "export", "--out"]).arg(dir.join("c")).arg("--table").arg(&bad).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("backwards.csv") && e.contains("line 4") && e.contains("increase"), "{e}");
    assert!(!dir.join("c/RollSdof.fmu").exists(), "an FMU was written with a table it would refuse");

    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = slosh().args(["fmu", "export", "--out"]).arg(&file).output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("a-file") && !e.contains("library"), "{e}");
}

/// An FMU whose library lacks the FMI functions names the `.fmu` and the member (it
/// named the unpacked temporary copy, deleted by then).
#[test]
fn a_library_without_fmi_symbols_names_the_fmu_and_member() {
    let dir = scratch("nosym");
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .iter()
        .map(Path::new)
        .find(|p| p.is_file())
        .expect("no libm.so.6 found");
    let m = std::fs::read(libm).unwrap();
    let fmu = rewrite(&exported_fmu(), &dir.join("nosym.fmu"), |n, d| Some((n.into(), if n.ends_with(".so") { m.clone() } else { d })));
    let e = FmuComponent::new("x", &fmu, &ImportOptions::default()).map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("nosym.fmu") && e.contains("binaries/linux64/RollSdof.so") && e.contains("fmi2GetTypesPlatform"), "{e}");
    assert!(!e.contains("slosh-fmu-"), "the message names the temporary copy: {e}");
    let case = write_case(&dir, "c.json", json!({
        "name": "nosym", "end_time": 0.5, "coupling": { "dt": 0.01 },
        "structure": { "model": "fmu", "file": fmu }
    }));
    let o = check(&case);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("nosym.fmu") && e.contains("binaries/linux64/RollSdof.so"), "{e}");
}

/// An FMI 2.0 `fmi2Discard` of a stopping FMU says why (it said only "fmi2DoStep
/// returned fmi2Discard"): tests/python/StopPy.py refuses its steps from t = 0.5 s, and
/// PythonFMU answers `fmi2GetBooleanStatus(fmi2Terminated)` with true.
#[test]
fn a_discarded_step_says_why() {
    let dir = scratch("discard");
    let out = std::process::Command::new(python())
        .args(["-m", "pythonfmu", "build", "-f"])
        .arg(root().join("tests/python/StopPy.py"))
        .arg("-d")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "pythonfmu build failed: {}", stderr(&out));
    let case = write_case(&dir, "c.json", json!({
        "name": "stop", "end_time": 1.0, "coupling": { "dt": 0.1 },
        "structure": { "model": "fmu", "file": dir.join("StopPy.fmu") }
    }));
    let o = slosh().arg("run").arg(&case).arg("--out").arg(dir.join("out")).arg("--quiet").output().unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("fmi2DoStep returned fmi2Discard at t = 0.5 s"), "{e}");
    assert!(e.contains("asks to end the simulation") && e.contains("fmi2Terminated") && e.contains("last successful time is t = 0.5 s"), "{e}");
}
