//! A run's summary (`summary.json`): what is in it, how it is made from the run and
//! written.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use slosh_coupler::CoSimulation;

use super::{Ending, Probes, Tally};
use crate::build;
use crate::case::Case;
use crate::plot;
use crate::record::Column;
use crate::reference::RollHistory;

/// Writes `summary.json` whole or not at all (a temporary file renamed over it).
pub(super) fn write_summary(out: &Path, summary: &serde_json::Value) -> Result<()> {
    let summary_path = out.join("summary.json");
    let tmp = out.join("summary.json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(summary)? + "\n").with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, &summary_path).with_context(|| format!("cannot write `{}`", summary_path.display()))
}


/// The run's summary (`summary.json`).
pub(super) fn summary_of(case: &Case, sim: &mut CoSimulation, probes: &Probes, reference: Option<&RollHistory>, tally: &Tally, end: &Ending, run_id: &str, resumed_at: Option<u64>, wall: Instant) -> serde_json::Value {
    let t_end = sim.time();
    let steps_done = tally.t_hist.len().saturating_sub(1);
    let status = if end.failure.is_some() {
        "failed"
    } else if end.interrupted {
        "interrupted"
    } else if end.stopped_early {
        "stopped (resume with `slosh run --resume`)"
    } else {
        "completed"
    };
    let work_structure = probes.read(sim.system_mut()).map(|v| v.get(Column::WorkStructure)).unwrap_or(f64::NAN);
    let work_interface = sim.interface_work();
    let num = |x: f64| if x.is_finite() { serde_json::json!(x) } else { serde_json::Value::Null };
    let mut summary = serde_json::json!({
        "case": case.name,
        "description": case.description,
        // The models as run (the case's, with its presets and overrides).
        "models": plot::run_label(case).trim_start_matches("simulated: "),
        "run_id": run_id,
        "status": status,
        "end_time_s": t_end,
        "coupling": { "scheme": format!("{:?}", case.coupling.scheme), "dt_s": case.coupling.dt,
                       "mean_iterations": tally.iter_sum as f64 / steps_done.max(1) as f64, "max_iterations": tally.max_iter,
                       "predictor": case.coupling.predictor, "substeps": sim.substeps(),
                       "nonconverged_steps": tally.nonconverged },
        "interface_work_j": { "structure_side": num(work_structure), "fluid_side": num(work_interface),
                              "difference": num(work_interface - work_structure) },
        "steps": steps_done,
        "max_abs_phi_deg": tally.maxima.to_json(t_end),
        "wall_time_s": tally.wall_before + wall.elapsed().as_secs_f64(),
        "peak_memory_mb": tally.peak_memory_mb().map_or(serde_json::Value::Null, |m| serde_json::json!(m)),
        "cpu_time_s": tally.cpu_time_s().map_or(serde_json::Value::Null, |c| serde_json::json!(c)),
        "fluid": fluid_info(sim.system_mut()),
    });
    if let Some(s) = resumed_at {
        summary["resumed_at_step"] = serde_json::json!(s);
    }
    if let Some(e) = &end.failure {
        summary["error"] = serde_json::json!(format!("{e:#}"));
    }
    if end.interrupted {
        summary["checkpoint"] = match &end.checkpoint_note {
            None => serde_json::json!(true),
            Some(n) => serde_json::json!(n),
        };
    }
    if let (Some(r), Some(cfg)) = (reference, &case.reference) {
        let (sq, nsq, rms_window) = (tally.sq, tally.nsq, tally.rms_window);
        let rms = if nsq > 0 { serde_json::json!((sq / nsq as f64).sqrt()) } else { serde_json::Value::Null };
        // Over 0-30 s only when the run and the record both got there; `rms_error_deg`
        // names its window (a record of 0-16 s gives its RMS over 0-16 s there).
        let reached_30 = t_end + 1e-9 >= 30.0 && r.covers(30.0);
        summary["reference"] = serde_json::json!({
            "column": cfg.column,
            "rms_error_deg_0_30": if reached_30 { rms.clone() } else { serde_json::Value::Null },
            "rms_error_deg": { "value": rms,
                               "window_s": if nsq > 0 { serde_json::json!([rms_window.0, rms_window.1]) } else { serde_json::Value::Null } },
            "max_abs_phi_deg": { "0-20": r.max_abs_within(20.0), "0-30": r.max_abs_within(30.0), "all": r.max_abs(t_end) },
            "record_end_s": r.t.last(),
            // Mean delay of the run's up-crossings behind the record's [s].
            "phase_lag_s": crate::reference::phase_lags_json(&tally.t_hist, &tally.phi_hist, r),
        });
    }
    summary
}


/// Particle counts of an SPH fluid (null for other fluids).
fn fluid_info(sys: &mut slosh_coupler::System) -> serde_json::Value {
    let n = sys.get(&format!("{}.{}", build::FLUID, slosh_fluid::PARTICLES)).ok();
    let w = sys.get(&format!("{}.{}", build::FLUID, slosh_fluid::WALL_PARTICLES)).ok();
    match (n, w) {
        (Some(n), Some(w)) => serde_json::json!({ "particles": n as u64, "wall_particles": w as u64 }),
        _ => serde_json::Value::Null,
    }
}
