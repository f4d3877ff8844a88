//! Nonlinear shallow water in the rolling tank: the fast liquid model of the hierarchy
//! (linear sloshing, shallow water, SPH).
//!
//! # Equations (tank frame)
//!
//! x runs along the bottom, y up, O (the roll axis) is the origin, the bottom is at
//! `y = y_b` (-0.47 m for SPHERIC Test 9), the walls at `x = +-L/2`. The liquid column at
//! x has depth `h(x, t)` and a depth-uniform velocity `u(x, t)` relative to the tank. A
//! particle at `r = (x, y)` moving with `(u, v)` relative to the tank rolling by `phi`
//! has the inertial acceleration, in tank coordinates,
//!
//! ```text
//! a = (Du/Dt - phi'' y - phi'^2 x - 2 phi' v,   Dv/Dt + phi'' x - phi'^2 y + 2 phi' u),
//! ```
//!
//! and gravity in the tank frame is `(-g sin phi, -g cos phi)`. Shallow water drops the
//! relative vertical acceleration `Dv/Dt` (hydrostatic pressure) and keeps every frame
//! term, so the pressure grows downwards with the normal acceleration
//!
//! ```text
//! g_n(x) = g cos phi + phi'' x - phi'^2 y_m + 2 phi' u,   y_m = y_b + h/2
//! ```
//!
//! (the centrifugal term at the column's mid-height, about 1 % of g at 0.5 rad/s) and,
//! integrated over the flat bottom's column, the depth-integrated pressure is
//! `g_n h^2 / 2` with no bottom source. Integrating the x-momentum over the column
//! (`int y dy = h y_m`, and the depth-mean vertical velocity `-h u_x / 2` from
//! continuity) gives
//!
//! ```text
//! h_t + (h u)_x = 0,
//! (h u)_t + (h u^2 + g_n h^2 / 2)_x = -g sin phi h + h (phi'' y_m + phi'^2 x) - phi' h^2 u_x - friction.
//! ```
//!
//! The terms on the right: gravity along the bottom, Euler (`phi'' y_m`), centrifugal
//! (`phi'^2 x`) and the Coriolis force of the vertical velocity; the Coriolis force of `u`
//! and the Euler term `phi'' x` act in `g_n`, normal to the bottom.
//!
//! # Numerics
//!
//! Finite volumes on `cells` equal cells; an HLL flux with the face's normal acceleration
//! and the Einfeldt-type dry-bed speeds (`u +- 2 sqrt(g h)`); MUSCL reconstruction of the
//! surface level `eta = h + z` and of `u` with a generalised minmod limiter (theta = 1.3),
//! falling back to reconstructing `h` where the level's faces would be negative (a dry
//! or drying cell); strong-stability-preserving Runge-Kutta of third order (Shu-Osher) at
//! a Courant number `cfl` (0.45 by default) of the fastest face wave, or, with
//! [`SwTimeScheme::SspRk32`], the three-stage second-order SSP Runge-Kutta in steps twice
//! as long at the same Courant number per stage. The gravity along
//! the bottom is written as the slope of a pseudo-bottom `z = x tan phi` under the
//! normal gravity `g cos phi`, discretised as Audusse et al. (2004)'s hydrostatic
//! reconstruction (with a continuous pseudo-bottom the star states equal the
//! reconstructed ones and the centred source term `-g cos phi (h_{i-1/2+} + h_{i+1/2-})/2
//! (z_{i+1/2} - z_{i-1/2})` carries the well-balancing): a liquid at rest in a tilted
//! tank has a level `eta`, every slope is zero, and the flux difference cancels the
//! source to round-off. Walls are reflective: the face state mirrored (`u -> -u`) into
//! the HLL flux, whose momentum flux is the wall's force.
//!
//! # Friction (`friction`)
//!
//! The depth-averaged friction of [`crate::depth_friction`], `Lambda(omega) = lambda_d +
//! i omega lambda_m`, evaluated at the first linear sloshing frequency, for two walls:
//! the front and back walls (`Lambda(nu, b, omega)`), and the bottom, whose Stokes layer
//! under a shear-free surface is half of a channel `2h` wide (`Lambda(nu, 2h, omega)`,
//! per cell's depth, from a table; its thick-layer limit is the laminar film's `3 nu /
//! h^2`). The momentum balance becomes `(1 + lambda_m) (hu)_t = R - lambda_d h u`; the
//! damping part is applied implicitly after each Runge-Kutta step (it is stiff where the
//! bottom dries). `laminar` (default) is this; `turbulent` takes the larger of it and a
//! quadratic law `c_f |u| u` per wall (`c_f = 0.005`, a smooth wall's oscillatory
//! friction factor at the Reynolds numbers of water here, `U h / nu ~ 5e4`): rate
//! `c_f |u| (1/h + 2/b)`; `thin_layer` is the thin-layer limit, damping only (`omega
//! delta / b` of the walls, `omega delta / (2h)` of the bottom, no added mass: the
//! friction of simpler depth-averaged models, kept for comparison); `none` is inviscid. What the walls take from the liquid is a
//! force on the tank, in the moment.
//!
//! # Dispersion correction (`dispersion_correction`, off by default)
//!
//! Shallow water has no dispersion: its first mode is `k sqrt(g h)` = 3.316 rad/s for the
//! 92 mm fill against the exact linear 3.261 rad/s. The correction lowers the gravity of
//! the waves, not of the liquid: the pressure term's gravity is `alpha g cos phi`, with
//! `alpha = tanh(k h)/(k h)` (k = pi/L, 0.967 here), and the gravity it no longer carries
//! along the bottom is put back as a body force `-(1 - alpha) g sin phi h`. A liquid at
//! rest keeps its exact level surface and static moment; the first mode is at the exact
//! linear frequency (higher modes are still too fast). Energy: the inviscid corrected
//! model conserves the kinetic energy plus `alpha` times the potential energy of the
//! surface's departure from its rest level, not the physical energy; in a free wave the
//! physical energy then swings, twice per period, between its start (all potential) and
//! `alpha` of it (all kinetic): by `1 - alpha` = 3.3 % of the wave's energy, its period
//! mean 1.7 % low, with no drift (measured: 3.30 % and 0.983 over the fourth second of a
//! free 1 mm mode, against 0.0055 % and 0.9999 without the correction); under forcing the
//! tank's work is exchanged against the modified energy. The moment reported keeps the
//! physical hydrostatic pressure `g cos phi` of the corrected surface on the walls and the
//! bottom (the correction stands for a non-hydrostatic pressure the moment does not see),
//! so with it on the two moments below differ by a few percent of the dynamic moment.
//!
//! # The moment about O, two ways
//!
//! 1. What the liquid does to the walls ([`ShallowWater::moment`], `Q_fluid`): the bottom
//!    pressure `rho g_n h` with lever arm `x`, the side walls' forces (the wall fluxes)
//!    at the pressure centroid `y_b + h/3`, the bottom shear at `y_b` and the front and
//!    back walls' friction at `y_m`, times the depth `b`. The bottom's integrals use the
//!    reconstructed (piecewise linear) depth, so a tilted liquid at rest gives the exact
//!    moment of the liquid polygon's weight.
//! 2. The weight moment minus the rate of angular momentum about O (variable
//!    `moment_balance`, over each step: `(int M_g dt - Delta L) / dt`), with the
//!    hydrostatic model's angular momentum `L = rho b int (phi' (x^2 + y^2) - y u) dA`.
//!    The two agree to about 1 % of the moment in a 4 degree resonant forced roll (what
//!    is left: the depth-uniform velocity's moment against the Euler force's linear
//!    profile over the column, and the Coriolis force of `v`). The vertical velocity
//!    `v = -(y - y_b) u_x` carries angular momentum too, `rho b int x v dA`
//!    ([`ShallowWater::vertical_angular_momentum`]), whose rate the hydrostatic pressure
//!    does not transmit: with it, the balance differs from the wall moment by some 45 %
//!    of the resonant moment. That is the size of what shallow water leaves out here
//!    (the columns move up and down at the ends of a 0.9 m tank), and the reason the
//!    model's dynamic moment differs from linear potential flow's at small amplitude
//!    (fluid/tests/shallow_water.rs).
//!
//! Option `vertical_inertia` (off by default) adds that missing part to `Q_fluid`: each
//! step's mean of `-dLv/dt`, held as the moment at the step's end (half a step late).
//! With it and the dispersion correction, a 0.2 degree forced roll's moment is within
//! about 2 % of linear potential flow's (against 14 % plain).
//!
//! # Limits
//!
//! Hydrostatic: no overturning, no breaking other than bores (whose energy loss is the
//! Rankine-Hugoniot one), no splash on the roof; the liquid must stay on the bottom (a
//! roll below about 60 degrees); the surface must be single-valued in x.

