//! Verification of the shallow-water liquid against exact solutions: dam breaks on a dry
//! bed (Ritter) and a wet bed (Stoker), the energy a bore dissipates (Rankine-Hugoniot), a
//! liquid at rest in a tilted tank (the liquid polygon's weight moment), the first
//! sloshing mode (plain and corrected), grid convergence, agreement with linear sloshing
//! at small amplitude, the moment two ways, and a bit-exact repeat from a saved state.
//! Coarse grids and short times: the whole file runs in seconds in release.

use std::f64::consts::PI;

use slosh_fluid::linear_sloshing::{LinearSloshingParams, ModalDamping};
use slosh_fluid::{Liquid, LinearSloshingLiquid, RollKinematics, ShallowWaterLiquid, ShallowWaterParams, SwFriction, SwTimeScheme};

const G: f64 = 9.81;

fn sw(cells: usize, friction: SwFriction, corrected: bool) -> ShallowWaterLiquid {
    ShallowWaterLiquid::new(ShallowWaterParams { cells, friction, dispersion_correction: corrected, ..Default::default() }).unwrap()
}

/// Drives a liquid by the roll `phi(t) -> [phi, phi', phi'']` in steps of `dt` from 0 to
/// `t_end`; returns (t, Q, variables) after each step.
fn drive<L: Liquid>(liq: &mut L, t_end: f64, dt: f64, phi: impl Fn(f64) -> [f64; 3]) -> Vec<(f64, f64, Vec<f64>)> {
    liq.initialize(0.0, phi(0.0)).unwrap();
    let n = (t_end / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        let (a, b) = (phi(t), phi(t + dt));
        let kin = RollKinematics { value: a, slope: [0, 1, 2].map(|j| (b[j] - a[j]) / dt) };
        liq.advance(t, dt, kin).unwrap();
        out.push((t + dt, liq.moment(), (0..liq.variables().len()).map(|i| liq.variable(i)).collect()));
    }
    out
}

fn var(liq: &impl Liquid, name: &str) -> usize {
    liq.variables().iter().position(|v| v.name == name).unwrap()
}

/// The exact weight moment of the liquid polygon at tilt `theta` while the bottom stays
/// wet: the trapezoid under `h0 - x tan(theta)` (`slosh_reference::tank`).
fn polygon_moment(theta: f64) -> f64 {
    let tank = slosh_reference::tank::TiltedTank { g: G, ..slosh_reference::tank::TiltedTank::spheric9_water() };
    tank.moment_wet(theta).expect("the bottom stays wet")
}

#[test]
fn tilted_liquid_stays_at_rest_with_the_exact_static_moment() {
    for deg in [5.0f64, 10.0] {
        let th = deg.to_radians();
        let mut liq = sw(200, SwFriction::Laminar, false);
        let rows = drive(&mut liq, 2.0, 0.01, |_| [th, 0.0, 0.0]);
        let exact = polygon_moment(th);
        let worst_q = rows.iter().map(|r| (r.1 - exact).abs()).fold(0.0, f64::max);
        let worst_u = liq.model().discharges().iter().map(|q| q.abs()).fold(0.0, f64::max);
        eprintln!("static tilt {deg} deg: exact {exact:.6} N m, worst |Q - exact| {worst_q:.2e} N m, worst |hu| {worst_u:.2e} m2/s");
        assert!(worst_q < 1e-10 * exact.abs(), "{worst_q}");
        assert!(worst_u < 1e-14, "{worst_u}");
        if deg == 5.0 {
            assert!((exact - 1.369).abs() < 5e-4, "{exact}");
        }
        // The moment by the angular-momentum balance agrees too.
        let bal = rows.last().unwrap().2[var(&liq, "moment_balance")];
        assert!((bal - exact).abs() < 1e-10 * exact, "{bal}");
    }
}

/// Sets a dam-break state: depth `hl` for x < 0, `hr` for x > 0, at rest.
fn dam_break(cells: usize, hl: f64, hr: f64) -> ShallowWaterLiquid {
    let mut liq = sw(cells, SwFriction::None, false);
    let x = liq.model().centres().to_vec();
    let h: Vec<f64> = x.iter().map(|&x| if x < 0.0 { hl } else { hr }).collect();
    liq.model_mut().set_state(&h, &vec![0.0; cells]).unwrap();
    liq.initialize_from_state(0.0, [0.0; 3]);
    liq
}

