//! The case file: a JSON description of one run, read with serde.
//!
//! Unknown fields are errors; relative paths are relative to the case file's folder.
//! [`Case::load_with`] parses and validates; errors name the file, the field and, for
//! syntax and type errors, the line and column.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use slosh_coupler::{AcceleratorConfig, OnNonConvergence, Predictor, ResidualNorm};
use slosh_structure::{LinearRollParams, RollParams};

/// A whole case.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Name of the case (the default output folder is `results/<name>/`).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Start time [s].
    #[serde(default)]
    pub start_time: f64,
    /// End time [s].
    pub end_time: f64,
    /// The coupling scheme and step.
    pub coupling: CouplingConfig,
    /// The structural model in the structure slot.
    pub structure: StructureConfig,
    /// The component in the fluid slot; none for an empty tank (Q_fluid = 0).
    #[serde(default)]
    pub fluid: Option<FluidConfig>,
    /// Explicit connections `[from, to]` as `component.variable`; by default the
    /// fluid's `Q_fluid` feeds the structure's, and the structure's roll kinematics feed
    /// the fluid's inputs of the same names.
    #[serde(default)]
    pub connections: Option<Vec<[String; 2]>>,
    /// A measured roll history to compare with.
    #[serde(default)]
    pub reference: Option<ReferenceConfig>,
    /// What to write.
    #[serde(default)]
    pub output: OutputConfig,
    /// The folder of the case file (set by `load`).
    #[serde(skip)]
    pub dir: PathBuf,
    /// The case file and the `--set` overrides it was loaded with (set by `load_with`;
    /// checkpoints name them so that `--resume` rebuilds the same case).
    #[serde(skip)]
    pub source: Option<(PathBuf, Vec<String>)>,
}

/// The coupling scheme.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// `explicit_serial` (staggered Gauss-Seidel), `explicit_parallel` (Jacobi) or
    /// `implicit` (sub-iterations to convergence).
    #[serde(default)]
    pub scheme: SchemeName,
    /// Coupling step [s].
    pub dt: f64,
    /// Extrapolation of the lagged interface values: `constant`, `linear`, `quadratic`.
    #[serde(default)]
    pub predictor: Predictor,
    /// Internal steps per coupling step, by component name (multirate), e.g.
    /// `{ "fluid": 4 }`; 1 for components not named.
    #[serde(default)]
    pub substeps: std::collections::BTreeMap<String, usize>,
    /// Settings of the implicit scheme (ignored by the explicit ones).
    #[serde(default)]
    pub implicit: ImplicitConfig,
    /// Whether an input that changes over a step reaches the components that accept
    /// input derivatives as a ramp (`true`, the default), or every component gets its
    /// end value held over the step (`false`), as an FMI 3.0 FMU or a master that holds
    /// its inputs does, so that a native run compares with those to the bit.
    #[serde(default = "default_input_derivatives")]
    pub input_derivatives: bool,
}

fn default_input_derivatives() -> bool {
    true
}

/// Settings of the implicit scheme.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImplicitConfig {
    /// At most this many sweeps per coupling step.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// Tolerances on the roll kinematics' fixed-point residual and the moment's change.
    #[serde(default)]
    pub convergence: ResidualNorm,
    /// `error` (stop) or `warn` (accept the last iterate and go on).
    #[serde(default)]
    pub on_nonconvergence: OnNonConvergence,
    /// `constant_relaxation`, `aitken` or `iqn_ils`, with their settings.
    #[serde(default = "default_accelerator")]
    pub accelerator: AcceleratorConfig,
}

fn default_max_iterations() -> usize {
    50
}

fn default_accelerator() -> AcceleratorConfig {
    AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 8, filter: 1e-8 }
}

impl Default for ImplicitConfig {
    fn default() -> Self {
        Self {
            max_iterations: default_max_iterations(),
            convergence: ResidualNorm::default(),
            on_nonconvergence: OnNonConvergence::default(),
            accelerator: default_accelerator(),
        }
    }
}

/// Names of the coupling schemes.
#[derive(Clone, Copy, Debug, Deserialize, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SchemeName {
    /// Staggered Gauss-Seidel.
    #[default]
    ExplicitSerial,
    /// Jacobi.
    ExplicitParallel,
    /// Gauss-Seidel sub-iterations until the interface converges.
    Implicit,
}

/// Initial roll state.
#[derive(Clone, Copy, Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialRoll {
    /// Initial angle [deg].
    #[serde(default)]
    pub phi_deg: f64,
    /// Initial rate [deg/s].
    #[serde(default)]
    pub phi_dot_deg_s: f64,
}

fn default_substep() -> f64 {
    5e-4
}

/// The structure slot.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum StructureConfig {
    /// The SPHERIC Test 9 roll model with the moving mass.
    SphericRoll {
        /// Mechanical parameters; the benchmark's by default.
        #[serde(default)]
        params: RollParams,
        /// The mass-motion law.
        mass_motion: MassMotionConfig,
        /// Initial state.
        #[serde(default)]
        initial: InitialRoll,
        /// Largest RK4 sub-step inside a coupling step [s].
        #[serde(default = "default_substep")]
        max_substep: f64,
    },
    /// A prescribed roll motion (the fluid runs alone; Q_fluid is only recorded).
    Prescribed {
        /// The law.
        motion: PrescribedConfig,
    },
    /// A linear mass-spring-damper in roll.
    LinearRoll {
        /// Its parameters.
        params: LinearRollParams,
        /// Initial state.
        #[serde(default)]
        initial: InitialRoll,
        /// Largest RK4 sub-step [s].
        #[serde(default = "default_substep")]
        max_substep: f64,
    },
    /// An FMI 2.0 or 3.0 co-simulation FMU (for instance one made by `slosh fmu export`, or
    /// by PythonFMU), with its variables connected by name.
    Fmu(FmuSlot),
}

