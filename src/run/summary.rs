//! A run's summary (`summary.json`): the one type that holds it ([`Summary`]), made
//! from the run, written as the run ends and read back by every study.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Deserializer, Serialize};
use slosh_coupler::{CoSimulation, Predictor};

use super::checkpoint::ResumeChange;
use super::{Ending, Probes, Tally};
use crate::build;
use crate::case::Case;
use crate::plot;
use crate::record::Column;
use crate::reference::{RollHistory, WindowMaxima};

/// A run's summary, as `summary.json` holds it.
///
/// The file is this value as pretty-printed JSON: its keys in alphabetical order (the
/// fields are declared in that order), a figure that is not a finite number `null`.
/// A run that failed before its first step writes only `case`, `description`,
/// `end_time_s`, `error`, `run_id`, `status`, `steps` and `wall_time_s`: the other
/// fields are then `None` and absent from the file. A summary written by an older
/// slosh, without the fields added since, reads with those `None` too.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The case's name.
    pub case: String,
    /// Only when the run was interrupted: whether its checkpoint was written (`true`), or
    /// why not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<CheckpointNote>,
    /// The coupling as run and its iteration counts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling: Option<CouplingSummary>,
    /// The run's CPU time, all threads, every segment of a resumed run [s]; `Some(None)`
    /// (`null`) where it is not known.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub cpu_time_s: Option<Option<f64>>,
    /// The case's description.
    #[serde(default)]
    pub description: String,
    /// The simulated time the run reached [s].
    pub end_time_s: f64,
    /// Why the run failed (a failed run only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The SPH liquid's particle counts; `Some(None)` (`null`) for the other liquids.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub fluid: Option<Option<Particles>>,
    /// The work done on the structure by the liquid's moment, as each side sees it [J].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interface_work_j: Option<InterfaceWork>,
    /// The run's max |phi| [deg] over 0-20 s, 0-30 s and the whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_abs_phi_deg: Option<WindowedMax>,
    /// The models as run (the case's, with its presets and overrides), e.g. `water, 3D
    /// SPH (8 particles across the depth)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub models: Option<String>,
    /// The peak resident memory of the run, every segment of a resumed run [MB];
    /// `Some(None)` (`null`) where it is not known.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub peak_memory_mb: Option<Option<f64>>,
    /// The run against the case's measured roll, when the case names one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceSummary>,
    /// The settings changed on resume (`slosh run --resume DIR --set`), each with the time
    /// it took effect; absent when none was.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub resume_changes: Vec<ResumeChange>,
    /// The step a resumed run continued from (a resumed run only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_at_step: Option<u64>,
    /// The run's id, the same in every segment of a resumed run and in its checkpoints.
    #[serde(default)]
    pub run_id: String,
    /// How the run ended.
    pub status: Status,
    /// The coupling steps taken since the start (a resumed run's included).
    pub steps: u64,
    /// The wall time of the run, every segment of a resumed run [s].
    pub wall_time_s: f64,
}

/// How a run ended ([`Summary::status`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Status {
    /// It reached the case's end time.
    #[serde(rename = "completed")]
    Completed,
    /// It failed (see [`Summary::error`]).
    #[serde(rename = "failed")]
    Failed,
    /// SIGINT or SIGTERM stopped it after a step (see [`Summary::checkpoint`]).
    #[serde(rename = "interrupted")]
    Interrupted,
    /// It stopped at `--until` with a checkpoint, to be resumed.
    #[serde(rename = "stopped (resume with `slosh run --resume`)")]
    Stopped,
}

