//! `slosh run`: runs a case and writes its outputs as it goes; writes checkpoints
//! at intervals and resumes from the last one.
//!
//! The loop and what it keeps are here; the checkpoints in [`checkpoint`], the files,
//! plots and progress it feeds each step to in [`observers`], the summary in [`summary`].

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use slosh_coupler::{CoSimulation, Port, Scheme, System};

use crate::build;
use crate::case::Case;
use crate::record::{Column, Record};
use crate::reference::{RollHistory, WindowMaxima};

mod checkpoint;
mod observers;
mod summary;

pub use checkpoint::{resume, RESUME_SETTABLE};
pub use checkpoint::ResumeChange;
pub use observers::{Finish, Observer, Step, WholeLines};
pub use summary::{CheckpointNote, CouplingSummary, InterfaceWork, Particles, PhaseLags, ReferenceSummary, RmsError, Status, Summary, WindowedMax};

use checkpoint::{new_run_id, Checkpoints, RecorderState, Restart};
use observers::{CouplingCsv, CsvFile, MomentPlot, Observers, Progress, Recording, RollPlot, SettlingShown, SummaryFile, TimeseriesCsv};
use summary::{summary_of, write_summary};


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
    pub summary: Summary,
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
        && Summary::in_folder(out).is_some_and(|s| s.status == Status::Failed && s.steps == 0);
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


/// The roll history's check of `--until`: a finite time after `from`.
fn check_until(until: Option<f64>, from: f64) -> Result<()> {
    if let Some(u) = until {
        if !u.is_finite() || u <= from {
            bail!("--until {}: must be a finite time after {} s, where the run starts", crate::num::fmt(u), crate::num::fmt(from));
        }
    }
    Ok(())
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
        let summary = Summary::failed_at_start(case, run_id, format!("{e:#}"), wall.elapsed().as_secs_f64());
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
        (Some(r), Some(o)) => Summary::in_folder(o).filter(|s| s.run_id == r.run_id).and_then(|s| s.peak_memory_mb.flatten()),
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
    summary.resume_changes = checkpoints.resume_changes.clone();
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