/// An FMU in a slot (`structure` or `fluid` with `"model": "fmu"`).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSlot {
    /// The `.fmu` file.
    pub file: PathBuf,
    /// Values for its variables by name, set before initialisation: numbers for
    /// reals, integers and enumerations, booleans, strings.
    #[serde(default)]
    pub parameters: std::collections::BTreeMap<String, slosh_fmu::ParamValue>,
    /// Pass `loggingOn` to the FMU.
    #[serde(default)]
    pub logging: bool,
    /// The Python whose libpython a PythonFMU-built FMU needs [default: $SLOSH_PYTHON, else python3].
    #[serde(default)]
    pub python: Option<PathBuf>,
}

/// A prescribed roll law.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PrescribedConfig {
    /// Held at a fixed angle.
    Fixed {
        /// Angle [deg].
        phi_deg: f64,
    },
    /// `phi = A sin(2 pi t / T + phase)`, with an optional smooth ramp.
    Sinusoid {
        /// Amplitude [deg].
        amplitude_deg: f64,
        /// Period [s].
        period: f64,
        /// Phase [deg].
        #[serde(default)]
        phase_deg: f64,
        /// Ramp time [s].
        #[serde(default)]
        ramp: f64,
    },
    /// A table phi(t) in degrees, differentiated by local quadratic least squares.
    Table {
        /// CSV file.
        file: PathBuf,
        /// Time column.
        #[serde(default = "default_time_column")]
        time_column: String,
        /// Roll column [deg].
        column: String,
        /// Half-width of the smoothing window [s].
        #[serde(default = "default_half_window")]
        half_window: f64,
        /// A table that ends before the run: an error (default) or `hold` its last value.
        #[serde(default)]
        beyond_end: BeyondEnd,
    },
}

/// What a table that does not cover the run does outside its times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeyondEnd {
    /// Refuse the run.
    #[default]
    Error,
    /// Hold the first and last values.
    Hold,
}

/// Checks that every table that drives the run (mass motion, prescribed roll,
/// moment) covers it from `start_time` to `end_time`, unless it says `"beyond_end": "hold"`.
pub fn check_tables(case: &Case) -> Result<()> {
    let mut tables: Vec<(&str, &Path, &str, BeyondEnd)> = Vec::new();
    let default_t = "t_s";
    match &case.structure {
        StructureConfig::SphericRoll { mass_motion: MassMotionConfig::Table { file, columns, beyond_end, period }, .. } => {
            if *beyond_end != BeyondEnd::Hold {
                match period {
                    // The table as it will be played, stretched. A table that cannot be
                    // read is left to the run's start, which names its file and line.
                    Some(p) => {
                        if let Ok(table) = crate::build::mass_table(case, file, columns.as_ref(), Some(*p)) {
                            let (first, last) = table.time_range();
                            check_cover(case, "structure.mass_motion", &case.resolve(file), first, last, true)?;
                        }
                    }
                    None => {
                        let t = columns.as_ref().map_or(default_t, |c| c.t.as_str());
                        tables.push(("structure.mass_motion", file, t, *beyond_end));
                    }
                }
            }
        }
        StructureConfig::Prescribed { motion: PrescribedConfig::Table { file, time_column, beyond_end, .. } } => {
            tables.push(("structure.motion", file, time_column, *beyond_end));
        }
        _ => {}
    }
    if let Some(FluidConfig::Table { file, time_column, beyond_end, .. }) = &case.fluid {
        tables.push(("fluid", file, time_column, *beyond_end));
    }
    for (field, file, col, beyond) in tables {
        if beyond == BeyondEnd::Hold {
            continue;
        }
        let path = case.resolve(file);
        let t = slosh_structure::read_csv_columns(&path, &[col]).with_context(|| field.to_string())?.pop().unwrap_or_default();
        let (Some(first), Some(last)) = (t.first().copied(), t.last().copied()) else {
            bail!("`{field}.file`: `{}` has no rows", path.display());
        };
        check_cover(case, field, &path, first, last, false)?;
    }
    Ok(())
}

/// Refuses a table whose times `first..last` do not cover the run.
fn check_cover(case: &Case, field: &str, path: &Path, first: f64, last: f64, stretched: bool) -> Result<()> {
    let tol = 1e-9 * case.end_time.abs().max(1.0);
    if last < case.end_time - tol || first > case.start_time + tol {
        let played = if stretched { format!(" (played at `{field}.period`)") } else { String::new() };
        bail!(
            "`{field}.file`: `{}` covers {} s to {} s{played}, the run {} s to {} s: a table shorter than the run would be held \
             at its end value; shorten the run or set `{field}.beyond_end` to \"hold\"",
            path.display(),
            crate::num::fmt(first),
            crate::num::fmt(last),
            crate::num::fmt(case.start_time),
            crate::num::fmt(case.end_time)
        );
    }
    Ok(())
}

fn default_half_window() -> f64 {
    0.05
}

/// The liquid: a preset name (`"water"`, `"oil"`, `"glycerin"`: the liquids of the
/// benchmark's data, [`slosh_spheric9::data`], SPEC values at 19 C) or explicit
/// properties (`{"density": ..., "dynamic_viscosity": ...}`, no other field).
#[derive(Clone, Debug)]
pub enum LiquidConfig {
    /// A preset.
    Preset(String),
    /// Explicit properties.
    Custom {
        /// Density [kg/m3].
        density: f64,
        /// Dynamic viscosity [Pa s].
        dynamic_viscosity: f64,
    },
}