impl Status {
    /// As written in `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
            Status::Stopped => "stopped (resume with `slosh run --resume`)",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Whether an interrupted run wrote its checkpoint ([`Summary::checkpoint`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CheckpointNote {
    /// `true`: it was written.
    Written(bool),
    /// It was not: why (`no checkpoint: ...`).
    NotWritten(String),
}

/// The coupling of a run ([`Summary::coupling`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CouplingSummary {
    /// The coupling step [s].
    pub dt_s: f64,
    /// The most sub-iterations of a step (1 for explicit schemes).
    pub max_iterations: usize,
    /// The mean sub-iterations per step.
    pub mean_iterations: f64,
    /// The steps whose implicit iteration did not converge.
    pub nonconverged_steps: u64,
    /// The predictor of the interface values.
    pub predictor: Predictor,
    /// The coupling scheme: `ExplicitSerial`, `ExplicitParallel` or `Implicit` (the
    /// case's `coupling.scheme` as Rust names it).
    pub scheme: String,
    /// The sub-steps per coupling step of each component, in system order.
    pub substeps: Vec<usize>,
}

/// The interface work of a run [J] ([`Summary::interface_work_j`]); `None` (`null`)
/// where a side does not know it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InterfaceWork {
    /// The fluid side's minus the structure side's.
    pub difference: Option<f64>,
    /// As the fluid side sees it (the coupler's sum of the exchanged moment and rate).
    pub fluid_side: Option<f64>,
    /// As the structure integrates it.
    pub structure_side: Option<f64>,
}

/// The particle counts of an SPH liquid ([`Summary::fluid`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// The liquid's particles.
    #[serde(alias = "fluid_particles")]
    pub particles: u64,
    /// The wall's particles.
    pub wall_particles: u64,
}

/// A max |phi| over the benchmark's windows [deg]: `None` (`null`) for a window the run
/// (or the record) does not reach to its end.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowedMax {
    /// Over 0-20 s.
    #[serde(rename = "0-20")]
    pub w0_20: Option<f64>,
    /// Over 0-30 s.
    #[serde(rename = "0-30")]
    pub w0_30: Option<f64>,
    /// Over the whole run (or record, to the run's end).
    pub all: Option<f64>,
}

impl WindowedMax {
    /// The window of this name (`0-20`, `0-30`, `all`), as `summary.json` names them.
    pub fn get(&self, window: &str) -> Option<f64> {
        match window {
            "0-20" => self.w0_20,
            "0-30" => self.w0_30,
            "all" => self.all,
            _ => None,
        }
    }

    /// A run's maxima at `end` [s]: a window the run did not reach is `None`.
    pub fn of_run(m: &WindowMaxima, end: f64) -> Self {
        let w = |v: f64, len: f64| (end + 1e-9 >= len).then_some(v).and_then(finite);
        Self { w0_20: w(m.w20, 20.0), w0_30: w(m.w30, 30.0), all: finite(m.all) }
    }
}

/// The phase lags of a run behind the measured roll over [`crate::reference::LAG_WINDOWS`]
/// [s]: `None` (`null`) where either history ends first.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseLags {
    /// Over 0-10 s.
    #[serde(rename = "0-10")]
    pub w0_10: Option<f64>,
    /// Over 10-20 s.
    #[serde(rename = "10-20")]
    pub w10_20: Option<f64>,
    /// Over 20-30 s.
    #[serde(rename = "20-30")]
    pub w20_30: Option<f64>,
}

impl PhaseLags {
    /// The lags of [`crate::reference::LAG_WINDOWS`], in order.
    pub fn from_windows([a, b, c]: [Option<f64>; 3]) -> Self {
        Self { w0_10: a, w10_20: b, w20_30: c }
    }

    /// The lag over the window of this name (`0-10`, `10-20`, `20-30`).
    pub fn get(&self, window: &str) -> Option<f64> {
        match window {
            "0-10" => self.w0_10,
            "10-20" => self.w10_20,
            "20-30" => self.w20_30,
            _ => None,
        }
    }
}

