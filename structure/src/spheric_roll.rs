//! The SPHERIC Test 9 roll model (SPEC.md):
//!
//! ```text
//! [I0 + m xi^2] phi'' + 2 m xi xi' phi' - g S_G sin(phi) + m g xi cos(phi) = Q_damp + Q_fluid
//! Q_damp = -K_df sign(phi') - B_phi phi'
//! ```
//!
//! The Coulomb term is modelled with true stick and slip instead of a regularised
//! sign(): while `phi' = 0` the tank sticks until the other moments exceed `K_df`
//! in magnitude, and a slip ends where `phi'` reaches zero. Both transitions are
//! located inside the step (by bisection on the RK4 map), so the integration of
//! each smooth arc keeps fourth order.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{check_param, StructureError};
use crate::mass_motion::{MassMotion, MassState};
use crate::rk4::rk4_step;
use crate::LinearInput;

/// Mechanical parameters of the rigid system (SPEC table); SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollParams {
    /// Moment of inertia of the rigid system about O, empty tank included [kg m^2].
    #[serde(rename = "I0")]
    pub i0: f64,
    /// The moving mass \[kg\].
    pub m: f64,
    /// Static moment of the rigid system about O [kg m]; negative when the centre of
    /// gravity is below O (a stable pendulum).
    #[serde(rename = "S_G")]
    pub s_g: f64,
    /// Dry (Coulomb) friction moment [N m].
    #[serde(rename = "K_df")]
    pub k_df: f64,
    /// Linear damping [N m s / rad].
    #[serde(rename = "B_phi")]
    pub b_phi: f64,
    /// Gravity [m/s^2].
    pub g: f64,
}

impl Default for RollParams {
    /// The benchmark's values ([`slosh_spheric9::data`]).
    fn default() -> Self {
        let b = slosh_spheric9::data();
        let r = b.rig;
        Self { i0: r.i0, m: r.m, s_g: r.s_g, k_df: r.k_df, b_phi: r.b_phi, g: b.gravity }
    }
}

/// One parameter of [`RollParams`]: the one table of the roll parameters' names (in
/// case files, `--set` keys, the structure's variables and the roll FMU), units,
/// descriptions and fields ([`RollParams::TABLE`]).
#[derive(Clone, Copy, Debug)]
pub struct RollParameter {
    /// Its name (`I0`, `S_G`, ...).
    pub name: &'static str,
    /// Its unit, as FMI writes units (`kg.m2`).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its field in [`RollParams`].
    pub field: fn(&mut RollParams) -> &mut f64,
    /// Whether a (finite) value is physical.
    pub valid: fn(f64) -> bool,
    /// What [`RollParams::validate`] says of a value that is not.
    pub rule: &'static str,
}

impl RollParameter {
    /// Its value in `p`.
    pub fn get(&self, p: &RollParams) -> f64 {
        let mut q = *p;
        *(self.field)(&mut q)
    }
}

impl RollParams {
    /// The parameters, in order (the order of the structure's variable list and of the
    /// roll FMU's value references from `VR_FIRST_MODEL_PARAM`).
    pub const TABLE: [RollParameter; 6] = [
        RollParameter { name: "I0", unit: "kg.m2", description: "moment of inertia of the rigid system about O, empty tank included", field: |p| &mut p.i0, valid: |x| x > 0.0, rule: "the moment of inertia must be positive" },
        RollParameter { name: "m", unit: "kg", description: "the moving mass", field: |p| &mut p.m, valid: |x| x >= 0.0, rule: "the moving mass must not be negative" },
        RollParameter { name: "S_G", unit: "kg.m", description: "static moment of the rigid system about O (negative: centre of gravity below O)", field: |p| &mut p.s_g, valid: |_| true, rule: "" },
        RollParameter { name: "K_df", unit: "N.m", description: "dry (Coulomb) friction moment", field: |p| &mut p.k_df, valid: |x| x >= 0.0, rule: "the dry friction moment must not be negative" },
        RollParameter { name: "B_phi", unit: "N.m.s/rad", description: "linear roll damping", field: |p| &mut p.b_phi, valid: |x| x >= 0.0, rule: "the linear damping must not be negative" },
        RollParameter { name: "g", unit: "m/s2", description: "gravity", field: |p| &mut p.g, valid: |x| x > 0.0, rule: "gravity must be positive" },
    ];

