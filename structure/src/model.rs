//! The structural slot: what every roll model offers the coupler.

use crate::{LinearInput, LinearRoll, RollParams, RollState, SphericRoll, StructureError};

/// A one-degree-of-freedom roll model that can fill the structure's slot.
///
/// Implemented by [`SphericRoll`] and [`LinearRoll`]; the coupler adapts any
/// implementation to its component interface.
pub trait RollModel: Send + std::fmt::Debug {
    /// Advances by `dt` with the external (fluid) moment `q`, linear over the step.
    fn step(&mut self, dt: f64, q: LinearInput) -> Result<(), StructureError>;
    /// The state.
    fn state(&self) -> &RollState;
    /// Replaces the state.
    fn set_state(&mut self, state: RollState);
    /// The roll acceleration at the current state with external moment `q`.
    fn acceleration(&self, q: f64) -> f64;
    /// The moving mass's position and velocity at `t` ([0, 0] without a moving mass).
    fn mass_position(&self, t: f64) -> [f64; 2];
    /// The structure's own moment of inertia about O at `t`, for coupling diagnostics.
    fn inertia_at(&self, t: f64) -> f64;
    /// Names, units and values of the parameters.
    fn parameters(&self) -> Vec<(&'static str, &'static str, f64)>;
    /// Sets a parameter by name (before the run starts).
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), StructureError>;
}

fn unknown(name: &str, value: f64) -> StructureError {
    StructureError::InvalidParameter { name: name.into(), value, reason: "no such parameter".into() }
}

impl RollModel for SphericRoll {
    fn step(&mut self, dt: f64, q: LinearInput) -> Result<(), StructureError> {
        SphericRoll::step(self, dt, q)
    }
    fn state(&self) -> &RollState {
        SphericRoll::state(self)
    }
    fn set_state(&mut self, state: RollState) {
        SphericRoll::set_state(self, state)
    }
    fn acceleration(&self, q: f64) -> f64 {
        SphericRoll::acceleration(self, q)
    }
    fn mass_position(&self, t: f64) -> [f64; 2] {
        let m = self.mass(t);
        [m.xi, m.xi_dot]
    }
    fn inertia_at(&self, t: f64) -> f64 {
        self.inertia(self.mass(t).xi)
    }
    fn parameters(&self) -> Vec<(&'static str, &'static str, f64)> {
        let p = self.params();
        RollParams::TABLE.iter().map(|d| (d.name, d.unit, d.get(p))).collect()
    }
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), StructureError> {
        let mut p = *self.params();
        match RollParams::parameter(name) {
            Some(d) => *(d.field)(&mut p) = value,
            None => return Err(unknown(name, value)),
        }
        self.set_params(p)
    }
}

impl RollModel for LinearRoll {
    fn step(&mut self, dt: f64, q: LinearInput) -> Result<(), StructureError> {
        LinearRoll::step(self, dt, q)
    }
    fn state(&self) -> &RollState {
        LinearRoll::state(self)
    }
    fn set_state(&mut self, state: RollState) {
        LinearRoll::set_state(self, state)
    }
    fn acceleration(&self, q: f64) -> f64 {
        LinearRoll::acceleration(self, q)
    }
    fn mass_position(&self, _t: f64) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn inertia_at(&self, _t: f64) -> f64 {
        self.params().inertia
    }
    fn parameters(&self) -> Vec<(&'static str, &'static str, f64)> {
        let p = self.params();
        vec![
            ("inertia", "kg.m2", p.inertia),
            ("damping", "N.m.s/rad", p.damping),
            ("stiffness", "N.m/rad", p.stiffness),
            ("moment", "N.m", p.moment),
        ]
    }
    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), StructureError> {
        let mut p = *self.params();
        match name {
            "inertia" => p.inertia = value,
            "damping" => p.damping = value,
            "stiffness" => p.stiffness = value,
            "moment" => p.moment = value,
            _ => return Err(unknown(name, value)),
        }
        self.set_params(p)
    }
}
