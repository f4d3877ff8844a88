//! The liquid frozen as a rigid body: a liquid whose coupling behaviour is known in
//! closed form (the co-simulation crate's `stability` module).
//!
//! Behind the component interface: inputs `phi`, `phi_dot`, `phi_ddot` (the tank's
//! roll, as every liquid has them); output `Q_fluid`, the moment of the frozen liquid
//! on the tank about O; parameters `added_inertia`, `mass`, `com_x`, `com_y`, `g`.
//!
//! # The moment
//!
//! A rigid liquid of mass `m` with centre of mass `(x_c, y_c)` in the tank frame
//! (x right along the bottom, y up, origin O) and moment of inertia `I_a` about O
//! rotates with the tank. The tank must supply its angular acceleration and holds its
//! weight, so the liquid acts on the tank with the reaction moment
//! `Q = -I_a phi'' + Q_g(phi)`. Rotated counter-clockwise by `phi`, the centre of mass
//! is at `X = x_c cos(phi) - y_c sin(phi)`, `Y = x_c sin(phi) + y_c cos(phi)`; the
//! weight `(0, -m g)` there has the moment `X F_y - Y F_x` about O, so
//!
//! ```text
//! Q_g(phi) = -m g (x_c cos(phi) - y_c sin(phi)) = m g (y_c sin(phi) - x_c cos(phi)).
//! ```
//!
//! Checks: a point mass on the rail at `x_c = xi > 0`, `y_c = 0` gives `-m g xi cos(phi)`,
//! pushing the right side down (SPEC.md's sign); a liquid below O (`y_c < 0`) gives
//! `Q_g ~ m g y_c phi`, restoring, as SPEC.md says a frozen liquid is.
//!
//! The moment at a communication point is computed at the end of each step (and at
//! initialisation) from the kinematics then standing, held over the step (the model
//! takes no input derivatives), so the output does not change when new inputs are
//! set: no direct feedthrough.

use crate::error::FluidError;
use crate::liquid::{Liquid, LiquidVariable, RollKinematics};

/// Parameters of the rigid liquid; SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigidLiquidParams {
    /// Moment of inertia of the frozen liquid about O, `I_a` [kg m^2].
    pub added_inertia: f64,
    /// Its mass \[kg\].
    pub mass: f64,
    /// Centre of mass, x in the tank frame \[m\].
    pub com_x: f64,
    /// Centre of mass, y in the tank frame (negative below O) \[m\].
    pub com_y: f64,
    /// Gravity [m/s^2].
    pub g: f64,
}

impl RigidLiquidParams {
    /// The gravity moment about O at roll angle `phi` [N m].
    pub fn gravity_moment(&self, phi: f64) -> f64 {
        let (s, c) = phi.sin_cos();
        self.mass * self.g * (self.com_y * s - self.com_x * c)
    }

    /// The moment on the tank at roll angle `phi` and acceleration `phi_ddot` [N m].
    pub fn moment(&self, phi: f64, phi_ddot: f64) -> f64 {
        -self.added_inertia * phi_ddot + self.gravity_moment(phi)
    }

    /// Checks: inertia and mass not negative, gravity not negative, all finite.
    pub fn validate(&self) -> Result<(), String> {
        for (n, v, ok) in [
            ("added_inertia", self.added_inertia, self.added_inertia >= 0.0),
            ("mass", self.mass, self.mass >= 0.0),
            ("com_x", self.com_x, true),
            ("com_y", self.com_y, true),
            ("g", self.g, self.g >= 0.0),
        ] {
            if !v.is_finite() || !ok {
                return Err(format!("`{n}` = {v}: must be a finite{} number", if ok { "" } else { ", non-negative" }));
            }
        }
        Ok(())
    }
}

/// The frozen liquid as a [`Liquid`].
#[derive(Clone, Debug)]
pub struct RigidLiquid {
    params: RigidLiquidParams,
    state: RigidLiquidState,
}

/// The saved state of a [`RigidLiquid`]: time, the kinematics and the moment.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigidLiquidState {
    t: f64,
    q: f64,
}

const RIGID_VARIABLES: [LiquidVariable; 5] = [
    LiquidVariable::parameter("added_inertia", "kg.m2", "moment of inertia of the liquid about O"),
    LiquidVariable::parameter("mass", "kg", "mass of the liquid"),
    LiquidVariable::parameter("com_x", "m", "centre of mass, x in the tank frame"),
    LiquidVariable::parameter("com_y", "m", "centre of mass, y in the tank frame"),
    LiquidVariable::parameter("g", "m/s2", "gravity"),
];