    /// The parameter called `name`, if there is one.
    pub fn parameter(name: &str) -> Option<&'static RollParameter> {
        Self::TABLE.iter().find(|d| d.name == name)
    }

    /// Checks that every value is finite and physical (positive inertia and gravity,
    /// non-negative mass, friction and damping).
    pub fn validate(&self) -> Result<(), StructureError> {
        for d in &Self::TABLE {
            let x = d.get(self);
            check_param(d.name, x, (d.valid)(x), d.rule)?;
        }
        Ok(())
    }

    /// Small-angle natural frequency of the rigid system with the mass at O,
    /// `sqrt(-g S_G / I0)` [rad/s]; NaN if the system is not statically stable.
    pub fn omega0(&self) -> f64 {
        (-self.g * self.s_g / self.i0).sqrt()
    }
}

/// Whether the tank sticks (`phi' = 0` held by friction) or slips in one direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrictionMode {
    /// At rest, held by dry friction.
    Stick,
    /// Moving with `phi' > 0`.
    SlipPositive,
    /// Moving with `phi' < 0`.
    SlipNegative,
}

impl FrictionMode {
    fn sign(self) -> f64 {
        match self {
            FrictionMode::Stick => 0.0,
            FrictionMode::SlipPositive => 1.0,
            FrictionMode::SlipNegative => -1.0,
        }
    }
    fn slip(towards: f64) -> Self {
        if towards >= 0.0 {
            FrictionMode::SlipPositive
        } else {
            FrictionMode::SlipNegative
        }
    }
}

/// The complete state of the roll model: what `save_state` must keep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RollState {
    /// Time \[s\].
    pub t: f64,
    /// Roll angle \[rad\].
    pub phi: f64,
    /// Roll rate [rad/s].
    pub phi_dot: f64,
    /// Work done on the tank by the external moment since the start, `int Q phi' dt` \[J\].
    pub work_external: f64,
    /// Stick or slip.
    pub mode: FrictionMode,
    /// The external moment at the end of the last step [N m] (for `phi''`).
    pub q_last: f64,
    /// Number of stick/slip transitions so far.
    pub transitions: u64,
}

/// The SPHERIC roll model: parameters, mass-motion law and state.
#[derive(Clone, Debug)]
pub struct SphericRoll {
    params: RollParams,
    motion: Arc<dyn MassMotion>,
    state: RollState,
    max_substep: f64,
}

/// Bisection iterations used to locate a transition inside a sub-step:
/// 2^-60 of a millisecond sub-step is below double precision of the time.
const LOCATE_ITERATIONS: usize = 60;

impl SphericRoll {
    /// A roll model at `t0` with the given initial angle \[rad\] and rate [rad/s].
    ///
    /// `max_substep` \[s\] bounds the RK4 sub-steps inside each `step`.
    pub fn new(
        params: RollParams,
        motion: Arc<dyn MassMotion>,
        t0: f64,
        phi0: f64,
        phi_dot0: f64,
        max_substep: f64,
    ) -> Result<Self, StructureError> {
        params.validate()?;
        check_param("max_substep", max_substep, max_substep > 0.0, "must be positive")?;
        check_param("phi0", phi0, true, "")?;
        check_param("phi_dot0", phi_dot0, true, "")?;
        let mut model = Self {
            params,
            motion,
            state: RollState {
                t: t0,
                phi: phi0,
                phi_dot: phi_dot0,
                work_external: 0.0,
                mode: FrictionMode::Stick,
                q_last: 0.0,
                transitions: 0,
            },
            max_substep,
        };
        model.state.mode = if phi_dot0 != 0.0 {
            FrictionMode::slip(phi_dot0)
        } else {
            model.mode_at_rest(t0, 0.0)
        };
        Ok(model)
    }

