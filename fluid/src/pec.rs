//! Predict-evaluate-correct: the symplectic midpoint scheme of [`crate::Symplectic`] with
//! one force evaluation per step instead of two (the PEC mode of predictor-corrector
//! schemes, as PySPH names it).
//!
//! predictor with the rates of the previous step's midpoint (at the first step, those of
//! the initial state): `x* = x + dt/2 v`, `v* = v + dt/2 a_prev`, `rho* = rho + dt/2
//! drho_prev`; the one evaluation at the midpoint; the corrector `v' = v + dt a*`, `rho'
//! = rho + dt drho*`, `x' = x + dt (v + v')/2`, as in the symplectic scheme. The
//! midpoint's rates are kept for the next predictor, so the state at the end of a step is
//! never evaluated.
//!
//! The predictor's rates are a step old: an `O(dt)` error in the midpoint state's
//! velocity and density, `O(dt^2)` in its rates and `O(dt^3)` per step in the corrector,
//! so the scheme stays second order. For an undamped oscillation of frequency `omega` its
//! amplification per step is that of the second-order Adams-Bashforth scheme, `1 +
//! (omega dt)^4 / 4` to leading order against `1 + (omega dt)^4 / 8` for the two-evaluation
//! scheme: both rely on the density diffusion and the viscosity to damp the acoustic
//! modes at the acoustic CFL limit, this one a little more. The moment of a step is its
//! midpoint's (which the work and impulse of a step use in either scheme).

use crate::error::FluidError;
use crate::integrator::{Evaluate, Integrator};
use crate::particles::{Particles, Rates};
use crate::symplectic::{correct, predict};

/// Predict-evaluate-correct: one force evaluation per step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pec;

impl<const D: usize> Integrator<D> for Pec {
    fn evaluations(&self) -> usize {
        1
    }

    fn advance(&self, p: &mut Particles<D>, rates: &mut Rates<D>, s: &mut Particles<D>, t: f64, dt: f64, eval: &mut Evaluate<'_, D>)
        -> Result<(), FluidError> {
        predict(p, rates, s, dt);
        eval(p, rates, t + 0.5 * dt)?;
        correct(p, rates, s, dt);
        Ok(())
    }
}
