//! Time integrator trait, and the choice of scheme of the SPH liquid.

use crate::error::FluidError;
use crate::particles::{Particles, Rates};
use crate::pec::Pec;
use crate::symplectic::Symplectic;

/// The force evaluation an integrator calls: fills the rates of the given state at
/// the given time.
pub type Evaluate<'a, const D: usize> = dyn FnMut(&Particles<D>, &mut Rates<D>, f64) -> Result<(), FluidError> + 'a;

/// Advances the particles by one time step.
///
/// On entry `rates` hold the rates the step's predictor takes (after a solver's
/// (re)initialisation, those of `p` at time `t`); on exit they hold those the next step's
/// predictor takes: the new state's at `t + dt` ([`Symplectic`]) or the step's midpoint's
/// ([`Pec`]).
pub trait Integrator<const D: usize>: Clone + Send + Sync {
    /// Force evaluations per step.
    fn evaluations(&self) -> usize;
    /// One step; `scratch` is working storage of the same size as `p`.
    fn advance(&self, p: &mut Particles<D>, rates: &mut Rates<D>, scratch: &mut Particles<D>, t: f64, dt: f64, eval: &mut Evaluate<'_, D>)
        -> Result<(), FluidError>;
}

/// The time scheme of the SPH liquid, chosen at run time (case file:
/// `fluid.time_scheme`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SphTimeScheme {
    /// [`Symplectic`]: two force evaluations per step.
    #[default]
    Symplectic,
    /// [`Pec`]: the same predictor and corrector with one force evaluation per step.
    Pec,
}

impl<const D: usize> Integrator<D> for SphTimeScheme {
    fn evaluations(&self) -> usize {
        match self {
            SphTimeScheme::Symplectic => Integrator::<D>::evaluations(&Symplectic),
            SphTimeScheme::Pec => Integrator::<D>::evaluations(&Pec),
        }
    }

    fn advance(&self, p: &mut Particles<D>, rates: &mut Rates<D>, scratch: &mut Particles<D>, t: f64, dt: f64, eval: &mut Evaluate<'_, D>)
        -> Result<(), FluidError> {
        match self {
            SphTimeScheme::Symplectic => Symplectic.advance(p, rates, scratch, t, dt, eval),
            SphTimeScheme::Pec => Pec.advance(p, rates, scratch, t, dt, eval),
        }
    }
}
