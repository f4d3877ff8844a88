//! `slosh validate spheric9` end to end with the linear model (cheap): the figures
//! against the measured record read here, the V&V 20 combination against the samples'
//! own summaries, the job array written, run line by line and merged back against a
//! `--jobs` run, and bad options refused naming them.

use crate::common::{assert_fails_with, json, root, slosh};

/// Max |column| over t <= t_end in the measured record, read here.
fn record_max(column: &str, t_end: f64) -> f64 {
    let c = crate::common::columns(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &["t_s", column]);
    c[0].iter().zip(&c[1]).filter(|(t, _)| **t <= t_end + 1e-9).fold(0.0f64, |m, (_, p)| m.max(p.abs()))
}

fn row<'a>(v: &'a serde_json::Value, liquid: &str, model: &str, q: &str) -> &'a serde_json::Value {
    v["rows"].as_array().unwrap().iter().find(|r| r["liquid"] == liquid && r["model"] == model && r["quantity"] == q).unwrap_or_else(|| panic!("no row {liquid} {model} {q}"))
}

fn sample_max(dir: &std::path::Path, id: &str) -> f64 {
    json(&dir.join("samples").join(id).join("summary.json"))["max_abs_phi_deg"]["0-30"].as_f64().unwrap()
}

#[test]
fn linear_water_study_and_its_job_array_round_trip() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    let t0 = std::time::Instant::now();
    // The rig as `slosh validate` identified it (tests/data/validate_rig.json), so the
    // test does not repeat the fit (tests/integration/identify_cli.rs tests that).
    let out = slosh(&["validate", "spheric9", "--models", "linear", "--liquids", "water", "--jobs", "2", "--quiet", "--out", a.to_str().unwrap(), "--rig-from", "tests/data/validate_rig.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    eprintln!("--jobs 2 study: {:.1} s", t0.elapsed().as_secs_f64());
    for f in ["validation.json", "validation.md", "validation.png", "plan.json"] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
    let v = json(&a.join("validation.json"));

    // D from the record itself; S from the nominal sample's own summary.
    let r = row(&v, "water", "linear", "max_0_30");
    let c = &r["comparison"];
    let d = record_max("roll_water_deg", 30.0);
    assert!((c["d"].as_f64().unwrap() - d).abs() < 1e-9, "D {} vs record {d}", c["d"]);
    assert!((d - 9.25).abs() < 0.005, "the SPEC's 9.25 deg: {d}");
    let s = sample_max(&a, "water_linear_nominal");
    assert!((c["s"].as_f64().unwrap() - s).abs() < 1e-12);
    assert!((c["e"].as_f64().unwrap() - (s - d)).abs() < 1e-12);
    // The fill's effect is half the difference of the two fill samples' maxima.
    let fill = (sample_max(&a, "water_linear_fill+") - sample_max(&a, "water_linear_fill-")).abs() / 2.0;
    assert!(fill > 0.0);
    assert!((r["input_components"]["fill +-1 mm"].as_f64().unwrap() - fill).abs() < 1e-12);
    // V&V 20: u_val is the root sum of squares, u_input of its components.
    let comp = |m: &serde_json::Value| m.as_object().unwrap().values().map(|x| x.as_f64().unwrap().powi(2)).sum::<f64>().sqrt();
    let (un, ui, ud) = (c["u_num"].as_f64().unwrap(), c["u_input"].as_f64().unwrap(), c["u_d"].as_f64().unwrap());
    assert!((ui - comp(&r["input_components"])).abs() < 1e-12);
    assert!((ud - comp(&r["experimental_components"])).abs() < 1e-12);
    assert!((c["u_val"].as_f64().unwrap() - (un * un + ui * ui + ud * ud).sqrt()).abs() < 1e-12);
    // The linear model beats down to a few degrees: far outside its uncertainty.
    assert_eq!(c["within"], false);
    assert!((c["model_error_at_least"].as_f64().unwrap() - ((s - d).abs() - c["u_val"].as_f64().unwrap())).abs() < 1e-12);
    // The measured indicator from the two measured maxima.
    let ind = row(&v, "water", "linear", "indicator_0_30");
    let d_ind = 100.0 * (1.0 - d / record_max("roll_empty_deg", 30.0));
    assert!((ind["comparison"]["d"].as_f64().unwrap() - d_ind).abs() < 1e-9);
    assert!((d_ind - 74.2).abs() < 0.05);
    // Three coupling steps for the numerical uncertainty.
    assert_eq!(r["numerical"]["levels"].as_array().unwrap().len(), 3);

    // The same study as a job array, its rig taken from the first plan, run line by
    // line (as a scheduler would), merged back: the same verdict to the bit.
    let b = tmp.path().join("b");
    let jobs = tmp.path().join("jobs.txt");
    let out = slosh(&[
        "validate", "spheric9", "--models", "linear", "--liquids", "water", "--quiet", "--out", b.to_str().unwrap(), "--write-jobs", jobs.to_str().unwrap(),
        "--rig-from", a.join("plan.json").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<String> = std::fs::read_to_string(&jobs).unwrap().lines().map(str::to_string).collect();
    let n_run = json(&a.join("plan.json"))["samples"].as_array().unwrap().iter().filter(|s| s["run"] == true).count();
    assert_eq!(lines.len(), n_run);
    let sbatch = std::fs::read_to_string(format!("{}.sbatch", jobs.display())).unwrap();
    assert!(sbatch.contains(&format!("--array=1-{n_run}")), "{sbatch}");
    // Before the jobs ran, nothing is merged: no verdict, no plot.
    for f in ["validation.json", "validation.md", "validation.png"] {
        assert!(!b.join(f).exists(), "{f} written before --merge");
    }
    // Each line is a plain command: no JSON, quotes or shell syntax, so a shell, `xargs -d
    // '\n'`, GNU parallel and Slurm run it unchanged. Half run through a shell, half
    // split on blanks and run with no shell at all.
    for (k, line) in lines.iter().enumerate() {
        assert!(!line.contains(['{', '"', '\'', '$', ';', '|', '&']), "{line}");
        assert!(line.contains(" validate spheric9 --run-sample "), "{line}");
        let st = if k % 2 == 0 {
            std::process::Command::new("sh").arg("-c").arg(line).output().unwrap()
        } else {
            let w: Vec<&str> = line.split_whitespace().collect();
            std::process::Command::new(w[0]).args(&w[1..]).output().unwrap()
        };
        assert!(st.status.success(), "{line}: {}", String::from_utf8_lossy(&st.stderr));
    }
    // A task run again (a requeued job) keeps its completed run.
    let first = b.join("samples/empty_nominal/summary.json");
    let stamp = std::fs::metadata(&first).unwrap().modified().unwrap();
    let again = std::process::Command::new("sh").arg("-c").arg(&lines[0]).output().unwrap();
    assert!(again.status.success());
    assert_eq!(std::fs::metadata(&first).unwrap().modified().unwrap(), stamp, "a completed sample was run again");
    let out = slosh(&["validate", "spheric9", "--quiet", "--merge", b.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let vb = json(&b.join("validation.json"));
    assert_eq!(v["rows"], vb["rows"], "the merged job array differs from the --jobs run");
    assert_eq!(v["energy"], vb["energy"]);
}

#[test]
fn bad_options_are_refused_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("o");
    let o = o.to_str().unwrap();
    assert_fails_with(&slosh(&["validate", "spheric9", "--models", "linear,foo", "--out", o]), &["--models", "`foo`", "sw"]);
    assert_fails_with(&slosh(&["validate", "spheric9", "--liquids", "mud", "--out", o]), &["--liquids", "`mud`"]);
    assert_fails_with(&slosh(&["validate", "spheric9", "--jobs", "0", "--out", o]), &["--jobs 0"]);
    assert_fails_with(&slosh(&["validate", "spheric9", "--sph", "maybe", "--out", o]), &["--sph", "maybe"]);
    assert_fails_with(&slosh(&["validate", "spheric9", "--drive", "sometimes", "--out", o, "--rig-from", "tests/data/validate_rig.json"]), &["--drive", "sometimes", "estimated"]);
    assert_fails_with(&slosh(&["validate", "spheric10", "--out", o]), &["spheric10"]);
    let missing = tmp.path().join("nothing");
    assert_fails_with(&slosh(&["validate", "spheric9", "--merge", missing.to_str().unwrap()]), &["--merge", "plan.json"]);
    let bad = tmp.path().join("bad.json");
    std::fs::write(&bad, "{\"rig\": 1}").unwrap();
    assert_fails_with(&slosh(&["validate", "spheric9", "--rig-from", bad.to_str().unwrap(), "--out", o]), &["--rig-from", "bad.json", "field `rig`"]);
}

/// A cell of the first Markdown table row of `file` (under docs/results) that starts with
/// `| first |`, as a number (the part before " / " when `slash` is 0, after it when 1).
fn doc_figure(file: &str, first: &str, column: usize, slash: usize) -> f64 {
    let text = std::fs::read_to_string(root().join("docs/results").join(file)).unwrap();
    let line = text.lines().find(|l| l.starts_with(&format!("| {first} |"))).unwrap_or_else(|| panic!("{file}: no row `{first}`"));
    let cell = line.split('|').map(str::trim).nth(column + 1).unwrap();
    cell.split(" / ").nth(slash).unwrap().trim().parse().unwrap_or_else(|e| panic!("{file} `{first}` column {column}: `{cell}`: {e}"))
}

#[test]
fn sph_rows_take_an_input_from_their_own_spot_check_where_one_is_stored() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a");
    // Only the empty tanks run: the SPH figures are the stored ones.
    // The recorded drive: the figures of docs/results made before the drive was an input.
    let out = slosh(&["validate", "spheric9", "--drive", "recorded", "--models", "sph,sph_nofriction,sph3d", "--liquids", "water,oil,glycerin", "--jobs", "2", "--quiet", "--out", a.to_str().unwrap(), "--rig-from", "tests/data/validate_rig.json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v = json(&a.join("validation.json"));
    // A stored SPH run's max |phi| over 0-30 s as validation.md's tables record it, a
    // spot-check's + and - pair, and the root sum of squares of input components.
    let spot = |id: &str| doc_figure("validation.md", &format!("`{id}`"), 3, 0);
    let spot_pair = |id: &str| (spot(&format!("{id}+")), spot(&format!("{id}-")));
    let rss = |c: &[f64]| c.iter().map(|x| x * x).sum::<f64>().sqrt();
    // The stored figures as the documents record them: the benchmark's water at 12
    // across, and the same case with the rig fitted to the empty record (identify.md).
    let nominal = doc_figure("benchmark.md", "water", 2, 0);
    let fitted = doc_figure("identify.md", "fitted `K_df`, `B_phi`, `I0+S_G`", 1, 1);
    let r = row(&v, "water", "sph", "max_0_30");
    assert!((r["s"].as_f64().unwrap() - nominal).abs() < 1e-12, "{} vs benchmark.md {nominal}", r["s"]);
    let c = &r["input_components"];
    let rig = c["rig: document vs fitted (|d|/sqrt 3)"].as_f64().unwrap();
    assert!((rig - (fitted - nominal).abs() / 3f64.sqrt()).abs() < 1e-12, "{rig} from {fitted} and {nominal}");
    // The fill +-1 mm, as docs/results/validation.md records the two runs: both raise
    // the roll, so the component is the larger change, and the row says why.
    let (fp, fm) = spot_pair("water_sph_fill");
    assert!((fp - nominal) * (fm - nominal) > 0.0, "the stored fill pair is monotone now: {fp} {fm} around {nominal}");
    let fill = c["fill +-1 mm"].as_f64().unwrap();
    assert!((fill - (fp - nominal).abs().max((fm - nominal).abs())).abs() < 1e-12, "{fill} from {fp}, {fm}");
    assert!(r["note"].as_str().unwrap().contains("fill: not monotone"), "{}", r["note"]);
    let src = r["input_source"].as_str().unwrap();
    // Water's viscosity +-16 %, as validation.md records the pair: a central difference
    // (the pair brackets the nominal).
    let (vp, vm) = spot_pair("water_sph_visc");
    assert!((vp - nominal) * (vm - nominal) < 0.0, "the stored viscosity pair brackets the nominal: {vp} {vm} around {nominal}");
    let visc = c["viscosity"].as_f64().unwrap();
    assert!((visc - (vp - vm).abs() / 2.0).abs() < 1e-12, "{visc} from {vp}, {vm}");
    assert!(src.starts_with("own spot-checks: fill, viscosity, rig, rig fitted; sw samples: -"), "{src}");
    // The rig's three groups, each moved by its standard uncertainty, as validation.md
    // records the six runs: half the difference of each pair, combined with the
    // correlations `slosh identify` fitted (tests/data/validate_rig.json).
    let corr: Vec<Vec<f64>> = serde_json::from_value(json(&root().join("tests/data/validate_rig.json"))["rig"]["correlation"].clone()).unwrap();
    let rig_from_doc = |liquid: &str| {
        let e: Vec<f64> = (0..3).map(|k| spot_pair(&format!("{liquid}_sph_rig{k}"))).map(|(p, m)| (p - m) / 2.0).collect();
        assert!(e[0] < 0.0 && e[1] < 0.0, "{liquid}: more rig friction, less roll: {e:?}");
        let mut var = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                var += e[i] * e[j] * if i == j { 1.0 } else { corr[i][j] };
            }
        }
        var.sqrt()
    };
    let rig_corr = c["rig (K_df, B_phi, I0+S_G, correlated)"].as_f64().unwrap();
    assert!((rig_corr - rig_from_doc("water")).abs() < 1e-12, "{rig_corr} vs validation.md's water rig runs");
    // Every input of the water's 2D SPH row is its own: u_input is the spot-checks' alone.
    assert!((r["comparison"]["u_input"].as_f64().unwrap() - rss(&[rig, fill, visc, rig_corr])).abs() < 1e-12);
    // Oil's own spot-checks, as validation.md records them: the fill pair lowers the
    // roll both ways (the larger one-sided change), the fitted rig by |d| / sqrt 3.
    let ro = row(&v, "oil", "sph", "max_0_30");
    let oil_nominal = spot("oil_sph_nominal");
    assert!((ro["s"].as_f64().unwrap() - oil_nominal).abs() < 1e-12, "{} vs validation.md {oil_nominal}", ro["s"]);
    assert!((oil_nominal - doc_figure("benchmark.md", "oil", 2, 0)).abs() < 1e-12, "validation.md's oil nominal is benchmark.md's");
    let (op, om) = spot_pair("oil_sph_fill");
    assert!(op < oil_nominal && om < oil_nominal, "oil's stored fill pair both lower the roll: {op} {om} around {oil_nominal}");
    let oc = &ro["input_components"];
    assert!((oc["fill +-1 mm"].as_f64().unwrap() - (oil_nominal - op.min(om))).abs() < 1e-12, "{oc}");
    let of = spot("oil_sph_rig_fitted");
    assert!((oc["rig: document vs fitted (|d|/sqrt 3)"].as_f64().unwrap() - (of - oil_nominal).abs() / 3f64.sqrt()).abs() < 1e-12, "{oc}");
    // Oil's viscosity +-20 %: both lower the 0-30 s maximum too, the larger change taken.
    let (ovp, ovm) = spot_pair("oil_sph_visc");
    assert!(ovp < oil_nominal && ovm < oil_nominal, "{ovp} {ovm} around {oil_nominal}");
    assert!((oc["viscosity"].as_f64().unwrap() - (oil_nominal - ovp.min(ovm))).abs() < 1e-12, "{oc}");
    assert!(ro["note"].as_str().unwrap().contains("viscosity: not monotone"), "{}", ro["note"]);
    let oil_rig = oc["rig (K_df, B_phi, I0+S_G, correlated)"].as_f64().unwrap();
    assert!((oil_rig - rig_from_doc("oil")).abs() < 1e-12, "{oil_rig} vs validation.md's oil rig runs");
    assert_eq!(ro["input_source"], "own spot-checks: fill, viscosity, rig, rig fitted; sw samples: -");
    // Glycerin's own spot-checks: its fill is a smooth input (the pair brackets the
    // nominal: a central difference), the fitted rig |d| / sqrt 3, the rig's groups
    // recombined with the correlations, the viscosity +-35 % a central difference.
    let rg = row(&v, "glycerin", "sph", "max_0_30");
    let gly_nominal = spot("glycerin_sph_nominal");
    assert!((rg["s"].as_f64().unwrap() - gly_nominal).abs() < 1e-12, "{} vs validation.md {gly_nominal}", rg["s"]);
    let gc = &rg["input_components"];
    let (gp, gm) = spot_pair("glycerin_sph_fill");
    assert!(gp < gly_nominal && gly_nominal < gm, "more glycerin, less roll: {gp} {gly_nominal} {gm}");
    let gfill = gc["fill +-1 mm"].as_f64().unwrap();
    assert!((gfill - (gm - gp) / 2.0).abs() < 1e-12, "{gc}");
    let gf = spot("glycerin_sph_rig_fitted");
    let grig = gc["rig: document vs fitted (|d|/sqrt 3)"].as_f64().unwrap();
    assert!((grig - (gf - gly_nominal).abs() / 3f64.sqrt()).abs() < 1e-12, "{gc}");
    let (gvp, gvm) = spot_pair("glycerin_sph_visc");
    let gvisc = gc["viscosity"].as_f64().unwrap();
    assert!((gvisc - (gvp - gvm) / 2.0).abs() < 1e-12, "{gc}");
    let grig_corr = gc["rig (K_df, B_phi, I0+S_G, correlated)"].as_f64().unwrap();
    assert!((grig_corr - rig_from_doc("glycerin")).abs() < 1e-12, "{grig_corr} vs validation.md's glycerin rig runs");
    assert_eq!(rg["input_source"], "own spot-checks: fill, viscosity, rig, rig fitted; sw samples: -");
    assert!((rg["comparison"]["u_input"].as_f64().unwrap() - rss(&[grig, gfill, gvisc, grig_corr])).abs() < 1e-12);
    // The spot-checks are listed with the cheap models' overrides and taken from their
    // stored runs (48 across for water with the friction by its 0-20 s only); a level
    // without one (48 across without the friction) is a job, not run.
    let plan = json(&a.join("plan.json"));
    let smp = |id: &str| plan["samples"].as_array().unwrap().iter().find(|s| s["id"] == id).unwrap_or_else(|| panic!("no sample {id}")).clone();
    let fitted_smp = smp("water_sph_rig_fitted");
    assert!(fitted_smp["stored"]["source"].as_str().unwrap().contains("identify.md"));
    for (id, set, stored) in [("water_sph_fill+", "fluid.tank.fill=0.093", true), ("water_sph_visc-", "\"dynamic_viscosity\":0.00075", true), ("glycerin_sph_fill-", "fluid.tank.fill=0.091", true), ("water_sph_res48", "\"particles_across_depth\":48", true), ("water_sph_nofriction_res48", "\"particles_across_depth\":48", false)] {
        let s = smp(id);
        assert!(s["overrides"].as_array().unwrap().iter().any(|o| o.as_str().unwrap().contains(set)), "{id}: {}", s["overrides"]);
        assert_eq!(s["run"], false, "{id}");
        assert_eq!(s["stored"].is_object(), stored, "{id}: {}", s["stored"]);
    }
    // The 3D row: the coupled 3D water run as docs/results/sph_3d.md records it, one
    // resolution, so no u_num, and the row says why.
    for (q, col) in [("max_0_20", 4), ("max_0_30", 4), ("rms_0_30", 6)] {
        let window = if q == "max_0_20" { "0-20 s" } else { "0-30 s" };
        let want = doc_figure("sph_3d.md", window, col, 0);
        let r3 = row(&v, "water", "sph3d", q);
        assert!((r3["s"].as_f64().unwrap() - want).abs() < 1e-12, "sph3d {q}: {} vs sph_3d.md {want}", r3["s"]);
        assert!(r3["note"].as_str().unwrap().contains("not converged"), "{}", r3["note"]);
    }
    // The 3D glycerin run, from the table of the `3d` preset's conditions (max 0-20 /
    // 0-30 / 0-31.5), and the 2D glycerin without the friction run beside it; the 3D oil
    // run from the same table.
    for (q, slash) in [("max_0_20", 0), ("max_0_30", 1)] {
        let want = doc_figure("sph_3d.md", "oil", 3, slash);
        let r3 = row(&v, "oil", "sph3d", q);
        assert!((r3["s"].as_f64().unwrap() - want).abs() < 1e-12, "oil sph3d {q}: {} vs sph_3d.md {want}", r3["s"]);
        let want = doc_figure("sph_3d.md", "glycerin", 3, slash);
        let r3 = row(&v, "glycerin", "sph3d", q);
        assert!((r3["s"].as_f64().unwrap() - want).abs() < 1e-12, "glycerin sph3d {q}: {} vs sph_3d.md {want}", r3["s"]);
        let nf = doc_figure("sph_3d.md", "2D SPH, no friction", 1, slash);
        let r2 = row(&v, "glycerin", "sph_nofriction", q);
        assert!((r2["s"].as_f64().unwrap() - nf).abs() < 1e-12, "glycerin sph_nofriction {q}: {} vs sph_3d.md {nf}", r2["s"]);
    }
    // The 2D water without the friction at 16 across, as docs/results/validation.md
    // records the run: the second level of that model's series.
    let o16 = v["outcomes"].as_array().unwrap().iter().find(|x| x["id"] == "water_sph_nofriction_res16").unwrap();
    assert_eq!(o16["status"], "stored");
    for (k, col) in [(0, 2), (1, 3)] {
        let want = doc_figure("validation.md", "`water_sph_nofriction_res16`", col, 0);
        assert!((o16["max_deg"][k].as_f64().unwrap() - want).abs() < 1e-12, "res16 max {k}: {} vs validation.md {want}", o16["max_deg"][k]);
    }
    // With the 24-across level (validation.md) the series has three levels, finest first,
    // and its differences grow (12.88, 12.75, 11.77): no GCI, the bound of 3 x the
    // largest difference from the finest.
    let nf = &row(&v, "water", "sph_nofriction", "max_0_30")["numerical"];
    assert_eq!(nf["convergence"], "divergent", "{nf}");
    let (n24, n16) = (spot("water_sph_nofriction_res24"), spot("water_sph_nofriction_res16"));
    assert!((nf["levels"][0]["value"].as_f64().unwrap() - n24).abs() < 1e-12 && (nf["levels"][1]["value"].as_f64().unwrap() - n16).abs() < 1e-12, "{nf}");
    let coarsest = nf["levels"][2]["value"].as_f64().unwrap();
    assert!((nf["expanded"].as_f64().unwrap() - 3.0 * (coarsest - n24).abs().max((n16 - n24).abs())).abs() < 1e-9, "{nf}");
    // Oil and glycerin without the friction at 24 across (validation.md): three levels at
    // the spacing ratios 1.5 and 4/3. The observed order by the fixed-point iteration for
    // unequal ratios (Celik et al. 2008, written out here), the order used clamped to
    // [0.5, 1] when it is not within 10 % of the formal 1 (then Fs = 3), and the GCI of
    // the 12-across nominal, 3 |phi_12 - phi_extrapolated|.
    for (liquid, p_lo, p_hi) in [("glycerin", 1.5, 3.0), ("oil", 0.2, 0.6)] {
        let f: Vec<f64> = ["res24", "res16", "nominal"].iter().map(|l| spot(&format!("{liquid}_sph_nofriction_{l}"))).collect();
        let nf = &row(&v, liquid, "sph_nofriction", "max_0_30")["numerical"];
        assert_eq!(nf["convergence"], "monotone", "{liquid}: {nf}");
        for k in 0..3 {
            assert!((nf["levels"][k]["value"].as_f64().unwrap() - f[k]).abs() < 1e-12, "{liquid} level {k}: {nf}");
        }
        let (r21, r32): (f64, f64) = (1.5, 16.0 / 12.0);
        let (e21, e32) = (f[1] - f[0], f[2] - f[1]);
        let sgn = (e32 / e21).signum();
        let mut p: f64 = 1.0;
        for _ in 0..200 {
            p = ((e32 / e21).abs().ln() + ((r21.powf(p) - sgn) / (r32.powf(p) - sgn)).ln()).abs() / r21.ln();
        }
        assert!(p > p_lo && p < p_hi, "{liquid}: order {p}");
        assert!((nf["observed_order"].as_f64().unwrap() - p).abs() < 1e-6, "{liquid}: {p} vs {nf}");
        let used = p.clamp(0.5, 1.0);
        let ext = f[0] + (f[0] - f[1]) / (r21.powf(used) - 1.0);
        assert!((nf["extrapolated"].as_f64().unwrap() - ext).abs() < 1e-9, "{liquid}: {ext} vs {nf}");
        assert!((nf["expanded"].as_f64().unwrap() - 3.0 * (f[2] - ext).abs()).abs() < 1e-9, "{liquid}: {nf}");
    }
    // Where the nominal is coarser than the three finest levels (the water with the
    // friction: 48, 36, 24 across over 0-20 s, the 48-across run's 0-20 s from its
    // checkpoint; 36, 24, 16 over 0-30 s), those three set the order, which must solve
    // e32/e21 = r21^p (r32^p - 1)/(r21^p - 1) (Celik et al. 2008 with s = 1), and the
    // extrapolation, and the 12-across nominal is measured against it:
    // Fs |f_12 - f_ext|, Fs = 1.25 with the observed order within 10 % of the formal 1,
    // else 3 with the order clamped to [0.5, 1]. Glycerin without the friction over
    // 0-20 s (24, 16, 12 across: equal differences at the ratios 1.5 and 4/3) has order 1.
    let max20 = |first: &str| doc_figure("validation.md", first, 2, 0);
    let nominal20 = max20("12 across (the nominal, benchmark.md)");
    let gly20: Vec<f64> = ["res24", "res16", "nominal"].iter().map(|l| doc_figure("validation.md", &format!("`glycerin_sph_nofriction_{l}`"), 2, 0)).collect();
    let cases = [
        ("water", "sph", "max_0_20", vec![max20("`water_sph_res48`"), max20("`water_sph_res36`"), max20("24 across (benchmark.md)")], [48.0, 36.0, 24.0], Some(nominal20)),
        ("water", "sph", "max_0_30", vec![spot("water_sph_res36"), doc_figure("validation.md", "24 across (benchmark.md)", 3, 0), doc_figure("validation.md", "16 across (benchmark.md)", 3, 0)], [36.0, 24.0, 16.0], Some(nominal)),
        ("glycerin", "sph_nofriction", "max_0_20", gly20, [24.0, 16.0, 12.0], None),
    ];
    for (liquid, model, q, f, across, coarser) in cases {
        let nu = &row(&v, liquid, model, q)["numerical"];
        assert_eq!(nu["convergence"], "monotone", "{liquid} {model} {q}: {nu}");
        for k in 0..3 {
            assert!((nu["levels"][k]["value"].as_f64().unwrap() - f[k]).abs() < 1e-12, "{liquid} {model} {q} level {k}: {nu}");
        }
        let (r21, r32): (f64, f64) = (across[0] / across[1], across[1] / across[2]);
        let p = nu["observed_order"].as_f64().unwrap();
        let rhs = r21.powf(p) * (r32.powf(p) - 1.0) / (r21.powf(p) - 1.0);
        assert!((rhs - (f[2] - f[1]) / (f[1] - f[0])).abs() < 1e-9, "{liquid} {model} {q}: order {p} does not solve the order equation");
        let (used, fs) = if (p - 1.0).abs() <= 0.1 { (p, 1.25) } else { (p.clamp(0.5, 1.0), 3.0) };
        let ext = f[0] + (f[0] - f[1]) / (r21.powf(used) - 1.0);
        assert!((nu["extrapolated"].as_f64().unwrap() - ext).abs() < 1e-9, "{liquid} {model} {q}: {ext} vs {nu}");
        let nominal_value = coarser.unwrap_or(f[2]);
        assert!((nu["expanded"].as_f64().unwrap() - fs * (nominal_value - ext).abs()).abs() < 1e-9, "{liquid} {model} {q}: {nu}");
    }
    assert!(smp("water_sph3d_nominal")["overrides"].as_array().unwrap().iter().all(|o| !o.as_str().unwrap().contains("wall_reach")), "the 3d preset keeps every wall");
    let o = v["outcomes"].as_array().unwrap();
    assert!(o.iter().filter(|x| x["id"].as_str().unwrap().starts_with("water_sph")).all(|x| x["status"] == "stored" || x["status"] == "not_run"));
}

/// Up-crossings of `y` through zero, interpolated, written here without the program's
/// hysteresis (the measured rolls have no noise crossings in the windows used).
fn crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    (1..t.len()).filter(|&i| y[i - 1] < 0.0 && y[i] >= 0.0).map(|i| t[i - 1] - y[i - 1] * (t[i] - t[i - 1]) / (y[i] - y[i - 1])).collect()
}

fn period_in(c: &[f64], a: f64, b: f64) -> f64 {
    let c: Vec<f64> = c.iter().copied().filter(|x| *x >= a && *x <= b).collect();
    (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64
}

#[test]
fn each_liquid_case_drives_at_the_period_its_0_16_s_roll_gives() {
    // The estimator re-derived from the records: the mass motion's mean period scaled by
    // the liquid roll's period over the empty roll's, 4-16 s; nothing after 16 s read.
    let rec = crate::common::columns(&root().join("cases/data/spheric9_T1-94_A100mm.csv"), &["t_s", "xi_m", "roll_empty_deg", "roll_water_deg"]);
    let og = crate::common::columns(&root().join("cases/data/spheric9_oil_glycerin_0-16s.csv"), &["t_s", "roll_oil_deg", "roll_glycerin_deg"]);
    assert!(*og[0].last().unwrap() <= 16.0 + 1e-9, "the oil and glycerin records stop at 16 s (the rest is held back)");
    let xi = crossings(&rec[0], &rec[1]);
    let t_rec = (xi[xi.len() - 1] - xi[0]) / (xi.len() - 1) as f64;
    assert!((t_rec - 1.957).abs() < 0.001, "the SPEC's 1.957 s: {t_rec}");
    let cut = |t: &[f64], y: &[f64]| {
        let n = t.partition_point(|x| *x <= 16.0);
        crossings(&t[..n], &y[..n])
    };
    let empty = period_in(&cut(&rec[0], &rec[2]), 4.0, 16.0);
    let out = slosh(&["drive", "spheric9", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let est: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (k, (liquid, t, y)) in [("water", &rec[0], &rec[3]), ("oil", &og[0], &og[1]), ("glycerin", &og[0], &og[2])].into_iter().enumerate() {
        let want = t_rec * period_in(&cut(t, y), 4.0, 16.0) / empty;
        let e = &est[k];
        assert_eq!(e["liquid"], liquid);
        let p = e["period_s"].as_f64().unwrap();
        assert!((p - want).abs() < 1e-6, "{liquid}: {p} vs {want}");
        // Faster than the recorded drive, as the SPEC finds from the 16-31 s rolls.
        assert!(p < t_rec - 0.01 && p > 1.92, "{liquid}: {p}");
        let u = e["u_s"].as_f64().unwrap();
        assert!(u > 0.001 && u < 0.01, "{liquid}: u {u}");
        // Every shipped case of the liquid carries the estimate, rounded to 0.1 ms.
        for case in [format!("spheric9_{liquid}.json"), format!("spheric9_{liquid}_sw.json")] {
            let c = json(&root().join("cases").join(&case));
            let cp = c["structure"]["mass_motion"]["period"].as_f64().unwrap_or_else(|| panic!("{case}: no period"));
            assert!((cp - p).abs() < 0.5e-4 + 1e-12, "{case}: {cp} vs the estimate {p}");
        }
    }
    let c = json(&root().join("cases/spheric9_empty.json"));
    assert!(c["structure"]["mass_motion"]["period"].is_null(), "the empty tank keeps the recorded drive");
}

#[test]
fn phase_lags_match_the_spec_at_the_recorded_drive_and_the_drift_goes_at_the_estimated_one() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, set: &[&str]| {
        let dir = tmp.path().join(name);
        let mut a = vec!["run", "cases/spheric9_water_sw.json", "--quiet", "--out", dir.to_str().unwrap(), "--set", "output.plot=false"];
        for s in set {
            a.extend(["--set", s]);
        }
        let out = slosh(&a);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        json(&dir.join("summary.json"))["reference"]["phase_lag_s"].clone()
    };
    // The SPEC's table (the shallow water, recorded drive): +0.040, +0.104, +0.165 s.
    let rec = run("recorded", &["structure.mass_motion.period=null"]);
    for (w, want) in [("0-10", 0.040), ("10-20", 0.104), ("20-30", 0.165)] {
        let lag = rec[w].as_f64().unwrap();
        assert!((lag - want).abs() < 0.004, "recorded drive {w}: {lag} vs the SPEC's {want}");
    }
    // At the estimated drive the lag no longer grows: each window within 0.05 s.
    let est = run("estimated", &[]);
    for w in ["0-10", "10-20", "20-30"] {
        let lag = est[w].as_f64().unwrap();
        assert!(lag.abs() < 0.05, "estimated drive {w}: {lag}");
    }
    assert!(est["20-30"].as_f64().unwrap().abs() < 0.25 * rec["20-30"].as_f64().unwrap());
}

#[test]
fn a_table_played_too_fast_for_the_run_or_at_a_bad_period_is_refused_naming_it() {
    assert_fails_with(&slosh(&["check", "cases/spheric9_water_sw.json", "--set", "end_time=31.5"]), &["structure.mass_motion", "played at `structure.mass_motion.period`", "beyond_end"]);
    assert_fails_with(&slosh(&["check", "cases/spheric9_water_sw.json", "--set", "structure.mass_motion.period=-1"]), &["structure.mass_motion.period", "must be positive"]);
    // Held at its end, the stretched table runs past its end.
    let out = slosh(&["check", "cases/spheric9_water_sw.json", "--set", "end_time=31.5", "--set", "structure.mass_motion.beyond_end=\"hold\""]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn stored_samples_are_data_and_the_cheapest_reruns_to_its_stored_numbers() {
    let cases = root().join("cases");
    let mut with_print = Vec::new();
    for drive in ["recorded", "estimated"] {
        let all = slosh::validate::StoredSample::load_all(&cases, drive).unwrap();
        assert!(!all.is_empty(), "no stored samples for the {drive} drive");
        for s in &all {
            // Each one's case loads with its overrides, and it holds figures.
            slosh::case::Case::load_with(&cases.join(&s.case), &s.overrides).unwrap_or_else(|e| panic!("{}: {e:#}", s.id));
            assert!(s.figures.max_0_20.is_some() || s.figures.max_0_30.is_some(), "{}: no figures", s.id);
            if let Some(sum) = &s.summary {
                // The figures are the run's own.
                for (w, f) in [("0-20", s.figures.max_0_20), ("0-30", s.figures.max_0_30)] {
                    assert_eq!(sum.max_abs_phi_deg.as_ref().and_then(|m| m.get(w)), f, "{}: {w}", s.id);
                }
            }
            if s.fingerprint.is_some() {
                with_print.push(s.clone());
            }
        }
    }
    // The cheapest stored run with a fingerprint (fewest fluid particles), and the
    // cheapest with the SPS closure, re-run for their first second: the solver must still
    // give their numbers, or their figures are stale.
    let particles = |s: &slosh::validate::StoredSample| s.summary.as_ref().and_then(|v| v.fluid.clone().flatten()).map_or(u64::MAX, |f| f.particles);
    let cheapest = with_print.iter().min_by_key(|s| particles(s)).expect("a stored sample with a fingerprint");
    let sps = with_print.iter().filter(|s| s.overrides.iter().any(|o| o.starts_with("fluid.turbulence="))).min_by_key(|s| particles(s)).expect("a stored SPS sample with a fingerprint");
    for s in [cheapest, sps] {
        rerun_fingerprint(&cases, s);
    }
}

/// Re-runs a stored sample to the last time of its fingerprint and checks the roll there.
fn rerun_fingerprint(cases: &std::path::Path, s: &slosh::validate::StoredSample) {
    let fp = s.fingerprint.as_ref().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rerun");
    let case = cases.join(&s.case);
    let end = format!("end_time={}", fp.t_s.last().unwrap());
    let mut a = vec!["run", case.to_str().unwrap(), "--quiet", "--out", dir.to_str().unwrap()];
    for o in &s.overrides {
        a.extend(["--set", o.as_str()]);
    }
    a.extend(["--set", end.as_str()]);
    let out = slosh(&a);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let c = crate::common::columns(&dir.join("timeseries.csv"), &["t_s", "phi_rad"]);
    for (t, phi) in fp.t_s.iter().zip(&fp.phi_rad) {
        let i = c[0].iter().position(|x| (x - t).abs() < 1e-9).unwrap_or_else(|| panic!("{}: no row at {t}", s.id));
        assert!((c[1][i] - phi).abs() <= 1e-12 * phi.abs().max(1e-3), "{}: phi at {t} s is {} where the stored run has {phi}", s.id, c[1][i]);
    }
}