use std::f64::consts::PI;

use crate::depth_friction::{first_sloshing_frequency, friction_coefficient};
use crate::error::FluidError;
use crate::liquid::{Liquid, LiquidVariable, RollKinematics};

/// Depth below which a cell counts as dry (its velocity is zero) \[m\].
pub const DRY_DEPTH: f64 = 1e-6;

/// A stage's dry cells (depth at most [`DRY_DEPTH`]): depth not below zero, no discharge.
#[inline(always)]
fn clean_dry(h: &mut [f64], q: &mut [f64]) {
    // Both values computed and one selected, so that the loop vectorises.
    for (hi, qi) in h.iter_mut().zip(q.iter_mut()) {
        let dry = *hi <= DRY_DEPTH;
        *hi = if dry { hi.max(0.0) } else { *hi };
        *qi = if dry { 0.0 } else { *qi };
    }
}
/// Theta of the generalised minmod limiter (1 is minmod, 2 the monotonised central).
const LIMITER_THETA: f64 = 1.3;
/// The quadratic friction coefficient of the `turbulent` option.
pub const TURBULENT_CF: f64 = 0.005;

/// The friction of the bottom and of the front and back walls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwFriction {
    /// Inviscid.
    None,
    /// Laminar oscillatory boundary layers (`Lambda(omega)` of the bottom and the front
    /// and back walls).
    #[default]
    Laminar,
    /// The larger of the laminar rate and the quadratic `c_f |u| (1/h + 2/b)`.
    Turbulent,
    /// The thin-layer limit of the laminar layers, damping only: `omega delta / b` for
    /// the front and back walls and `omega delta / (2 h)` for the bottom, `delta =
    /// sqrt(2 nu / omega)`, no added mass, at every depth (no film limit). A comparison
    /// option (the boundary-layer friction of simpler depth-averaged models): valid only
    /// where `delta` is small against `b / 2` and `h`, which glycerin's 21 mm layer in
    /// the 62 mm tank is not.
    ThinLayer,
}

/// The time integration of the shallow-water scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwTimeScheme {
    /// Shu and Osher's strong-stability-preserving Runge-Kutta of third order, three
    /// stages (SSP coefficient 1): steps of `cfl dx / s`.
    #[default]
    SspRk3,
    /// The optimal three-stage second-order SSP Runge-Kutta (SSP coefficient 2): each
    /// stage a forward-Euler step of half the step, so steps of `2 cfl dx / s` at the
    /// same Courant number per stage (the same positivity margin), and two thirds of
    /// the evaluations per unit time.
    SspRk32,
}

impl SwTimeScheme {
    /// The SSP coefficient: the step is this times `cfl dx / s`.
    pub fn ssp_coefficient(self) -> f64 {
        match self {
            SwTimeScheme::SspRk3 => 1.0,
            SwTimeScheme::SspRk32 => 2.0,
        }
    }
}

/// The tank, the liquid and the numerics; SI units.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShallowWaterParams {
    /// Inner length `L` \[m\].
    pub length: f64,
    /// Fill depth `h` \[m\].
    pub fill: f64,
    /// y of the bottom relative to O, negative below \[m\].
    pub bottom: f64,
    /// Out-of-plane depth `b` \[m\].
    pub depth: f64,
    /// Density \[kg/m^3\].
    pub rho: f64,
    /// Kinematic viscosity \[m^2/s\].
    pub nu: f64,
    /// Gravity \[m/s^2\].
    pub g: f64,
    /// Number of cells.
    pub cells: usize,
    /// Courant number of the SSP-RK3 step (per stage, of the forward-Euler steps the
    /// stages are made of).
    pub cfl: f64,
    /// The time integration.
    #[serde(default)]
    pub time_scheme: SwTimeScheme,
    /// Friction.
    pub friction: SwFriction,
    /// Tunes the first mode to the exact linear frequency.
    pub dispersion_correction: bool,
    /// Adds the vertical inertia's moment, `-d/dt rho b int x v dA`, to `Q_fluid` (its
    /// mean over each step; see the module's docs).
    pub vertical_inertia: bool,
}

impl Default for ShallowWaterParams {
    /// The SPHERIC Test 9 tank with its fill of water ([`slosh_spheric9::data`]), 200
    /// cells, laminar friction.
    fn default() -> Self {
        let b = slosh_spheric9::data();
        let (t, w) = (b.tank, b.water());
        Self {
            length: t.length,
            fill: b.fill,
            bottom: t.bottom(),
            depth: t.depth,
            rho: w.density,
            nu: w.kinematic_viscosity(),
            g: b.gravity,
            cells: 200,
            cfl: 0.45,
            time_scheme: SwTimeScheme::SspRk3,
            friction: SwFriction::Laminar,
            dispersion_correction: false,
            vertical_inertia: false,
        }
    }
}

impl ShallowWaterParams {
    /// Checks the settings, naming the first that is wrong (as the case file names it).
    pub fn validate(&self) -> Result<(), String> {
        let positive = [("tank.length", self.length), ("tank.fill", self.fill), ("tank.depth", self.depth), ("liquid.density", self.rho), ("gravity", self.g)];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("`{name}` = {v} must be positive"));
            }
        }
        if !(self.nu.is_finite() && self.nu >= 0.0) {
            return Err(format!("`liquid.dynamic_viscosity`: the kinematic viscosity {} must not be negative", self.nu));
        }
        if !self.bottom.is_finite() {
            return Err(format!("`tank.axis_height` = {} must be finite", -self.bottom));
        }
        if !(4..=100_000).contains(&self.cells) {
            return Err(format!("`cells` = {} must be between 4 and 100000", self.cells));
        }
        if !(self.cfl.is_finite() && self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(format!("`cfl` = {} must be in (0, 1] (0.45 keeps the MUSCL scheme positive)", self.cfl));
        }
        Ok(())
    }

    /// `alpha = tanh(k h) / (k h)` of the dispersion correction (1 without it).
    pub fn alpha(&self) -> f64 {
        if self.dispersion_correction {
            let kh = PI / self.length * self.fill;
            kh.tanh() / kh
        } else {
            1.0
        }
    }
}

/// Friction rates of one cell: the damping rates [1/s] and added-mass fractions of the
/// bottom and of the front and back walls.
#[derive(Clone, Copy, Debug, Default)]
struct Rates {
    damp_bottom: f64,
    damp_walls: f64,
    mass: f64,
    mass_bottom: f64,
}

