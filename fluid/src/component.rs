//! Any [`Liquid`] model as a component: the one adapter every liquid goes through.
//!
//! Ports, the same for every model: inputs `phi`, `phi_dot`, `phi_ddot` at value
//! references 0, 1, 2 (first-order input derivatives accepted where the model follows
//! them, so the kinematics ramp over a coupling step); output `Q_fluid` \[N m\] at 3 (the
//! liquid's moment on the tank about O, full depth, counter-clockwise positive); then
//! the model's own [`crate::LiquidVariable`]s from 4 on, in the model's order.
//!
//! `Q_fluid` is the moment at the communication point by default; with
//! [`LiquidComponent::with_step_mean_moment`] it is the mean over the last coupling step
//! (the change of the model's angular impulse over the step divided by the step), so the
//! structure receives exactly the impulse the liquid exerted instead of a sample of a
//! moment that may carry impact spikes a few solver steps long.
//!
//! Saved states are the model's own serde state with the adapter's inputs, encoded by
//! [`crate::encode_state`]: one encoding for every liquid.

use serde::{Deserialize, Serialize};
use slosh_coupler::interface::Q_FLUID;
use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

use crate::error::FluidError;
use crate::liquid::{decode_state, encode_state, Liquid, RollKinematics, VariableKind};
use crate::roll_inputs::RollInputs;

const VR_Q: ValueRef = 3;
const FIRST_MODEL_VR: ValueRef = 4;

/// A liquid model behind the component interface.
pub struct LiquidComponent<L: Liquid> {
    name: String,
    liquid: L,
    variables: Vec<Variable>,
    inputs: RollInputs,
    step_mean: bool,
    q_mean: f64,
    initialized: bool,
}

#[derive(Clone, Serialize, Deserialize)]
struct Saved<S> {
    liquid: S,
    value: [f64; 3],
    slope: [f64; 3],
    q_mean: f64,
}

impl<L: Liquid> LiquidComponent<L> {
    /// Wraps `liquid` as the component named `name`.
    pub fn new(name: &str, liquid: L) -> Self {
        let mut variables = RollInputs::variables();
        variables.push(Q_FLUID.variable(VR_Q, Causality::Output, "moment of the liquid on the tank about O, full depth"));
        for (k, v) in liquid.variables().iter().enumerate() {
            let causality = match v.kind {
                VariableKind::Output => Causality::Output,
                VariableKind::Local => Causality::Local,
                VariableKind::Parameter => Causality::Parameter,
            };
            variables.push(Variable::new(v.name, FIRST_MODEL_VR + k as ValueRef, causality, v.unit, v.description));
        }
        Self { name: name.into(), liquid, variables, inputs: RollInputs::default(), step_mean: false, q_mean: 0.0, initialized: false }
    }

    /// Makes `Q_fluid` the mean moment over the last coupling step instead of the
    /// moment at the communication point (before the first step: the moment at the
    /// start). Refused for a model that keeps no angular impulse.
    pub fn with_step_mean_moment(mut self, on: bool) -> Result<Self, ComponentError> {
        if on && self.liquid.impulse().is_none() {
            return Err(self.fail(format!("the {} liquid keeps no angular impulse, so its moment cannot be a step mean", self.liquid.model_name())));
        }
        self.step_mean = on;
        Ok(self)
    }

    /// The model.
    pub fn liquid(&self) -> &L {
        &self.liquid
    }

    /// The model, mutable (for set-up between construction and initialisation).
    pub fn liquid_mut(&mut self) -> &mut L {
        &mut self.liquid
    }

    fn fail(&self, message: String) -> ComponentError {
        ComponentError::Failed { component: self.name.clone(), message }
    }

    fn step_failed(&self, t: f64, e: FluidError) -> ComponentError {
        ComponentError::StepFailed { component: self.name.clone(), time: t, message: e.to_string() }
    }

    fn saved<'a>(&self, state: &'a SavedState, what: &str) -> Result<&'a Saved<L::State>, ComponentError> {
        state.downcast_ref::<Saved<L::State>>().ok_or_else(|| self.fail(format!("{what}: not a state of this component")))
    }
}

