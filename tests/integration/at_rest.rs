//! One harness for the liquid at rest in the SPHERIC tank, over every liquid model: the
//! tank held at a tilt (the liquid's moment against the exact answers of
//! `slosh_reference::tank::TiltedTank`) and held level (the hydrostatic tank, whose
//! liquid puts no moment on it). Each model must meet the reference its physics promises,
//! to the bound of [`BOUNDS`], which says how close and why; [`at_rest`] drives any
//! [`Liquid`] so, [`check`] judges moments however they were made (a `slosh run`'s time
//! series, say) against the same bound.

use slosh_fluid::{Kinematics, Liquid, RollKinematics, SphLiquid};
use slosh_reference::tank::TiltedTank;

use crate::common::root;

/// Which exact answer of [`TiltedTank`] a liquid model must give at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    /// The liquid polygon's weight moment ([`TiltedTank::moment`]): a liquid whose surface
    /// stays level in the world at any tilt.
    Polygon,
    /// Its first-order limit ([`TiltedTank::moment_linear`]): a model linear in the tilt.
    Linear,
    /// The fill frozen as it lies in the level tank ([`TiltedTank::moment_frozen`]).
    Frozen,
}

impl Reference {
    /// The reference's moment at tilt `theta` [N m].
    pub fn moment(self, tank: &TiltedTank, theta: f64) -> f64 {
        match self {
            Reference::Polygon => tank.moment(theta),
            Reference::Linear => tank.moment_linear(theta),
            Reference::Frozen => tank.moment_frozen(theta),
        }
    }
}

/// How close a liquid model's moment at rest must come to its reference, and why.
#[derive(Clone, Copy, Debug)]
pub struct Bound {
    /// The model (`sph_2d` and `sph_3d` for the SPH liquid in two and three dimensions).
    pub model: &'static str,
    /// The exact answer it must give.
    pub reference: Reference,
    /// Which moments are compared: every one (`None`), or their mean over the last this
    /// many seconds of the run (a particle liquid's moment fluctuates about its mean).
    pub mean_over: Option<f64>,
    /// At a tilt: `|Q - exact|` must be below this [N m]...
    pub abs: f64,
    /// ... or below this fraction of `|exact|` (either bound met passes).
    pub rel: f64,
    /// In the level tank: `|Q|` must be below this [N m].
    pub level: f64,
    /// Why this bound, this reference.
    pub why: &'static str,
}

/// The bounds, one per liquid model.
pub const BOUNDS: [Bound; 5] = [
    Bound {
        model: "rigid_liquid",
        reference: Reference::Frozen,
        mean_over: None,
        abs: 0.0,
        rel: 1e-12,
        level: 1e-12,
        why: "the frozen liquid's moment is the frozen fill's weight moment in closed form: the same \
              figure written another way, so rounding only",
    },
    Bound {
        model: "linear_sloshing",
        reference: Reference::Linear,
        mean_over: None,
        abs: 0.0,
        rel: 1e-5,
        level: 1e-12,
        why: "at rest the modes hold the surface level in the world to first order, which gives the \
              free surface's lever L^3/12 as a series in the kept modes; 32 modes leave a relative tail \
              of a few 1e-6 of the moment",
    },
    Bound {
        model: "shallow_water",
        reference: Reference::Polygon,
        mean_over: None,
        abs: 1e-10,
        rel: 0.0,
        level: 1e-10,
        why: "the scheme is well balanced (the lake at rest is kept to rounding) and the moment of a \
              level surface on the cells is the trapezoid's in closed form, every row",
    },
    Bound {
        model: "sph_2d",
        reference: Reference::Polygon,
        mean_over: Some(0.5),
        abs: 0.0,
        rel: 0.02,
        level: 1e-8,
        why: "12 particles across the fill, settled 1 s: the moment fluctuates about its mean (hence \
              the mean over 0.5 s) and the kernel's truncation at the walls and the surface moves \
              the mean by a fraction of a percent; level, the fill, the walls and the forces are \
              mirror images about the tank's middle, so the moment cancels to rounding (measured \
              6e-14 N m after 1 s), far below the 5 deg moment's 1.37 N m",
    },
    Bound {
        model: "sph_3d",
        reference: Reference::Polygon,
        mean_over: Some(0.2),
        abs: 0.0,
        rel: 0.02,
        level: 1e-8,
        why: "8 particles across the fill (the coarsest 3D set-up), settled 0.3 s: the mean over \
              0.1-0.3 s, the real front and back walls 62 mm apart, to the 2D bound; level, mirror \
              images as in 2D",
    },
];