/// The reconstruction and fluxes of one evaluation, kept for the moment.
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// Velocity, level and depth with a ghost cell at each wall (`n + 2`): the wall's
    /// ghost mirrors the level and the depth and reverses the velocity.
    u: Vec<f64>,
    eta: Vec<f64>,
    hg: Vec<f64>,
    /// Depth difference across each cell (slope times dx) \[m\].
    dh: Vec<f64>,
    /// Velocity difference across each cell \[m/s\].
    du: Vec<f64>,
    /// The reconstructed depths and velocities at each cell's left and right faces.
    h_left: Vec<f64>,
    h_right: Vec<f64>,
    u_left: Vec<f64>,
    u_right: Vec<f64>,
    /// The largest wave speed of each face.
    speed: Vec<f64>,
    /// Mass and momentum flux at faces 0..=n.
    fh: Vec<f64>,
    fm: Vec<f64>,
    /// Depths at the walls (left, right).
    wall_h: [f64; 2],
    /// Momentum rate (after the added-mass division).
    rhs_hu: Vec<f64>,
    rhs_h: Vec<f64>,
    max_speed: f64,
}

/// The shallow-water liquid's numerics and state.
#[derive(Clone, Debug)]
pub struct ShallowWater {
    params: ShallowWaterParams,
    dx: f64,
    x: Vec<f64>,
    alpha: f64,
    /// Front/back wall coefficients (lambda_d, lambda_m).
    walls: (f64, f64),
    /// Bottom coefficients against ln h: (ln h_0, d ln h, [(lambda_d, lambda_m)]).
    bottom_table: (f64, f64, Vec<(f64, f64)>),
    h: Vec<f64>,
    hu: Vec<f64>,
    rates: Vec<Rates>,
    /// `1 +` the added-mass fraction of each cell (the divisor of the momentum rate).
    mass_divisor: Vec<f64>,
    /// Whether `rates` are of the current state.
    rates_current: bool,
    /// The roll (as bits) under which the scratch was last evaluated by
    /// [`Self::refresh`] of the current state; `None` after any other evaluation or a
    /// change of state.
    refreshed_at: Option<[u64; 3]>,
    /// Face positions, 0..=n \[m\].
    xf: Vec<f64>,
    s: Scratch,
    /// Runge-Kutta stage buffers.
    stage: Vec<f64>,
    /// Right-hand-side evaluations since the model was made.
    evaluations: u64,
}

/// The limited difference of the neighbours' differences `a` (left) and `b` (right).
/// Written without a branch (both values computed, one selected) so that loops over
/// cells vectorise.
#[inline(always)]
fn limit(a: f64, b: f64) -> f64 {
    let m = (LIMITER_THETA * a.abs()).min(0.5 * (a + b).abs()).min(LIMITER_THETA * b.abs());
    if a * b <= 0.0 {
        0.0
    } else {
        m.copysign(a)
    }
}

/// HLL flux of shallow water with gravity `g` between (hl, ul) and (hr, ur); returns the
/// mass and momentum fluxes and the largest wave speed.
#[inline(always)]
fn hll(g: f64, hl: f64, ul: f64, hr: f64, ur: f64) -> (f64, f64, f64) {
    if hl <= DRY_DEPTH && hr <= DRY_DEPTH {
        return (0.0, 0.0, 0.0);
    }
    let (cl, cr) = ((g * hl).sqrt(), (g * hr).sqrt());
    let (sl, sr) = if hl <= DRY_DEPTH {
        (ur - 2.0 * cr, ur + cr)
    } else if hr <= DRY_DEPTH {
        (ul - cl, ul + 2.0 * cl)
    } else {
        ((ul - cl).min(ur - cr), (ul + cl).max(ur + cr))
    };
    let (ql, qr) = (hl * ul, hr * ur);
    let (ml, mr) = (ql * ul + 0.5 * g * hl * hl, qr * ur + 0.5 * g * hr * hr);
    let speed = sl.abs().max(sr.abs());
    if sl >= 0.0 {
        (ql, ml, speed)
    } else if sr <= 0.0 {
        (qr, mr, speed)
    } else {
        let d = 1.0 / (sr - sl);
        ((sr * ql - sl * qr + sl * sr * (hr - hl)) * d, (sr * ml - sl * mr + sl * sr * (qr - ql)) * d, speed)
    }
}

/// [`hll`] without branches (every case computed, the right one selected: the same
/// operations, so the same values), for the vectorised loop over the inner faces.
#[inline(always)]
fn hll_select(g: f64, hl: f64, ul: f64, hr: f64, ur: f64) -> (f64, f64, f64) {
    let (dry_l, dry_r) = (hl <= DRY_DEPTH, hr <= DRY_DEPTH);
    let (cl, cr) = ((g * hl).sqrt(), (g * hr).sqrt());
    let (wet_sl, wet_sr) = ((ul - cl).min(ur - cr), (ul + cl).max(ur + cr));
    let sl = if dry_l { ur - 2.0 * cr } else if dry_r { ul - cl } else { wet_sl };
    let sr = if dry_l { ur + cr } else if dry_r { ul + 2.0 * cl } else { wet_sr };
    let (ql, qr) = (hl * ul, hr * ur);
    let (ml, mr) = (ql * ul + 0.5 * g * hl * hl, qr * ur + 0.5 * g * hr * hr);
    let speed = sl.abs().max(sr.abs());
    let d = 1.0 / (sr - sl);
    let (sh, sm) = ((sr * ql - sl * qr + sl * sr * (hr - hl)) * d, (sr * ml - sl * mr + sl * sr * (qr - ql)) * d);
    let fh = if sl >= 0.0 { ql } else if sr <= 0.0 { qr } else { sh };
    let fm = if sl >= 0.0 { ml } else if sr <= 0.0 { mr } else { sm };
    if dry_l && dry_r {
        (0.0, 0.0, 0.0)
    } else {
        (fh, fm, speed)
    }
}

impl ShallowWater {
    /// The liquid level and at rest in the level tank, or an error naming the bad setting.
    pub fn new(params: ShallowWaterParams) -> Result<Self, String> {
        params.validate()?;
        let n = params.cells;
        let dx = params.length / n as f64;
        let x: Vec<f64> = (0..n).map(|i| -0.5 * params.length + (i as f64 + 0.5) * dx).collect();
        let omega = first_sloshing_frequency(params.g, params.length, params.fill);
        let viscous = params.friction != SwFriction::None && params.nu > 0.0;
        let thin = params.friction == SwFriction::ThinLayer;
        // The thin layers' damping rate per unit of `1/gap`: omega delta.
        let omega_delta = (2.0 * params.nu * omega).sqrt();
        let walls = if !viscous {
            (0.0, 0.0)
        } else if thin {
            (omega_delta / params.depth, 0.0)
        } else {
            let l = friction_coefficient(params.nu, params.depth, omega);
            (l.re, l.im / omega)
        };
        let (h0, dl, m) = ((1e-7f64).ln(), 0.02, 1200); // 1e-7 m .. 2.6e3 m
        let table = (0..m)
            .map(|k| {
                if !viscous {
                    return (0.0, 0.0);
                }
                let h = (h0 + dl * k as f64).exp();
                if thin {
                    return (omega_delta / (2.0 * h), 0.0);
                }
                let l = friction_coefficient(params.nu, 2.0 * h, omega);
                (l.re, l.im / omega)
            })
            .collect();
        let mut sw = Self {
            params,
            dx,
            x,
            alpha: params.alpha(),
            walls,
            bottom_table: (h0, dl, table),
            h: vec![params.fill; n],
            hu: vec![0.0; n],
            rates: vec![Rates::default(); n],
            mass_divisor: vec![1.0; n],
            rates_current: false,
            refreshed_at: None,
            xf: (0..=n).map(|j| -0.5 * params.length + j as f64 * dx).collect(),
            s: Scratch::default(),
            stage: Vec::new(),
            evaluations: 0,
        };
        let s = &mut sw.s;
        for v in [&mut s.dh, &mut s.du, &mut s.h_left, &mut s.h_right, &mut s.u_left, &mut s.u_right, &mut s.rhs_h, &mut s.rhs_hu] {
            *v = vec![0.0; n];
        }
        for v in [&mut s.u, &mut s.eta, &mut s.hg] {
            *v = vec![0.0; n + 2];
        }
        for v in [&mut s.fh, &mut s.fm, &mut s.speed] {
            *v = vec![0.0; n + 1];
        }
        Ok(sw)
    }

