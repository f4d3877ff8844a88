//! The per-step costs of this machine, for [`crate::limits::estimate`]: measured in a few
//! seconds (the roll model's coupling step through real runs of the empty tank, the 2D
//! and the 3D SPH solver's particle-step on one and two threads, their memory per
//! particle, the program's own memory), stored as JSON, and taken back while the machine
//! is the same (host, processor, cores). `slosh bench` measures and stores it; `slosh
//! check` measures it on first use; `slosh run` takes what is stored, else the shipped costs
//! of `cases/data/machine_costs.json` ([`crate::limits::shipped`]).
//!
//! The file is `$SLOSH_CALIBRATION` if set (`none`: never measure or store, use the
//! constants), else `$XDG_CACHE_HOME/slosh/calibration.json`, else
//! `~/.cache/slosh/calibration.json`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::limits;

/// What a calibration measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Calibration {
    /// The machine it was measured on ([`machine`]).
    pub machine: String,
    /// What measured it (`slosh bench`, `slosh check`).
    pub measured_by: String,
    /// When [s since the Unix epoch].
    pub unix_time_s: u64,
    /// Wall time of one coupling step of the roll model with its CSV row, besides its
    /// RK4 sub-steps [s].
    pub coupling_step_s: f64,
    /// Wall time of one further RK4 sub-step of the roll model [s].
    #[serde(default)]
    pub rk4_substep_s: f64,
    /// Wall time per 2D SPH particle (fluid or wall) and step, on 1 and 2 threads [s].
    pub sph2_particle_step_s: [f64; 2],
    /// Likewise in 3D, every wall particle kept [s].
    pub sph3_particle_step_s: [f64; 2],
    /// Wall time to lay out and set up the 2D and the 3D solver, per particle [s].
    #[serde(default)]
    pub sph_build_s: [f64; 2],
    /// The 2D solver's memory per particle [bytes].
    pub sph2_bytes_per_particle: f64,
    /// The 3D solver's memory per particle [bytes].
    pub sph3_bytes_per_particle: f64,
    /// The peak memory of the program running the empty tank [bytes].
    pub base_memory_bytes: f64,
}

/// The per-step costs an estimate takes, and where they come from.
#[derive(Clone, Debug, Serialize)]
pub struct Costs {
    /// See [`limits::MachineCosts::coupling_step_s`].
    pub coupling_step_s: f64,
    /// See [`limits::MachineCosts::rk4_substep_s`].
    pub rk4_substep_s: f64,
    /// This machine's speed against the one the constants were measured on (the coupling
    /// step's cost over [`limits::MachineCosts::coupling_step_s`]): the linear-sloshing and
    /// shallow-water constants, which are not measured, are scaled by it.
    pub speed_factor: f64,
    /// See [`limits::MachineCosts::sph2_particle_step_s`]; on 1 and on 2 or more threads.
    pub sph2_particle_step_s: [f64; 2],
    /// See [`limits::MachineCosts::sph3_particle_step_s`]; on 1 and on 2 or more threads.
    pub sph3_particle_step_s: [f64; 2],
    /// Wall time to set up the 2D and the 3D solver, per particle [s].
    pub sph_build_s: [f64; 2],
    /// Memory per 2D SPH particle [bytes].
    pub sph2_bytes_per_particle: f64,
    /// Memory per 3D SPH particle [bytes].
    pub sph3_bytes_per_particle: f64,
    /// Memory of the program itself [bytes].
    pub base_memory_bytes: f64,
    /// Where they come from, in words.
    pub source: String,
    /// Whether they were measured on this machine.
    pub calibrated: bool,
}

/// Room kept on the solver's own arrays for what a run holds besides them (the
/// allocator's slack, the growth of vectors, the neighbour search's scratch).
const MEMORY_ROOM: f64 = 1.5;

impl Costs {
    /// The shipped costs ([`limits::shipped`]), measured elsewhere.
    pub fn constants(why: &str) -> Self {
        let m = limits::shipped();
        let two = |c: f64| [c, c / m.sph_two_thread_speedup];
        Self {
            coupling_step_s: m.coupling_step_s,
            rk4_substep_s: m.rk4_substep_s,
            speed_factor: 1.0,
            sph2_particle_step_s: two(m.sph2_particle_step_s),
            sph3_particle_step_s: two(m.sph3_particle_step_s),
            sph_build_s: [0.0; 2],
            sph2_bytes_per_particle: m.sph2_bytes_per_particle,
            sph3_bytes_per_particle: m.sph3_bytes_per_particle,
            base_memory_bytes: m.base_memory_bytes,
            source: format!("the shipped costs of cases/data/machine_costs.json ({why})"),
            calibrated: false,
        }
    }