/// The explicit properties of a liquid, as the case file writes them.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CustomLiquid {
    density: f64,
    dynamic_viscosity: f64,
}

/// A string is a preset, an object explicit properties; written by hand (not an
/// untagged enum) so that an unknown or misspelt property is named, with its path.
impl<'de> Deserialize<'de> for LiquidConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = LiquidConfig;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                let presets: Vec<String> = slosh_spheric9::data().liquid_names().map(|n| format!("{n:?}")).collect();
                write!(f, "a preset ({}) or an object {{\"density\": ..., \"dynamic_viscosity\": ...}}", presets.join(", "))
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> std::result::Result<LiquidConfig, E> {
                Ok(LiquidConfig::Preset(s.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> std::result::Result<LiquidConfig, A::Error> {
                let c = CustomLiquid::deserialize(serde::de::value::MapAccessDeserializer::new(map))?;
                Ok(LiquidConfig::Custom { density: c.density, dynamic_viscosity: c.dynamic_viscosity })
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The range of liquid densities a case may give [kg/m3] (a light oil to mercury, with room).
pub const DENSITY_RANGE: (f64, f64) = (100.0, 25_000.0);
/// The range of dynamic viscosities a case may give [Pa s] (none to a thick syrup, with room).
pub const VISCOSITY_RANGE: (f64, f64) = (0.0, 1000.0);

impl LiquidConfig {
    /// (density, kinematic viscosity).
    pub fn properties(&self) -> Result<(f64, f64)> {
        Ok(match self {
            LiquidConfig::Preset(n) => {
                let data = slosh_spheric9::data();
                let Ok(l) = data.liquid(n) else {
                    bail!("`fluid.liquid` = {n:?}: unknown preset ({})", data.liquid_names().collect::<Vec<_>>().join(", "));
                };
                (l.density, l.kinematic_viscosity())
            }
            LiquidConfig::Custom { density, dynamic_viscosity } => {
                let (d0, d1) = DENSITY_RANGE;
                let within = |lo: f64, hi: f64| format!("must be from {} to {}", crate::num::fmt(lo), crate::num::fmt(hi));
                check("fluid.liquid.density", *density, (d0..=d1).contains(density), &(within(d0, d1) + " kg/m3"))?;
                let (v0, v1) = VISCOSITY_RANGE;
                check("fluid.liquid.dynamic_viscosity", *dynamic_viscosity, (v0..=v1).contains(dynamic_viscosity), &(within(v0, v1) + " Pa s"))?;
                (*density, dynamic_viscosity / density)
            }
        })
    }
}

/// Tank geometry (defaults: the SPHERIC Test 9 tank).
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankConfig {
    /// Inner length [m].
    #[serde(default = "d_len")]
    pub length: f64,
    /// Inner height [m].
    #[serde(default = "d_height")]
    pub height: f64,
    /// Height of the roll axis O above the bottom [m].
    #[serde(default = "d_axis")]
    pub axis_height: f64,
    /// Out-of-plane depth [m].
    #[serde(default = "d_depth")]
    pub depth: f64,
    /// Fill depth [m].
    #[serde(default = "d_fill")]
    pub fill: f64,
}

// The benchmark's figures ([`slosh_spheric9::data`]).
fn d_len() -> f64 {
    slosh_spheric9::data().tank.length
}
fn d_height() -> f64 {
    slosh_spheric9::data().tank.height
}
fn d_axis() -> f64 {
    slosh_spheric9::data().tank.axis_height
}
fn d_depth() -> f64 {
    slosh_spheric9::data().tank.depth
}
fn d_fill() -> f64 {
    slosh_spheric9::data().fill
}

impl Default for TankConfig {
    fn default() -> Self {
        Self { length: d_len(), height: d_height(), axis_height: d_axis(), depth: d_depth(), fill: d_fill() }
    }
}

/// The SPH resolution: a spacing or a count across the fill depth.
#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ResolutionConfig {
    /// Particle spacing [m].
    Dx(f64),
    /// Particles across the fill depth.
    ParticlesAcrossDepth(f64),
}

fn d_h_ratio() -> f64 {
    1.6
}
fn d_c0() -> f64 {
    20.0
}
fn d_delta() -> f64 {
    0.1
}
fn d_alpha() -> f64 {
    0.005
}
fn d_cfl() -> f64 {
    0.25
}
fn d_g() -> f64 {
    slosh_spheric9::data().gravity
}
/// Which moment the SPH liquid reports to the coupling.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MomentOutput {
    /// The moment at the communication point.
    #[default]
    Instant,
    /// The mean moment over the last coupling step.
    StepMean,
}

fn d_threads() -> usize {
    2
}
fn d_dimension() -> u8 {
    2
}

/// Columns of a mass-motion table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassColumns {
    /// Time [s].
    pub t: String,
    /// Position [m].
    pub xi: String,
    /// Velocity [m/s].
    pub xi_dot: String,
    /// Acceleration [m/s^2].
    pub xi_ddot: String,
}

/// How the mass moves along the rail.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MassMotionConfig {
    /// A table of t, xi, xi', xi'' (the measured record by default columns).
    Table {
        /// CSV file.
        file: PathBuf,
        /// Column names; the measured record's by default.
        #[serde(default)]
        columns: Option<MassColumns>,
        /// A table that ends before the run: an error (default) or `hold` its last value.
        #[serde(default)]
        beyond_end: BeyondEnd,
        /// Play the table at this mean period [s] (its shape kept, time stretched,
        /// velocity and acceleration rescaled); absent: as recorded. The table's own
        /// mean period is that of the up-crossings of xi through zero (1.957 s for the
        /// measured record).
        #[serde(default)]
        period: Option<f64>,
    },
    /// `xi = A sin(2 pi t / T + phase)` with an optional ramp.
    Sinusoid {
        /// Amplitude [m] (negative starts towards -x).
        amplitude: f64,
        /// Period [s].
        period: f64,
        /// Phase [deg].
        #[serde(default)]
        phase_deg: f64,
        /// Ramp time [s].
        #[serde(default)]
        ramp: f64,
    },
    /// The mass held still.
    Still {
        /// Position [m].
        #[serde(default)]
        xi: f64,
    },
}

