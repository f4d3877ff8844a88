//! What a run will cost, estimated from the case alone (nothing is allocated), and the
//! limits beyond which a run is refused: `slosh check` prints the estimate, `slosh run`
//! refuses what cannot fit before it starts. The per-step costs are this machine's
//! calibration ([`crate::calibration`]) where there is one; the shipped costs of
//! `cases/data/machine_costs.json` ([`shipped`]) are the fallback.
//!
//! Hard limits (refused even with `--force`): a step count beyond 2^53 (checked when
//! the case is read), more memory than the machine has (RAM and swap). Soft limits
//! (refused unless `--force`): more memory than is available now, more than
//! [`SOFT_STEPS`] coupling steps, more than [`SOFT_WALL_S`] of estimated wall time,
//! more than [`SOFT_OUTPUT_BYTES`] of output.

use anyhow::{bail, Result};
use serde::Deserialize;

pub use crate::calibration::Costs;
use crate::case::{Case, FluidConfig, StructureConfig};
use crate::num::{fmt, sig};

/// Soft limit on coupling steps.
pub const SOFT_STEPS: f64 = 1e8;
/// Soft limit on the estimated wall time [s] (two days).
pub const SOFT_WALL_S: f64 = 2.0 * 86400.0;
/// Soft limit on the output written [bytes].
pub const SOFT_OUTPUT_BYTES: f64 = 50e9;

/// The shipped per-step costs, `cases/data/machine_costs.json` (embedded): what an
/// estimate takes where this machine has no calibration ([`crate::calibration`]; `slosh
/// bench` measures one and stores it).
pub const MACHINE_COSTS_JSON: &str = include_str!("../cases/data/machine_costs.json");

/// The per-step costs measured on the machine the project was developed on (2 cores
/// shared with other builds), as `cases/data/machine_costs.json` holds them: the fallback
/// of [`Costs`] where this machine has no calibration. How each was measured is in the
/// file's `_notes`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineCosts {
    /// What the file is.
    #[serde(rename = "_source")]
    pub source: String,
    /// Wall time of one coupling step of the empty tank (the roll model with two RK4
    /// sub-steps, a CSV row) [s].
    pub coupling_step_s: f64,
    /// Wall time per further RK4 sub-step of a roll model [s].
    pub rk4_substep_s: f64,
    /// Wall time per linear-sloshing mode and coupling step [s] (not calibrated: scaled
    /// by [`Costs::speed_factor`]).
    pub mode_step_s: f64,
    /// Wall time per 2D SPH particle (fluid and wall) and SPH step on one thread [s].
    pub sph2_particle_step_s: f64,
    /// Wall time per shallow-water cell and SSP-RK3 stage [s] (not calibrated: scaled by
    /// [`Costs::speed_factor`]).
    pub sw_cell_stage_s: f64,
    /// Wall time per 3D SPH particle (fluid and kept wall) and SPH step on one thread [s].
    pub sph3_particle_step_s: f64,
    /// Speed-up of the SPH solver on two or more threads.
    pub sph_two_thread_speedup: f64,
    /// How much an SPH step costs with the SPS eddy viscosity over one without (not
    /// calibrated).
    pub sph_sps_cost_factor: f64,
    /// Memory per 2D SPH particle, fluid or wall [bytes], with room.
    pub sph2_bytes_per_particle: f64,
    /// Memory per 3D SPH particle [bytes], with room.
    pub sph3_bytes_per_particle: f64,
    /// Memory per coupling step [bytes]: the roll history kept for the summary and the
    /// plot, with room.
    pub step_bytes: f64,
    /// Memory of the program itself [bytes].
    pub base_memory_bytes: f64,
    /// How each figure was measured, by field.
    #[serde(rename = "_notes")]
    pub notes: std::collections::BTreeMap<String, String>,
}

/// The shipped per-step costs ([`MACHINE_COSTS_JSON`]), read once. (The file is checked by
/// the tests; a malformed one is a build mistake, so this panics on it.)
pub fn shipped() -> &'static MachineCosts {
    static COSTS: std::sync::OnceLock<MachineCosts> = std::sync::OnceLock::new();
    COSTS.get_or_init(|| serde_json::from_str(MACHINE_COSTS_JSON).unwrap_or_else(|e| panic!("cases/data/machine_costs.json: {e}")))
}