    /// The settings.
    pub fn params(&self) -> &ShallowWaterParams {
        &self.params
    }
    /// Cell centres \[m\].
    pub fn centres(&self) -> &[f64] {
        &self.x
    }
    /// Cell width \[m\].
    pub fn dx(&self) -> f64 {
        self.dx
    }
    /// Depths \[m\].
    pub fn depths(&self) -> &[f64] {
        &self.h
    }
    /// Discharges `h u` \[m^2/s\].
    pub fn discharges(&self) -> &[f64] {
        &self.hu
    }
    /// The front/back walls' `(lambda_d, lambda_m)` (zero without friction).
    pub fn wall_coefficients(&self) -> (f64, f64) {
        self.walls
    }
    /// The first mode's frequency of the scheme's equations, `k sqrt(alpha g h)` [rad/s].
    pub fn first_mode_frequency(&self) -> f64 {
        PI / self.params.length * (self.alpha * self.params.g * self.params.fill).sqrt()
    }

    /// The right-hand-side evaluations made since the model was made (three per SSP-RK3
    /// step, one per [`Self::refresh`] that is not of the state and roll of the last one,
    /// one per [`Self::stable_step`]).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// The state changed: the friction rates and the last refresh are no longer of it.
    fn state_changed(&mut self) {
        self.rates_current = false;
        self.refreshed_at = None;
    }

    /// Replaces the state (depths clipped at zero, dry cells at rest).
    pub fn set_state(&mut self, h: &[f64], hu: &[f64]) -> Result<(), String> {
        if h.len() != self.h.len() || hu.len() != self.hu.len() {
            return Err(format!("a state of {} and {} cells for a model of {}", h.len(), hu.len(), self.h.len()));
        }
        for i in 0..h.len() {
            self.h[i] = h[i].max(0.0);
            self.hu[i] = if self.h[i] > DRY_DEPTH { hu[i] } else { 0.0 };
        }
        self.state_changed();
        Ok(())
    }

