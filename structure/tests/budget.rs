//! The roll model read backwards: a simulated roll under a known external moment gives
//! that moment back, and its energy budget closes.

use std::sync::Arc;

use slosh_structure::{local_quadratic_fit, LinearInput, MassMotion, RollParams, Sinusoid, SphericRoll};

/// A simulated roll: the model, the mass motion, and t, phi, phi', Q per sample.
struct Simulated {
    params: RollParams,
    motion: Arc<dyn MassMotion>,
    t: Vec<f64>,
    phi: Vec<f64>,
    pd: Vec<f64>,
    qs: Vec<f64>,
}

/// 20 s of the benchmark's roll model, driven by a sinusoidal mass at the natural period
/// and by an external moment `q(t)` that damps it, sampled every millisecond.
fn simulate(q: impl Fn(f64, f64) -> f64) -> Simulated {
    let params = RollParams::default();
    let motion: Arc<dyn MassMotion> = Arc::new(Sinusoid::new(0.1, 1.957, 0.0, 2.0).unwrap());
    let mut roll = SphericRoll::new(params, motion.clone(), 0.0, 0.0, 0.0, 2.5e-4).unwrap();
    let dt = 1e-3;
    let (mut t, mut phi, mut pd, mut qs) = (vec![], vec![], vec![], vec![]);
    for k in 0..20_000 {
        let s = *roll.state();
        let qk = q(s.t, s.phi_dot);
        t.push(s.t);
        phi.push(s.phi);
        pd.push(s.phi_dot);
        qs.push(qk);
        // The moment of the step's end, for a linear input over the step.
        let q1 = q((k + 1) as f64 * dt, s.phi_dot);
        roll.step(dt, LinearInput { value: qk, slope: (q1 - qk) / dt }).unwrap();
    }
    Simulated { params, motion, t, phi, pd, qs }
}

#[test]
fn the_inferred_moment_of_a_simulated_roll_is_the_moment_that_drove_it() {
    // A smooth moment that takes energy out of the roll, as a liquid would.
    let q = |t: f64, _w: f64| -1.5 * (3.2 * t - 0.7).sin() * (1.0 - (-t / 3.0).exp());
    let Simulated { params, motion, t, phi, qs, .. } = simulate(q);
    let amp = phi.iter().fold(0.0f64, |m, p| m.max(p.abs())).to_degrees();
    assert!(amp > 5.0, "the roll must be large enough to test: {amp}");
    let error = |half: usize| {
        let f = local_quadratic_fit(&t, &phi, (half as f64 + 0.5) * 1e-3).unwrap();
        let d1: Vec<f64> = f.iter().map(|k| k[1]).collect();
        let d2: Vec<f64> = f.iter().map(|k| k[2]).collect();
        let (mut err2, mut ref2, mut n) = (0.0, 0.0, 0.0);
        // Away from the ends and from the instants where phi' changes sign (where the
        // dry friction flips within the smoothing window).
        for i in (2000..t.len() - half).filter(|&i| d1[i].abs() > 0.02) {
            let inferred = params.inferred_moment(&motion.at(t[i]), phi[i], d1[i], d2[i]);
            err2 += (inferred - qs[i]).powi(2);
            ref2 += qs[i].powi(2);
            n += 1.0;
        }
        ((err2 / n).sqrt(), (err2 / ref2).sqrt())
    };
    // A narrow window on the noise-free signal: the inverse is exact up to the
    // derivatives' error.
    let (abs10, rel10) = error(10);
    // The +-0.05 s window used on the measured record: its smoothing error, about
    // (omega 0.05)^2 / 10 of the inertia moment [I0 + m xi^2] phi''.
    let (abs50, rel50) = error(50);
    println!("roll {amp:.1} deg; inferred moment rms error {abs10:.4} N m ({:.2}%) over +-0.01 s, {abs50:.4} N m ({:.1}%) over +-0.05 s", 100.0 * rel10, 100.0 * rel50);
    assert!(rel10 < 0.01, "the inferred moment is {:.2}% off", 100.0 * rel10);
    assert!(abs50 < 0.2, "the +-0.05 s smoothing costs {abs50} N m");
}

#[test]
fn the_energy_budget_of_a_simulated_roll_closes() {
    let q = |_t: f64, w: f64| -3.0 * w;
    let Simulated { params, motion, t, phi, pd, qs } = simulate(q);
    let (mut w_drive, mut w_fric, mut w_q) = (0.0, 0.0, 0.0);
    let power = |i: usize| params.powers(&motion.at(t[i]), phi[i], pd[i]);
    for i in 1..t.len() {
        let h = t[i] - t[i - 1];
        let (a, b) = (power(i - 1), power(i));
        w_drive += 0.5 * h * (a.drive + b.drive);
        w_fric += 0.5 * h * (a.friction + b.friction);
        w_q += 0.5 * h * (qs[i - 1] * pd[i - 1] + qs[i] * pd[i]);
    }
    let n = t.len() - 1;
    let de = params.energy(motion.at(t[n]).xi, phi[n], pd[n]) - params.energy(motion.at(t[0]).xi, phi[0], pd[0]);
    let err = de - (w_drive + w_fric + w_q);
    println!("dE {de:.4} J = drive {w_drive:.4} + friction {w_fric:.4} + moment {w_q:.4} (error {err:.2e} J)");
    assert!(w_q < 0.0 && w_fric < 0.0 && w_drive > 0.0);
    assert!(err.abs() < 1e-3 * w_drive, "the budget misses {err} J of {w_drive} J");
}