/// The bound of `model`.
pub fn bound(model: &str) -> &'static Bound {
    BOUNDS.iter().find(|b| b.model == model).unwrap_or_else(|| panic!("no bound for the liquid model {model}"))
}

/// What a run at rest gave against its reference.
#[derive(Clone, Copy, Debug)]
pub struct AtRest {
    /// The reference's moment [N m].
    pub exact: f64,
}

/// Judges the moments `rows` (time [s], `Q` [N m]) of a liquid held at `theta` [rad] in
/// `tank` against the reference and bound of `bound`, panicking with the figures if they
/// miss it; `theta = 0` is the level (hydrostatic) tank, whose every reference is no
/// moment.
pub fn check(bound: &Bound, label: &str, tank: &TiltedTank, theta: f64, rows: &[(f64, f64)]) -> AtRest {
    assert!(!rows.is_empty(), "{label}: no moments");
    let exact = bound.reference.moment(tank, theta);
    let q = match bound.mean_over {
        Some(span) => {
            let from = rows.last().unwrap().0 - span - 1e-9;
            let tail: Vec<f64> = rows.iter().filter(|r| r.0 >= from).map(|r| r.1).collect();
            tail.iter().sum::<f64>() / tail.len() as f64
        }
        None => rows.iter().map(|r| r.1).fold(exact, |w, q| if (q - exact).abs() > (w - exact).abs() || q.is_nan() { q } else { w }),
    };
    let err = q - exact;
    let of_it = if exact == 0.0 { String::new() } else { format!(", {:+.3e} of it", err / exact) };
    eprintln!("{label}: {} at {:.1} deg, Q {q:.6} N m against {:?} {exact:.6} N m ({err:+.2e} N m{of_it})", bound.model, theta.to_degrees(), bound.reference);
    assert!(q.is_finite(), "{label}: Q = {q}");
    if theta == 0.0 {
        assert!(exact.abs() < 1e-15, "{label}: the level tank's reference {exact} N m");
        assert!(q.abs() < bound.level, "{label}: level tank, Q {q} N m beyond {} N m ({})", bound.level, bound.why);
    } else {
        // The references' own sign: the level surface destabilises, the frozen fill restores.
        let sign = if bound.reference == Reference::Frozen { -1.0 } else { 1.0 };
        assert!(exact * theta * sign > 0.0, "{label}: the reference's sign at {theta} rad: {exact}");
        assert!(err.abs() < bound.abs || err.abs() < bound.rel * exact.abs(), "{label}: Q {q} N m against {exact} N m: {err:+e} N m, beyond {} N m and {} of it ({})", bound.abs, bound.rel, bound.why);
    }
    AtRest { exact }
}

/// Holds `liquid` at `theta` [rad]: initialised at rest there at t = 0, advanced in steps
/// of `dt` to `t_end` [s] under the held tilt, the moment read at the start and after
/// every step; then [`check`]s the moments against `bound`. The liquid is left at the
/// end, for the caller to read.
pub fn at_rest<L: Liquid>(liquid: &mut L, bound: &Bound, label: &str, tank: &TiltedTank, theta: f64, t_end: f64, dt: f64) -> AtRest {
    let kin = [theta, 0.0, 0.0];
    liquid.initialize(0.0, kin).unwrap_or_else(|e| panic!("{label}: {e}"));
    let mut rows = vec![(0.0, liquid.moment())];
    let n = (t_end / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        liquid.advance(t, dt, RollKinematics::held(kin)).unwrap_or_else(|e| panic!("{label}: at t = {t}: {e}"));
        rows.push((liquid.time(), liquid.moment()));
    }
    assert!((liquid.time() - t_end).abs() < 1e-9, "{label}: ended at {}", liquid.time());
    check(bound, label, tank, theta, &rows)
}