/// What a run will cost.
#[derive(Clone, Debug, Default)]
pub struct Cost {
    /// Simulated time [s].
    pub span_s: f64,
    /// Coupling steps.
    pub coupling_steps: f64,
    /// Fluid and wall particles of an SPH liquid.
    pub particles: Option<(f64, f64)>,
    /// SPH steps (estimated from the stability limits at rest), settling included.
    pub fluid_steps: Option<f64>,
    /// The SPH step at rest [s].
    pub fluid_dt: Option<f64>,
    /// RK4 sub-steps of the roll model.
    pub structure_substeps: f64,
    /// Peak memory [bytes].
    pub memory_bytes: f64,
    /// Output written [bytes].
    pub output_bytes: f64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Where the per-step costs come from, in words.
    pub costs_source: String,
}

/// Memory of this machine from /proc/meminfo [bytes]: (available now, RAM + swap).
pub fn machine_memory() -> Option<(f64, f64)> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let get = |key: &str| -> Option<f64> {
        let line = text.lines().find(|l| l.starts_with(key))?;
        let kb: f64 = line[key.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb * 1024.0)
    };
    let avail = get("MemAvailable:")?;
    let total = get("MemTotal:")? + get("SwapTotal:").unwrap_or(0.0);
    Some((avail + get("SwapFree:").unwrap_or(0.0), total))
}

/// Particle counts of the SPH lattice, as `fluid::tank` lays it, without building it: in
/// 2D the fill's rows and the walls' layers around the rectangle; in 3D (`reach`: the
/// case's `wall_reach`, `None` for every wall) the fill repeated across the depth and the
/// box's shell, less the rows above the reach plus the kernel's support.
fn sph_particles(cfg: &slosh_fluid::SphConfig, dimension: u8, reach: Option<f64>) -> (f64, f64) {
    let (len, height, dx) = (cfg.tank.length, cfg.tank.height, cfg.dx);
    let nb = (len / dx).round().max(1.0);
    let rows = (cfg.fill / dx).round().max(1.0);
    let ns = (height / dx).round().max(1.0);
    let layers = (2.0 * cfg.h() / dx - 1e-9).ceil();
    if dimension != 3 {
        return (nb * rows, layers * (2.0 * nb + 2.0 * ns + 4.0 * layers));
    }
    let nz = (cfg.depth / dx).round().max(1.0);
    let shell_row = (nb + 2.0 * layers) * (nz + 2.0 * layers);
    let inner_row = shell_row - nb * nz;
    // Inner rows at bottom + (j + 1/2) height / ns; those at or above the cut are left out.
    let (kept_inner, lid) = match reach {
        Some(r) => (((r + 2.0 * cfg.h()) / (height / ns) - 0.5).ceil().clamp(0.0, ns), if r + 2.0 * cfg.h() > height { layers } else { 0.0 }),
        None => (ns, layers),
    };
    (nb * rows * nz, (layers + lid) * shell_row + kept_inner * inner_row)
}

/// Estimates the cost of running `case` to `until` (or its end) with this machine's
/// stored calibration, else the shipped costs ([`Costs::stored_or_constants`]).
pub fn estimate(case: &Case, until: Option<f64>) -> Cost {
    estimate_with(case, until, &Costs::stored_or_constants())
}

