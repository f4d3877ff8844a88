//! Bad input gives a clear error naming the field, file or line, a non-zero exit and
//! no panic.

use crate::common::*;

/// Writes a case file into `dir` and returns its path.
fn case_file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn empty_case(structure: &str) -> String {
    format!(
        r#"{{ "name": "t", "end_time": 1.0, "coupling": {{ "dt": 0.01 }},
             "structure": {structure} }}"#
    )
}

const GOOD_STRUCTURE: &str = r#"{ "model": "spheric_roll", "mass_motion": { "law": "still" } }"#;

#[test]
fn a_good_case_checks() {
    let out = slosh(&["check", "cases/spheric9_empty.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = slosh(&["check", "cases/sinusoid_mass.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn unknown_field_is_named_with_its_line() {
    let d = tempfile::tempdir().unwrap();
    let text = "{ \"name\": \"t\", \"end_time\": 1.0,\n \"coupling\": { \"dt\": 0.01, \"sheme\": 1 },\n \"structure\": { \"model\": \"spheric_roll\", \"mass_motion\": { \"law\": \"still\" } } }";
    let p = case_file(d.path(), "c.json", text);
    for cmd in ["check", "run"] {
        assert_fails_with(&slosh(&[cmd, &p]), &["unknown field `sheme`", "line 2", "c.json"]);
    }
}

#[test]
fn wrong_type_is_named() {
    let d = tempfile::tempdir().unwrap();
    let p = case_file(d.path(), "c.json", &empty_case(GOOD_STRUCTURE).replace("1.0", "\"long\""));
    assert_fails_with(&slosh(&["check", &p]), &["`end_time` = \"long\" must be a number", "line 1 column 28", "c.json"]);
}

/// A shallow-water case whose liquid and cell count are `liquid` and `cells`, each on a line of its own.
fn sw_case(liquid: &str, cells: &str) -> String {
    format!(
        "{{ \"name\": \"t\", \"end_time\": 0.1, \"coupling\": {{ \"dt\": 0.01 }},\n  \"structure\": {GOOD_STRUCTURE},\n  \"fluid\": {{ \"model\": \"shallow_water\",\n    \"liquid\": {liquid},\n    \"cells\": {cells} }}\n}}"
    )
}

#[test]
fn a_custom_liquid_refuses_unknown_fields() {
    let d = tempfile::tempdir().unwrap();
    // A misspelt field beside the right ones is named, not ignored.
    let p = case_file(d.path(), "c.json", &sw_case(r#"{"density": 998, "dynamic_viscosity": 0.001, "dynamic_viscosty": 0.5}"#, "50"));
    for cmd in ["check", "run"] {
        assert_fails_with(&slosh(&[cmd, &p]), &["`fluid.liquid.dynamic_viscosty`: unknown field `dynamic_viscosty`", "line 4 column 60", "c.json"]);
    }
    // With only the misspelt field: named too, not "did not match any variant".
    let p = case_file(d.path(), "c.json", &sw_case(r#"{"density": 998, "viscosity": 0.001}"#, "50"));
    let out = slosh(&["check", &p]);
    assert_fails_with(&out, &["`fluid.liquid.viscosity`: unknown field", "`dynamic_viscosity`", "line 4"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("did not match"));
    let p = case_file(d.path(), "c.json", &sw_case(r#"{"density": 998}"#, "50"));
    assert_fails_with(&slosh(&["check", &p]), &["`fluid.liquid`: the field `dynamic_viscosity` is missing", "line 4 column 15"]);
}

#[test]
fn type_errors_name_the_field_in_words_at_its_line() {
    let d = tempfile::tempdir().unwrap();
    // In the file: at the value's own line and column, not at the closing brace.
    let p = case_file(d.path(), "c.json", &sw_case("\"water\"", "-5"));
    assert_fails_with(&slosh(&["check", &p]), &["line 5 column 14", "`fluid.cells` = -5 must be a whole number from 4 to 100000"]);
    let p = case_file(d.path(), "c.json", &sw_case("\"water\"", "50"));
    let water = "cases/spheric9_water.json";
    for (set, words) in [
        ("fluid.cells=1e9", "`fluid.cells` = 1e9 must be a whole number from 4 to 100000 (from `--set fluid.cells=1e9`)"),
        ("fluid.cells=true", "`fluid.cells` = true must be a whole number from 4 to 100000"),
        ("fluid.friction=3", "`fluid.friction` = 3"),
    ] {
        let out = slosh(&["check", &p, "--set", set]);
        assert_fails_with(&out, &[words]);
        assert!(!String::from_utf8_lossy(&out.stderr).contains("usize"));
    }
    assert_fails_with(&slosh(&["check", water, "--set", "fluid.dimension=2.5"]), &["`fluid.dimension` = 2.5 must be 2 or 3"]);
    assert_fails_with(&slosh(&["check", water, "--set", "fluid.depth_friction.enabled=1"]), &["`fluid.depth_friction.enabled` = 1 must be true or false"]);
    assert_fails_with(&slosh(&["check", water, "--set", "fluid.model=sphx"]), &["`fluid.model`", "unknown variant `sphx`", "shallow_water"]);
    // Inside a choice (the structure's mass motion): the whole path, at its line.
    let text = sw_case("\"water\"", "50").replace("\"still\"", "\"still\", \"xi\": \"left\"");
    let p2 = case_file(d.path(), "c2.json", &text);
    assert_fails_with(&slosh(&["check", &p2]), &["line 2", "`structure.mass_motion.xi` = \"left\" must be a number"]);
}

#[test]
fn an_override_that_is_neither_json_nor_a_bare_word_is_refused() {
    let water = "cases/spheric9_water.json";
    for set in ["fluid.liquid={density:1}", "fluid={", "name=two words"] {
        let key = set.split('=').next().unwrap();
        assert_fails_with(&slosh(&["check", water, "--set", set]), &[&format!("--set {key}="), "is not valid JSON"]);
    }
    // A bare word is a string, JSON is JSON.
    let out = slosh(&["check", water, "--set", "fluid.liquid=oil", "--set", "end_time=1", "--set", r#"fluid.tank={"fill": 0.093}"#]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn physically_absurd_properties_are_refused_at_check() {
    let water = "cases/spheric9_water_sw.json";
    for (set, words) in [
        (r#"fluid.liquid={"density": 1e300, "dynamic_viscosity": 0.001}"#, "`fluid.liquid.density` = 1e300: must be from 100 to 25000 kg/m3"),
        (r#"fluid.liquid={"density": 998, "dynamic_viscosity": 1e300}"#, "`fluid.liquid.dynamic_viscosity` = 1e300: must be from 0 to 1000 Pa s"),
        ("fluid.tank.fill=0.6", "`fluid.tank.fill` = 0.6: must be positive and at most `fluid.tank.height`"),
        ("fluid.tank.length=1e6", "`fluid.tank.length` = 1e6: must be from 0.001 to 1000 m"),
        ("fluid.gravity=1e9", "`fluid.gravity` = 1e9"),
    ] {
        assert_fails_with(&slosh(&["check", water, "--set", set]), &[words]);
    }
    assert_fails_with(
        &slosh(&["check", "cases/spheric9_water.json", "--set", r#"fluid.liquid={"density": 998, "dynamic_viscosity": 1e300}"#]),
        &["`fluid.liquid.dynamic_viscosity` = 1e300"],
    );
}

#[test]
fn missing_files_are_named() {
    let d = tempfile::tempdir().unwrap();
    assert_fails_with(&slosh(&["check", "no/such/case.json"]), &["no/such/case.json"]);
    let s = r#"{ "model": "spheric_roll", "mass_motion": { "law": "table", "file": "missing.csv" } }"#;
    let p = case_file(d.path(), "c.json", &empty_case(s));
    assert_fails_with(&slosh(&["check", &p]), &["structure.mass_motion.file", "missing.csv", "does not exist"]);
}

#[test]
fn non_physical_values_are_named() {
    let d = tempfile::tempdir().unwrap();
    let s = r#"{ "model": "spheric_roll", "params": { "I0": -26.9, "m": 4.978, "S_G": -29.2, "K_df": 0.54, "B_phi": 0.326, "g": 9.81 },
                 "mass_motion": { "law": "still" } }"#;
    let p = case_file(d.path(), "c.json", &empty_case(s));
    assert_fails_with(&slosh(&["check", &p]), &["structure.params", "`I0` = -26.9", "moment of inertia must be positive"]);
    let s = r#"{ "model": "linear_roll", "params": { "inertia": 1.0, "damping": -0.1, "stiffness": 1.0 } }"#;
    let p = case_file(d.path(), "c.json", &empty_case(s));
    assert_fails_with(&slosh(&["check", &p]), &["`damping` = -0.1"]);
    let text = empty_case(GOOD_STRUCTURE).replace("\"dt\": 0.01", "\"dt\": -0.01");
    let p = case_file(d.path(), "c.json", &text);
    assert_fails_with(&slosh(&["check", &p]), &["coupling.dt", "must be positive"]);
    let s = r#"{ "model": "spheric_roll", "mass_motion": { "law": "sinusoid", "amplitude": 0.1, "period": 0 } }"#;
    let p = case_file(d.path(), "c.json", &empty_case(s));
    assert_fails_with(&slosh(&["check", &p]), &["structure.mass_motion.period"]);
    // The linear-sloshing liquid: its mode count, damping ratio and fill are checked.
    for (fluid, words) in [
        (r#"{ "model": "linear_sloshing", "liquid": "water", "modes": 0 }"#, &["fluid", "modes = 0"][..]),
        (r#"{ "model": "linear_sloshing", "liquid": "water", "damping": { "model": "ratio", "zeta": 1.5 } }"#, &["fluid", "zeta = 1.5"][..]),
        (r#"{ "model": "linear_sloshing", "liquid": "water", "tank": { "fill": -0.01 } }"#, &["fluid", "fill = -0.01"][..]),
        (r#"{ "model": "linear_sloshing", "liquid": "water", "damping": { "model": "laminar" } }"#, &["unknown variant `laminar`"][..]),
    ] {
        let text = empty_case(GOOD_STRUCTURE).replace("\"structure\"", &format!("\"fluid\": {fluid}, \"structure\""));
        let p = case_file(d.path(), "c.json", &text);
        assert_fails_with(&slosh(&["check", &p]), words);
    }
}

#[test]
fn a_table_whose_time_does_not_increase_is_named_with_file_and_line() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(
        d.path().join("motion.csv"),
        "t_s,xi_m,dxi_dt_m_s,d2xi_dt2_m_s2\n0.0,0,0,0\n0.1,0,0,0\n0.2,0,0,0\n0.15,0,0,0\n",
    )
    .unwrap();
    let s = r#"{ "model": "spheric_roll", "mass_motion": { "law": "table", "file": "motion.csv" } }"#;
    let p = case_file(d.path(), "c.json", &empty_case(s));
    assert_fails_with(&slosh(&["check", &p]), &["motion.csv", "line 5", "does not increase"]);
    assert_fails_with(&slosh(&["run", &p, "--quiet"]), &["motion.csv", "line 5"]);
}

#[test]
fn a_bad_connection_is_named() {
    let d = tempfile::tempdir().unwrap();
    let text = empty_case(GOOD_STRUCTURE).replace(
        "\"structure\"",
        "\"connections\": [[\"structure.phi\", \"fluid.phi\"]], \"structure\"",
    );
    let p = case_file(d.path(), "c.json", &text);
    assert_fails_with(&slosh(&["check", &p]), &["connections[0]", "no component `fluid`"]);
}

#[test]
fn presets_are_priced_and_run_by_name() {
    // Every shipped preset checks with a liquid case, by name; the 3D ones are priced as 3D.
    let names: Vec<String> = std::fs::read_dir(root().join("cases/presets"))
        .unwrap()
        .map(|e| e.unwrap().path().file_stem().unwrap().to_str().unwrap().to_string())
        .collect();
    assert!(names.len() >= 4, "{names:?}");
    for name in &names {
        let out = slosh(&["check", "cases/spheric9_water.json", "--preset", name]);
        assert!(out.status.success(), "--preset {name}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let out = slosh(&["check", "cases/spheric9_water.json", "--preset", "3d"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("3120 fluid + 40976 wall"), "{}", String::from_utf8_lossy(&out.stdout));
    // A fluid preset gives the empty tank no fluid; --set comes after the preset.
    let out = slosh(&["check", "cases/spheric9_empty.json", "--preset", "3d"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = slosh(&["check", "cases/spheric9_water.json", "--preset", "3d", "--set", "fluid.dimension=2"]);
    assert!(!String::from_utf8_lossy(&out.stdout).contains("40976"), "{}", String::from_utf8_lossy(&out.stdout));
    // A preset given as a case is explained; an unknown one lists the known.
    assert_fails_with(&slosh(&["check", "cases/presets/3d.json"]), &["is a preset", "--preset 3d"]);
    assert_fails_with(&slosh(&["check", "cases/spheric9_water.json", "--preset", "nosuch"]), &["`nosuch`", "3d-fine", "default"]);
    // `run --preset`: the preset's overrides are the run's (a few steps only).
    let d = tempfile::tempdir().unwrap();
    let out_dir = d.path().join("r");
    let out = slosh(&[
        "run", "cases/spheric9_water.json", "--preset", "default", "--quiet", "--set", "end_time=0.01", "--set", "fluid.settling_time=0",
        "--set", "output.plot=false", "--out", out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = json(&out_dir.join("summary.json"));
    assert_eq!(s["fluid"]["particles"], 1404, "{s}");
}

/// The 2D depth friction left on in a 3D tank was reported as `depth_friction.enabled = 1`.
#[test]
fn a_switch_is_named_as_the_case_writes_it() {
    let out = slosh(&["check", "cases/spheric9_water.json", "--set", "fluid.dimension=3"]);
    assert_fails_with(&out, &["`depth_friction.enabled` = true", "in 3D the walls are real"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("= 1"));
}

/// Every object of every shipped case, the custom liquid's included, refuses a field it
/// does not know, naming it by its path at its line (read through the library: one
/// mutation per object of each case).
#[test]
fn every_object_of_every_case_refuses_an_unknown_field() {
    fn objects(v: &serde_json::Value, here: &str, out: &mut Vec<String>) {
        if let serde_json::Value::Object(m) = v {
            // Maps whose keys are names of the case's own (FMU variables, components).
            if !(here.ends_with("parameters") || here.ends_with("substeps")) {
                out.push(here.to_string());
            }
            for (k, x) in m {
                objects(x, &if here.is_empty() { k.clone() } else { format!("{here}.{k}") }, out);
            }
        }
    }
    let d = tempfile::tempdir().unwrap();
    let mut files: Vec<std::path::PathBuf> = ["cases", "cases/verify"]
        .iter()
        .flat_map(|dir| std::fs::read_dir(root().join(dir)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    // A case with a custom liquid.
    let custom = d.path().join("custom.json");
    std::fs::write(&custom, sw_case(r#"{"density": 998, "dynamic_viscosity": 0.001}"#, "50")).unwrap();
    files.push(custom);
    let mut tried = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut paths = Vec::new();
        objects(&doc, "", &mut paths);
        for p in paths {
            let mut v = doc.clone();
            let mut node = &mut v;
            for k in p.split('.').filter(|k| !k.is_empty()) {
                node = node.get_mut(k).unwrap();
            }
            node.as_object_mut().unwrap().insert("zz_typo".into(), serde_json::json!(1));
            // Written beside the original, so that its relative files resolve.
            let mutated = file.with_file_name(format!("zz_mutated_{}_{tried}.json", std::process::id()));
            std::fs::write(&mutated, serde_json::to_string_pretty(&v).unwrap()).unwrap();
            let r = slosh::case::Case::load_with(&mutated, &[]);
            std::fs::remove_file(&mutated).unwrap();
            let e = format!("{:#}", r.expect_err(&format!("{}: `{p}.zz_typo` was accepted", file.display())));
            let field = if p.is_empty() { "`zz_typo`".to_string() } else { format!("`{p}.zz_typo`") };
            assert!(e.contains(&field) && e.contains("unknown field") && e.contains("line "), "{}: {e}", file.display());
            tried += 1;
        }
    }
    assert!(tried > 100, "{tried}");
}
