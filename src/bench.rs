//! `slosh bench`: speed of the SPH solver on the SPHERIC tank with water, and of the
//! shallow-water liquid in the coupled water case.
//!
//! For each resolution: wall time per step and particle-steps per second on 1 and 2
//! threads, neighbours per particle (within the kernel support), force evaluations per
//! step, and the process's peak memory (VmHWM). The comparison configuration is the
//! 0.9 x 0.508 m tank, 92 mm of water, dx = 3 mm, h = 1.3 dx, Wendland C2, as other codes
//! were timed; the other rows use the solver's default h = 1.6 dx. The 3D rows are the
//! tank as a box with real front and back walls 62 mm apart, the wall particles kept up
//! to 0.3 m above the bottom (`wall_reach`), and state the solver's own memory per fluid
//! particle (its arrays by capacity, wall particles and neighbour lists included).
//!
//! The shallow-water row ([`shallow_water`]) runs the coupled case
//! `cases/spheric9_water_sw.json` (the roll driven by the measured mass motion, 200 cells,
//! 31.5 s in 2 ms coupling steps) in memory: the co-simulation's steps alone, without
//! the time series, the plots or the files of `slosh run`, on one thread (the liquid,
//! the structure and the coupling are serial). It states the median wall and CPU time of
//! the steps over repeated runs, cell-steps (cells times Runge-Kutta steps) per second, and
//! the Runge-Kutta steps and right-hand-side evaluations per coupling step as the liquid
//! counts them (its local variables `substeps` and `evaluations`): once as the case is
//! (SSP-RK3) and once with `fluid.time_scheme = ssp_rk32`.
//!
//! The released rows barely move the liquid, so their neighbour lists are almost never
//! rebuilt. The driven rows ([`run_driven`]) time a flow that keeps moving: the tank
//! swayed sinusoidally along x, amplitude 0.02 m at T = 1.919 s (near the first mode),
//! as other codes were timed, in 2D (the comparison configuration) and 3D (8 across),
//! and the 2D one again without a list skin, so that the lists are rebuilt every step.
//! The sway is started from rest and run for a warm-up time first; then the same steps
//! from the same state are timed on 1 and 2 threads in turn, several times in one
//! process, for each way of evaluating the pairs ([`PairMode`]). Every timed run of a
//! row must end in the same state to the bit (checked, and reported). The driven 3D row
//! keeps its wall particles to 0.3 m like the released rows unless
//! [`DrivenOptions::wall_reach`] is `None` (`--all-walls`: every wall particle, the
//! lid's included, as the case presets lay them).

use std::time::Instant;

use anyhow::{Context, Result};
use slosh_fluid::{Kinematics, Lanes, PairMode, SphConfig, TankSphD};

/// Peak resident memory of this process [MiB], from /proc/self/status.
fn peak_memory_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// One row of the table.
#[derive(Debug, serde::Serialize)]
pub struct BenchRow {
    /// Label.
    pub label: String,
    /// Spacing [m].
    pub dx: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Steps timed per thread count.
    pub steps: usize,
    /// Wall time per step, 1 thread [ms].
    pub ms_per_step_1: f64,
    /// Wall time per step, 2 threads [ms].
    pub ms_per_step_2: f64,
    /// Fluid particle-steps per second, 1 thread [millions].
    pub mps_1: f64,
    /// Fluid particle-steps per second, 2 threads [millions].
    pub mps_2: f64,
    /// Mean neighbours within the support per fluid particle.
    pub neighbours: f64,
    /// Force evaluations per step.
    pub evaluations_per_step: usize,
    /// Peak memory of the process after this row [MiB].
    pub peak_memory_mib: Option<f64>,
    /// Dimension (2 or 3).
    pub dimension: usize,
    /// The solver's arrays per fluid particle [bytes] (walls and lists included).
    pub bytes_per_particle: f64,
}

