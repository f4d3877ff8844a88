//! Linear potential-flow sloshing in a rolling rectangular tank: the reference that the
//! SPH solver's moment is checked against at small amplitude, and a cheap liquid model
//! in its own right.
//!
//! # The problem
//!
//! The tank of length `L` is filled to depth `h`; in the tank frame (x along the
//! bottom, y up, origin O on the rotation axis) the liquid fills
//! `-L/2 < x < L/2`, `y_b < y < y_s` with `y_b` the bottom (negative, below O) and
//! `y_s = y_b + h` the mean free surface. The tank rolls by a small angle `theta(t)`
//! about O, counter-clockwise positive. In the inertial frame the flow is irrotational,
//! with the velocity potential `Phi`:
//!
//! - on the walls, `dPhi/dn = v_wall . n` with the wall velocity `theta' e_z x r =
//!   theta' (-y, x)`;
//! - on the mean surface, the elevation `eta(x, t)` (measured in the tank frame) obeys
//!   `eta_t = Phi_y - theta' x` (kinematic) and `Phi_t + g (eta + theta x) = 0`
//!   (dynamic: zero pressure, with `y + theta x` the world height of a tank point).
//!
//! Roll excites only the modes odd in x, `sin(k_m x)` with `k_m = (2m + 1) pi / L`. Write
//! `Phi = theta' Omega + sum_m alpha_m(t) psi_m` with the natural modes
//! `psi_m = sin(k_m x) cosh(k_m (y - y_b))` and the rolling potential
//! `Omega = -x y + sum_m A_m sin(k_m x) cosh(k_m (y - y_s))`, which meets the side-wall
//! condition through `-x y` and the bottom's (`Omega_y = x`) through the series: with
//! `x = sum_m c_m sin(k_m x)` on the tank's width, `c_m = 4 (-1)^m / (k_m^2 L)`, the
//! bottom needs `A_m = -2 c_m / (k_m sinh(k_m h))`. Projecting the surface conditions on
//! `sin(k_m x)`, with `eta = sum_m e_m(t) sin(k_m x)`, gives one oscillator per mode:
//!
//! ```text
//! e_m'' + 2 zeta_m omega_m e_m' + omega_m^2 e_m = -F_m theta'' - omega_m^2 c_m theta,
//! omega_m^2 = g k_m tanh(k_m h),   F_m = 2 c_m + k_m tanh(k_m h) (A_m - y_s c_m),
//! ```
//!
//! where the damping `zeta_m` is added to the inviscid theory (see [`ModalDamping`]).
//! At rest at an angle, `e_m = -c_m theta`: the surface stays level in the world.
//!
//! # The moment
//!
//! The tank's moment on the liquid plus gravity's is the rate of change of the liquid's
//! angular momentum about the fixed axis, so the liquid's moment on the tank is
//! `Q = M_g - dL/dt`, per unit depth times the depth `b`:
//!
//! - gravity, to first order: `M_g = rho g (theta L h y_c - sum_m s_m e_m)`, with the
//!   centroid `y_c = y_b + h/2` and `s_m = integral x sin(k_m x) dx = 2 (-1)^m / k_m^2`;
//!   at rest at `theta` this is `rho g theta (L h y_c + L^3 / 12)`, the small-angle limit
//!   of the exact liquid polygon's moment (SPEC.md);
//! - angular momentum: `L = rho integral (x Phi_y - y Phi_x) dA = rho (theta' I_Omega +
//!   sum_m alpha_m J_m)`, with `alpha_m = (e_m' + 2 c_m theta') / (k_m sinh(k_m h))` from
//!   the kinematic condition, and `I_Omega`, `J_m` the integrals of `x Omega_y - y
//!   Omega_x` and `x psi_{m,y} - y psi_{m,x}` over the liquid (in closed form below).
//!
//! The model is linear: valid while the waves are small against the depth, which in
//! the shallow SPHERIC filling (h / L = 0.1) means a roll of a degree or so, well below
//! the benchmark's amplitudes. It has no bores and no breaking.

