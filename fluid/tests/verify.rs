//! Verification of the solver against exact figures (run coarse, in release).

use slosh_fluid::{Kinematics, Lanes, PairMode, SphConfig, SphTimeScheme, Turbulence};

/// Hydrostatic tank at rest (SPHERIC tank, 92 mm of water, level), `across` particles
/// across the depth, after a damped settling of `duration` seconds (`Solver::settle`).
fn settled_tank(across: f64, duration: f64) -> (SphConfig, slosh_fluid::TankSph) {
    settled_tank_with(across, duration, SphTimeScheme::Symplectic)
}

/// [`settled_tank`] with the time scheme given.
fn settled_tank_with(across: f64, duration: f64, time_scheme: SphTimeScheme) -> (SphConfig, slosh_fluid::TankSph) {
    settled(SphConfig { dx: 0.092 / across, time_scheme, ..Default::default() }, duration)
}

/// The tank of `cfg` after a damped settling of `duration` seconds.
fn settled(cfg: SphConfig, duration: f64) -> (SphConfig, slosh_fluid::TankSph) {
    let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    s.settle(0.0, duration).unwrap();
    (cfg, s)
}

/// Mean pressure of the first layer of bottom wall particles away from the corners
/// (dx/2 below the bottom, where rho g (h + dx/2) is exact).
fn bottom_pressure(cfg: &SphConfig, s: &slosh_fluid::TankSph) -> f64 {
    let bottom = cfg.tank.bottom;
    let (mut sum, mut n) = (0.0, 0);
    for (x, st) in s.wall_positions().iter().zip(s.wall_states()) {
        if (x.y - (bottom - 0.5 * cfg.dx)).abs() < 1e-9 && x.x.abs() < 0.4 {
            sum += st.p;
            n += 1;
        }
    }
    assert!(n > 50);
    sum / n as f64
}

/// After 5 s: a level free surface, no moment, and the bottom pressure within 3% of
/// the exact rho g (h + dx/2) at 10 particles across the depth (the free-surface
/// truncation of the symmetric pressure gradient raises the interior pressure by a
/// fraction of rho g dx; see the 1% check below at the required figure).
#[test]
fn hydrostatic_tank_surface_level_and_pressure() {
    hydrostatic_surface_level_and_pressure(SphTimeScheme::Symplectic);
}

/// [`hydrostatic_tank_surface_level_and_pressure`] with one force evaluation per step
/// ([`SphTimeScheme::Pec`]), to the same bounds.
#[test]
fn hydrostatic_tank_surface_level_and_pressure_pec() {
    hydrostatic_surface_level_and_pressure(SphTimeScheme::Pec);
}

/// [`hydrostatic_tank_surface_level_and_pressure`] with the SPS closure
/// ([`Turbulence::sps`]), to the same bounds. A tank at rest has no strain but the
/// particles' residual noise (mm/s): the largest eddy viscosity stays below half of
/// water's viscosity (measured 2.3e-7 m2/s, a quarter; the artificial viscosity that
/// quiets the noise is 1.8e-4 m2/s), and the bottom pressure is the laminar run's within
/// 0.01% (measured 953.424 Pa against 953.414 Pa).
#[test]
fn hydrostatic_tank_surface_level_and_pressure_sps() {
    let laminar = hydrostatic_surface_level_and_pressure_with(SphConfig { dx: 0.092 / 10.0, ..Default::default() }).0;
    let cfg = SphConfig { dx: 0.092 / 10.0, turbulence: Turbulence::sps(), ..Default::default() };
    let (p, nu_t) = hydrostatic_surface_level_and_pressure_with(cfg);
    eprintln!("tank at rest with SPS: bottom pressure {p:.3} Pa (laminar {laminar:.3} Pa), largest eddy viscosity {nu_t:.3e} m2/s");
    assert!(nu_t < 0.5 * cfg.nu, "largest eddy viscosity {nu_t:e} m2/s");
    assert!((p / laminar - 1.0).abs() < 1e-4, "bottom pressure {p} vs laminar {laminar}");
}