/// What a timed run reports besides its time.
struct Info {
    fluid: usize,
    walls: usize,
    neighbours: f64,
    evals: usize,
    bytes: usize,
}

/// Builds the solver in 2D or 3D, runs 20 steps, then times steps of 10 for `seconds`.
fn time_steps(cfg: &SphConfig, dim: usize, seconds: f64) -> Result<(f64, usize, Info)> {
    macro_rules! timed {
        ($s:expr) => {{
            let mut s = $s;
            s.run_steps(20)?;
            let t0 = Instant::now();
            let mut n = 0;
            while t0.elapsed().as_secs_f64() < seconds || n < 20 {
                s.run_steps(10)?;
                n += 10;
            }
            let el = t0.elapsed().as_secs_f64();
            let info = Info { fluid: s.particles().len(), walls: s.wall_positions().len(), neighbours: s.neighbours_in_support(), evals: s.evaluations_per_step(), bytes: s.memory_bytes() };
            Ok((el, n, info))
        }};
    }
    let kin = Kinematics::held(0.0, 0.0, 0.0, 0.0);
    if dim == 3 {
        timed!(cfg.build_3d(kin, Some(0.3)).context("bench set-up")?)
    } else {
        timed!(cfg.build(kin).context("bench set-up")?)
    }
}

/// Times one configuration on 1 and 2 threads for about `seconds` each.
fn bench_one(label: &str, dx: f64, h_over_dx: f64, dim: usize, seconds: f64) -> Result<BenchRow> {
    // The liquid released from a 2 degree tilt: sloshing, not at rest.
    let cfg = SphConfig { dx, h_over_dx, phi_fill: 2f64.to_radians(), ..Default::default() };
    let mut times = [0.0; 2];
    let mut steps_done = 0;
    let mut info = Info { fluid: 0, walls: 0, neighbours: 0.0, evals: 2, bytes: 0 };
    for (k, threads) in [1usize, 2].into_iter().enumerate() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
        let (el, n, i) = pool.install(|| time_steps(&cfg, dim, seconds))?;
        info = i;
        times[k] = el / n as f64;
        steps_done = n;
    }
    let n = info.fluid as f64;
    Ok(BenchRow {
        label: label.into(),
        dx,
        fluid_particles: info.fluid,
        wall_particles: info.walls,
        steps: steps_done,
        ms_per_step_1: times[0] * 1e3,
        ms_per_step_2: times[1] * 1e3,
        mps_1: n / times[0] / 1e6,
        mps_2: n / times[1] / 1e6,
        neighbours: info.neighbours,
        evaluations_per_step: info.evals,
        peak_memory_mib: peak_memory_mib(),
        dimension: dim,
        bytes_per_particle: info.bytes as f64 / n,
    })
}

/// Runs the benchmark table and prints it (markdown) and returns the rows.
/// With `dimension = Some(d)` only the rows of that dimension.
pub fn run(seconds: f64, quick: bool, dimension: Option<usize>) -> Result<Vec<BenchRow>> {
    let h = SphConfig::default().h_over_dx;
    let fill = slosh_spheric9::data().fill;
    let mut configs = vec![
        ("~2.5k (16 across 92 mm)", fill / 16.0, h, 2),
        ("comparison dx = 3 mm, h = 1.3 dx", 0.003, 1.3, 2),
        ("dx = 3 mm, default h", 0.003, h, 2),
        ("~10k (32 across)", fill / 32.0, h, 2),
        ("3D ~3.1k (8 across)", fill / 8.0, h, 3),
    ];
    if !quick {
        configs.push(("~40k (64 across)", fill / 64.0, h, 2));
        configs.push(("3D ~11k (12 across)", fill / 12.0, h, 3));
    }
    if let Some(d) = dimension {
        configs.retain(|c| c.3 == d);
    }
    println!("| case | D | h/dx | dx (mm) | fluid | walls | ms/step 1 thr | ms/step 2 thr | M particle-steps/s 1 thr | 2 thr | neighbours | evals/step | bytes/particle | peak MiB |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for (label, dx, h, dim) in configs {
        let r = bench_one(label, dx, h, dim, seconds)?;
        println!(
            "| {} | {dim} | {h} | {:.3} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} | {} | {:.0} | {:.0} |",
            r.label,
            r.dx * 1e3,
            r.fluid_particles,
            r.wall_particles,
            r.ms_per_step_1,
            r.ms_per_step_2,
            r.mps_1,
            r.mps_2,
            r.neighbours,
            r.evaluations_per_step,
            r.bytes_per_particle,
            r.peak_memory_mib.unwrap_or(f64::NAN)
        );
        rows.push(r);
    }
    Ok(rows)
}

