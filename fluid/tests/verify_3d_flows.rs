//! Verification of the 3D solver's flows against independent references: the first
//! sloshing period with free-slip front and back walls (the tank periodic along z) and
//! with the real no-slip ones, against linear theory and the Stokes-layer damping of a
//! standing wave; the oscillatory flow between the front and back plates against its
//! exact profile and the 2D depth-friction model's `Lambda(omega)`; 1 and 2 threads
//! bit-identical on these set-ups. In release.

use nalgebra::Complex;
use slosh_fluid::depth_friction::friction_coefficient;
use slosh_fluid::{Kinematics, Lanes, PairMode, PlateFlow, SphConfig, SphTimeScheme, TankSphD, Turbulence};

const PI: f64 = std::f64::consts::PI;

/// Linear theory's first sloshing period of the 92 mm fill in the 0.9 m tank [s].
fn t1_linear() -> f64 {
    let (l, h, g) = (0.9f64, 0.092f64, 9.81f64);
    let k = PI / l;
    2.0 * PI / (g * k * (k * h).tanh()).sqrt()
}

/// The coarsest 3D resolution, 8 particles across the fill; with `periodic_z` the tank
/// is periodic along z over 7 particle layers (80.5 mm, just over twice the search
/// radius 2h (1 + skin) = 3.36 dx with a skin of 5% of the support) with no front and
/// back walls (free slip), else the real 62 mm box (the default 10% skin).
fn tank(periodic_z: bool, nu: f64, rho0: f64) -> SphConfig {
    let dx = 0.092 / 8.0;
    let (depth, skin_ratio) = if periodic_z { (7.0 * dx, 0.05) } else { (0.062, 0.1) };
    SphConfig { dx, periodic_z, depth, skin_ratio, nu, rho0, phi_fill: 2f64.to_radians(), ..Default::default() }
}

/// Amplitude decay rates [1/s] of the first mode from laminar Stokes layers (the
/// boundary-layer dissipation of the linear standing wave over its energy, as in
/// Keulegan 1959 and Case & Parkinson 1957 for rectangular tanks): front and back walls
/// `b` apart, bottom, end walls; and the bulk `2 nu k^2`.
fn stokes_layer_rates(nu: f64, b: f64) -> [f64; 4] {
    let (l, h, g) = (0.9f64, 0.092f64, 9.81f64);
    let k = PI / l;
    let w = (g * k * (k * h).tanh()).sqrt();
    let s = (nu * w / 2.0).sqrt();
    let sh = (k * h).sinh();
    let fb = s / b;
    let bottom = s * w * w / (2.0 * g * sh * sh);
    let ends = 2.0 * s * w * w * ((2.0 * k * h).sinh() / (4.0 * k) - 0.5 * h) / (g * l * sh * sh);
    [fb, bottom, ends, 2.0 * nu * k * k]
}

/// The settled 2 deg fill released with the tank held level: the zero crossings of the
/// centre of mass (x) and its extremes between them. Returns (period from the first
/// and third crossings, the extremes as (time, |x_c|) including the release).
fn release(cfg: &SphConfig, end: f64) -> (f64, Vec<(f64, f64)>, TankSphD<3>) {
    let phi = cfg.phi_fill;
    let mut s = cfg.build_3d(Kinematics::held(0.0, phi, 0.0, 0.0), Some(0.2)).unwrap();
    s.settle(phi, 0.2).unwrap();
    s.set_kinematics([0.0; 3], [0.0; 3]).unwrap();
    let mut prev = (0.0, s.centre_of_mass()[0]);
    let mut cross = Vec::new();
    let mut ext = vec![(0.0, prev.1.abs())];
    let mut best = (0.0, 0.0f64);
    let n = (end / 0.005).round() as usize;
    let clock = std::time::Instant::now();
    for i in 1..=n {
        let t = i as f64 * 0.005;
        s.advance_to(t).unwrap();
        let c = s.centre_of_mass()[0];
        if (prev.1 < 0.0) != (c < 0.0) {
            cross.push(prev.0 + (t - prev.0) * prev.1 / (prev.1 - c));
            eprintln!("t = {t:.3} s: zero crossing at {:.4} s, extreme before it {:?}, {:.0} s of wall time", cross[cross.len() - 1], best, clock.elapsed().as_secs_f64());
            if cross.len() > 1 {
                ext.push(best);
            }
            best = (0.0, 0.0);
        }
        if !cross.is_empty() && c.abs() > best.1 {
            best = (t, c.abs());
        }
        prev = (t, c);
    }
    eprintln!("crossings {cross:?}\nextremes {ext:?}");
    assert!(cross.len() >= 3, "{cross:?}");
    (cross[2] - cross[0], ext, s)
}

