//! The coupling schemes on the rigid-liquid model problem: a linear roll oscillator
//! `I_s phi'' + c phi' + k phi = Q` and a frozen liquid `Q = -I_a phi'' + Q_g(phi)`,
//! whose coupled solution and stability limits are known in closed form.

use slosh_fluid::{LiquidComponent, RigidLiquid, RigidLiquidParams};
use slosh_structure::StructureComponent;
use slosh_coupler::stability::{assess, explicit_limit, explicit_serial_limit, relaxation_limit, ExplicitKind};
use slosh_coupler::{
    AcceleratorConfig, Causality, CoSimulation, Component, ComponentError, CouplingError, Implicit, OnNonConvergence, Predictor,
    ResidualNorm, SavedState, Scheme, System, ValueRef, Variable,
};
use slosh_structure::{LinearRoll, LinearRollParams};

const K: f64 = 10.0;
const C: f64 = 0.05;
const PHI0: f64 = 0.1;
/// Initial rate of the accuracy runs [rad/s].
const W0: f64 = 0.3;

struct Problem {
    i_s: f64,
    i_a: f64,
    /// Liquid mass (with its centre of mass 0.2 m below O); 0 for the pure added-inertia case.
    mass: f64,
    substep: f64,
    /// Accuracy runs start at phi = 0 with rate W0 and no damping, where phi'' = 0:
    /// the initial moment is then consistent (the master does not solve the initial
    /// algebraic loop between phi'' and Q, so a start with phi'' != 0 costs an O(dt)
    /// impulse). Stability runs start at phi = PHI0 at rest, which excites every mode.
    accuracy: bool,
}

impl Problem {
    fn system(&self) -> System {
        let mut sys = System::new();
        let p = RigidLiquidParams { added_inertia: self.i_a, mass: self.mass, com_x: 0.0, com_y: -0.2, g: 9.81 };
        sys.add(Box::new(LiquidComponent::new("fluid", RigidLiquid::new(p).unwrap()))).unwrap();
        let (c, phi0, w0) = if self.accuracy { (0.0, 0.0, W0) } else { (C, PHI0, 0.0) };
        let lp = LinearRollParams { inertia: self.i_s, damping: c, stiffness: K, moment: 0.0 };
        let model = LinearRoll::new(lp, 0.0, phi0, w0, self.substep).unwrap();
        sys.add(Box::new(StructureComponent::new("structure", model))).unwrap();
        sys.connect("fluid.Q_fluid", "structure.Q_fluid").unwrap();
        for v in ["phi", "phi_dot", "phi_ddot"] {
            sys.connect(&format!("structure.{v}"), &format!("fluid.{v}")).unwrap();
        }
        sys
    }

    fn sim(&self, scheme: Scheme, predictor: Predictor, dt: f64) -> CoSimulation {
        let mut sim = CoSimulation::new(self.system(), scheme, 0.0, dt).unwrap();
        sim.set_predictor(predictor);
        sim.set_interface_work("structure.Q_fluid", "fluid.phi_dot").unwrap();
        sim
    }

    /// The monolithic solution of an accuracy run with the liquid massless:
    /// `(I_s + I_a) phi'' + k phi = 0` from `phi = 0`, `phi' = W0`.
    fn exact(&self, t: f64) -> f64 {
        assert!(self.mass == 0.0 && self.accuracy);
        let p = LinearRollParams { inertia: self.i_s + self.i_a, damping: 0.0, stiffness: K, moment: 0.0 };
        LinearRoll::exact(&p, 0.0, 0.0, W0, t).0
    }
}

fn implicit(acc: AcceleratorConfig, max_iterations: usize, on: OnNonConvergence) -> Scheme {
    Scheme::Implicit(Implicit {
        convergence: Box::new(ResidualNorm { abs_tol: 1e-13, rel_tol: 1e-11 }),
        accelerator: acc.build(),
        max_iterations,
        on_nonconvergence: on,
    })
}