fn run_level(liq: &mut ShallowWaterLiquid, t_end: f64, dt: f64) -> Vec<(f64, f64)> {
    let n = (t_end / dt).round() as usize;
    let ie = var(liq, "energy");
    let mut e = Vec::new();
    for k in 0..n {
        liq.advance(k as f64 * dt, dt, RollKinematics::held([0.0; 3])).unwrap();
        e.push(((k + 1) as f64 * dt, liq.variable(ie)));
    }
    e
}

/// Ritter's dam break on a dry bed: `h = (2 c0 - x/t)^2 / (9 g)` between `-c0 t` and
/// `2 c0 t`.
#[test]
fn dam_break_on_a_dry_bed_matches_ritter() {
    let h0 = 0.092;
    let c0 = (G * h0).sqrt();
    let t = 0.15;
    let mut errs = Vec::new();
    for cells in [100, 200, 400] {
        let mut liq = dam_break(cells, h0, 0.0);
        run_level(&mut liq, t, 0.005);
        let m = liq.model();
        let exact = |x: f64| {
            if x <= -c0 * t {
                h0
            } else if x >= 2.0 * c0 * t {
                0.0
            } else {
                (2.0 * c0 - x / t).powi(2) / (9.0 * G)
            }
        };
        let l1: f64 = m.centres().iter().zip(m.depths()).map(|(&x, &h)| (h - exact(x)).abs()).sum::<f64>() * m.dx();
        let rel = l1 / (h0 * 0.45);
        // The front: the last cell deeper than 0.5 mm.
        let front = m.centres().iter().zip(m.depths()).filter(|(_, &h)| h > 5e-4).map(|(&x, _)| x).fold(f64::MIN, f64::max);
        eprintln!("Ritter, {cells} cells: L1 error of h {:.3}% of the wet half's, front at {front:.4} m (exact tip {:.4} m)", 100.0 * rel, 2.0 * c0 * t);
        errs.push(rel);
        // Mass is conserved to round-off.
        let mass: f64 = m.depths().iter().sum::<f64>() * m.dx();
        assert!((mass - 0.45 * h0).abs() < 1e-13, "{mass}");
        assert!(m.depths().iter().all(|&h| h >= 0.0));
    }
    assert!(errs[2] < 0.01, "{errs:?}");
    assert!(errs[0] / errs[2] > 2.5, "converges: {errs:?}");
}

/// Stoker's dam break on a wet bed: rarefaction, constant state (h_m, u_m), bore
/// (`slosh_reference::dam_break`).
fn stoker(hl: f64, hr: f64) -> (f64, f64, f64) {
    let s = slosh_reference::dam_break::DamBreak { hl, hr, g: G }.stoker();
    (s.hm, s.um, s.bore_speed)
}

#[test]
fn dam_break_on_a_wet_bed_matches_stoker_and_its_bore_loses_the_rankine_hugoniot_energy() {
    let (hl, hr) = (0.092, 0.03);
    let (hm, um, s) = stoker(hl, hr);
    let cl = (G * hl).sqrt();
    let t = 0.2;
    let exact = |x: f64| {
        if x <= -cl * t {
            hl
        } else if x <= (um - (G * hm).sqrt()) * t {
            (2.0 * cl - x / t).powi(2) / (9.0 * G)
        } else if x <= s * t {
            hm
        } else {
            hr
        }
    };
    // Energy lost in the bore per unit width and density: g q (h_m - h_r)^3 / (4 h_m h_r),
    // q = h_r s the volume flux through it; times rho b for the model's energy.
    let loss_rate = 998.0 * 0.062 * G * hr * s * (hm - hr).powi(3) / (4.0 * hm * hr);
    let mut errs = Vec::new();
    for cells in [100, 200, 400] {
        let mut liq = dam_break(cells, hl, hr);
        let e = run_level(&mut liq, t, 0.005);
        let m = liq.model();
        let l1: f64 = m.centres().iter().zip(m.depths()).map(|(&x, &h)| (h - exact(x)).abs()).sum::<f64>() * m.dx();
        let rel = l1 / ((hl - hr) * 0.45);
        let at = |tt: f64| e.iter().find(|r| (r.0 - tt).abs() < 1e-9).unwrap().1;
        let (t1, t2) = (0.05, 0.2);
        let lost = at(t1) - at(t2);
        let ratio = lost / (loss_rate * (t2 - t1));
        eprintln!(
            "Stoker ({hm:.5} m, {um:.4} m/s, bore {s:.4} m/s), {cells} cells: L1 error of h {:.3}% ; energy lost {t1}-{t2} s {lost:.5e} J vs Rankine-Hugoniot {:.5e} J (ratio {ratio:.4})",
            100.0 * rel,
            loss_rate * (t2 - t1)
        );
        errs.push((rel, ratio));
    }
    assert!(errs[2].0 < 0.02, "{errs:?}");
    assert!(errs[0].0 > errs[2].0, "{errs:?}");
    assert!((errs[2].1 - 1.0).abs() < 0.03, "bore energy at 400 cells: {errs:?}");
}