/// Decay rate [1/s] between the first and the last extreme after the release.
fn decay_rate(ext: &[(f64, f64)]) -> f64 {
    let (a, b) = (ext[1], ext[ext.len() - 1]);
    (a.1 / b.1).ln() / (b.0 - a.0)
}

/// The first sloshing period in 3D with free-slip front and back walls (the tank
/// periodic along z, no front/back walls), water, 8 across: within 1% of linear theory.
/// Measured: 1.9116 s, -0.79% (11,871 steps, 1699 s on the shared machine).
#[test]
#[ignore = "slow (about 11,700 steps of 4368 fluid particles; 1699 s on the shared machine): run with `cargo test --release -p slosh-fluid --test verify_3d_flows -- --ignored --nocapture first_sloshing_period_free_slip_3d`"]
fn first_sloshing_period_free_slip_3d() {
    let cfg = tank(true, 8.96e-7, 998.0);
    let t0 = std::time::Instant::now();
    let (period, ext, s) = release(&cfg, 2.5);
    let t1 = t1_linear();
    let r = stokes_layer_rates(cfg.nu, 0.062);
    eprintln!(
        "3D free slip (periodic z), water, 8 across: first period {period:.4} s vs {t1:.4} s ({:+.2}%); decay rate {:.4} /s \
         (Stokes layers of bottom + end walls {:.4} /s, bulk {:.2e} /s); {} fluid, {} wall particles, {} steps, wall time {:.0} s",
        100.0 * (period - t1) / t1,
        decay_rate(&ext),
        r[1] + r[2],
        r[3],
        s.particles().len(),
        s.wall_positions().len(),
        s.counters().steps,
        t0.elapsed().as_secs_f64()
    );
    assert!(((period - t1) / t1).abs() < 0.01, "period {period} s vs {t1} s");
}

/// The same release with the real no-slip front and back walls 62 mm apart: the period
/// and the decay rate, against the Stokes-layer estimate (front/back walls on top of
/// the free-slip tank's bottom and end walls). Reported; asserted only loosely (the
/// 0.7 mm water layer is far below the 11.5 mm spacing). Measured: 1.9232 s, -0.18%
/// (free slip -0.79%: the walls lengthen it 0.61%, theory 0.60%); decay rate 0.2578 /s
/// against 0.0257 /s laminar (11,871 steps, 1162 s on the shared machine).
#[test]
#[ignore = "slow (about 11,900 steps of 3120 fluid particles; 1162 s on the shared machine): run with `cargo test --release -p slosh-fluid --test verify_3d_flows -- --ignored --nocapture first_sloshing_period_no_slip_3d`"]
fn first_sloshing_period_no_slip_3d() {
    let cfg = tank(false, 8.96e-7, 998.0);
    let t0 = std::time::Instant::now();
    let (period, ext, s) = release(&cfg, 2.5);
    let t1 = t1_linear();
    let r = stokes_layer_rates(cfg.nu, 0.062);
    let lam = friction_coefficient(cfg.nu, 0.062, 2.0 * PI / t1);
    eprintln!(
        "3D no slip (62 mm walls), water, 8 across: first period {period:.4} s vs {t1:.4} s ({:+.2}%; the front/back layers' added mass \
         alone gives {:+.2}%); decay rate {:.4} /s (Stokes layers: front/back {:.4}, bottom {:.4}, ends {:.4} /s); {} fluid, {} wall particles, \
         {} steps, wall time {:.0} s",
        100.0 * (period - t1) / t1,
        100.0 * ((1.0 + lam.im / (2.0 * PI / t1)).sqrt() - 1.0),
        decay_rate(&ext),
        r[0],
        r[1],
        r[2],
        s.particles().len(),
        s.wall_positions().len(),
        s.counters().steps,
        t0.elapsed().as_secs_f64()
    );
    assert!(((period - t1) / t1).abs() < 0.03, "period {period} s vs {t1} s");
}