use std::f64::consts::PI;

use crate::error::FluidError;
use crate::liquid::{Liquid, LiquidVariable, RollKinematics};

/// How the modes are damped.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case", tag = "model", deny_unknown_fields)]
pub enum ModalDamping {
    /// Inviscid: no damping.
    None,
    /// One damping ratio for every mode.
    Ratio {
        /// The damping ratio `zeta` [-].
        zeta: f64,
    },
    /// Laminar oscillatory (Stokes) boundary layers on the bottom, the side walls and the
    /// front and back walls, `depth` apart: the time-averaged dissipation
    /// `rho omega delta U^2 / 4` per unit wall area under an outer tangential velocity of
    /// amplitude `U`, with `delta = sqrt(2 nu / omega)`, against the mode's energy gives
    ///
    /// ```text
    /// zeta_m = delta_m (k_m / (2 sinh(2 k_m h)) + (1 - 2 k_m h / sinh(2 k_m h)) / (2 L) + 1 / (2 b))
    /// ```
    ///
    /// (bottom, side walls, front/back walls). Valid while `delta` is small
    /// against the depth `h` and the half-width `b / 2`: for water and oil, not glycerin.
    /// No contact-line or free-surface dissipation.
    BoundaryLayer,
}

/// The tank, the liquid and the model's settings; SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearSloshingParams {
    /// Inner length `L` \[m\].
    pub length: f64,
    /// Fill depth `h` \[m\].
    pub fill: f64,
    /// y of the bottom relative to O, negative below \[m\].
    pub bottom: f64,
    /// Out-of-plane depth `b` multiplying the 2D moment \[m\].
    pub depth: f64,
    /// Density [kg/m^3].
    pub rho: f64,
    /// Kinematic viscosity [m^2/s] (used by [`ModalDamping::BoundaryLayer`]).
    pub nu: f64,
    /// Gravity [m/s^2].
    pub g: f64,
    /// Number of antisymmetric modes kept.
    pub modes: usize,
    /// The modes' damping.
    #[serde(with = "damping_as_pair")]
    pub damping: ModalDamping,
}

/// [`ModalDamping`] as `(kind, zeta)` inside [`LinearSloshingParams`]: the case file's
/// tagged form cannot go through a binary encoding that is not self-describing
/// (postcard, which the liquid FMU's settings use), this pair can.
mod damping_as_pair {
    use super::ModalDamping;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(d: &ModalDamping, s: S) -> Result<S::Ok, S::Error> {
        match *d {
            ModalDamping::None => (0u8, 0.0f64),
            ModalDamping::Ratio { zeta } => (1, zeta),
            ModalDamping::BoundaryLayer => (2, 0.0),
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ModalDamping, D::Error> {
        let (kind, zeta) = <(u8, f64)>::deserialize(d)?;
        match kind {
            0 => Ok(ModalDamping::None),
            1 => Ok(ModalDamping::Ratio { zeta }),
            2 => Ok(ModalDamping::BoundaryLayer),
            k => Err(serde::de::Error::custom(format!("unknown modal damping kind {k}"))),
        }
    }
}

impl Default for LinearSloshingParams {
    /// The SPHERIC Test 9 tank with its fill of water ([`slosh_spheric9::data`]), 32
    /// modes, boundary-layer damping.
    fn default() -> Self {
        let b = slosh_spheric9::data();
        let (t, w) = (b.tank, b.water());
        Self { length: t.length, fill: b.fill, bottom: t.bottom(), depth: t.depth, rho: w.density, nu: w.kinematic_viscosity(), g: b.gravity, modes: 32, damping: ModalDamping::BoundaryLayer }
    }
}

impl LinearSloshingParams {
    /// Checks the settings, naming the first that is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [("length", self.length), ("fill", self.fill), ("depth", self.depth), ("density", self.rho), ("gravity", self.g)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} = {v} must be positive"));
            }
        }
        if !(self.nu.is_finite() && self.nu >= 0.0) {
            return Err(format!("viscosity = {} must be non-negative", self.nu));
        }
        if !self.bottom.is_finite() {
            return Err(format!("bottom = {} must be finite", self.bottom));
        }
        if self.modes == 0 || self.modes > 200 {
            return Err(format!("modes = {} must be between 1 and 200", self.modes));
        }
        if let ModalDamping::Ratio { zeta } = self.damping {
            if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
                return Err(format!("damping ratio zeta = {zeta} must be in [0, 1)"));
            }
        }
        Ok(())
    }
}

