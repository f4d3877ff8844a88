//! Any [`RollModel`] as a component.
//!
//! Ports: input `Q_fluid` [N m]; outputs `phi`, `phi_dot`, `phi_ddot`, `xi`, `xi_dot`;
//! local `work_fluid` (the work of `Q_fluid` on the roll, integrated by the structure
//! with its own sub-steps) and `inertia`; one parameter per model parameter.

use slosh_coupler::interface::{PHI, PHI_DDOT, PHI_DOT, Q_FLUID, WORK_FLUID, XI, XI_DOT};
use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

use crate::{LinearInput, RollModel, RollState};

const VR_Q: ValueRef = 0;
const VR_PHI: ValueRef = 1;
const VR_PHI_DOT: ValueRef = 2;
const VR_PHI_DDOT: ValueRef = 3;
const VR_XI: ValueRef = 4;
const VR_XI_DOT: ValueRef = 5;
const VR_WORK: ValueRef = 6;
const VR_INERTIA: ValueRef = 7;
const VR_FIRST_PARAM: ValueRef = 8;

/// A structural roll model behind the component interface.
#[derive(Debug)]
pub struct StructureComponent<M: RollModel> {
    name: String,
    model: M,
    variables: Vec<Variable>,
    param_names: Vec<&'static str>,
    q: f64,
    q_slope: f64,
    initialized: bool,
}

/// What `save_state` keeps: the model state and the inputs.
#[derive(Clone, Copy, Debug)]
struct Saved {
    state: RollState,
    q: f64,
    q_slope: f64,
}

impl<M: RollModel> StructureComponent<M> {
    /// Wraps `model` under the instance name `name`.
    pub fn new(name: &str, model: M) -> Self {
        let mut variables = vec![
            Q_FLUID.variable(VR_Q, Causality::Input, "moment of the liquid on the tank about O"),
            PHI.variable(VR_PHI, Causality::Output, "roll angle, counter-clockwise positive"),
            PHI_DOT.variable(VR_PHI_DOT, Causality::Output, "roll rate"),
            PHI_DDOT.variable(VR_PHI_DDOT, Causality::Output, "roll acceleration"),
            XI.variable(VR_XI, Causality::Output, "moving mass position along the rail"),
            XI_DOT.variable(VR_XI_DOT, Causality::Output, "moving mass velocity"),
            WORK_FLUID.variable(VR_WORK, Causality::Local, "work of Q_fluid on the roll since the start"),
            Variable::new("inertia", VR_INERTIA, Causality::Local, "kg.m2", "the structure's own inertia about O now"),
        ];
        let params = model.parameters();
        let mut param_names = Vec::new();
        for (i, (pname, unit, _)) in params.iter().enumerate() {
            variables.push(Variable::new(pname, VR_FIRST_PARAM + i as ValueRef, Causality::Parameter, unit, "model parameter"));
            param_names.push(*pname);
        }
        Self { name: name.into(), model, variables, param_names, q: 0.0, q_slope: 0.0, initialized: false }
    }

    /// The wrapped model.
    pub fn model(&self) -> &M {
        &self.model
    }

    fn fail(&self, message: String) -> ComponentError {
        ComponentError::Failed { component: self.name.clone(), message }
    }
}