/// The fluid slot.
#[derive(Clone, Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FluidConfig {
    /// The SPH liquid (2D weakly-compressible SPH in the tank frame).
    Sph {
        /// Tank geometry and fill; the SPHERIC tank with 92 mm by default.
        #[serde(default)]
        tank: TankConfig,
        /// The liquid.
        liquid: LiquidConfig,
        /// Resolution, e.g. `{"particles_across_depth": 16}` or `{"dx": 0.003}`.
        resolution: ResolutionConfig,
        /// Smoothing length over spacing.
        #[serde(default = "d_h_ratio")]
        h_over_dx: f64,
        /// Sound speed [m/s] (20 m/s is 10-20 times the sloshing speeds of 92 mm).
        #[serde(default = "d_c0")]
        sound_speed: f64,
        /// Density diffusion coefficient.
        #[serde(default = "d_delta")]
        delta: f64,
        /// Artificial viscosity alpha: 0.005 by default, whose viscosity alpha h c0 / 8
        /// scales with the resolution (1.5e-4 m2/s at 12 particles across the depth with
        /// h = 1.6 dx); it quiets the particle noise of the disordered arrangement.
        #[serde(default = "d_alpha")]
        artificial_viscosity: f64,
        /// Courant number.
        #[serde(default = "d_cfl")]
        cfl: f64,
        /// A forced SPH time step [s] (checked against the stability limit).
        #[serde(default)]
        time_step: Option<f64>,
        /// The SPH time scheme: `symplectic` (the default: two force evaluations per
        /// step) or `pec` (predict-evaluate-correct: the same predictor and corrector
        /// with one force evaluation per step, the predictor taking the previous
        /// midpoint's rates).
        #[serde(default)]
        time_scheme: slosh_fluid::SphTimeScheme,
        /// The turbulence closure: `{"model": "none"}` (the default) or `{"model":
        /// "sps"}`, the sub-particle-scale eddy viscosity of Dalrymple & Rogers (2006)
        /// with DualSPHysics' constants (`smagorinsky` 0.12, `isotropic` 0.0066, either
        /// may be given).
        #[serde(default)]
        turbulence: slosh_fluid::Turbulence,
        /// Gravity [m/s2].
        #[serde(default = "d_g")]
        gravity: f64,
        /// Damped settling before the start [s].
        #[serde(default)]
        settling_time: f64,
        /// Interval of VTK snapshots [s]; none by default.
        #[serde(default)]
        vtk_interval: Option<f64>,
        /// Rayon threads.
        #[serde(default = "d_threads")]
        threads: usize,
        /// Friction of the front and back walls (the tank's depth), a 2D model:
        /// `{"enabled": true}` evaluates it at the first sloshing frequency, or give
        /// `"omega"` [rad/s]. Off by default.
        #[serde(default)]
        depth_friction: slosh_fluid::depth_friction::DepthFriction,
        /// What `Q_fluid` hands to the structure: `instant` (the moment at the
        /// communication point, the default) or `step_mean` (its mean over the last
        /// coupling step: the exact impulse, one step late).
        #[serde(default)]
        moment: MomentOutput,
        /// 2 (the default: the tank's section, moments times `tank.depth`) or 3 (the
        /// tank a box with real front and back walls `tank.depth` apart).
        #[serde(default = "d_dimension")]
        dimension: u8,
        /// 3D only: the height above the bottom [m] that the liquid stays below; the
        /// wall particles more than a kernel support above it (the lid among them) are
        /// left out, and a particle rising above it stops the run with an error. None
        /// (the default) keeps every wall particle.
        #[serde(default)]
        wall_reach: Option<f64>,
    },
    /// A prescribed moment history `Q_fluid(t)` from a table (no liquid is simulated).
    Table {
        /// CSV file.
        file: PathBuf,
        /// Time column.
        #[serde(default = "default_time_column")]
        time_column: String,
        /// Moment column [N m].
        column: String,
        /// A table that ends before the run: an error (default) or `hold` its last value.
        #[serde(default)]
        beyond_end: BeyondEnd,
    },
    /// Linear potential-flow sloshing: the tank's antisymmetric modes as damped
    /// oscillators ([`slosh_fluid::linear_sloshing`]); exact for small waves.
    LinearSloshing {
        /// Tank geometry and fill; the SPHERIC tank with 92 mm by default.
        #[serde(default)]
        tank: TankConfig,
        /// The liquid.
        liquid: LiquidConfig,
        /// Number of modes kept.
        #[serde(default = "d_modes")]
        modes: usize,
        /// The modes' damping: `{"model": "boundary_layer"}` (laminar Stokes layers on
        /// every wall, the default), `{"model": "ratio", "zeta": 0.02}` or `{"model": "none"}`.
        #[serde(default = "d_modal_damping")]
        damping: slosh_fluid::linear_sloshing::ModalDamping,
        /// Gravity [m/s2].
        #[serde(default = "d_g")]
        gravity: f64,
    },
    /// Nonlinear shallow water in the tank frame ([`slosh_fluid::shallow_water`]): finite
    /// volumes, HLL, MUSCL, SSP-RK3, wetting and drying; the fast model of the hierarchy.
    ShallowWater {
        /// Tank geometry and fill; the SPHERIC tank with 92 mm by default.
        #[serde(default)]
        tank: TankConfig,
        /// The liquid.
        liquid: LiquidConfig,
        /// Number of cells along the tank.
        #[serde(default = "d_sw_cells")]
        cells: usize,
        /// Courant number of the SSP-RK3 steps (per stage).
        #[serde(default = "d_sw_cfl")]
        cfl: f64,
        /// Time integration: `ssp_rk3` (default, third order) or `ssp_rk32` (second
        /// order, three stages of half the step: steps twice as long at the same
        /// Courant number per stage).
        #[serde(default)]
        time_scheme: slosh_fluid::SwTimeScheme,
        /// Friction of the bottom and the front/back walls: `laminar` (default),
        /// `turbulent`, `thin_layer` (the thin-layer limit, damping only; a comparison
        /// option) or `none`.
        #[serde(default)]
        friction: slosh_fluid::SwFriction,
        /// Tune the first mode to the exact linear frequency (off by default).
        #[serde(default)]
        dispersion_correction: bool,
        /// Add the vertical inertia's moment that the hydrostatic pressure misses (off by
        /// default).
        #[serde(default)]
        vertical_inertia: bool,
        /// Gravity [m/s2].
        #[serde(default = "d_g")]
        gravity: f64,
    },
    /// The liquid frozen as a rigid body: `Q = -I_a phi'' + m g (y_c sin(phi) - x_c cos(phi))`.
    RigidLiquid {
        /// Its moment of inertia about O, `I_a` [kg m^2].
        added_inertia: f64,
        /// Its mass [kg].
        mass: f64,
        /// Centre of mass, x in the tank frame [m].
        com_x: f64,
        /// Centre of mass, y in the tank frame (negative below O) [m].
        com_y: f64,
        /// Gravity [m/s^2].
        #[serde(default = "default_g")]
        g: f64,
    },
    /// An FMI 2.0 or 3.0 co-simulation FMU (for instance a liquid FMU written by
    /// `slosh fmu export --slot fluid`), with its variables connected by name: by default
    /// its output `Q_fluid` to the structure and the structure's outputs to its inputs of
    /// the same names (`phi`, `phi_dot`, `phi_ddot`).
    Fmu(FmuSlot),
}