/// Estimates the cost of running `case` to `until` (or its end) with `costs`.
pub fn estimate_with(case: &Case, until: Option<f64>, costs: &Costs) -> Cost {
    let end = until.map_or(case.end_time, |u| u.min(case.end_time));
    let span = (end - case.start_time).max(0.0);
    let dt = case.coupling.dt;
    let steps = (span / dt).ceil();
    let sub = |name: &str| case.coupling.substeps.get(name).copied().unwrap_or(1) as f64;
    let mut c = Cost { span_s: span, coupling_steps: steps, costs_source: costs.source.clone(), ..Default::default() };
    let mut wall = steps * costs.coupling_step_s;
    let mut memory = costs.base_memory_bytes + steps * shipped().step_bytes;
    // The tables the run reads (mass motion, prescribed roll, moment, reference) are held
    // as numbers besides their text while read: about their size each (measured with
    // the SPHERIC record, read twice by the liquid cases).
    let mut tables: Vec<&std::path::Path> = Vec::new();
    match &case.structure {
        StructureConfig::SphericRoll { mass_motion: crate::case::MassMotionConfig::Table { file, .. }, .. } => tables.push(file),
        StructureConfig::Prescribed { motion: crate::case::PrescribedConfig::Table { file, .. } } => tables.push(file),
        _ => {}
    }
    if let Some(FluidConfig::Table { file, .. }) = &case.fluid {
        tables.push(file);
    }
    if let Some(r) = &case.reference {
        tables.push(&r.file);
    }
    memory += tables.iter().filter_map(|f| std::fs::metadata(case.resolve(f)).ok()).map(|m| m.len() as f64).sum::<f64>();
    let every = case.output.every.max(1) as f64;
    let mut output = (steps / every) * 230.0;
    let max_substep = match &case.structure {
        StructureConfig::SphericRoll { max_substep, .. } | StructureConfig::LinearRoll { max_substep, .. } => Some(*max_substep),
        _ => None,
    };
    if let Some(h) = max_substep {
        let per_step = (dt / (h * sub("structure"))).ceil().max(1.0) * sub("structure");
        c.structure_substeps = steps * per_step;
        wall += steps * (per_step - 1.0).max(0.0) * costs.rk4_substep_s;
    }
    if case.coupling.scheme == crate::case::SchemeName::Implicit {
        // Typically a few sweeps per step, one coupling.csv row each.
        wall *= 4.0;
        output += steps * 4.0 * 40.0;
    }
    match &case.fluid {
        Some(f @ FluidConfig::Sph { settling_time, vtk_interval, threads, dimension, wall_reach, turbulence, .. }) => {
            if let Ok(cfg) = f.sph_config() {
                let (n, w) = sph_particles(&cfg, *dimension, *wall_reach);
                let (cost, per_particle) = if *dimension == 3 {
                    (costs.sph3_particle_step_s, costs.sph3_bytes_per_particle)
                } else {
                    (costs.sph2_particle_step_s, costs.sph2_bytes_per_particle)
                };
                let h = cfg.h();
                let nu = cfg.nu + cfg.alpha * h * cfg.c0 / 8.0;
                let mut fdt = cfg.fixed_dt.unwrap_or(cfg.cfl * h / cfg.c0);
                if nu > 0.0 {
                    fdt = fdt.min(0.125 * h * h / nu);
                }
                let fsteps = ((span + settling_time) / fdt).ceil();
                let cost = if *threads >= 2 { cost[1] } else { cost[0] };
                let cost = if turbulence.is_on() { cost * shipped().sph_sps_cost_factor } else { cost };
                wall += fsteps * (n + w) * cost + (n + w) * costs.sph_build_s[usize::from(*dimension == 3)];
                memory += (n + w) * per_particle;
                if let Some(iv) = vtk_interval {
                    output += (span / iv).floor() * (n + w) * 60.0;
                }
                if case.output.checkpoint_every.is_some() || until.is_some() {
                    output += (n + w) * 100.0 + steps * 40.0;
                }
                c.particles = Some((n, w));
                c.fluid_steps = Some(fsteps);
                c.fluid_dt = Some(fdt);
            }
        }
        Some(FluidConfig::LinearSloshing { modes, .. }) => {
            wall += steps * sub("fluid") * *modes as f64 * shipped().mode_step_s * costs.speed_factor;
        }
        Some(FluidConfig::ShallowWater { tank, cells, cfl, time_scheme, .. }) => {
            // The CFL step for shallow-water waves on the fill plus a 1 m/s flow,
            // at least one step of three stages per coupling step.
            let n = *cells as f64;
            let wave = (9.81 * tank.fill).sqrt() + 1.0;
            let sw_dt = (time_scheme.ssp_coefficient() * cfl * tank.length / n / wave).min(dt / sub("fluid"));
            wall += (span / sw_dt).ceil() * 3.0 * n * shipped().sw_cell_stage_s * costs.speed_factor;
        }
        _ => wall += steps * sub("fluid") * costs.rk4_substep_s,
    }
    c.memory_bytes = memory;
    c.output_bytes = output;
    c.wall_s = wall;
    c
}

/// Bytes as text with a binary-ish unit.
pub fn bytes(b: f64) -> String {
    if !(b < 1e18) {
        return format!("{} bytes", sig(b, 4));
    }
    let units = ["bytes", "kB", "MB", "GB", "TB", "PB"];
    let mut v = b;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    if k == 0 {
        format!("{v:.0} {}", units[k])
    } else {
        format!("{v:.1} {}", units[k])
    }
}

