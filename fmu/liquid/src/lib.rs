//! Every liquid of the tank as an FMI 2.0 and 3.0 co-simulation FMU: the library that
//! goes into `binaries/linux64/SloshLiquid.so` (and `binaries/x86_64-linux/`) of the
//! FMUs written by `slosh fmu export CASE.json --slot fluid`.
//!
//! Which liquid, and with which settings, is data: `resources/liquid.spec`, the case's
//! liquid as a [`LiquidSpec`] (SPH in 2D or 3D, linear sloshing, shallow water, the
//! rigid liquid). The library builds its component from it with [`LiquidSpec::build`],
//! the very function `slosh run` builds its fluid with, so the FMU and the program
//! compute the same numbers. The FMU's token is the GUID of those bytes
//! ([`slosh_fmu::describe::guid_of`]), so a spec that is not the one the
//! `modelDescription.xml` was written for is refused at instantiation.
//!
//! Everything FMI is the generic [`ComponentSlave`] of `slosh-fmu` behind the C
//! functions of [`slosh_fmu::export_fmi!`]: this file is only what is particular to a
//! liquid. Interface: inputs `phi`, `phi_dot`, `phi_ddot` (with first-order input
//! derivatives in FMI 2.0 where the model follows them), output `Q_fluid`, then the
//! model's own variables (energy, work, free surface, ...); the model's parameters
//! (the rigid liquid's) are FMU parameters.
#![deny(missing_docs)]
#![allow(clippy::missing_safety_doc)]

use std::path::Path;

use slosh_coupler::{Causality, Component};
use slosh_fluid::LiquidSpec;
use slosh_fmu::describe::{guid_of, Description, RealVariable, VR3_TIME};
use slosh_fmu::slave::{ComponentSlave, SlaveError, SlaveModel, R};

/// The model identifier: the library's name inside `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "SloshLiquid";
/// The spec's file under `resources/`.
pub const SPEC_RESOURCE: &str = "liquid.spec";
/// A readable copy of the spec under `resources/` (not read by the FMU).
pub const SPEC_JSON_RESOURCE: &str = "liquid.json";
/// The file name Cargo gives the library on Linux.
pub const LIBRARY_FILE: &str = "libslosh_liquid_fmu.so";

/// A liquid FMU's model: its spec and the interface of the component it builds.
pub struct LiquidModel {
    spec: LiquidSpec,
    variables: Vec<(String, u32, Causality, Option<f64>)>,
}

/// One instance of a liquid FMU.
pub type LiquidSlave = ComponentSlave<LiquidModel>;

/// A liquid FMU's interface: its variables for the slave `(name, value reference,
/// causality, start)`, the same for the description, and whether it takes input derivatives.
type Interface = (Vec<(String, u32, Causality, Option<f64>)>, Vec<RealVariable>, bool);

/// The variables of the component a spec builds, with the start values of its inputs
/// (0) and parameters (the spec's values).
fn interface(spec: &LiquidSpec) -> R<Interface> {
    let mut c = spec.build("fluid", 0.0, None).map_err(|e| SlaveError::error(format!("the liquid of resources/{SPEC_RESOURCE} cannot be built: {e}")))?;
    let mut short = Vec::new();
    let mut long = Vec::new();
    for v in c.variables().to_vec() {
        let start = match v.causality {
            Causality::Input => Some(0.0),
            Causality::Parameter => Some(c.get_real(v.value_ref).map_err(|e| SlaveError::error(e.to_string()))?),
            _ => None,
        };
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        };
        short.push((v.name.clone(), v.value_ref, v.causality, start));
        long.push(RealVariable { name: v.name, value_ref: v.value_ref, causality, unit: v.unit, start, description: v.description });
    }
    Ok((short, long, c.accepts_input_derivatives()))
}