/// The first mode released from a small odd surface in the level tank, inviscid: its
/// frequency from the right wall's upward zero crossings.
fn first_mode(cells: usize, corrected: bool) -> f64 {
    first_mode_of(sw(cells, SwFriction::None, corrected)).0
}

/// The first mode's frequency of a free 0.5 mm wave in `liq`, and the mean Runge-Kutta
/// steps per 2 ms step.
fn first_mode_of(mut liq: ShallowWaterLiquid) -> (f64, f64) {
    let cells = liq.model().depths().len();
    let (x, k) = (liq.model().centres().to_vec(), PI / 0.9);
    let dx = liq.model().dx();
    // Cell averages of 0.092 + a sin(k x).
    let a = 5e-4;
    let h: Vec<f64> = x.iter().map(|&x| 0.092 + a * ((k * (x + 0.5 * dx)).cos() - (k * (x - 0.5 * dx)).cos()) / (-k * dx)).collect();
    liq.model_mut().set_state(&h, &vec![0.0; cells]).unwrap();
    liq.initialize_from_state(0.0, [0.0; 3]);
    let ie = var(&liq, "eta_right");
    let dt = 0.002;
    let (mut prev, mut crossings) = (liq.variable(ie), Vec::new());
    let (isub, mut substeps) = (var(&liq, "substeps"), 0.0);
    let steps = (4.2 / dt) as usize;
    for n in 0..steps {
        let t = n as f64 * dt;
        liq.advance(t, dt, RollKinematics::held([0.0; 3])).unwrap();
        substeps += liq.variable(isub);
        let e = liq.variable(ie);
        if prev < 0.0 && e >= 0.0 {
            crossings.push(t + dt * prev / (prev - e));
        }
        prev = e;
    }
    let (a0, a1) = (crossings[0], *crossings.last().unwrap());
    (2.0 * PI * (crossings.len() - 1) as f64 / (a1 - a0), substeps / steps as f64)
}

#[test]
fn first_mode_plain_and_corrected_with_grid_convergence() {
    let (k, h) = (PI / 0.9, 0.092);
    let plain = k * (G * h).sqrt();
    let exact = (G * k * (k * h).tanh()).sqrt();
    let mut errs = Vec::new();
    for cells in [25, 50, 100] {
        let w = first_mode(cells, false);
        errs.push((w - plain).abs() / plain);
        eprintln!("first mode, {cells} cells: {w:.5} rad/s vs k sqrt(g h) = {plain:.5} ({:.4}%)", 100.0 * (w / plain - 1.0));
    }
    let order = (errs[0] / errs[2]).log2() / 2.0;
    eprintln!("observed order {order:.2}");
    assert!(errs[2] < 1e-3, "{errs:?}");
    assert!(order > 1.5, "{errs:?}");
    let wc = first_mode(100, true);
    eprintln!("corrected, 100 cells: {wc:.5} rad/s vs {exact:.5} ({:.4}%)", 100.0 * (wc / exact - 1.0));
    assert!((plain - 3.316).abs() < 1e-3 && (exact - 3.261).abs() < 1e-3);
    assert!((wc - exact).abs() / exact < 1e-3, "{wc}");
}