/// The shallow-water row of the table.
#[derive(Debug, serde::Serialize)]
pub struct SwBenchRow {
    /// The case file run.
    pub case: String,
    /// The liquid's time integration (`ssp_rk3`, the case's, or `ssp_rk32`).
    pub time_scheme: String,
    /// Cells of the liquid.
    pub cells: usize,
    /// Simulated time of each run \[s\].
    pub simulated_s: f64,
    /// Coupling steps of each run.
    pub coupling_steps: u64,
    /// Runs timed.
    pub runs: usize,
    /// Median wall time of a run's steps \[s\].
    pub wall_s: f64,
    /// Median CPU time of a run's steps (this thread's, at the kernel's 10 ms tick) \[s\].
    pub cpu_s: f64,
    /// Runge-Kutta steps of the liquid per coupling step (mean).
    pub rk_steps_per_coupling_step: f64,
    /// Right-hand-side evaluations of the liquid per coupling step (mean).
    pub evaluations_per_coupling_step: f64,
    /// Right-hand-side evaluations of one run, as the liquid counts them.
    pub evaluations: u64,
    /// Cell-steps (cells times Runge-Kutta steps) per second of wall time \[millions\].
    pub mcell_steps_per_s: f64,
    /// Cell-evaluations per second of wall time \[millions\].
    pub mcell_evaluations_per_s: f64,
}

/// This thread's CPU time (user and system) \[s\], from /proc/thread-self/stat (ticks of
/// 1/100 s); `None` where that cannot be read.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (u, k): (f64, f64) = (f.get(11)?.parse().ok()?, f.get(12)?.parse().ok()?);
    Some((u + k) / 100.0)
}

/// The sway of the driven rows: amplitude \[m\] and period \[s\].
pub const SWAY: (f64, f64) = (0.02, 1.919);

/// One driven-flow row: one configuration and one [`PairMode`], timed on 1 and 2 threads.
#[derive(Debug, serde::Serialize)]
pub struct DrivenRow {
    /// Label.
    pub label: String,
    /// Dimension (2 or 3).
    pub dimension: usize,
    /// Spacing \[m\].
    pub dx: f64,
    /// Smoothing length over spacing.
    pub h_over_dx: f64,
    /// How the pairs were evaluated: `gather` or `pairs_once`.
    pub mode: String,
    /// How the gathers ran ([`Lanes`]): `scalar`, `portable` or `native`.
    pub lanes: String,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// 3D: the height above the bottom up to which wall particles are kept (plus the
    /// kernel's support) \[m\]; `None` for every wall particle, the lid's included.
    pub wall_reach: Option<f64>,
    /// Physical time swayed before the timing \[s\].
    pub warm_up: f64,
    /// Steps per timed run (the same steps for every run).
    pub steps: usize,
    /// Timed runs per thread count (alternating 1 and 2 threads).
    pub repeats: usize,
    /// Neighbour-list rebuilds per step over the timed steps.
    pub rebuilds_per_step: f64,
    /// Median wall time per step on 1 thread \[ms\].
    pub ms_per_step_1: f64,
    /// Median wall time per step on 2 threads \[ms\].
    pub ms_per_step_2: f64,
    /// Fluid particle-steps per second on 1 thread \[millions\].
    pub mps_1: f64,
    /// Fluid particle-steps per second on 2 threads \[millions\].
    pub mps_2: f64,
    /// Median over the repeats of `t_1 / (2 t_2)`, each pair of runs back to back.
    pub efficiency_2: f64,
    /// The solver's arrays per fluid particle \[bytes\].
    pub bytes_per_particle: f64,
    /// Median CPU time per step of the whole process on 1 thread \[ms\] (user + system,
    /// /proc/self/stat): the work, which a loaded machine inflates less than the wall time.
    pub cpu_ms_per_step_1: f64,
    /// The same on 2 threads (both threads' CPU time, idle spinning included).
    pub cpu_ms_per_step_2: f64,
    /// Whether every timed run ended in the same state, to the bit.
    pub identical: bool,
    /// FNV-1a hash of the end state's bytes ([`slosh_fluid::SolverState::to_bytes`]),
    /// in hex: the rows of the two pair modes of one configuration must agree.
    pub state_hash: String,
    /// The load average (1 min) of the machine when the row was timed, if known.
    pub load_average: Option<f64>,
}