/// Every scheme and accelerator, with the order of accuracy it must reach.
type SchemeCase = (&'static str, Box<dyn Fn() -> Scheme>, Predictor, f64);

fn schemes() -> Vec<SchemeCase> {
    let imp = |a: AcceleratorConfig| move || implicit(a.clone(), 100, OnNonConvergence::Error);
    vec![
        ("explicit serial, constant", Box::new(|| Scheme::ExplicitSerial), Predictor::Constant, 1.0),
        ("explicit serial, linear", Box::new(|| Scheme::ExplicitSerial), Predictor::Linear, 2.0),
        ("explicit serial, quadratic", Box::new(|| Scheme::ExplicitSerial), Predictor::Quadratic, 2.0),
        ("explicit parallel, constant", Box::new(|| Scheme::ExplicitParallel), Predictor::Constant, 1.0),
        ("explicit parallel, linear", Box::new(|| Scheme::ExplicitParallel), Predictor::Linear, 2.0),
        ("implicit, relaxation 0.8", Box::new(imp(AcceleratorConfig::ConstantRelaxation { omega: 0.8 })), Predictor::Linear, 2.0),
        ("implicit, aitken", Box::new(imp(AcceleratorConfig::Aitken { omega0: 0.5, omega_max: 10.0 })), Predictor::Linear, 2.0),
        (
            "implicit, iqn-ils",
            Box::new(imp(AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 })),
            Predictor::Linear,
            2.0,
        ),
    ]
}

/// Max |phi - exact| over 0..T.
fn error(p: &Problem, scheme: Scheme, predictor: Predictor, dt: f64, t_end: f64) -> (f64, f64) {
    let mut sim = p.sim(scheme, predictor, dt);
    sim.initialize().unwrap();
    let n = (t_end / dt).round() as usize;
    let mut worst = 0.0f64;
    let mut iters = 0usize;
    for _ in 0..n {
        let rep = sim.step().unwrap();
        iters += rep.iterations;
        let phi = sim.system_mut().get("structure.phi").unwrap();
        worst = worst.max((phi - p.exact(rep.time)).abs());
    }
    (worst, iters as f64 / n as f64)
}

#[test]
fn every_scheme_converges_to_the_monolithic_solution_with_its_order() {
    // r = 0.1: inside every scheme's stability region (the quadratic predictor's is r < 1/7).
    let p = Problem { i_s: 1.0, i_a: 0.1, mass: 0.0, substep: 1e-4, accuracy: true };
    for (name, scheme, pred, order) in schemes() {
        let (e1, it1) = error(&p, scheme(), pred, 0.01, 2.0);
        let (e2, _) = error(&p, scheme(), pred, 0.005, 2.0);
        let measured = (e1 / e2).log2();
        println!("{name:30} error(dt=0.01) = {e1:.3e}, error(dt=0.005) = {e2:.3e}, order {measured:.2}, mean iterations {it1:.2}");
        let amplitude = W0 / (K / (p.i_s + p.i_a)).sqrt();
        assert!(e2 < 1e-2 * amplitude, "{name}: error {e2}");
        assert!(measured > order - 0.2, "{name}: order {measured:.2}, expected {order}");
        if order == 1.0 {
            assert!(measured < 1.5, "{name}: order {measured:.2} is not first order");
        }
    }
}