/// The `modelDescription.xml` contents of the FMU of `spec` (the spec's bytes make the
/// GUID), with `experiment` = (start, stop, step) \[s\] as its default experiment (the
/// case's `start_time`, `end_time` and `coupling.dt`).
pub fn description(spec: &LiquidSpec, experiment: (f64, f64, f64)) -> Result<Description, String> {
    let bytes = spec.encode().map_err(|e| e.to_string())?;
    let (_, variables, interpolate) = interface(spec).map_err(|e| e.message)?;
    let what = match spec {
        LiquidSpec::Sph { dimension, .. } => format!("SPH ({dimension}D)"),
        LiquidSpec::LinearSloshing(p) => format!("linear sloshing ({} modes)", p.modes),
        LiquidSpec::ShallowWater(p) => format!("shallow water ({} cells)", p.cells),
        LiquidSpec::RigidLiquid(_) => "rigid liquid".to_string(),
    };
    Ok(Description {
        model_identifier: MODEL_IDENTIFIER.into(),
        model_name: format!("SPHERIC Test 9 liquid: {what}"),
        guid: guid_of(&bytes),
        description: format!(
            "The liquid in the rolling SPHERIC Test 9 tank, {what}: inputs the roll phi, phi_dot, phi_ddot; output Q_fluid, the liquid's moment on the tank about the roll axis O"
        ),
        variables,
        can_interpolate_inputs: interpolate,
        default_experiment: experiment,
    })
}

impl SlaveModel for LiquidModel {
    type C = Box<dyn Component>;
    type Settings = ();

    fn instantiate(token: &str, resources: Option<&Path>) -> R<Self> {
        let dir = resources.ok_or_else(|| SlaveError::error(format!("no resource location was given at instantiation: the liquid's settings are resources/{SPEC_RESOURCE}")))?;
        let path = dir.join(SPEC_RESOURCE);
        let bytes = std::fs::read(&path).map_err(|e| SlaveError::error(format!("{}: {e}", path.display())))?;
        let guid = guid_of(&bytes);
        if token != guid {
            return Err(SlaveError::error(format!("instantiation token {token} does not match this FMU's {guid} (the GUID of {})", path.display())));
        }
        let spec = LiquidSpec::decode(&bytes).map_err(|e| SlaveError::error(format!("{}: {e}", path.display())))?;
        let (variables, _, _) = interface(&spec)?;
        Ok(Self { spec, variables })
    }

    fn default_settings(&self) {}

    fn build(&mut self, name: &str, _settings: &(), start_time: f64) -> R<Self::C> {
        self.spec.build(name, start_time, None).map_err(|e| SlaveError::error(e.to_string()))
    }

    fn real_variables(&self) -> Vec<(String, u32, Causality, Option<f64>)> {
        self.variables.clone()
    }

    fn fmi3_time_vr(&self) -> u32 {
        VR3_TIME
    }
}

impl LiquidModel {
    /// The spec the FMU was instantiated with.
    pub fn spec(&self) -> &LiquidSpec {
        &self.spec
    }
}

slosh_fmu::export_fmi!(LiquidModel);

#[cfg(test)]
mod tests {
    use super::*;
    use slosh_fluid::linear_sloshing::LinearSloshingParams;
    use slosh_fmu::slave::{Logger, Phase};

    fn resources(spec: &LiquidSpec) -> (std::path::PathBuf, String) {
        resources_in(spec, "")
    }

    /// The resources of `spec` in a folder of its own for each `tag` (tests run at once).
    fn resources_in(spec: &LiquidSpec, tag: &str) -> (std::path::PathBuf, String) {
        let dir = std::env::temp_dir().join(format!("slosh-liquid-fmu-test-{}-{}{tag}", std::process::id(), spec.model_name()));
        std::fs::create_dir_all(&dir).unwrap();
        let bytes = spec.encode().unwrap();
        std::fs::write(dir.join(SPEC_RESOURCE), &bytes).unwrap();
        (dir, guid_of(&bytes))
    }

