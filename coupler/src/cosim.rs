//! The co-simulation master: steps a [`System`] with a coupling scheme.
//!
//! # The interface unknown
//!
//! Components step in the system's order (the case builder puts the fluid first).
//! A connection whose source comes *after* its target in that order is **lagged**:
//! when the target steps, the source has not yet reached the step's end, so its
//! end-of-step value must be guessed. With the fluid first, the lagged connections
//! are the roll kinematics `phi`, `phi_dot`, `phi_ddot` fed to the fluid; the moment
//! `Q_fluid` flows forward to the structure within the same step.
//!
//! The lagged values at the step's end are therefore the unknown of the implicit
//! fixed-point iteration `x = H(x)`: `x` are the kinematics the fluid is driven with,
//! `H(x)` the kinematics the structure reaches with the moment the fluid returned.
//! The kinematics are the natural unknown: they are what a fluid solver needs to move
//! its walls, the structure answers to the moment within the same sweep, and the
//! added-inertia instability lives in `phi_ddot` (see [`crate::stability`]).
//! Convergence is measured on both: the fixed-point residual `H(x) - x` of the
//! kinematics and the change of the moment between iterations.
//!
//! # Inputs over a step
//!
//! Each input of a component is given a start value (the source's value at the
//! step's start) and an end value (the source's new value if it has already stepped,
//! otherwise the prediction or iterate). A component that accepts input derivatives
//! gets the linear ramp between them; any other gets the end value, held. With the
//! constant predictor, a lagged input is therefore held at its start value.
//!
//! [`CoSimulation::set_input_derivatives`]`(false)` passes no input derivatives to any
//! component: every one gets the end value, held, as a component that cannot take
//! derivatives does (an FMI 3.0 FMU, or a master that holds its inputs over a step).
//! A native run so configured and one with such an FMU in a slot compute the same
//! numbers.
//!
//! # Initialisation
//!
//! [`CoSimulation::initialize`] follows the FMI protocol for any order of the
//! components: all enter initialisation mode first, then, in order, each is fed its
//! sources' outputs (their start outputs where a source is still initialising) and
//! leaves initialisation; last, the initial outputs are passed on once more. It does
//! not solve the algebraic loop between the structure's `phi''` and a moment that
//! depends on it. A start with `phi'' = 0` (at
//! rest in equilibrium, as in the benchmark) is consistent; otherwise the first step
//! starts from an inconsistent moment, an `O(dt)` impulse that also excites the
//! added-inertia mode (the stability tests use exactly that).
//!
//! # Interface work
//!
//! With [`CoSimulation::set_interface_work`] the master sums, over communication
//! points, the trapezoid of the moment the fluid returned times the roll rate the fluid
//! was driven with: the work as the fluid sees it. The structure integrates its own
//! (`work_fluid`); the difference is the energy the scheme injected or destroyed.
//!
//! # Multirate
//!
//! A component may take several internal steps per coupling step
//! ([`CoSimulation::set_substeps`]): its inputs follow the same ramp, cut into the
//! sub-steps (or, without input derivatives, the ramp's value at each sub-step's end).

use std::collections::VecDeque;

use crate::accelerators::Accelerator;
use crate::component::SavedState;
use crate::convergence::ConvergenceMeasure;
use crate::error::{ComponentError, CouplingError};
use crate::predictor::Predictor;
use crate::system::System;

/// What to do when an implicit step does not converge within its iterations.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OnNonConvergence {
    /// Stop with [`CouplingError::CouplingDiverged`].
    #[default]
    Error,
    /// Accept the last iterate, flag the step ([`StepReport::converged`] is false) and go on.
    Warn,
}

/// The settings of the implicit scheme.
pub struct Implicit {
    /// When the sub-iterations have converged.
    pub convergence: Box<dyn ConvergenceMeasure>,
    /// How the next iterate is formed.
    pub accelerator: Box<dyn Accelerator>,
    /// At most this many sweeps per coupling step.
    pub max_iterations: usize,
    /// What happens when they do not suffice.
    pub on_nonconvergence: OnNonConvergence,
}

