//! `slosh run`: runs a case and writes its outputs as it goes; writes checkpoints
//! at intervals and resumes from the last one.

use std::fs::{File, OpenOptions};
use std::io::{Seek, SeekFrom, Write};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use slosh_coupler::{Checkpoint, CoSimulation, MasterState, Port, Scheme, System};

use crate::build;
use crate::case::Case;
use crate::moment_plot;
use crate::plot;
use crate::record::{Column, Record};
use crate::reference::{RollHistory, WindowMaxima};

/// The columns of `timeseries.csv`, in order: the names of [`Column::ALL`].
pub const COLUMNS: [&str; Column::ALL.len()] = {
    let mut names = [""; Column::ALL.len()];
    let mut k = 0;
    while k < names.len() {
        names[k] = Column::ALL[k].name();
        k += 1;
    }
    names
};

/// The columns of `coupling.csv` (implicit schemes): one row per sub-iteration.
pub const COUPLING_COLUMNS: [&str; 3] = ["t_s", "iteration", "residual"];

/// The folder, inside the output folder, that holds the last checkpoint.
pub const CHECKPOINT_DIR: &str = "checkpoint";

/// The files and folders a run writes into its output folder (another run's files
/// are these; anything else in the folder, such as `analysis/` or a sweep's points,
/// is not a run's and is left alone).
pub const RUN_FILES: [&str; 8] =
    ["timeseries.csv", "coupling.csv", "summary.json", "roll.png", "moment.png", CHECKPOINT_DIR, "checkpoint.tmp", "vtk"];

/// Set by the SIGINT/SIGTERM handler of `slosh run`: the run stops after the step it
/// is in, writes a checkpoint (where the components can) and a summary `interrupted`.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The outcome of a run, as written to `summary.json`.
#[derive(Debug)]
pub struct RunResult {
    /// The summary.
    pub summary: serde_json::Value,
    /// The output folder (empty for a run in memory, [`run_embedded`] without one).
    pub out: PathBuf,
    /// The run was stopped by SIGINT or SIGTERM.
    pub interrupted: bool,
    /// The rows of `timeseries.csv` this run wrote, in memory ([`RunOptions::record`]);
    /// a resumed run's since it resumed.
    pub record: Option<Record>,
    /// The rows of `coupling.csv` likewise (implicit schemes).
    pub coupling: Option<Record>,
    /// Why the run stopped short, when it failed after its first step (only from
    /// [`attempt`]: the others return it as their error).
    pub failure: Option<anyhow::Error>,
}

/// How to run, beyond the case.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Show a progress bar.
    pub progress: bool,
    /// Write a checkpoint every this many seconds of simulated time.
    pub checkpoint_every: Option<f64>,
    /// Stop (with a checkpoint) once this time is reached; resume later.
    pub until: Option<f64>,
    /// Run past the soft limits of [`crate::limits`].
    pub force: bool,
    /// Clear another run's files from the output folder first (otherwise such a
    /// folder is refused).
    pub overwrite: bool,
    /// Keep the time series in memory too ([`RunResult::record`]).
    pub record: bool,
}

/// Ports read for each row; `None` where the structure lacks the variable.
struct Probes {
    /// Per column, the structure's port it is read from (none for the columns the
    /// step fills, or a variable the structure does not have).
    ports: [Option<Port>; COLUMNS.len()],
}

/// The structure's values of a row, by column (NaN where not read).
struct Readings([f64; COLUMNS.len()]);

impl Readings {
    fn get(&self, c: Column) -> f64 {
        self.0[c.index()]
    }
}

impl Probes {
    fn new(sys: &System) -> Self {
        let port = |c: Column| c.structure_variable().and_then(|v| sys.port(&v.path(build::STRUCTURE)).ok().map(|(p, _)| p));
        Self { ports: Column::ALL.map(port) }
    }
    fn read(&self, sys: &mut System) -> Result<Readings> {
        let mut v = [f64::NAN; COLUMNS.len()];
        for (k, p) in self.ports.iter().enumerate() {
            if let Some(p) = p {
                v[k] = sys.get_port(*p)?;
            }
        }
        Ok(Readings(v))
    }
}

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

/// A setting changed on `slosh run --resume DIR --set KEY=VALUE`.
#[derive(Serialize, Deserialize, Clone, Debug)]
struct ResumeChange {
    /// The simulated time the run resumed at [s].
    at_s: f64,
    /// The `KEY=VALUE` given.
    set: String,
}

/// The case keys `--set` may change on resume: they change neither the state a
/// checkpoint holds nor what has been written. `end_time` moves the end (after the
/// checkpoint); `fluid.wall_reach` keeps more (or fewer) of the 3D tank's wall particles,
/// which hold no state of their own (the solver refuses a reach below its liquid);
/// `fluid.threads` changes no result (the solver is bit-identical on any thread count).
pub const RESUME_SETTABLE: [&str; 3] = ["end_time", "fluid.wall_reach", "fluid.threads"];

/// What a resumed run starts from.
struct Restart {
    checkpoint: Checkpoint,
    recorder: RecorderState,
    run_id: String,
    resume_changes: Vec<ResumeChange>,
}

