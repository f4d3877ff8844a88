//! Verification of the 3D solver (the tank a closed box with real front and back walls
//! 62 mm apart) against independent references, at coarse resolution (8 particles
//! across the 92 mm fill, h = 1.6 dx), in release.

use slosh_fluid::{Kinematics, Lanes, PairMode, SphConfig, SphTimeScheme, TankSphD};

/// The coarsest resolution the set-up accepts: 8 particles across the fill.
fn coarse() -> SphConfig {
    SphConfig { dx: 0.092 / 8.0, ..Default::default() }
}

/// Mean pressure of the first layer of bottom wall particles under the middle of the
/// bottom (|x| < 0.4 m, inside the front and back walls), dx/2 below the bottom.
fn bottom_pressure(cfg: &SphConfig, s: &TankSphD<3>) -> (f64, usize) {
    let (mut sum, mut n) = (0.0, 0);
    for (x, st) in s.wall_positions().iter().zip(s.wall_states()) {
        if (x.y - (cfg.tank.bottom - 0.5 * cfg.dx)).abs() < 1e-9 && x.x.abs() < 0.4 && x.z.abs() < 0.5 * cfg.depth {
            sum += st.p;
            n += 1;
        }
    }
    (sum / n as f64, n)
}

/// The exact moment of the liquid on the tank held at `theta` for the real 62 mm depth
/// (SPEC): the liquid polygon's weight moment about O (`slosh_reference::tank`, the same
/// reference as the 2D twin in `tests/integration/fluid_cases.rs` and the harness of `tests/integration/at_rest.rs`, independent of the solver).
fn exact_tilt_moment(theta: f64) -> f64 {
    slosh_reference::tank::TiltedTank::spheric9_water().moment(theta)
}

/// The 3D lattice weight of the Morris Laplacian is close to its continuum value 1
/// (it divides the laminar viscosity, as the 2D one does).
#[test]
fn laplacian_lattice_moment_3d_near_one() {
    let m = slosh_fluid::laplacian_lattice_moment_3d(1.6, 1.0);
    let m2 = slosh_fluid::laplacian_lattice_moment(1.6, 1.0);
    eprintln!("Morris lattice weight at h = 1.6 dx: 3D {m:.4}, 2D {m2:.4}");
    assert!((m - 1.0).abs() < 0.05, "{m}");
}

/// The 3D tank's particles: the fill is the 2D lattice times 5 layers across the 62 mm,
/// its mass the exact volume's; the walls cover all six faces, and a reach of 0.25 m
/// leaves out the lid and the top of the other walls.
#[test]
fn box_particle_counts_and_mass() {
    let cfg = coarse();
    let s = cfg.build_3d(Kinematics::default(), None).unwrap();
    let (nx, nz) = ((0.9f64 / cfg.dx).round() as usize, (0.062f64 / cfg.dx).round() as usize);
    assert_eq!(s.particles().len(), nx * 8 * nz);
    let m = s.particles().mass() * s.particles().len() as f64;
    assert!((m - 998.0 * 0.9 * 0.092 * 0.062).abs() < 1e-9 * m);
    let r = cfg.build_3d(Kinematics::default(), Some(0.25)).unwrap();
    eprintln!(
        "3D at 8 across: {} fluid particles, {} wall particles (all six faces), {} with a reach of 0.25 m",
        s.particles().len(),
        s.wall_positions().len(),
        r.wall_positions().len()
    );
    assert!(s.wall_positions().iter().any(|x| x.y > cfg.tank.bottom + cfg.tank.height));
    assert!(r.wall_positions().iter().all(|x| x.y < cfg.tank.bottom + 0.25 + 2.0 * cfg.h()));
    assert!(r.wall_positions().len() < s.wall_positions().len() * 2 / 3);
    // What the 3D tank cannot have is refused by name.
    let e = SphConfig { depth_friction: slosh_fluid::depth_friction::DepthFriction { enabled: true, omega: None }, ..coarse() }
        .build_3d(Kinematics::default(), None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("depth_friction") && e.contains("3D"), "{e}");
    let e = coarse().build_3d(Kinematics::default(), Some(0.05)).err().unwrap().to_string();
    assert!(e.contains("wall_reach"), "{e}");
}