/// The liquid model of the shipped case `case` (a path under the repository root) with
/// `--set` overrides, as the program builds it ([`slosh::build::liquid_spec`]).
pub fn spec_of(case: &str, sets: &[&str]) -> (slosh::case::Case, slosh_fluid::LiquidSpec) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let c = slosh::case::Case::load_with(&root().join(case), &sets).unwrap_or_else(|e| panic!("{case}: {e:#}"));
    let spec = slosh::build::liquid_spec(&c).unwrap().unwrap_or_else(|| panic!("{case} has no built-in liquid"));
    (c, spec)
}

/// The settings of the SPH liquid of a shipped case: the solver's configuration (filled
/// level in the world at the case's angle), its start kinematics, the 3D walls' reach,
/// threads and settling time, as [`slosh_fluid::LiquidSpec::build`] takes them.
fn sph_settings(case: &str, sets: &[&str], dimension: u8) -> (slosh_fluid::SphConfig, Kinematics, Option<f64>, usize, f64) {
    let (c, spec) = spec_of(case, sets);
    let slosh_fluid::LiquidSpec::Sph { config, dimension: d, wall_reach, threads, settling_time, .. } = spec else {
        panic!("{case} is not an SPH case")
    };
    assert_eq!(d, dimension, "{case}");
    let kin = Kinematics::held(c.start_time, config.phi_fill, 0.0, 0.0);
    (config, kin, wall_reach, threads, settling_time)
}

/// The 2D SPH liquid of a shipped case with `--set` overrides, as the program builds it.
pub fn sph_2d_of(case: &str, sets: &[&str]) -> SphLiquid<2> {
    let (config, kin, _, threads, settle) = sph_settings(case, sets, 2);
    SphLiquid::new(config.build(kin).unwrap(), threads, settle, None).unwrap()
}

/// The 3D SPH liquid of a shipped case, as the program builds it.
pub fn sph_3d_of(case: &str, sets: &[&str]) -> SphLiquid<3> {
    let (config, kin, reach, threads, settle) = sph_settings(case, sets, 3);
    SphLiquid::new(config.build_3d(kin, reach).unwrap(), threads, settle, None).unwrap()
}

/// The run's end and coupling step of a shipped case [s].
pub fn times_of(case: &str) -> (f64, f64) {
    let (c, _) = spec_of(case, &[]);
    (c.end_time, c.coupling.dt)
}

/// The SPHERIC tank with water, the problem every case here sets up.
pub fn tank() -> TiltedTank {
    TiltedTank::spheric9_water()
}

/// The rigid liquid given the frozen fill of `tank`: its weight, its centroid and its
/// moment of inertia about O.
fn rigid(tank: &TiltedTank) -> slosh_fluid::RigidLiquid {
    let m = tank.rho * tank.length * tank.fill * tank.depth;
    let cy = tank.bottom + 0.5 * tank.fill;
    let ia = m * ((tank.length.powi(2) + tank.fill.powi(2)) / 12.0 + cy * cy);
    slosh_fluid::RigidLiquid::new(slosh_fluid::RigidLiquidParams { added_inertia: ia, mass: m, com_x: 0.0, com_y: cy, g: tank.g }).unwrap()
}

/// The linear modal liquid given the tank and fill of `tank` (its defaults otherwise: 32
/// modes, boundary-layer damping).
fn linear(tank: &TiltedTank) -> slosh_fluid::LinearSloshingLiquid {
    let p = slosh_fluid::linear_sloshing::LinearSloshingParams {
        length: tank.length,
        fill: tank.fill,
        bottom: tank.bottom,
        depth: tank.depth,
        rho: tank.rho,
        g: tank.g,
        ..Default::default()
    };
    slosh_fluid::LinearSloshingLiquid::new(p).unwrap()
}