/// How the components are coupled within one coupling step.
#[derive(Default)]
pub enum Scheme {
    /// Staggered Gauss-Seidel: components step one after the other in the system's
    /// order, each fed with the newest outputs of those before it (as a linear ramp
    /// from the step's start where the target accepts input derivatives) and with the
    /// predicted outputs of those after it (their start-of-step values with the
    /// constant predictor).
    #[default]
    ExplicitSerial,
    /// Jacobi: every component is fed with the predicted outputs of the others (their
    /// outputs at the step's start with the constant predictor), then all step.
    ExplicitParallel,
    /// Gauss-Seidel sweeps repeated from saved states until the interface converges.
    Implicit(Implicit),
}

impl Scheme {
    /// A short name.
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::ExplicitSerial => "explicit_serial",
            Scheme::ExplicitParallel => "explicit_parallel",
            Scheme::Implicit(_) => "implicit",
        }
    }
}

/// What one coupling step did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// Time at the end of the step \[s\].
    pub time: f64,
    /// Sweeps made (1 for explicit schemes).
    pub iterations: usize,
    /// Final scaled residual of the interface (0 for explicit schemes).
    pub residual: f64,
    /// The scaled residual after each sweep (empty for explicit schemes).
    pub residual_history: Vec<f64>,
    /// Whether the step met its convergence test (always true for explicit schemes).
    pub converged: bool,
    /// Work of the moment on the roll since the start, as the fluid side sees it: the
    /// trapezoidal sum over communication points of the moment the fluid returned
    /// times the roll rate it was driven with \[J\]; NaN if not configured.
    pub interface_work: f64,
}

/// A checkpoint of a whole co-simulation: the master's state and every component's
/// serialised state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// The master's own state.
    pub master: MasterState,
    /// `(instance name, bytes)` per component, in system order.
    pub components: Vec<(String, Vec<u8>)>,
}

/// The master's state in a checkpoint; floats as IEEE bit patterns so that a resumed
/// run continues bit for bit.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MasterState {
    /// Steps made.
    pub step_index: u64,
    /// Past connection values for the predictor, newest first (bits).
    pub history: Vec<Vec<u64>>,
    /// The end values fed to each connection's target in the last step (bits).
    pub fed: Vec<u64>,
    /// Interface work so far, fluid side (bits).
    pub work: u64,
    /// The accelerator's carried-over state.
    pub accelerator: Vec<u8>,
}

/// Runs a system of components from a start time with a fixed coupling step.
pub struct CoSimulation {
    system: System,
    scheme: Scheme,
    predictor: Predictor,
    substeps: Vec<usize>,
    lagged: Vec<bool>,
    history: VecDeque<Vec<f64>>,
    fed: Vec<f64>,
    work_ports: Option<(usize, usize)>,
    work: f64,
    input_derivatives: bool,
    t: f64,
    dt: f64,
    step_index: u64,
    t0: f64,
    initialized: bool,
}