fn d_sw_cells() -> usize {
    200
}
fn d_sw_cfl() -> f64 {
    0.45
}
fn d_modes() -> usize {
    32
}
fn d_modal_damping() -> slosh_fluid::linear_sloshing::ModalDamping {
    slosh_fluid::linear_sloshing::ModalDamping::BoundaryLayer
}

fn default_g() -> f64 {
    9.81
}

fn default_time_column() -> String {
    "t_s".into()
}

/// A measured roll history.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceConfig {
    /// CSV file.
    pub file: PathBuf,
    /// Time column [s].
    #[serde(default = "default_time_column")]
    pub time_column: String,
    /// Roll column.
    pub column: String,
    /// Unit of the roll column: `deg` or `rad`.
    #[serde(default = "default_unit")]
    pub unit: String,
    /// Label in plots and summaries.
    #[serde(default)]
    pub label: Option<String>,
}

fn default_unit() -> String {
    "deg".into()
}

/// What a run writes.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Write a row of `timeseries.csv` every this many coupling steps.
    #[serde(default = "one")]
    pub every: usize,
    /// Draw `roll.png`.
    #[serde(default = "yes")]
    pub plot: bool,
    /// Write a checkpoint every this many seconds of simulated time (none by default).
    #[serde(default)]
    pub checkpoint_every: Option<f64>,
}

fn one() -> usize {
    1
}
fn yes() -> bool {
    true
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self { every: 1, plot: true, checkpoint_every: None }
    }
}

/// Sets `key.path=value` in a JSON document, creating objects along the path: the value
/// is JSON when it parses, a string when it is a bare word (`water`, `data/x.csv`), and
/// otherwise an error naming the key.
pub fn apply_override(doc: &mut serde_json::Value, spec: &str) -> Result<()> {
    let (key, value) = spec.split_once('=').ok_or_else(|| anyhow::anyhow!("expected KEY=VALUE"))?;
    let value = crate::case_read::override_value(key, value)?;
    let mut node = doc;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        if part.is_empty() {
            bail!("empty component in key `{key}`");
        }
        if !node.is_object() {
            if node.is_null() {
                *node = serde_json::json!({});
            } else {
                bail!("`{}` is not an object", parts[..i].join("."));
            }
        }
        let map = node.as_object_mut().expect("checked above");
        if i + 1 == parts.len() {
            map.insert(part.to_string(), value);
            return Ok(());
        }
        node = map.entry(part.to_string()).or_insert(serde_json::Value::Null);
    }
    Ok(())
}

/// The largest step count that an f64 holds exactly (2^53).
pub const MAX_COUNTABLE_STEPS: f64 = 9_007_199_254_740_992.0;