impl<L: Liquid> Component for LiquidComponent<L> {
    fn instance_name(&self) -> &str {
        &self.name
    }
    fn variables(&self) -> &[Variable] {
        &self.variables
    }
    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if RollInputs::owns(vr) {
            return self.inputs.set(&self.name, vr, value);
        }
        let index = vr.checked_sub(FIRST_MODEL_VR).map(|k| k as usize);
        match index.and_then(|k| self.liquid.variables().get(k).map(|v| (k, v.kind))) {
            Some((k, VariableKind::Parameter)) => {
                if self.initialized {
                    return Err(ComponentError::BadAccess {
                        component: self.name.clone(),
                        value_ref: vr,
                        reason: "is a parameter and cannot change after initialisation".into(),
                    });
                }
                if !value.is_finite() {
                    return Err(self.fail(format!("value {value} for parameter `{}` is not finite", self.variables[vr as usize].name)));
                }
                self.liquid.set_parameter(k, value).map_err(|e| self.fail(e.to_string()))
            }
            _ => Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "is not settable".into() }),
        }
    }
    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        match vr {
            0..=2 => Ok(self.inputs.value[vr as usize]),
            VR_Q => Ok(if self.step_mean { self.q_mean } else { self.liquid.moment() }),
            _ => {
                let k = (vr - FIRST_MODEL_VR) as usize;
                if k < self.liquid.variables().len() {
                    Ok(self.liquid.variable(k))
                } else {
                    Err(ComponentError::BadAccess { component: self.name.clone(), value_ref: vr, reason: "does not exist".into() })
                }
            }
        }
    }
    fn accepts_input_derivatives(&self) -> bool {
        self.liquid.accepts_input_derivatives()
    }
    fn set_real_input_derivative(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if !self.liquid.accepts_input_derivatives() {
            return Err(ComponentError::Unsupported { component: self.name.clone(), what: format!("input derivatives (value reference {vr})") });
        }
        self.inputs.set_derivative(&self.name, vr, value)
    }
    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        self.liquid.initialize(start_time, self.inputs.value).map_err(|e| self.step_failed(start_time, e))?;
        self.q_mean = self.liquid.moment();
        self.initialized = true;
        Ok(())
    }
    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(ComponentError::StepFailed { component: self.name.clone(), time: t, message: format!("step {dt} must be positive") });
        }
        let now = self.liquid.time();
        if (now - t).abs() > 1e-6 * dt {
            return Err(ComponentError::StepFailed { component: self.name.clone(), time: t, message: format!("asked to step from t = {t} s but the liquid is at t = {now} s") });
        }
        let impulse0 = self.liquid.impulse();
        let k: RollKinematics = self.inputs;
        self.liquid.advance(t, dt, k).map_err(|e| self.step_failed(t, e))?;
        let q = self.liquid.moment();
        if !q.is_finite() {
            return Err(ComponentError::StepFailed { component: self.name.clone(), time: t, message: format!("moment {q} is not finite") });
        }
        if let (Some(i0), Some(i1)) = (impulse0, self.liquid.impulse()) {
            self.q_mean = (i1 - i0) / dt;
        }
        self.inputs.end_step(dt);
        Ok(())
    }
    fn can_save_state(&self) -> bool {
        true
    }
    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        Ok(SavedState::new(Saved { liquid: self.liquid.save(), value: self.inputs.value, slope: self.inputs.slope, q_mean: self.q_mean }))
    }
    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        let s = self.saved(state, "restore_state")?.clone();
        self.liquid.restore(&s.liquid).map_err(|e| self.fail(e.to_string()))?;
        self.inputs = RollInputs { value: s.value, slope: s.slope };
        self.q_mean = s.q_mean;
        Ok(())
    }
    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        let s = self.saved(state, "serialize_state")?;
        encode_state(self.liquid.model_name(), s).map_err(|e| self.fail(e.to_string()))
    }
    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        let s: Saved<L::State> = decode_state(self.liquid.model_name(), bytes).map_err(|e| self.fail(e.to_string()))?;
        Ok(SavedState::new(s))
    }
}

