//! `slosh validate spheric9`: an ASME V&V 20 validation of each liquid model against
//! the SPHERIC Test 9 record, with its numerical, input and experimental uncertainties.
//!
//! A study is a list of samples, each an independent `slosh run` of a case with
//! overrides (a resolution, an input moved by its standard uncertainty, the raw mass
//! motion, ...), planned first ([`plan`]), then run in parallel child processes
//! (`--jobs`) or written out as a job array (`--write-jobs`) and merged back later
//! (`--merge`). The merge ([`merge`]) turns the samples into, per liquid, model and
//! quantity: `S`, `u_num` (GCI from three resolutions, [`crate::vv`]), `u_input`
//! (sensitivity coefficients from central differences, the rig's correlations from
//! `slosh identify` on the empty record), `u_D`, `E = S - D`, `u_val` and the verdict.
//! The formulas and their sources: `docs/validation.md`.

use std::path::PathBuf;

use anyhow::{bail, Result};

mod data;
mod jobs;
mod merge;
mod plan;
mod report;

pub use data::{BENCHMARK_DATA, BenchmarkData, ENCODER_STEP_DEG, FILL_U_M, FINGERPRINT_TIMES, Fingerprint, LiquidData, STORED_DIR, Stored, StoredFigures, StoredSample, store_samples};
pub use jobs::{program, run_sample, run_samples, write_jobs};
pub use merge::{EnergyRow, Outcome, QUANTITIES, Report, Row, figures_of_run, merge};
pub use plan::{Calibration, DRIVES, Plan, RigUncertainty, Sample, friction_factor_for, plan};
pub use report::markdown;

/// The liquids, in order.
pub const LIQUIDS: [&str; 3] = ["water", "oil", "glycerin"];

/// The models, in order: `sph_sps` and `sph3d_sps` are the 2D and 3D SPH with the
/// sub-particle-scale eddy viscosity (`slosh_fluid::sps`), its published constants.
pub const MODELS: [&str; 7] = ["linear", "sw", "sph", "sph_nofriction", "sph3d", "sph_sps", "sph3d_sps"];

/// Where the SPH samples' figures come from (`--sph`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SphSamples {
    /// The stored runs' figures (docs/results); the finer levels listed as jobs only.
    Stored,
    /// Run them all (hours on two cores).
    Run,
}

impl std::str::FromStr for SphSamples {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "stored" => Ok(SphSamples::Stored),
            "run" => Ok(SphSamples::Run),
            _ => bail!("--sph `{s}`: expected `stored` (take the SPH figures of docs/results) or `run`"),
        }
    }
}

/// The liquid samples' drive (`--drive`; its names are [`DRIVES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Drive {
    /// Each liquid at its estimated period (`slosh drive spheric9`), its uncertainty an input.
    Estimated,
    /// The mass motion as recorded (the empty run's).
    Recorded,
}

impl Drive {
    /// Its name, as `--drive`, `plan.json` and the stored samples' folders spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            Drive::Estimated => "estimated",
            Drive::Recorded => "recorded",
        }
    }
}

impl std::str::FromStr for Drive {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "estimated" => Ok(Drive::Estimated),
            "recorded" => Ok(Drive::Recorded),
            _ => bail!("--drive `{s}`: expected `estimated` (each liquid at its estimated period, `slosh drive spheric9`) or `recorded`"),
        }
    }
}

/// Command-line settings.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Models (names of [`MODELS`]).
    pub models: Vec<String>,
    /// Liquids.
    pub liquids: Vec<String>,
    /// Parallel processes.
    pub jobs: usize,
    /// Write the job array here instead of running.
    pub write_jobs: Option<PathBuf>,
    /// Merge a study's folder instead of planning.
    pub merge: Option<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// Where the SPH samples' figures come from.
    pub sph: SphSamples,
    /// The liquid samples' drive.
    pub drive: Drive,
    /// Fit the water record with the shallow-water model and predict the others.
    pub calibrate: bool,
    /// Take the rig (and the calibration) from this earlier study's `plan.json`
    /// instead of identifying (fitting) them again.
    pub rig_from: Option<PathBuf>,
    /// The `cases/` folder.
    pub cases: PathBuf,
    /// Print progress.
    pub verbose: bool,
}

/// Parses a comma list against the known names; the error names the option.
pub fn names(option: &str, list: &[String], known: &[&str]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for n in list.iter().flat_map(|s| s.split(',')).map(str::trim) {
        if !known.contains(&n) {
            bail!("{option}: unknown name `{n}` (known: {})", known.join(", "));
        }
        if !out.iter().any(|o: &String| o == n) {
            out.push(n.to_string());
        }
    }
    if out.is_empty() {
        bail!("{option}: give at least one of {}", known.join(", "));
    }
    Ok(out)
}

/// The command: plan and run (or write the job array), or merge.
/// Returns the merged report, or `None` when a job array was written (nothing is merged
/// before `--merge`).
pub fn validate(s: &Settings) -> Result<Option<Report>> {
    if s.jobs == 0 {
        bail!("--jobs 0: give at least one parallel process");
    }
    if let Some(dir) = &s.merge {
        return merge(dir, &s.out).map(Some);
    }
    let plan = plan(s)?;
    if let Some(file) = &s.write_jobs {
        let n = write_jobs(&plan, &s.out, file)?;
        eprintln!("validate: {n} jobs written to `{}` (and `{}.sbatch`); run them, then `slosh validate spheric9 --merge {}`", file.display(), file.display(), s.out.display());
        return Ok(None);
    }
    let failed = run_samples(&plan, &s.out, s.jobs, s.verbose)?;
    let report = merge(&s.out, &s.out)?;
    if !failed.is_empty() {
        bail!("{} sample(s) failed ({}); the others' figures are in `{}`", failed.len(), failed.join(", "), s.out.display());
    }
    Ok(Some(report))
}