/// The shallow-water liquid of `cases/verify/static_tilt_5deg_sw.json` (200 cells).
fn shallow_water() -> slosh_fluid::ShallowWaterLiquid {
    let (_, spec) = spec_of("cases/verify/static_tilt_5deg_sw.json", &[]);
    let slosh_fluid::LiquidSpec::ShallowWater(p) = spec else { panic!("not shallow water") };
    slosh_fluid::ShallowWaterLiquid::new(p).unwrap()
}

/// The problem is the SPEC's tank (`cases/data/spheric9.json`, as the program reads it),
/// and the shipped shallow-water case's liquid has its numbers: the models held here are
/// given the problem the reference solves.
#[test]
fn the_liquids_are_given_the_problems_tank() {
    let t = tank();
    let (_, spec) = spec_of("cases/verify/static_tilt_5deg_sw.json", &[]);
    let slosh_fluid::LiquidSpec::ShallowWater(p) = spec else { panic!() };
    assert_eq!((p.length, p.fill, p.bottom, p.depth, p.rho, p.g), (t.length, t.fill, t.bottom, t.depth, t.rho, t.g));
    let d = slosh_spheric9::data();
    assert_eq!((d.tank.length, d.tank.height, d.fill, d.tank.bottom(), d.tank.depth, d.water().density, d.gravity), (t.length, t.height, t.fill, t.bottom, t.depth, t.rho, t.g));
}

/// The liquid models of closed form or cheap to run, held at 5, 10 and -7 deg for 2 s in
/// 10 ms steps: every one's moment at rest is its reference's, to its bound.
#[test]
fn every_liquid_held_at_a_tilt_gives_its_references_moment() {
    let t = tank();
    for deg in [5.0f64, 10.0, -7.0] {
        let th = deg.to_radians();
        let label = format!("held at {deg} deg");
        at_rest(&mut rigid(&t), bound("rigid_liquid"), &label, &t, th, 2.0, 0.01);
        at_rest(&mut linear(&t), bound("linear_sloshing"), &label, &t, th, 2.0, 0.01);
        let sw = at_rest(&mut shallow_water(), bound("shallow_water"), &label, &t, th, 2.0, 0.01);
        // The closed form, valid while the bottom is wet (to 11.6 deg), agrees.
        assert!((sw.exact - t.moment_wet(th).unwrap()).abs() < 1e-12, "{deg} deg");
    }
}

/// The hydrostatic tank: every liquid model held level puts no moment on the tank, the
/// 2D SPH liquid of `cases/verify/hydrostatic.json` (12 across, settled 0.5 s) over its
/// first half second.
#[test]
fn every_liquid_held_level_gives_no_moment() {
    let t = tank();
    let label = "held level";
    at_rest(&mut rigid(&t), bound("rigid_liquid"), label, &t, 0.0, 2.0, 0.01);
    at_rest(&mut linear(&t), bound("linear_sloshing"), label, &t, 0.0, 2.0, 0.01);
    at_rest(&mut shallow_water(), bound("shallow_water"), label, &t, 0.0, 2.0, 0.01);
    let case = "cases/verify/hydrostatic.json";
    let (_, dt) = times_of(case);
    at_rest(&mut sph_2d_of(case, &[]), bound("sph_2d"), case, &t, 0.0, 0.5, dt);
}

/// The 3D SPH liquid of `cases/verify/static_tilt_5deg_3d.json` (8 across, settled
/// 0.3 s, run 0.3 s) held at 5 deg. Outside the suite: the same set-up, reference and
/// bound as the fluid crate's `static_tilt_5deg_matches_the_liquid_polygon_3d`, which the
/// suite runs, and minutes on two busy cores.
#[test]
#[ignore = "slow (minutes): the same check as fluid/tests/verify_3d.rs's 5 deg tilt, which the suite runs; run with `cargo test --release --test integration at_rest::sph_3d -- --ignored`"]
fn sph_3d_held_at_5deg_gives_the_liquid_polygons_moment() {
    let case = "cases/verify/static_tilt_5deg_3d.json";
    let (end, dt) = times_of(case);
    let t = tank();
    at_rest(&mut sph_3d_of(case, &[]), bound("sph_3d"), case, &t, 5f64.to_radians(), end, dt);
}