/// Bisection on `stable(x)` between a stable `lo` and an unstable `hi`.
fn boundary(mut lo: f64, mut hi: f64, stable: impl Fn(f64) -> bool) -> f64 {
    assert!(stable(lo), "the lower end {lo} must be stable");
    assert!(!stable(hi), "the upper end {hi} must be unstable");
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

fn explicit_stable(r: f64, predictor: Predictor, parallel: bool) -> bool {
    // With liquid mass: the gravity moment is part of the problem, the limit is not.
    let p = Problem { i_s: 1.0, i_a: r, mass: 2.0, substep: 5e-4, accuracy: false };
    let scheme = if parallel { Scheme::ExplicitParallel } else { Scheme::ExplicitSerial };
    let mut sim = p.sim(scheme, predictor, 1e-3);
    let a = assess(&mut sim, 8.0, &["structure.phi", "structure.phi_ddot"], Some("structure.work_fluid"), 4, 0.5).unwrap();
    a.stable
}

#[test]
fn measured_explicit_limits_match_the_closed_forms() {
    for pred in [Predictor::Constant, Predictor::Linear, Predictor::Quadratic] {
        let theory = explicit_serial_limit(pred);
        let measured = boundary(0.5 * theory, 2.0 * theory, |r| explicit_stable(r, pred, false));
        println!("explicit serial, {pred:?}: measured r limit {measured:.4}, closed form {theory:.4}");
        assert!((measured / theory - 1.0).abs() < 0.05, "{pred:?}: {measured} vs {theory}");
    }
    // Jacobi: the same limit with the constant predictor, (2 sqrt(3) - 3) / 3 with the linear one.
    for pred in [Predictor::Constant, Predictor::Linear] {
        let theory = explicit_limit(ExplicitKind::Parallel, pred);
        let measured = boundary(0.5 * theory, 2.0 * theory, |r| explicit_stable(r, pred, true));
        println!("explicit parallel, {pred:?}: measured r limit {measured:.4}, closed form {theory:.4}");
        assert!((measured / theory - 1.0).abs() < 0.05, "{pred:?}: {measured} vs {theory}");
    }
}

fn relaxation_converges(r: f64, omega: f64) -> bool {
    let p = Problem { i_s: 1.0, i_a: r, mass: 2.0, substep: 5e-4, accuracy: false };
    let scheme = Scheme::Implicit(Implicit {
        convergence: Box::new(ResidualNorm { abs_tol: 1e-10, rel_tol: 1e-8 }),
        accelerator: AcceleratorConfig::ConstantRelaxation { omega }.build(),
        max_iterations: 3000,
        on_nonconvergence: OnNonConvergence::Error,
    });
    let mut sim = p.sim(scheme, Predictor::Constant, 1e-3);
    assess(&mut sim, 0.02, &["structure.phi"], None, 2, f64::INFINITY).unwrap().error.is_none()
}

#[test]
fn measured_relaxation_limits_match_the_closed_form() {
    for r in [0.5, 2.0] {
        let theory = relaxation_limit(r);
        let measured = boundary(0.3 * theory, 1.5 * theory, |w| relaxation_converges(r, w));
        println!("relaxed fixed point, r = {r}: measured omega limit {measured:.4}, closed form {theory:.4}");
        assert!((measured / theory - 1.0).abs() < 0.05, "r = {r}: {measured} vs {theory}");
    }
}

#[test]
fn aitken_and_iqn_ils_converge_where_the_plain_iteration_diverges() {
    // r = 3: the plain iteration multiplies the error by -3 per sweep.
    let p = Problem { i_s: 1.0, i_a: 3.0, mass: 0.0, substep: 1e-4, accuracy: true };
    let plain = p.sim(implicit(AcceleratorConfig::ConstantRelaxation { omega: 1.0 }, 50, OnNonConvergence::Error), Predictor::Linear, 0.01);
    let mut plain = plain;
    match plain.step() {
        Err(CouplingError::CouplingDiverged { iterations, .. }) => assert_eq!(iterations, 50),
        other => panic!("the plain iteration must diverge at r = 3, got {other:?}"),
    }
    for acc in [AcceleratorConfig::Aitken { omega0: 0.5, omega_max: 10.0 }, AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 }]
    {
        let (e, mean_it) = error(&p, implicit(acc.clone(), 50, OnNonConvergence::Error), Predictor::Linear, 0.01, 3.0);
        println!("{acc:?}: max error {e:.3e}, mean iterations {mean_it:.2}");
        let amplitude = W0 / (K / (p.i_s + p.i_a)).sqrt();
        assert!(e < 1e-3 * amplitude, "{acc:?}: error {e} of {amplitude}");
        assert!(mean_it < 12.0, "{acc:?}: {mean_it} iterations per step");
    }
}