    /// Puts the liquid at rest with its surface level in the world at roll `phi`, keeping
    /// the volume `L h` (the cell averages of the exact liquid polygon's depth).
    pub fn rest_at(&mut self, phi: f64) {
        let (t, dx, h0) = (phi.tan(), self.dx, self.params.fill);
        // Mean over [a, b] of max(0, c - x t).
        let mean = |c: f64, a: f64, b: f64| -> f64 {
            let (fa, fb) = (c - a * t, c - b * t);
            if fa >= 0.0 && fb >= 0.0 {
                0.5 * (fa + fb)
            } else if fa <= 0.0 && fb <= 0.0 {
                0.0
            } else {
                let p = fa.max(fb);
                0.5 * p * (p / (fa - fb).abs())
            }
        };
        let total = |c: f64, x: &[f64]| x.iter().map(|&xi| mean(c, xi - 0.5 * dx, xi + 0.5 * dx)).sum::<f64>() * dx;
        let target = h0 * self.params.length;
        let c = if h0 - 0.5 * self.params.length * t.abs() >= 0.0 {
            h0
        } else {
            let (mut lo, mut hi) = (0.0, h0 + self.params.length * t.abs());
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if total(m, &self.x) < target {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            0.5 * (lo + hi)
        };
        for (i, &xi) in self.x.iter().enumerate() {
            self.h[i] = mean(c, xi - 0.5 * dx, xi + 0.5 * dx);
            self.hu[i] = 0.0;
        }
        self.state_changed();
    }

    #[inline(always)]
    fn bottom_coefficients(&self, h: f64) -> (f64, f64) {
        let (h0, dl, tab) = (&self.bottom_table.0, self.bottom_table.1, &self.bottom_table.2);
        if tab[0].0 == 0.0 {
            return (0.0, 0.0);
        }
        let s = ((h.max(1e-12)).ln() - h0) / dl;
        if s <= 0.0 {
            // The laminar film: 3 nu / h^2, added mass 1/5 (none in the thin-layer limit).
            let mass = if self.params.friction == SwFriction::ThinLayer { 0.0 } else { 0.2 };
            return (3.0 * self.params.nu / (h * h).max(1e-24), mass);
        }
        let k = (s as usize).min(tab.len() - 2);
        let f = (s - k as f64).min(1.0);
        let (a, b) = (tab[k], tab[k + 1]);
        (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
    }

    /// The friction rates of every cell for the current state.
    #[inline(always)]
    fn update_rates(&mut self) {
        if self.params.friction == SwFriction::None || self.rates_current {
            return;
        }
        self.rates_current = true;
        let b = self.params.depth;
        for i in 0..self.h.len() {
            let h = self.h[i];
            let (db, mb) = self.bottom_coefficients(h);
            let (mut dbot, mut dwal) = (db, self.walls.0);
            if self.params.friction == SwFriction::Turbulent && h > DRY_DEPTH {
                let u = (self.hu[i] / h).abs();
                dbot = dbot.max(TURBULENT_CF * u / h);
                dwal = dwal.max(2.0 * TURBULENT_CF * u / b);
            }
            self.rates[i] = Rates { damp_bottom: dbot, damp_walls: dwal, mass: mb + self.walls.1, mass_bottom: mb };
            self.mass_divisor[i] = 1.0 + self.rates[i].mass;
        }
    }

    /// Evaluates the rates of `(h, hu)` under the roll `kin` into the scratch.
    ///
    /// Loops over cells and faces in arrays without branches (ghost cells at the walls,
    /// both sides of every choice computed and one selected) so that they vectorise; the
    /// wall faces are done apart with [`hll`].
    #[inline(always)]
    fn evaluate(&mut self, h: &[f64], hu: &[f64], kin: [f64; 3]) {
        self.evaluations += 1;
        self.refreshed_at = None;
        let n = h.len();
        let p = self.params;
        let (phi, w, a) = (kin[0], kin[1], kin[2]);
        let (c, sn) = (phi.cos(), phi.sin());
        let t = sn / c;
        let gflux = self.alpha * p.g * c;
        let (dx, yb) = (self.dx, p.bottom);
        let s = &mut self.s;
        let (h, hu, x) = (&h[..n], &hu[..n], &self.x[..n]);
        {
            let (ug, eg, hg) = (&mut s.u[..n + 2], &mut s.eta[..n + 2], &mut s.hg[..n + 2]);
            for i in 0..n {
                ug[i + 1] = if h[i] > DRY_DEPTH { hu[i] / h[i] } else { 0.0 };
                eg[i + 1] = h[i] + x[i] * t;
                hg[i + 1] = h[i];
            }
            // Walls: the level and the depth mirrored, the velocity reversed.
            (eg[0], eg[n + 1], hg[0], hg[n + 1]) = (eg[1], eg[n], hg[1], hg[n]);
            (ug[0], ug[n + 1]) = (-ug[1], -ug[n]);
        }
        {
            let (ug, eg, hg) = (&s.u[..n + 2], &s.eta[..n + 2], &s.hg[..n + 2]);
            let (dhs, dus) = (&mut s.dh[..n], &mut s.du[..n]);
            let (hl, hr, ul, ur) = (&mut s.h_left[..n], &mut s.h_right[..n], &mut s.u_left[..n], &mut s.u_right[..n]);
            for i in 0..n {
                let de = limit(eg[i + 1] - eg[i], eg[i + 2] - eg[i + 1]);
                let level = de - dx * t;
                let depth = limit(hg[i + 1] - hg[i], hg[i + 2] - hg[i + 1]);
                // Reconstructing the level would make a face's depth negative: the depth.
                let dh = if h[i] - 0.5 * level.abs() < 0.0 { depth } else { level };
                let du = limit(ug[i + 1] - ug[i], ug[i + 2] - ug[i + 1]);
                dhs[i] = dh;
                dus[i] = du;
                let (hm, hp) = ((h[i] - 0.5 * dh).max(0.0), (h[i] + 0.5 * dh).max(0.0));
                hl[i] = hm;
                hr[i] = hp;
                ul[i] = if hm > DRY_DEPTH { ug[i + 1] - 0.5 * du } else { 0.0 };
                ur[i] = if hp > DRY_DEPTH { ug[i + 1] + 0.5 * du } else { 0.0 };
            }
        }
        let gface = |xf: f64, hl: f64, hr: f64, ul: f64, ur: f64| -> f64 {
            let g = gflux + a * xf - w * w * (yb + 0.25 * (hl + hr)) + w * (ul + ur);
            g.max(1e-3 * p.g)
        };
        {
            let (hl, hr, ul, ur) = (&s.h_left[..n], &s.h_right[..n], &s.u_left[..n], &s.u_right[..n]);
            let (xf, fh, fm, speed) = (&self.xf[..n + 1], &mut s.fh[..n + 1], &mut s.fm[..n + 1], &mut s.speed[..n + 1]);
            // The inner faces: the right side of cell j - 1 against the left of cell j.
            for j in 1..n {
                let (h0, u0, h1, u1) = (hr[j - 1], ur[j - 1], hl[j], ul[j]);
                let (f, m, sp) = hll_select(gface(xf[j], h0, h1, u0, u1), h0, u0, h1, u1);
                fh[j] = f;
                fm[j] = m;
                speed[j] = sp;
            }
            // The walls: the face state mirrored, no mass flux.
            let (h0, u0) = (hl[0], ul[0]);
            let (_, m, sp) = hll(gface(xf[0], h0, h0, -u0, u0), h0, -u0, h0, u0);
            (fh[0], fm[0], speed[0]) = (0.0, m, sp);
            let (h1, u1) = (hr[n - 1], ur[n - 1]);
            let (_, m, sp) = hll(gface(xf[n], h1, h1, u1, -u1), h1, u1, h1, -u1);
            (fh[n], fm[n], speed[n]) = (0.0, m, sp);
            s.wall_h = [h0, h1];
            // The largest speed (exact in any order), four lanes.
            let mut lanes = [0.0f64; 4];
            let mut chunks = speed.chunks_exact(4);
            for q in &mut chunks {
                for k in 0..4 {
                    lanes[k] = lanes[k].max(q[k]);
                }
            }
            let rest = chunks.remainder().iter().fold(0.0f64, |m, &v| m.max(v));
            s.max_speed = lanes.iter().fold(rest, |m, &v| m.max(v));
        }
        let extra = (1.0 - self.alpha) * p.g * sn;
        let (hl, hr, dus) = (&s.h_left[..n], &s.h_right[..n], &s.du[..n]);
        let (fh, fm, md) = (&s.fh[..n + 1], &s.fm[..n + 1], &self.mass_divisor[..n]);
        let (rh, rq) = (&mut s.rhs_h[..n], &mut s.rhs_hu[..n]);
        for i in 0..n {
            let hi = h[i];
            let ux = dus[i] / dx;
            let src = -gflux * 0.5 * (hl[i] + hr[i]) * t + hi * (a * (yb + 0.5 * hi) + w * w * x[i]) - extra * hi - w * hi * hi * ux;
            rh[i] = -(fh[i + 1] - fh[i]) / dx;
            let r = -(fm[i + 1] - fm[i]) / dx + src;
            rq[i] = r / md[i];
        }
    }

    /// The largest stable step for the current state [s].
    pub fn stable_step(&mut self, kin: [f64; 3]) -> f64 {
        let (h, hu) = (std::mem::take(&mut self.h), std::mem::take(&mut self.hu));
        self.evaluate(&h, &hu, kin);
        self.h = h;
        self.hu = hu;
        self.courant() * self.dx / self.s.max_speed.max(1e-9)
    }

    /// The Courant number of a whole step: `cfl` times the scheme's SSP coefficient.
    fn courant(&self) -> f64 {
        match self.params.time_scheme {
            SwTimeScheme::SspRk3 => self.params.cfl,
            SwTimeScheme::SspRk32 => 2.0 * self.params.cfl,
        }
    }

    /// A Runge-Kutta step's end: the new state's dry cells cleaned, the implicit friction
    /// of the step's start rates over `dt`, the stage scratch `b` handed back.
    #[inline(always)]
    fn end_step(&mut self, dt: f64, b: Vec<f64>) {
        clean_dry(&mut self.h, &mut self.hu);
        if self.params.friction != SwFriction::None {
            for (qi, r) in self.hu.iter_mut().zip(&self.rates) {
                *qi /= 1.0 + dt * (r.damp_bottom + r.damp_walls);
            }
        }
        self.stage = b;
        self.state_changed();
    }

    /// One SSP-RK3 step of `dt` from roll `kin(0)` to `kin(dt)`, then the implicit
    /// friction; the scratch must hold the rates of the current state under `kin(0)`
    /// (the friction rates are those of the step's start).
    #[inline(always)]
    fn rk3(&mut self, dt: f64, kin: impl Fn(f64) -> [f64; 3]) {
        let n = self.h.len();
        let mut b = std::mem::take(&mut self.stage);
        let [h0, q0, h1, q1, h2, q2] = stages(&mut b, &self.h, &self.hu);
        // Every slice cut to n cells so that the loops carry no bounds checks and vectorise.
        let (h0, q0, h1, q1, h2, q2) = (&h0[..n], &q0[..n], &mut h1[..n], &mut q1[..n], &mut h2[..n], &mut q2[..n]);
        {
            let (rh, rq) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n]);
            for i in 0..n {
                h1[i] = h0[i] + dt * rh[i];
                q1[i] = q0[i] + dt * rq[i];
            }
        }
        clean_dry(h1, q1);
        self.evaluate(h1, q1, kin(dt));
        {
            let (rh, rq) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n]);
            for i in 0..n {
                h2[i] = 0.75 * h0[i] + 0.25 * (h1[i] + dt * rh[i]);
                q2[i] = 0.75 * q0[i] + 0.25 * (q1[i] + dt * rq[i]);
            }
        }
        clean_dry(h2, q2);
        self.evaluate(h2, q2, kin(0.5 * dt));
        {
            let (rh, rq, hn, qn) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n], &mut self.h[..n], &mut self.hu[..n]);
            for i in 0..n {
                hn[i] = (h0[i] + 2.0 * (h2[i] + dt * rh[i])) / 3.0;
                qn[i] = (q0[i] + 2.0 * (q2[i] + dt * rq[i])) / 3.0;
            }
        }
        self.end_step(dt, b);
    }

    /// One SSP-RK(3,2) step of `dt` (three forward-Euler stages of `dt / 2`, the last
    /// averaged with the start), then the implicit friction; the scratch as for
    /// [`Self::rk3`].
    #[inline(always)]
    fn rk32(&mut self, dt: f64, kin: impl Fn(f64) -> [f64; 3]) {
        let n = self.h.len();
        let half = 0.5 * dt;
        let mut b = std::mem::take(&mut self.stage);
        let [h0, q0, h1, q1, h2, q2] = stages(&mut b, &self.h, &self.hu);
        let (h0, q0, h1, q1, h2, q2) = (&h0[..n], &q0[..n], &mut h1[..n], &mut q1[..n], &mut h2[..n], &mut q2[..n]);
        {
            let (rh, rq) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n]);
            for i in 0..n {
                h1[i] = h0[i] + half * rh[i];
                q1[i] = q0[i] + half * rq[i];
            }
        }
        clean_dry(h1, q1);
        self.evaluate(h1, q1, kin(half));
        {
            let (rh, rq) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n]);
            for i in 0..n {
                h2[i] = h1[i] + half * rh[i];
                q2[i] = q1[i] + half * rq[i];
            }
        }
        clean_dry(h2, q2);
        self.evaluate(h2, q2, kin(dt));
        {
            let (rh, rq, hn, qn) = (&self.s.rhs_h[..n], &self.s.rhs_hu[..n], &mut self.h[..n], &mut self.hu[..n]);
            for i in 0..n {
                hn[i] = (h0[i] + 2.0 * (h2[i] + half * rh[i])) / 3.0;
                qn[i] = (q0[i] + 2.0 * (q2[i] + half * rq[i])) / 3.0;
            }
        }
        self.end_step(dt, b);
    }

    /// Advances by `dt` under the roll `kin(tau)` (tau from 0 to `dt`) in SSP-RK3 steps at
    /// the Courant number; returns the number of steps. `on_step(model, tau)` is called
    /// after each step with the scratch evaluated at the new state under `kin(tau)`.
    /// `fresh`: the last evaluation ([`Self::refresh`]) was of the current state under
    /// `kin(0)`.
    #[inline(always)]
    pub fn advance(&mut self, dt: f64, kin: impl Fn(f64) -> [f64; 3], fresh: bool, mut on_step: impl FnMut(&Self, f64)) -> usize {
        let mut tau = 0.0;
        let mut steps = 0;
        let mut fresh = fresh;
        while tau < dt * (1.0 - 1e-12) {
            if !fresh {
                self.refresh(kin(tau));
            }
            let limit = self.courant() * self.dx / self.s.max_speed.max(1e-9);
            let remaining = dt - tau;
            let mut step = limit.min(remaining);
            // Avoid a sliver at the end.
            if remaining > step && remaining < 1.5 * step {
                step = 0.5 * remaining;
            }
            let t0 = tau;
            match self.params.time_scheme {
                SwTimeScheme::SspRk3 => self.rk3(step, #[inline(always)] |s| kin(t0 + s)),
                SwTimeScheme::SspRk32 => self.rk32(step, #[inline(always)] |s| kin(t0 + s)),
            }
            tau = if remaining <= step { dt } else { tau + step };
            self.refresh(kin(tau));
            fresh = true;
            steps += 1;
            on_step(self, tau);
        }
        steps
    }

    /// Evaluates the scratch at the current state under `kin` (for [`Self::moment`]).
    /// A refresh of the state and the roll (bit for bit) of the last refresh, with no
    /// step or other evaluation between, finds the scratch already evaluated.
    #[inline(always)]
    pub fn refresh(&mut self, kin: [f64; 3]) {
        let bits = kin.map(f64::to_bits);
        if self.refreshed_at == Some(bits) {
            return;
        }
        self.update_rates();
        let (h, hu) = (std::mem::take(&mut self.h), std::mem::take(&mut self.hu));
        self.evaluate(&h, &hu, kin);
        self.h = h;
        self.hu = hu;
        self.refreshed_at = Some(bits);
    }


    /// The liquid's moment on the tank about O, full depth \[N m\]: bottom pressure, side
    /// walls, bottom shear and front/back wall friction, for the state and the roll `kin`
    /// of the last evaluation ([`Self::refresh`] or a step).
    #[inline(always)]
    pub fn moment(&self, kin: [f64; 3]) -> f64 {
        let p = &self.params;
        let (phi, w, a) = (kin[0], kin[1], kin[2]);
        let gn = p.g * phi.cos();
        let (dx, yb, s) = (self.dx, p.bottom, &self.s);
        let (mut m1, mut m2, mut m3, mut shear) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..self.h.len() {
            let (x, h, dh) = (self.x[i], self.h[i], s.dh[i]);
            m1 += x * h + dh * dx / 12.0;
            m2 += x * x * h + h * dx * dx / 12.0 + x * dh * dx / 6.0;
            m3 += x * (2.0 * w * self.hu[i] - 0.5 * w * w * h * h);
            if p.friction != SwFriction::None {
                let r = &self.rates[i];
                let acc = s.rhs_hu[i]; // h a, after the added mass
                let fb = r.damp_bottom * self.hu[i];
                let fw = r.damp_walls * self.hu[i];
                // The added-mass parts in proportion to the walls' shares.
                let (mb, mw) = (r.mass_bottom, r.mass - r.mass_bottom);
                shear += -yb * (fb + mb * acc) - (yb + 0.5 * h) * (fw + mw * acc);
            }
        }
        let bottom = -((gn - w * w * yb) * m1 + a * m2 + m3) * dx;
        // Wall forces: the momentum flux, with the physical gravity restored.
        let restore = (1.0 - self.alpha) * gn * 0.5;
        let (hl, hr) = (s.wall_h[0], s.wall_h[1]);
        let fl = s.fm[0] + restore * hl * hl;
        let fr = s.fm[self.h.len()] + restore * hr * hr;
        let walls = -(yb + hr / 3.0) * fr + (yb + hl / 3.0) * fl;
        p.rho * p.depth * (bottom + walls + shear * dx)
    }

    /// The moment of the liquid's weight about O at roll `phi` \[N m\] (the reconstructed
    /// depths of the last evaluation).
    #[inline(always)]
    pub fn weight_moment(&self, phi: f64) -> f64 {
        let p = &self.params;
        let (dx, yb) = (self.dx, p.bottom);
        let (mut xh, mut hh, mut h1) = (0.0, 0.0, 0.0);
        for i in 0..self.h.len() {
            let (x, h, dh) = (self.x[i], self.h[i], self.s.dh[i]);
            xh += x * h + dh * dx / 12.0;
            hh += h * h + dh * dh / 12.0;
            h1 += h;
        }
        p.rho * p.g * p.depth * dx * (-phi.cos() * xh + phi.sin() * (yb * h1 + 0.5 * hh))
    }

    /// The liquid's angular momentum about O at roll rate `w`, of the rotation and the
    /// horizontal velocity (the vertical velocity's part is
    /// [`Self::vertical_angular_momentum`]) \[kg m^2/s\].
    #[inline(always)]
    pub fn angular_momentum(&self, w: f64) -> f64 {
        let p = &self.params;
        let (dx, yb) = (self.dx, p.bottom);
        let mut l = 0.0;
        for i in 0..self.h.len() {
            let (x, h, dh) = (self.x[i], self.h[i], self.s.dh[i]);
            let ys = yb + h;
            let r2 = x * x * h + h * dx * dx / 12.0 + x * dh * dx / 6.0 + (ys.powi(3) - yb.powi(3)) / 3.0;
            l += w * r2 - self.hu[i] * (yb + 0.5 * h);
        }
        p.rho * p.depth * dx * l
    }

    /// The part of [`Self::angular_momentum`] carried by the vertical velocity, `rho b int x v
    /// dA` \[kg m^2/s\]: the hydrostatic pressure does not see its rate.
    #[inline(always)]
    pub fn vertical_angular_momentum(&self) -> f64 {
        let p = &self.params;
        let dx = self.dx;
        let l: f64 = (0..self.h.len()).map(|i| -0.5 * self.x[i] * self.h[i] * self.h[i] * self.s.du[i] / dx).sum();
        p.rho * p.depth * dx * l
    }

    /// The liquid's mechanical energy in the inertial frame (kinetic of the horizontal and
    /// rotational motion, potential of the world height) \[J\].
    pub fn energy(&self, phi: f64, w: f64) -> f64 {
        let p = &self.params;
        let (dx, yb) = (self.dx, p.bottom);
        let mut e = 0.0;
        for i in 0..self.h.len() {
            let (x, h, q) = (self.x[i], self.h[i], self.hu[i]);
            let ys = yb + h;
            let u = if h > DRY_DEPTH { q / h } else { 0.0 };
            let r2 = x * x * h + h * dx * dx / 12.0 + (ys.powi(3) - yb.powi(3)) / 3.0;
            let kin = 0.5 * (q * u - 2.0 * w * q * (yb + 0.5 * h) + w * w * r2);
            let pot = p.g * (phi.sin() * x * h + phi.cos() * (yb * h + 0.5 * h * h));
            e += kin + pot;
        }
        p.rho * p.depth * dx * e
    }

    /// The liquid's mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.params.rho * self.params.depth * self.dx * self.h.iter().sum::<f64>()
    }
}