    /// Through the slave: the FMU's liquid steps as the native component built from
    /// the same spec, to the bit, and a serialised state carried into a fresh instance
    /// continues to the bit; a stranger's token and a state of another kind are refused.
    #[test]
    fn slave_matches_native_component_and_moves_states() {
        let spec = LiquidSpec::LinearSloshing(LinearSloshingParams::default());
        let (dir, guid) = resources(&spec);
        let log = || Logger::new(None, "t", false);
        assert!(LiquidSlave::with_resources("t", "{0}", Some(dir.clone()), log()).unwrap_err().message.contains("does not match"));
        assert!(LiquidSlave::with_resources("t", &guid, None, log()).unwrap_err().message.contains("no resource location"));
        let mut s = LiquidSlave::with_resources("t", &guid, Some(dir.clone()), log()).unwrap();
        let mut native = spec.build("fluid", 0.0, None).unwrap();
        assert!(s.get_real(3).unwrap_err().message.contains("not allowed in state Instantiated"));
        s.set_real(0, 0.01).unwrap();
        native.set_real(0, 0.01).unwrap();
        s.setup_experiment(0.0, None).unwrap();
        s.enter_initialization().unwrap();
        s.exit_initialization().unwrap();
        native.initialize(0.0).unwrap();
        let drive = |k: usize| [0.02 * (k as f64 * 0.05).sin(), 0.01 * (k as f64 * 0.05).cos(), 0.0];
        let mut saved = None;
        for k in 0..200 {
            let u = drive(k);
            for (vr, x) in u.iter().enumerate() {
                s.set_real(vr as u32, *x).unwrap();
                native.set_real(vr as u32, *x).unwrap();
            }
            s.set_input_derivative(0, 1, 0.1).unwrap();
            native.set_real_input_derivative(0, 0.1).unwrap();
            s.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            native.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            assert_eq!(s.get_real(3).unwrap().to_bits(), native.get_real(3).unwrap().to_bits());
            if k == 99 {
                let st = s.get_state().unwrap();
                saved = Some(s.serialize(&st).unwrap());
            }
        }
        assert!(native.get_real(3).unwrap().abs() > 1e-3, "the liquid did not move");
        let q_end = s.get_real(3).unwrap();
        let mut b = LiquidSlave::with_resources("b", &guid, Some(dir.clone()), log()).unwrap();
        let st = b.deserialize(saved.as_ref().unwrap()).unwrap();
        b.set_state(&st).unwrap();
        assert_eq!((b.phase(), b.time()), (Phase::StepMode, 0.1));
        for k in 100..200 {
            for (vr, x) in drive(k).iter().enumerate() {
                b.set_real(vr as u32, *x).unwrap();
            }
            b.set_input_derivative(0, 1, 0.1).unwrap();
            b.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        assert_eq!(b.get_real(3).unwrap().to_bits(), q_end.to_bits());
        assert!(b.deserialize(b"SLOSHFS1 but then nothing").is_err());
        assert!(b.deserialize(b"not a state").unwrap_err().message.contains("header"));
        assert!(b.do_step(5.0, 1e-3).is_err());
        assert_eq!(b.phase(), Phase::Failed);
        let _ = std::fs::remove_dir_all(dir);
    }

    /// Through the C functions: a step past a defined stop time is an error that leaves
    /// the instance stepping; a serialised state with a byte flipped, a freed or
    /// foreign instance, and a freed state are errors, never dereferenced.
    #[test]
    fn c_functions_refuse_misuse() {
        let spec = LiquidSpec::LinearSloshing(LinearSloshingParams::default());
        let (dir, guid) = resources_in(&spec, "-c");
        let uri = std::ffi::CString::new(format!("file://{}", dir.display())).unwrap();
        let guid = std::ffi::CString::new(guid).unwrap();
        let (ok, error) = (0, slosh_fmu::fmi2::Status::Error as std::ffi::c_int);
        unsafe {
            let c = fmi2Instantiate(c"t".as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
            assert!(!c.is_null());
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.004), ok);
            assert_eq!(fmi2EnterInitializationMode(c), ok);
            assert_eq!(fmi2ExitInitializationMode(c), ok);
            let phi = [0u32];
            assert_eq!(fmi2SetReal(c, phi.as_ptr(), 1, [0.05].as_ptr()), ok);
            assert_eq!(fmi2DoStep(c, 0.0, 0.002, 1), ok);
            assert_eq!(fmi2DoStep(c, 0.002, 0.002, 1), ok);
            assert_eq!(fmi2DoStep(c, 0.004, 0.002, 1), error, "a step past stopTime = 0.004");
            let q = [3u32];
            let mut v = [0.0];
            assert_eq!(fmi2GetReal(c, q.as_ptr(), 1, v.as_mut_ptr()), ok, "the refused step failed the instance");
            let mut st: slosh_fmu::fmi2::FmuState = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut st), ok);
            let mut n = 0usize;
            assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut n), ok);
            let mut bytes = vec![0u8; n];
            assert_eq!(fmi2SerializeFMUstate(c, st, bytes.as_mut_ptr().cast(), n), ok);
            let mut back: slosh_fmu::fmi2::FmuState = std::ptr::null_mut();
            assert_eq!(fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), n, &mut back), ok);
            for k in [8, n / 2, n - 1] {
                let mut bad = bytes.clone();
                bad[k] ^= 0x01;
                let mut none: slosh_fmu::fmi2::FmuState = std::ptr::null_mut();
                assert_eq!(fmi2DeSerializeFMUstate(c, bad.as_ptr().cast(), n, &mut none), error, "byte {k} flipped");
                assert!(none.is_null());
            }
            assert_eq!(fmi2FreeFMUstate(c, &mut back), ok);
            let freed = st;
            assert_eq!(fmi2FreeFMUstate(c, &mut st), ok);
            assert_eq!(fmi2SetFMUstate(c, freed), error, "a freed state");
            let mut made_up = 0x1000usize as slosh_fmu::fmi2::FmuState;
            assert_eq!(fmi2FreeFMUstate(c, &mut made_up), error, "a made-up state");
            let mut x = 0.0f64;
            assert_eq!(fmi2DoStep((&mut x as *mut f64).cast(), 0.0, 0.002, 1), error, "a foreign pointer");
            // A state of an instance goes with it.
            let mut kept: slosh_fmu::fmi2::FmuState = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut kept), ok);
            fmi2FreeInstance(c);
            assert_eq!(fmi2DoStep(c, 0.004, 0.002, 1), error, "a freed instance");
            assert_eq!(fmi2GetReal(c, q.as_ptr(), 1, v.as_mut_ptr()), error);
            fmi2FreeInstance(c);
            let other = fmi2Instantiate(c"u".as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), std::ptr::null(), 0, 0);
            assert!(!other.is_null());
            assert_eq!(fmi2SetFMUstate(other, kept), error, "a state freed with its instance");
            fmi2FreeInstance(other);
        }
        let _ = std::fs::remove_dir_all(dir);
    }

    /// The rigid liquid's parameters are FMU parameters with the spec's start values,
    /// settable before initialisation only; the FMI 2.0 description reads back.
    #[test]
    fn parameters_and_description() {
        let spec = LiquidSpec::RigidLiquid(slosh_fluid::RigidLiquidParams { added_inertia: 2.0, mass: 0.0, com_x: 0.0, com_y: 0.0, g: 9.81 });
        let (dir, guid) = resources(&spec);
        let d = description(&spec, (0.0, 1.0, 0.001)).unwrap();
        assert_eq!(d.guid, guid);
        assert!(!d.can_interpolate_inputs);
        let ia = d.variables.iter().find(|v| v.name == "added_inertia").unwrap();
        assert_eq!((ia.causality, ia.start), ("parameter", Some(2.0)));
        let mut s = LiquidSlave::with_resources("t", &guid, Some(dir.clone()), Logger::new(None, "t", false)).unwrap();
        assert_eq!(s.get_real(ia.value_ref).unwrap(), 2.0);
        s.set_real(ia.value_ref, 3.0).unwrap();
        s.set_real(2, 1.0).unwrap();
        s.enter_initialization().unwrap();
        s.exit_initialization().unwrap();
        assert_eq!(s.get_real(3).unwrap(), -3.0);
        assert!(s.set_real(ia.value_ref, 1.0).unwrap_err().message.contains("cannot change"));
        assert!(s.set_input_derivative(0, 1, 1.0).is_err(), "the rigid liquid takes no input derivatives");
        let _ = std::fs::remove_dir_all(dir);
    }
}
