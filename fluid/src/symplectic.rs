//! A second-order symplectic (kick-drift-kick midpoint) scheme, the position-Verlet
//! variant used by DualSPHysics (Monaghan 2005; Parshikov et al. 2000):
//!
//! predictor: `x* = x + dt/2 v`, `v* = v + dt/2 a(t)`, `rho* = rho + dt/2 drho(t)`;
//! corrector with the rates at the midpoint: `v' = v + dt a*`, `rho' = rho + dt drho*`,
//! `x' = x + dt (v + v')/2`; then the rates of the new state, which the next step's
//! predictor reuses. Two force evaluations per step.

use rayon::prelude::*;

use crate::error::FluidError;
use crate::integrator::{Evaluate, Integrator};
use crate::particles::{Particles, Rates};
use crate::pec::Pec;

/// Symplectic position-Verlet midpoint scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Symplectic;

const MIN: usize = 512;

impl<const D: usize> Integrator<D> for Symplectic {
    fn evaluations(&self) -> usize {
        2
    }

    fn advance(&self, p: &mut Particles<D>, rates: &mut Rates<D>, s: &mut Particles<D>, t: f64, dt: f64, eval: &mut Evaluate<'_, D>)
        -> Result<(), FluidError> {
        // The one-evaluation scheme's step, then the rates of the new state for the next
        // predictor.
        Pec.advance(p, rates, s, t, dt, eval)?;
        eval(p, rates, t + dt)
    }
}

/// The predictor half step from the rates given: the start state copied to `s`, then
/// `x* = x + dt/2 v`, `v* = v + dt/2 a`, `rho* = rho + dt/2 drho`.
pub(crate) fn predict<const D: usize>(p: &mut Particles<D>, rates: &Rates<D>, s: &mut Particles<D>, dt: f64) {
    let h = 0.5 * dt;
    if s.len() != p.len() || s.mass() != p.mass() {
        s.copy_from(p);
    }
    // One parallel pass per half step (each fork-join costs the 2D step a few per cent
    // on two threads): the copy of the start state and the predictor together, then
    // the corrector; each particle's operations are those of the separate loops, in
    // the same order, so the bits do not change.
    let (x, v, rho) = p.split_mut();
    let (x0, v0, rho0) = s.split_mut();
    let (a, drho) = (&rates.a[..], &rates.drho[..]);
    (x.par_chunks_mut(MIN), v.par_chunks_mut(MIN), rho.par_chunks_mut(MIN), x0.par_chunks_mut(MIN), v0.par_chunks_mut(MIN), rho0.par_chunks_mut(MIN), a.par_chunks(MIN), drho.par_chunks(MIN))
        .into_par_iter()
        .for_each(|(x, v, rho, x0, v0, rho0, a, d)| {
            x0.copy_from_slice(x);
            v0.copy_from_slice(v);
            rho0.copy_from_slice(rho);
            for k in 0..x.len() {
                x[k] += v[k] * h;
                v[k] += a[k] * h;
                rho[k] += d[k] * h;
            }
        });
}

/// The corrector from the start state `s` and the midpoint rates: `v' = v + dt a*`,
/// `rho' = rho + dt drho*`, `x' = x + dt (v + v')/2`.
pub(crate) fn correct<const D: usize>(p: &mut Particles<D>, rates: &Rates<D>, s: &Particles<D>, dt: f64) {
    let h = 0.5 * dt;
    let (x, v, rho) = p.split_mut();
    let (x0, v0, rho0) = (s.x(), s.v(), s.rho());
    let (a, drho) = (&rates.a[..], &rates.drho[..]);
    (x.par_chunks_mut(MIN), v.par_chunks_mut(MIN), rho.par_chunks_mut(MIN), x0.par_chunks(MIN), v0.par_chunks(MIN), rho0.par_chunks(MIN), a.par_chunks(MIN), drho.par_chunks(MIN))
        .into_par_iter()
        .for_each(|(x, v, rho, x0, v0, rho0, a, d)| {
            for k in 0..x.len() {
                v[k] = v0[k] + a[k] * dt;
                rho[k] = rho0[k] + d[k] * dt;
                x[k] = x0[k] + (v0[k] + v[k]) * h;
            }
        });
}
