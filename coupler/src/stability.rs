//! Stability of the coupling schemes with a rigid liquid, in closed form, and the
//! measurement of stability from a run (the envelope growth rate).
//!
//! # The model problem
//!
//! A structure `I_s phi'' + c phi' + k phi = Q` coupled to the rigid liquid
//! ([`slosh_fluid::RigidLiquid`]), `Q = -I_a phi'' + Q_g(phi)`, with the
//! added-inertia ratio `r = I_a / I_s`. The coupled system is the oscillator
//! `(I_s + I_a) phi'' + c phi' + k phi = Q_g(phi)`, stable for any `r`; a partitioned
//! scheme may not be.
//!
//! # Explicit schemes ("lagged moment")
//!
//! Exactly what the master does ([`crate::CoSimulation`], fluid first): in step
//! `n -> n+1` the fluid is driven with the structure's kinematics *predicted* for
//! `t_{n+1}` from its outputs at `t_n, t_{n-1}, t_{n-2}`, so its moment `Q_{n+1}` uses
//! `a^p_{n+1} = sum_j w_j a_{n-j}` (`a = phi''`; weights of [`crate::Predictor`]:
//! `1`; `2, -1`; `3, -3, 1`). The structure then integrates over the step with `Q`
//! ramped from `Q_n` to `Q_{n+1}` and outputs `a_{n+1} = (Q_{n+1} - c phi'_{n+1} - k
//! phi_{n+1}) / I_s`. Hence
//!
//! ```text
//! a_{n+1} = -r sum_j w_j a_{n-j} + (terms in phi, phi', Q_g)
//! ```
//!
//! A mode that alternates from step to step changes `phi'` by `O(dt)` and `phi` by
//! `O(dt^2)` of its amplitude in `a`, so in the limit `dt -> 0` (`omega dt << 1`, with
//! `omega` the structure's frequency) the other terms drop out and the scheme is
//! stable exactly when every root of the characteristic polynomial lies in the unit
//! disc:
//!
//! | predictor | polynomial (serial)              | limit on r |
//! |-----------|----------------------------------|------------|
//! | constant  | `z + r`                          | `r < 1`    |
//! | linear    | `z^2 + 2 r z - r`                | `r < 1/3`  |
//! | quadratic | `z^3 + 3 r z^2 - 3 r z + r`      | `r < 1/7`  |
//!
//! In each case the root that leaves the disc does so through `z = -1` (setting
//! `z = -1` gives `r = 1`, `1/3`, `1/7`); that no complex pair leaves first is checked
//! numerically by [`spectral_radius`] in this module's tests. The instability is an
//! oscillation of period two coupling steps, and at the limit it does not depend on
//! `dt`: refining the step does not cure it.
//!
//! The parallel (Jacobi) scheme also lags the moment the structure receives: the
//! structure is fed `Q^p_{n+1} = sum_j w_j Q_{n-j}`, and `Q_n` itself was computed from
//! predicted kinematics, so the polynomial is `z^(2m+2) + r (z^m P(1/z))^2` with
//! `P` the predictor's weights and `m` its order. For the constant predictor this is
//! `z^2 + r`: the same limit `r < 1`, with the growth per step `sqrt(r)`. With the
//! linear predictor, `z^4 + r (2 z - 1)^2`, the limit is `r < (2 sqrt(3) - 3) / 3 =
//! 0.1547` (a complex pair leaves the disc, not `z = -1`); with the quadratic one
//! `r < 0.0316` ([`explicit_limit`] computes them). Extrapolating the moment as well
//! as the kinematics compounds the lag: the parallel scheme is never better.
//!
//! What "lagged" means here: the moment the structure integrates over a step is
//! computed from kinematics the structure had *before* the step (or extrapolated from
//! them). The structure receives the moment's new value within the step (serial), so
//! only the acceleration feedback is delayed.
//!
//! # Implicit scheme: relaxed fixed-point iteration
//!
//! The unknown is the end-of-step kinematics `x = (phi, phi', phi'')` fed to the
//! fluid; one sweep returns `x~ = H(x)`. For the rigid liquid, `H` depends on `x` only
//! through the moment `Q(x) = -I_a x'' + Q_g(x_phi)`, so its Jacobian has rank one,
//! `J = u v^T` with `v = dQ/dx = (Q_g', 0, -I_a)` and `u = dx~/dQ = (dt^2/6, dt/2,
//! 1 - c dt/2 - k dt^2/6) / I_s` (the ramped moment's effect on the structure's end
//! state). Its one non-zero eigenvalue is
//!
//! ```text
//! lambda = v . u = -r (1 - c dt / (2 I_s) - k dt^2 / (6 I_s)) + Q_g' dt^2 / (6 I_s)  ->  -r.
//! ```
//!
//! Relaxation `x <- x + omega (H(x) - x)` multiplies the error by `1 - omega (1 -
//! lambda)` along that direction and by `1 - omega` across it, so it converges for
//! `0 < omega < 2 / (1 - lambda)`, that is `0 < omega < 2 / (1 + r)` as `dt -> 0`
//! ([`relaxation_limit`]); the best factor is `1 / (1 + r)`, which converges in one
//! update. The plain iteration (`omega = 1`) diverges once `r > 1`. Aitken's factor
//! and IQN-ILS's secant model both identify `lambda` from two sweeps, so they
//! converge for any `r`.
//!
//! # Measuring stability
//!
//! [`envelope_growth_rate`] fits `ln max|x|` over consecutive time windows with a
//! straight line: its slope `sigma` [1/s] is the growth rate of the envelope. A run is
//! called unstable when `sigma` exceeds a tolerance (the physical motion of a damped
//! or resonantly driven roll grows at most slowly, the spurious mode by
//! `ln|z| / dt`), when a value becomes non-finite, or when an implicit step fails.