fn hydrostatic_surface_level_and_pressure(scheme: SphTimeScheme) -> f64 {
    hydrostatic_surface_level_and_pressure_with(SphConfig { dx: 0.092 / 10.0, time_scheme: scheme, ..Default::default() }).0
}

/// The checks of [`hydrostatic_tank_surface_level_and_pressure`] on the tank of `cfg`;
/// the bottom pressure and the largest eddy viscosity (0 without the closure).
fn hydrostatic_surface_level_and_pressure_with(cfg: SphConfig) -> (f64, f64) {
    let (cfg, mut s) = settled(cfg, 1.0);
    s.advance_to(5.0).unwrap();
    let (rho, g, h) = (cfg.rho0, cfg.gravity, cfg.fill);
    let p = bottom_pressure(&cfg, &s);
    let exact = rho * g * (h + 0.5 * cfg.dx);
    let err = (p - exact) / exact;
    assert!(err.abs() < 0.03, "bottom pressure {p} Pa vs rho g (h + dx/2) = {exact} Pa ({:.2}%)", 100.0 * err);
    // Level surface: the highest particle in each 10 cm bin, all within dx/4 of each other.
    let mut tops = [f64::MIN; 9];
    for x in s.particles().x() {
        let b = (((x.x + 0.45) / 0.1) as usize).min(8);
        tops[b] = tops[b].max(x.y);
    }
    let spread = tops.iter().cloned().fold(f64::MIN, f64::max) - tops.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 0.25 * cfg.dx, "surface heights {tops:?} spread {spread} m");
    // The level tank has no moment (symmetry), to a thousandth of the weight's lever.
    assert!(s.moment().abs() < 1e-3 * rho * g * h * 0.9 * 0.062 * 0.45, "moment {}", s.moment());
    (p, s.eddy_viscosity().iter().copied().fold(0.0, f64::max))
}

/// Normal stress of the liquid on the bottom, over the middle |x| < 0.3 m (away from the
/// side walls): the force that the fluid particles exert on the bottom's dummy particles
/// through the solver's own pressure term, `m V_w (p_i + p_w) / rho_i grad W`, summed over
/// every dummy layer and divided by the 0.6 m. This is what the tank feels (and what
/// `q_fluid_nm` is made of), the like of a pressure transducer flush with the bottom.
fn bottom_stress(cfg: &SphConfig, s: &slosh_fluid::TankSph, half: f64) -> f64 {
    use slosh_fluid::Kernel;
    let kernel = slosh_fluid::WendlandC2::<2>::new(cfg.h());
    let bottom = cfg.tank.bottom;
    // The bottom's dummy particles are spaced L / round(L / dx) along x and dx across.
    let vol = cfg.tank.length / (cfg.tank.length / cfg.dx).round() * cfg.dx;
    let fl = s.particles();
    let (m, p) = (fl.mass(), s.pressures());
    let mut fy = 0.0;
    let mut n = 0;
    for (xw, st) in s.wall_positions().iter().zip(s.wall_states()) {
        if xw.y > bottom || xw.x.abs() > half || xw.x.abs() > 0.5 * cfg.tank.length {
            continue;
        }
        n += 1;
        for ((xi, &ri), &pi) in fl.x().iter().zip(fl.rho()).zip(p) {
            let r = xi - xw;
            let d = r.norm();
            if d < kernel.support() {
                // Force on the wall particle, -m a_w of the solver's pair term.
                fy -= m * vol * (pi + st.p) / ri * kernel.grad_factor(d) * r.y;
            }
        }
    }
    assert!(n > 20, "{n} bottom dummy particles");
    fy / (2.0 * half)
}

