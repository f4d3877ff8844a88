//! A run's checkpoints: their file format, the hashes that tie them to the files beside
//! them, writing them as the run goes and resuming from the last one.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use slosh_coupler::{Checkpoint, CoSimulation, MasterState};

use super::observers::CsvFile;
use super::{execute, RunOptions, RunResult, Summary, Tally, CHECKPOINT_DIR};
use crate::case::Case;

/// What a checkpoint holds besides the components' bytes (in `<component>.state`).
#[derive(Serialize, Deserialize)]
struct CheckpointFile {
    /// Format version.
    format: u32,
    /// The case file, absolute.
    case_file: PathBuf,
    /// Its text when the run started (a changed case cannot be resumed).
    case_text: String,
    /// The `--set` overrides of the run.
    #[serde(default)]
    overrides: Vec<String>,
    /// The checkpoint interval [s] of the run.
    checkpoint_every: Option<f64>,
    /// The master's state.
    master: MasterState,
    /// Component names, in system order.
    components: Vec<String>,
    /// The recorder's state.
    recorder: RecorderState,
    /// The run this checkpoint belongs to (also in its `summary.json`).
    #[serde(default)]
    run_id: String,
    /// The settings changed when the run was resumed, each with the time it resumed at.
    #[serde(default)]
    resume_changes: Vec<ResumeChange>,
}

/// A setting changed on `slosh run --resume DIR --set KEY=VALUE` (in the checkpoint and
/// [`Summary::resume_changes`]).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ResumeChange {
    /// The simulated time the run resumed at [s].
    pub at_s: f64,
    /// The `KEY=VALUE` given.
    pub set: String,
}

/// The case keys `--set` may change on resume: they change neither the state a
/// checkpoint holds nor what has been written. `end_time` moves the end (after the
/// checkpoint); `fluid.wall_reach` keeps more (or fewer) of the 3D tank's wall particles,
/// which hold no state of their own (the solver refuses a reach below its liquid);
/// `fluid.threads` changes no result (the solver is bit-identical on any thread count).
pub const RESUME_SETTABLE: [&str; 3] = ["end_time", "fluid.wall_reach", "fluid.threads"];

/// What a resumed run starts from.
pub(super) struct Restart {
    pub(super) checkpoint: Checkpoint,
    pub(super) recorder: RecorderState,
    pub(super) run_id: String,
    pub(super) resume_changes: Vec<ResumeChange>,
}

/// The run's own state: every sample of the roll (for maxima, RMS and the plot),
/// iteration counts, and how far the CSV files had been written (floats as bits).
#[derive(Serialize, Deserialize, Default, Clone)]
pub(super) struct RecorderState {
    pub(super) t_hist: Vec<u64>,
    pub(super) phi_hist: Vec<u64>,
    pub(super) max_iter: usize,
    pub(super) iter_sum: u64,
    pub(super) nonconverged: u64,
    pub(super) timeseries_bytes: u64,
    pub(super) coupling_bytes: u64,
    pub(super) wall_time_s: f64,
    /// The peak resident memory of the earlier segments of a resumed run [MB].
    #[serde(default)]
    pub(super) peak_memory_mb: Option<f64>,
    /// The CPU time of the run so far, all threads, earlier segments included [s].
    #[serde(default)]
    pub(super) cpu_time_s: Option<f64>,
    /// FNV-1a hashes of the first `timeseries_bytes` / `coupling_bytes` of the CSV
    /// files: resume appends only to the files this checkpoint was taken beside.
    #[serde(default)]
    pub(super) timeseries_hash: Option<String>,
    #[serde(default)]
    pub(super) coupling_hash: Option<String>,
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The hash of the first `len` bytes of a file (None if it is shorter).
pub(super) fn prefix_hash(path: &Path, len: u64) -> Result<Option<String>> {
    use std::io::Read;
    let f = File::open(path).with_context(|| format!("cannot read `{}`", path.display()))?;
    if f.metadata()?.len() < len {
        return Ok(None);
    }
    let mut r = std::io::BufReader::new(f).take(len);
    let mut buf = vec![0u8; 1 << 16];
    let mut h = FNV_OFFSET;
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h = fnv1a(&buf[..n], h);
    }
    Ok(Some(format!("{h:016x}")))
}