/// One antisymmetric mode's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Wavenumber `k_m = (2m + 1) pi / L` [1/m].
    pub k: f64,
    /// Natural frequency `omega_m` [rad/s].
    pub omega: f64,
    /// Damping ratio `zeta_m`.
    pub zeta: f64,
    /// `c_m`, the coefficient of `sin(k_m x)` in `x`.
    pub c: f64,
    /// `s_m = integral x sin(k_m x) dx` over the width [m^2].
    pub s: f64,
    /// `F_m`, the coefficient of `theta''` in the mode's forcing \[m\].
    pub forcing: f64,
    /// `rho b J_m / (k_m sinh(k_m h))`: the liquid's angular momentum about O per unit
    /// of `e_m' + 2 c_m theta'` [kg m].
    pub momentum: f64,
}

/// The linear modal liquid: its constants and its state (`e_m`, `e_m'` per mode).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearSloshing {
    params: LinearSloshingParams,
    modes: Vec<Mode>,
    /// `rho g b L h y_c` [N m / rad].
    rigid_gravity: f64,
    /// `rho b I_Omega` [kg m^2].
    rolling_inertia: f64,
    state: Vec<[f64; 2]>,
}

/// Integral of `y cosh(k (y - y0))` over `y0 - a < y < y0` when `below`, or over
/// `y0 < y < y0 + a` otherwise.
fn y_cosh_integral(k: f64, y0: f64, a: f64, below: bool) -> f64 {
    let (sh, ch) = ((k * a).sinh(), (k * a).cosh());
    // integral of u cosh(k u) over (0, a) = a sinh(ka)/k - (cosh(ka) - 1)/k^2; odd in u.
    let u_part = a * sh / k - (ch - 1.0) / (k * k);
    if below {
        -u_part + y0 * sh / k
    } else {
        u_part + y0 * sh / k
    }
}

impl LinearSloshing {
    /// The model at rest with a level surface, or an error naming the bad setting.
    pub fn new(params: LinearSloshingParams) -> Result<Self, String> {
        params.validate()?;
        let LinearSloshingParams { length: l, fill: h, bottom: yb, depth: b, rho, nu, g, .. } = params;
        let ys = yb + h;
        let mut modes = Vec::with_capacity(params.modes);
        // I_Omega = integral (y^2 - x^2) dA + sum_m A_m k_m [s_m (1 - cosh(k_m h)) / k_m
        //           - (2 (-1)^m / k_m) integral_{y_b}^{y_s} y cosh(k_m (y - y_s)) dy].
        let mut i_omega = l * (ys.powi(3) - yb.powi(3)) / 3.0 - h * l.powi(3) / 12.0;
        for m in 0..params.modes {
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            let k = (2 * m + 1) as f64 * PI / l;
            let (kh, th) = (k * h, (k * h).tanh());
            let omega = (g * k * th).sqrt();
            let c = 4.0 * sign / (k * k * l);
            let s = 2.0 * sign / (k * k);
            let a = -2.0 * c / (k * kh.sinh());
            let cos_integral = 2.0 * sign / k; // integral of cos(k x) over the width
            i_omega += a * k * (s * (1.0 - kh.cosh()) / k - cos_integral * y_cosh_integral(k, ys, h, true));
            // J_m = k [s (cosh(kh) - 1) / k - cos_integral * integral y cosh(k (y - y_b)) dy].
            let j = k * (s * (kh.cosh() - 1.0) / k - cos_integral * y_cosh_integral(k, yb, h, false));
            let zeta = match params.damping {
                ModalDamping::None => 0.0,
                ModalDamping::Ratio { zeta } => zeta,
                ModalDamping::BoundaryLayer => {
                    let delta = (2.0 * nu / omega).sqrt();
                    let s2 = (2.0 * kh).sinh();
                    delta * (k / (2.0 * s2) + (1.0 - 2.0 * kh / s2) / (2.0 * l) + 1.0 / (2.0 * b))
                }
            };
            modes.push(Mode { k, omega, zeta, c, s, forcing: 2.0 * c + k * th * (a - ys * c), momentum: rho * b * j / (k * kh.sinh()) });
        }
        let yc = yb + 0.5 * h;
        Ok(Self {
            params,
            rigid_gravity: rho * g * b * l * h * yc,
            rolling_inertia: rho * b * i_omega,
            state: vec![[0.0; 2]; modes.len()],
            modes,
        })
    }