/// What one plate-flow run measured.
struct PlateFigures {
    /// Largest |u - u_exact| over particles and samples of the last period, over the
    /// amplitude at mid-gap.
    max_err: f64,
    /// The same, root mean square.
    rms_err: f64,
    /// The depth-averaged velocity's complex amplitude (Fourier over the last period).
    mean: Complex<f64>,
}

/// Runs the plate flow for `periods` periods from the exact state and compares the
/// last one (40 samples) with the exact profile.
fn plate_flow(p: &PlateFlow, periods: usize) -> PlateFigures {
    let t0 = std::time::Instant::now();
    let mut s = p.build().unwrap();
    let period = 2.0 * PI / p.omega;
    let amp = p.exact_amplitude(0.0).norm();
    let n = 40;
    let (mut max_err, mut sq, mut cnt) = (0.0f64, 0.0, 0usize);
    let mut mean = Complex::new(0.0, 0.0);
    for k in 1..=n {
        let t = (periods - 1) as f64 * period + k as f64 * period / n as f64;
        s.advance_to(t).unwrap();
        let (x, v) = (s.particles().x(), s.particles().v());
        let mut m = 0.0;
        for (xi, vi) in x.iter().zip(v) {
            let e = (vi.x - p.exact(xi.z, t)).abs() / amp;
            max_err = max_err.max(e);
            sq += e * e;
            cnt += 1;
            m += vi.x;
            assert!(vi.y.abs() < 0.05 * amp && vi.z.abs() < 0.05 * amp, "cross flow {vi:?}");
        }
        m /= x.len() as f64;
        mean += Complex::new(0.0, -p.omega * t).exp() * (m * 2.0 / n as f64);
    }
    let fig = PlateFigures { max_err, rms_err: (sq / cnt as f64).sqrt(), mean };
    let exact = p.exact_mean_amplitude();
    let lam = friction_coefficient(p.nu, p.gap, p.omega);
    let lam_sph = Complex::new(p.force, 0.0) / mean - Complex::new(0.0, p.omega);
    eprintln!(
        "plate flow nu = {:.2e} m^2/s, {} across ({} fluid, {} wall particles, delta = {:.1} mm), after {} periods: \
         profile error max {:.2}% rms {:.2}% of the amplitude {:.3e} m/s; depth average |u| {:.4e} vs exact {:.4e} ({:+.2}%), \
         phase {:+.2} deg vs {:+.2} deg; Lambda: SPH lambda_d {:.4} /s lambda_m {:.4}, model {:.4} /s {:.4}; {} steps, wall time {:.1} s",
        p.nu,
        p.across,
        s.particles().len(),
        s.wall_positions().len(),
        1e3 * (2.0 * p.nu / p.omega).sqrt(),
        periods,
        100.0 * fig.max_err,
        100.0 * fig.rms_err,
        amp,
        mean.norm(),
        exact.norm(),
        100.0 * (mean.norm() / exact.norm() - 1.0),
        mean.arg().to_degrees(),
        exact.arg().to_degrees(),
        lam_sph.re,
        lam_sph.im / p.omega,
        lam.re,
        lam.im / p.omega,
        s.counters().steps,
        t0.elapsed().as_secs_f64()
    );
    fig
}

