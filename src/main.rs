//! `slosh`: partitioned co-simulation of a rolling sloshing tank (SPHERIC Test 9): the
//! command line over the `slosh` library (argument parsing and dispatch only).
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)] // units in brackets and <placeholders> are help text for clap

// Printing that does not panic on a closed stdout or stderr (`slosh run ... | head`).
use slosh::{eprintln, print, println};
use slosh::{analyse, bench, benchmark, build, case, fmu_cmd, identify, limits, num, run, stability, sweep, validate};

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};

/// The FMU libraries, embedded at build time (see src/embed_fmu_libraries.rs), so that
/// a copied or installed `slosh` exports its FMUs with nothing beside it.
const FMU_LIBRARIES: fmu_cmd::Libraries = fmu_cmd::Libraries {
    roll: include_bytes!(concat!(env!("SLOSH_FMU_LIBRARY_DIR"), "/libslosh_roll_fmu.so")),
    liquid: include_bytes!(concat!(env!("SLOSH_FMU_LIBRARY_DIR"), "/libslosh_liquid_fmu.so")),
};

/// A benchmark the program knows (`slosh benchmark`, `validate`, `drive`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Benchmark {
    /// SPHERIC Test 9: the rolling tank, empty and with water, oil and glycerin.
    Spheric9,
}

impl Benchmark {
    /// Its name on the command line (and in default folder names).
    fn name(self) -> &'static str {
        match self {
            Benchmark::Spheric9 => "spheric9",
        }
    }
}

/// The rows `slosh bench --rows` times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum BenchRows {
    /// The liquid released from a 2 deg tilt, per resolution.
    Released,
    /// The swayed tank, both pair modes.
    Driven,
    /// Both.
    All,
}

/// How the SPH solver evaluates its pairs (`slosh bench --pairs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Pairs {
    /// Each particle gathers its neighbours' terms.
    Gather,
    /// The fluid-fluid terms once per pair.
    #[value(name = "pairs_once")]
    PairsOnce,
}

impl From<Pairs> for slosh_fluid::PairMode {
    fn from(p: Pairs) -> Self {
        match p {
            Pairs::Gather => slosh_fluid::PairMode::Gather,
            Pairs::PairsOnce => slosh_fluid::PairMode::PairsOnce,
        }
    }
}

/// How the SPH solver's gathers run (`slosh bench --lanes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Lanes {
    /// One neighbour at a time.
    Scalar,
    /// Blocks of four lanes, baseline CPU.
    Portable,
    /// Blocks of four, AVX2 where the CPU has it.
    Native,
}

impl From<Lanes> for slosh_fluid::Lanes {
    fn from(l: Lanes) -> Self {
        match l {
            Lanes::Scalar => slosh_fluid::Lanes::Scalar,
            Lanes::Portable => slosh_fluid::Lanes::Portable,
            Lanes::Native => slosh_fluid::Lanes::Native,
        }
    }
}