/// Leaving out the wall particles beyond the reach changes nothing: the tank tilted and
/// rolling, with every wall particle and with a reach of 0.25 m, gives the same states
/// and moments to the bit. A reach the liquid does exceed stops the run by name.
#[test]
fn reach_leaves_the_results_unchanged_and_is_enforced() {
    let cfg = SphConfig { phi_fill: 0.1, ..coarse() };
    let kin = Kinematics { t0: 0.0, value: [0.1, 0.2, -0.5], slope: [0.2, -0.5, 0.0] };
    let mut all = cfg.build_3d(kin, None).unwrap();
    let mut cut = cfg.build_3d(kin, Some(0.25)).unwrap();
    all.advance_to(0.05).unwrap();
    cut.advance_to(0.05).unwrap();
    assert!(all.counters().steps > 100);
    assert_eq!(all.save().to_bytes(), cut.save().to_bytes());
    assert_eq!(all.moment().to_bits(), cut.moment().to_bits());
    // Held at 0.3 rad with the liquid level at 0: it runs up the wall past 0.1 m.
    let cfg = coarse();
    let mut s = cfg.build_3d(Kinematics::held(0.0, 0.3, 0.0, 0.0), Some(0.1)).unwrap();
    let e = s.advance_to(1.0).unwrap_err().to_string();
    assert!(e.contains("reach") && e.contains("0.1 m"), "{e}");
}

/// One and two rayon threads give bit-identical 3D states and moments, and so does each
/// pair evaluated once ([`PairMode::PairsOnce`], 2 threads), and so do the gathers one
/// neighbour at a time ([`Lanes::Scalar`]) and in portable blocks ([`Lanes::Portable`]).
#[test]
fn one_and_two_threads_are_bit_identical_in_3d() {
    let cfg = SphConfig { phi_fill: 0.1, ..coarse() };
    let run = |threads: usize, mode: PairMode, lanes: Lanes| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = cfg.build_3d(Kinematics { t0: 0.0, value: [0.1, 0.2, -0.5], slope: [0.2, -0.5, 0.0] }, Some(0.3)).unwrap();
            s.set_pair_mode(mode).unwrap();
            s.set_lanes(lanes);
            s.advance_to(0.1).unwrap();
            s
        })
    };
    let (a, b) = (run(1, PairMode::Gather, Lanes::Native), run(2, PairMode::Gather, Lanes::Native));
    let pairs = [run(2, PairMode::PairsOnce, Lanes::Native), run(2, PairMode::Gather, Lanes::Scalar), run(2, PairMode::Gather, Lanes::Portable)];
    assert!(a.counters().steps > 300 && a.counters().rebuilds > 1, "{:?}", a.counters());
    assert_eq!(a.save().to_bytes(), b.save().to_bytes());
    for c in &pairs {
        assert_eq!(a.save().to_bytes(), c.save().to_bytes(), "{:?} / {:?} give the native gather's bits", c.pair_mode(), c.lanes());
        assert_eq!(a.moment().to_bits(), c.moment().to_bits());
    }
    assert_eq!(a.moment().to_bits(), b.moment().to_bits());
    assert!(a.max_speed() > 0.01, "the liquid must be moving");
}