/// Checks a plate-flow run: the profile within `tol` of the amplitude (largest error)
/// and within `tol_rms` (root mean square), the depth average within 2% in magnitude and
/// 1 deg in phase of the exact one (which is the depth-friction model's
/// `F / (i omega + Lambda)`).
fn check_plates(p: &PlateFlow, f: &PlateFigures, tol: f64, tol_rms: f64) {
    assert!(f.max_err < tol, "largest profile error {:.2}% of the amplitude", 100.0 * f.max_err);
    assert!(f.rms_err < tol_rms, "rms profile error {:.2}% of the amplitude", 100.0 * f.rms_err);
    let exact = p.exact_mean_amplitude();
    let lam = friction_coefficient(p.nu, p.gap, p.omega);
    let model = Complex::new(p.force, 0.0) / (Complex::new(0.0, p.omega) + lam);
    assert!((model - exact).norm() < 1e-9 * exact.norm());
    assert!((f.mean.norm() / exact.norm() - 1.0).abs() < 0.02, "depth average {} vs {}", f.mean.norm(), exact.norm());
    assert!((f.mean.arg() - exact.arg()).abs().to_degrees() < 1.0, "phase {} vs {}", f.mean.arg(), exact.arg());
}

/// Glycerin (nu = 7.4e-4 m^2/s, rho 1261, delta = 21 mm) between the 62 mm plates at
/// the sloshing frequency, 16 across, 2 periods from the exact state. Measured: largest
/// error 1.51%, rms 0.52%.
#[test]
fn oscillatory_plate_flow_glycerin_matches_the_exact_profile() {
    let p = PlateFlow::default();
    let f = plate_flow(&p, 2);
    check_plates(&p, &f, 0.03, 0.01);
}

/// The glycerin plate flow with one force evaluation per step ([`SphTimeScheme::Pec`]),
/// to the same bounds.
#[test]
fn oscillatory_plate_flow_glycerin_matches_the_exact_profile_pec() {
    let p = PlateFlow { time_scheme: SphTimeScheme::Pec, ..Default::default() };
    let f = plate_flow(&p, 2);
    check_plates(&p, &f, 0.03, 0.01);
}

/// The glycerin plate flow with the SPS closure ([`Turbulence::sps`]), to the same
/// bounds: at this shear its eddy viscosity is under 1e-3 of glycerin's.
#[test]
fn oscillatory_plate_flow_glycerin_matches_the_exact_profile_sps() {
    let p = PlateFlow { turbulence: Turbulence::sps(), ..Default::default() };
    let f = plate_flow(&p, 2);
    check_plates(&p, &f, 0.03, 0.01);
}

/// Oil (SPEC: nu = 5e-5 m^2/s, rho 990, delta = 5.5 mm), 32 across (dx = 1.9 mm, 2.8
/// spacings per layer thickness), 2 periods. Measured: largest error 4.87% (the
/// particles next to the plates), rms 1.05%.
#[test]
#[ignore = "slow (2541 steps of 2048 particles, 463 s on the loaded shared machine): run with `cargo test --release -p slosh-fluid --test verify_3d_flows -- --ignored --nocapture oil_matches`"]
fn oscillatory_plate_flow_oil_matches_the_exact_profile() {
    let p = PlateFlow { nu: 5e-5, rho0: 990.0, across: 32, ..Default::default() };
    let f = plate_flow(&p, 2);
    check_plates(&p, &f, 0.06, 0.015);
}

/// The suite's cheaper oil run: 24 across (dx = 2.6 mm, 2.1 spacings per layer
/// thickness), 2 periods. Measured: largest error 7.80%, rms 1.83% (at 32 across 4.87%
/// and 1.05%: the error near the plates falls with the spacing); the bounds here are a
/// regression check of that, the 32-across run is the verification.
#[test]
#[ignore = "slow (1906 steps of 1536 particles, 222 s on the loaded shared machine; the suite keeps the glycerin plate flow): run with `cargo test --release -p slosh-fluid --test verify_3d_flows -- --ignored --nocapture oil_coarse`"]
fn oscillatory_plate_flow_oil_coarse_matches_the_exact_profile() {
    let p = PlateFlow { nu: 5e-5, rho0: 990.0, across: 24, ..Default::default() };
    let f = plate_flow(&p, 2);
    check_plates(&p, &f, 0.10, 0.025);
}