    fn from_calibration(c: &Calibration, source: String) -> Self {
        Self {
            coupling_step_s: c.coupling_step_s,
            rk4_substep_s: if c.rk4_substep_s > 0.0 { c.rk4_substep_s } else { limits::shipped().rk4_substep_s },
            speed_factor: c.coupling_step_s / limits::shipped().coupling_step_s,
            sph2_particle_step_s: c.sph2_particle_step_s,
            sph3_particle_step_s: c.sph3_particle_step_s,
            sph_build_s: c.sph_build_s,
            sph2_bytes_per_particle: c.sph2_bytes_per_particle * MEMORY_ROOM,
            sph3_bytes_per_particle: c.sph3_bytes_per_particle * MEMORY_ROOM,
            base_memory_bytes: c.base_memory_bytes,
            source,
            calibrated: true,
        }
    }

    /// What `slosh run` takes: the stored calibration of this machine, else the shipped costs
    /// (a run does not stop to measure).
    pub fn stored_or_constants() -> Self {
        match load() {
            Ok((c, p)) => Self::from_calibration(&c, stored_source(&c, &p)),
            Err(why) => Self::constants(&why),
        }
    }

    /// What `slosh check` takes: the stored calibration of this machine, else one
    /// measured now (and stored), else the shipped costs.
    pub fn for_check() -> Self {
        let why = match load() {
            Ok((c, p)) => return Self::from_calibration(&c, stored_source(&c, &p)),
            Err(why) => why,
        };
        if path().is_none() {
            return Self::constants(&why);
        }
        crate::eprintln!("check: no calibration of this machine ({why}); measuring one (a few seconds)");
        match measure("slosh check").and_then(|c| store(&c).map(|p| (c, p))) {
            Ok((c, p)) => Self::from_calibration(&c, format!("this machine's calibration, measured now and stored in `{}`", p.display())),
            Err(e) => Self::constants(&format!("{why}; measuring failed: {e:#}")),
        }
    }
}

fn stored_source(c: &Calibration, p: &std::path::Path) -> String {
    format!("this machine's calibration by `{}`, stored in `{}`", c.measured_by, p.display())
}

/// The calibration file, or `None` when `SLOSH_CALIBRATION=none`.
pub fn path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("SLOSH_CALIBRATION") {
        return (p != "none").then(|| PathBuf::from(p));
    }
    let cache = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from).or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(cache.join("slosh").join("calibration.json"))
}

/// This machine: its host name, processor model and the cores the program may use.
pub fn machine() -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, m)| m.trim().to_string()))
        .unwrap_or_default();
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    format!("{} / {cpu} / {cores} cores", host.trim())
}

/// The stored calibration of this machine and its file, or why there is none.
pub fn load() -> std::result::Result<(Calibration, PathBuf), String> {
    let p = path().ok_or_else(|| "SLOSH_CALIBRATION=none".to_string())?;
    let text = std::fs::read_to_string(&p).map_err(|_| format!("none stored in `{}`", p.display()))?;
    let c: Calibration = serde_json::from_str(&text).map_err(|e| format!("`{}` cannot be read: {e}", p.display()))?;
    if c.machine != machine() {
        return Err(format!("`{}` is of another machine ({})", p.display(), c.machine));
    }
    let finite = [c.coupling_step_s, c.sph2_particle_step_s[0], c.sph2_particle_step_s[1], c.sph3_particle_step_s[0], c.sph3_particle_step_s[1]];
    if !finite.iter().all(|x| x.is_finite() && *x > 0.0) {
        return Err(format!("`{}` holds a cost that is not a positive number", p.display()));
    }
    Ok((c, p))
}

/// Stores a calibration (whole or not at all) and returns its file.
pub fn store(c: &Calibration) -> Result<PathBuf> {
    let p = path().context("SLOSH_CALIBRATION=none: not stored")?;
    if let Some(dir) = p.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create `{}`", dir.display()))?;
    }
    let tmp = p.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, serde_json::to_string_pretty(c)? + "\n").with_context(|| format!("cannot write `{}`", tmp.display()))?;
    std::fs::rename(&tmp, &p).with_context(|| format!("cannot write `{}`", p.display()))?;
    Ok(p)
}