fn check(field: &str, value: f64, ok: bool, why: &str) -> Result<()> {
    let v = crate::num::fmt(value);
    if !value.is_finite() {
        bail!("`{field}` = {v} is not a finite number");
    }
    if !ok {
        bail!("`{field}` = {v}: {why}");
    }
    Ok(())
}

/// The range of the tank's sizes (length, height, depth) a case may give [m].
pub const SIZE_RANGE: (f64, f64) = (1e-3, 1000.0);
/// The largest gravity a case may give [m/s2].
pub const MAX_GRAVITY: f64 = 1000.0;

/// Refuses a tank, liquid or gravity beyond the stated ranges ([`SIZE_RANGE`],
/// [`DENSITY_RANGE`], [`VISCOSITY_RANGE`], [`MAX_GRAVITY`]; the fill positive and at most
/// the tank's height, the axis within [`SIZE_RANGE`]'s largest size of the bottom).
fn check_physical(tank: &TankConfig, liquid: &LiquidConfig, gravity: f64) -> Result<()> {
    let (lo, hi) = SIZE_RANGE;
    let size = format!("must be from {} to {} m", crate::num::fmt(lo), crate::num::fmt(hi));
    for (name, v) in [("length", tank.length), ("height", tank.height), ("depth", tank.depth)] {
        check(&format!("fluid.tank.{name}"), v, (lo..=hi).contains(&v), &size)?;
    }
    check("fluid.tank.fill", tank.fill, tank.fill > 0.0 && tank.fill <= tank.height, "must be positive and at most `fluid.tank.height`")?;
    check("fluid.tank.axis_height", tank.axis_height, tank.axis_height.abs() <= hi, &format!("must be within {} m of the bottom", crate::num::fmt(hi)))?;
    check("fluid.gravity", gravity, (0.0..=MAX_GRAVITY).contains(&gravity), &format!("must be from 0 to {} m/s2", crate::num::fmt(MAX_GRAVITY)))?;
    liquid.properties()?;
    Ok(())
}

impl Case {
    /// The case file as a JSON document with `overrides` (`KEY=VALUE`) applied, before
    /// it is read into a [`Case`] (a syntax error names the line and column).
    pub fn document(path: &Path, overrides: &[String]) -> Result<serde_json::Value> {
        Ok(Self::text_and_document(path, overrides)?.1)
    }