    /// The settings.
    pub fn params(&self) -> &LinearSloshingParams {
        &self.params
    }
    /// The modes' constants, lowest first.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }
    /// `rho b I_Omega`: the moment of inertia about O of the rolling potential flow with
    /// the surface held flat [kg m^2].
    pub fn rolling_inertia(&self) -> f64 {
        self.rolling_inertia
    }
    /// The modal state, `[e_m, e_m']` per mode [m, m/s].
    pub fn state(&self) -> &[[f64; 2]] {
        &self.state
    }
    /// Replaces the modal state (as saved from [`Self::state`]).
    pub fn set_state(&mut self, state: &[[f64; 2]]) -> Result<(), String> {
        if state.len() != self.modes.len() {
            return Err(format!("state has {} modes, the model {}", state.len(), self.modes.len()));
        }
        self.state.copy_from_slice(state);
        Ok(())
    }
    /// Puts the liquid at rest with its surface level in the world at roll `phi`.
    pub fn rest_at(&mut self, phi: f64) {
        for (s, m) in self.state.iter_mut().zip(&self.modes) {
            *s = [-m.c * phi, 0.0];
        }
    }

    /// The modal accelerations `e_m''` for the state `state` under roll `kin = (phi,
    /// phi', phi'')`.
    fn accelerations(&self, state: &[[f64; 2]], kin: [f64; 3], out: &mut [f64]) {
        for ((o, s), m) in out.iter_mut().zip(state).zip(&self.modes) {
            let w2 = m.omega * m.omega;
            *o = -2.0 * m.zeta * m.omega * s[1] - w2 * s[0] - m.forcing * kin[2] - w2 * m.c * kin[0];
        }
    }

    /// The liquid's moment on the tank about O [N m], full depth, for the current state
    /// under the roll `kin = (phi, phi', phi'')`.
    pub fn moment(&self, kin: [f64; 3]) -> f64 {
        let (g, rho, b) = (self.params.g, self.params.rho, self.params.depth);
        let mut acc = vec![0.0; self.modes.len()];
        self.accelerations(&self.state, kin, &mut acc);
        let mut q = self.rigid_gravity * kin[0] - self.rolling_inertia * kin[2];
        for ((s, m), a) in self.state.iter().zip(&self.modes).zip(&acc) {
            q -= rho * g * b * m.s * s[0];
            q -= m.momentum * (a + 2.0 * m.c * kin[2]);
        }
        q
    }

    /// The free-surface elevation above the mean level at the right wall (x = L/2), in
    /// the tank frame \[m\].
    pub fn right_wall_elevation(&self) -> f64 {
        self.state.iter().enumerate().map(|(m, s)| if m % 2 == 0 { s[0] } else { -s[0] }).sum()
    }

    /// The largest stable-and-accurate internal step: a fortieth of the highest mode's
    /// period.
    pub fn max_substep(&self) -> f64 {
        let w = self.modes.iter().map(|m| m.omega).fold(0.0, f64::max);
        2.0 * PI / w / 40.0
    }