/// The process's peak resident memory so far [bytes] (VmHWM).
fn peak_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Times SPH steps of `cfg` (2D or 3D, every wall particle) on 1 and 2 threads, in
/// alternating windows for about `seconds` in all, so that both see the same load: (the
/// median s per particle-step on 1 and 2 threads, bytes per particle, set-up time per
/// particle).
fn time_sph(cfg: &slosh_fluid::SphConfig, dim: usize, seconds: f64) -> Result<([f64; 2], f64, f64)> {
    let pools = [rayon::ThreadPoolBuilder::new().num_threads(1).build()?, rayon::ThreadPoolBuilder::new().num_threads(2).build()?];
    let window = seconds / 8.0;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    macro_rules! timed {
        ($s:expr) => {{
            let t_build = Instant::now();
            let mut s = $s;
            s.run_steps(1)?;
            let build = t_build.elapsed().as_secs_f64();
            let particles = (s.particles().len() + s.wall_positions().len()) as f64;
            let mut samples = [Vec::new(), Vec::new()];
            let t0 = Instant::now();
            while t0.elapsed().as_secs_f64() < seconds || samples[0].len() < 3 {
                for (k, pool) in pools.iter().enumerate() {
                    let tk = Instant::now();
                    let mut n = 0usize;
                    while tk.elapsed().as_secs_f64() < window || n < 1 {
                        pool.install(|| s.run_steps(1))?;
                        n += 1;
                    }
                    samples[k].push(tk.elapsed().as_secs_f64() / n as f64 / particles);
                }
            }
            let [one, two] = samples;
            let (one, two) = (median(one), median(two));
            // Two threads are never slower than one for long: a window that says so was
            // another process's.
            Ok::<_, anyhow::Error>(([one, two.min(one)], s.memory_bytes() as f64 / particles, (build / particles - one).max(0.0)))
        }};
    }
    let kin = slosh_fluid::Kinematics::held(0.0, 0.0, 0.0, 0.0);
    if dim == 3 {
        timed!(cfg.build_3d(kin, None).context("calibration set-up")?)
    } else {
        timed!(cfg.build(kin).context("calibration set-up")?)
    }
}

/// Measures this machine's costs (a few seconds): the roll model's tank run for 0.5 s and
/// for 2.5 s (500 and 2500 coupling steps with their rows, in a temporary folder; the
/// latter again with ten RK4 sub-steps a step instead of two), then the SPHERIC tank with
/// water released from a 2 degree tilt in 2D (12 across the fill) and in 3D (8 across,
/// every wall particle).
pub fn measure(by: &str) -> Result<Calibration> {
    let dir = std::env::temp_dir().join(format!("slosh-calibration-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let case_file = dir.join("calibration.json");
    std::fs::write(
        &case_file,
        r#"{ "name": "calibration", "end_time": 2.0, "coupling": { "dt": 0.001 },
             "structure": { "model": "spheric_roll", "mass_motion": { "law": "sinusoid", "amplitude": 0.1, "period": 1.94 } },
             "output": { "plot": false } }"#,
    )?;
    let measured = (|| -> Result<Calibration> {
        // Runs of 0.5 s and 2.5 s: their difference is the steps' cost without the run's
        // fixed costs (building, the summary); 2.5 s again with ten RK4 sub-steps a step
        // instead of two: the sub-step's cost.
        let mut walls = Vec::new();
        for (end, sub) in [(0.5, 0.0005), (2.5, 0.0005), (2.5, 0.0001)] {
            let sets = [format!("end_time={end}"), format!("structure.max_substep={sub}")];
            let case = crate::case::Case::load_with(&case_file, &sets)?;
            let t0 = Instant::now();
            crate::run::run_with(&case, &dir.join("run"), &crate::run::RunOptions { overwrite: true, ..Default::default() })?;
            walls.push((case.n_steps() as f64, t0.elapsed().as_secs_f64()));
        }
        let per_step = (walls[1].1 - walls[0].1) / (walls[1].0 - walls[0].0);
        let rk4_substep_s = ((walls[2].1 - walls[1].1) / (8.0 * walls[1].0)).max(1e-8);
        // Two RK4 sub-steps a step (0.5 ms in 1 ms): the second is costed apart.
        let coupling_step_s = (per_step - rk4_substep_s).max(1e-7);
        let base_memory_bytes = peak_rss_bytes().unwrap_or(limits::shipped().base_memory_bytes);
        let tilt = 2f64.to_radians();
        let fill = slosh_spheric9::data().fill;
        let cfg2 = slosh_fluid::SphConfig { dx: fill / 12.0, phi_fill: tilt, ..Default::default() };
        let (sph2, b2, build2) = time_sph(&cfg2, 2, 1.0)?;
        let cfg3 = slosh_fluid::SphConfig { dx: fill / 8.0, phi_fill: tilt, ..Default::default() };
        let (sph3, b3, build3) = time_sph(&cfg3, 3, 1.2)?;
        let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
        Ok(Calibration {
            machine: machine(),
            measured_by: by.to_string(),
            unix_time_s: now,
            coupling_step_s,
            rk4_substep_s,
            sph2_particle_step_s: sph2,
            sph3_particle_step_s: sph3,
            sph_build_s: [build2, build3],
            sph2_bytes_per_particle: b2,
            sph3_bytes_per_particle: b3,
            base_memory_bytes,
        })
    })();
    let _ = std::fs::remove_dir_all(&dir);
    measured
}