/// CPU time of this process so far (user + system, all threads) \[s\], from
/// /proc/self/stat (clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // The fields after the command name (which is in parentheses): utime and stime are
    // the 14th and 15th fields of the line.
    let rest = s.rsplit_once(')').map(|r| r.1).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |k: usize| f.get(k).and_then(|x| x.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (tick(11) + tick(12)) / 100.0
}

/// The 1-minute load average, from /proc/loadavg.
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Times the coupled shallow-water case `case_path` (its end time replaced by `end_time`
/// if given, its time integration by `time_scheme`): repeated runs of its steps until
/// `seconds` of wall time have passed, at least `min_runs`, each built and initialised
/// afresh (untimed).
pub fn shallow_water(case_path: &std::path::Path, end_time: Option<f64>, time_scheme: Option<&str>, seconds: f64, min_runs: usize) -> Result<SwBenchRow> {
    let mut overrides: Vec<String> = end_time.map(|t| vec![format!("end_time={t}")]).unwrap_or_default();
    if let Some(ts) = time_scheme {
        overrides.push(format!("fluid.time_scheme={ts}"));
    }
    let case = crate::case::Case::load_with(case_path, &overrides)?;
    let scheme = match &case.fluid {
        Some(f @ crate::case::FluidConfig::ShallowWater { .. }) => f.shallow_water_params()?.time_scheme,
        _ => anyhow::bail!("`{}`: the shallow-water row needs a shallow-water case", case_path.display()),
    };
    let n_steps = case.n_steps();
    let (mut walls, mut cpus) = (Vec::new(), Vec::new());
    let (mut rk_steps, mut evaluations, mut cells) = (0.0, 0.0, 0usize);
    let t_all = Instant::now();
    while walls.len() < min_runs.max(1) || t_all.elapsed().as_secs_f64() < seconds {
        let mut sim = crate::build::cosimulation(&case).context("shallow-water bench set-up")?;
        sim.initialize()?;
        let fi = sim.system().index_of("fluid").context("the case has no fluid")?;
        let fluid = |sim: &mut slosh_coupler::CoSimulation, name: &str| -> Result<f64> {
            slosh_coupler::get_by_name(sim.system_mut().component_mut(fi), name).with_context(|| format!("the fluid's `{name}` (a shallow-water case?)"))
        };
        cells = case_cells(&case).context("the case's fluid is not shallow water")?;
        let (mut rk, mut ev) = (0.0, 0.0);
        let (c0, t0) = (thread_cpu_s(), Instant::now());
        for _ in 0..n_steps {
            sim.step()?;
            rk += fluid(&mut sim, "substeps")?;
            ev += fluid(&mut sim, "evaluations")?;
        }
        walls.push(t0.elapsed().as_secs_f64());
        cpus.push(match (c0, thread_cpu_s()) {
            (Some(a), Some(b)) => b - a,
            _ => f64::NAN,
        });
        (rk_steps, evaluations) = (rk, ev);
    }
    let runs = walls.len();
    let (wall, cpu) = (median(&mut walls), median(&mut cpus));
    let steps = n_steps.max(1) as f64;
    Ok(SwBenchRow {
        case: case_path.display().to_string(),
        time_scheme: serde_json::to_value(scheme)?.as_str().unwrap_or_default().to_string(),
        cells,
        simulated_s: case.end_time - case.start_time,
        coupling_steps: n_steps,
        runs,
        wall_s: wall,
        cpu_s: cpu,
        rk_steps_per_coupling_step: rk_steps / steps,
        evaluations_per_coupling_step: evaluations / steps,
        evaluations: evaluations as u64,
        mcell_steps_per_s: cells as f64 * rk_steps / wall / 1e6,
        mcell_evaluations_per_s: cells as f64 * evaluations / wall / 1e6,
    })
}

/// The shallow-water case's cells, `None` for another liquid.
fn case_cells(case: &crate::case::Case) -> Option<usize> {
    match crate::build::liquid_spec(case).ok()?? {
        slosh_fluid::LiquidSpec::ShallowWater(p) => Some(p.cells),
        _ => None,
    }
}

/// Prints the shallow-water rows (markdown).
pub fn print_shallow_water(rows: &[SwBenchRow]) {
    println!("| shallow water | time scheme | cells | simulated s | coupling steps | runs | wall s (median) | CPU s (median) | M cell-steps/s | M cell-evaluations/s | RK steps per coupling step | evals per coupling step |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in rows {
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.3} | {:.3} |",
            r.case,
            r.time_scheme,
            r.cells,
            r.simulated_s,
            r.coupling_steps,
            r.runs,
            r.wall_s,
            r.cpu_s,
            r.mcell_steps_per_s,
            r.mcell_evaluations_per_s,
            r.rk_steps_per_coupling_step,
            r.evaluations_per_coupling_step
        );
    }
}

