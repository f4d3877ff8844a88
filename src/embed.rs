//! The library as another program embeds it (the Python package `slosh`, see
//! docs/python.md): a case from a file or from a JSON document, its check as one JSON
//! object, and a run with components of the caller's in the slots, into a folder or in
//! memory alone.
//!
//! ```no_run
//! let doc = serde_json::from_str(&std::fs::read_to_string("cases/spheric9_water_linear.json")?)?;
//! let case = slosh::embed::case_from_document(doc, std::path::Path::new("cases"), &[])?;
//! let r = slosh::embed::run(&case, None, &slosh::embed::options(), Default::default(), &mut [])?;
//! println!("{} rows, nothing written", r.record.map_or(0, |r| r.len()));
//! # Ok::<(), anyhow::Error>(())
//! ```

use std::path::Path;

use anyhow::{Context, Result};

use crate::build::Slots;
use crate::case::{apply_override, Case};
use crate::run::{Observer, RunOptions, RunResult};

/// Reads a case from a JSON document (a case file's content) whose relative paths are
/// relative to `dir`, applies `overrides` (`KEY=VALUE`, as `--set`) and validates it, as
/// [`Case::load_with`] does a file. The case has no [`Case::source`], so its runs write
/// no checkpoints.
pub fn case_from_document(mut doc: serde_json::Value, dir: &Path, overrides: &[String]) -> Result<Case> {
    for o in overrides {
        apply_override(&mut doc, o).with_context(|| format!("override `{o}`"))?;
    }
    // Read as a case file is (tagged choices, field paths in words); positions refer to
    // the document as printed here.
    let text = serde_json::to_string_pretty(&doc)?;
    let mut case: Case = crate::case_read::read(Path::new("the case"), &text, doc, overrides)?;
    case.dir = dir.to_path_buf();
    case.source = None;
    case.validate().context("invalid case")?;
    Ok(case)
}

/// The options of a run in a library: no progress bar, no checkpoints, the record kept.
pub fn options() -> RunOptions {
    RunOptions { record: true, ..Default::default() }
}

/// Runs `case` into `out` (its files as `slosh run --out` writes them; another run's
/// files there are refused unless [`RunOptions::overwrite`]) or, without one, in memory
/// alone: nothing is written to disk. The components of `slots` take their slots; the
/// `observers` are fed every step. A run that fails after its first step is an error
/// (see [`crate::run::run_embedded`] for the result with the failure inside it).
pub fn run(case: &Case, out: Option<&Path>, opts: &RunOptions, slots: Slots, observers: &mut [&mut dyn Observer]) -> Result<RunResult> {
    crate::run::run_embedded(case, out, opts, slots, observers)?.into_result()
}

/// Everything `slosh check` checks (the cost against the limits, unless `force` for the
/// soft ones, then what the run would refuse from its files), as one JSON object:
/// `case`, `ok`, `span_s`, `dt_s`, `estimate` (`coupling_steps`, `roll_substeps`,
/// `particles`, `sph_steps`, `sph_dt_s`, `peak_memory_mb`, `output_bytes`,
/// `wall_time_s`) and `report` (the estimate as `slosh check` prints it). A case that
/// would be refused is an error with the program's message.
pub fn check(case: &Case, force: bool) -> Result<serde_json::Value> {
    let cost = crate::limits::estimate(case, None);
    let report = cost.report();
    cost.enforce(force).map_err(|e| anyhow::anyhow!("{e}\n{report}"))?;
    crate::build::check_like_run(case)?;
    let particles = cost.particles.map(|(n, w)| serde_json::json!({ "fluid": n, "wall": w }));
    Ok(serde_json::json!({
        "case": case.name,
        "file": case.source.as_ref().map(|(p, _)| p.display().to_string()),
        "ok": true,
        "span_s": case.end_time - case.start_time,
        "dt_s": case.coupling.dt,
        "estimate": {
            "coupling_steps": cost.coupling_steps,
            "roll_substeps": cost.structure_substeps,
            "particles": particles,
            "sph_steps": cost.fluid_steps,
            "sph_dt_s": cost.fluid_dt,
            "peak_memory_mb": cost.memory_bytes / 1e6,
            "output_bytes": cost.output_bytes,
            "wall_time_s": cost.wall_s,
        },
        "report": report,
    }))
}
