//! Oscillatory flow between two plates in 3D: the verification of the front and back
//! walls' boundary layer.
//!
//! The liquid fills the gap `z in [-b/2, b/2]` between two no-slip plates (the tank's
//! front and back walls, `b` = 62 mm in SPHERIC Test 9) and is periodic along x and y
//! (a box `n_periodic dx` on each side, no walls there, no gravity). A body force
//! `F cos(omega t)` per unit mass along x drives it. The exact periodic solution is
//!
//! ```text
//! u(z, t) = Re{ (F / (i omega)) (1 - cosh(k z) / cosh(k b / 2)) e^{i omega t} },   k = sqrt(i omega / nu),
//! ```
//!
//! the solution on which the 2D depth-friction model ([`crate::depth_friction`]) is
//! built: its depth average is `F / (i omega + Lambda(omega))`, `Lambda` the model's
//! friction coefficient. [`PlateFlow::build`] starts the particles on that exact profile
//! at `t = 0` (so the slowly decaying start-up transient of a start from rest, with the
//! time constant `b^2 / (pi^2 nu)`, 8 s for oil, is not there to wait out).

use nalgebra::{Complex, Vector3};

use crate::adami2012::Adami2012;
use crate::config::laplacian_lattice_moment_3d;
use crate::error::FluidError;
use crate::fourtakas2019::Fourtakas2019;
use crate::kernel::Kernel;
use crate::morris1997::Morris1997;
use crate::particles::Particles;
use crate::solver::{Kinematics, Parts, Settings, Solver};
use crate::sph_liquid::TankSphD;
use crate::integrator::SphTimeScheme;
use crate::sps::Turbulence;
use crate::tait::Tait;
use crate::tank::Tank;
use crate::wendland_c2::WendlandC2;

/// The oscillatory plate flow set-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateFlow {
    /// Distance between the plates \[m\].
    pub gap: f64,
    /// Particles across the gap.
    pub across: usize,
    /// Particles along each of the periodic x and y sides of the box (at least 8 at
    /// h = 1.6 dx, so that the period exceeds twice the search radius).
    pub n_periodic: usize,
    /// Liquid density [kg/m^3].
    pub rho0: f64,
    /// Kinematic viscosity [m^2/s].
    pub nu: f64,
    /// Amplitude of the body force per unit mass along x [m/s^2].
    pub force: f64,
    /// Its angular frequency [rad/s].
    pub omega: f64,
    /// Smoothing length over spacing.
    pub h_over_dx: f64,
    /// Sound speed [m/s].
    pub c0: f64,
    /// Density diffusion coefficient.
    pub delta: f64,
    /// Courant number.
    pub cfl: f64,
    /// The time scheme.
    pub time_scheme: SphTimeScheme,
    /// The turbulence closure ([`crate::sps`]); none by default.
    pub turbulence: Turbulence,
}

impl Default for PlateFlow {
    /// Glycerin's density (SPEC, [`slosh_spheric9::data`]; the viscosity rounded)
    /// between plates the tank's depth apart (62 mm) at the first sloshing frequency
    /// 2 pi / 1.9268 s, driven to about 1 cm/s, 16 particles across; sound speed
    /// 0.5 m/s, 50 times the largest speed (no gravity, so nothing else sets it).
    fn default() -> Self {
        let b = slosh_spheric9::data();
        Self {
            gap: b.tank.depth,
            across: 16,
            n_periodic: 8,
            rho0: b.liquid("glycerin").expect("the benchmark data holds glycerin").density,
            nu: 7.4e-4,
            force: 0.03,
            omega: 2.0 * std::f64::consts::PI / 1.9268,
            h_over_dx: 1.6,
            c0: 0.5,
            delta: 0.1,
            cfl: 0.25,
            time_scheme: SphTimeScheme::Symplectic,
            turbulence: Turbulence::none(),
        }
    }
}

fn bad(field: &str, value: f64, reason: &str) -> FluidError {
    FluidError::InvalidConfig { field: field.into(), value, reason: reason.into() }
}