/// A run against the case's measured roll ([`Summary::reference`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSummary {
    /// The record's column compared with.
    pub column: String,
    /// The record's max |phi| [deg] over 0-20 s and 0-30 s (`None` where the record ends
    /// first) and up to the run's end.
    pub max_abs_phi_deg: WindowedMax,
    /// The mean delay of the run's up-crossings behind the record's, per window [s]
    /// (absent from summaries of older versions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_lag_s: Option<PhaseLags>,
    /// The time the record ends at [s]; `Some(None)` (`null`) for an empty record, absent
    /// from summaries of older versions.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "present")]
    pub record_end_s: Option<Option<f64>>,
    /// The RMS difference from the record over the part of 0-30 s both cover.
    pub rms_error_deg: RmsError,
    /// The same over 0-30 s, only when the run and the record both reach 30 s [deg].
    pub rms_error_deg_0_30: Option<f64>,
}

/// An RMS difference from the measured roll and its window ([`ReferenceSummary::rms_error_deg`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RmsError {
    /// The RMS difference [deg] (`None` without a sample in common).
    pub value: Option<f64>,
    /// The first and last time compared [s].
    pub window_s: Option<[f64; 2]>,
}

/// Reads a field that may be `null` as `Some(None)`: with `#[serde(default)]`, an absent
/// field is `None` and a `null` one `Some(None)`, so both survive a round trip.
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<Option<T>>, D::Error> {
    Option::<T>::deserialize(d).map(Some)
}

/// `Some(x)` for a finite `x`: a figure as `summary.json` holds it (`null` otherwise).
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Summary {
    /// Reads `summary.json` from a file.
    pub fn read(path: &Path) -> Result<Summary> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read `{}`", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("`{}` is not a run's summary", path.display()))
    }

    /// Reads the `summary.json` of a run's folder, `None` when there is none (or it is
    /// not a summary).
    pub fn in_folder(dir: &Path) -> Option<Summary> {
        Summary::read(&dir.join("summary.json")).ok()
    }

    /// The summary as `summary.json` holds it (pretty JSON and a newline).
    pub fn to_file_text(&self) -> Result<String> {
        Ok(serde_json::to_string_pretty(self)? + "\n")
    }

    /// The summary of a run that failed before its first step (building, reading its
    /// tables or record, initialising).
    pub(super) fn failed_at_start(case: &Case, run_id: &str, error: String, wall_time_s: f64) -> Summary {
        Summary {
            case: case.name.clone(),
            checkpoint: None,
            coupling: None,
            cpu_time_s: None,
            description: case.description.clone(),
            end_time_s: case.start_time,
            error: Some(error),
            fluid: None,
            interface_work_j: None,
            max_abs_phi_deg: None,
            models: None,
            peak_memory_mb: None,
            reference: None,
            resume_changes: Vec::new(),
            resumed_at_step: None,
            run_id: run_id.to_string(),
            status: Status::Failed,
            steps: 0,
            wall_time_s,
        }
    }
}

/// Writes `summary.json` whole or not at all (a temporary file renamed over it).
pub(super) fn write_summary(out: &Path, summary: &Summary) -> Result<()> {
    let summary_path = out.join("summary.json");
    let tmp = out.join("summary.json.tmp");
    std::fs::write(&tmp, summary.to_file_text()?).with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, &summary_path).with_context(|| format!("cannot write `{}`", summary_path.display()))
}

