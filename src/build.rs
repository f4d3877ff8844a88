//! Turns a [`Case`] into a system of components: the one place where the case
//! file's choices become trait objects.

use std::sync::Arc;

use anyhow::{Context, Result};
use slosh_coupler::components::SignalTable;
use slosh_coupler::interface;
use slosh_fluid::{LiquidSpec, Snapshots};
use slosh_coupler::{CoSimulation, Component, Implicit, Scheme, System};
use slosh_structure::{LinearRoll, MassMotion, PrescribedMotion, PrescribedRoll, Sinusoid, SphericRoll, Still, StructureComponent, TableColumns, Tabulated};

use crate::case::{Case, FluidConfig, FmuSlot, MassMotionConfig, PrescribedConfig, SchemeName, StructureConfig};

/// The instance name of the structure slot.
pub const STRUCTURE: &str = "structure";
/// The instance name of the fluid slot.
pub const FLUID: &str = "fluid";

/// Reads a mass-motion table of a case, played at `period` when one is given.
pub fn mass_table(case: &Case, file: &std::path::Path, columns: Option<&crate::case::MassColumns>, period: Option<f64>) -> Result<Tabulated> {
    let cols = match columns {
        Some(c) => TableColumns { t: c.t.clone(), xi: c.xi.clone(), xi_dot: c.xi_dot.clone(), xi_ddot: c.xi_ddot.clone() },
        None => TableColumns::default(),
    };
    let table = Tabulated::from_csv(&case.resolve(file), &cols).context("structure.mass_motion")?;
    match period {
        Some(p) => table.played_at_period(p).context("structure.mass_motion.period"),
        None => Ok(table),
    }
}

/// Builds the mass-motion law of a case.
pub fn mass_motion(case: &Case, cfg: &MassMotionConfig) -> Result<Arc<dyn MassMotion>> {
    Ok(match cfg {
        MassMotionConfig::Table { file, columns, period, .. } => Arc::new(mass_table(case, file, columns.as_ref(), *period)?),
        MassMotionConfig::Sinusoid { amplitude, period, phase_deg, ramp } => {
            Arc::new(Sinusoid::new(*amplitude, *period, phase_deg.to_radians(), *ramp).context("structure.mass_motion")?)
        }
        MassMotionConfig::Still { xi } => Arc::new(Still { xi: *xi }),
    })
}

/// Builds the structure component of a case.
pub fn structure(case: &Case) -> Result<Box<dyn Component>> {
    Ok(match &case.structure {
        StructureConfig::SphericRoll { params, mass_motion: mm, initial, max_substep } => {
            let motion = mass_motion(case, mm)?;
            let model = SphericRoll::new(
                *params,
                motion,
                case.start_time,
                initial.phi_deg.to_radians(),
                initial.phi_dot_deg_s.to_radians(),
                *max_substep,
            )
            .context("structure")?;
            Box::new(StructureComponent::new(STRUCTURE, model))
        }
        StructureConfig::Prescribed { motion } => Box::new(PrescribedRoll::new(STRUCTURE, prescribed_motion(case, motion)?)),
        StructureConfig::LinearRoll { params, initial, max_substep } => {
            let model = LinearRoll::new(
                *params,
                case.start_time,
                initial.phi_deg.to_radians(),
                initial.phi_dot_deg_s.to_radians(),
                *max_substep,
            )
            .context("structure")?;
            Box::new(StructureComponent::new(STRUCTURE, model))
        }
        StructureConfig::Fmu(slot) => Box::new(fmu(case, STRUCTURE, "structure", slot)?),
    })
}

/// Loads the FMU of the slot `field` (`structure`, `fluid`) as the instance `name`, with
/// the case's parameters for it.
fn fmu(case: &Case, name: &str, field: &str, slot: &FmuSlot) -> Result<slosh_fmu::FmuComponent> {
    let path = case.resolve(&slot.file);
    let opts = slosh_fmu::ImportOptions { logging_on: slot.logging, python: slot.python.as_ref().map(|p| case.resolve(p)) };
    let mut fmu = slosh_fmu::FmuComponent::new(name, &path, &opts).context(field.to_string())?;
    for (p, value) in &slot.parameters {
        fmu.set_parameter(p, value).with_context(|| format!("{field}.parameters.{p}"))?;
    }
    Ok(fmu)
}

