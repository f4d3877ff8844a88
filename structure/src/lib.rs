//! Structural models of the SPHERIC Test 9 tank.
//!
//! The crate knows nothing of the fluid: it offers plain time-stepping models that
//! advance their own state over a step with a given (linearly varying) external
//! moment, behind the [`RollModel`] trait, and one generic adapter,
//! [`StructureComponent`], that puts any of them behind the co-simulation core's
//! component interface; [`PrescribedRoll`] fills the structure slot with a prescribed
//! roll instead.
//!
//! * [`SphericRoll`]: the benchmark's one-degree-of-freedom roll model with the
//!   moving mass, linear damping and Coulomb dry friction with true stick and slip.
//! * [`LinearRoll`]: a linear mass-spring-damper in roll, with a closed-form solution,
//!   that plugs into the same slot.
//! * [`RollParams::inferred_moment`], [`RollParams::energy`], [`RollParams::powers`]:
//!   the roll model read backwards and its energy budget, for analysing a roll history.
//! * [`MassMotion`]: the laws that move the mass along its rail (tabulated, sinusoid,
//!   fixed).
//!
//! Conventions (SPEC): x to the right along the tank bottom, y up, the roll angle
//! `phi` counter-clockwise positive, the rotation axis O at the origin.
#![deny(missing_docs)]

mod budget;
mod component;
mod error;
mod linear_roll;
mod mass_motion;
mod model;
mod prescribed;
mod rk4;
mod spheric_roll;

pub use budget::{local_quadratic_fit, EquivalentLinear, RollPowers};
pub use component::StructureComponent;
pub use error::StructureError;
pub use linear_roll::{LinearRoll, LinearRollParams};
pub use mass_motion::{mean_interval, mean_upcrossing_period, read_csv_columns, upcrossings, upcrossings_with_hysteresis, MassMotion, MassState, Sinusoid, Still, Tabulated, TableColumns};
pub use model::RollModel;
pub use prescribed::{PrescribedMotion, PrescribedRoll};
pub use rk4::rk4_step;
pub use spheric_roll::{FrictionMode, RollParameter, RollParams, RollState, SphericRoll};

/// The external moment over one step, varying linearly in time:
/// `Q(t0 + tau) = value + slope * tau` for `0 <= tau <= dt`.
///
/// A held input has `slope = 0`; this is FMI's input-derivative idea of order one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinearInput {
    /// Value at the start of the step [N m].
    pub value: f64,
    /// Rate of change over the step [N m / s].
    pub slope: f64,
}

impl LinearInput {
    /// A constant input.
    pub fn held(value: f64) -> Self {
        Self { value, slope: 0.0 }
    }
    /// The value `tau` seconds after the step's start.
    pub fn at(&self, tau: f64) -> f64 {
        self.value + self.slope * tau
    }
}