/// The run's summary (`summary.json`).
pub(super) fn summary_of(case: &Case, sim: &mut CoSimulation, probes: &Probes, reference: Option<&RollHistory>, tally: &Tally, end: &Ending, run_id: &str, resumed_at: Option<u64>, wall: Instant) -> Summary {
    let t_end = sim.time();
    let steps_done = tally.t_hist.len().saturating_sub(1);
    let status = if end.failure.is_some() {
        Status::Failed
    } else if end.interrupted {
        Status::Interrupted
    } else if end.stopped_early {
        Status::Stopped
    } else {
        Status::Completed
    };
    let work_structure = probes.read(sim.system_mut()).map(|v| v.get(Column::WorkStructure)).unwrap_or(f64::NAN);
    let work_interface = sim.interface_work();
    let reference = match (reference, &case.reference) {
        (Some(r), Some(cfg)) => {
            let (sq, nsq, rms_window) = (tally.sq, tally.nsq, tally.rms_window);
            let rms = if nsq > 0 { finite((sq / nsq as f64).sqrt()) } else { None };
            // Over 0-30 s only when the run and the record both got there; `rms_error_deg`
            // names its window (a record of 0-16 s gives its RMS over 0-16 s there).
            let reached_30 = t_end + 1e-9 >= 30.0 && r.covers(30.0);
            Some(ReferenceSummary {
                column: cfg.column.clone(),
                max_abs_phi_deg: WindowedMax { w0_20: r.max_abs_within(20.0).and_then(finite), w0_30: r.max_abs_within(30.0).and_then(finite), all: finite(r.max_abs(t_end)) },
                // Mean delay of the run's up-crossings behind the record's [s].
                phase_lag_s: Some(PhaseLags::from_windows(crate::reference::phase_lags(&tally.t_hist, &tally.phi_hist, r))),
                record_end_s: Some(r.t.last().copied().and_then(finite)),
                rms_error_deg: RmsError { value: rms, window_s: (nsq > 0).then_some([rms_window.0, rms_window.1]) },
                rms_error_deg_0_30: if reached_30 { rms } else { None },
            })
        }
        _ => None,
    };
    Summary {
        case: case.name.clone(),
        checkpoint: end.interrupted.then(|| match &end.checkpoint_note {
            None => CheckpointNote::Written(true),
            Some(n) => CheckpointNote::NotWritten(n.clone()),
        }),
        coupling: Some(CouplingSummary {
            dt_s: case.coupling.dt,
            max_iterations: tally.max_iter,
            mean_iterations: tally.iter_sum as f64 / steps_done.max(1) as f64,
            nonconverged_steps: tally.nonconverged,
            predictor: case.coupling.predictor,
            scheme: format!("{:?}", case.coupling.scheme),
            substeps: sim.substeps().to_vec(),
        }),
        cpu_time_s: Some(tally.cpu_time_s()),
        description: case.description.clone(),
        end_time_s: t_end,
        error: end.failure.as_ref().map(|e| format!("{e:#}")),
        fluid: Some(fluid_info(sim.system_mut())),
        interface_work_j: Some(InterfaceWork { difference: finite(work_interface - work_structure), fluid_side: finite(work_interface), structure_side: finite(work_structure) }),
        max_abs_phi_deg: Some(WindowedMax::of_run(&tally.maxima, t_end)),
        // The models as run (the case's, with its presets and overrides).
        models: Some(plot::run_label(case).trim_start_matches("simulated: ").to_string()),
        peak_memory_mb: Some(tally.peak_memory_mb()),
        reference,
        resume_changes: Vec::new(),
        resumed_at_step: resumed_at,
        run_id: run_id.to_string(),
        status,
        steps: steps_done as u64,
        wall_time_s: tally.wall_before + wall.elapsed().as_secs_f64(),
    }
}