/// Initialises the structure alone, if it is an FMU (and so the fluid), at the case's start time with its
/// start inputs, and frees it: what the FMU refuses from its parameters and files (a
/// missing `mass_motion_file`, a bad value), the run would refuse at its start.
pub fn initialize_fmu_alone(case: &Case) -> Result<()> {
    if let StructureConfig::Fmu(_) = &case.structure {
        let mut s = structure(case)?;
        s.enter_initialization(case.start_time)
            .and_then(|_| s.initialize(case.start_time))
            .context("structure: the FMU does not initialise with the case's parameters")?;
    }
    if let Some(FluidConfig::Fmu(_)) = &case.fluid {
        if let Some(mut f) = fluid(case)? {
            f.enter_initialization(case.start_time)
                .and_then(|_| f.initialize(case.start_time))
                .context("fluid: the FMU does not initialise with the case's parameters")?;
        }
    }
    Ok(())
}

/// Builds a prescribed roll law.
pub fn prescribed_motion(case: &Case, cfg: &PrescribedConfig) -> Result<PrescribedMotion> {
    Ok(match cfg {
        PrescribedConfig::Fixed { phi_deg } => PrescribedMotion::Fixed { phi: phi_deg.to_radians() },
        PrescribedConfig::Sinusoid { amplitude_deg, period, phase_deg, ramp } => PrescribedMotion::Sinusoid {
            amplitude: amplitude_deg.to_radians(),
            period: *period,
            phase: phase_deg.to_radians(),
            ramp: *ramp,
        },
        PrescribedConfig::Table { file, time_column, column, half_window, .. } => {
            let path = case.resolve(file);
            let mut data = slosh_structure::read_csv_columns(&path, &[time_column, column]).context("structure.motion")?;
            let phi: Vec<f64> = data.pop().unwrap_or_default().iter().map(|d| d.to_radians()).collect();
            let t = data.pop().unwrap_or_default();
            PrescribedMotion::from_samples(t, &phi, *half_window)
                .map_err(|e| anyhow::anyhow!("structure.motion ({}): {e}", path.display()))?
        }
    })
}

/// The roll angle of the structure slot at the start [rad] (where the liquid is
/// filled level in the world).
fn initial_phi(case: &Case) -> Result<f64> {
    Ok(match &case.structure {
        StructureConfig::SphericRoll { initial, .. } | StructureConfig::LinearRoll { initial, .. } => initial.phi_deg.to_radians(),
        StructureConfig::Prescribed { motion } => prescribed_motion(case, motion)?.at(case.start_time)[0],
        // An FMU's start angle is its own business; the liquid is filled level with the tank.
        StructureConfig::Fmu(_) => 0.0,
    })
}

/// The case's liquid as a [`LiquidSpec`], if it is one of the built-in liquid models
/// (not a moment table, not an FMU): the one description the program and the liquid
/// FMU build their component from.
pub fn liquid_spec(case: &Case) -> Result<Option<LiquidSpec>> {
    Ok(match &case.fluid {
        None | Some(FluidConfig::Table { .. }) | Some(FluidConfig::Fmu(_)) => None,
        Some(f @ FluidConfig::Sph { settling_time, threads, moment, dimension, wall_reach, .. }) => {
            let mut config = f.sph_config()?;
            config.phi_fill = initial_phi(case)?;
            Some(LiquidSpec::Sph {
                config,
                dimension: *dimension,
                wall_reach: *wall_reach,
                threads: *threads,
                settling_time: *settling_time,
                step_mean_moment: *moment == crate::case::MomentOutput::StepMean,
            })
        }
        Some(f @ FluidConfig::LinearSloshing { .. }) => Some(LiquidSpec::LinearSloshing(f.linear_sloshing_params()?)),
        Some(f @ FluidConfig::ShallowWater { .. }) => Some(LiquidSpec::ShallowWater(f.shallow_water_params()?)),
        Some(f @ FluidConfig::RigidLiquid { .. }) => Some(LiquidSpec::RigidLiquid(f.rigid_liquid_params()?)),
    })
}