/// The hydrostatic tank after the settling option (10 s damped, before t = 0),
/// then 5 s at rest, 16 particles across the depth (h = 92 mm, the liquid's area over
/// the tank's length), the figures:
///
/// - the largest particle speed over the 5 s below 1% of sqrt(g h) (measured 0.77%);
/// - the pressure at the bottom, the first dummy layer's (the wall condition's
///   extrapolation of the liquid's pressure, dx/2 below the bottom, |x| < 0.4 m),
///   within 1% of rho g (h + dx/2) (measured +0.77%);
/// - the load on the bottom ([`bottom_stress`], the solver's own wall force) over the
///   middle |x| < 0.3 m and over the whole bottom, within 1% of rho g h (measured
///   +0.34% and -0.36%).
///
/// It takes minutes (about four in release): coarser is not enough. At 10
/// across the speed is 0.32% but the pressure +1.02% and the middle's load +1.09%; at
/// 12 across the pressure is +0.88% but the middle's load +1.32% and the speed 1.38%. The
/// liquid's pressure stands a little high (the symmetric gradient underestimates on the
/// disordered arrangement, and the truncated kernel lifts the top row, both by less at
/// finer spacing), and a static particle arrangement holds small shear stresses, so the
/// middle carries more than its column's weight and the last centimetres at each end
/// less; the whole bottom's load stays within 0.6% at every resolution. Outside the CI
/// suite (its figures are in docs/results/verification.md); the suite keeps the 10-across
/// [`hydrostatic_tank_surface_level_and_pressure`].
#[test]
#[ignore = "slow (minutes): outside the CI suite; its figures are in docs/results/verification.md, run with `cargo test --release -p slosh-fluid --test verify -- --ignored`"]
fn hydrostatic_tank_at_rest() {
    let (cfg, mut s) = settled_tank(16.0, 10.0);
    let mut vmax: f64 = 0.0;
    for k in 1..=50 {
        s.advance_to(k as f64 * 0.1).unwrap();
        vmax = vmax.max(s.max_speed());
    }
    let exact = cfg.rho0 * cfg.gravity * cfg.fill;
    let stress = [bottom_stress(&cfg, &s, 0.3), bottom_stress(&cfg, &s, 0.45)];
    let p_wall = bottom_pressure(&cfg, &s);
    let p_wall_exact = cfg.rho0 * cfg.gravity * (cfg.fill + 0.5 * cfg.dx);
    let level = s.particles().x().iter().map(|x| x.y).fold(f64::MIN, f64::max) + 0.5 * cfg.dx - cfg.tank.bottom;
    let sqrt_gh = (cfg.gravity * cfg.fill).sqrt();
    eprintln!(
        "hydrostatic, 16 across, 10 s settling: largest speed over 5 s {vmax:.2e} m/s ({:.3}% of sqrt(g h)); first dummy layer's \
         pressure {p_wall:.2} Pa vs rho g (h + dx/2) {p_wall_exact:.2} Pa ({:+.2}%); bottom load |x| < 0.3 m {:.2} Pa, whole \
         bottom {:.2} Pa vs rho g h {exact:.2} Pa ({:+.2}%, {:+.2}%); highest particle + dx/2 at {:.2} mm",
        100.0 * vmax / sqrt_gh,
        100.0 * (p_wall / p_wall_exact - 1.0),
        stress[0],
        stress[1],
        100.0 * (stress[0] / exact - 1.0),
        100.0 * (stress[1] / exact - 1.0),
        1e3 * level
    );
    assert!(vmax < 0.01 * sqrt_gh, "largest speed over 5 s {vmax} m/s against sqrt(g h) = {sqrt_gh} m/s");
    assert!((stress[1] / exact - 1.0).abs() < 0.01, "whole-bottom load {} Pa vs rho g h = {exact} Pa", stress[1]);
    assert!((p_wall / p_wall_exact - 1.0).abs() < 0.01, "bottom pressure {p_wall} Pa vs {p_wall_exact} Pa");
    assert!((stress[0] / exact - 1.0).abs() < 0.01, "middle load {} Pa vs rho g h = {exact} Pa", stress[0]);
}