    /// The parameters.
    pub fn params(&self) -> &RollParams {
        &self.params
    }

    /// Replaces the parameters (validated).
    pub fn set_params(&mut self, params: RollParams) -> Result<(), StructureError> {
        params.validate()?;
        self.params = params;
        Ok(())
    }

    /// The state.
    pub fn state(&self) -> &RollState {
        &self.state
    }

    /// Replaces the state (for restoring a saved one).
    pub fn set_state(&mut self, state: RollState) {
        self.state = state;
    }

    /// The mass's state at time `t`.
    pub fn mass(&self, t: f64) -> MassState {
        self.motion.at(t)
    }

    /// The moment of inertia about O with the mass at `xi` [kg m^2].
    pub fn inertia(&self, xi: f64) -> f64 {
        self.params.i0 + self.params.m * xi * xi
    }

    /// Every moment on the tank except dry friction, at time `t` [N m]:
    /// `-2 m xi xi' phi' + g S_G sin(phi) - m g xi cos(phi) - B_phi phi' + q`.
    pub fn moment_without_friction(&self, t: f64, phi: f64, phi_dot: f64, q: f64) -> f64 {
        let p = &self.params;
        let MassState { xi, xi_dot, .. } = self.motion.at(t);
        -2.0 * p.m * xi * xi_dot * phi_dot + p.g * p.s_g * phi.sin() - p.m * p.g * xi * phi.cos() - p.b_phi * phi_dot + q
    }

    /// The roll acceleration at the current state with external moment `q` [rad/s^2].
    pub fn acceleration(&self, q: f64) -> f64 {
        let s = &self.state;
        let m = self.moment_without_friction(s.t, s.phi, s.phi_dot, q);
        let xi = self.motion.at(s.t).xi;
        match s.mode {
            FrictionMode::Stick => {
                if m.abs() <= self.params.k_df {
                    0.0
                } else {
                    (m - self.params.k_df * m.signum()) / self.inertia(xi)
                }
            }
            mode => (m - self.params.k_df * mode.sign()) / self.inertia(xi),
        }
    }

    /// Whether the tank at rest at `t` (with `tau` into the current input) sticks or slips.
    fn mode_at_rest(&self, t: f64, q: f64) -> FrictionMode {
        let m = self.moment_without_friction(t, self.state.phi, 0.0, q);
        if self.params.k_df > 0.0 && m.abs() <= self.params.k_df {
            FrictionMode::Stick
        } else if self.params.k_df == 0.0 && m == 0.0 {
            // Without friction an exactly balanced tank is at rest: it moves as soon as
            // the moment is non-zero, which slip with either sign represents exactly.
            FrictionMode::SlipPositive
        } else {
            FrictionMode::slip(m)
        }
    }

    /// The right-hand side in slip with friction sign `s`, for state `[phi, phi', W]`.
    fn rhs(&self, t: f64, y: &[f64; 3], s: f64, t0: f64, q: LinearInput) -> [f64; 3] {
        let qv = q.at(t - t0);
        let m = self.moment_without_friction(t, y[0], y[1], qv);
        let xi = self.motion.at(t).xi;
        [y[1], (m - self.params.k_df * s) / self.inertia(xi), qv * y[1]]
    }