/// Builds the fluid component of a case, if it has one; VTK snapshots (if the case
/// asks for them) go to `out/vtk/`.
pub fn fluid_in(case: &Case, out: Option<&std::path::Path>) -> Result<Option<Box<dyn Component>>> {
    if let Some(spec) = liquid_spec(case)? {
        let snaps = match (&case.fluid, out) {
            (Some(FluidConfig::Sph { vtk_interval: Some(iv), .. }), Some(o)) => Some(Snapshots { dir: o.join("vtk"), interval: *iv }),
            _ => None,
        };
        return Ok(Some(spec.build(FLUID, case.start_time, snaps).context("fluid")?));
    }
    Ok(match &case.fluid {
        Some(FluidConfig::Table { file, time_column, column, .. }) => {
            let mut data = slosh_structure::read_csv_columns(&case.resolve(file), &[time_column, column]).context("fluid")?;
            let q = data.pop().unwrap_or_default();
            let t = data.pop().unwrap_or_default();
            Some(Box::new(SignalTable::new(FLUID, t, vec![(interface::Q_FLUID.name.into(), q)])?))
        }
        Some(FluidConfig::Fmu(slot)) => Some(Box::new(fmu(case, FLUID, "fluid", slot)?)),
        _ => None,
    })
}

/// Builds the fluid component of a case, if it has one.
pub fn fluid(case: &Case) -> Result<Option<Box<dyn Component>>> {
    fluid_in(case, None)
}

/// Components of a caller's own for the slots of a case (a Python model, say): a slot
/// filled here takes this component instead of the one the case describes, which is not
/// built (a fluid given for a case without one adds it). Each must carry its slot's
/// instance name ([`STRUCTURE`], [`FLUID`]).
#[derive(Default)]
pub struct Slots {
    /// The structure slot's component.
    pub structure: Option<Box<dyn Component>>,
    /// The fluid slot's component.
    pub fluid: Option<Box<dyn Component>>,
}

/// Builds the whole system, with the run's output folder for snapshots: fluid first
/// (so that the staggered scheme feeds the structure the fluid's new moment), then the
/// structure, then the connections.
pub fn system_in(case: &Case, out: Option<&std::path::Path>) -> Result<System> {
    system_with(case, out, Slots::default())
}

/// As [`system_in`], with the components of `slots` in their slots.
pub fn system_with(case: &Case, out: Option<&std::path::Path>, slots: Slots) -> Result<System> {
    let mut sys = System::new();
    for (slot, c) in [(FLUID, &slots.fluid), (STRUCTURE, &slots.structure)] {
        if let Some(c) = c {
            anyhow::ensure!(c.instance_name() == slot, "the component given for the {slot} slot is named `{}`, not `{slot}`", c.instance_name());
        }
    }
    let fluid = match slots.fluid {
        Some(f) => Some(f),
        None => fluid_in(case, out)?,
    };
    if let Some(f) = fluid {
        sys.add(f)?;
    }
    let structure = match slots.structure {
        Some(s) => s,
        None => structure(case)?,
    };
    let si = sys.add(structure)?;
    // The run records the roll angle from `structure.phi`: without it every sample
    // would be NaN, so a structure without a real output `phi` is refused here.
    let s = &sys.components()[si];
    let phi = interface::PHI.name;
    if !s.variables().iter().any(|v| v.name == phi && matches!(v.causality, slosh_coupler::Causality::Output | slosh_coupler::Causality::Local)) {
        let outputs: Vec<&str> =
            s.variables().iter().filter(|v| v.causality == slosh_coupler::Causality::Output).map(|v| v.name.as_str()).collect();
        let what = match s.non_real_variable_type(phi) {
            Some(ty) => format!("its `phi` is of type {ty}, not a real"),
            None if s.variables().iter().any(|v| v.name == phi) => "its `phi` is not an output".to_string(),
            None => "it has no variable `phi`".to_string(),
        };
        anyhow::bail!(
            "structure: the run records the roll angle from the real output `structure.phi`, but {what} (its real outputs: {})",
            if outputs.is_empty() { "none".to_string() } else { outputs.join(", ") }
        );
    }
    match &case.connections {
        Some(list) => {
            for (k, [from, to]) in list.iter().enumerate() {
                sys.connect(from, to).with_context(|| format!("connections[{k}]"))?;
            }
        }
        None => {
            if let Some(fi) = sys.index_of(FLUID) {
                sys.connect(&interface::Q_FLUID.path(FLUID), &interface::Q_FLUID.path(STRUCTURE)).context("default connection")?;
                let inputs: Vec<String> = sys.components()[fi]
                    .variables()
                    .iter()
                    .filter(|v| v.causality == slosh_coupler::Causality::Input)
                    .map(|v| v.name.clone())
                    .collect();
                for name in inputs {
                    sys.connect(&format!("{STRUCTURE}.{name}"), &format!("{FLUID}.{name}")).context("default connection")?;
                }
            }
        }
    }
    Ok(sys)
}