#[test]
fn small_roll_agrees_with_linear_sloshing_and_the_moment_two_ways() {
    let (amp, w) = (0.2f64.to_radians(), 2.0);
    let roll = |t: f64| [amp * (w * t).sin(), amp * w * (w * t).cos(), -amp * w * w * (w * t).sin()];
    let mut lin = LinearSloshingLiquid::new(LinearSloshingParams { damping: ModalDamping::None, ..Default::default() }).unwrap();
    let lr = drive(&mut lin, 8.0, 0.002, roll);
    let mut results = Vec::new();
    for corrected in [false, true] {
        let mut liq = sw(200, SwFriction::None, corrected);
        liq.initialize(0.0, roll(0.0)).unwrap();
        let dt = 0.002;
        let mut sr = Vec::new();
        let mut lv = vec![liq.model().vertical_angular_momentum()];
        for k in 0..4000 {
            let t = k as f64 * dt;
            let (a, b) = (roll(t), roll(t + dt));
            liq.advance(t, dt, RollKinematics { value: a, slope: [0, 1, 2].map(|j| (b[j] - a[j]) / dt) }).unwrap();
            lv.push(liq.model().vertical_angular_momentum());
            sr.push((t + dt, liq.moment(), vec![liq.variable(var(&liq, "moment_mean"))]));
        }
        // The vertical inertia's moment, centred: -dLv/dt at the step's end.
        let qv = |i: usize| if i + 1 < sr.len() { -(lv[i + 2] - lv[i]) / (2.0 * dt) } else { 0.0 };
        let rms = |f: &dyn Fn(usize) -> f64| ((0..sr.len()).map(|i| f(i).powi(2)).sum::<f64>() / sr.len() as f64).sqrt();
        let scale = rms(&|i| lr[i].1);
        let diff = rms(&|i| sr[i].1 - lr[i].1);
        eprintln!("forced 0.2 deg at 2 rad/s over 8 s, corrected {corrected}: RMS moment {scale:.5} N m, RMS difference from linear sloshing {:.3}%", 100.0 * diff / scale);
        // The static part (rho g b phi (L h y_c + L^3/12)) is common; the dynamic part is
        // where they differ: shallow water's hydrostatic pressure misses the vertical
        // inertia of the columns (see the module docs).
        let stat = |i: usize| 998.0 * G * 0.062 * (0.9 * 0.092 * (-0.47 + 0.046) + 0.9f64.powi(3) / 12.0) * roll(sr[i].0)[0];
        let dyn_scale = rms(&|i| lr[i].1 - stat(i));
        eprintln!("  RMS dynamic moment {dyn_scale:.5} N m: difference {:.2}% of it", 100.0 * diff / dyn_scale);
        let diff_v = rms(&|i| sr[i].1 + qv(i) - lr[i].1);
        eprintln!("  with the vertical inertia's moment -dLv/dt (centred, in the test): difference {:.2}% of the RMS moment", 100.0 * diff_v / scale);
        results.push(diff / scale);
    }
    // The model's own option, with the correction.
    let mut liq = ShallowWaterLiquid::new(ShallowWaterParams { friction: SwFriction::None, dispersion_correction: true, vertical_inertia: true, ..Default::default() }).unwrap();
    let sr = drive(&mut liq, 8.0, 0.002, roll);
    let rms = |f: &dyn Fn(usize) -> f64| ((0..sr.len()).map(|i| f(i).powi(2)).sum::<f64>() / sr.len() as f64).sqrt();
    let full = rms(&|i| sr[i].1 - lr[i].1) / rms(&|i| lr[i].1);
    eprintln!("corrected, with vertical_inertia: RMS difference from linear sloshing {:.2}%", 100.0 * full);
    results.push(full);
    assert!(results[0] < 0.16 && results[1] < 0.09 && results[2] < 0.035, "{results:?}");
}

#[test]
fn moment_two_ways_agree_at_large_amplitude_with_friction() {
    let (amp, w) = (4.0f64.to_radians(), 3.26);
    let roll = |t: f64| [amp * (w * t).sin(), amp * w * (w * t).cos(), -amp * w * w * (w * t).sin()];
    let mut liq = sw(100, SwFriction::Laminar, false);
    // The vertical velocity's angular momentum after each step, to take out of the balance.
    liq.initialize(0.0, roll(0.0)).unwrap();
    let dt = 0.002;
    let mut sr = Vec::new();
    let mut lv0 = liq.model().vertical_angular_momentum();
    for k in 0..3000 {
        let t = k as f64 * dt;
        let (a, b) = (roll(t), roll(t + dt));
        liq.advance(t, dt, RollKinematics { value: a, slope: [0, 1, 2].map(|j| (b[j] - a[j]) / dt) }).unwrap();
        let lv = liq.model().vertical_angular_momentum();
        let mut v: Vec<f64> = (0..liq.variables().len()).map(|i| liq.variable(i)).collect();
        v.push((lv - lv0) / dt);
        lv0 = lv;
        sr.push((t + dt, liq.moment(), v));
    }
    let iv = liq.variables().len();
    let (ib, im) = (var(&liq, "moment_balance"), var(&liq, "moment_mean"));
    let rms = |f: &dyn Fn(usize) -> f64| ((0..sr.len()).map(|i| f(i).powi(2)).sum::<f64>() / sr.len() as f64).sqrt();
    let scale = rms(&|i| sr[i].2[im]);
    let diff = rms(&|i| sr[i].2[ib] - sr[i].2[im]);
    let diff_v = rms(&|i| sr[i].2[ib] - sr[i].2[iv] - sr[i].2[im]);
    eprintln!("with the vertical velocity's angular momentum: RMS (balance - walls) {:.3}%", 100.0 * diff_v / scale);
    let min_depth = sr.iter().map(|r| r.2[var(&liq, "min_depth")]).fold(f64::INFINITY, f64::min);
    eprintln!("forced 4 deg at 3.26 rad/s, 6 s, 100 cells: RMS moment {scale:.4} N m, RMS (balance - walls) {:.3}% of it; smallest depth {min_depth:.4} m", 100.0 * diff / scale);
    assert!(diff / scale < 0.02, "{}", diff / scale);
}