/// One and two rayon threads give bit-identical states, and so does each pair evaluated
/// once ([`PairMode::PairsOnce`]) on 1 and 2 threads, and so do the gathers one neighbour
/// at a time ([`Lanes::Scalar`]) and in portable blocks of four ([`Lanes::Portable`]),
/// with and without the artificial viscosity's branch, and with the SPS closure.
#[test]
fn one_and_two_threads_are_bit_identical() {
    let cfg = SphConfig { dx: 0.092 / 8.0, phi_fill: 0.1, ..Default::default() };
    let run = |cfg: &SphConfig, threads: usize, mode: PairMode, lanes: Lanes| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = cfg.build(Kinematics { t0: 0.0, value: [0.1, 0.2, -0.5], slope: [0.2, -0.5, 0.0] }).unwrap();
            s.set_pair_mode(mode).unwrap();
            s.set_lanes(lanes);
            s.advance_to(0.3).unwrap();
            s
        })
    };
    let (a, b) = (run(&cfg, 1, PairMode::Gather, Lanes::Native), run(&cfg, 2, PairMode::Gather, Lanes::Native));
    let pairs = [run(&cfg, 1, PairMode::PairsOnce, Lanes::Native), run(&cfg, 2, PairMode::PairsOnce, Lanes::Native)];
    let lanes = [run(&cfg, 1, PairMode::Gather, Lanes::Scalar), run(&cfg, 2, PairMode::Gather, Lanes::Portable), run(&cfg, 2, PairMode::PairsOnce, Lanes::Scalar)];
    assert!(a.counters().steps > 100 && a.counters().rebuilds > 1, "{:?}", a.counters());
    assert_eq!(a.save().to_bytes(), b.save().to_bytes());
    for c in &pairs {
        assert_eq!(a.save().to_bytes(), c.save().to_bytes(), "each pair once gives the gather's bits");
        assert_eq!(a.moment().to_bits(), c.moment().to_bits());
    }
    for c in &lanes {
        assert_eq!(a.save().to_bytes(), c.save().to_bytes(), "the lanes {:?} give the native blocks' bits", c.lanes());
        assert_eq!(a.moment().to_bits(), c.moment().to_bits());
    }
    assert_eq!(a.moment().to_bits(), b.moment().to_bits());
    let art = SphConfig { alpha: 0.05, ..cfg };
    let (n, s) = (run(&art, 2, PairMode::Gather, Lanes::Native), run(&art, 2, PairMode::Gather, Lanes::Scalar));
    assert_ne!(n.save().to_bytes(), a.save().to_bytes(), "the artificial viscosity must act");
    assert_eq!(n.save().to_bytes(), s.save().to_bytes(), "with the artificial viscosity too");
    assert!(a.max_speed() > 0.01, "the liquid must be moving");
    // With the SPS closure: its gradient and stress on every lane width, gather and
    // pairs-once, 1 and 2 threads, the same bits; and it acts.
    let sps = SphConfig { turbulence: Turbulence::sps(), ..cfg };
    let n = run(&sps, 2, PairMode::Gather, Lanes::Native);
    assert_ne!(n.save().to_bytes(), a.save().to_bytes(), "the SPS closure must act");
    assert!(n.eddy_viscosity().iter().any(|&nu| nu > 0.0));
    for c in [run(&sps, 1, PairMode::Gather, Lanes::Native), run(&sps, 1, PairMode::Gather, Lanes::Scalar), run(&sps, 2, PairMode::Gather, Lanes::Portable), run(&sps, 2, PairMode::PairsOnce, Lanes::Native), run(&sps, 1, PairMode::PairsOnce, Lanes::Scalar)] {
        assert_eq!(n.save().to_bytes(), c.save().to_bytes(), "SPS: {:?} {:?}", c.pair_mode(), c.lanes());
        assert_eq!(n.moment().to_bits(), c.moment().to_bits());
        assert_eq!(n.eddy_viscosity(), c.eddy_viscosity());
    }
}