/// The run's own state: every sample of the roll (for maxima, RMS and the plot),
/// iteration counts, and how far the CSV files had been written (floats as bits).
#[derive(Serialize, Deserialize, Default, Clone)]
struct RecorderState {
    t_hist: Vec<u64>,
    phi_hist: Vec<u64>,
    max_iter: usize,
    iter_sum: u64,
    nonconverged: u64,
    timeseries_bytes: u64,
    coupling_bytes: u64,
    wall_time_s: f64,
    /// The peak resident memory of the earlier segments of a resumed run [MB].
    #[serde(default)]
    peak_memory_mb: Option<f64>,
    /// The CPU time of the run so far, all threads, earlier segments included [s].
    #[serde(default)]
    cpu_time_s: Option<f64>,
    /// FNV-1a hashes of the first `timeseries_bytes` / `coupling_bytes` of the CSV
    /// files: resume appends only to the files this checkpoint was taken beside.
    #[serde(default)]
    timeseries_hash: Option<String>,
    #[serde(default)]
    coupling_hash: Option<String>,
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
fn prefix_hash(path: &Path, len: u64) -> Result<Option<String>> {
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
fn new_run_id(case: &Case) -> String {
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

/// Another run's files in `out` (names from [`RUN_FILES`]).
pub fn run_files_in(out: &Path) -> Vec<String> {
    RUN_FILES.iter().filter(|n| out.join(n).exists()).map(|n| n.to_string()).collect()
}

/// Makes `out` a folder for a new run: refuses one that holds another run's files
/// unless `overwrite`, which removes them first.
fn claim_folder(out: &Path, overwrite: bool) -> Result<()> {
    if out.exists() && !out.is_dir() {
        bail!("the output folder `{}` is a file", out.display());
    }
    let found = run_files_in(out);
    // What a run that failed before its first step leaves (its summary alone) is
    // replaced without asking: there is nothing of it to keep.
    let failed_at_start = found == ["summary.json"]
        && std::fs::read_to_string(out.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .is_some_and(|v| v["status"] == "failed" && v["steps"] == 0);
    if !found.is_empty() {
        if !overwrite && !failed_at_start {
            bail!(
                "the output folder `{}` already holds another run's files ({}): pass --overwrite to clear them first, or choose another --out",
                out.display(),
                found.join(", ")
            );
        }
        for n in &found {
            let p = out.join(n);
            let r = if p.is_dir() { std::fs::remove_dir_all(&p) } else { std::fs::remove_file(&p) };
            r.with_context(|| format!("--overwrite: cannot remove `{}`", p.display()))?;
        }
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create output folder `{}`", out.display()))
}

/// Checks that the checkpoint belongs to the files beside it before resume appends.
fn verify_checkpoint_files(out: &Path, cp: &CheckpointFile) -> Result<()> {
    let why = "it cannot be resumed (start a new run with --overwrite)";
    if cp.run_id.is_empty() || cp.recorder.timeseries_hash.is_none() {
        bail!("the checkpoint in `{}` names no run id or file hashes (written by an older slosh): {why}", out.display());
    }
    let summary = out.join("summary.json");
    if let Ok(text) = std::fs::read_to_string(&summary) {
        let id = serde_json::from_str::<serde_json::Value>(&text).ok().and_then(|v| v["run_id"].as_str().map(str::to_string));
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

/// Runs `case`, writing into `out` (created if needed, another run's files in it
/// replaced), with the case's checkpoint interval, and keeps its [`Record`].
pub fn run(case: &Case, out: &Path, progress: bool) -> Result<RunResult> {
    run_with(case, out, &study_options(case, progress))
}

/// The options of a run that a study (sweep, identify, benchmark) makes in a folder of
/// its own: the case's checkpoint interval, the folder cleared, the record kept.
pub fn study_options(case: &Case, progress: bool) -> RunOptions {
    RunOptions { progress, checkpoint_every: case.output.checkpoint_every, overwrite: true, record: true, ..Default::default() }
}

/// Runs `case` with options.
pub fn run_with(case: &Case, out: &Path, opts: &RunOptions) -> Result<RunResult> {
    attempt(case, out, opts)?.into_result()
}

/// Runs `case` with options, and observers of the caller's besides the run's own.
pub fn run_observed(case: &Case, out: &Path, opts: &RunOptions, observers: &mut [&mut dyn Observer]) -> Result<RunResult> {
    execute(case, out, opts, None, observers)?.into_result()
}

/// Runs `case` with options and observers, into `out` or, without one, in memory alone
/// (no file is written: no CSV files, summary, plots or checkpoints), with components of
/// the caller's in the slots `slots` fills (the case builds the others): what
/// [`crate::embed::run`] calls.
pub fn run_embedded(case: &Case, out: Option<&Path>, opts: &RunOptions, slots: build::Slots, observers: &mut [&mut dyn Observer]) -> Result<RunResult> {
    execute_in(case, out, opts, None, observers, slots)
}

/// Runs `case` with options; a failure after the first step is in
/// [`RunResult::failure`], with the summary and record so far (an error is a run
/// refused or failed before its first step).
pub fn attempt(case: &Case, out: &Path, opts: &RunOptions) -> Result<RunResult> {
    execute(case, out, opts, None, &mut [])
}

impl RunResult {
    /// The result, or the run's failure as an error.
    pub fn into_result(mut self) -> Result<Self> {
        match self.failure.take() {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }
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

/// The process's CPU time so far, user and system, all threads [s] (`getrusage`).
pub fn cpu_time_s() -> Option<f64> {
    let mut u = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a whole `rusage` into the pointer it is given.
    let rc = unsafe { libc::getrusage(libc::RUSAGE_SELF, u.as_mut_ptr()) };
    if rc != 0 {
        return None;
    }
    // SAFETY: initialised by the successful call (and zeroed before it).
    let u = unsafe { u.assume_init() };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Some(s(u.ru_utime) + s(u.ru_stime))
}

/// The larger of two optional figures.
fn max_of(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// The process's peak resident memory so far [MB] (`VmHWM` of `/proc/self/status`;
/// `None` where there is no such file). A resumed run's summary takes the larger of this
/// and its earlier segments' peak, kept in the checkpoint.
pub fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some((kb / 1024.0 * 10.0).round() / 10.0)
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

/// A buffered writer that hands the file whole lines only: a run that crashes or is
/// killed leaves its CSV files ending at the end of a row, never inside one (a torn row
/// that a reader would take for data). Up to [`WholeLines::CAPACITY`] bytes are kept; a
/// flush writes every complete line.
pub struct WholeLines {
    file: File,
    buf: Vec<u8>,
}

impl WholeLines {
    /// Bytes kept before the complete lines among them are written.
    pub const CAPACITY: usize = 1 << 16;

    /// Buffers writes to `file`.
    pub fn new(file: File) -> Self {
        Self { file, buf: Vec::with_capacity(Self::CAPACITY) }
    }

    /// Writes the complete lines buffered, in one `write_all`.
    fn write_lines(&mut self) -> std::io::Result<()> {
        if let Some(end) = self.buf.iter().rposition(|b| *b == b'\n') {
            self.file.write_all(&self.buf[..=end])?;
            self.buf.drain(..=end);
        }
        Ok(())
    }
}

impl Write for WholeLines {
    fn write(&mut self, data: &[u8]) -> std::io::Result<usize> {
        self.buf.extend_from_slice(data);
        if self.buf.len() >= Self::CAPACITY {
            self.write_lines()?;
        }
        Ok(data.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.write_lines()?;
        self.file.flush()
    }
}

impl Drop for WholeLines {
    fn drop(&mut self) {
        let _ = self.write_lines();
    }
}

/// Opens a CSV output: new with its header, or, on resume, cut back to `bytes`.
fn open_csv(path: &Path, header: &[&str], resume_at: Option<u64>) -> Result<csv::Writer<WholeLines>> {
    match resume_at {
        None => {
            let f = File::create(path).with_context(|| format!("cannot create `{}`", path.display()))?;
            let mut w = csv::Writer::from_writer(WholeLines::new(f));
            w.write_record(header)?;
            Ok(w)
        }
        Some(len) => {
            let mut f = OpenOptions::new().write(true).open(path).with_context(|| format!("cannot reopen `{}`", path.display()))?;
            let have = f.metadata()?.len();
            if have < len {
                bail!("`{}` is shorter ({have} bytes) than at the checkpoint ({len} bytes)", path.display());
            }
            f.set_len(len)?;
            f.seek(SeekFrom::End(0))?;
            Ok(csv::Writer::from_writer(WholeLines::new(f)))
        }
    }
}

/// Seconds between progress lines when stderr is not a terminal
/// (`SLOSH_PROGRESS_SECONDS`, 5 by default).
fn progress_interval() -> f64 {
    std::env::var("SLOSH_PROGRESS_SECONDS").ok().and_then(|s| s.parse::<f64>().ok()).filter(|s| *s >= 0.0).unwrap_or(5.0)
}

/// Writes `summary.json` whole or not at all (a temporary file renamed over it).
fn write_summary(out: &Path, summary: &serde_json::Value) -> Result<()> {
    let summary_path = out.join("summary.json");
    let tmp = out.join("summary.json.tmp");
    std::fs::write(&tmp, serde_json::to_string_pretty(summary)? + "\n").with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, &summary_path).with_context(|| format!("cannot write `{}`", summary_path.display()))
}

/// The roll history's check of `--until`: a finite time after `from`.
fn check_until(until: Option<f64>, from: f64) -> Result<()> {
    if let Some(u) = until {
        if !u.is_finite() || u <= from {
            bail!("--until {}: must be a finite time after {} s, where the run starts", crate::num::fmt(u), crate::num::fmt(from));
        }
    }
    Ok(())
}

/// One step of a run as the loop hands it to its [`Observer`]s (index 0 is the initial
/// state of a new run).
#[derive(Debug)]
pub struct Step<'a> {
    /// The coupling step's index (0: the start).
    pub index: u64,
    /// The time at its end [s].
    pub t: f64,
    /// Its row of `timeseries.csv` ([`COLUMNS`]; NaN where a value is missing), on the
    /// steps that write one (every `output.every` steps, the last and the first).
    pub row: Option<&'a [f64; COLUMNS.len()]>,
    /// The implicit coupling's residual after each sub-iteration (empty otherwise).
    pub residual_history: &'a [f64],
    /// A checkpoint is taken after this step: files must be complete on disk.
    pub checkpoint: bool,
}

/// The end of a run as its [`Observer`]s see it.
#[derive(Debug)]
pub struct Finish<'a> {
    /// The summary (as written to `summary.json`).
    pub summary: &'a serde_json::Value,
    /// Every step's time [s] since the run's start (a resumed run's whole history).
    pub t: &'a [f64],
    /// Every step's roll angle [deg], likewise.
    pub phi_deg: &'a [f64],
    /// The case's measured roll, when it names one.
    pub reference: Option<&'a RollHistory>,
}

/// What is fed the steps of a run and its end: the files a run writes (the CSV files,
/// the summary, the plots), its in-memory [`Record`], or a caller's own.
pub trait Observer {
    /// Takes one step; an error stops the run.
    fn on_step(&mut self, step: &Step) -> Result<()>;
    /// Takes the run's end.
    fn on_finish(&mut self, end: &Finish) -> Result<()>;
}

/// `timeseries.csv` (or `coupling.csv`): a CSV file of rows, appended to on resume.
struct CsvFile {
    path: PathBuf,
    w: csv::Writer<WholeLines>,
    /// Flushed twice a second, so that a run can be watched (`timeseries.csv` only).
    watched: bool,
    last_flush: Instant,
}

impl CsvFile {
    fn open(path: PathBuf, header: &[&str], resume_at: Option<u64>, watched: bool) -> Result<Self> {
        let w = open_csv(&path, header, resume_at)?;
        Ok(Self { path, w, watched, last_flush: Instant::now() })
    }
    fn write(&mut self, row: &[f64]) -> Result<()> {
        self.w.write_record(row.iter().map(|x| if x.is_nan() { String::new() } else { crate::num::fmt(*x) }))?;
        Ok(())
    }
    /// Its length on disk and the hash of it (as a checkpoint records them).
    fn written(&self) -> Result<(u64, Option<String>)> {
        let len = std::fs::metadata(&self.path).with_context(|| format!("cannot read `{}`", self.path.display()))?.len();
        Ok((len, prefix_hash(&self.path, len)?))
    }
}

/// The observer that writes `timeseries.csv`.
struct TimeseriesCsv(CsvFile);

impl Observer for TimeseriesCsv {
    fn on_step(&mut self, step: &Step) -> Result<()> {
        let f = &mut self.0;
        if let Some(row) = step.row {
            f.write(row)?;
        }
        if f.watched && f.last_flush.elapsed().as_secs_f64() > 0.5 {
            f.w.flush()?;
            f.last_flush = Instant::now();
        }
        if step.checkpoint {
            f.w.flush()?;
        }
        Ok(())
    }
    fn on_finish(&mut self, _: &Finish) -> Result<()> {
        Ok(self.0.w.flush()?)
    }
}

/// The observer that writes `coupling.csv` (implicit schemes).
struct CouplingCsv(CsvFile);

impl Observer for CouplingCsv {
    fn on_step(&mut self, step: &Step) -> Result<()> {
        for (k, r) in step.residual_history.iter().enumerate() {
            self.0.w.write_record([crate::num::fmt(step.t), format!("{}", k + 1), crate::num::fmt(*r)])?;
        }
        if step.checkpoint {
            self.0.w.flush()?;
        }
        Ok(())
    }
    fn on_finish(&mut self, _: &Finish) -> Result<()> {
        Ok(self.0.w.flush()?)
    }
}

/// The observer that keeps the run's [`Record`] in memory (`timeseries.csv`'s rows
/// and `coupling.csv`'s).
struct Recording {
    timeseries: Record,
    coupling: Option<Record>,
}

impl Observer for Recording {
    fn on_step(&mut self, step: &Step) -> Result<()> {
        if let Some(row) = step.row {
            self.timeseries.push(row);
        }
        if let Some(c) = self.coupling.as_mut() {
            for (k, r) in step.residual_history.iter().enumerate() {
                c.push(&[step.t, (k + 1) as f64, *r]);
            }
        }
        Ok(())
    }
    fn on_finish(&mut self, _: &Finish) -> Result<()> {
        Ok(())
    }
}

/// The observer that writes `summary.json`.
struct SummaryFile(PathBuf);

impl Observer for SummaryFile {
    fn on_step(&mut self, _: &Step) -> Result<()> {
        Ok(())
    }
    fn on_finish(&mut self, end: &Finish) -> Result<()> {
        write_summary(&self.0, end.summary)
    }
}

/// The observer that draws `roll.png`: the whole roll history with the measured one.
struct RollPlot<'c> {
    case: &'c Case,
    out: PathBuf,
}

impl Observer for RollPlot<'_> {
    fn on_step(&mut self, _: &Step) -> Result<()> {
        Ok(())
    }
    fn on_finish(&mut self, end: &Finish) -> Result<()> {
        if end.t.len() > 1 {
            let case = self.case;
            let label = case.reference.as_ref().map(|r| r.label.clone().unwrap_or_else(|| format!("measured ({})", r.column)));
            let refs = end.reference.map(|r| (label.unwrap_or_default(), r));
            let name = plot::run_label(case);
            plot::roll(&self.out.join("roll.png"), &case.name, &[(name.as_str(), end.t, end.phi_deg)], refs).context("drawing roll.png")?;
        }
        Ok(())
    }
}

/// The observer that draws `moment.png`: the liquid's moment of every row. A resumed
/// run has only its rows since it resumed, so it draws its whole history from
/// `timeseries.csv` instead.
struct MomentPlot<'c> {
    case: &'c Case,
    out: PathBuf,
    /// The rows' (t, Q_fluid), or None to read `timeseries.csv` at the end (resumed).
    rows: Option<(Vec<f64>, Vec<f64>)>,
}

impl Observer for MomentPlot<'_> {
    fn on_step(&mut self, step: &Step) -> Result<()> {
        if let (Some((t, q)), Some(row)) = (self.rows.as_mut(), step.row) {
            t.push(row[0]);
            q.push(row[5]);
        }
        Ok(())
    }
    fn on_finish(&mut self, end: &Finish) -> Result<()> {
        if end.t.len() > 1 {
            let (t, q) = match self.rows.take() {
                Some(rows) => rows,
                None => {
                    let mut c = crate::record::read_columns(&self.out.join("timeseries.csv"), &[Column::Time.name(), Column::QFluid.name()])?;
                    let q = c.pop().unwrap_or_default();
                    (c.pop().unwrap_or_default(), q)
                }
            };
            let title = format!("{}: moment of the liquid on the tank ({})", self.case.name, plot::run_label(self.case));
            moment_plot::moment(&self.out.join("moment.png"), &title, &t, &q).context("drawing moment.png")?;
        }
        Ok(())
    }
}

/// The observer that shows progress: a bar on a terminal, a line every few seconds
/// in a log.
struct Progress {
    bar: ProgressBar,
    line_every: Option<f64>,
    last_line: Instant,
    wall: Instant,
    t_first: f64,
    n_steps: u64,
    start: f64,
    end: f64,
}

impl Progress {
    fn new(show: bool, case: &Case, t_first: f64, wall: Instant) -> Self {
        let n_steps = case.n_steps();
        let terminal = std::io::stderr().is_terminal();
        let bar = if show && terminal { ProgressBar::new(n_steps) } else { ProgressBar::hidden() };
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {msg} [{elapsed_precise} < {eta_precise}]")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        // Without a terminal (a log), a line every few seconds instead of the bar.
        let line_every = if show && !terminal { Some(progress_interval()) } else { None };
        Self { bar, line_every, last_line: Instant::now(), wall, t_first, n_steps, start: case.start_time, end: case.end_time }
    }
}

impl Observer for Progress {
    fn on_step(&mut self, step: &Step) -> Result<()> {
        let (i, n) = (step.index, self.n_steps);
        if i == 0 || !(i % 50 == 0 || i == n) {
            return Ok(());
        }
        self.bar.set_position(i);
        let el = self.wall.elapsed().as_secs_f64().max(1e-9);
        let rate = (step.t - self.t_first) / el;
        self.bar.set_message(format!("t = {:.3} s, {:.2} s/s", step.t, rate));
        if let Some(iv) = self.line_every {
            if self.last_line.elapsed().as_secs_f64() >= iv && i < n {
                let left = (self.end - step.t) / rate.max(1e-12);
                eprintln!(
                    "t = {:.3} s of {} s ({:.0}%), {:.3} s/s, ETA {}",
                    step.t,
                    crate::num::fmt(self.end),
                    100.0 * (step.t - self.start) / (self.end - self.start),
                    rate,
                    crate::limits::duration(left)
                );
                self.last_line = Instant::now();
            }
        }
        Ok(())
    }
    fn on_finish(&mut self, _: &Finish) -> Result<()> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

/// When the settling began and when its last progress line was printed, and the
/// line interval (none: on a terminal, a line rewritten in place).
static SETTLING: std::sync::Mutex<Option<(Instant, Instant, Option<f64>)>> = std::sync::Mutex::new(None);

/// Prints how the SPH liquid's settling goes, as the run prints its steps: a line every
/// [`progress_interval`] seconds in a log, a line kept up to date on a terminal.
fn settle_progress(done: f64, total: f64) {
    let mut s = SETTLING.lock().unwrap_or_else(|e| e.into_inner());
    let now = Instant::now();
    let (t0, last, every) = s.get_or_insert_with(|| {
        let every = if std::io::stderr().is_terminal() { None } else { Some(progress_interval()) };
        (now, now, every)
    });
    let finished = done >= total - 1e-12;
    let due = now.duration_since(*last).as_secs_f64() >= every.unwrap_or(0.2);
    if !(due || finished && every.is_none()) || done <= 0.0 {
        return;
    }
    *last = now;
    let el = now.duration_since(*t0).as_secs_f64().max(1e-9);
    let rate = done / el;
    let line = format!(
        "settling: {:.3} s of {} s ({:.0}%), {:.3} s/s, ETA {}",
        done,
        crate::num::fmt(total),
        100.0 * done / total,
        rate,
        crate::limits::duration((total - done) / rate.max(1e-12))
    );
    match every {
        Some(_) if !finished => crate::eprintln!("{line}"),
        Some(_) => {}
        None => crate::eprint!("\r{line}{}", if finished { "\n" } else { "" }),
    }
}

/// Shows the settling's progress while it lives (when the run shows its progress).
struct SettlingShown;

impl SettlingShown {
    fn new(show: bool) -> Option<Self> {
        show.then(|| {
            *SETTLING.lock().unwrap_or_else(|e| e.into_inner()) = None;
            slosh_fluid::set_settle_progress(Some(settle_progress));
            SettlingShown
        })
    }
}

impl Drop for SettlingShown {
    fn drop(&mut self) {
        slosh_fluid::set_settle_progress(None);
    }
}

/// The run's own figures, kept as it goes (and in its checkpoints): every step's roll
/// (for the maxima, the RMS difference from the measured roll and the plot) and the
/// coupling's iteration counts.
#[derive(Default)]
struct Tally {
    maxima: WindowMaxima,
    sq: f64,
    nsq: u64,
    rms_window: (f64, f64),
    t_hist: Vec<f64>,
    phi_hist: Vec<f64>,
    max_iter: usize,
    iter_sum: u64,
    nonconverged: u64,
    wall_before: f64,
    peak_before: Option<f64>,
    cpu_before: Option<f64>,
    resumed: bool,
}

impl Tally {
    fn new() -> Self {
        Self { rms_window: (f64::NAN, f64::NAN), max_iter: 1, ..Default::default() }
    }

    /// Takes one step's roll.
    fn take(&mut self, t: f64, phi_deg: f64, reference: Option<&RollHistory>) {
        self.maxima.push(t, phi_deg);
        if let Some(r) = reference {
            if t <= 30.0 + 1e-9 {
                if let Some(p) = r.at(t) {
                    self.sq += (phi_deg - p).powi(2);
                    self.nsq += 1;
                    if self.rms_window.0.is_nan() {
                        self.rms_window.0 = t;
                    }
                    self.rms_window.1 = t;
                }
            }
        }
        self.t_hist.push(t);
        self.phi_hist.push(phi_deg);
    }

    /// Replays a checkpoint's samples so maxima and RMS accumulate exactly as in one run.
    fn restore(&mut self, r: &RecorderState, reference: Option<&RollHistory>) {
        for (t, p) in r.t_hist.iter().zip(&r.phi_hist) {
            self.take(f64::from_bits(*t), f64::from_bits(*p), reference);
        }
        self.max_iter = r.max_iter;
        self.iter_sum = r.iter_sum;
        self.nonconverged = r.nonconverged;
        self.wall_before = r.wall_time_s;
        self.peak_before = r.peak_memory_mb;
        self.cpu_before = r.cpu_time_s;
        self.resumed = true;
    }

    /// The run's peak memory over its segments so far [MB].
    fn peak_memory_mb(&self) -> Option<f64> {
        max_of(self.peak_before, peak_memory_mb())
    }

    /// The run's CPU time over its segments so far [s] (`None` when a segment's is unknown).
    fn cpu_time_s(&self) -> Option<f64> {
        let now = cpu_time_s()?;
        if self.resumed {
            Some(self.cpu_before? + now)
        } else {
            Some(now)
        }
    }

    /// Counts one step's iterations; warns at the first that did not converge.
    fn count(&mut self, rep: &slosh_coupler::StepReport, dt: f64) {
        self.max_iter = self.max_iter.max(rep.iterations);
        self.iter_sum += rep.iterations as u64;
        if !rep.converged {
            if self.nonconverged == 0 {
                eprintln!(
                    "warning: the implicit coupling did not converge at t = {} s ({} iterations, residual {:.3e}); \
                     going on (on_nonconvergence = warn)",
                    rep.time - dt,
                    rep.iterations,
                    rep.residual
                );
            }
            self.nonconverged += 1;
        }
    }
}

/// A row of `timeseries.csv` from the structure's probes `v` and the step's figures
/// (a missing moment is 0: no liquid).
fn row(t: f64, v: &Readings, iters: usize, res: f64, work: f64, converged: bool) -> [f64; COLUMNS.len()] {
    Column::ALL.map(|c| match c {
        Column::Time => t,
        Column::QFluid if v.get(c).is_nan() => 0.0,
        Column::Iterations => iters as f64,
        Column::Residual => res,
        Column::WorkInterface => work,
        Column::Converged => {
            if converged {
                1.0
            } else {
                0.0
            }
        }
        _ => v.get(c),
    })
}

/// How a run ended.
#[derive(Default)]
struct Ending {
    failure: Option<anyhow::Error>,
    stopped_early: bool,
    interrupted: bool,
    checkpoint_note: Option<String>,
}

/// The checkpoints of a run: when they are due and how they are written (the master's
/// and components' state with the tally and the output files' lengths and hashes).
struct Checkpoints<'a> {
    case: &'a Case,
    opts: &'a RunOptions,
    /// The output folder (none: a run in memory, which writes no checkpoint).
    out: Option<&'a Path>,
    run_id: &'a str,
    /// Every this many steps (u64::MAX: none but at `--until` or a signal).
    every_steps: u64,
    /// The case file's text when the run started (a changed case cannot be resumed).
    case_text: String,
    /// The settings changed on resume so far.
    resume_changes: Vec<ResumeChange>,
}

impl<'a> Checkpoints<'a> {
    /// Finds out before the run starts that every component can be checkpointed, when
    /// checkpoints (or `--until`) are asked for.
    fn new(case: &'a Case, opts: &'a RunOptions, out: Option<&'a Path>, run_id: &'a str, resume_changes: Vec<ResumeChange>, sim: &mut CoSimulation) -> Result<Self> {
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

    fn write(&self, sim: &mut CoSimulation, tally: &Tally, timeseries: Option<&CsvFile>, coupling: Option<&CsvFile>, wall: Instant) -> Result<()> {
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

/// The observers of a run: the files it writes, its record when asked for, the
/// caller's own.
struct Observers<'a> {
    timeseries: Option<TimeseriesCsv>,
    coupling: Option<CouplingCsv>,
    others: Vec<Box<dyn Observer + 'a>>,
    /// The record and the caller's observers.
    borrowed: Vec<&'a mut dyn Observer>,
}

impl Observers<'_> {
    /// Calls `f` on every observer in turn, stopping at the first error.
    fn each(&mut self, mut f: impl FnMut(&mut dyn Observer) -> Result<()>) -> Result<()> {
        if let Some(t) = self.timeseries.as_mut() {
            f(t)?;
        }
        if let Some(c) = self.coupling.as_mut() {
            f(c)?;
        }
        for o in &mut self.others {
            f(o.as_mut())?;
        }
        for o in self.borrowed.iter_mut() {
            f(&mut **o)?;
        }
        Ok(())
    }
    fn on_step(&mut self, step: &Step) -> Result<()> {
        self.each(|o| o.on_step(step))
    }
    fn on_finish(&mut self, end: &Finish) -> Result<()> {
        self.each(|o| o.on_finish(end))
    }
}

/// The checks and the output folder of a run, before anything is built.
fn prepare(case: &Case, out: Option<&Path>, opts: &RunOptions, resuming: bool) -> Result<()> {
    if !resuming {
        check_until(opts.until, case.start_time)?;
    }
    // What cannot fit is refused before anything is written.
    crate::limits::estimate(case, opts.until).enforce(opts.force)?;
    crate::case::check_tables(case)?;
    if let (false, Some(out)) = (resuming, out) {
        claim_folder(out, opts.overwrite)?;
    }
    Ok(())
}

/// Builds and initialises the co-simulation and reads the measured roll; a failure
/// leaves a summary.json saying so.
fn start(case: &Case, out: Option<&Path>, run_id: &str, wall: Instant, slots: build::Slots) -> Result<(CoSimulation, Option<RollHistory>)> {
    let started = (|| -> Result<(CoSimulation, Option<RollHistory>)> {
        let mut sim = build::cosimulation_with(case, out, slots)?;
        for note in build::input_derivative_notes(case, &sim) {
            eprintln!("{note}");
        }
        sim.initialize()?;
        let reference = case.reference.as_ref().map(|r| RollHistory::load(case, r)).transpose()?;
        Ok((sim, reference))
    })();
    started.or_else(|e| {
        let summary = serde_json::json!({
            "case": case.name,
            "description": case.description,
            "run_id": run_id,
            "status": "failed",
            "end_time_s": case.start_time,
            "steps": 0,
            "error": format!("{e:#}"),
            "wall_time_s": wall.elapsed().as_secs_f64(),
        });
        let Some(out) = out else { return Err(e.context("the run failed before its first step")) };
        write_summary(out, &summary)?;
        Err(e.context(format!("the run failed before its first step (summary in `{}`)", out.display())))
    })
}

/// Steps the co-simulation from `first_step` to the case's end (or a stop), feeding
/// every step to the observers and writing the checkpoints due.
fn step_loop(
    case: &Case,
    opts: &RunOptions,
    sim: &mut CoSimulation,
    probes: &Probes,
    reference: Option<&RollHistory>,
    tally: &mut Tally,
    observers: &mut Observers,
    checkpoints: &Checkpoints,
    first_step: u64,
    wall: Instant,
) -> Result<Ending> {
    let n_steps = case.n_steps();
    let mut end = Ending::default();
    for step in first_step..=n_steps {
        let rep = match sim.step() {
            Ok(rep) => rep,
            Err(e) => {
                end.failure = Some(anyhow::Error::new(e).context(format!("run stopped at t = {} s", sim.time())));
                break;
            }
        };
        tally.count(&rep, case.coupling.dt);
        let v = probes.read(sim.system_mut())?;
        if !v.get(Column::Phi).is_finite() {
            end.failure = Some(anyhow::anyhow!("the roll angle became non-finite at t = {} s", rep.time));
            break;
        }
        tally.take(rep.time, v.get(Column::Phi).to_degrees(), reference);
        let signalled = INTERRUPTED.load(Ordering::SeqCst) && step < n_steps;
        let stop = opts.until.is_some_and(|u| rep.time >= u - 1e-9 * case.coupling.dt) && step < n_steps;
        let due = (step % checkpoints.every_steps == 0 && step < n_steps) || stop || signalled;
        let written = (step % case.output.every as u64 == 0 || step == n_steps).then(|| row(rep.time, &v, rep.iterations, rep.residual, rep.interface_work, rep.converged));
        observers.on_step(&Step { index: step, t: rep.time, row: written.as_ref(), residual_history: &rep.residual_history, checkpoint: due })?;
        if due {
            let coupling = observers.coupling.as_ref().map(|c| &c.0);
            match checkpoints.write(sim, tally, observers.timeseries.as_ref().map(|t| &t.0), coupling, wall) {
                Ok(()) => {}
                // An interrupted run checkpoints where it can; it says so when not.
                Err(e) if signalled => end.checkpoint_note = Some(format!("no checkpoint: {e:#}")),
                Err(e) => return Err(e),
            }
        }
        if signalled {
            end.interrupted = true;
            break;
        }
        if stop {
            end.stopped_early = true;
            break;
        }
    }
    Ok(end)
}

/// The run's summary (`summary.json`).
fn summary_of(case: &Case, sim: &mut CoSimulation, probes: &Probes, reference: Option<&RollHistory>, tally: &Tally, end: &Ending, run_id: &str, resumed_at: Option<u64>, wall: Instant) -> serde_json::Value {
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

fn execute(case: &Case, out: &Path, opts: &RunOptions, restart: Option<Restart>, extra: &mut [&mut dyn Observer]) -> Result<RunResult> {
    execute_in(case, Some(out), opts, restart, extra, build::Slots::default())
}

fn execute_in(case: &Case, out: Option<&Path>, opts: &RunOptions, restart: Option<Restart>, extra: &mut [&mut dyn Observer], slots: build::Slots) -> Result<RunResult> {
    // The folder is this run's alone, from before anything is written until the end.
    let _hold = match out {
        Some(o) => Some(crate::lock::hold(o)?),
        None => None,
    };
    let resuming = restart.is_some();
    // The stopped segment's own summary (written after its checkpoint) may hold a higher
    // peak than the checkpoint recorded: the resumed run's peak covers it too.
    let stopped_peak = match (&restart, out) {
        (Some(r), Some(o)) => std::fs::read_to_string(o.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .filter(|v| v["run_id"].as_str() == Some(r.run_id.as_str()))
            .and_then(|v| v["peak_memory_mb"].as_f64()),
        _ => None,
    };
    prepare(case, out, opts, resuming)?;
    let wall = Instant::now();
    let run_id = restart.as_ref().map(|r| r.run_id.clone()).unwrap_or_else(|| new_run_id(case));
    let resume_changes = restart.as_ref().map(|r| r.resume_changes.clone()).unwrap_or_default();
    let (restart, resume_rec) = match restart {
        Some(r) => (Some(r.checkpoint), Some(r.recorder)),
        None => (None, None),
    };
    // A failure from here on (building the components, reading the tables and the
    // reference, initialising) leaves a summary.json saying so.
    let shown = SettlingShown::new(opts.progress);
    let (mut sim, reference) = start(case, out, &run_id, wall, slots)?;
    drop(shown);
    let reference = reference.as_ref();
    let implicit = matches!(sim.scheme(), Scheme::Implicit(_));
    // Checkpoints: every component must serialise; find out before the run starts.
    let checkpoints = Checkpoints::new(case, opts, out, &run_id, resume_changes, &mut sim)?;
    if let Some(cp) = &restart {
        sim.restore_checkpoint(cp).context("restoring the checkpoint")?;
        check_until(opts.until, sim.time())?;
    }
    let first_step = sim.step_index() + 1;

    let timeseries = out.map(|o| CsvFile::open(o.join("timeseries.csv"), &COLUMNS, resume_rec.as_ref().map(|r| r.timeseries_bytes), true)).transpose()?;
    let coupling = match out {
        Some(o) if implicit => Some(CouplingCsv(CsvFile::open(o.join("coupling.csv"), &COUPLING_COLUMNS, resume_rec.as_ref().map(|r| r.coupling_bytes), false)?)),
        _ => None,
    };
    let probes = Probes::new(sim.system());
    let mut others: Vec<Box<dyn Observer>> = vec![Box::new(Progress::new(opts.progress, case, sim.time(), wall))];
    // In memory (no folder), the files' observers are left out.
    if let Some(out) = out {
        others.push(Box::new(SummaryFile(out.to_path_buf())));
    }
    if let (Some(out), true) = (out, case.output.plot) {
        others.push(Box::new(RollPlot { case, out: out.to_path_buf() }));
        if case.fluid.is_some() {
            let rows = if resuming { None } else { Some((Vec::new(), Vec::new())) };
            others.push(Box::new(MomentPlot { case, out: out.to_path_buf(), rows }));
        }
    }
    let mut recording = opts.record.then(|| Recording { timeseries: Record::new(&COLUMNS), coupling: implicit.then(|| Record::new(&COUPLING_COLUMNS)) });
    let mut borrowed: Vec<&mut dyn Observer> = Vec::new();
    if let Some(r) = recording.as_mut() {
        borrowed.push(r);
    }
    for o in extra.iter_mut() {
        borrowed.push(&mut **o);
    }
    let mut observers = Observers { timeseries: timeseries.map(TimeseriesCsv), coupling, others, borrowed };

    let mut tally = Tally::new();
    match &resume_rec {
        Some(r) => {
            tally.restore(r, reference);
            tally.peak_before = max_of(tally.peak_before, stopped_peak);
        }
        None => {
            let v0 = probes.read(sim.system_mut())?;
            tally.take(case.start_time, v0.get(Column::Phi).to_degrees(), reference);
            let w0 = if sim.interface_work().is_nan() { f64::NAN } else { 0.0 };
            let r0 = row(case.start_time, &v0, 0, 0.0, w0, true);
            observers.on_step(&Step { index: 0, t: case.start_time, row: Some(&r0), residual_history: &[], checkpoint: false })?;
        }
    }
    let end = step_loop(case, opts, &mut sim, &probes, reference, &mut tally, &mut observers, &checkpoints, first_step, wall)?;
    let mut summary = summary_of(case, &mut sim, &probes, reference, &tally, &end, &run_id, resuming.then_some(first_step - 1), wall);
    if !checkpoints.resume_changes.is_empty() {
        summary["resume_changes"] = serde_json::json!(checkpoints.resume_changes);
    }
    observers.on_finish(&Finish { summary: &summary, t: &tally.t_hist, phi_deg: &tally.phi_hist, reference })?;
    drop(observers);
    let failure = match out {
        Some(out) => end.failure.map(|e| e.context(format!("outputs so far are in `{}`", out.display()))),
        None => end.failure,
    };
    let _ = std::io::stdout().flush();
    let (record, coupling) = match recording {
        Some(r) => (Some(r.timeseries), r.coupling),
        None => (None, None),
    };
    Ok(RunResult { summary, out: out.map(Path::to_path_buf).unwrap_or_default(), interrupted: end.interrupted, record, coupling, failure })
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