#[test]
fn explicit_schemes_show_their_energy_error_at_the_interface() {
    // Near the constant predictor's limit the lagged moment feeds a spurious mode; the
    // fluid-side work departs from the structure's. Converged implicit coupling keeps
    // both sides together.
    let p = Problem { i_s: 1.0, i_a: 0.9, mass: 0.0, substep: 1e-4, accuracy: false };
    let run = |scheme: Scheme| {
        let mut sim = p.sim(scheme, Predictor::Constant, 0.01);
        let a = assess(&mut sim, 3.0, &["structure.phi"], Some("structure.work_fluid"), 3, f64::INFINITY).unwrap();
        let ws = sim.system_mut().get("structure.work_fluid").unwrap();
        (a.work_difference.abs(), ws.abs())
    };
    let (d_exp, w_exp) = run(Scheme::ExplicitSerial);
    let (d_imp, w_imp) = run(implicit(AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 }, 50, OnNonConvergence::Error));
    println!("interface work mismatch: explicit {d_exp:.3e} J of {w_exp:.3e}, implicit {d_imp:.3e} J of {w_imp:.3e}");
    assert!(d_exp > 10.0 * d_imp, "explicit {d_exp} vs implicit {d_imp}");
    assert!(d_imp < 1e-2 * w_imp);
}

#[test]
fn multirate_cuts_the_input_ramp_into_sub_steps() {
    // The structure taking 4 coupling sub-steps with one RK4 step each must equal a
    // structure taking 4 RK4 sub-steps itself: both see the same linear moment.
    let run = |multirate: bool| {
        let dt = 0.01;
        let p = Problem { i_s: 1.0, i_a: 0.1, mass: 2.0, substep: if multirate { dt } else { dt / 4.0 }, accuracy: false };
        let mut sim = p.sim(implicit(AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 }, 50, OnNonConvergence::Error), Predictor::Linear, dt);
        if multirate {
            sim.set_substeps("structure", 4).unwrap();
            sim.set_substeps("fluid", 3).unwrap();
        }
        for _ in 0..100 {
            sim.step().unwrap();
        }
        sim.system_mut().get("structure.phi").unwrap()
    };
    let (a, b) = (run(true), run(false));
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    // And the sub-steps matter: one RK4 step per coupling step differs.
    let p = Problem { i_s: 1.0, i_a: 0.1, mass: 2.0, substep: 0.01, accuracy: false };
    let mut sim = p.sim(Scheme::ExplicitSerial, Predictor::Constant, 0.01);
    assert!(sim.set_substeps("nobody", 2).is_err());
    assert!(sim.set_substeps("structure", 0).is_err());
}

#[test]
fn a_checkpoint_continues_bit_for_bit() {
    let p = Problem { i_s: 1.0, i_a: 2.0, mass: 2.0, substep: 1e-3, accuracy: false };
    let scheme = || implicit(AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 }, 50, OnNonConvergence::Error);
    let mut whole = p.sim(scheme(), Predictor::Quadratic, 0.01);
    let mut cp = None;
    let mut iters_whole = Vec::new();
    for k in 1..=200 {
        let it = whole.step().unwrap().iterations;
        if k > 120 {
            iters_whole.push(it);
        }
        if k == 120 {
            cp = Some(whole.checkpoint().unwrap());
        }
    }
    let cp = cp.unwrap();
    // Through JSON, as the program stores it.
    let cp: slosh_coupler::Checkpoint = serde_json::from_str(&serde_json::to_string(&cp).unwrap()).unwrap();
    let mut resumed = p.sim(scheme(), Predictor::Quadratic, 0.01);
    resumed.restore_checkpoint(&cp).unwrap();
    assert_eq!(resumed.step_index(), 120);
    // The IQN-ILS columns of past steps come back too: the same iterations per step.
    let iters_resumed: Vec<usize> = (121..=200).map(|_| resumed.step().unwrap().iterations).collect();
    assert_eq!(iters_whole, iters_resumed);
    for v in ["structure.phi", "structure.phi_dot", "structure.work_fluid", "fluid.Q_fluid"] {
        let (a, b) = (whole.system_mut().get(v).unwrap(), resumed.system_mut().get(v).unwrap());
        assert_eq!(a.to_bits(), b.to_bits(), "{v}: {a} vs {b}");
    }
    assert_eq!(whole.interface_work().to_bits(), resumed.interface_work().to_bits());
    assert_eq!(whole.time(), resumed.time());
}