impl PlateFlow {
    /// The particle spacing \[m\].
    pub fn dx(&self) -> f64 {
        self.gap / self.across as f64
    }

    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), FluidError> {
        let pos = |f: &str, v: f64| if v.is_finite() && v > 0.0 { Ok(()) } else { Err(bad(f, v, "must be positive")) };
        pos("gap", self.gap)?;
        pos("density", self.rho0)?;
        pos("viscosity", self.nu)?;
        pos("omega", self.omega)?;
        pos("h_over_dx", self.h_over_dx)?;
        pos("sound_speed", self.c0)?;
        pos("cfl", self.cfl)?;
        if !self.force.is_finite() {
            return Err(bad("force", self.force, "must be finite"));
        }
        if self.cfl > 1.0 {
            return Err(bad("cfl", self.cfl, "must not exceed 1"));
        }
        if !(self.delta >= 0.0 && self.delta <= 1.0) {
            return Err(bad("delta", self.delta, "must be in [0, 1]"));
        }
        if self.across < 4 {
            return Err(bad("across", self.across as f64, "at least 4 particles across the gap are needed"));
        }
        let radius = 2.0 * self.h_over_dx * 1.1;
        if (self.n_periodic as f64) <= 2.0 * radius {
            return Err(bad("n_periodic", self.n_periodic as f64, &format!("the periodic sides must be longer than twice the search radius ({:.2} dx)", 2.0 * radius)));
        }
        Ok(())
    }

    /// The complex amplitude of the exact velocity at `z` \[m/s\] (`u = Re(u^ e^{i omega t})`).
    pub fn exact_amplitude(&self, z: f64) -> Complex<f64> {
        let i = Complex::new(0.0, 1.0);
        let k = (i * self.omega / self.nu).sqrt();
        let a = Complex::new(self.force, 0.0) / (i * self.omega);
        a * (Complex::new(1.0, 0.0) - (k * z).cosh() / (k * (0.5 * self.gap)).cosh())
    }

    /// The exact velocity along x at `z` and time `t` \[m/s\].
    pub fn exact(&self, z: f64, t: f64) -> f64 {
        (self.exact_amplitude(z) * Complex::new(0.0, self.omega * t).exp()).re
    }

    /// The complex amplitude of the exact depth-averaged velocity,
    /// `(F / (i omega)) (1 - tanh(k b/2) / (k b/2))` \[m/s\].
    pub fn exact_mean_amplitude(&self) -> Complex<f64> {
        let i = Complex::new(0.0, 1.0);
        let k = (i * self.omega / self.nu).sqrt();
        let x = k * (0.5 * self.gap);
        Complex::new(self.force, 0.0) / (i * self.omega) * (Complex::new(1.0, 0.0) - x.tanh() / x)
    }

    /// Builds the solver: a cubic lattice `n_periodic x n_periodic x across` at the
    /// spacing `gap / across` (density `rho0`, no gravity), its velocities the exact
    /// profile at `t = 0`; wall particles of ceil(2h/dx) layers beyond each plate; the
    /// box periodic along x and y; the Morris laminar viscosity (lattice weight as in
    /// [`crate::SphConfig::build_3d`]) with no artificial viscosity.
    pub fn build(&self) -> Result<TankSphD<3>, FluidError> {
        self.validate()?;
        let dx = self.dx();
        let h = self.h_over_dx * dx;
        let side = self.n_periodic as f64 * dx;
        let tank = Tank { length: side, height: side, bottom: -0.5 * side };
        let lo = tank.lo();
        let eos = Tait::new(self.rho0, self.c0);
        let n = self.n_periodic;
        let mut x = Vec::with_capacity(n * n * self.across);
        for k in 0..self.across {
            let z = -0.5 * self.gap + (k as f64 + 0.5) * dx;
            for j in 0..n {
                for i in 0..n {
                    x.push(Vector3::new(lo.x + (i as f64 + 0.5) * dx, lo.y + (j as f64 + 0.5) * dx, z));
                }
            }
        }
        let layers = (2.0 * h / dx - 1e-9).ceil() as usize;
        let mut wx = Vec::new();
        for l in 0..layers {
            let off = 0.5 * self.gap + (l as f64 + 0.5) * dx;
            for z in [-off, off] {
                for j in 0..n {
                    for i in 0..n {
                        wx.push(Vector3::new(lo.x + (i as f64 + 0.5) * dx, lo.y + (j as f64 + 0.5) * dx, z));
                    }
                }
            }
        }
        let wv = vec![dx * dx * dx; wx.len()];
        let rho = vec![self.rho0; x.len()];
        let mass = self.rho0 * side * side * self.gap / x.len() as f64;
        let mut fluid = Particles::<3>::new(x, rho, mass);
        let xs = fluid.x().to_vec();
        for (p, v) in xs.iter().zip(fluid.v_mut().iter_mut()) {
            v.x = self.exact(p.z, 0.0);
        }
        let kernel = WendlandC2::<3>::new(h);
        let parts = Parts {
            kernel,
            eos,
            diffusion: Fourtakas2019::new(self.delta, h, self.c0, self.rho0),
            viscosity: Morris1997::new(self.nu / laplacian_lattice_moment_3d(h, dx), h, 0.0, self.c0),
            wall: Adami2012,
            integrator: self.time_scheme,
        };
        let set = Settings {
            tank,
            dx,
            gravity: 0.0,
            depth: self.gap,
            cfl: self.cfl,
            skin: 0.1 * kernel.support(),
            fixed_dt: None,
            period: [side, side, 0.0],
            extra_body: [0.0, 0.0],
            body_oscillation: [self.force, self.omega],
            depth_friction: [0.0, 0.0],
            reach: f64::INFINITY,
            turbulence: self.turbulence.closure(dx)?,
        };
        Solver::new(parts, set, fluid, wx, wv, Kinematics::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact profile vanishes at the plates, its depth average matches the
    /// depth-friction model's `F / (i omega + Lambda)`, and it solves
    /// `i omega u = F + nu u''` (finite differences).
    #[test]
    fn exact_profile_is_the_depth_friction_solution() {
        let p = PlateFlow { nu: 5e-5, ..Default::default() };
        assert!(p.exact_amplitude(0.5 * p.gap).norm() < 1e-12);
        let lam = crate::depth_friction::friction_coefficient(p.nu, p.gap, p.omega);
        let model = Complex::new(p.force, 0.0) / (Complex::new(0.0, p.omega) + lam);
        assert!((model - p.exact_mean_amplitude()).norm() < 1e-12 * model.norm(), "{model} vs {}", p.exact_mean_amplitude());
        let n = 20000;
        let mean: Complex<f64> = (0..n).map(|k| p.exact_amplitude(-0.5 * p.gap + (k as f64 + 0.5) * p.gap / n as f64)).sum::<Complex<f64>>() / n as f64;
        assert!((mean - p.exact_mean_amplitude()).norm() < 1e-6 * mean.norm());
        let (z, e) = (0.01, 1e-4);
        let d2 = (p.exact_amplitude(z + e) - p.exact_amplitude(z) * 2.0 + p.exact_amplitude(z - e)) / (e * e);
        let res = Complex::new(0.0, p.omega) * p.exact_amplitude(z) - p.force - d2 * p.nu;
        assert!(res.norm() < 1e-5 * p.force, "{res}");
    }

    #[test]
    fn bad_fields_are_named() {
        let e = PlateFlow { n_periodic: 7, ..Default::default() }.validate().unwrap_err().to_string();
        assert!(e.contains("n_periodic"), "{e}");
        let e = PlateFlow { nu: 0.0, ..Default::default() }.validate().unwrap_err().to_string();
        assert!(e.contains("viscosity"), "{e}");
        let e = PlateFlow { across: 3, ..Default::default() }.validate().unwrap_err().to_string();
        assert!(e.contains("across"), "{e}");
    }
}