/// The shallow-water liquid as a [`Liquid`]: the moment at the communication point, the
/// right-wall elevation, the work of the moment on the roll, the energy, the angular
/// momentum and the moment by the angular-momentum balance (see the module's docs).
#[derive(Clone, Debug)]
pub struct ShallowWaterLiquid {
    model: ShallowWater,
    state: ShallowWaterState,
    /// The model's right-hand-side evaluations in the last step (a diagnostic, not part
    /// of the saved state).
    step_evaluations: u64,
}

/// The saved state of a [`ShallowWaterLiquid`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShallowWaterState {
    t: f64,
    h: Vec<f64>,
    hu: Vec<f64>,
    kinematics: [f64; 3],
    q: f64,
    work: f64,
    impulse: f64,
    weight_impulse: f64,
    angular_momentum: f64,
    balance: f64,
    step_mean: f64,
    substeps: f64,
    vertical_momentum: f64,
}

const SW_VARIABLES: [LiquidVariable; 10] = [
    LiquidVariable::output("eta_right", "m", "free-surface elevation above the fill at the right wall, tank frame"),
    LiquidVariable::interface_output(slosh_coupler::interface::WORK_FLUID, "work of Q_fluid on the roll, with the model's inputs"),
    LiquidVariable::output("energy", "J", "the liquid's mechanical energy, inertial frame"),
    LiquidVariable::local("angular_momentum", "kg.m2/s", "the liquid's angular momentum about O"),
    LiquidVariable::output("moment_balance", "N.m", "weight moment minus the rate of angular momentum, mean over the last step"),
    LiquidVariable::local("moment_mean", "N.m", "Q_fluid (walls), mean over the last step"),
    LiquidVariable::local("min_depth", "m", "the smallest depth"),
    LiquidVariable::local("substeps", "", "SSP-RK3 steps in the last step"),
    LiquidVariable::local("mass", "kg", "the liquid's mass, full depth"),
    LiquidVariable::local("evaluations", "", "right-hand-side evaluations of the scheme in the last step"),
];