/// A state serialised to bytes and read back is the same state, and a solver restored
/// from it repeats the same steps bit for bit.
#[test]
fn state_round_trip_and_repeat() {
    let cfg = SphConfig { dx: 0.092 / 8.0, phi_fill: 0.05, ..Default::default() };
    let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    s.advance_to(0.1).unwrap();
    let saved = s.save();
    let bytes = saved.to_bytes();
    let back = slosh_fluid::SolverState::<2>::from_bytes(&bytes).unwrap();
    assert_eq!(back, saved);
    s.advance_to(0.2).unwrap();
    let first = s.save().to_bytes();
    s.restore(&back).unwrap();
    s.advance_to(0.2).unwrap();
    assert_eq!(s.save().to_bytes(), first);
    assert!(slosh_fluid::SolverState::<2>::from_bytes(&bytes[..bytes.len() - 8]).is_err());
}

/// Too coarse a resolution, a negative viscosity and a fill deeper than the tank are
/// refused with the setting's name.
#[test]
fn bad_settings_are_refused_by_name() {
    let coarse = SphConfig { dx: 0.092 / 7.0, ..Default::default() };
    let e = coarse.build(Kinematics::default()).err().unwrap().to_string();
    assert!(e.contains("dx") && e.contains("at least 8"), "{e}");
    let e = SphConfig { nu: -1.0, ..Default::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("viscosity"), "{e}");
    let e = SphConfig { fill: 0.6, ..Default::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("fill") && e.contains("deeper"), "{e}");
    let e = SphConfig { rho0: -5.0, ..Default::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("density"), "{e}");
    // A forced step above the acoustic limit cfl h / c0 is refused up front...
    let e = SphConfig { dx: 0.092 / 8.0, fixed_dt: Some(1e-3), ..Default::default() }.validate().unwrap_err().to_string();
    assert!(e.contains("time_step") && e.contains("acoustic"), "{e}");
    // ... and one above the viscous limit 0.125 h^2 / nu (here 2.8e-5 s) during the run,
    // naming the time.
    let cfg = SphConfig { dx: 0.092 / 8.0, nu: 1.0, fixed_dt: Some(1e-4), ..Default::default() };
    let mut s = cfg.build(Kinematics::default()).unwrap();
    let e = s.advance_to(0.01).unwrap_err().to_string();
    assert!(e.contains("exceeds the stability limit") && e.contains("viscous") && e.contains("t = 0 s"), "{e}");
}

/// Period of the first sloshing mode at `across` particles across the depth: the 92 mm
/// filling settled at 2 deg, released with the tank held level; the first period from the
/// zero crossings of the centre of mass. Returns (period, linear theory's T_1).
fn first_sloshing_period(across: f64) -> (f64, f64) {
    first_sloshing_period_with(across, SphTimeScheme::Symplectic)
}

fn first_sloshing_period_with(across: f64, time_scheme: SphTimeScheme) -> (f64, f64) {
    let tank = slosh_reference::sloshing::SloshingTank::spheric9();
    let (h, t1) = (tank.fill, tank.period(1));
    assert!((t1 - 1.927).abs() < 1e-3);
    let phi = 2f64.to_radians();
    let cfg = SphConfig { dx: h / across, phi_fill: phi, time_scheme, ..Default::default() };
    let mut s = cfg.build(Kinematics::held(0.0, phi, 0.0, 0.0)).unwrap();
    s.settle(phi, 1.0).unwrap();
    s.set_kinematics([0.0; 3], [0.0; 3]).unwrap();
    let mut prev = (0.0, s.centre_of_mass()[0]);
    let mut cross = Vec::new();
    for i in 1..=520 {
        let t = i as f64 * 0.005;
        s.advance_to(t).unwrap();
        let c = s.centre_of_mass()[0];
        if (prev.1 < 0.0) != (c < 0.0) {
            cross.push(prev.0 + (t - prev.0) * prev.1 / (prev.1 - c));
        }
        prev = (t, c);
        if cross.len() == 3 {
            break;
        }
    }
    assert!(cross.len() >= 3, "{cross:?}");
    let period = cross[2] - cross[0];
    eprintln!("first sloshing period, {across} across, {time_scheme:?}: {period:.4} s vs {t1:.4} s ({:+.2}%)", 100.0 * (period - t1) / t1);
    (period, t1)
}