#[test]
fn saved_state_repeats_a_step_bit_for_bit() {
    let mut liq = sw(60, SwFriction::Turbulent, true);
    let roll = |t: f64| [0.1 * (3.0 * t).sin(), 0.3 * (3.0 * t).cos(), -0.9 * (3.0 * t).sin()];
    drive(&mut liq, 1.0, 0.01, roll);
    let saved = liq.save();
    let bytes = slosh_fluid::encode_state(liq.model_name(), &saved).unwrap();
    let kin = RollKinematics { value: roll(1.0), slope: [0.3, -0.9, -2.7] };
    liq.advance(1.0, 0.01, kin).unwrap();
    let (q1, h1) = (liq.moment(), liq.model().depths().to_vec());
    let back = slosh_fluid::decode_state("shallow_water", &bytes).unwrap();
    liq.restore(&back).unwrap();
    liq.advance(1.0, 0.01, kin).unwrap();
    assert_eq!(q1.to_bits(), liq.moment().to_bits());
    assert!(h1.iter().zip(liq.model().depths()).all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// What the dispersion correction does to energy: a free first mode (1 mm, inviscid, 100
/// cells, 4 s) keeps its physical wave energy without the correction (to the scheme's
/// own dissipation); with it the physical energy swings by about (1 - alpha) of the
/// potential part, twice a period, around the same slow decay.
#[test]
fn dispersion_correction_swings_the_physical_energy_without_drift() {
    let mut swing = Vec::new();
    for corrected in [false, true] {
        let mut rest = sw(100, SwFriction::None, corrected);
        rest.initialize(0.0, [0.0; 3]).unwrap();
        let e_rest = rest.variable(var(&rest, "energy"));
        let mut liq = sw(100, SwFriction::None, corrected);
        let (x, k, dx) = (liq.model().centres().to_vec(), PI / 0.9, liq.model().dx());
        let h: Vec<f64> = x.iter().map(|&x| 0.092 + 1e-3 * ((k * (x + 0.5 * dx)).cos() - (k * (x - 0.5 * dx)).cos()) / (-k * dx)).collect();
        liq.model_mut().set_state(&h, &vec![0.0; 100]).unwrap();
        liq.initialize_from_state(0.0, [0.0; 3]);
        let ie = var(&liq, "energy");
        let e0 = liq.variable(ie) - e_rest;
        let mut e = Vec::new();
        for n in 0..2000 {
            liq.advance(n as f64 * 0.002, 0.002, RollKinematics::held([0.0; 3])).unwrap();
            e.push(liq.variable(ie) - e_rest);
        }
        // Over the last period: the swing, and the mean against the start.
        let tail = &e[e.len() - 950..];
        let (lo, hi) = tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| (a.0.min(v), a.1.max(v)));
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        eprintln!("free first mode, corrected {corrected}: wave energy {e0:.4e} J at 0; over the last period mean {:.4}, swing {:.4}% of the start", mean / e0, 100.0 * (hi - lo) / e0);
        swing.push(((hi - lo) / e0, mean / e0));
    }
    let alpha = { let kh = PI / 0.9 * 0.092; kh.tanh() / kh };
    assert!(swing[0].0 < 0.005, "{swing:?}");
    assert!((swing[1].0 - (1.0 - alpha)).abs() < 0.5 * (1.0 - alpha), "{swing:?} vs {}", 1.0 - alpha);
    assert!((swing[1].1 - swing[0].1).abs() < 0.02 && swing[0].1 > 0.95, "{swing:?}");
}

/// The liquid's `evaluations` variable is the model's own count: three per SSP-RK3 step
/// (two stages and the end state's evaluation), and one for the step's start unless the
/// end of the last step was already evaluated under the same roll, bit for bit (held
/// kinematics), which is then not repeated.
#[test]
fn evaluations_are_three_per_rk_step_and_the_start_is_not_evaluated_twice() {
    let mut liq = sw(100, SwFriction::Laminar, false);
    let (ev, sub) = (var(&liq, "evaluations"), var(&liq, "substeps"));
    let roll = |t: f64| [0.05 * (3.3 * t).sin(), 0.05 * 3.3 * (3.3 * t).cos(), -0.05 * 3.3 * 3.3 * (3.3 * t).sin()];
    liq.initialize(0.0, roll(0.0)).unwrap();
    let dt = 0.004;
    let (mut total, mut end, mut repeats) = (liq.model().evaluations(), roll(0.0), 0);
    for k in 0..200 {
        let t = k as f64 * dt;
        let (a, b) = (roll(t), roll(t + dt));
        // Every fourth step held at the last step's end, bit for bit.
        let kin = if k % 4 == 3 { RollKinematics::held(end) } else { RollKinematics { value: a, slope: [0, 1, 2].map(|j| (b[j] - a[j]) / dt) } };
        let repeat = kin.value.map(f64::to_bits) == end.map(f64::to_bits);
        assert!(repeat || k % 4 != 3);
        end = kin.at(dt);
        liq.advance(t, dt, kin).unwrap();
        let (e, s) = (liq.variable(ev), liq.variable(sub));
        assert_eq!(e, (liq.model().evaluations() - total) as f64, "step {k}");
        total = liq.model().evaluations();
        let start = if repeat { 0.0 } else { 1.0 };
        assert!(s >= 1.0 && e == 3.0 * s + start, "step {k}: {e} evaluations, {s} steps");
        repeats += repeat as usize;
    }
    // The held steps and the first (the start is the initialisation's roll).
    assert!(repeats >= 51, "{repeats}");
}

/// The second-order SSP-RK(3,2) option: a tilted liquid stays at rest with the exact
/// static moment (the well-balancing is the space discretisation's) in half as many
/// Runge-Kutta steps as SSP-RK3 over 10 ms coupling steps, and a free first mode on 100
/// cells keeps SSP-RK3's frequency to 1e-4 (measured: 4e-6).
#[test]
fn ssp_rk32_is_well_balanced_and_keeps_the_first_mode() {
    let p = |cells| ShallowWaterParams { cells, time_scheme: SwTimeScheme::SspRk32, ..Default::default() };
    let th = 5f64.to_radians();
    let mut liq = ShallowWaterLiquid::new(p(200)).unwrap();
    let rows = drive(&mut liq, 2.0, 0.01, |_| [th, 0.0, 0.0]);
    let exact = polygon_moment(th);
    let worst_q = rows.iter().map(|r| (r.1 - exact).abs()).fold(0.0, f64::max);
    assert!(worst_q < 1e-10 * exact.abs(), "{worst_q}");
    // 10 ms coupling steps: SSP-RK(3,2) takes half as many steps as SSP-RK3.
    let (sub, sub3) = (rows.last().unwrap().2[var(&liq, "substeps")], {
        let mut l3 = sw(200, SwFriction::Laminar, false);
        drive(&mut l3, 0.02, 0.01, |_| [th, 0.0, 0.0]).last().unwrap().2[var(&l3, "substeps")]
    });
    eprintln!("static tilt 5 deg, SSP-RK(3,2): worst |Q - exact| {worst_q:.2e} N m; RK steps per 10 ms: {sub} (SSP-RK3 {sub3})");
    assert!(sub < sub3 && sub >= 0.5 * sub3 - 1.0, "{sub} vs {sub3}");
    let (w32, s32) = first_mode_of(ShallowWaterLiquid::new(ShallowWaterParams { friction: SwFriction::None, ..p(100) }).unwrap());
    let (w3, s3) = first_mode_of(sw(100, SwFriction::None, false));
    eprintln!("first mode, 100 cells: SSP-RK(3,2) {w32:.6} rad/s in {s32} steps per 2 ms, SSP-RK3 {w3:.6} in {s3}");
    assert!((w32 / w3 - 1.0).abs() < 1e-4, "{w32} vs {w3}");
    assert!(s32 <= s3, "{s32} vs {s3}");
}