impl ShallowWaterLiquid {
    /// The liquid of `params`, level and at rest until initialised.
    pub fn new(params: ShallowWaterParams) -> Result<Self, FluidError> {
        let model = ShallowWater::new(params).map_err(|e| FluidError::Invalid(format!("fluid: {e}")))?;
        let state = ShallowWaterState {
            t: 0.0,
            h: model.depths().to_vec(),
            hu: model.discharges().to_vec(),
            kinematics: [0.0; 3],
            q: 0.0,
            work: 0.0,
            impulse: 0.0,
            weight_impulse: 0.0,
            angular_momentum: 0.0,
            balance: 0.0,
            step_mean: 0.0,
            substeps: 0.0,
            vertical_momentum: 0.0,
        };
        Ok(Self { model, state, step_evaluations: 0 })
    }

    /// The numerics and the state.
    pub fn model(&self) -> &ShallowWater {
        &self.model
    }
    /// The numerics, mutable (to set an initial state before a test drives the model).
    pub fn model_mut(&mut self) -> &mut ShallowWater {
        &mut self.model
    }

    fn sync(&mut self) {
        self.state.h.copy_from_slice(self.model.depths());
        self.state.hu.copy_from_slice(self.model.discharges());
    }

    /// Starts from the model's current depths and discharges (instead of at rest) at
    /// `t0` under `kinematics`.
    pub fn initialize_from_state(&mut self, t0: f64, kinematics: [f64; 3]) {
        self.model.refresh(kinematics);
        self.state.t = t0;
        self.state.kinematics = kinematics;
        self.state.q = self.model.moment(kinematics);
        self.state.work = 0.0;
        self.state.impulse = 0.0;
        self.state.weight_impulse = 0.0;
        self.state.angular_momentum = self.model.angular_momentum(kinematics[1]);
        self.state.balance = self.state.q;
        self.state.step_mean = self.state.q;
        self.state.vertical_momentum = self.model.vertical_angular_momentum();
        self.sync();
    }
}

impl ShallowWaterLiquid {
    /// [`Liquid::advance`] compiled for AVX2, with the whole step inlined: four lanes
    /// where the portable build has two, the same operations in the same order (no fused
    /// multiply-add), so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn advance_avx2(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        self.advance_body(t, dt, kinematics)
    }

    /// [`Liquid::advance`] compiled for AVX-512 (F, VL, DQ), the whole step inlined:
    /// eight lanes, the same operations in the same order (no fused multiply-add), so the
    /// same bits as the portable step.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2")]
    unsafe fn advance_avx512(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        self.advance_body(t, dt, kinematics)
    }

    /// The coupling step of [`Liquid::advance`].
    #[inline(always)]
    fn advance_body(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        if dt <= 0.0 {
            return Ok(());
        }
        let evaluations0 = self.model.evaluations();
        let (q0, w0) = (self.state.q, kinematics.value[1]);
        let l0 = self.state.angular_momentum;
        let (mut impulse, mut work, mut wimp) = (0.0, 0.0, 0.0);
        let (mut last_tau, mut last_q, mut last_w) = (0.0, q0, w0);
        let mut last_g = {
            self.model.refresh(kinematics.value);
            self.model.weight_moment(kinematics.value[0])
        };
        let steps = self.model.advance(
            dt,
            #[inline(always)] |tau| kinematics.at(tau),
            true,
            #[inline(always)] |m, tau| {
                let k = kinematics.at(tau);
                let (q, g) = (m.moment(k), m.weight_moment(k[0]));
                let h = tau - last_tau;
                impulse += 0.5 * h * (last_q + q);
                work += 0.5 * h * (last_q * last_w + q * k[1]);
                wimp += 0.5 * h * (last_g + g);
                (last_tau, last_q, last_w, last_g) = (tau, q, k[1], g);
            },
        );
        let end = kinematics.at(dt);
        let lv = self.model.vertical_angular_momentum();
        // The last step ended at dt, under `end`: its moment is the step's.
        let mut q = if steps > 0 && last_tau == dt { last_q } else { self.model.moment(end) };
        if self.model.params.vertical_inertia {
            // The step's mean of -dLv/dt, held as the moment at the step's end.
            let dlv = lv - self.state.vertical_momentum;
            q -= dlv / dt;
            impulse -= dlv;
            work -= dlv * 0.5 * (w0 + end[1]);
        }
        self.state.vertical_momentum = lv;
        if !q.is_finite() || self.model.depths().iter().any(|h| !h.is_finite()) {
            return Err(FluidError::StepFailed { time: t + dt, message: format!("the shallow-water moment {q} is not finite") });
        }
        let l1 = self.model.angular_momentum(end[1]);
        self.state.work += work;
        self.state.impulse += impulse;
        self.state.weight_impulse += wimp;
        self.state.balance = (wimp - (l1 - l0)) / dt;
        self.state.step_mean = impulse / dt;
        self.state.angular_momentum = l1;
        self.state.q = q;
        self.state.kinematics = end;
        self.state.t = t + dt;
        self.state.substeps = steps as f64;
        self.step_evaluations = self.model.evaluations() - evaluations0;
        self.sync();
        Ok(())
    }
}

impl Liquid for ShallowWaterLiquid {
    type State = ShallowWaterState;