/// The first sloshing period against linear theory T_1 = 2 pi / sqrt((pi g / L) tanh(pi h / L))
/// = 1.927 s at 16 particles across the depth, within 1%. (Measured with h = 1.6 dx:
/// 1.9283 s, +0.08%; with h = 1.3 dx it was 1.897 s, -1.6%, with the following periods
/// shortening to 1.889 and 1.876 s as the wave steepens.) Slow (minutes); the suite runs
/// the 10-across twin below.
#[test]
#[ignore = "slow (minutes): outside the CI suite; its figure is in docs/results/verification.md, run with `cargo test --release -p slosh-fluid --test verify -- --ignored`"]
fn first_sloshing_mode_period() {
    let (period, t1) = first_sloshing_period(16.0);
    assert!(((period - t1) / t1).abs() < 0.01, "period {period} s vs {t1} s");
}

/// The same release at 10 particles across the depth, the suite's coarse twin of
/// [`first_sloshing_mode_period`], about a quarter of its cost: within 1% of T_1
/// (measured 1.9191 s, -0.40%).
#[test]
fn first_sloshing_mode_period_coarse() {
    let (period, t1) = first_sloshing_period(10.0);
    assert!(((period - t1) / t1).abs() < 0.01, "period {period} s vs {t1} s");
}

/// [`first_sloshing_mode_period_coarse`] with one force evaluation per step
/// ([`SphTimeScheme::Pec`]): within 1% of T_1, and within 0.3% of the two-evaluation
/// scheme's period.
#[test]
fn first_sloshing_mode_period_coarse_pec() {
    let (period, t1) = first_sloshing_period_with(10.0, SphTimeScheme::Pec);
    assert!(((period - t1) / t1).abs() < 0.01, "period {period} s vs {t1} s");
    let (sym, _) = first_sloshing_period(10.0);
    assert!(((period - sym) / sym).abs() < 0.003, "PEC {period} s vs symplectic {sym} s");
}

/// Dam break: a water column a = 0.146 m wide and 2a high against the left wall of a
/// tank 4a long (Koshizuka & Oka's geometry), released at once. The surge front Z = z/a
/// (z: the edge of the furthest particle, from the left wall) against T = t sqrt(2 g / a)
/// (Martin & Moyce's variables for n^2 = 2: T = n t sqrt(g / a)), compared with the
/// experiment of Martin & Moyce, "An experimental study of the collapse of liquid columns
/// on a rigid horizontal plane", Phil. Trans. R. Soc. A 244 (1952) 312-324, Fig. 3, the
/// larger column a = 2.25 in (points as digitised in PySPH's `db_exp_data.py`), from the
/// first point (T = 0.83) until the front nears the far wall (Z = 4).
///
/// The experiment's time origin is not that of an instant release (the release of a real
/// column takes time), and its front lags the instant-release computation by a nearly
/// constant time while its speed agrees. So the test (1) checks the mean front speed
/// dZ/dT between the experiment's points Z = 1.47 and Z = 3.00, which does not depend on
/// the time origin, within 5%, and (2) fits one time offset dT (the mean over the points
/// of the experiment's time minus the computed time of the same Z), requires
/// 0 <= dT <= 0.4 (a release of at most 0.4 sqrt(a / 2g) = 35 ms), and every point's Z
/// within 5% at the shifted time. It also prints the comparison without the shift and
/// with the points of Koshizuka & Oka, Nucl. Sci. Eng. 123 (1996) 421-434 (their
/// figure's experimental front, as digitised in the same file), which are not asserted:
/// between Z = 1.9 and 3.0 their front runs at dZ/dT = 0.94, Martin & Moyce's at 1.15.
#[test]
fn dam_break_front_follows_the_experiment() {
    dam_break(SphTimeScheme::Symplectic);
}