/// Builds the coupling scheme of a case.
pub fn scheme(case: &Case) -> Scheme {
    match case.coupling.scheme {
        SchemeName::ExplicitSerial => Scheme::ExplicitSerial,
        SchemeName::ExplicitParallel => Scheme::ExplicitParallel,
        SchemeName::Implicit => {
            let imp = &case.coupling.implicit;
            Scheme::Implicit(Implicit {
                convergence: Box::new(imp.convergence),
                accelerator: imp.accelerator.build(),
                max_iterations: imp.max_iterations,
                on_nonconvergence: imp.on_nonconvergence,
            })
        }
    }
}

/// Builds the whole co-simulation of a case: system, scheme, predictor, multirate
/// sub-steps, and the interface-work probe (the fluid's moment into
/// `structure.Q_fluid` times the rate fed to `fluid.phi_dot`, where both exist).
pub fn cosimulation(case: &Case) -> Result<CoSimulation> {
    cosimulation_in(case, None)
}

/// As [`cosimulation`], with the run's output folder for the fluid's snapshots.
pub fn cosimulation_in(case: &Case, out: Option<&std::path::Path>) -> Result<CoSimulation> {
    cosimulation_with(case, out, Slots::default())
}

/// As [`cosimulation_in`], with the components of `slots` in their slots.
pub fn cosimulation_with(case: &Case, out: Option<&std::path::Path>, slots: Slots) -> Result<CoSimulation> {
    let system = system_with(case, out, slots)?;
    let mut sim = CoSimulation::new(system, scheme(case), case.start_time, case.coupling.dt).context("coupling")?;
    sim.set_predictor(case.coupling.predictor);
    sim.set_input_derivatives(case.coupling.input_derivatives);
    for (name, n) in &case.coupling.substeps {
        sim.set_substeps(name, *n).with_context(|| format!("coupling.substeps.{name}"))?;
    }
    let feeds = |to: &str| sim.system().connections().iter().any(|c| c.to_name == to);
    let (q, w) = (interface::Q_FLUID.path(STRUCTURE), interface::PHI_DOT.path(FLUID));
    if feeds(&q) && feeds(&w) {
        sim.set_interface_work(&q, &w)?;
    }
    Ok(sim)
}

/// What `slosh run` notes before it starts: for every FMU in a slot that cannot take
/// input derivatives (an FMI 3.0 FMU, or an FMI 2.0 one without
/// `canInterpolateInputs`) while the scheme would pass them (see
/// [`CoSimulation::would_pass_input_derivatives`]), one line saying that it holds its
/// inputs where the built-in components follow the ramp, and how to compare exactly.
pub fn input_derivative_notes(case: &Case, sim: &CoSimulation) -> Vec<String> {
    let mut notes = Vec::new();
    let slots = [
        (STRUCTURE, match &case.structure {
            StructureConfig::Fmu(slot) => Some(&slot.file),
            _ => None,
        }),
        (FLUID, match &case.fluid {
            Some(FluidConfig::Fmu(slot)) => Some(&slot.file),
            _ => None,
        }),
    ];
    for (slot, file) in slots {
        let (Some(file), Some(i)) = (file, sim.system().index_of(slot)) else { continue };
        if !sim.system().components()[i].accepts_input_derivatives() && sim.would_pass_input_derivatives(i) {
            notes.push(format!(
                "note: the FMU in the {slot} slot ({}) cannot take input derivatives: it holds its inputs at their step-end values, where the scheme ramps them for built-in components over each step; the run differs from a native one by O(dt); set coupling.input_derivatives = false to hold every component's inputs, so that a native run compares to the bit",
                file.display()
            ));
        }
    }
    notes
}

/// Everything `slosh run` would refuse from the files alone (what `slosh check` checks
/// after the cost): the tables cover the run, the whole co-simulation builds (every
/// table read, components, connections, sub-step names, scheme), the reference reads.
pub fn check_like_run(c: &Case) -> Result<()> {
    crate::case::check_tables(c)?;
    // Building the co-simulation reads every table the case names, connects the
    // variables by name, causality and type, and refuses a scheme a component cannot
    // take (an implicit one for a component that cannot save its state).
    cosimulation(c)?;
    // What an FMU refuses at initialisation from its parameters and files alone (a
    // missing mass_motion_file, say), `check` refuses too.
    initialize_fmu_alone(c)?;
    if let Some(r) = &c.reference {
        crate::reference::RollHistory::load(c, r)?;
    }
    Ok(())
}