impl<M: RollModel> Component for StructureComponent<M> {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        match vr {
            VR_Q => {
                if !value.is_finite() {
                    return Err(self.fail(format!("input Q_fluid = {value} is not finite")));
                }
                self.q = value;
                self.q_slope = 0.0;
                Ok(())
            }
            vr if vr >= VR_FIRST_PARAM && ((vr - VR_FIRST_PARAM) as usize) < self.param_names.len() => {
                if self.initialized {
                    return Err(ComponentError::BadAccess {
                        component: self.name.clone(),
                        value_ref: vr,
                        reason: "is a parameter and cannot change after initialisation".into(),
                    });
                }
                let pname = self.param_names[(vr - VR_FIRST_PARAM) as usize];
                self.model.set_parameter(pname, value).map_err(|e| self.fail(e.to_string()))
            }
            _ => Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "is not settable".into() }),
        }
    }

    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        let s = self.model.state();
        Ok(match vr {
            VR_Q => self.q,
            VR_PHI => s.phi,
            VR_PHI_DOT => s.phi_dot,
            VR_PHI_DDOT => self.model.acceleration(self.q),
            VR_XI => self.model.mass_position(s.t)[0],
            VR_XI_DOT => self.model.mass_position(s.t)[1],
            VR_WORK => s.work_external,
            VR_INERTIA => self.model.inertia_at(s.t),
            vr if vr >= VR_FIRST_PARAM && ((vr - VR_FIRST_PARAM) as usize) < self.param_names.len() => {
                self.model.parameters()[(vr - VR_FIRST_PARAM) as usize].2
            }
            _ => {
                return Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "does not exist".into() })
            }
        })
    }

    fn accepts_input_derivatives(&self) -> bool {
        true
    }

    fn set_real_input_derivative(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if vr != VR_Q {
            return Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "is not an input".into() });
        }
        if !value.is_finite() {
            return Err(self.fail(format!("derivative of Q_fluid = {value} is not finite")));
        }
        self.q_slope = value;
        Ok(())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        let mut s = *self.model.state();
        if s.t != start_time {
            s.t = start_time;
            self.model.set_state(s);
        }
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        let now = self.model.state().t;
        if (now - t).abs() > 1e-6 * dt {
            return Err(ComponentError::StepFailed {
                component: self.name.clone(),
                time: t,
                message: format!("asked to step from t = {t} s but the model is at t = {now} s"),
            });
        }
        if now != t {
            // The master's clock is authoritative: absorb rounding drift of the sums.
            let mut s = *self.model.state();
            s.t = t;
            self.model.set_state(s);
        }
        let r = self.model.step(dt, LinearInput { value: self.q, slope: self.q_slope });
        r.map_err(|e| ComponentError::StepFailed { component: self.name.clone(), time: t, message: e.to_string() })?;
        // The input now stands at the end of the step.
        self.q += self.q_slope * dt;
        self.q_slope = 0.0;
        Ok(())
    }

    fn can_save_state(&self) -> bool {
        true
    }

    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        Ok(SavedState::new(Saved { state: *self.model.state(), q: self.q, q_slope: self.q_slope }))
    }

    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        let s = state.downcast_ref::<Saved>().ok_or_else(|| self.fail("restore_state: not a state of this component".into()))?;
        self.model.set_state(s.state);
        self.q = s.q;
        self.q_slope = s.q_slope;
        Ok(())
    }

    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        let s = state.downcast_ref::<Saved>().ok_or_else(|| self.fail("serialize_state: not a state of this component".into()))?;
        let v = serde_json::json!({ "state": s.state, "q": s.q.to_bits(), "q_slope": s.q_slope.to_bits(),
            "phi_bits": s.state.phi.to_bits(), "phi_dot_bits": s.state.phi_dot.to_bits(),
            "t_bits": s.state.t.to_bits(), "work_bits": s.state.work_external.to_bits(), "q_last_bits": s.state.q_last.to_bits() });
        serde_json::to_vec(&v).map_err(|e| self.fail(e.to_string()))
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        let bad = |m: String| self.fail(format!("deserialize_state: {m}"));
        let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| bad(e.to_string()))?;
        let mut state: RollState = serde_json::from_value(v["state"].clone()).map_err(|e| bad(e.to_string()))?;
        let bits = |k: &str| v[k].as_u64().map(f64::from_bits).ok_or_else(|| bad(format!("missing `{k}`")));
        // Exact bit patterns: a decimal round trip could change the last bit.
        state.phi = bits("phi_bits")?;
        state.phi_dot = bits("phi_dot_bits")?;
        state.t = bits("t_bits")?;
        state.work_external = bits("work_bits")?;
        state.q_last = bits("q_last_bits")?;
        Ok(SavedState::new(Saved { state, q: bits("q")?, q_slope: bits("q_slope")? }))
    }
}