/// Times one driven configuration: the sway from rest for `warm_up` seconds (2
/// threads), then, from that state, `steps` steps (at least 20; by default as many as
/// one thread takes in `seconds`) on 1 and 2 threads in turn, `repeats` times each.
fn driven_one(label: &str, cfg: &SphConfig, dim: usize, mode: PairMode, lanes: Lanes, warm_up: f64, seconds: f64, steps: Option<usize>, repeats: usize, wall_reach: Option<f64>) -> Result<DrivenRow> {
    let (amp, period) = SWAY;
    let omega = 2.0 * std::f64::consts::PI / period;
    let sway = [-amp * omega * omega, omega];
    let kin = Kinematics::held(0.0, 0.0, 0.0, 0.0);
    macro_rules! row {
        ($build:expr) => {{
            let build = || -> Result<_> {
                let mut s = $build.context("bench set-up")?;
                s.set_pair_mode(mode)?;
                s.set_lanes(lanes);
                s.set_body_oscillation(sway)?;
                Ok(s)
            };
            let pools = [rayon::ThreadPoolBuilder::new().num_threads(1).build()?, rayon::ThreadPoolBuilder::new().num_threads(2).build()?];
            let mut s = pools[1].install(|| -> Result<_> {
                let mut s = build()?;
                s.advance_to(warm_up)?;
                Ok(s)
            })?;
            let start = s.save();
            let mut n = steps.unwrap_or(0).max(20);
            if steps.is_none() {
                // As many steps as one thread takes in `seconds` (a first, untimed run).
                let t0 = Instant::now();
                let mut k = 0;
                pools[0].install(|| -> Result<()> {
                    while t0.elapsed().as_secs_f64() < seconds || k < 20 {
                        s.run_steps(10)?;
                        k += 10;
                    }
                    Ok(())
                })?;
                n = k;
            }
            let mut times = [Vec::new(), Vec::new()];
            let mut cpu = [Vec::new(), Vec::new()];
            let mut ends: Vec<Vec<u8>> = Vec::new();
            let mut rebuilds = 0;
            for _ in 0..repeats.max(1) {
                for (k, pool) in pools.iter().enumerate() {
                    s.restore(&start)?;
                    let r0 = s.counters().rebuilds;
                    let (t0, c0) = (Instant::now(), cpu_seconds());
                    pool.install(|| s.run_steps(n))?;
                    times[k].push(t0.elapsed().as_secs_f64() / n as f64);
                    cpu[k].push((cpu_seconds() - c0) / n as f64);
                    rebuilds = s.counters().rebuilds - r0;
                    ends.push(s.save().to_bytes());
                }
            }
            let identical = ends.windows(2).all(|w| w[0] == w[1]);
            let state_hash = format!("{:016x}", ends[0].iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3)));
            let mut eff: Vec<f64> = times[0].iter().zip(&times[1]).map(|(a, b)| a / (2.0 * b)).collect();
            let (t1, t2) = (median(&mut times[0]), median(&mut times[1]));
            let nf = s.particles().len() as f64;
            Ok(DrivenRow {
                label: label.into(),
                dimension: dim,
                dx: cfg.dx,
                h_over_dx: cfg.h_over_dx,
                mode: match mode {
                    PairMode::Gather => "gather",
                    PairMode::PairsOnce => "pairs_once",
                }
                .into(),
                lanes: lanes_name(lanes).into(),
                fluid_particles: s.particles().len(),
                wall_particles: s.wall_positions().len(),
                wall_reach: if dim == 3 { wall_reach } else { None },
                warm_up,
                steps: n,
                repeats: repeats.max(1),
                rebuilds_per_step: rebuilds as f64 / n as f64,
                ms_per_step_1: t1 * 1e3,
                ms_per_step_2: t2 * 1e3,
                mps_1: nf / t1 / 1e6,
                mps_2: nf / t2 / 1e6,
                efficiency_2: median(&mut eff),
                bytes_per_particle: s.memory_bytes() as f64 / nf,
                cpu_ms_per_step_1: median(&mut cpu[0]) * 1e3,
                cpu_ms_per_step_2: median(&mut cpu[1]) * 1e3,
                identical,
                state_hash,
                load_average: load_average(),
            })
        }};
    }
    if dim == 3 {
        let b: Result<TankSphD<3>, _> = cfg.build_3d(kin, wall_reach);
        row!(b)
    } else {
        row!(cfg.build(kin))
    }
}

