//! The roll model's FMU: what is particular to it, as a [`SlaveModel`]; everything FMI
//! (state machine, logger, saved states, the C functions) is the generic
//! [`ComponentSlave`] of `slosh-fmu`.
//!
//! The component inside is `slosh_structure::StructureComponent<SphericRoll>`, built
//! exactly as `slosh run` builds a `spheric_roll` structure, so the FMU and the native
//! program compute the same numbers. Its settings beside the component's parameters
//! are the mass-motion law (`mass_motion`, an enumeration), its file
//! (`mass_motion_file`, relative to the FMU's resources), the sinusoid's and the still
//! law's numbers, the initial state and the RK4 sub-step.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use slosh_coupler::Causality;
use slosh_structure::{MassMotion, RollParams, Sinusoid, SphericRoll, Still, StructureComponent, TableColumns, Tabulated};

use crate::interface::{self as roll, Law, VR3_MASS_MOTION, VR3_MASS_MOTION_FILE, VR3_TIME};

pub use slosh_fmu::slave::{c_str, resource_dir, Category, ComponentSlave, Fmi3LogMessage, FmuState, Logger, Phase, SlaveError, SlaveModel, R};

/// One instance of the roll FMU.
pub type RollSlave = ComponentSlave<RollModel>;

pub use crate::interface::Settings;

/// A real variable of the FMU as the slave sees it: `(name, value reference,
/// causality, start value)`.
type RealVariable = (String, u32, Causality, Option<f64>);

/// The field of one model parameter in [`RollParams`] ([`slosh_structure::RollParameter::field`]).
type ParamField = fn(&mut RollParams) -> &mut f64;

/// The roll FMU's model: its resources folder (for the table law's file) and the last
/// table read from it.
pub struct RollModel {
    resources: Option<PathBuf>,
    table: Option<(PathBuf, Arc<Tabulated>)>,
    /// The FMU's real variables (read once from the interface).
    variables: Vec<RealVariable>,
    /// The component's parameters: value reference -> the field of the model's parameters.
    params: Vec<(u32, ParamField)>,
}

impl RollModel {
    fn table(&mut self, file: &str) -> R<Arc<Tabulated>> {
        let path = if Path::new(file).is_absolute() {
            PathBuf::from(file)
        } else {
            let dir = self.resources.as_ref().ok_or_else(|| {
                SlaveError::error(format!("mass_motion_file `{file}` is relative but no resource location was given at instantiation"))
            })?;
            dir.join(file)
        };
        if let Some((p, t)) = &self.table {
            if *p == path {
                return Ok(t.clone());
            }
        }
        let t = Arc::new(
            Tabulated::from_csv(&path, &TableColumns::default()).map_err(|e| SlaveError::error(format!("mass_motion_file: {e}")))?,
        );
        self.table = Some((path, t.clone()));
        Ok(t)
    }
}

impl SlaveModel for RollModel {
    type C = StructureComponent<SphericRoll>;
    type Settings = Settings;

    fn instantiate(token: &str, resources: Option<&Path>) -> R<Self> {
        if token != roll::GUID {
            return Err(SlaveError::error(format!("instantiation token {token} does not match this FMU's {}", roll::GUID)));
        }
        let variables = roll::variables()
            .into_iter()
            .filter_map(|v| match v.kind {
                roll::Kind::Real { start, .. } => {
                    let c = match v.causality {
                        "input" => Causality::Input,
                        "output" => Causality::Output,
                        "parameter" => Causality::Parameter,
                        _ => Causality::Local,
                    };
                    Some((v.name, v.value_ref, c, start))
                }
                _ => None,
            })
            .collect();
        let params = roll::component_variables()
            .into_iter()
            .filter(|v| v.2 == Causality::Parameter)
            .map(|v| RollParams::parameter(&v.0).map(|d| (v.1, d.field)).ok_or_else(|| SlaveError::error(format!("the component's parameter `{}` is not a roll parameter", v.0))))
            .collect::<R<_>>()?;
        Ok(Self { resources: resources.map(Path::to_path_buf), table: None, variables, params })
    }

    fn default_settings(&self) -> Settings {
        Settings::default()
    }