    fn model_name(&self) -> &'static str {
        "shallow_water"
    }
    fn variables(&self) -> &[LiquidVariable] {
        &SW_VARIABLES
    }
    fn variable(&self, index: usize) -> f64 {
        let k = self.state.kinematics;
        match index {
            0 => self.model.depths().last().copied().unwrap_or(0.0) + 0.5 * self.model.s.dh.last().copied().unwrap_or(0.0) - self.model.params.fill,
            1 => self.state.work,
            2 => self.model.energy(k[0], k[1]),
            3 => self.state.angular_momentum,
            4 => self.state.balance,
            5 => self.state.step_mean,
            6 => self.model.depths().iter().copied().fold(f64::INFINITY, f64::min),
            7 => self.state.substeps,
            8 => self.model.mass(),
            _ => self.step_evaluations as f64,
        }
    }
    fn initialize(&mut self, t0: f64, kinematics: [f64; 3]) -> Result<(), FluidError> {
        self.model.rest_at(kinematics[0]);
        self.initialize_from_state(t0, kinematics);
        Ok(())
    }
    fn advance(&mut self, t: f64, dt: f64, kinematics: RollKinematics) -> Result<(), FluidError> {
        #[cfg(target_arch = "x86_64")]
        if has_avx512() {
            // SAFETY: the CPU has just been found to have these features.
            return unsafe { self.advance_avx512(t, dt, kinematics) };
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has just been found to have AVX2.
            return unsafe { self.advance_avx2(t, dt, kinematics) };
        }
        self.advance_body(t, dt, kinematics)
    }
    fn time(&self) -> f64 {
        self.state.t
    }
    fn moment(&self) -> f64 {
        self.state.q
    }
    fn impulse(&self) -> Option<f64> {
        Some(self.state.impulse)
    }
    fn save(&self) -> ShallowWaterState {
        self.state.clone()
    }
    fn restore(&mut self, state: &ShallowWaterState) -> Result<(), FluidError> {
        self.model.set_state(&state.h, &state.hu).map_err(FluidError::BadState)?;
        self.model.refresh(state.kinematics);
        self.state = state.clone();
        Ok(())
    }
}

/// Whether the CPU has the AVX-512 subsets (F, VL, DQ) the step's AVX-512 copy is built for.
#[cfg(target_arch = "x86_64")]
fn has_avx512() -> bool {
    std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") && std::is_x86_feature_detected!("avx512dq")
}

/// The scratch `b` as an RK step's six arrays of `h.len()` cells: the start `(h0, q0)`,
/// filled with `h` and `hu`, and two stages `(h1, q1)`, `(h2, q2)`.
fn stages<'a>(b: &'a mut Vec<f64>, h: &[f64], hu: &[f64]) -> [&'a mut [f64]; 6] {
    let n = h.len();
    b.resize(6 * n, 0.0);
    let mut parts = b.chunks_exact_mut(n.max(1));
    let mut next = || parts.next().unwrap_or_default();
    let out = [next(), next(), next(), next(), next(), next()];
    out[0].copy_from_slice(h);
    out[1].copy_from_slice(hu);
    out
}


#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX2- and AVX-512-compiled steps and the portable one give the same bits:
    /// from rest at 0.3 rad (the raised end's bottom dry), rolled 0.1 rad about it at the
    /// first mode's frequency, with each friction law and each time scheme, over 1.5 s of
    /// 2 ms coupling steps.
    #[test]
    fn the_vector_builds_of_the_step_are_the_portable_step_to_the_bit() {
        #[cfg(target_arch = "x86_64")]
        {
            let avx2 = std::is_x86_feature_detected!("avx2");
            let avx512 = has_avx512();
            if !avx2 {
                eprintln!("this CPU has no AVX2: the portable step is the only one");
                return;
            }
            for (friction, time_scheme) in [
                (SwFriction::Laminar, SwTimeScheme::SspRk3),
                (SwFriction::Turbulent, SwTimeScheme::SspRk3),
                (SwFriction::None, SwTimeScheme::SspRk32),
            ] {
                let params = ShallowWaterParams { friction, time_scheme, ..Default::default() };
                let new = || ShallowWaterLiquid::new(params).unwrap();
                let (mut v2, mut v512, mut portable) = (new(), new(), new());
                let (dt, w) = (0.002, 3.26);
                let roll = |t: f64| [0.3 + 0.1 * (w * t).sin(), 0.1 * w * (w * t).cos(), -0.1 * w * w * (w * t).sin()];
                for l in [&mut v2, &mut v512, &mut portable] {
                    l.initialize(0.0, roll(0.0)).unwrap();
                }
                let mut dried = false;
                for k in 0..750 {
                    let t = k as f64 * dt;
                    let (a, b) = (roll(t), roll(t + dt));
                    let kin = RollKinematics { value: a, slope: [0, 1, 2].map(|i| (b[i] - a[i]) / dt) };
                    // SAFETY: the CPU has been found to have each build's features.
                    unsafe { v2.advance_avx2(t, dt, kin).unwrap() };
                    if avx512 {
                        unsafe { v512.advance_avx512(t, dt, kin).unwrap() };
                        assert_eq!(v512.moment().to_bits(), v2.moment().to_bits(), "{friction:?} {time_scheme:?}: AVX-512 Q at {t}");
                    }
                    portable.advance_body(t, dt, kin).unwrap();
                    assert_eq!(v2.moment().to_bits(), portable.moment().to_bits(), "{friction:?} {time_scheme:?}: AVX2 Q at {t}");
                    dried |= v2.model().depths().iter().any(|&h| h <= DRY_DEPTH);
                }
                let bits = |l: &ShallowWaterLiquid| l.model().depths().iter().chain(l.model().discharges()).map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&v2), bits(&portable), "{friction:?} {time_scheme:?}");
                if avx512 {
                    assert_eq!(bits(&v512), bits(&portable), "{friction:?} {time_scheme:?}");
                }
                assert!(v2.model().evaluations() > 2000, "{}", v2.model().evaluations());
                assert!(dried, "{friction:?} {time_scheme:?}: the bottom never came dry");
            }
            if !avx512 {
                eprintln!("this CPU has no AVX-512: the AVX2 and portable steps were compared");
            }
        }
    }

    /// The thin-layer friction: the walls' `omega delta / b` and the bottom's
    /// `omega delta / (2 h)` from its table (within the interpolation's error), no added
    /// mass, at depths below `3 delta` too (where the exact layer would be the film's
    /// larger `3 nu / h^2`); and the laminar friction's
    /// thin-layer limit for water, the exact coefficient's first correction apart.
    #[test]
    fn thin_layer_rates_are_the_stokes_layers_without_added_mass() {
        for nu in [8.96e-7, 7.4e-4] {
            let params = ShallowWaterParams { friction: SwFriction::ThinLayer, nu, ..Default::default() };
            let sw = ShallowWater::new(params).unwrap();
            let omega = first_sloshing_frequency(params.g, params.length, params.fill);
            let od = (2.0 * nu * omega).sqrt();
            assert_eq!(sw.wall_coefficients(), (od / params.depth, 0.0));
            for h in [0.092, 0.03, 0.005, 1e-5] {
                let (d, m) = sw.bottom_coefficients(h);
                let expected = od / (2.0 * h);
                // Linear in ln h over steps of 0.02: at most 0.02^2 / 8 = 5e-5 for 1/h.
                assert!((d / expected - 1.0).abs() < 6e-5, "nu {nu} h {h}: {d} against {expected}");
                assert_eq!(m, 0.0);
            }
            let laminar = ShallowWater::new(ShallowWaterParams { nu, ..Default::default() }).unwrap().wall_coefficients();
            let eps = (2.0 * nu / omega).sqrt() / params.depth;
            if nu < 1e-6 {
                assert!((laminar.0 / (od / params.depth) - 1.0 - 2.0 * eps).abs() < 5.0 * eps * eps, "{laminar:?}");
            } else {
                // Glycerin's 21 mm layers in the 62 mm gap: the exact damping is about twice the thin layers'.
                assert!(laminar.0 / (od / params.depth) > 2.0, "{laminar:?}");
            }
        }
    }
}