/// Particle counts of an SPH fluid (`None` for other fluids).
fn fluid_info(sys: &mut slosh_coupler::System) -> Option<Particles> {
    let n = sys.get(&format!("{}.{}", build::FLUID, slosh_fluid::PARTICLES)).ok();
    let w = sys.get(&format!("{}.{}", build::FLUID, slosh_fluid::WALL_PARTICLES)).ok();
    match (n, w) {
        (Some(n), Some(w)) => Some(Particles { particles: n as u64, wall_particles: w as u64 }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A summary with every field there: every key the type can write.
    fn full() -> Summary {
        let max = WindowedMax { w0_20: Some(1.0), w0_30: Some(2.0), all: Some(3.0) };
        Summary {
            case: "c".into(),
            checkpoint: Some(CheckpointNote::Written(true)),
            coupling: Some(CouplingSummary { dt_s: 0.01, max_iterations: 1, mean_iterations: 1.0, nonconverged_steps: 0, predictor: Predictor::Constant, scheme: "Explicit".into(), substeps: vec![1] }),
            cpu_time_s: Some(Some(1.0)),
            description: "d".into(),
            end_time_s: 1.0,
            error: Some("e".into()),
            fluid: Some(Some(Particles { particles: 1, wall_particles: 2 })),
            interface_work_j: Some(InterfaceWork { difference: Some(0.0), fluid_side: Some(0.0), structure_side: Some(0.0) }),
            max_abs_phi_deg: Some(max.clone()),
            models: Some("m".into()),
            peak_memory_mb: Some(Some(1.0)),
            reference: Some(ReferenceSummary {
                column: "phi".into(),
                max_abs_phi_deg: max,
                phase_lag_s: Some(PhaseLags::from_windows([Some(0.1); 3])),
                record_end_s: Some(Some(30.0)),
                rms_error_deg: RmsError { value: Some(0.5), window_s: Some([0.0, 30.0]) },
                rms_error_deg_0_30: Some(0.5),
            }),
            resume_changes: vec![ResumeChange { at_s: 1.0, set: "end_time=2".into() }],
            resumed_at_step: Some(1),
            run_id: "0".into(),
            status: Status::Interrupted,
            steps: 1,
            wall_time_s: 1.0,
        }
    }

    /// The key paths of a JSON value (`a`, `a.b`; an array's from its first element).
    fn paths(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    out.push(p.clone());
                    paths(x, &p, out);
                }
            }
            serde_json::Value::Array(a) if a.first().is_some_and(|x| x.is_object()) => paths(&a[0], prefix, out),
            _ => {}
        }
    }

    /// docs/outputs.md lists exactly the keys of [`Summary`], nested as they are.
    #[test]
    fn docs_name_every_summary_field() {
        let mut from_type = Vec::new();
        paths(&serde_json::to_value(full()).unwrap(), "", &mut from_type);
        let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/outputs.md")).unwrap();
        let list = doc.split("<!-- summary.json keys -->").nth(1).and_then(|s| s.split("<!-- /summary.json keys -->").next()).expect("the key list in docs/outputs.md");
        let mut from_doc = Vec::new();
        let mut stack: Vec<String> = Vec::new();
        for line in list.lines() {
            let indent = line.len() - line.trim_start().len();
            let Some(key) = line.trim_start().strip_prefix("- `").and_then(|r| r.split('`').next()) else { continue };
            stack.truncate(indent / 2 - 1);
            stack.push(key.to_string());
            from_doc.push(stack.join("."));
        }
        assert_eq!(from_doc, from_type, "docs/outputs.md's keys of summary.json (left) against the type's (right)");
    }

    /// A summary reads back as it was written, every field there or none of the optional.
    #[test]
    fn a_summary_reads_back_as_written() {
        let s = full();
        let text = s.to_file_text().unwrap();
        assert_eq!(serde_json::from_str::<Summary>(&text).unwrap(), s);
        let bare = r#"{"case": "c", "end_time_s": 0.0, "status": "failed", "steps": 0, "wall_time_s": 0.1}"#;
        let b: Summary = serde_json::from_str(bare).unwrap();
        assert_eq!((b.fluid, b.cpu_time_s, b.reference), (None, None, None));
        let nulls = r#"{"case": "c", "end_time_s": 0.0, "status": "completed", "steps": 0, "wall_time_s": 0.1, "fluid": null, "cpu_time_s": null}"#;
        let n: Summary = serde_json::from_str(nulls).unwrap();
        assert_eq!((&n.fluid, n.cpu_time_s), (&Some(None), Some(None)));
        assert!(n.to_file_text().unwrap().contains("\"fluid\": null"));
    }
}
