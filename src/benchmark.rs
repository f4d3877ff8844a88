//! `slosh benchmark spheric9`: the empty tank and the three liquids, one table and one
//! plot, like the benchmark document's Figure 3.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use crate::record::Column;
use crate::case::Case;
use crate::plot;
use crate::reference::RollHistory;
use crate::run::{self, PhaseLags, Status, Summary};

/// The damping indicators stated by the benchmark document (fraction), by condition.
pub fn document_indicator(condition: &str) -> Option<f64> {
    match condition {
        "water" => Some(0.76),
        "glycerin" => Some(0.57),
        _ => None,
    }
}

/// One condition of the benchmark: a label and a case file.
#[derive(Clone, Debug)]
pub struct Condition {
    /// `empty`, `water`, `oil`, `glycerin`.
    pub label: String,
    /// The case file.
    pub case: PathBuf,
}

/// The SPHERIC Test 9 conditions shipped in `cases/`.
pub fn spheric9_conditions(cases_dir: &Path) -> Vec<Condition> {
    ["empty", "water", "oil", "glycerin"]
        .iter()
        .map(|l| Condition { label: l.to_string(), case: cases_dir.join(format!("spheric9_{l}.json")) })
        .collect()
}

const WINDOWS: [&str; 3] = ["0-20", "0-30", "all"];