    fn text_and_document(path: &Path, overrides: &[String]) -> Result<(String, serde_json::Value)> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read case file `{}`", path.display()))?;
        let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        for o in overrides {
            apply_override(&mut v, o).with_context(|| format!("override `{o}`"))?;
        }
        Ok((text, v))
    }

    /// Reads a case file, applies overrides `a.b.c=VALUE` (VALUE is JSON, or a bare
    /// word as a string), then parses and validates it. An error names the field by its
    /// path, says in words what it takes, and gives its line and column (or the override
    /// that set it).
    pub fn load_with(path: &Path, overrides: &[String]) -> Result<Self> {
        let (text, doc) = Self::text_and_document(path, overrides)?;
        if let Some(obj) = doc.as_object() {
            if !obj.contains_key("name") && !obj.is_empty() && obj.keys().all(|k| k.starts_with('_') || k.contains('.')) {
                bail!(
                    "`{}` is a preset (a file of overrides), not a case: give it with a case, e.g. `slosh check cases/spheric9_water.json --preset {}`",
                    path.display(),
                    path.file_stem().and_then(|s| s.to_str()).unwrap_or("NAME")
                );
            }
        }
        let mut case: Case = crate::case_read::read(path, &text, doc, overrides)?;
        case.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        case.source = Some((path.to_path_buf(), overrides.to_vec()));
        case.validate().with_context(|| format!("{}: invalid case", path.display()))?;
        Ok(case)
    }

    /// A path from the case file, relative to the case file's folder.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.dir.join(p)
        }
    }

    /// Checks values that serde cannot: ranges, physical signs, files that must exist.
    pub fn validate(&self) -> Result<()> {
        if self.name.trim().is_empty() || self.name.contains(['/', '\\']) {
            bail!("`name` = {:?} must be a non-empty name without slashes", self.name);
        }
        check("start_time", self.start_time, true, "")?;
        check("end_time", self.end_time, self.end_time > self.start_time, "must be after start_time")?;
        check("coupling.dt", self.coupling.dt, self.coupling.dt > 0.0, "must be positive")?;
        check(
            "coupling.dt",
            self.coupling.dt,
            self.coupling.dt <= self.end_time - self.start_time,
            "is longer than the run",
        )?;
        self.check_step_count()?;
        if let Some(c) = self.output.checkpoint_every {
            check("output.checkpoint_every", c, c > 0.0, "must be positive")?;
        }
        if self.coupling.scheme == SchemeName::Implicit {
            let imp = &self.coupling.implicit;
            if imp.max_iterations == 0 {
                bail!("`coupling.implicit.max_iterations` must be at least 1");
            }
            imp.convergence.validate().map_err(|e| anyhow::anyhow!("`coupling.implicit.convergence`: {e}"))?;
            imp.accelerator.validate().map_err(|e| anyhow::anyhow!("`coupling.implicit.accelerator`: {e}"))?;
        }
        if let Some((name, n)) = self.coupling.substeps.iter().find(|(_, n)| **n == 0 || **n > 1_000_000) {
            bail!("`coupling.substeps.{name}` = {n} must be between 1 and 1000000");
        }
        if self.output.every == 0 {
            bail!("`output.every` must be at least 1");
        }
        match &self.structure {
            StructureConfig::SphericRoll { params, mass_motion, initial, max_substep } => {
                params.validate().map_err(|e| anyhow::anyhow!("structure.params: {e}"))?;
                check("structure.max_substep", *max_substep, *max_substep > 0.0, "must be positive")?;
                check("structure.initial.phi_deg", initial.phi_deg, true, "")?;
                check("structure.initial.phi_dot_deg_s", initial.phi_dot_deg_s, true, "")?;
                match mass_motion {
                    MassMotionConfig::Table { file, period, .. } => {
                        self.check_file("structure.mass_motion.file", file)?;
                        if let Some(p) = period {
                            check("structure.mass_motion.period", *p, *p > 0.0, "must be positive")?;
                        }
                    }
                    MassMotionConfig::Sinusoid { amplitude, period, phase_deg, ramp } => {
                        check("structure.mass_motion.amplitude", *amplitude, true, "")?;
                        check("structure.mass_motion.period", *period, *period > 0.0, "must be positive")?;
                        check("structure.mass_motion.phase_deg", *phase_deg, true, "")?;
                        check("structure.mass_motion.ramp", *ramp, *ramp >= 0.0, "must not be negative")?;
                    }
                    MassMotionConfig::Still { xi } => check("structure.mass_motion.xi", *xi, true, "")?,
                }
            }
            StructureConfig::Prescribed { .. } => {}
            StructureConfig::LinearRoll { params, initial, max_substep } => {
                params.validate().map_err(|e| anyhow::anyhow!("structure.params: {e}"))?;
                check("structure.max_substep", *max_substep, *max_substep > 0.0, "must be positive")?;
                check("structure.initial.phi_deg", initial.phi_deg, true, "")?;
                check("structure.initial.phi_dot_deg_s", initial.phi_dot_deg_s, true, "")?;
            }
            StructureConfig::Fmu(FmuSlot { file, .. }) => self.check_file("structure.file", file)?,
        }
        if let Some(FluidConfig::Table { file, .. } | FluidConfig::Fmu(FmuSlot { file, .. })) = &self.fluid {
            self.check_file("fluid.file", file)?;
        }
        if let Some(f @ FluidConfig::RigidLiquid { .. }) = &self.fluid {
            f.rigid_liquid_params()?.validate().map_err(|e| anyhow::anyhow!("`fluid.{}", e.trim_start_matches('`')))?;
        }
        if let Some(f @ FluidConfig::LinearSloshing { .. }) = &self.fluid {
            f.linear_sloshing_params()?.validate().map_err(|e| anyhow::anyhow!("fluid: {e}"))?;
        }
        if let Some(f @ FluidConfig::ShallowWater { .. }) = &self.fluid {
            f.shallow_water_params()?.validate().map_err(|e| anyhow::anyhow!("`fluid.{}", e.trim_start_matches('`')))?;
        }
        if let Some(f @ FluidConfig::Sph { settling_time, vtk_interval, threads, dimension, wall_reach, .. }) = &self.fluid {
            match (*dimension, wall_reach) {
                (2, None) => f.sph_config()?.validate().map_err(|e| anyhow::anyhow!("fluid: {e}"))?,
                (2, Some(r)) => bail!("`fluid.wall_reach` = {r}: only for `fluid.dimension` = 3"),
                (3, _) => f.sph_config()?.validate_3d(*wall_reach).map_err(|e| anyhow::anyhow!("fluid: {e}"))?,
                (d, _) => bail!("`fluid.dimension` = {d}: must be 2 or 3"),
            }
            check("fluid.settling_time", *settling_time, *settling_time >= 0.0, "must not be negative")?;
            if let Some(v) = vtk_interval {
                check("fluid.vtk_interval", *v, *v > 0.0, "must be positive")?;
            }
            if *threads == 0 || *threads > 1024 {
                bail!("`fluid.threads` = {threads} must be between 1 and 1024");
            }
        }
        if let StructureConfig::Prescribed { motion } = &self.structure {
            match motion {
                PrescribedConfig::Fixed { phi_deg } => check("structure.motion.phi_deg", *phi_deg, phi_deg.abs() < 60.0, "must be within +-60 deg")?,
                PrescribedConfig::Sinusoid { amplitude_deg, period, phase_deg, ramp } => {
                    check("structure.motion.amplitude_deg", *amplitude_deg, amplitude_deg.abs() < 60.0, "must be within +-60 deg")?;
                    check("structure.motion.period", *period, *period > 0.0, "must be positive")?;
                    check("structure.motion.phase_deg", *phase_deg, true, "")?;
                    check("structure.motion.ramp", *ramp, *ramp >= 0.0, "must not be negative")?;
                }
                PrescribedConfig::Table { file, half_window, .. } => {
                    self.check_file("structure.motion.file", file)?;
                    check("structure.motion.half_window", *half_window, *half_window > 0.0, "must be positive")?;
                }
            }
        }
        if let Some(
            FluidConfig::Sph { tank, liquid, gravity, .. }
            | FluidConfig::LinearSloshing { tank, liquid, gravity, .. }
            | FluidConfig::ShallowWater { tank, liquid, gravity, .. },
        ) = &self.fluid
        {
            check_physical(tank, liquid, *gravity)?;
        }
        if let Some(r) = &self.reference {
            self.check_file("reference.file", &r.file)?;
            if r.unit != "deg" && r.unit != "rad" {
                bail!("`reference.unit` = {:?}: must be \"deg\" or \"rad\"", r.unit);
            }
        }
        Ok(())
    }

    /// The number of coupling steps from `start_time` to `end_time` (a whole number
    /// once validated: a step that does not divide the run is refused).
    pub fn n_steps(&self) -> u64 {
        ((self.end_time - self.start_time) / self.coupling.dt).round() as u64
    }

    /// The run must be a whole number of coupling steps, and that number must be
    /// countable exactly (at most 2^53).
    fn check_step_count(&self) -> Result<()> {
        let span = self.end_time - self.start_time;
        let x = span / self.coupling.dt;
        if !(x <= MAX_COUNTABLE_STEPS) {
            bail!(
                "`coupling.dt` = {}: {} s in steps of {} s is {} coupling steps, more than can be counted exactly ({})",
                crate::num::fmt(self.coupling.dt),
                crate::num::fmt(span),
                crate::num::fmt(self.coupling.dt),
                crate::num::sig(x, 4),
                crate::num::fmt(MAX_COUNTABLE_STEPS)
            );
        }
        let k = x.round();
        if (x - k).abs() > 1e-6f64.max(1e-9 * x) {
            let (lo, hi) = (x.floor().max(1.0), x.ceil());
            bail!(
                "`coupling.dt` = {} does not divide the run from start_time {} s to end_time {} s ({} steps): the last \
                 step would end at {} s; choose a step that divides it, e.g. {} ({} steps) or {} ({} steps)",
                crate::num::fmt(self.coupling.dt),
                crate::num::fmt(self.start_time),
                crate::num::fmt(self.end_time),
                crate::num::sig(x, 10),
                crate::num::sig(self.start_time + hi * self.coupling.dt, 10),
                crate::num::sig(span / hi, 10),
                hi,
                crate::num::sig(span / lo, 10),
                lo
            );
        }
        Ok(())
    }

    fn check_file(&self, field: &str, p: &Path) -> Result<()> {
        let full = self.resolve(p);
        if !full.is_file() {
            bail!("`{field}`: file `{}` does not exist", full.display());
        }
        Ok(())
    }
}