impl RigidLiquid {
    /// A rigid liquid with `params` (checked).
    pub fn new(params: RigidLiquidParams) -> Result<Self, FluidError> {
        params.validate().map_err(FluidError::Invalid)?;
        Ok(Self { params, state: RigidLiquidState { t: 0.0, q: 0.0 } })
    }

    /// The parameters.
    pub fn params(&self) -> &RigidLiquidParams {
        &self.params
    }
}

impl Liquid for RigidLiquid {
    type State = RigidLiquidState;

    fn model_name(&self) -> &'static str {
        "rigid_liquid"
    }
    fn variables(&self) -> &[LiquidVariable] {
        &RIGID_VARIABLES
    }
    fn variable(&self, index: usize) -> f64 {
        let p = &self.params;
        [p.added_inertia, p.mass, p.com_x, p.com_y, p.g][index.min(4)]
    }
    fn set_parameter(&mut self, index: usize, value: f64) -> Result<(), FluidError> {
        let mut p = self.params;
        match index {
            0 => p.added_inertia = value,
            1 => p.mass = value,
            2 => p.com_x = value,
            3 => p.com_y = value,
            4 => p.g = value,
            _ => return Err(FluidError::NotAParameter { model: self.model_name(), index }),
        }
        p.validate().map_err(FluidError::Invalid)?;
        self.params = p;
        Ok(())
    }
    fn accepts_input_derivatives(&self) -> bool {
        false
    }
    fn initialize(&mut self, t0: f64, kinematics: [f64; 3]) -> Result<(), FluidError> {
        self.state = RigidLiquidState { t: t0, q: self.params.moment(kinematics[0], kinematics[2]) };
        Ok(())
    }
    fn advance(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        let end = kinematics.at(dt);
        self.state = RigidLiquidState { t: t + dt, q: self.params.moment(end[0], end[2]) };
        Ok(())
    }
    fn time(&self) -> f64 {
        self.state.t
    }
    fn moment(&self) -> f64 {
        self.state.q
    }
    fn save(&self) -> RigidLiquidState {
        self.state
    }
    fn restore(&mut self, state: &RigidLiquidState) -> Result<(), FluidError> {
        self.state = *state;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moment_has_the_spec_signs() {
        let p = RigidLiquidParams { added_inertia: 2.0, mass: 10.0, com_x: 0.1, com_y: -0.4, g: 9.81 };
        // At phi = 0 the weight of a centre of mass right of O pushes the right side down.
        assert!((p.gravity_moment(0.0) - (-10.0 * 9.81 * 0.1)).abs() < 1e-12);
        // Centred and below O: restoring, m g y_c sin(phi).
        let c = RigidLiquidParams { com_x: 0.0, ..p };
        assert!(c.gravity_moment(0.1) < 0.0 && c.gravity_moment(-0.1) > 0.0);
        assert!((c.gravity_moment(0.1) - 10.0 * 9.81 * (-0.4) * 0.1f64.sin()).abs() < 1e-12);
        // Geometric check: the moment of the weight at the rotated centre of mass.
        let phi = 0.3f64;
        let x_world = p.com_x * phi.cos() - p.com_y * phi.sin();
        assert!((p.gravity_moment(phi) - x_world * (-p.mass * p.g)).abs() < 1e-12);
        // The inertial part opposes the acceleration.
        assert!((p.moment(0.0, 1.5) - p.gravity_moment(0.0) + 3.0).abs() < 1e-12);
    }

    #[test]
    fn liquid_holds_the_end_kinematics_and_state_round_trips() {
        let p = RigidLiquidParams { added_inertia: 2.0, mass: 0.0, com_x: 0.0, com_y: 0.0, g: 9.81 };
        let mut c = RigidLiquid::new(p).unwrap();
        assert!(!c.accepts_input_derivatives());
        c.initialize(0.0, [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(c.moment(), -2.0);
        c.advance(0.0, 0.1, RollKinematics::held([0.0, 0.0, 3.0])).unwrap();
        assert_eq!((c.moment(), c.time()), (-6.0, 0.1));
        let s = c.save();
        c.advance(0.1, 0.1, RollKinematics::held([0.0, 0.0, 0.0])).unwrap();
        c.restore(&s).unwrap();
        assert_eq!(c.moment(), -6.0);
        assert!(c.set_parameter(0, -1.0).is_err(), "a negative inertia is refused");
        c.set_parameter(0, 1.0).unwrap();
        assert_eq!(c.variable(0), 1.0);
    }
}
