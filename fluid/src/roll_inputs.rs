//! The roll kinematics that drive a fluid component: `phi`, `phi_dot`, `phi_ddot` at
//! value references 0, 1 and 2, held over a step or ramped by first-order input
//! derivatives (FMI's `SetRealInputDerivatives`).

use slosh_coupler::interface::ROLL_INPUTS;
use slosh_coupler::{Causality, ComponentError, ValueRef, Variable};

use crate::liquid::RollKinematics;

/// The component's roll inputs are the liquid's [`RollKinematics`]: the values at the
/// step's start and their rates over the step; here the component's side of them.
pub(crate) type RollInputs = RollKinematics;

impl RollKinematics {
    /// The three input variables, value references 0, 1, 2.
    pub(crate) fn variables() -> Vec<Variable> {
        let what = ["roll angle of the tank", "roll rate", "roll acceleration"];
        ROLL_INPUTS.iter().zip(what).enumerate().map(|(k, (v, d))| v.variable(k as ValueRef, Causality::Input, d)).collect()
    }

    /// Whether `vr` is one of the inputs.
    pub(crate) fn owns(vr: ValueRef) -> bool {
        vr <= 2
    }

    /// Sets input `vr` (held: its derivative is reset), refusing other references and
    /// non-finite values in the name of `component`.
    pub(crate) fn set(&mut self, component: &str, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if !Self::owns(vr) {
            return Err(ComponentError::BadAccess { component: component.into(), value_ref: vr, reason: "is not an input".into() });
        }
        if !value.is_finite() {
            return Err(ComponentError::Failed { component: component.into(), message: format!("input {} = {value} is not finite", ROLL_INPUTS[vr as usize].name) });
        }
        self.value[vr as usize] = value;
        self.slope[vr as usize] = 0.0;
        Ok(())
    }

    /// Sets the first time derivative of input `vr` over the next step.
    pub(crate) fn set_derivative(&mut self, component: &str, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if !Self::owns(vr) || !value.is_finite() {
            return Err(ComponentError::BadAccess { component: component.into(), value_ref: vr, reason: format!("derivative {value} refused (inputs are 0..2, finite)") });
        }
        self.slope[vr as usize] = value;
        Ok(())
    }

    /// Moves the inputs to the end of a step of `dt` and holds them there.
    pub(crate) fn end_step(&mut self, dt: f64) {
        self.value = self.at(dt);
        self.slope = [0.0; 3];
    }
}