impl FluidConfig {
    /// The parameters of a linear-sloshing fluid (an error for other models).
    pub fn linear_sloshing_params(&self) -> Result<slosh_fluid::linear_sloshing::LinearSloshingParams> {
        let FluidConfig::LinearSloshing { tank, liquid, modes, damping, gravity } = self else {
            bail!("not a linear-sloshing fluid");
        };
        let (rho, nu) = liquid.properties()?;
        Ok(slosh_fluid::linear_sloshing::LinearSloshingParams {
            length: tank.length,
            fill: tank.fill,
            bottom: -tank.axis_height,
            depth: tank.depth,
            rho,
            nu,
            g: *gravity,
            modes: *modes,
            damping: *damping,
        })
    }
    /// The parameters of a rigid liquid (an error for other models).
    pub fn rigid_liquid_params(&self) -> Result<slosh_fluid::RigidLiquidParams> {
        let FluidConfig::RigidLiquid { added_inertia, mass, com_x, com_y, g } = self else {
            bail!("not a rigid liquid");
        };
        Ok(slosh_fluid::RigidLiquidParams { added_inertia: *added_inertia, mass: *mass, com_x: *com_x, com_y: *com_y, g: *g })
    }
    /// The parameters of a shallow-water fluid (an error for other models).
    pub fn shallow_water_params(&self) -> Result<slosh_fluid::ShallowWaterParams> {
        let FluidConfig::ShallowWater { tank, liquid, cells, cfl, time_scheme, friction, dispersion_correction, vertical_inertia, gravity } = self else {
            bail!("not a shallow-water fluid");
        };
        let (rho, nu) = liquid.properties()?;
        Ok(slosh_fluid::ShallowWaterParams {
            length: tank.length,
            fill: tank.fill,
            bottom: -tank.axis_height,
            depth: tank.depth,
            rho,
            nu,
            g: *gravity,
            cells: *cells,
            cfl: *cfl,
            time_scheme: *time_scheme,
            friction: *friction,
            dispersion_correction: *dispersion_correction,
            vertical_inertia: *vertical_inertia,
        })
    }
    /// The solver configuration of an SPH fluid (an error for other models).
    pub fn sph_config(&self) -> Result<slosh_fluid::SphConfig> {
        let FluidConfig::Sph {
            tank, liquid, resolution, h_over_dx, sound_speed, delta, artificial_viscosity, cfl, time_step, time_scheme, turbulence, gravity, depth_friction, ..
        } =
            self
        else {
            bail!("not an SPH fluid");
        };
        let (rho0, nu) = liquid.properties()?;
        let dx = match resolution {
            ResolutionConfig::Dx(d) => *d,
            ResolutionConfig::ParticlesAcrossDepth(n) => {
                check("fluid.resolution.particles_across_depth", *n, *n > 0.0, "must be positive")?;
                tank.fill / n
            }
        };
        check("fluid.tank.axis_height", tank.axis_height, true, "")?;
        Ok(slosh_fluid::SphConfig {
            tank: slosh_fluid::Tank { length: tank.length, height: tank.height, bottom: -tank.axis_height },
            fill: tank.fill,
            rho0,
            nu,
            dx,
            h_over_dx: *h_over_dx,
            c0: *sound_speed,
            delta: *delta,
            alpha: *artificial_viscosity,
            cfl: *cfl,
            gravity: *gravity,
            depth: tank.depth,
            skin_ratio: 0.1,
            fixed_dt: *time_step,
            time_scheme: *time_scheme,
            phi_fill: 0.0,
            fill_width: None,
            periodic_x: false,
            periodic_z: false,
            extra_body: [0.0, 0.0],
            depth_friction: *depth_friction,
            turbulence: *turbulence,
        })
    }
}