/// Runs every condition (with the preset's overrides), then writes `benchmark.json`,
/// `benchmark.md` and `roll_all.png` into `out` and prints the table. A liquid case
/// with a measured roll also gets `<label>/analysis/` ([`crate::analyse::analyse`]).
///
/// With `resume`, a condition whose folder holds a completed run is taken as it is, one
/// stopped or interrupted with a checkpoint is continued from it (`slosh run --resume`),
/// and only the others are run: a benchmark of hours (3D) can span sessions, given
/// `output.checkpoint_every` among the overrides. An interrupted condition stops the
/// benchmark with an error that says how to continue.
pub fn run_benchmark(conditions: &[Condition], overrides: &[String], out: &Path, progress: bool, resume: bool) -> Result<serde_json::Value> {
    // The study's folder is its alone while it runs.
    let _hold = crate::lock::hold(out)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mut results = Vec::new();
    for c in conditions {
        let applicable = applicable_overrides(&c.case, overrides)?;
        let case = Case::load_with(&c.case, &applicable)?;
        let dir = out.join(&c.label);
        let previous = if resume { Summary::in_folder(&dir) } else { None };
        let r = if previous.as_ref().is_some_and(|s| s.status == Status::Completed && s.case == case.name) {
            eprintln!("benchmark: {} already completed in `{}`", c.label, dir.display());
            run::RunResult { summary: previous.expect("read above"), out: dir.clone(), interrupted: false, record: None, coupling: None, failure: None }
        } else if resume && dir.join("checkpoint").join("master.json").is_file() {
            eprintln!("benchmark: resuming {} from its checkpoint in `{}`", c.label, dir.display());
            run::resume(&dir, progress, None, false, false, &[]).with_context(|| format!("condition `{}`", c.label))?
        } else {
            eprintln!("benchmark: running {} ({})", c.label, c.case.display());
            run::run(&case, &dir, progress).with_context(|| format!("condition `{}`", c.label))?
        };
        if r.interrupted {
            bail!("condition `{}` was interrupted (its checkpoint is in `{}`): continue with the same command and --resume", c.label, dir.display());
        }
        // The run's record; a condition taken as it was or resumed has its whole history
        // only in its timeseries.csv.
        let ts = match &r.record {
            Some(rec) => rec.columns(&[Column::Time.name(), Column::Phi.name()])?,
            None => crate::record::read_columns(&dir.join("timeseries.csv"), &[Column::Time.name(), Column::Phi.name()])?,
        };
        // A liquid run with a measured roll: its moment and energy budget against the
        // moment the record implies (`slosh analyse`), in `<label>/analysis/`.
        if case.reference.is_some() && case.fluid.is_some() {
            crate::analyse::analyse_runs(&case, &[(dir.clone(), r.record.as_ref())], 4.0, &dir.join("analysis")).with_context(|| format!("condition `{}`: analysis", c.label))?;
        }
        results.push((c.label.clone(), case, r.summary, ts));
    }
    let empty = results.iter().find(|r| r.0 == "empty").map(|r| r.2.clone());
    let mut rows = Vec::new();
    for (label, case, s, _) in &results {
        let mut row = serde_json::json!({
            "condition": label,
            "case": case.name,
            "max_abs_phi_deg": s.max_abs_phi_deg,
            "wall_time_s": s.wall_time_s,
            "cpu_time_s": s.cpu_time_s,
            "peak_memory_mb": s.peak_memory_mb,
            "particles": s.fluid.clone().flatten().map(|f| f.particles),
        });
        if let (Some(e), true) = (&empty, label != "empty") {
            let mut ind = serde_json::Map::new();
            for w in WINDOWS {
                let max = |s: &Summary| s.max_abs_phi_deg.as_ref().and_then(|m| m.get(w));
                let v = match (max(s), max(e)) {
                    (Some(a), Some(b)) if b > 0.0 => serde_json::json!(1.0 - a / b),
                    _ => serde_json::Value::Null,
                };
                ind.insert(w.to_string(), v);
            }
            row["damping_indicator"] = serde_json::Value::Object(ind);
        }
        if let Some(d) = document_indicator(label) {
            row["document_indicator"] = serde_json::json!(d);
        }
        if let Some(r) = &s.reference {
            row["reference"] = serde_json::to_value(r)?;
        }
        // Against the case's measured roll: the RMS over 0-30 s only where the record
        // covers it (oil's and glycerin's end at 16 s), and the phase lags (the run's own
        // where its summary has them, else from its timeseries).
        if let Some(cfg) = &case.reference {
            let h = RollHistory::load(case, cfg)?;
            if !h.covers(30.0) {
                row["reference"]["rms_error_deg_0_30"] = serde_json::Value::Null;
            }
            let lags = match s.reference.as_ref().and_then(|r| r.phase_lag_s.clone()) {
                Some(l) => l,
                None => {
                    let ts = &results.iter().find(|r| &r.0 == label).expect("this row's run").3;
                    let deg: Vec<f64> = ts[1].iter().map(|p| p.to_degrees()).collect();
                    PhaseLags::from_windows(crate::reference::phase_lags(&ts[0], &deg, &h))
                }
            };
            row["phase_lag_s"] = serde_json::to_value(lags)?;
        }
        rows.push(row);
    }
    let table = serde_json::json!({ "benchmark": "spheric9", "overrides": overrides, "conditions": rows });
    std::fs::write(out.join("benchmark.json"), serde_json::to_string_pretty(&table)? + "\n")?;
    let md = markdown(&table);
    std::fs::write(out.join("benchmark.md"), &md)?;
    println!("{md}");

    // All roll histories in one plot, with the measured water roll when a case names it.
    let runs: Vec<(&str, &[f64], &[f64])> = results.iter().map(|r| (r.0.as_str(), r.3[0].as_slice(), r.3[1].as_slice())).collect();
    let phi_deg: Vec<Vec<f64>> = runs.iter().map(|r| r.2.iter().map(|p| p.to_degrees()).collect()).collect();
    let runs_deg: Vec<(&str, &[f64], &[f64])> = runs.iter().zip(&phi_deg).map(|(r, p)| (r.0, r.1, p.as_slice())).collect();
    let water_ref = results
        .iter()
        .find(|r| r.0 == "water")
        .and_then(|r| r.1.reference.as_ref().map(|cfg| (r, cfg)))
        .map(|(r, cfg)| RollHistory::load(&r.1, cfg).map(|h| (cfg.label.clone().unwrap_or_else(|| "measured, water".into()), h)))
        .transpose()?;
    plot::roll(&out.join("roll_all.png"), "SPHERIC Test 9: roll angle, A = 100 mm", &runs_deg, water_ref.as_ref().map(|(l, h)| (l.clone(), h)))?;
    Ok(table)
}

fn fmt(v: &serde_json::Value, scale: f64, digits: usize) -> String {
    v.as_f64().map(|x| format!("{:.*}", digits, x * scale)).unwrap_or_else(|| "-".into())
}