/// A new run's id: the case (file text and overrides), the clock and the process.
pub(super) fn new_run_id(case: &Case) -> String {
    let mut h = FNV_OFFSET;
    if let Some((p, o)) = &case.source {
        h = fnv1a(std::fs::read(p).unwrap_or_default().as_slice(), h);
        h = fnv1a(o.join("\n").as_bytes(), h);
    }
    let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    h = fnv1a(&now.to_le_bytes(), h);
    h = fnv1a(&std::process::id().to_le_bytes(), h);
    format!("{h:016x}")
}

/// Checks that the checkpoint belongs to the files beside it before resume appends.
fn verify_checkpoint_files(out: &Path, cp: &CheckpointFile) -> Result<()> {
    let why = "it cannot be resumed (start a new run with --overwrite)";
    if cp.run_id.is_empty() || cp.recorder.timeseries_hash.is_none() {
        bail!("the checkpoint in `{}` names no run id or file hashes (written by an older slosh): {why}", out.display());
    }
    let summary = out.join("summary.json");
    if let Ok(text) = std::fs::read_to_string(&summary) {
        let id = serde_json::from_str::<Summary>(&text).ok().map(|s| s.run_id).filter(|id| !id.is_empty());
        if let Some(id) = id {
            if id != cp.run_id {
                bail!("`{}` is from run {id}, the checkpoint from run {}: {why}", summary.display(), cp.run_id);
            }
        }
    }
    let files = [
        ("timeseries.csv", cp.recorder.timeseries_bytes, &cp.recorder.timeseries_hash),
        ("coupling.csv", cp.recorder.coupling_bytes, &cp.recorder.coupling_hash),
    ];
    for (name, len, want) in files {
        let Some(want) = want else { continue };
        let p = out.join(name);
        match prefix_hash(&p, len)? {
            None => bail!("`{}` is shorter than at the checkpoint ({len} bytes): {why}", p.display()),
            Some(h) if &h != want => bail!("`{}` is not the file the checkpoint was taken beside (its first {len} bytes differ): {why}", p.display()),
            Some(_) => {}
        }
    }
    Ok(())
}