    fn build(&mut self, name: &str, s: &Settings, start_time: f64) -> R<Self::C> {
        let bad = |e: slosh_structure::StructureError| SlaveError::error(e.to_string());
        let motion: Arc<dyn MassMotion> = match Law::from_value(s.law) {
            Some(Law::Table) if s.table_period == 0.0 => self.table(&s.file)?,
            Some(Law::Table) => {
                // Played at another mean period, as the case file's `period` does.
                let t = self.table(&s.file)?;
                Arc::new((*t).clone().played_at_period(s.table_period).map_err(|e| SlaveError::error(format!("table_period: {e}")))?)
            }
            Some(Law::Sinusoid) => Arc::new(Sinusoid::new(s.amplitude, s.period, s.phase_deg.to_radians(), s.ramp).map_err(bad)?),
            Some(Law::Still) => Arc::new(Still { xi: s.xi_still }),
            None => return Err(SlaveError::error(format!("mass_motion = {} is not a law (1 table, 2 sinusoid, 3 still)", s.law))),
        };
        s.params.validate().map_err(bad)?;
        let model = SphericRoll::new(s.params, motion, start_time, s.phi_start, s.phi_dot_start, s.max_substep).map_err(bad)?;
        Ok(StructureComponent::new(name, model))
    }

    fn real_variables(&self) -> Vec<(String, u32, Causality, Option<f64>)> {
        self.variables.clone()
    }