/// One and two rayon threads give bit-identical states on the new set-ups: the plate
/// flow driven hard (the particles cross the periodic x side several times) and the
/// tank periodic along z, tilted and rolling; each pair evaluated once ([`PairMode::PairsOnce`],
/// 2 threads, its reverse entries across the periodic seams included) gives the same bits,
/// as do the gathers one neighbour at a time and in blocks of four lanes (portable and
/// native), the minimum image taken lane by lane.
#[test]
fn one_and_two_threads_are_bit_identical_periodic_3d() {
    let plates = PlateFlow { force: 2.0, c0: 10.0, ..Default::default() };
    let run = |threads: usize, mode: PairMode, lanes: Lanes| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = plates.build().unwrap();
            s.set_pair_mode(mode).unwrap();
            s.set_lanes(lanes);
            s.advance_to(0.1).unwrap();
            s
        })
    };
    let (a, b) = (run(1, PairMode::Gather, Lanes::Scalar), run(2, PairMode::Gather, Lanes::Native));
    let pairs = [run(2, PairMode::PairsOnce, Lanes::Native), run(2, PairMode::Gather, Lanes::Portable)];
    assert!(a.counters().rebuilds > 5, "{:?}", a.counters());
    assert!(a.max_speed() > 0.3, "{}", a.max_speed());
    assert_eq!(a.save().to_bytes(), b.save().to_bytes());
    for c in &pairs {
        assert_eq!(a.save().to_bytes(), c.save().to_bytes(), "each pair once gives the gather's bits");
        assert_eq!(a.moment().to_bits(), c.moment().to_bits());
    }
    let cfg = SphConfig { phi_fill: 0.1, ..tank(true, 8.96e-7, 998.0) };
    let run = |threads: usize, mode: PairMode, lanes: Lanes| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut s = cfg.build_3d(Kinematics { t0: 0.0, value: [0.1, 0.2, -0.5], slope: [0.2, -0.5, 0.0] }, Some(0.3)).unwrap();
            s.set_pair_mode(mode).unwrap();
            s.set_lanes(lanes);
            s.advance_to(0.03).unwrap();
            s
        })
    };
    let (a, b) = (run(1, PairMode::Gather, Lanes::Scalar), run(2, PairMode::Gather, Lanes::Native));
    let pairs = [run(2, PairMode::PairsOnce, Lanes::Native), run(2, PairMode::Gather, Lanes::Portable)];
    assert!(a.counters().steps > 100, "{:?}", a.counters());
    assert_eq!(a.save().to_bytes(), b.save().to_bytes());
    for c in &pairs {
        assert_eq!(a.save().to_bytes(), c.save().to_bytes(), "each pair once gives the gather's bits");
        assert_eq!(a.moment().to_bits(), c.moment().to_bits());
    }
    assert_eq!(a.moment().to_bits(), b.moment().to_bits());
    assert!(a.max_speed() > 0.01, "the liquid must be moving");
}

/// The periodic-z tank has no front and back walls, its fill spans the period, and
/// what it cannot have is refused by name.
#[test]
fn periodic_z_tank_set_up_and_refusals() {
    let cfg = tank(true, 8.96e-7, 998.0);
    let s = cfg.build_3d(Kinematics::default(), Some(0.2)).unwrap();
    let nz = 7;
    assert_eq!(s.particles().len(), 78 * 8 * nz);
    assert!(s.wall_positions().iter().all(|x| x.z.abs() < 0.5 * cfg.depth), "no front or back wall particles");
    assert_eq!(s.settings().period, [0.0, 0.0, cfg.depth]);
    let shallow = SphConfig { depth: 6.0 * cfg.dx, ..cfg };
    let e = shallow.build_3d(Kinematics::default(), None).err().unwrap().to_string();
    assert!(e.contains("depth") && e.contains("periodic along z"), "{e}");
    let e = cfg.build(Kinematics::default()).err().unwrap().to_string();
    assert!(e.contains("periodic_z") && e.contains("3D"), "{e}");
}