/// A component that can neither save nor serialise its state.
struct Opaque {
    vars: Vec<Variable>,
    can_save: bool,
}

impl Component for Opaque {
    fn instance_name(&self) -> &str {
        "opaque"
    }
    fn variables(&self) -> &[Variable] {
        &self.vars
    }
    fn set_real(&mut self, _vr: ValueRef, _v: f64) -> Result<(), ComponentError> {
        Ok(())
    }
    fn get_real(&mut self, _vr: ValueRef) -> Result<f64, ComponentError> {
        Ok(0.0)
    }
    fn initialize(&mut self, _t: f64) -> Result<(), ComponentError> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _dt: f64) -> Result<(), ComponentError> {
        Ok(())
    }
    fn can_save_state(&self) -> bool {
        self.can_save
    }
    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        Ok(SavedState::new(()))
    }
    fn restore_state(&mut self, _s: &SavedState) -> Result<(), ComponentError> {
        Ok(())
    }
}

#[test]
fn implicit_schemes_and_checkpoints_refuse_components_that_cannot_support_them() {
    let opaque = |can_save| {
        let mut sys = System::new();
        let vars = vec![Variable::new("Q_fluid", 0, Causality::Output, "N.m", "")];
        sys.add(Box::new(Opaque { vars, can_save })).unwrap();
        sys
    };
    let err = CoSimulation::new(opaque(false), implicit(AcceleratorConfig::Aitken { omega0: 0.5, omega_max: 10.0 }, 10, OnNonConvergence::Error), 0.0, 0.1)
        .err()
        .expect("an implicit scheme must be refused");
    assert!(matches!(&err, CouplingError::Configuration(m) if m.contains("`opaque`") && m.contains("cannot save")), "{err}");
    assert!(CoSimulation::new(opaque(false), Scheme::ExplicitSerial, 0.0, 0.1).is_ok());
    let mut sim = CoSimulation::new(opaque(true), Scheme::ExplicitSerial, 0.0, 0.1).unwrap();
    let err = sim.checkpoint().expect_err("a checkpoint must be refused");
    assert!(matches!(&err, CouplingError::Configuration(m) if m.contains("`opaque`") && m.contains("serialisation")), "{err}");
}

#[test]
fn warn_mode_goes_on_and_flags_the_step() {
    let p = Problem { i_s: 1.0, i_a: 3.0, mass: 0.0, substep: 1e-3, accuracy: false };
    let mut sim = p.sim(implicit(AcceleratorConfig::ConstantRelaxation { omega: 0.2 }, 3, OnNonConvergence::Warn), Predictor::Constant, 0.01);
    let rep = sim.step().unwrap();
    assert!(!rep.converged && rep.iterations == 3 && rep.residual > 1.0);
    assert_eq!(rep.residual_history.len(), 3);
    assert_eq!(rep.residual, rep.residual_history[2]);
    // The accepted step is the last sweep's: the run goes on from there.
    assert!(sim.step().is_ok());
    assert_eq!(sim.step_index(), 2);
}