impl CoSimulation {
    /// A co-simulation of `system` from `t0` with coupling step `dt`.
    ///
    /// An implicit scheme needs every component to save and restore its state; a
    /// component that cannot is a [`CouplingError::Configuration`] error naming it.
    pub fn new(system: System, scheme: Scheme, t0: f64, dt: f64) -> Result<Self, CouplingError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(CouplingError::Configuration(format!("coupling step dt = {dt} must be positive")));
        }
        if let Scheme::Implicit(imp) = &scheme {
            if imp.max_iterations == 0 {
                return Err(CouplingError::Configuration("implicit scheme: max_iterations must be at least 1".into()));
            }
            for c in system.components() {
                if !c.can_save_state() {
                    return Err(CouplingError::Configuration(format!(
                        "the implicit scheme repeats coupling steps from a saved state, but component `{}` cannot save \
                         its state: use an explicit scheme (explicit_serial or explicit_parallel)",
                        c.instance_name()
                    )));
                }
            }
        }
        let parallel = matches!(scheme, Scheme::ExplicitParallel);
        let lagged = system.connections().iter().map(|c| parallel || c.from.component >= c.to.component).collect();
        let n = system.components().len();
        Ok(Self {
            system,
            scheme,
            predictor: Predictor::Constant,
            substeps: vec![1; n],
            lagged,
            history: VecDeque::new(),
            fed: Vec::new(),
            work_ports: None,
            work: 0.0,
            input_derivatives: true,
            t: t0,
            dt,
            step_index: 0,
            t0,
            initialized: false,
        })
    }

    /// Sets the predictor of the lagged interface values (constant by default).
    pub fn set_predictor(&mut self, predictor: Predictor) {
        self.predictor = predictor;
    }

    /// The predictor.
    pub fn predictor(&self) -> Predictor {
        self.predictor
    }

    /// Whether inputs that change over a step reach the components that accept input
    /// derivatives as a ramp (`true`, the default), or every component gets each
    /// input's end value, held over the step (`false`), as one that accepts no
    /// derivatives does.
    pub fn set_input_derivatives(&mut self, on: bool) {
        self.input_derivatives = on;
    }

    /// Whether input derivatives are passed (see [`CoSimulation::set_input_derivatives`]).
    pub fn input_derivatives(&self) -> bool {
        self.input_derivatives
    }

    /// Whether this scheme would pass input derivatives to component `index` (in
    /// system order) if it accepted them: derivatives are on and one of its inputs can
    /// change over a step (it is fed by a component that steps before it, or by a
    /// prediction other than the constant one, or by the iterates of the implicit
    /// scheme). False for an index out of range.
    pub fn would_pass_input_derivatives(&self, index: usize) -> bool {
        if !self.input_derivatives {
            return false;
        }
        let implicit = matches!(self.scheme, Scheme::Implicit(_));
        self.system
            .connections()
            .iter()
            .zip(&self.lagged)
            .any(|(c, &lagged)| c.to.component == index && (!lagged || implicit || self.predictor != Predictor::Constant))
    }

    /// Lets component `name` take `n` internal steps per coupling step (multirate).
    pub fn set_substeps(&mut self, name: &str, n: usize) -> Result<(), CouplingError> {
        let i = self
            .system
            .index_of(name)
            .ok_or_else(|| CouplingError::Configuration(format!("substeps: there is no component `{name}`")))?;
        if n == 0 {
            return Err(CouplingError::Configuration(format!("substeps of `{name}` must be at least 1")));
        }
        self.substeps[i] = n;
        Ok(())
    }

    /// The internal steps per coupling step of each component, in system order.
    pub fn substeps(&self) -> &[usize] {
        &self.substeps
    }

    /// Tracks the interface work as the fluid side sees it: `moment_input` and
    /// `rate_input` are connection targets written `component.variable`, e.g.
    /// `structure.Q_fluid` (fed by the fluid's moment) and `fluid.phi_dot` (the rate
    /// the fluid is driven with).
    pub fn set_interface_work(&mut self, moment_input: &str, rate_input: &str) -> Result<(), CouplingError> {
        let find = |name: &str| {
            self.system.connections().iter().position(|c| c.to_name == name).ok_or_else(|| {
                CouplingError::Configuration(format!("interface work: no connection feeds `{name}`"))
            })
        };
        self.work_ports = Some((find(moment_input)?, find(rate_input)?));
        Ok(())
    }

    /// The system.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The system, mutably (to read outputs).
    pub fn system_mut(&mut self) -> &mut System {
        &mut self.system
    }

    /// The scheme.
    pub fn scheme(&self) -> &Scheme {
        &self.scheme
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The coupling step.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Steps made so far.
    pub fn step_index(&self) -> u64 {
        self.step_index
    }

    /// Which connections are lagged (their source steps after their target), in the
    /// system's connection order.
    pub fn lagged(&self) -> &[bool] {
        &self.lagged
    }

    /// Interface work so far as the fluid side sees it (NaN if not configured).
    pub fn interface_work(&self) -> f64 {
        if self.work_ports.is_some() {
            self.work
        } else {
            f64::NAN
        }
    }

    /// Initialises every component at the start time and passes the initial outputs
    /// to the connected inputs (in system order, so a chain settles in one pass).
    pub fn initialize(&mut self) -> Result<(), CouplingError> {
        let n = self.system.components().len();
        // The FMI protocol, for any order of the components: every component enters
        // initialisation (parameters and start values were set when it was built), so
        // that its outputs may be read; then, in order, each gets its inputs from its
        // sources (initialised ones, or ones in initialisation mode giving their start
        // outputs) and ends its initialisation; last, all outputs are passed on again.
        for i in 0..n {
            self.system.component_mut(i).enter_initialization(self.t)?;
        }
        for i in 0..n {
            self.feed(i)?;
            self.system.component_mut(i).initialize(self.t)?;
        }
        for i in 0..n {
            self.feed(i)?;
        }
        let v = self.connection_values()?;
        self.fed = v.clone();
        self.history.clear();
        self.history.push_front(v);
        self.initialized = true;
        Ok(())
    }

    /// Sets every input of component `target` from the current value of its source.
    fn feed(&mut self, target: usize) -> Result<(), CouplingError> {
        let conns: Vec<_> = self.system.connections().iter().filter(|c| c.to.component == target).cloned().collect();
        for c in conns {
            let v = self.system.get_port(c.from)?;
            self.system.component_mut(target).set_real(c.to.value_ref, v)?;
        }
        Ok(())
    }

    /// The current value of every connection's source.
    fn connection_values(&mut self) -> Result<Vec<f64>, CouplingError> {
        let ports: Vec<_> = self.system.connections().iter().map(|c| c.from).collect();
        ports.into_iter().map(|p| self.system.get_port(p)).collect()
    }

    fn work_terms(&mut self) -> Result<Option<f64>, CouplingError> {
        match self.work_ports {
            None => Ok(None),
            Some((kq, kw)) => {
                let p = self.system.connections()[kq].from;
                Ok(Some(self.system.get_port(p)? * self.fed[kw]))
            }
        }
    }

    /// Advances every component by one coupling step.
    pub fn step(&mut self) -> Result<StepReport, CouplingError> {
        if !self.initialized {
            self.initialize()?;
        }
        let (t, dt) = (self.t, self.dt);
        let start = self.connection_values()?;
        let history: Vec<Vec<f64>> = self.history.iter().cloned().collect();
        let mut guess = self.predictor.extrapolate(&history);
        if guess.len() != start.len() {
            guess = start.clone();
        }
        let power0 = self.work_terms()?;
        let mut report = StepReport {
            time: t + dt,
            iterations: 1,
            residual: 0.0,
            residual_history: Vec::new(),
            converged: true,
            interface_work: f64::NAN,
        };
        if matches!(self.scheme, Scheme::Implicit(_)) {
            self.implicit_step(t, dt, &start, guess, &mut report)?;
        } else {
            self.sweep(t, dt, &start, &guess)?;
        }
        if let (Some(p0), Some(p1)) = (power0, self.work_terms()?) {
            self.work += 0.5 * dt * (p0 + p1);
        }
        report.interface_work = self.interface_work();
        let now = self.connection_values()?;
        self.history.push_front(now);
        self.history.truncate(3);
        self.step_index += 1;
        self.t = self.t0 + self.step_index as f64 * dt;
        report.time = self.t;
        Ok(report)
    }

    fn implicit_step(&mut self, t: f64, dt: f64, start: &[f64], guess: Vec<f64>, report: &mut StepReport) -> Result<(), CouplingError> {
        let Scheme::Implicit(imp) = &mut self.scheme else { unreachable!("implicit_step on an explicit scheme") };
        let n = self.system.components().len();
        let mut saved: Vec<SavedState> = Vec::with_capacity(n);
        for i in 0..n {
            saved.push(self.system.component_mut(i).save_state()?);
        }
        let lag_idx: Vec<usize> = (0..self.lagged.len()).filter(|&k| self.lagged[k]).collect();
        let fwd_idx: Vec<usize> = (0..self.lagged.len()).filter(|&k| !self.lagged[k]).collect();
        let mut full = guess;
        let mut x: Vec<f64> = lag_idx.iter().map(|&k| full[k]).collect();
        imp.accelerator.begin_step();
        let mut previous: Option<Vec<f64>> = None;
        let max_it = imp.max_iterations;
        let mut converged = false;
        let mut it = 0;
        while it < max_it {
            it += 1;
            if it > 1 {
                for (i, s) in saved.iter().enumerate() {
                    self.system.component_mut(i).restore_state(s)?;
                }
            }
            for (j, &k) in lag_idx.iter().enumerate() {
                full[k] = x[j];
            }
            // `sweep` borrows self mutably: re-borrow the scheme afterwards.
            self.sweep(t, dt, start, &full)?;
            let now = self.connection_values()?;
            let x_tilde: Vec<f64> = lag_idx.iter().map(|&k| now[k]).collect();
            let (mut new, mut old) = (x_tilde.clone(), x.clone());
            if let Some(p) = &previous {
                new.extend(fwd_idx.iter().map(|&k| now[k]));
                old.extend(fwd_idx.iter().map(|&k| p[k]));
            }
            let Scheme::Implicit(imp) = &mut self.scheme else { unreachable!() };
            let res = imp.convergence.scaled_residual(&new, &old);
            report.residual_history.push(res);
            report.residual = res;
            if res <= 1.0 {
                converged = true;
                break;
            }
            if it == max_it {
                break;
            }
            x = imp.accelerator.next(&x, &x_tilde);
            if x.iter().any(|v| !v.is_finite()) {
                break;
            }
            previous = Some(now);
        }
        let Scheme::Implicit(imp) = &mut self.scheme else { unreachable!() };
        imp.accelerator.end_step();
        report.iterations = it;
        report.converged = converged;
        if !converged && (imp.on_nonconvergence == OnNonConvergence::Error || !report.residual.is_finite()) {
            return Err(CouplingError::CouplingDiverged { time: t, iterations: it, residual: report.residual });
        }
        Ok(())
    }

    /// One Gauss-Seidel (or, for the parallel scheme, Jacobi) pass: each component in
    /// order gets its inputs and takes its sub-steps. `end[k]` is the end value of
    /// lagged connection `k`.
    fn sweep(&mut self, t: f64, dt: f64, start: &[f64], end: &[f64]) -> Result<(), CouplingError> {
        let n = self.system.components().len();
        let conns = self.system.connections().to_vec();
        let mut fed = vec![0.0; conns.len()];
        for i in 0..n {
            let mut inputs = Vec::new();
            for (k, c) in conns.iter().enumerate().filter(|(_, c)| c.to.component == i) {
                let v1 = if self.lagged[k] { end[k] } else { self.system.get_port(c.from)? };
                fed[k] = v1;
                inputs.push((c.to.value_ref, start[k], v1));
            }
            let m = self.substeps[i];
            let h = dt / m as f64;
            let pass = self.input_derivatives;
            let comp = self.system.component_mut(i);
            let ramp = pass && comp.accepts_input_derivatives();
            for j in 0..m {
                for &(vr, v0, v1) in &inputs {
                    if ramp {
                        let v = if j == 0 { v0 } else { v0 + (v1 - v0) * (j as f64 / m as f64) };
                        comp.set_real(vr, v)?;
                        if v1 != v0 {
                            comp.set_real_input_derivative(vr, (v1 - v0) / dt)?;
                        }
                    } else {
                        let v = if j + 1 == m { v1 } else { v0 + (v1 - v0) * ((j + 1) as f64 / m as f64) };
                        comp.set_real(vr, v)?;
                    }
                }
                let tj = if j == 0 { t } else { t + j as f64 * h };
                comp.do_step(tj, if m == 1 { dt } else { h })?;
            }
        }
        self.fed = fed;
        Ok(())
    }

    /// Saves the state of every component (all must support it).
    pub fn save_states(&mut self) -> Result<Vec<SavedState>, CouplingError> {
        let n = self.system.components().len();
        (0..n).map(|i| Ok(self.system.component_mut(i).save_state()?)).collect()
    }

    /// A checkpoint of the whole co-simulation. A component that cannot serialise its
    /// state makes this a [`CouplingError::Configuration`] error naming it.
    pub fn checkpoint(&mut self) -> Result<Checkpoint, CouplingError> {
        if !self.initialized {
            self.initialize()?;
        }
        let n = self.system.components().len();
        let mut components = Vec::with_capacity(n);
        for i in 0..n {
            let c = self.system.component_mut(i);
            let name = c.instance_name().to_string();
            let unsupported = |e: ComponentError| match e {
                ComponentError::Unsupported { component, what } => CouplingError::Configuration(format!(
                    "checkpoints need every component's state as bytes, but component `{component}` does not support {what}"
                )),
                e => CouplingError::Component(e),
            };
            if !c.can_save_state() {
                return Err(CouplingError::Configuration(format!(
                    "checkpoints need every component's state, but component `{name}` cannot save its state"
                )));
            }
            let s = c.save_state()?;
            let bytes = c.serialize_state(&s).map_err(unsupported)?;
            components.push((name, bytes));
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
        let accelerator = match &self.scheme {
            Scheme::Implicit(imp) => imp.accelerator.save(),
            _ => Vec::new(),
        };
        Ok(Checkpoint {
            master: MasterState {
                step_index: self.step_index,
                history: self.history.iter().map(|h| bits(h)).collect(),
                fed: bits(&self.fed),
                work: self.work.to_bits(),
                accelerator,
            },
            components,
        })
    }

    /// Continues from a checkpoint made by a co-simulation of the same system, scheme
    /// and step (after construction; initialises the components first).
    pub fn restore_checkpoint(&mut self, cp: &Checkpoint) -> Result<(), CouplingError> {
        if !self.initialized {
            self.initialize()?;
        }
        let n = self.system.components().len();
        if cp.components.len() != n {
            return Err(CouplingError::Configuration(format!(
                "the checkpoint holds {} components, the system has {n}",
                cp.components.len()
            )));
        }
        for (i, (name, bytes)) in cp.components.iter().enumerate() {
            let c = self.system.component_mut(i);
            if c.instance_name() != name {
                return Err(CouplingError::Configuration(format!(
                    "checkpoint component {i} is `{name}`, the system's is `{}`",
                    c.instance_name()
                )));
            }
            let s = c.deserialize_state(bytes)?;
            c.restore_state(&s)?;
        }
        let fl = |v: &[u64]| v.iter().map(|x| f64::from_bits(*x)).collect::<Vec<f64>>();
        let m = &cp.master;
        if m.fed.len() != self.system.connections().len() || m.history.iter().any(|h| h.len() != m.fed.len()) {
            return Err(CouplingError::Configuration("the checkpoint's connections do not match the system's".into()));
        }
        self.step_index = m.step_index;
        self.t = self.t0 + self.step_index as f64 * self.dt;
        self.history = m.history.iter().map(|h| fl(h)).collect();
        self.fed = fl(&m.fed);
        self.work = f64::from_bits(m.work);
        if let Scheme::Implicit(imp) = &mut self.scheme {
            imp.accelerator.load(&m.accelerator).map_err(CouplingError::Configuration)?;
        }
        Ok(())
    }
}