/// The hydrostatic tank at rest in 3D, settled 0.3 s (damped) and run 0.3 s at rest:
/// the first bottom dummy layer's pressure (dx/2 below the bottom, |x| < 0.4 m, between
/// the front and back walls) within 1% of rho g (h + dx/2), no moment about O's axis
/// (symmetry) and the liquid still.
#[test]
#[ignore = "slow (minutes): outside the CI suite; its figures are in docs/results/, run with `cargo test --release -p slosh-fluid --test verify_3d -- --ignored`"]
fn hydrostatic_tank_at_rest_3d() {
    let cfg = coarse();
    let mut s = cfg.build_3d(Kinematics::held(0.0, 0.0, 0.0, 0.0), Some(0.3)).unwrap();
    s.settle(0.0, 0.3).unwrap();
    let mut vmax: f64 = 0.0;
    for k in 1..=6 {
        s.advance_to(k as f64 * 0.05).unwrap();
        vmax = vmax.max(s.max_speed());
    }
    let (p, n) = bottom_pressure(&cfg, &s);
    let exact = cfg.rho0 * cfg.gravity * (cfg.fill + 0.5 * cfg.dx);
    let err = p / exact - 1.0;
    let sqrt_gh = (cfg.gravity * cfg.fill).sqrt();
    eprintln!(
        "3D hydrostatic, 8 across: bottom pressure {p:.2} Pa over {n} dummy particles vs rho g (h + dx/2) = {exact:.2} Pa ({:+.3}%); \
         moment {:.3e} N m; largest speed {vmax:.2e} m/s ({:.3}% of sqrt(g h))",
        100.0 * err,
        s.moment(),
        100.0 * vmax / sqrt_gh
    );
    assert!(n > 100);
    assert!(err.abs() < 0.01, "bottom pressure {p} Pa vs {exact} Pa ({:.2}%)", 100.0 * err);
    assert!(s.moment().abs() < 1e-3 * cfg.rho0 * cfg.gravity * cfg.fill * 0.9 * 0.062 * 0.45, "moment {}", s.moment());
    assert!(vmax < 0.02 * sqrt_gh, "largest speed {vmax} m/s");
}

/// The tank held at `deg`, the liquid filled level in the world, settled 0.3 s (damped),
/// then the mean moment over 0.1-0.3 s (21 samples) against the exact liquid polygon's
/// weight moment times 0.062 m. The same set-up as `cases/verify/static_tilt_*deg_3d.json`.
fn tilt_3d(deg: f64) -> f64 {
    tilt_3d_with(deg, SphTimeScheme::Symplectic)
}

fn tilt_3d_with(deg: f64, time_scheme: SphTimeScheme) -> f64 {
    let theta = deg.to_radians();
    let cfg = SphConfig { phi_fill: theta, time_scheme, ..coarse() };
    let mut s = cfg.build_3d(Kinematics::held(0.0, theta, 0.0, 0.0), Some(0.3)).unwrap();
    s.settle(theta, 0.3).unwrap();
    let mut q = Vec::new();
    for k in 1..=30 {
        s.advance_to(k as f64 * 0.01).unwrap();
        if k >= 10 {
            q.push(s.moment());
        }
    }
    let mean = q.iter().sum::<f64>() / q.len() as f64;
    let exact = exact_tilt_moment(theta);
    let rel = mean / exact - 1.0;
    eprintln!("3D static tilt {deg} deg, 8 across, {time_scheme:?}: Q {mean:.5} N m vs exact polygon x 0.062 m {exact:.5} N m ({:+.3}%)", 100.0 * rel);
    assert!(exact > 0.0, "destabilising");
    rel
}

#[test]
fn static_tilt_5deg_matches_the_liquid_polygon_3d() {
    let rel = tilt_3d(5.0);
    assert!(rel.abs() < 0.02, "{:.2}%", 100.0 * rel);
}

/// [`static_tilt_5deg_matches_the_liquid_polygon_3d`] with one force evaluation per step
/// ([`SphTimeScheme::Pec`]), to the same bound.
#[test]
fn static_tilt_5deg_matches_the_liquid_polygon_3d_pec() {
    let rel = tilt_3d_with(5.0, SphTimeScheme::Pec);
    assert!(rel.abs() < 0.02, "{:.2}%", 100.0 * rel);
}

#[test]
#[ignore = "slow (minutes): outside the CI suite; its figures are in docs/results/, run with `cargo test --release -p slosh-fluid --test verify_3d -- --ignored`"]
fn static_tilt_10deg_matches_the_liquid_polygon_3d() {
    let rel = tilt_3d(10.0);
    assert!(rel.abs() < 0.02, "{:.2}%", 100.0 * rel);
}
