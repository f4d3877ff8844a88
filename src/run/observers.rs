//! What a run's loop feeds its steps and its end to: the CSV files, the summary, the
//! plots, the progress lines, the in-memory record, and a caller's own observers.

use std::fs::{File, OpenOptions};
use std::io::IsTerminal;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};

use super::checkpoint::prefix_hash;
use super::summary::write_summary;
use super::{Summary, COLUMNS};
use crate::case::Case;
use crate::moment_plot;
use crate::plot;
use crate::record::{Column, Record};
use crate::reference::RollHistory;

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
    pub summary: &'a Summary,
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
pub(super) struct CsvFile {
    path: PathBuf,
    w: csv::Writer<WholeLines>,
    /// Flushed twice a second, so that a run can be watched (`timeseries.csv` only).
    watched: bool,
    last_flush: Instant,
}

impl CsvFile {
    pub(super) fn open(path: PathBuf, header: &[&str], resume_at: Option<u64>, watched: bool) -> Result<Self> {
        let w = open_csv(&path, header, resume_at)?;
        Ok(Self { path, w, watched, last_flush: Instant::now() })
    }
    fn write(&mut self, row: &[f64]) -> Result<()> {
        self.w.write_record(row.iter().map(|x| if x.is_nan() { String::new() } else { crate::num::fmt(*x) }))?;
        Ok(())
    }
    /// Its length on disk and the hash of it (as a checkpoint records them).
    pub(super) fn written(&self) -> Result<(u64, Option<String>)> {
        let len = std::fs::metadata(&self.path).with_context(|| format!("cannot read `{}`", self.path.display()))?.len();
        Ok((len, prefix_hash(&self.path, len)?))
    }
}

/// The observer that writes `timeseries.csv`.
pub(super) struct TimeseriesCsv(pub(super) CsvFile);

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
pub(super) struct CouplingCsv(pub(super) CsvFile);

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
pub(super) struct Recording {
    pub(super) timeseries: Record,
    pub(super) coupling: Option<Record>,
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
pub(super) struct SummaryFile(pub(super) PathBuf);

impl Observer for SummaryFile {
    fn on_step(&mut self, _: &Step) -> Result<()> {
        Ok(())
    }
    fn on_finish(&mut self, end: &Finish) -> Result<()> {
        write_summary(&self.0, end.summary)
    }
}

/// The observer that draws `roll.png`: the whole roll history with the measured one.
pub(super) struct RollPlot<'c> {
    pub(super) case: &'c Case,
    pub(super) out: PathBuf,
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
pub(super) struct MomentPlot<'c> {
    pub(super) case: &'c Case,
    pub(super) out: PathBuf,
    /// The rows' (t, Q_fluid), or None to read `timeseries.csv` at the end (resumed).
    pub(super) rows: Option<(Vec<f64>, Vec<f64>)>,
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
pub(super) struct Progress {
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
    pub(super) fn new(show: bool, case: &Case, t_first: f64, wall: Instant) -> Self {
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
pub(super) struct SettlingShown;

impl SettlingShown {
    pub(super) fn new(show: bool) -> Option<Self> {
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


/// The observers of a run: the files it writes, its record when asked for, the
/// caller's own.
pub(super) struct Observers<'a> {
    pub(super) timeseries: Option<TimeseriesCsv>,
    pub(super) coupling: Option<CouplingCsv>,
    pub(super) others: Vec<Box<dyn Observer + 'a>>,
    /// The record and the caller's observers.
    pub(super) borrowed: Vec<&'a mut dyn Observer>,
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
    pub(super) fn on_step(&mut self, step: &Step) -> Result<()> {
        self.each(|o| o.on_step(step))
    }
    pub(super) fn on_finish(&mut self, end: &Finish) -> Result<()> {
        self.each(|o| o.on_finish(end))
    }
}