use crate::{CoSimulation, CouplingError, Predictor};

/// Which explicit scheme a closed-form result is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExplicitKind {
    /// Staggered Gauss-Seidel, fluid first.
    Serial,
    /// Jacobi.
    Parallel,
}

/// The characteristic polynomial of the added-inertia mode (coefficients, highest
/// power first) for the explicit scheme `kind` with `predictor` and ratio `r`.
pub fn characteristic_polynomial(kind: ExplicitKind, predictor: Predictor, r: f64) -> Vec<f64> {
    let w = predictor.weights(3);
    let m = w.len() - 1;
    match kind {
        ExplicitKind::Serial => {
            // z^(m+1) + r (w0 z^m + w1 z^(m-1) + ...)
            let mut p = vec![1.0];
            p.extend(w.iter().map(|wj| r * wj));
            p
        }
        ExplicitKind::Parallel => {
            // z^(2m+2) + r (z^m P(1/z))^2
            let mut sq = vec![0.0; 2 * m + 1];
            for (i, a) in w.iter().enumerate() {
                for (j, b) in w.iter().enumerate() {
                    sq[i + j] += a * b;
                }
            }
            let mut p = vec![1.0, 0.0];
            p.extend(sq.iter().map(|c| r * c));
            p
        }
    }
}

/// The largest modulus of the roots of a polynomial (coefficients highest power
/// first, leading one non-zero), by the Durand-Kerner iteration.
pub fn spectral_radius(coefficients: &[f64]) -> f64 {
    let n = coefficients.len() - 1;
    if n == 0 {
        return 0.0;
    }
    let a: Vec<f64> = coefficients.iter().map(|c| c / coefficients[0]).collect();
    type C = (f64, f64);
    let mul = |x: C, y: C| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
    let div = |x: C, y: C| {
        let d = y.0 * y.0 + y.1 * y.1;
        ((x.0 * y.0 + x.1 * y.1) / d, (x.1 * y.0 - x.0 * y.1) / d)
    };
    let eval = |z: C| a.iter().fold((0.0, 0.0), |acc, c| {
        let p = mul(acc, z);
        (p.0 + c, p.1)
    });
    let bound = 1.0 + a[1..].iter().fold(0.0f64, |m, c| m.max(c.abs()));
    let mut z: Vec<C> = (0..n)
        .map(|k| {
            let th = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + 0.4;
            (0.5 * bound * th.cos(), 0.5 * bound * th.sin())
        })
        .collect();
    for _ in 0..500 {
        let mut delta = 0.0f64;
        for i in 0..n {
            let mut den = (1.0, 0.0);
            for j in 0..n {
                if i != j {
                    den = mul(den, (z[i].0 - z[j].0, z[i].1 - z[j].1));
                }
            }
            let step = div(eval(z[i]), den);
            z[i] = (z[i].0 - step.0, z[i].1 - step.1);
            delta = delta.max(step.0.hypot(step.1));
        }
        if delta < 1e-14 {
            break;
        }
    }
    z.iter().map(|c| c.0.hypot(c.1)).fold(0.0, f64::max)
}