    /// Advances the model by `dt` with the external moment `q` (linear over the step).
    pub fn step(&mut self, dt: f64, q: LinearInput) -> Result<(), StructureError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(StructureError::InvalidStep(format!("step size {dt} must be positive and finite")));
        }
        if !(q.value.is_finite() && q.slope.is_finite()) {
            return Err(StructureError::NonFinite { what: "external moment Q_fluid".into(), time: self.state.t });
        }
        let t0 = self.state.t;
        let t_end = t0 + dt;
        let k_df = self.params.k_df;
        let mut t = t0;
        let mut y = [self.state.phi, self.state.phi_dot, self.state.work_external];
        let mut mode = self.state.mode;
        let mut transitions = self.state.transitions;
        // Uniform sub-steps, re-planned after each located transition.
        let mut n_left = (dt / self.max_substep).ceil().max(1.0) as u64;
        let mut h = (t_end - t) / n_left as f64;
        // Guard against an endless loop of zero-length events.
        let mut events_here = 0u32;
        while n_left > 0 {
            let t_next = if n_left == 1 { t_end } else { t + h };
            let hh = t_next - t;
            match mode {
                FrictionMode::Stick => {
                    let g = |tt: f64| self.moment_without_friction(tt, y[0], 0.0, q.at(tt - t0)).abs() - k_df;
                    if g(t_next) <= 0.0 {
                        t = t_next;
                        n_left -= 1;
                        continue;
                    }
                    // Locate the break-away time: g(t) <= 0 < g(t_next).
                    let (mut a, mut b) = (t, t_next);
                    if g(a) > 0.0 {
                        b = a;
                    } else {
                        for _ in 0..LOCATE_ITERATIONS {
                            let mid = 0.5 * (a + b);
                            if mid <= a || mid >= b {
                                break;
                            }
                            if g(mid) > 0.0 {
                                b = mid;
                            } else {
                                a = mid;
                            }
                        }
                    }
                    t = b;
                    let m = self.moment_without_friction(t, y[0], 0.0, q.at(t - t0));
                    mode = FrictionMode::slip(m);
                    transitions += 1;
                }
                slip => {
                    let s = slip.sign();
                    let f = |tt: f64, yy: &[f64; 3]| self.rhs(tt, yy, s, t0, q);
                    let y1 = rk4_step(f, t, y, hh);
                    if k_df == 0.0 || y1[1] * s > 0.0 {
                        y = y1;
                        t = t_next;
                        n_left -= 1;
                        events_here = 0;
                        continue;
                    }
                    // phi' reaches zero inside the sub-step: locate it on the RK4 map.
                    let (mut a, mut b) = (0.0, hh);
                    for _ in 0..LOCATE_ITERATIONS {
                        let mid = 0.5 * (a + b);
                        if mid <= a || mid >= b {
                            break;
                        }
                        if rk4_step(f, t, y, mid)[1] * s > 0.0 {
                            a = mid;
                        } else {
                            b = mid;
                        }
                    }
                    y = rk4_step(f, t, y, b);
                    y[1] = 0.0;
                    t += b;
                    let m = self.moment_without_friction(t, y[0], 0.0, q.at(t - t0));
                    mode = if m.abs() <= k_df { FrictionMode::Stick } else { FrictionMode::slip(m) };
                    transitions += 1;
                    events_here += 1;
                    if events_here > 1000 {
                        return Err(StructureError::InvalidStep(format!(
                            "more than 1000 stick/slip transitions in one sub-step at t = {t} s"
                        )));
                    }
                }
            }
            // Re-plan the rest of the step after a transition.
            let left = t_end - t;
            if left <= 0.0 {
                break;
            }
            n_left = (left / self.max_substep).ceil().max(1.0) as u64;
            h = left / n_left as f64;
        }
        if !(y[0].is_finite() && y[1].is_finite()) {
            return Err(StructureError::NonFinite { what: "roll state".into(), time: t_end });
        }
        self.state = RollState {
            t: t_end,
            phi: y[0],
            phi_dot: y[1],
            work_external: y[2],
            mode,
            q_last: q.at(dt),
            transitions,
        };
        Ok(())
    }
}