/// What [`run_driven`] times.
#[derive(Clone, Debug)]
pub struct DrivenOptions {
    /// Physical time swayed before the timing \[s\].
    pub warm_up: f64,
    /// Seconds of one untimed 1-thread run that sets the number of steps.
    pub seconds: f64,
    /// A fixed number of timed steps instead.
    pub steps: Option<usize>,
    /// Timed runs per thread count.
    pub repeats: usize,
    /// Only the rows of this dimension.
    pub dimension: Option<usize>,
    /// Spacing of the 2D row \[m\] (the comparison's 3 mm by default).
    pub dx_2d: f64,
    /// Spacing of the 3D row \[m\] (8 particles across the 92 mm fill by default).
    pub dx_3d: f64,
    /// 3D: keep the wall particles up to this height above the bottom (plus the kernel's
    /// support) \[m\], 0.3 by default; `None` keeps every wall particle, as the case
    /// presets do.
    pub wall_reach: Option<f64>,
    /// Only this way of evaluating the pairs (both by default).
    pub pair_mode: Option<PairMode>,
    /// The ways of running the gathers, one row each (native blocks by default).
    pub lanes: Vec<Lanes>,
}

/// The name of a [`Lanes`] in the table and the JSON, as `--lanes` spells it.
pub fn lanes_name(l: Lanes) -> &'static str {
    match l {
        Lanes::Scalar => "scalar",
        Lanes::Portable => "portable",
        Lanes::Native => "native",
    }
}