    /// Advances the modes by `dt` under the roll `kin(t)` (t from 0 to `dt`), with
    /// classical Runge-Kutta sub-steps no longer than [`Self::max_substep`].
    pub fn advance(&mut self, dt: f64, kin: impl Fn(f64) -> [f64; 3]) {
        if dt <= 0.0 {
            return;
        }
        let n = (dt / self.max_substep()).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let nm = self.modes.len();
        let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        let mut tmp = self.state.clone();
        let mut y = self.state.clone();
        for i in 0..n {
            let t = i as f64 * h;
            y.copy_from_slice(&self.state);
            self.accelerations(&y, kin(t), &mut k1);
            for (j, s) in tmp.iter_mut().enumerate() {
                *s = [y[j][0] + 0.5 * h * y[j][1], y[j][1] + 0.5 * h * k1[j]];
            }
            self.accelerations(&tmp, kin(t + 0.5 * h), &mut k2);
            for (j, s) in tmp.iter_mut().enumerate() {
                *s = [y[j][0] + 0.5 * h * (y[j][1] + 0.5 * h * k1[j]), y[j][1] + 0.5 * h * k2[j]];
            }
            self.accelerations(&tmp, kin(t + 0.5 * h), &mut k3);
            for (j, s) in tmp.iter_mut().enumerate() {
                *s = [y[j][0] + h * (y[j][1] + 0.5 * h * k2[j]), y[j][1] + h * k3[j]];
            }
            self.accelerations(&tmp, kin(t + h), &mut k4);
            for (j, s) in self.state.iter_mut().enumerate() {
                // RK4 for x'' = f: x += h v + h^2/6 (k1 + k2 + k3), v += h/6 (k1 + 2 k2 + 2 k3 + k4).
                s[0] = y[j][0] + h * y[j][1] + h * h / 6.0 * (k1[j] + k2[j] + k3[j]);
                s[1] = y[j][1] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
    }
}

/// The modal liquid as a [`Liquid`]: the modes of [`LinearSloshing`] with the moment at
/// the communication point, the right-wall elevation and the work of the moment on the
/// roll (trapezoidal per step, with the model's own inputs).
///
/// The moment depends on `phi''` at the same instant (the liquid's inertia); it is
/// computed at the end of each step from the kinematics then standing.
#[derive(Clone, Debug)]
pub struct LinearSloshingLiquid {
    model: LinearSloshing,
    state: LinearSloshingState,
}

/// The saved state of a [`LinearSloshingLiquid`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LinearSloshingState {
    t: f64,
    modes: Vec<[f64; 2]>,
    kinematics: [f64; 3],
    q: f64,
    work: f64,
}

const LINEAR_VARIABLES: [LiquidVariable; 2] = [
    LiquidVariable::output("eta_right", "m", "free-surface elevation at the right wall, tank frame"),
    LiquidVariable::interface_output(slosh_coupler::interface::WORK_FLUID, "work of Q_fluid on the roll, with the component's inputs"),
];

impl LinearSloshingLiquid {
    /// The modal liquid of `params`, level and at rest until initialised.
    pub fn new(params: LinearSloshingParams) -> Result<Self, FluidError> {
        let model = LinearSloshing::new(params).map_err(FluidError::Invalid)?;
        let state = LinearSloshingState { t: 0.0, modes: model.state().to_vec(), kinematics: [0.0; 3], q: 0.0, work: 0.0 };
        Ok(Self { model, state })
    }

    /// The model (constants and modal state).
    pub fn model(&self) -> &LinearSloshing {
        &self.model
    }
}

impl Liquid for LinearSloshingLiquid {
    type State = LinearSloshingState;