/// A duration as text.
pub fn duration(s: f64) -> String {
    if !(s < 1e9) {
        format!("{} s", sig(s, 4))
    } else if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else if s < 172800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86400.0)
    }
}

/// A count as text (four digits and an exponent for huge counts).
pub fn count(n: f64) -> String {
    if n < 1e7 {
        format!("{n:.0}")
    } else {
        sig(n, 4)
    }
}

impl Cost {
    /// The estimate as JSON: `wall_time_s`, `peak_memory_mb` (10^6 bytes), `output_bytes`,
    /// the counts, and `costs_from`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "wall_time_s": self.wall_s,
            "peak_memory_mb": self.memory_bytes / 1e6,
            "output_bytes": self.output_bytes,
            "span_s": self.span_s,
            "coupling_steps": self.coupling_steps,
            "roll_substeps": self.structure_substeps,
            "particles": self.particles.map(|(n, w)| serde_json::json!({ "fluid": n, "wall": w })),
            "sph_steps": self.fluid_steps,
            "sph_dt_s": self.fluid_dt,
            "costs_from": self.costs_source,
        })
    }

    /// The estimate as lines of text.
    pub fn report(&self) -> String {
        let mut s = format!(
            "  coupling steps:   {} ({} s)\n",
            count(self.coupling_steps),
            fmt(self.span_s)
        );
        if self.structure_substeps > 0.0 {
            s += &format!("  roll sub-steps:   {}\n", count(self.structure_substeps));
        }
        if let Some((n, w)) = self.particles {
            s += &format!("  particles:        {} fluid + {} wall\n", count(n), count(w));
        }
        if let (Some(f), Some(dt)) = (self.fluid_steps, self.fluid_dt) {
            s += &format!("  SPH steps:        {} (about {} s each, at rest)\n", count(f), sig(dt, 4));
        }
        s += &format!("  memory:           {} (estimated peak)\n", bytes(self.memory_bytes));
        s += &format!("  output:           {}\n", bytes(self.output_bytes));
        s += &format!("  wall time:        {} (estimated)\n", duration(self.wall_s));
        s += &format!("  per-step costs:   {}\n", self.costs_source);
        s
    }

    /// Refuses what cannot fit: hard limits always, soft limits unless `force`.
    pub fn enforce(&self, force: bool) -> Result<()> {
        let mem = machine_memory();
        if let Some((_, total)) = mem {
            if self.memory_bytes > total {
                bail!(
                    "the run needs about {} of memory{}, more than this machine has ({} of RAM and swap): refused",
                    bytes(self.memory_bytes),
                    self.what_uses_memory(),
                    bytes(total)
                );
            }
        }
        if force {
            return Ok(());
        }
        let soft = |what: String| anyhow::anyhow!("{what}; pass --force to run it anyway");
        if let Some((avail, _)) = mem {
            if self.memory_bytes > avail {
                return Err(soft(format!(
                    "the run needs about {} of memory{}, more than is available now ({})",
                    bytes(self.memory_bytes),
                    self.what_uses_memory(),
                    bytes(avail)
                )));
            }
        }
        if self.coupling_steps > SOFT_STEPS {
            return Err(soft(format!(
                "the run has {} coupling steps, more than the limit of {}",
                count(self.coupling_steps),
                count(SOFT_STEPS)
            )));
        }
        if self.wall_s > SOFT_WALL_S {
            return Err(soft(format!(
                "the run would take about {} of wall time, more than the limit of {}",
                duration(self.wall_s),
                duration(SOFT_WALL_S)
            )));
        }
        if self.output_bytes > SOFT_OUTPUT_BYTES {
            return Err(soft(format!(
                "the run would write about {}, more than the limit of {}",
                bytes(self.output_bytes),
                bytes(SOFT_OUTPUT_BYTES)
            )));
        }
        Ok(())
    }

    fn what_uses_memory(&self) -> String {
        match self.particles {
            Some((n, w)) => format!(" ({} particles, {} coupling steps)", count(n + w), count(self.coupling_steps)),
            None => format!(" ({} coupling steps)", count(self.coupling_steps)),
        }
    }
}