/// The benchmark table as Markdown.
pub fn markdown(table: &serde_json::Value) -> String {
    let mut s = String::from(
        "| condition | max phi 0-20 [deg] | 0-30 | whole run | indicator 0-20 | 0-30 | document | RMS vs measured 0-30 [deg] | lag 0-10 / 10-20 / 20-30 [s] | particles | wall [s] | CPU [s] | peak memory [MB] |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in table["conditions"].as_array().into_iter().flatten() {
        let m = &r["max_abs_phi_deg"];
        let i = &r["damping_indicator"];
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r["condition"].as_str().unwrap_or("?"),
            fmt(&m["0-20"], 1.0, 2),
            fmt(&m["0-30"], 1.0, 2),
            fmt(&m["all"], 1.0, 2),
            fmt(&i["0-20"], 100.0, 1),
            fmt(&i["0-30"], 100.0, 1),
            fmt(&r["document_indicator"], 100.0, 0),
            fmt(&r["reference"]["rms_error_deg_0_30"], 1.0, 2),
            ["0-10", "10-20", "20-30"].map(|w| r["phase_lag_s"][w].as_f64().map_or("-".to_string(), |v| format!("{v:+.3}"))).join(" / "),
            fmt(&r["particles"], 1.0, 0),
            fmt(&r["wall_time_s"], 1.0, 1),
            fmt(&r["cpu_time_s"], 1.0, 1),
            fmt(&r["peak_memory_mb"], 1.0, 1),
        );
    }
    s += "\nIndicators in percent: 1 - max|phi| (liquid) / max|phi| (empty, simulated), per window. Lags: the mean delay of the run's up-crossings behind the measured roll's (oil's and glycerin's records end at 16 s).\n";
    s
}

/// The overrides that apply to a case: those whose top-level section the case has (a
/// fluid resolution preset does not give the empty tank a fluid).
pub fn applicable_overrides(case: &Path, overrides: &[String]) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(case).with_context(|| format!("cannot read `{}`", case.display()))?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
    Ok(overrides
        .iter()
        .filter(|o| {
            let key = o.split('=').next().unwrap_or("");
            let top = key.split('.').next().unwrap_or("");
            !key.contains('.') || doc.get(top).is_some_and(|v| !v.is_null())
        })
        .cloned()
        .collect())
}

/// Checks that the conditions' case files exist before a long run starts.
pub fn check_conditions(conditions: &[Condition]) -> Result<()> {
    for c in conditions {
        if !c.case.is_file() {
            bail!("benchmark condition `{}`: case file `{}` does not exist", c.label, c.case.display());
        }
    }
    Ok(())
}

/// Reads a preset: a JSON object `{"key.path": value, ...}` of case overrides (keys
/// starting with `_` are comments).
pub fn preset_overrides(path: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("preset `{}`: {e}", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("preset `{}`: {e}", path.display()))?;
    let obj = v.as_object().ok_or_else(|| anyhow::anyhow!("preset `{}` must be a JSON object", path.display()))?;
    Ok(obj.iter().filter(|(k, _)| !k.starts_with('_')).map(|(k, v)| format!("{k}={v}")).collect())
}

/// The file of a preset: `NAME` is a path when it ends in `.json` or holds a slash, else
/// `presets/NAME.json` beside the case file (`cases/presets/` for the shipped cases), else
/// `cases/presets/NAME.json` in the current folder.
pub fn preset_file(name: &str, case: Option<&Path>) -> Result<PathBuf> {
    if name.ends_with(".json") || name.contains('/') {
        let p = PathBuf::from(name);
        if !p.is_file() {
            bail!("--preset `{name}`: no such file");
        }
        return Ok(p);
    }
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(dir) = case.and_then(Path::parent) {
        dirs.push(dir.join("presets"));
    }
    if !dirs.iter().any(|d| d == Path::new("cases/presets")) {
        dirs.push(PathBuf::from("cases/presets"));
    }
    for d in &dirs {
        let p = d.join(format!("{name}.json"));
        if p.is_file() {
            return Ok(p);
        }
    }
    let mut known: Vec<String> = dirs
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .filter_map(|e| e.ok()?.file_name().to_str()?.strip_suffix(".json").map(str::to_string))
        .collect();
    known.sort();
    known.dedup();
    let looked: Vec<String> = dirs.iter().map(|d| format!("`{}`", d.display())).collect();
    bail!("--preset `{name}`: no such preset in {} (known: {})", looked.join(" or "), if known.is_empty() { "none".to_string() } else { known.join(", ") })
}

/// The overrides of a run of `case` with a preset (those that apply to the case, see
/// [`applicable_overrides`]) followed by `overrides`, which thus win.
pub fn with_preset(case: &Path, preset: Option<&str>, overrides: &[String]) -> Result<Vec<String>> {
    let mut all = match preset {
        Some(name) => applicable_overrides(case, &preset_overrides(&preset_file(name, Some(case))?)?)?,
        None => Vec::new(),
    };
    all.extend(overrides.iter().cloned());
    Ok(all)
}