    fn model_name(&self) -> &'static str {
        "linear_sloshing"
    }
    fn variables(&self) -> &[LiquidVariable] {
        &LINEAR_VARIABLES
    }
    fn variable(&self, index: usize) -> f64 {
        match index {
            0 => self.model.right_wall_elevation(),
            _ => self.state.work,
        }
    }
    fn initialize(&mut self, t0: f64, kinematics: [f64; 3]) -> Result<(), FluidError> {
        self.state.t = t0;
        self.model.rest_at(kinematics[0]);
        self.state.modes = self.model.state().to_vec();
        self.state.kinematics = kinematics;
        self.state.q = self.model.moment(kinematics);
        self.state.work = 0.0;
        Ok(())
    }
    fn advance(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        let (q0, w0) = (self.state.q, kinematics.value[1]);
        self.model.advance(dt, |tau| kinematics.at(tau));
        let end = kinematics.at(dt);
        let q = self.model.moment(end);
        if !q.is_finite() {
            return Err(FluidError::StepFailed { time: t, message: format!("the linear-sloshing moment {q} is not finite") });
        }
        self.state.work += 0.5 * dt * (q0 * w0 + q * end[1]);
        self.state.q = q;
        self.state.kinematics = end;
        self.state.t = t + dt;
        self.state.modes = self.model.state().to_vec();
        Ok(())
    }
    fn time(&self) -> f64 {
        self.state.t
    }
    fn moment(&self) -> f64 {
        self.state.q
    }
    fn save(&self) -> LinearSloshingState {
        self.state.clone()
    }
    fn restore(&mut self, state: &LinearSloshingState) -> Result<(), FluidError> {
        self.model.set_state(&state.modes).map_err(FluidError::BadState)?;
        self.state = state.clone();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(damping: ModalDamping) -> LinearSloshing {
        LinearSloshing::new(LinearSloshingParams { damping, ..Default::default() }).unwrap()
    }

    /// Composite Gauss-Legendre quadrature of f over a rectangle.
    fn quad2(f: impl Fn(f64, f64) -> f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        let (gx, gw) = ([-0.861136311594053, -0.339981043584856, 0.339981043584856, 0.861136311594053], [0.347854845137454, 0.652145154862546, 0.652145154862546, 0.347854845137454]);
        let (nx, ny) = (400, 100);
        let (hx, hy) = ((x1 - x0) / nx as f64, (y1 - y0) / ny as f64);
        let mut sum = 0.0;
        for i in 0..nx {
            for a in 0..4 {
                let x = x0 + hx * (i as f64 + 0.5 + 0.5 * gx[a]);
                for j in 0..ny {
                    for c in 0..4 {
                        let y = y0 + hy * (j as f64 + 0.5 + 0.5 * gx[c]);
                        sum += gw[a] * gw[c] * f(x, y);
                    }
                }
            }
        }
        sum * hx * hy / 4.0
    }

    /// The closed-form integrals against quadrature of the potentials' definitions, and
    /// the rolling potential's bottom condition.
    #[test]
    fn integrals_match_quadrature() {
        let m = model(ModalDamping::None);
        let p = *m.params();
        let (l, h, yb) = (p.length, p.fill, p.bottom);
        let ys = yb + h;
        // Omega's derivatives from its series.
        let omega_grad = |x: f64, y: f64| {
            let (mut ox, mut oy) = (-y, -x);
            for md in m.modes() {
                let a = -2.0 * md.c / (md.k * (md.k * h).sinh());
                ox += a * md.k * (md.k * x).cos() * (md.k * (y - ys)).cosh();
                oy += a * md.k * (md.k * x).sin() * (md.k * (y - ys)).sinh();
            }
            (ox, oy)
        };
        let i_num = quad2(|x, y| { let (ox, oy) = omega_grad(x, y); x * oy - y * ox }, -0.5 * l, 0.5 * l, yb, ys);
        let i_exact = m.rolling_inertia() / (p.rho * p.depth);
        assert!((i_num - i_exact).abs() < 1e-9 * i_exact.abs().max(1e-3), "I_Omega {i_num} vs {i_exact}");
        // The bottom condition Omega_y = x, away from the corners (the series converges
        // like 1/k^2 there).
        let worst = (1..=9).map(|i| -0.4 + 0.08 * i as f64).map(|x| (omega_grad(x, yb).1 - x).abs()).fold(0.0, f64::max);
        assert!(worst < 2e-3, "bottom condition off by {worst} m");
        for (j, md) in m.modes().iter().take(5).enumerate() {
            let k = md.k;
            let jn = quad2(|x, y| k * (x * (k * x).sin() * (k * (y - yb)).sinh() - y * (k * x).cos() * (k * (y - yb)).cosh()), -0.5 * l, 0.5 * l, yb, ys);
            let je = md.momentum * k * (k * h).sinh() / (p.rho * p.depth);
            assert!((jn - je).abs() < 1e-9 * je.abs(), "J_{j} {jn} vs {je}");
            let sn = quad2(|x, _| x * (k * x).sin(), -0.5 * l, 0.5 * l, 0.0, 1.0);
            assert!((sn - md.s).abs() < 1e-12, "s_{j}");
        }
    }

    /// The first mode's frequency is SPEC.md's 3.261 rad/s; the static moment is the
    /// small-angle limit of the liquid polygon's, `rho g b theta (L h y_c + L^3 / 12)`,
    /// destabilising for this tank.
    #[test]
    fn first_mode_and_static_moment() {
        let mut m = model(ModalDamping::None);
        assert!((m.modes()[0].omega - 3.261).abs() < 5e-4, "{}", m.modes()[0].omega);
        let theta = 1e-3;
        m.rest_at(theta);
        let p = *m.params();
        let exact = p.rho * p.g * p.depth * theta * (p.length * p.fill * (p.bottom + 0.5 * p.fill) + p.length.powi(3) / 12.0);
        let q = m.moment([theta, 0.0, 0.0]);
        // The series sum of c_m s_m converges to L^3/12 like 1/M^3.
        assert!((q / exact - 1.0).abs() < 1e-4, "static {q} vs {exact}");
        assert!(q > 0.0, "destabilising");
        // At rest the modes stay put.
        let before = m.state().to_vec();
        m.advance(1.0, |_| [theta, 0.0, 0.0]);
        for (a, b) in m.state().iter().zip(&before) {
            assert!((a[0] - b[0]).abs() < 1e-15 && a[1].abs() < 1e-15);
        }
    }

    /// Released from a tilt with the tank held level, each mode is a free oscillator: the
    /// first mode after five periods against the exact damped response, undamped and at
    /// zeta = 0.02.
    #[test]
    fn released_tilt_oscillates_and_decays() {
        for zeta in [0.0, 0.02] {
            let mut m = model(ModalDamping::Ratio { zeta });
            m.rest_at(0.01);
            let e0 = m.state()[0][0];
            let w = m.modes()[0].omega;
            let t = 5.0 * 2.0 * PI / w;
            m.advance(t, |_| [0.0; 3]);
            let wd = w * (1.0 - zeta * zeta).sqrt();
            // Exact damped free response from e0 at rest.
            let exact = e0 * (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
            assert!((m.state()[0][0] - exact).abs() < 1e-9 * e0.abs(), "zeta {zeta}: {} vs {exact}", m.state()[0][0]);
        }
    }

    /// The boundary-layer damping of the first mode for water in the SPHERIC tank: about
    /// 0.8%, three quarters of it from the front and back walls, whose share agrees with
    /// the exact oscillating-channel friction of [`crate::depth_friction`]
    /// (`lambda_d / (2 omega (1 + lambda_m))`).
    #[test]
    fn boundary_layer_damping_of_water() {
        let m = model(ModalDamping::BoundaryLayer);
        let md = m.modes()[0];
        let wide = LinearSloshing::new(LinearSloshingParams { depth: 1e6, ..*m.params() }).unwrap().modes()[0].zeta;
        let (ld, lm) = crate::depth_friction::coefficients(8.96e-7, 0.062, md.omega);
        let channel = ld / (2.0 * md.omega * (1.0 + lm));
        let front_back = md.zeta - wide;
        assert!((front_back / channel - 1.0).abs() < 0.03, "front/back {front_back} vs channel {channel}");
        assert!(front_back > 0.7 * md.zeta, "{front_back} of {}", md.zeta);
        assert!((md.zeta - 0.0079).abs() < 2e-4, "{}", md.zeta);
    }
}