/// Continues the run in `out` from its last checkpoint; `until` may stop it again.
/// With `keep_record`, [`RunResult::record`] holds the rows written since it resumed
/// (the whole history is `timeseries.csv`).
///
/// `changes` (`KEY=VALUE`, keys from [`RESUME_SETTABLE`]) change the case from here on;
/// they are kept with the run's overrides, and the summary lists them with the time
/// they took effect.
pub fn resume(out: &Path, progress: bool, until: Option<f64>, force: bool, keep_record: bool, changes: &[String]) -> Result<RunResult> {
    if !out.is_dir() {
        bail!("`{}` is not a run's output folder", out.display());
    }
    let _hold = crate::lock::hold(out)?;
    let dir = checkpoint_folder(out)?;
    let meta_path = dir.join("master.json");
    let text = std::fs::read_to_string(&meta_path).with_context(|| format!("cannot read checkpoint `{}`", meta_path.display()))?;
    let cp: CheckpointFile = serde_json::from_str(&text).with_context(|| format!("`{}` is not a checkpoint", meta_path.display()))?;
    if cp.format != 1 {
        bail!("`{}`: checkpoint format {} is not supported", meta_path.display(), cp.format);
    }
    let now = std::fs::read_to_string(&cp.case_file)
        .with_context(|| format!("the checkpoint's case file `{}` cannot be read", cp.case_file.display()))?;
    if now != cp.case_text {
        bail!("the case file `{}` changed since the checkpoint was written: it cannot be resumed", cp.case_file.display());
    }
    let at = cp.recorder.t_hist.last().map(|b| f64::from_bits(*b)).context("the checkpoint holds no time")?;
    let mut resume_changes = cp.resume_changes.clone();
    let mut overrides = cp.overrides.clone();
    for c in changes {
        let key = c.split_once('=').map(|(k, _)| k.trim()).with_context(|| format!("--set `{c}`: expected KEY=VALUE"))?;
        if !RESUME_SETTABLE.contains(&key) {
            bail!("--set `{c}`: `{key}` cannot change on resume (it changes the state the checkpoint holds or what was written); on resume only {} can be set", RESUME_SETTABLE.map(|k| format!("`{k}`")).join(", "));
        }
        resume_changes.push(ResumeChange { at_s: at, set: c.clone() });
        overrides.push(c.clone());
    }
    let case = Case::load_with(&cp.case_file, &overrides).context("the case with the changes given on resume")?;
    if !changes.is_empty() && case.end_time <= at + 0.5 * case.coupling.dt {
        bail!("`end_time` = {} s: the checkpoint is at t = {} s, so nothing is left to run", crate::num::fmt(case.end_time), crate::num::fmt(at));
    }
    verify_checkpoint_files(out, &cp)?;
    let mut components = Vec::with_capacity(cp.components.len());
    for name in &cp.components {
        let p = dir.join(format!("{name}.state"));
        components.push((name.clone(), std::fs::read(&p).with_context(|| format!("cannot read `{}`", p.display()))?));
    }
    let opts = RunOptions { progress, checkpoint_every: cp.checkpoint_every, until, force, overwrite: false, record: keep_record };
    let restart = Restart { checkpoint: Checkpoint { master: cp.master, components }, recorder: cp.recorder, run_id: cp.run_id, resume_changes };
    execute(&case, out, &opts, Some(restart), &mut [])?.into_result()
}


/// The complete checkpoint folder of `out` (a checkpoint interrupted while being
/// renamed into place is still found under its temporary name).
fn checkpoint_folder(out: &Path) -> Result<PathBuf> {
    let dir = out.join(CHECKPOINT_DIR);
    if dir.join("master.json").is_file() {
        return Ok(dir);
    }
    let tmp = out.join(format!("{CHECKPOINT_DIR}.tmp"));
    if tmp.join("complete").is_file() {
        return Ok(tmp);
    }
    bail!("`{}` holds no checkpoint (run with --checkpoint-every or output.checkpoint_every)", out.display())
}

fn write_checkpoint(
    out: &Path,
    sim: &mut CoSimulation,
    case: &Case,
    opts: &RunOptions,
    case_text: &str,
    recorder: &RecorderState,
    run_id: &str,
    resume_changes: &[ResumeChange],
) -> Result<()> {
    let cp = sim.checkpoint().context("writing a checkpoint")?;
    let tmp = out.join(format!("{CHECKPOINT_DIR}.tmp"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).with_context(|| format!("cannot remove `{}`", tmp.display()))?;
    }
    std::fs::create_dir_all(&tmp).with_context(|| format!("cannot create `{}`", tmp.display()))?;
    for (name, bytes) in &cp.components {
        std::fs::write(tmp.join(format!("{name}.state")), bytes)?;
    }
    let (case_file, overrides) = case.source.clone().context("checkpoints need the case file's path")?;
    let meta = CheckpointFile {
        format: 1,
        case_file: std::fs::canonicalize(&case_file).unwrap_or(case_file),
        case_text: case_text.to_string(),
        overrides,
        checkpoint_every: opts.checkpoint_every,
        master: cp.master,
        components: cp.components.iter().map(|(n, _)| n.clone()).collect(),
        recorder: recorder.clone(),
        run_id: run_id.to_string(),
        resume_changes: resume_changes.to_vec(),
    };
    std::fs::write(tmp.join("master.json"), serde_json::to_vec(&meta)?)?;
    std::fs::write(tmp.join("complete"), b"")?;
    let dir = out.join(CHECKPOINT_DIR);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("cannot remove `{}`", dir.display()))?;
    }
    std::fs::rename(&tmp, &dir).with_context(|| format!("cannot move the checkpoint into `{}`", dir.display()))?;
    Ok(())
}