#[derive(Parser)]
#[command(name = "slosh", version, about = "Co-simulation of a rolling sloshing tank (SPHERIC Test 9)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case and write timeseries.csv, summary.json and roll.png.
    Run {
        /// The case file (JSON); not needed with --resume.
        #[arg(required_unless_present = "resume")]
        case: Option<PathBuf>,
        /// Output folder [default: results/<case name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Write a checkpoint every this many seconds of simulated time (overrides
        /// the case's output.checkpoint_every).
        #[arg(long, value_name = "SECONDS")]
        checkpoint_every: Option<f64>,
        /// Continue the run in this output folder from its last checkpoint.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["case", "out", "checkpoint_every"])]
        resume: Option<PathBuf>,
        /// Stop once this simulated time is reached, with a checkpoint to resume from.
        #[arg(long, value_name = "SECONDS")]
        until: Option<f64>,
        /// Override a case value: `--set coupling.dt=0.002` (VALUE is JSON or a string).
        /// With --resume, only `end_time`, `fluid.wall_reach` and `fluid.threads` can
        /// change (they change no saved state); the summary lists such changes.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Clear another run's files (timeseries.csv, summary.json, checkpoint/, plots)
        /// from the output folder first; without it such a folder is refused.
        #[arg(long, conflicts_with = "resume")]
        overwrite: bool,
        /// Run past the soft limits (memory available now, step count, wall time,
        /// output size); see `slosh check`.
        #[arg(long)]
        force: bool,
        /// Apply a preset's overrides first (`cases/presets/<NAME>.json`: default, fine,
        /// 3d, 3d-fine; or a file), those that apply to the case; `--set` comes after.
        #[arg(long, value_name = "NAME", conflicts_with = "resume")]
        preset: Option<String>,
    },
    /// Sweep one parameter and judge the coupling's stability at each value:
    /// writes stability.csv and stability.png.
    Stability {
        /// The case file (JSON).
        case: PathBuf,
        /// What to vary: inertia_scale (factor on the structure's inertia), ratio
        /// (added-inertia ratio I_a / I_structure, rigid liquid), dt, omega
        /// (relaxation factor), scheme, predictor, accelerator, or structure.<parameter>.
        #[arg(long)]
        param: String,
        /// The values, comma separated.
        #[arg(long, value_delimiter = ',', required = true)]
        values: Vec<String>,
        /// Output folder [default: results/<case name>/stability_<param>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// A point is unstable when an envelope grows faster than this [1/s].
        #[arg(long, default_value_t = 0.5)]
        growth_tol: f64,
        /// Windows for the envelope fit.
        #[arg(long, default_value_t = 10)]
        windows: usize,
        /// End time of each run [default: the case's].
        #[arg(long)]
        end_time: Option<f64>,
        /// Override a case value, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// A parameter study: run a case once per value of one case key and tabulate the
    /// roll's maxima, the RMS difference from the measured roll, iterations and wall
    /// time: writes sweep.csv, sweep.json, sweep.md and roll_all.png.
    Sweep {
        /// The case file (JSON).
        case: PathBuf,
        /// The case key to vary, as for `--set`: `structure.params.K_df`,
        /// `fluid.alpha`, `coupling.dt`, `fluid.resolution`...
        #[arg(long)]
        param: String,
        /// The values, comma separated; each is JSON or a bare string (commas inside
        /// JSON objects, arrays and strings do not split); a list may start with a
        /// negative number.
        #[arg(long, allow_hyphen_values = true)]
        values: String,
        /// Output folder [default: results/<case name>/sweep_<param>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case value for every point, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Fit case numbers to the case's measured roll (system identification): groups of
    /// keys, each moved by one positive factor, minimise the RMS difference from the
    /// reference by Nelder-Mead; writes identify.csv, identify.json and the fitted run.
    Identify {
        /// The case file (JSON); it must have a `reference`.
        case: PathBuf,
        /// An unknown: a case key, or keys joined by `+` that move by one factor
        /// (`structure.params.I0+structure.params.S_G` keeps omega_0); repeat for more.
        #[arg(long = "param", required = true)]
        params: Vec<String>,
        /// The misfit window START,END [s] [default: the run within the record].
        #[arg(long, value_delimiter = ',', num_args = 1, value_name = "START,END")]
        window: Option<Vec<f64>>,
        /// The start simplex's step, a fraction of each start value.
        #[arg(long, default_value_t = 0.05)]
        step: f64,
        /// Stop when the simplex's RMS values agree to this [deg] (standard deviation).
        #[arg(long, default_value_t = 1e-5)]
        tol: f64,
        /// At most this many Nelder-Mead iterations.
        #[arg(long, default_value_t = 200)]
        max_iterations: u64,
        /// Output folder [default: results/<case name>/identify/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case value before the fit, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Do not print each evaluation.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a whole benchmark (the empty tank and the three liquids) and tabulate it.
    Benchmark {
        /// Which benchmark: `spheric9`.
        #[arg(hide_possible_values = true)]
        name: Benchmark,
        /// Resolution preset: a JSON file of overrides in `cases/presets/<NAME>.json`.
        #[arg(long, default_value = "default")]
        preset: String,
        /// Output folder [default: results/benchmark_<name>_<preset>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only these conditions (comma separated: empty,water,oil,glycerin).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Extra overrides applied after the preset.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Keep the conditions already completed in the output folder and continue those
        /// stopped or interrupted from their checkpoints (with `--set
        /// output.checkpoint_every=SECONDS`, a long benchmark can span sessions).
        #[arg(long)]
        resume: bool,
    },
    /// Time the SPH solver (SPHERIC tank with water) on 1 and 2 threads, and the coupled
    /// shallow-water water case on one.
    Bench {
        /// Seconds of timing per resolution and thread count (and of repeated
        /// shallow-water runs, at least three).
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Only the shallow-water rows.
        #[arg(long)]
        shallow_water: bool,
        /// The shallow-water rows' case (run as it is and with `fluid.time_scheme = ssp_rk32`).
        #[arg(long, default_value = "cases/spheric9_water_sw.json")]
        sw_case: PathBuf,
        /// Run the shallow-water case to this time instead of its end time [s].
        #[arg(long)]
        sw_end_time: Option<f64>,
        /// Skip the 40k-particle 2D row and the 11k-particle 3D row.
        #[arg(long)]
        quick: bool,
        /// Only the rows of this dimension (2 or 3).
        #[arg(long)]
        dimension: Option<usize>,
        /// Also write the table as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Which rows: `released` (the liquid released from a 2 deg tilt, per
        /// resolution), `driven` (the swayed tank, both pair modes) or `all`.
        #[arg(long, value_enum, default_value_t = BenchRows::All, hide_possible_values = true)]
        rows: BenchRows,
        /// Driven rows: physical time swayed from rest before the timing [s].
        #[arg(long, default_value_t = 0.2)]
        warm_up: f64,
        /// Driven rows: timed runs per thread count (their median is reported).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Driven rows: a fixed number of timed steps (default: as many as one thread
        /// takes in `--seconds`).
        #[arg(long)]
        steps: Option<usize>,
        /// Driven rows: spacing of the 2D row and of the 3D row [m] (default 0.003 and
        /// 0.092/8), for a short check.
        #[arg(long, num_args = 2, value_names = ["DX_2D", "DX_3D"])]
        driven_dx: Option<Vec<f64>>,
        /// Driven rows, 3D: keep every wall particle (the lid's included), as the case
        /// presets do, instead of those up to 0.3 m above the bottom.
        #[arg(long)]
        all_walls: bool,
        /// Driven rows: only this way of evaluating the pairs, `gather` or `pairs_once`
        /// (default both).
        #[arg(long, value_enum, hide_possible_values = true)]
        pairs: Option<Pairs>,
        /// Driven rows: how the gathers run, a row each, comma-separated: `scalar` (one
        /// neighbour at a time), `portable` (blocks of four lanes, baseline CPU), `native`
        /// (blocks of four, AVX2 where the CPU has it); the same bits, only the speed differs.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "native", hide_possible_values = true)]
        lanes: Vec<Lanes>,
    },
    /// The liquid's moment and the roll's energy budget per time window, for the
    /// case's measured roll (moment inferred through its roll model) and for runs:
    /// writes analysis.csv, analysis.json and analysis.png.
    Analyse {
        /// The case file (JSON) whose roll model, mass motion and reference are used.
        case: PathBuf,
        /// A run's output folder (with timeseries.csv); repeat for several runs
        /// [default: results/<case name>/ if it holds a run].
        #[arg(long = "run", value_name = "DIR")]
        runs: Vec<PathBuf>,
        /// Window length [s].
        #[arg(long, default_value_t = 4.0)]
        window: f64,
        /// Output folder [default: results/<case name>/analysis/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case value, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// A validation with uncertainties (ASME V&V 20) of each liquid model against the
    /// benchmark's record: numerical (GCI), input and experimental uncertainties, the
    /// comparison error and the verdict; writes validation.json, validation.md and
    /// validation.png.
    Validate {
        /// Which benchmark: `spheric9`.
        #[arg(hide_possible_values = true)]
        name: Benchmark,
        /// Models, comma separated: linear, sw, sph, sph_nofriction, sph3d, sph_sps (the 2D SPH with
        /// the SPS eddy viscosity), sph3d_sps.
        #[arg(long, value_delimiter = ',', default_value = "linear,sw,sph,sph_nofriction")]
        models: Vec<String>,
        /// Liquids, comma separated: water, oil, glycerin.
        #[arg(long, value_delimiter = ',', default_value = "water,oil,glycerin")]
        liquids: Vec<String>,
        /// Parallel `slosh run` processes.
        #[arg(long, default_value_t = 2)]
        jobs: usize,
        /// Write the samples as a job array (one command a line, and FILE.sbatch) and
        /// the plan into --out instead of running them; merge later with --merge.
        #[arg(long, value_name = "FILE", conflicts_with = "merge")]
        write_jobs: Option<PathBuf>,
        /// Merge a study's folder (its plan.json and samples/) into the outputs.
        #[arg(long, value_name = "DIR")]
        merge: Option<PathBuf>,
        /// Run one sample of a written plan (a line of --write-jobs): PLAN is its
        /// plan.json, ID the sample; a completed sample is kept, an interrupted one
        /// continued from its checkpoint.
        #[arg(long, num_args = 2, value_names = ["PLAN", "ID"], conflicts_with_all = ["merge", "write_jobs"])]
        run_sample: Option<Vec<String>>,
        /// With --merge: store the study's completed SPH samples as data in
        /// cases/data/validation/<drive>/, SOURCE saying where they are recorded.
        #[arg(long, value_name = "SOURCE", requires = "merge")]
        store: Option<String>,
        /// The SPH samples: `stored` (the figures of docs/results, the finer levels
        /// listed as jobs only) or `run` (hours on two cores).
        #[arg(long, value_enum, default_value_t = validate::SphSamples::Stored, hide_possible_values = true)]
        sph: validate::SphSamples,
        /// The liquid samples' drive: `estimated` (each liquid at its estimated period,
        /// `slosh drive spheric9`, its uncertainty an input) or `recorded` (the mass
        /// motion as recorded, the empty run's).
        #[arg(long, value_enum, default_value_t = validate::Drive::Estimated, hide_possible_values = true)]
        drive: validate::Drive,
        /// Fit the fill and the rig's friction to the water record with the
        /// shallow-water model, then predict every liquid with them.
        #[arg(long)]
        calibrate: bool,
        /// Take the rig and the calibration from an earlier study's plan.json instead
        /// of fitting them again.
        #[arg(long, value_name = "PLAN")]
        rig_from: Option<PathBuf>,
        /// Output folder [default: results/validate_<name>/, or the --merge folder].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress lines.
        #[arg(long)]
        quiet: bool,
    },
    /// The drive of each liquid run: the mean period its mass was driven at, estimated
    /// from the measured roll of 0-16 s, with its uncertainty and every estimator.
    Drive {
        /// Which benchmark: `spheric9`.
        #[arg(hide_possible_values = true)]
        name: Benchmark,
        /// Liquids, comma separated: water, oil, glycerin.
        #[arg(long, value_delimiter = ',', default_value = "water,oil,glycerin")]
        liquids: Vec<String>,
        /// The `cases/` folder that holds `data/`.
        #[arg(long, default_value = "cases")]
        cases: PathBuf,
        /// Print the estimates as one JSON array.
        #[arg(long)]
        json: bool,
    },
    /// Validate a case file (and the files it names) without running it.
    Check {
        /// The case file (JSON).
        case: PathBuf,
        /// Override a case value, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
        /// Accept a case beyond the soft limits, as `run --force` would.
        #[arg(long)]
        force: bool,
        /// Apply a preset's overrides first, as for `run`.
        #[arg(long, value_name = "NAME")]
        preset: Option<String>,
        /// Print the whole check as one JSON object (`estimate.wall_time_s`,
        /// `estimate.peak_memory_mb`, ...).
        #[arg(long)]
        json: bool,
    },
    /// FMI: export the roll model, or a case's liquid, as FMI 2.0 and 3.0 FMUs; time the roll FMU.
    ///
    /// `slosh fmu export --out DIR` writes the roll model's FMUs (RollSdof.fmu,
    /// RollSdof-fmi3.fmu); `slosh fmu export CASE.json --slot fluid --out DIR` those of
    /// the case's liquid (SloshLiquid.fmu, SloshLiquid-fmi3.fmu: SPH in 2D or 3D, linear
    /// sloshing, shallow water or the rigid liquid). The FMU libraries are part of this
    /// program: nothing else needs to be installed.
    Fmu {
        #[command(subcommand)]
        command: fmu_cmd::FmuCommand,
    },
}

fn main() -> ExitCode {
    match real_main() {
        Ok(true) => ExitCode::SUCCESS,
        // Interrupted by SIGINT or SIGTERM, with its summary (and checkpoint) written.
        Ok(false) => ExitCode::from(130),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Stops a run at the end of its step on the first SIGINT or SIGTERM (it writes its
/// summary and a checkpoint); a second one ends the program at once.
fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if run::INTERRUPTED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!("interrupted: stopping after this step (again to stop at once)");
    });
}

/// Ok(false) for a run stopped by a signal.
fn real_main() -> Result<bool> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { case, out, quiet, checkpoint_every, resume, until, overrides, overwrite, force, preset } => {
            install_interrupt_handler();
            let r = match (resume, case) {
                (Some(dir), _) => {
                    run::resume(&dir, !quiet, until, force, false, &overrides)?
                }
                (None, Some(case)) => {
                    let overrides = benchmark::with_preset(&case, preset.as_deref(), &overrides)?;
                    let c = case::Case::load_with(&case, &overrides)?;
                    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&c.name));
                    if let Some(s) = checkpoint_every {
                        if !(s > 0.0 && s.is_finite()) {
                            anyhow::bail!("--checkpoint-every {s} must be a positive number of seconds");
                        }
                    }
                    let opts = run::RunOptions {
                        progress: !quiet,
                        checkpoint_every: checkpoint_every.or(c.output.checkpoint_every),
                        until,
                        force,
                        overwrite,
                        record: false,
                    };
                    run::run_with(&c, &out, &opts)?
                }
                (None, None) => anyhow::bail!("give a case file or --resume DIR"),
            };
            println!("{}", serde_json::to_string_pretty(&r.summary)?);
            println!("outputs in {}", r.out.display());
            if r.interrupted {
                eprintln!("interrupted at t = {} s; continue with `slosh run --resume {}`", num::fmt(r.summary.end_time_s), r.out.display());
            }
            Ok(!r.interrupted)
        }
        Command::Stability { case, param, values, out, growth_tol, windows, end_time, overrides } => {
            let mut c = case::Case::load_with(&case, &overrides)?;
            if let Some(t) = end_time {
                c.end_time = t;
                c.validate().context("--end-time")?;
            }
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(&c.name).join(format!("stability_{param}")));
            let points = stability::sweep(&c, &param, &values, &out, growth_tol, windows)?;
            println!("{:>14} {:>8} {:>14} {:>10} {:>8}  note", param, "stable", "growth [1/s]", "mean it", "max it");
            for p in &points {
                let a = &p.assessment;
                println!(
                    "{:>14} {:>8} {:>14.4e} {:>10.2} {:>8}  {}",
                    p.value,
                    if a.stable { "yes" } else { "NO" },
                    a.growth_rate,
                    a.mean_iterations,
                    a.max_iterations,
                    a.error.clone().unwrap_or_default()
                );
            }
            println!("outputs in {}", out.display());
            Ok(true)
        }
        Command::Sweep { case, param, values, out, overrides, quiet } => {
            let values = sweep::split_values(&values)?;
            let cases = sweep::cases(&case, &overrides, &param, &values)?;
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(&cases[0].name).join(format!("sweep_{param}")));
            sweep::sweep(&cases, &param, &values, &out, !quiet)?;
            println!("outputs in {}", out.display());
            Ok(true)
        }
        Command::Identify { case, params, window, step, tol, max_iterations, out, overrides, quiet } => {
            let window = match window.as_deref() {
                None => None,
                Some([a, b]) => Some((*a, *b)),
                Some(w) => anyhow::bail!("--window takes START,END, got {} numbers", w.len()),
            };
            let groups = identify::groups(&case, &overrides, &params)?;
            let name = case::Case::load_with(&case, &overrides)?.name;
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(name).join("identify"));
            let s = identify::Settings { case_file: case, overrides, groups, window, step, tol, max_iterations, verbose: !quiet };
            let fit = identify::identify(&s, &out)?;
            print!("{}", identify::report(&s, &fit));
            println!("fitted: {}", identify::fitted_overrides(&s, &fit).iter().map(|o| format!("--set {o}")).collect::<Vec<_>>().join(" "));
            println!("outputs in {}", out.display());
            Ok(true)
        }
        Command::Benchmark { name, preset, out, only, overrides, quiet, resume } => {
            let mut conditions = benchmark::spheric9_conditions(std::path::Path::new("cases"));
            if !only.is_empty() {
                conditions.retain(|c| only.contains(&c.label));
                if conditions.is_empty() {
                    anyhow::bail!("--only {only:?} names no condition (known: empty, water, oil, glycerin)");
                }
            }
            benchmark::check_conditions(&conditions)?;
            // A condition stopped by SIGINT or SIGTERM writes its summary and checkpoint
            // and stops the benchmark (continue with --resume).
            install_interrupt_handler();
            let preset_file = benchmark::preset_file(&preset, Some(&conditions[0].case))?;
            let mut all = benchmark::preset_overrides(&preset_file)?;
            all.extend(overrides);
            let out = out.unwrap_or_else(|| PathBuf::from("results").join(format!("benchmark_{}_{preset}", name.name())));
            benchmark::run_benchmark(&conditions, &all, &out, !quiet, resume)?;
            println!("outputs in {}", out.display());
            Ok(true)
        }
        Command::Bench { seconds, quick, json, dimension, shallow_water, sw_case, sw_end_time, rows, warm_up, repeats, steps, driven_dx, all_walls, pairs, lanes } => {
            let (released, driven) = match rows {
                BenchRows::All => (true, true),
                BenchRows::Released => (true, false),
                BenchRows::Driven => (false, true),
            };
            let (released, driven) = if shallow_water { (false, false) } else { (released, driven) };
            let rel = if released { bench::run(seconds, quick, dimension)? } else { Vec::new() };
            let drv = if driven {
                let pair_mode = pairs.map(slosh_fluid::PairMode::from);
                let lanes = lanes.into_iter().map(slosh_fluid::Lanes::from).collect();
                let mut o = bench::DrivenOptions { warm_up, seconds, steps, repeats, dimension, pair_mode, lanes, ..Default::default() };
                if all_walls {
                    o.wall_reach = None;
                }
                if let Some(d) = driven_dx {
                    (o.dx_2d, o.dx_3d) = (d[0], d[1]);
                }
                println!();
                bench::run_driven(&o)?
            } else {
                Vec::new()
            };
            // The shallow-water rows are one-dimensional: not with --dimension, and with
            // the released rows (or alone with --shallow-water).
            let sw = if shallow_water || (released && dimension.is_none()) {
                if !rel.is_empty() || !drv.is_empty() {
                    println!();
                }
                let mut sw = Vec::new();
                for scheme in [None, Some("ssp_rk32")] {
                    sw.push(bench::shallow_water(&sw_case, sw_end_time, scheme, seconds, 3)?);
                }
                bench::print_shallow_water(&sw);
                Some(sw)
            } else {
                None
            };
            if let Some(p) = json {
                std::fs::write(&p, serde_json::to_string_pretty(&serde_json::json!({ "released": rel, "driven": drv, "shallow_water": sw }))?)?;
            }
            // The costs `slosh check` estimates with, measured and stored for this machine.
            let cal = slosh::calibration::measure("slosh bench")?;
            match slosh::calibration::store(&cal) {
                Ok(p) => println!("\ncalibration of this machine for `slosh check` stored in `{}`", p.display()),
                Err(e) => eprintln!("calibration not stored: {e:#}"),
            }
            Ok(true)
        }
        Command::Analyse { case, mut runs, window, out, overrides } => {
            let c = case::Case::load_with(&case, &overrides)?;
            let own = PathBuf::from("results").join(&c.name);
            if runs.is_empty() && own.join("timeseries.csv").is_file() {
                runs.push(own.clone());
            }
            let out = out.unwrap_or_else(|| own.join("analysis"));
            let rows = analyse::analyse(&c, &runs, window, &out)?;
            print!("{}", analyse::table(&rows));
            println!("outputs in {}", out.display());
            Ok(true)
        }
        Command::Validate { name, models, liquids, jobs, write_jobs, merge, run_sample, store, sph, drive, calibrate, rig_from, out, quiet } => {
            if let Some(rs) = run_sample {
                let what = validate::run_sample(std::path::Path::new(&rs[0]), &rs[1])?;
                if !quiet {
                    eprintln!("validate: sample `{}` {what}", rs[1]);
                }
                return Ok(true);
            }
            install_interrupt_handler();
            let t0 = std::time::Instant::now();
            let out = out.or_else(|| merge.clone()).unwrap_or_else(|| PathBuf::from("results").join(format!("validate_{}", name.name())));
            // The study's folder is its alone while it runs.
            let _hold = slosh::lock::hold(&out)?;
            let s = validate::Settings {
                models: validate::names("--models", &models, &validate::MODELS)?,
                liquids: validate::names("--liquids", &liquids, &validate::LIQUIDS)?,
                jobs,
                write_jobs,
                merge,
                out: out.clone(),
                sph,
                drive,
                calibrate,
                rig_from,
                cases: PathBuf::from("cases"),
                verbose: !quiet,
            };
            if let (Some(dir), Some(source)) = (&s.merge, &store) {
                let ids = validate::store_samples(dir, &s.cases, source)?;
                eprintln!("validate: {} SPH sample(s) stored in {}: {}", ids.len(), s.cases.join(validate::STORED_DIR).display(), ids.join(", "));
            }
            if validate::validate(&s)?.is_none() {
                return Ok(true);
            }
            print!("{}", std::fs::read_to_string(out.join("validation.md")).unwrap_or_default().split("\n## Numerical").next().unwrap_or_default());
            println!("wall time {:.1} s; outputs in {}", t0.elapsed().as_secs_f64(), out.display());
            Ok(true)
        }
        Command::Drive { name: Benchmark::Spheric9, liquids, cases, json } => {
            let liquids = validate::names("--liquids", &liquids, &validate::LIQUIDS)?;
            let est: Vec<_> = liquids.iter().map(|l| slosh::drive::estimate(&cases, l)).collect::<anyhow::Result<_>>()?;
            if json {
                println!("{}", serde_json::to_string_pretty(&est)?);
            } else {
                println!("recorded mass motion: mean period {:.4} s (up-crossings of xi)", est.first().map_or(f64::NAN, |e| e.record_period_s));
                println!("| liquid | drive period [s] | u [s] | estimators [s] |");
                println!("|---|---|---|---|");
                for e in &est {
                    let list: Vec<String> = e.estimators.iter().map(|x| format!("{}: {:.4}", x.name, x.period_s)).collect();
                    println!("| {} | {:.4} | {:.4} | {} |", e.liquid, e.period_s, e.u_s, list.join("; "));
                }
            }
            Ok(true)
        }
        Command::Check { case, overrides, force, preset, json } => {
            let overrides = benchmark::with_preset(&case, preset.as_deref(), &overrides)?;
            let c = case::Case::load_with(&case, &overrides)?;
            // The cost first: nothing is built that cannot fit. What the machine cannot
            // hold is refused before any calibration is measured.
            limits::estimate(&c, None).enforce(true).map_err(|e| anyhow::anyhow!("{}: {e}", case.display()))?;
            let costs = slosh::calibration::Costs::for_check();
            let cost = limits::estimate_with(&c, None, &costs);
            let report = cost.report();
            cost.enforce(force).map_err(|e| anyhow::anyhow!("{}: {e}\n{report}", case.display()))?;
            build::check_like_run(&c)?;
            if json {
                let v = serde_json::json!({
                    "case": case.display().to_string(),
                    "name": c.name,
                    "ok": true,
                    "overrides": overrides,
                    "start_time_s": c.start_time,
                    "end_time_s": c.end_time,
                    "coupling_dt_s": c.coupling.dt,
                    "estimate": cost.to_json(),
                    "costs": costs,
                });
                println!("{}", serde_json::to_string_pretty(&v)?);
            } else {
                println!("{}: ok ({} s, coupling step {} s)", case.display(), num::fmt(c.end_time - c.start_time), num::fmt(c.coupling.dt));
                print!("{report}");
            }
            Ok(true)
        }
        Command::Fmu { command } => {
            // An export holds its folder as a run does.
            let _hold = match &command {
                fmu_cmd::FmuCommand::Export { out, .. } => Some(slosh::lock::hold(out)?),
                _ => None,
            };
            fmu_cmd::run(command, &FMU_LIBRARIES).map(|()| true)
        }
    }
}