/// [`dam_break_front_follows_the_experiment`] with one force evaluation per step
/// ([`SphTimeScheme::Pec`]), to the same bounds.
#[test]
fn dam_break_front_follows_the_experiment_pec() {
    dam_break(SphTimeScheme::Pec);
}

fn dam_break(time_scheme: SphTimeScheme) {
    // (T, Z): Martin & Moyce, a = 2.25 in, n^2 = 2, up to the far wall.
    let mm = slosh_reference::experiments::MARTIN_MOYCE_1952_FRONT;
    let ko = slosh_reference::experiments::KOSHIZUKA_OKA_1996_FRONT;
    let a = 0.146;
    let g = 9.81;
    let cfg = SphConfig {
        tank: slosh_fluid::Tank { length: 4.0 * a, height: 3.0 * a, bottom: 0.0 },
        fill: 2.0 * a,
        fill_width: Some(a),
        dx: a / 25.0,
        c0: 10.0 * (2.0 * g * 2.0 * a).sqrt(),
        depth: 1.0,
        time_scheme,
        ..Default::default()
    };
    let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    let scale = (2.0 * g / a).sqrt();
    let left = -0.5 * cfg.tank.length;
    // The front history Z(T) every 0.02 in T, until it reaches the far wall.
    let mut hist = vec![(0.0, 1.0)];
    for k in 1..=160 {
        let tt = 0.02 * k as f64;
        s.advance_to(tt / scale).unwrap();
        let front = s.particles().x().iter().map(|x| x.x).fold(f64::MIN, f64::max) + 0.5 * cfg.dx - left;
        hist.push((tt, front / a));
        if front / a > 3.95 {
            break;
        }
    }
    let z_at = |tt: f64| {
        let k = hist.iter().position(|&(t, _)| t >= tt).expect("within the history");
        let ((t0, z0), (t1, z1)) = (hist[k.max(1) - 1], hist[k.max(1)]);
        z0 + (z1 - z0) * (tt - t0) / (t1 - t0)
    };
    // The first time the front reaches z (the front only advances before the wall).
    let t_of = |z: f64| {
        let k = hist.iter().position(|&(_, zz)| zz >= z).expect("the front reaches it");
        let ((t0, z0), (t1, z1)) = (hist[k - 1], hist[k]);
        t0 + (t1 - t0) * (z - z0) / (z1 - z0)
    };
    let t_last = hist.last().expect("not empty").0;
    let plain: Vec<String> = mm.iter().chain(&ko).filter(|p| p.0 <= t_last).map(|&(tt, z)| format!("T {tt}: {:.3} vs {z} ({:+.1}%)", z_at(tt), 100.0 * (z_at(tt) / z - 1.0))).collect();
    eprintln!("dam break, no time shift (Martin & Moyce then Koshizuka & Oka): {}", plain.join("; "));
    // (1) Front speed between Z = 1.474 and 2.995.
    let (p, q) = (mm[1], mm[3]);
    let speed_exp = (q.1 - p.1) / (q.0 - p.0);
    let speed = (q.1 - p.1) / (t_of(q.1) - t_of(p.1));
    eprintln!("front speed dZ/dT over Z {}..{}: {speed:.3} vs {speed_exp:.3} ({:+.1}%)", p.1, q.1, 100.0 * (speed / speed_exp - 1.0));
    assert!((speed / speed_exp - 1.0).abs() < 0.05, "front speed {speed} vs {speed_exp}");
    // (2) One time offset, then every point.
    let dt = mm.iter().map(|&(tt, z)| tt - t_of(z)).sum::<f64>() / mm.len() as f64;
    let mut worst: f64 = 0.0;
    let mut report = Vec::new();
    for (tt, z_ref) in mm {
        let z = z_at(tt - dt);
        let err = z / z_ref - 1.0;
        report.push(format!("T {tt}: Z {z:.3} vs {z_ref} ({:+.1}%)", 100.0 * err));
        worst = worst.max(err.abs());
    }
    eprintln!("dam break ({time_scheme:?}) vs Martin & Moyce with the time offset dT = {dt:.3}: {}", report.join("; "));
    assert!((0.0..=0.4).contains(&dt), "time offset {dt}");
    assert!(worst < 0.05, "{}", report.join("; "));
}

