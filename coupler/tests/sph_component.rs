//! The SPH component through the component interface: repeatable steps after
//! restore_state, bit-exact serialisation, thread-count independence.

use slosh_coupler::components::{LiquidComponent, PrescribedMotion, PrescribedRoll};
use slosh_coupler::{get_by_name, set_by_name, Component};
use slosh_fluid::{Kinematics, SphConfig, SphLiquid};

fn component(threads: usize) -> LiquidComponent<SphLiquid<2>> {
    let cfg = SphConfig { dx: 0.092 / 8.0, ..Default::default() };
    let solver = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    LiquidComponent::new("fluid", SphLiquid::new(solver, threads, 0.0, None).unwrap())
}

fn drive(c: &mut dyn Component, t: f64, dt: f64) -> Vec<u64> {
    // A roll ramp: phi = 0.05 sin(3.26 t), its derivatives, and the slopes over the step.
    let w: f64 = 3.26;
    let k = |t: f64| [0.05 * (w * t).sin(), 0.05 * w * (w * t).cos(), -0.05 * w * w * (w * t).sin()];
    let (a, b) = (k(t), k(t + dt));
    for (i, n) in ["phi", "phi_dot", "phi_ddot"].iter().enumerate() {
        set_by_name(c, n, a[i]).unwrap();
        let vr = c.value_ref(n).unwrap();
        c.set_real_input_derivative(vr, (b[i] - a[i]) / dt).unwrap();
    }
    c.do_step(t, dt).unwrap();
    ["Q_fluid", "energy", "com_x", "com_y", "work_fluid", "max_speed"].iter().map(|n| get_by_name(c, n).unwrap().to_bits()).collect()
}

#[test]
fn restore_repeats_a_step_bit_for_bit_and_serialises_exactly() {
    let mut c = component(2);
    c.initialize(0.0).unwrap();
    let dt = 0.02;
    for k in 0..5 {
        drive(&mut c, k as f64 * dt, dt);
    }
    let saved = c.save_state().unwrap();
    let bytes = c.serialize_state(&saved).unwrap();
    let first = drive(&mut c, 5.0 * dt, dt);
    let after_first = c.liquid().solver().save().to_bytes();
    c.restore_state(&saved).unwrap();
    let again = drive(&mut c, 5.0 * dt, dt);
    assert_eq!(first, again);
    assert_eq!(after_first, c.liquid().solver().save().to_bytes());
    // From bytes, in a fresh component.
    let mut d = component(2);
    d.initialize(0.0).unwrap();
    let st = d.deserialize_state(&bytes).unwrap();
    assert_eq!(d.serialize_state(&st).unwrap(), bytes);
    d.restore_state(&st).unwrap();
    assert_eq!(drive(&mut d, 5.0 * dt, dt), first);
    // The moment is real: the rolling liquid pushes back.
    assert!(f64::from_bits(first[0]).abs() > 0.01, "Q_fluid = {}", f64::from_bits(first[0]));
    assert!(d.deserialize_state(&bytes[..100]).is_err());
}

#[test]
fn one_and_two_threads_give_the_same_outputs() {
    let mut outs = Vec::new();
    for th in [1, 2] {
        let mut c = component(th);
        c.initialize(0.0).unwrap();
        let mut o = Vec::new();
        for k in 0..5 {
            o.push(drive(&mut c, k as f64 * 0.02, 0.02));
        }
        outs.push(o);
    }
    assert_eq!(outs[0], outs[1]);
}

#[test]
fn prescribed_roll_outputs_its_law_and_records_work() {
    let mut p = PrescribedRoll::new("structure", PrescribedMotion::Sinusoid { amplitude: 0.1, period: 2.0, phase: 0.0, ramp: 0.0 });
    p.initialize(0.0).unwrap();
    set_by_name(&mut p, "Q_fluid", 2.0).unwrap();
    p.do_step(0.0, 0.5).unwrap();
    let phi = get_by_name(&mut p, "phi").unwrap();
    assert!((phi - 0.1 * (std::f64::consts::PI * 0.5).sin()).abs() < 1e-12);
    let w = get_by_name(&mut p, "work_fluid").unwrap();
    // Trapezoid of Q phi' over [0, 0.5]: phi'(0) = 0.1 pi, phi'(0.5) = 0.
    assert!((w - 2.0 * 0.5 * 0.1 * std::f64::consts::PI * 0.5).abs() < 1e-12);
}