    fn real_setting<'a>(&self, settings: &'a mut Settings, vr: u32) -> Option<&'a mut f64> {
        if let Some(r) = roll::real_setting(vr) {
            return Some((r.field)(settings));
        }
        let (_, field) = self.params.iter().find(|(v, _)| *v == vr)?;
        Some(field(&mut settings.params))
    }

    fn set_integer(&self, s: &mut Settings, vr: u32, value: i32) -> R<()> {
        self.get_integer(s, vr)?;
        if Law::from_value(value).is_none() {
            return Err(SlaveError::error(format!("mass_motion = {value} is not a law (1 table, 2 sinusoid, 3 still)")));
        }
        s.law = value;
        Ok(())
    }

    fn get_integer(&self, s: &Settings, vr: u32) -> R<i32> {
        if vr != roll::VR_MASS_MOTION {
            return Err(SlaveError::error(format!("no integer variable with value reference {vr}")));
        }
        Ok(s.law)
    }

    fn set_string(&self, s: &mut Settings, vr: u32, value: &str) -> R<()> {
        self.get_string(s, vr)?;
        s.file = value.to_string();
        Ok(())
    }

    fn get_string(&self, s: &Settings, vr: u32) -> R<String> {
        if vr != roll::VR_MASS_MOTION_FILE {
            return Err(SlaveError::error(format!("no string variable with value reference {vr}")));
        }
        Ok(s.file.clone())
    }

    fn fmi3_time_vr(&self) -> u32 {
        VR3_TIME
    }

    fn fmi3_integer(&self, vr3: u32) -> Option<u32> {
        (vr3 == VR3_MASS_MOTION).then_some(roll::VR_MASS_MOTION)
    }

    fn fmi3_string(&self, vr3: u32) -> Option<u32> {
        (vr3 == VR3_MASS_MOTION_FILE).then_some(roll::VR_MASS_MOTION_FILE)
    }

    fn component_time(&self, c: &Self::C) -> Option<f64> {
        Some(c.model().state().t)
    }

    fn integer_name(&self, _vr: u32) -> String {
        "mass_motion".into()
    }

    fn string_name(&self, _vr: u32) -> String {
        "mass_motion_file".into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The value reference of `Q_fluid`, the input.
    const VR_Q_FLUID: u32 = 0;

    fn slave() -> RollSlave {
        RollSlave::instantiate("t", 1, roll::GUID, None, Logger::new(None, "t", false)).unwrap()
    }

    /// A slave with the sinusoid law (no resources needed), initialised at 0.
    fn running(k_df: f64) -> RollSlave {
        let mut s = slave();
        s.set_integer(roll::VR_MASS_MOTION, Law::Sinusoid as i32).unwrap();
        s.set_real(11, k_df).unwrap();
        s.setup_experiment(0.0, None).unwrap();
        s.enter_initialization().unwrap();
        s.exit_initialization().unwrap();
        s
    }

    #[test]
    fn resource_uris_are_decoded() {
        // The parser is slosh-fmu's, shared by every FMU.
        assert_eq!(resource_dir("file:///tmp/a%20b/resources").unwrap(), PathBuf::from("/tmp/a b/resources"));
        assert_eq!(resource_dir("file:/tmp/r").unwrap(), PathBuf::from("/tmp/r"));
        assert_eq!(resource_dir("file://localhost/tmp/r").unwrap(), PathBuf::from("/tmp/r"));
        assert!(resource_dir("http://example.org/r").unwrap_err().message.contains("not a file:// URI"));
    }

    #[test]
    fn instantiate_checks_kind_and_guid() {
        let log = || Logger::new(None, "t", false);
        assert!(RollSlave::instantiate("t", 0, roll::GUID, None, log()).is_err_and(|e| e.message.contains("co-simulation only")));
        assert!(RollSlave::instantiate("t", 1, "{0}", None, log()).is_err_and(|e| e.message.contains("does not match")));
    }

    #[test]
    fn defaults_are_the_model_description_start_values() {
        let s = Settings::default();
        assert_eq!(s.params, RollParams::default());
        assert_eq!((s.max_substep, s.law, s.file.as_str()), (5e-4, Law::Table as i32, roll::TABLE_RESOURCE));
        assert_eq!((s.amplitude, s.period), (-0.1, 1.957));
    }

    #[test]
    fn the_state_machine_refuses_out_of_order_calls() {
        let mut s = slave();
        assert!(s.get_real(1).unwrap_err().message.contains("not allowed in state Instantiated"));
        assert!(s.do_step(0.0, 1e-3).is_err());
        assert!(s.set_integer(roll::VR_MASS_MOTION, 9).unwrap_err().message.contains("not a law"));
        // The table law without a resource location: a clear error at initialisation.
        assert!(s.enter_initialization().unwrap_err().message.contains("no resource location"));
        let mut s = running(0.54);
        assert!(s.set_real(8, 30.0).unwrap_err().message.contains("cannot change"));
        assert!(s.set_real(VR_Q_FLUID, f64::NAN).is_err());
        assert!(s.set_input_derivative(VR_Q_FLUID, 2, 1.0).unwrap_err().message.contains("order 2"));
        assert!(s.do_step(0.0, -1.0).is_err());
        assert!(s.do_step(0.5, 1e-3).unwrap_err().message.contains("model is at t = 0"));
        assert_eq!(s.phase(), Phase::Failed);
    }

    /// A state serialised by one instance, deserialised by a fresh one, continues
    /// to the bit like the original.
    #[test]
    fn serialised_states_move_between_instances() {
        let mut a = running(0.2);
        for k in 0..700 {
            a.set_real(VR_Q_FLUID, (k as f64 * 0.01).sin()).unwrap();
            a.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        let st = a.get_state().unwrap();
        let bytes = a.serialize(&st).unwrap();
        let mut b = slave();
        let st_b = b.deserialize(&bytes).unwrap();
        b.set_state(&st_b).unwrap();
        assert_eq!(b.phase(), Phase::StepMode);
        for k in 700..1400 {
            for s in [&mut a, &mut b] {
                s.set_real(VR_Q_FLUID, (k as f64 * 0.01).sin()).unwrap();
                s.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            }
            for vr in 1..=5 {
                assert_eq!(a.get_real(vr).unwrap().to_bits(), b.get_real(vr).unwrap().to_bits());
            }
        }
        assert!(a.get_real(1).unwrap().abs() > 1e-4, "the model did not move");
        assert!(b.deserialize(&bytes[..bytes.len() - 3]).is_err());
        assert!(b.deserialize(b"not a state at all").unwrap_err().message.contains("header"));
    }

    #[test]
    fn logging_categories_filter_messages() {
        let mut l = Logger::new(None, "t", false);
        assert!(l.enabled(Category::Error) && !l.enabled(Category::Calls));
        l.set(true, &["logCalls".into()]).unwrap();
        assert!(l.enabled(Category::Calls));
        l.set(false, &[]).unwrap();
        assert!(!l.enabled(Category::Error));
        assert!(l.set(true, &["logNothing".into()]).unwrap_err().message.contains("unknown log category"));
    }
}