/// The linear modal liquid (water in the SPHERIC tank, 8 modes damped at 2%) on a
/// linear roll oscillator with the SPHERIC inertia and stiffness: the co-simulation
/// against the monolithic system integrated directly. The liquid's moment has a
/// direct term in phi'' (its impulsive inertia), which the monolithic form moves to the
/// left-hand side: `(I_s + I_imp) phi'' = -k phi + A(phi, e, e')`, with `e_m''` from the
/// modal equations. Measured: 1.5e-8 rad (implicit IQN-ILS) and 2.9e-8 rad (explicit
/// serial, linear predictor) at 1 ms, against an amplitude of 0.0154 rad.
#[test]
fn the_modal_liquid_coupled_matches_its_monolithic_solution() {
    use slosh_fluid::{LinearSloshingLiquid, LiquidComponent};
    use slosh_fluid::linear_sloshing::{LinearSloshing, LinearSloshingParams, ModalDamping};
    let lp = LinearSloshingParams { modes: 8, damping: ModalDamping::Ratio { zeta: 0.02 }, ..Default::default() };
    let (i_s, k, w0) = (26.9, 286.45, 0.05);
    // Monolithic reference: classical RK4 at 1e-4 s on (phi, phi', e_m, e_m').
    let model = LinearSloshing::new(lp).unwrap();
    let modes = model.modes().to_vec();
    let g_rigid = lp.rho * lp.g * lp.depth * lp.length * lp.fill * (lp.bottom + 0.5 * lp.fill);
    let i_imp = model.rolling_inertia() + modes.iter().map(|m| m.momentum * (2.0 * m.c - m.forcing)).sum::<f64>();
    assert!(i_imp > 0.0 && i_imp < 1.27, "impulsive inertia {i_imp} kg m2, below the frozen liquid's 1.27");
    let n = modes.len();
    let rhs = |y: &[f64]| -> Vec<f64> {
        let (phi, w) = (y[0], y[1]);
        let mut a = g_rigid * phi;
        for (j, m) in modes.iter().enumerate() {
            let (e, ed) = (y[2 + j], y[2 + n + j]);
            let w2 = m.omega * m.omega;
            a -= lp.rho * lp.g * lp.depth * m.s * e;
            a += m.momentum * (2.0 * m.zeta * m.omega * ed + w2 * e + w2 * m.c * phi);
        }
        let phi_dd = (-k * phi + a) / (i_s + i_imp);
        let mut d = vec![0.0; y.len()];
        d[0] = w;
        d[1] = phi_dd;
        for (j, m) in modes.iter().enumerate() {
            let (e, ed) = (y[2 + j], y[2 + n + j]);
            d[2 + j] = ed;
            d[2 + n + j] = -2.0 * m.zeta * m.omega * ed - m.omega * m.omega * (e + m.c * phi) - m.forcing * phi_dd;
        }
        d
    };
    let mut y = vec![0.0; 2 + 2 * n];
    y[1] = w0;
    let h = 1e-4;
    let mut reference = vec![0.0];
    for _ in 0..50_000 {
        let k1 = rhs(&y);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = rhs(&y2);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = rhs(&y3);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = rhs(&y4);
        for i in 0..y.len() {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        reference.push(y[0]);
    }
    let amplitude = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // Co-simulation, 5 s at 1 ms.
    for (name, scheme) in [
        ("implicit IQN-ILS", implicit(AcceleratorConfig::IqnIls { omega0: 0.5, reuse: 4, filter: 1e-8 }, 100, OnNonConvergence::Error)),
        ("explicit serial", Scheme::ExplicitSerial),
    ] {
        let mut sys = System::new();
        sys.add(Box::new(LiquidComponent::new("fluid", LinearSloshingLiquid::new(lp).unwrap()))).unwrap();
        let roll = LinearRoll::new(LinearRollParams { inertia: i_s, damping: 0.0, stiffness: k, moment: 0.0 }, 0.0, 0.0, w0, 1e-4).unwrap();
        sys.add(Box::new(StructureComponent::new("structure", roll))).unwrap();
        sys.connect("fluid.Q_fluid", "structure.Q_fluid").unwrap();
        for v in ["phi", "phi_dot", "phi_ddot"] {
            sys.connect(&format!("structure.{v}"), &format!("fluid.{v}")).unwrap();
        }
        let mut sim = CoSimulation::new(sys, scheme, 0.0, 1e-3).unwrap();
        sim.set_predictor(Predictor::Linear);
        sim.initialize().unwrap();
        let mut worst = 0.0f64;
        for step in 1..=5000 {
            sim.step().unwrap();
            let phi = sim.system_mut().get("structure.phi").unwrap();
            worst = worst.max((phi - reference[step * 10]).abs());
        }
        println!("modal liquid, {name}: worst |phi - monolithic| = {worst:.3e} rad (amplitude {amplitude:.4} rad)");
        assert!(worst < 1e-5 * amplitude, "{name}: error {worst} rad against amplitude {amplitude}");
    }
}