/// Energy bookkeeping at the interface: the tank's work on the liquid, -work_fluid,
/// equals the liquid's energy gain plus what viscosity and diffusion dissipate, so the
/// dissipation (work in minus energy gained) must be positive and a modest fraction.
#[test]
fn tank_work_on_the_liquid_covers_its_energy_gain() {
    let mut c = component(2);
    c.initialize(0.0).unwrap();
    let e0 = get_by_name(&mut c, "energy").unwrap();
    // From rest: phi = A (1 - cos w t), so the liquid's energy starts where e0 is taken.
    let (a, w) = (0.05f64, 3.26f64);
    let k = |t: f64| [a * (1.0 - (w * t).cos()), a * w * (w * t).sin(), a * w * w * (w * t).cos()];
    let dt = 0.01;
    for i in 0..150 {
        let t = i as f64 * dt;
        let (p, q) = (k(t), k(t + dt));
        for (j, n) in ["phi", "phi_dot", "phi_ddot"].iter().enumerate() {
            set_by_name(&mut c, n, p[j]).unwrap();
            let vr = c.value_ref(n).unwrap();
            c.set_real_input_derivative(vr, (q[j] - p[j]) / dt).unwrap();
        }
        c.do_step(t, dt).unwrap();
    }
    let e1 = get_by_name(&mut c, "energy").unwrap();
    let w_in = -get_by_name(&mut c, "work_fluid").unwrap();
    let gained = e1 - e0;
    eprintln!("energy gained {gained:.5} J, tank work on the liquid {w_in:.5} J");
    assert!(w_in.abs() > 1e-3, "the roll must do work: {w_in}");
    let dissipated = w_in - gained;
    assert!(dissipated > -0.05 * w_in.abs(), "energy created: gained {gained} J from {w_in} J of work");
    assert!(dissipated < 0.5 * w_in.abs(), "too much dissipated: gained {gained} J from {w_in} J of work");
}

#[test]
fn the_step_mean_moment_is_the_mean_of_the_moments_within_the_step() {
    // One component reports the mean over 20 ms steps; its twin reports the moment at
    // 1 ms communication points along (nearly) the same motion. The mean of each 20 ms
    // step must be the twin's average over the same interval.
    let mut mean = component(2).with_step_mean_moment(true).unwrap();
    let mut twin = component(2);
    mean.initialize(0.0).unwrap();
    twin.initialize(0.0).unwrap();
    assert_eq!(get_by_name(&mut mean, "Q_fluid").unwrap(), get_by_name(&mut twin, "Q_fluid").unwrap(), "at the start both report the moment at rest");
    let (big, small) = (0.02, 0.001);
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for k in 0..10 {
        let q_mean = f64::from_bits(drive(&mut mean, k as f64 * big, big)[0]);
        let mut samples = Vec::new();
        for j in 0..20 {
            samples.push(f64::from_bits(drive(&mut twin, k as f64 * big + j as f64 * small, small)[0]));
        }
        // Each 1 ms moment is (close to) the mean over its own millisecond.
        let avg = samples.iter().sum::<f64>() / 20.0;
        worst = worst.max((q_mean - avg).abs());
        scale = scale.max(avg.abs());
    }
    println!("largest |mean - twin's average| {worst:.4} N m against moments up to {scale:.3} N m");
    assert!(scale > 0.05, "the test needs a moment: {scale}");
    assert!(worst < 0.05 * scale, "step mean off by {worst} N m");
    // Save, restore and serialise keep the mean.
    let saved = mean.save_state().unwrap();
    let bytes = mean.serialize_state(&saved).unwrap();
    let q = get_by_name(&mut mean, "Q_fluid").unwrap();
    drive(&mut mean, 10.0 * big, big);
    let st = mean.deserialize_state(&bytes).unwrap();
    mean.restore_state(&st).unwrap();
    assert_eq!(get_by_name(&mut mean, "Q_fluid").unwrap(), q);
}
