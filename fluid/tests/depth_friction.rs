//! The front/back wall friction term inside the SPH solver against an exact solution.
//!
//! Body-force driven flow in a channel periodic along x between no-slip walls, with the
//! depth-averaged friction of walls `b` apart: `(1 + lambda_m) u_t = nu u_yy - lambda_d u + f`,
//! `u(0) = u(H) = 0`, from rest. Exact (sine series over odd n, k_n = n pi / H):
//!
//! `u = sum 4 f / (n pi (lambda_d + nu k_n^2)) sin(k_n y) (1 - exp(-(lambda_d + nu k_n^2) t / (1 + lambda_m)))`.
//!
//! At glycerin's viscosity in the 62 mm tank (lambda_d = 2.39 /s, lambda_m = 0.196 at
//! 3.26 rad/s) the friction lowers the steady centre-line speed by a quarter in a 30 mm channel and slows the
//! start-up by the added mass, so both parts of the term are checked.

use slosh_fluid::depth_friction::{coefficients, DepthFriction};
use slosh_fluid::{Kinematics, SphConfig};

#[test]
fn channel_flow_with_depth_friction_matches_the_exact_solution() {
    let (hh, nu, b, omega) = (0.03f64, 7.4e-4f64, 0.062f64, 3.26f64);
    let (lam_d, lam_m) = coefficients(nu, b, omega);
    assert!(lam_d > 2.0 && lam_m > 0.15, "glycerin coefficients {lam_d} {lam_m}");
    let f = 0.05;
    let cfg = SphConfig {
        tank: slosh_fluid::Tank { length: 0.018, height: hh, bottom: 0.0 },
        fill: hh,
        periodic_x: true,
        gravity: 0.0,
        extra_body: [f, 0.0],
        rho0: 1261.0,
        nu,
        dx: hh / 30.0,
        c0: 1.0,
        alpha: 0.0,
        depth: b,
        depth_friction: DepthFriction { enabled: true, omega: Some(omega) },
        ..Default::default()
    };
    assert_eq!(cfg.depth_friction_coefficients(), [lam_d, lam_m]);
    let mut s = cfg.build(Kinematics::held(0.0, 0.0, 0.0, 0.0)).unwrap();
    let pi = std::f64::consts::PI;
    let exact = |y: f64, t: f64| {
        (1..400)
            .step_by(2)
            .map(|n| {
                let k = n as f64 * pi / hh;
                let r = lam_d + nu * k * k;
                4.0 * f / (n as f64 * pi * r) * (k * y).sin() * (1.0 - (-r * t / (1.0 + lam_m)).exp())
            })
            .sum::<f64>()
    };
    let poiseuille_centre = f * hh * hh / (8.0 * nu);
    let steady_centre = exact(0.5 * hh, 1e3);
    assert!(steady_centre < 0.8 * poiseuille_centre, "friction should slow the flow: {steady_centre} vs {poiseuille_centre}");
    for t in [0.03, 0.1, 1.5] {
        s.advance_to(t).unwrap();
        let mut worst: f64 = 0.0;
        for (x, v) in s.particles().x().iter().zip(s.particles().v()) {
            worst = worst.max((v.x - exact(x.y, t)).abs() / steady_centre).max(v.y.abs() / steady_centre);
        }
        eprintln!(
            "depth friction channel t = {t} s: centre exact {:.5} m/s (no friction {:.5}), worst particle error {:.2}% of the steady centre speed",
            exact(0.5 * hh, t),
            poiseuille_centre,
            100.0 * worst
        );
        assert!(worst < 0.01, "t = {t} s: worst velocity error {:.2}%", 100.0 * worst);
    }
}