impl Default for DrivenOptions {
    fn default() -> Self {
        Self { warm_up: 0.2, seconds: 3.0, steps: None, repeats: 3, dimension: None, dx_2d: 0.003, dx_3d: slosh_spheric9::data().fill / 8.0, wall_reach: Some(0.3), pair_mode: None, lanes: vec![Lanes::Native] }
    }
}

/// Runs the driven rows (both pair modes per configuration), prints them (markdown)
/// and returns them.
pub fn run_driven(o: &DrivenOptions) -> Result<Vec<DrivenRow>> {
    let h = SphConfig::default().h_over_dx;
    // The 3D row's label says its resolution (8 across unless `--driven-dx` moves it).
    let across_3d = format!("3D ({} across)", (SphConfig::default().fill / o.dx_3d).round());
    let mut configs = vec![
        ("2D comparison, h = 1.3 dx", SphConfig { dx: o.dx_2d, h_over_dx: 1.3, ..Default::default() }, 2),
        (across_3d.as_str(), SphConfig { dx: o.dx_3d, h_over_dx: h, ..Default::default() }, 3),
        // No skin: the lists are rebuilt (and the particles re-sorted) every step, as codes
        // without Verlet lists do; this row times the rebuild itself.
        ("2D comparison, rebuilt every step (skin 0)", SphConfig { dx: o.dx_2d, h_over_dx: 1.3, skin_ratio: 0.0, ..Default::default() }, 2),
    ];
    if let Some(d) = o.dimension {
        configs.retain(|c| c.2 == d);
    }
    println!(
        "Driven: the tank swayed along x, {} m at T = {} s, from rest; timed after {} s (median of {} alternating runs per thread count, the same steps from the same state); 3D walls {}.",
        SWAY.0, SWAY.1, o.warm_up, o.repeats,
        o.wall_reach.map_or("all kept".to_string(), |r| format!("kept up to {r} m"))
    );
    println!("| case | D | h/dx | dx (mm) | pairs | lanes | fluid | walls | steps | rebuilds/step | ms/step 1 thr | ms/step 2 thr | M particle-steps/s 1 thr | 2 thr | efficiency 2 thr | CPU ms/step 1 thr | 2 thr | bytes/particle | same bits | load |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for (label, cfg, dim) in configs {
        for mode in [PairMode::Gather, PairMode::PairsOnce] {
            if o.pair_mode.is_some_and(|m| m != mode) {
                continue;
            }
            for &lanes in &o.lanes {
                let r = driven_one(label, &cfg, dim, mode, lanes, o.warm_up, o.seconds, o.steps, o.repeats, o.wall_reach)?;
                println!(
                    "| {} | {dim} | {} | {:.3} | {} | {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0}% | {:.3} | {:.3} | {:.0} | {} | {:.1} |",
                    r.label,
                    r.h_over_dx,
                    r.dx * 1e3,
                    r.mode,
                    r.lanes,
                    r.fluid_particles,
                    r.wall_particles,
                    r.steps,
                    r.rebuilds_per_step,
                    r.ms_per_step_1,
                    r.ms_per_step_2,
                    r.mps_1,
                    r.mps_2,
                    100.0 * r.efficiency_2,
                    r.cpu_ms_per_step_1,
                    r.cpu_ms_per_step_2,
                    r.bytes_per_particle,
                    if r.identical { "yes" } else { "NO" },
                    r.load_average.unwrap_or(f64::NAN)
                );
                rows.push(r);
            }
        }
    }
    Ok(rows)
}