/// The largest added-inertia ratio `r` for which the explicit scheme is stable in the
/// limit of small steps (bisection on [`spectral_radius`] = 1).
pub fn explicit_limit(kind: ExplicitKind, predictor: Predictor) -> f64 {
    let (mut lo, mut hi) = (1e-6, 4.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if spectral_radius(&characteristic_polynomial(kind, predictor, mid)) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The closed-form limits of the serial scheme: `1`, `1/3`, `1/7`.
pub fn explicit_serial_limit(predictor: Predictor) -> f64 {
    match predictor {
        Predictor::Constant => 1.0,
        Predictor::Linear => 1.0 / 3.0,
        Predictor::Quadratic => 1.0 / 7.0,
    }
}

/// The largest relaxation factor for which the relaxed fixed-point iteration
/// converges with added-inertia ratio `r`: `2 / (1 + r)`.
pub fn relaxation_limit(r: f64) -> f64 {
    2.0 / (1.0 + r)
}

/// The growth rate [1/s] of the envelope of `x(t)`: the least-squares slope of
/// `ln max|x|` over `windows` equal windows of time. Infinite if a value is not
/// finite; windows where `x` is identically zero are skipped.
pub fn envelope_growth_rate(t: &[f64], x: &[f64], windows: usize) -> f64 {
    if x.iter().any(|v| !v.is_finite()) {
        return f64::INFINITY;
    }
    let n = t.len().min(x.len());
    if n < 2 || windows < 2 {
        return 0.0;
    }
    let (t0, t1) = (t[0], t[n - 1]);
    let width = (t1 - t0) / windows as f64;
    let mut pts = Vec::with_capacity(windows);
    for w in 0..windows {
        let (a, b) = (t0 + w as f64 * width, t0 + (w + 1) as f64 * width);
        let m = (0..n).filter(|&i| t[i] >= a && (t[i] < b || w + 1 == windows)).map(|i| x[i].abs()).fold(0.0, f64::max);
        if m > 0.0 {
            pts.push((0.5 * (a + b), m.ln()));
        }
    }
    if pts.len() < 2 {
        return 0.0;
    }
    let k = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / k;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / k;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    sxy / sxx
}

/// The verdict on one run of a co-simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Assessment {
    /// Neither signal's envelope grew faster than the tolerance, nothing became
    /// non-finite, and no step failed.
    pub stable: bool,
    /// The larger of the envelope growth rates of the signals [1/s] (infinite if one
    /// became non-finite or a step failed).
    pub growth_rate: f64,
    /// Envelope growth rate of each signal [1/s].
    pub signal_growth: Vec<f64>,
    /// Mean sweeps per coupling step.
    pub mean_iterations: f64,
    /// Most sweeps in one coupling step.
    pub max_iterations: usize,
    /// Steps that did not meet the convergence test.
    pub nonconverged_steps: usize,
    /// Coupling steps made.
    pub steps: usize,
    /// Interface work, fluid side minus structure side, at the end \[J\] (NaN if unknown).
    pub work_difference: f64,
    /// Why the run stopped early, if it did.
    pub error: Option<String>,
}

/// Runs `sim` (initialised or not) to `end_time` and judges its stability from the
/// envelopes of the `signals` (`component.variable`, e.g. `structure.phi` and
/// `structure.phi_ddot`) fitted over `windows` windows: unstable if a growth rate
/// exceeds `growth_tol` [1/s], a value becomes non-finite or a step fails.
/// `work_probe` names the structure-side interface work (e.g. `structure.work_fluid`).
pub fn assess(
    sim: &mut CoSimulation,
    end_time: f64,
    signals: &[&str],
    work_probe: Option<&str>,
    windows: usize,
    growth_tol: f64,
) -> Result<Assessment, CouplingError> {
    sim.initialize()?;
    let mut ports = Vec::new();
    for s in signals {
        ports.push(sim.system().port(s).map_err(CouplingError::Configuration)?.0);
    }
    let mut t = vec![sim.time()];
    let mut x: Vec<Vec<f64>> = Vec::with_capacity(ports.len());
    for p in &ports {
        x.push(vec![sim.system_mut().get_port(*p)?]);
    }
    let n_steps = ((end_time - sim.time()) / sim.dt() - 1e-9).ceil().max(0.0) as usize;
    let (mut it_sum, mut it_max, mut nonconv, mut steps) = (0usize, 0usize, 0usize, 0usize);
    let mut error = None;
    for _ in 0..n_steps {
        match sim.step() {
            Ok(rep) => {
                steps += 1;
                it_sum += rep.iterations;
                it_max = it_max.max(rep.iterations);
                nonconv += usize::from(!rep.converged);
                t.push(rep.time);
                let mut finite = true;
                for (k, p) in ports.iter().enumerate() {
                    let v = sim.system_mut().get_port(*p)?;
                    finite &= v.is_finite() && v.abs() < 1e150;
                    x[k].push(v);
                }
                if !finite {
                    error = Some(format!("a signal became non-finite or overflowed at t = {} s", rep.time));
                    break;
                }
            }
            Err(e) => {
                error = Some(e.to_string());
                break;
            }
        }
    }
    let signal_growth: Vec<f64> =
        x.iter().map(|xs| if error.is_some() { f64::INFINITY } else { envelope_growth_rate(&t, xs, windows) }).collect();
    let growth_rate = signal_growth.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let work_difference = match work_probe {
        Some(w) => sim.system_mut().get(w).map(|ws| sim.interface_work() - ws).unwrap_or(f64::NAN),
        None => f64::NAN,
    };
    Ok(Assessment {
        stable: error.is_none() && growth_rate <= growth_tol,
        growth_rate,
        signal_growth,
        mean_iterations: it_sum as f64 / steps.max(1) as f64,
        max_iterations: it_max,
        nonconverged_steps: nonconv,
        steps,
        work_difference,
        error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numerical_limits_match_the_closed_forms() {
        for p in [Predictor::Constant, Predictor::Linear, Predictor::Quadratic] {
            let num = explicit_limit(ExplicitKind::Serial, p);
            let exact = explicit_serial_limit(p);
            assert!((num - exact).abs() < 1e-9 * exact.max(1.0), "{p:?}: {num} vs {exact}");
        }
        let lin = explicit_limit(ExplicitKind::Parallel, Predictor::Linear);
        assert!((lin - (2.0 * 3f64.sqrt() - 3.0) / 3.0).abs() < 1e-9, "{lin}");
        // Jacobi with a constant predictor: z^2 + r, |z| = sqrt(r).
        assert!((explicit_limit(ExplicitKind::Parallel, Predictor::Constant) - 1.0).abs() < 1e-9);
        assert!((spectral_radius(&characteristic_polynomial(ExplicitKind::Parallel, Predictor::Constant, 0.25)) - 0.5).abs() < 1e-9);
        // Known roots: (z - 0.5)(z + 2)(z^2 + 1) = z^4 + 1.5 z^3 + 0 z^2 + 1.5 z - 1 has radius 2.
        assert!((spectral_radius(&[1.0, 1.5, 0.0, 1.5, -1.0]) - 2.0).abs() < 1e-10);
        assert!((relaxation_limit(1.0) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn envelope_growth_rate_recovers_an_exponential() {
        let t: Vec<f64> = (0..=4000).map(|i| i as f64 * 1e-3).collect();
        let grow: Vec<f64> = t.iter().map(|&s| (0.7 * s).exp() * (20.0 * s).sin()).collect();
        let g = envelope_growth_rate(&t, &grow, 8);
        assert!((g - 0.7).abs() < 0.02, "{g}");
        let decay: Vec<f64> = t.iter().map(|&s| (-1.3 * s).exp() * (20.0 * s).cos()).collect();
        assert!((envelope_growth_rate(&t, &decay, 8) + 1.3).abs() < 0.03);
        let mut bad = decay.clone();
        bad[100] = f64::NAN;
        assert_eq!(envelope_growth_rate(&t, &bad, 8), f64::INFINITY);
    }
}