/// The checkpoints of a run: when they are due and how they are written (the master's
/// and components' state with the tally and the output files' lengths and hashes).
pub(super) struct Checkpoints<'a> {
    pub(super) case: &'a Case,
    pub(super) opts: &'a RunOptions,
    /// The output folder (none: a run in memory, which writes no checkpoint).
    pub(super) out: Option<&'a Path>,
    pub(super) run_id: &'a str,
    /// Every this many steps (u64::MAX: none but at `--until` or a signal).
    pub(super) every_steps: u64,
    /// The case file's text when the run started (a changed case cannot be resumed).
    pub(super) case_text: String,
    /// The settings changed on resume so far.
    pub(super) resume_changes: Vec<ResumeChange>,
}

impl<'a> Checkpoints<'a> {
    /// Finds out before the run starts that every component can be checkpointed, when
    /// checkpoints (or `--until`) are asked for.
    pub(super) fn new(case: &'a Case, opts: &'a RunOptions, out: Option<&'a Path>, run_id: &'a str, resume_changes: Vec<ResumeChange>, sim: &mut CoSimulation) -> Result<Self> {
        let every_steps = match opts.checkpoint_every.or(opts.until.map(|_| f64::INFINITY)) {
            Some(_) if out.is_none() => bail!("checkpoints (and --until) need an output folder to write them in"),
            Some(s) => {
                let (case_file, _) = case.source.as_ref().context("checkpoints need the case file's path")?;
                let why = if opts.checkpoint_every.is_some() { "checkpoints were asked for" } else { "--until stops with a checkpoint to resume from, asked for" };
                sim.checkpoint().with_context(|| format!("{why} `{}`", case_file.display()))?;
                if s.is_finite() {
                    ((s / case.coupling.dt).round() as u64).max(1)
                } else {
                    u64::MAX
                }
            }
            None => u64::MAX,
        };
        // Read always: an interrupted run checkpoints if its components can.
        let case_text = match &case.source {
            Some((p, _)) => std::fs::read_to_string(p).unwrap_or_default(),
            _ => String::new(),
        };
        Ok(Self { case, opts, out, run_id, every_steps, case_text, resume_changes })
    }

    pub(super) fn write(&self, sim: &mut CoSimulation, tally: &Tally, timeseries: Option<&CsvFile>, coupling: Option<&CsvFile>, wall: Instant) -> Result<()> {
        let (Some(out), Some(timeseries)) = (self.out, timeseries) else { bail!("a run without an output folder writes no checkpoint") };
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        let (ts_bytes, ts_hash) = timeseries.written()?;
        let (cp_bytes, cp_hash) = match coupling {
            Some(c) => c.written()?,
            None => (0, None),
        };
        let rec = RecorderState {
            t_hist: bits(&tally.t_hist),
            phi_hist: bits(&tally.phi_hist),
            max_iter: tally.max_iter,
            iter_sum: tally.iter_sum,
            nonconverged: tally.nonconverged,
            timeseries_bytes: ts_bytes,
            coupling_bytes: cp_bytes,
            wall_time_s: tally.wall_before + wall.elapsed().as_secs_f64(),
            peak_memory_mb: tally.peak_memory_mb(),
            cpu_time_s: tally.cpu_time_s(),
            timeseries_hash: ts_hash,
            coupling_hash: cp_hash,
        };
        write_checkpoint(out, sim, self.case, self.opts, &self.case_text, &rec, self.run_id, &self.resume_changes)
    }
}