/// Body-force driven Poiseuille flow between two no-slip walls at glycerin's viscosity
/// (nu = 7.4e-4 m^2/s), started from rest, in a channel periodic along x, H = 20 mm,
/// 20 particles across. Exact start-up solution:
/// `u = f/(2 nu) y (H - y) - sum_{n odd} 4 f H^2 / (nu pi^3 n^3) sin(n pi y / H) exp(-n^2 pi^2 nu t / H^2)`.
/// Every particle's velocity within 1% of the centre-line velocity of the exact profile,
/// during the start-up (t = 0.1 s) and at steady state (t = 1 s).
#[test]
fn poiseuille_start_up_at_glycerin_viscosity() {
    poiseuille(SphTimeScheme::Symplectic, Turbulence::none());
}

/// [`poiseuille_start_up_at_glycerin_viscosity`] with one force evaluation per step
/// ([`SphTimeScheme::Pec`]), to the same bounds.
#[test]
fn poiseuille_start_up_at_glycerin_viscosity_pec() {
    poiseuille(SphTimeScheme::Pec, Turbulence::none());
}

/// [`poiseuille_start_up_at_glycerin_viscosity`] with the SPS closure
/// ([`Turbulence::sps`]), to the same bounds (its eddy viscosity, `(0.12 dx)^2 |u'|`,
/// is under 1e-4 of glycerin's here).
#[test]
fn poiseuille_start_up_at_glycerin_viscosity_sps() {
    poiseuille(SphTimeScheme::Symplectic, Turbulence::sps());
}

fn poiseuille(time_scheme: SphTimeScheme, turbulence: Turbulence) {
    let (hh, nu, umax) = (0.02f64, 7.4e-4f64, 0.01f64);
    let f = 8.0 * nu * umax / (hh * hh);
    let cfg = SphConfig {
        tank: slosh_fluid::Tank { length: 0.012, height: hh, bottom: 0.0 },
        fill: hh,
        periodic_x: true,
        gravity: 0.0,
        extra_body: [f, 0.0],
        rho0: 1261.0,
        nu,
        dx: hh / 20.0,
        c0: 1.0,
        alpha: 0.0,
        depth: 1.0,
        time_scheme,
        turbulence,
        ..Default::default()
    };
    let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    let reference = slosh_reference::channel::PoiseuilleStartUp { height: hh, nu, f };
    let exact = |y: f64, t: f64| reference.velocity(y, t);
    for t in [0.1, 1.0] {
        s.advance_to(t).unwrap();
        let mut worst: f64 = 0.0;
        for (x, v) in s.particles().x().iter().zip(s.particles().v()) {
            let e = (v.x - exact(x.y, t)).abs() / umax;
            worst = worst.max(e).max(v.y.abs() / umax);
        }
        let centre = exact(0.5 * hh, t);
        eprintln!("Poiseuille ({time_scheme:?}, {turbulence:?}) t = {t} s: centre-line exact {centre:.5} m/s, worst particle error {:.2}% of u_max", 100.0 * worst);
        assert!(worst < 0.01, "t = {t} s: worst velocity error {:.2}% of u_max", 100.0 * worst);
    }
}