#[cfg(test)]
mod tests {
    use crate::linear_sloshing::{LinearSloshing, LinearSloshingParams};
    use crate::{LinearSloshingLiquid, RigidLiquid, RigidLiquidParams};

    use super::*;

    const VR_ETA: ValueRef = 4;

    /// Held at an angle from the start the modal liquid is at rest with the static
    /// moment; stepping under a ramped input matches the model advanced directly; the
    /// state round trips through bytes and repeats the step bit for bit; strangers'
    /// states and steps from the wrong time are refused.
    #[test]
    fn steps_match_the_model_and_state_round_trips() {
        let p = LinearSloshingParams::default();
        let mut c = LiquidComponent::new("fluid", LinearSloshingLiquid::new(p).unwrap());
        assert_eq!(c.value_ref("eta_right").unwrap(), VR_ETA);
        c.set_real(0, 0.01).unwrap();
        c.initialize(0.0).unwrap();
        let mut m = LinearSloshing::new(p).unwrap();
        m.rest_at(0.01);
        assert_eq!(c.get_real(VR_Q).unwrap(), m.moment([0.01, 0.0, 0.0]));
        c.set_real_input_derivative(0, 0.1).unwrap();
        c.set_real_input_derivative(1, 0.2).unwrap();
        c.do_step(0.0, 0.01).unwrap();
        m.advance(0.01, |t| [0.01 + 0.1 * t, 0.2 * t, 0.0]);
        assert_eq!(c.get_real(VR_Q).unwrap(), m.moment([0.011, 0.002, 0.0]));
        let saved = c.save_state().unwrap();
        let bytes = c.serialize_state(&saved).unwrap();
        c.set_real(2, 1.0).unwrap();
        c.do_step(0.01, 0.01).unwrap();
        let (q, eta) = (c.get_real(VR_Q).unwrap(), c.get_real(VR_ETA).unwrap());
        let back = c.deserialize_state(&bytes).unwrap();
        c.restore_state(&back).unwrap();
        c.set_real(2, 1.0).unwrap();
        c.do_step(0.01, 0.01).unwrap();
        assert_eq!((c.get_real(VR_Q).unwrap(), c.get_real(VR_ETA).unwrap()), (q, eta));
        assert!(c.deserialize_state(b"[1,2]").is_err());
        assert!(c.do_step(0.5, 0.01).is_err(), "a step from the wrong time is refused");
        let mut r = LiquidComponent::new("fluid", RigidLiquid::new(RigidLiquidParams { added_inertia: 1.0, mass: 0.0, com_x: 0.0, com_y: 0.0, g: 9.81 }).unwrap());
        let e = r.deserialize_state(&bytes).unwrap_err().to_string();
        assert!(e.contains("linear_sloshing"), "{e}");
        assert!(c.with_step_mean_moment(true).is_err(), "the modal liquid keeps no impulse");
    }

    /// The rigid liquid's parameters are settable before initialisation only; its
    /// output does not change when new inputs are set (no direct feedthrough).
    #[test]
    fn rigid_liquid_parameters_and_no_feedthrough() {
        let p = RigidLiquidParams { added_inertia: 2.0, mass: 0.0, com_x: 0.0, com_y: 0.0, g: 9.81 };
        let mut c = LiquidComponent::new("fluid", RigidLiquid::new(p).unwrap());
        assert!(!c.accepts_input_derivatives());
        let ia = c.value_ref("added_inertia").unwrap();
        c.set_real(ia, 3.0).unwrap();
        assert!(c.set_real(ia, -1.0).is_err());
        c.set_real(2, 1.0).unwrap();
        c.initialize(0.0).unwrap();
        assert_eq!(c.get_real(VR_Q).unwrap(), -3.0);
        c.set_real(2, 2.0).unwrap();
        assert_eq!(c.get_real(VR_Q).unwrap(), -3.0, "no direct feedthrough");
        c.do_step(0.0, 0.1).unwrap();
        assert_eq!(c.get_real(VR_Q).unwrap(), -6.0);
        assert!(c.set_real(ia, 1.0).is_err(), "parameters are fixed after initialisation");
        assert!(c.set_real(0, f64::NAN).is_err());
        assert!(c.get_real(99).is_err());
    }
}
