//! The SPHERIC Test 9 tank held at a tilt: the moment of the liquid at rest.

/// A rectangular tank held at a fixed tilt, its liquid at rest with a level (world)
/// surface. Tank coordinates: x along the tank, y up the tank's walls, origin O on the
/// roll axis; the bottom at `y = bottom` (below O, negative), the lid at
/// `y = bottom + height`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiltedTank {
    /// Inner length along x [m].
    pub length: f64,
    /// Inner height [m].
    pub height: f64,
    /// Height of the bottom above O [m] (negative: below).
    pub bottom: f64,
    /// Depth of the liquid in the level tank [m].
    pub fill: f64,
    /// Density of the liquid [kg/m^3].
    pub rho: f64,
    /// Gravity [m/s^2].
    pub g: f64,
    /// Extent along z (front to back) [m]; 1 gives the moment per metre.
    pub depth: f64,
}

impl TiltedTank {
    /// The SPEC's tank with 92 mm of water (998 kg/m^3): 900 x 508 mm, the bottom 470 mm
    /// below O, 62 mm deep.
    pub fn spheric9_water() -> Self {
        Self { length: 0.9, height: 0.508, bottom: -0.47, fill: 0.092, rho: 998.0, g: crate::G, depth: 0.062 }
    }

    /// The liquid's cross-section at tilt `theta` [rad]: (area, centroid x, centroid y) in
    /// tank coordinates. The tank's rectangle is clipped by the horizontal (world) line
    /// whose height is found by bisection so that the area stays `length x fill`.
    pub fn liquid_polygon(&self, theta: f64) -> (f64, f64, f64) {
        let (l, b) = (self.length, self.bottom);
        // World up in tank coordinates.
        let u = (theta.sin(), theta.cos());
        let rect = [(-l / 2.0, b), (l / 2.0, b), (l / 2.0, b + self.height), (-l / 2.0, b + self.height)];
        let poly = |c: f64| {
            let mut out = Vec::new();
            for k in 0..4 {
                let (p, q) = (rect[k], rect[(k + 1) % 4]);
                let dp = u.0 * p.0 + u.1 * p.1 - c;
                let dq = u.0 * q.0 + u.1 * q.1 - c;
                if dp <= 0.0 {
                    out.push(p);
                }
                if (dp < 0.0) != (dq < 0.0) {
                    let s = dp / (dp - dq);
                    out.push((p.0 + s * (q.0 - p.0), p.1 + s * (q.1 - p.1)));
                }
            }
            // Shoelace: area and centroid.
            let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
            for k in 0..out.len() {
                let (p, q) = (out[k], out[(k + 1) % out.len()]);
                let cr = p.0 * q.1 - q.0 * p.1;
                a += cr;
                cx += (p.0 + q.0) * cr;
                cy += (p.1 + q.1) * cr;
            }
            if a == 0.0 {
                (0.0, 0.0, 0.0)
            } else {
                (a / 2.0, cx / (3.0 * a), cy / (3.0 * a))
            }
        };
        let (mut lo, mut hi) = (-1.0, 1.0);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if poly(m).0 < l * self.fill {
                lo = m;
            } else {
                hi = m;
            }
        }
        poly(0.5 * (lo + hi))
    }

    /// The moment about O of the liquid's weight at tilt `theta` [N m], the tank's sign
    /// convention (positive `theta` rolls the tank counter-clockwise; the moment is then
    /// positive too, destabilising): the weight `rho g A depth` at the liquid polygon's
    /// centroid.
    pub fn moment(&self, theta: f64) -> f64 {
        let (a, cx, cy) = self.liquid_polygon(theta);
        let w = self.rho * self.g * a * self.depth;
        // Weight in the tank frame: w (-sin theta, -cos theta) at (cx, cy); moment r x F.
        cx * (-w * theta.cos()) - cy * (-w * theta.sin())
    }

    /// The same moment in closed form, valid while the surface `fill - x tan(theta)` stays
    /// above the bottom and below the lid: the trapezoid's weight moment
    /// `rho g depth sin(theta) (L^3/12 + y_b h L + h^2 L/2 + tan^2(theta) L^3/24)`.
    /// `None` once the bottom comes dry or the liquid reaches the lid.
    pub fn moment_wet(&self, theta: f64) -> Option<f64> {
        let (l, h0, yb) = (self.length, self.fill, self.bottom);
        let t = theta.tan();
        if h0 - 0.5 * l * t.abs() <= 0.0 || h0 + 0.5 * l * t.abs() >= self.height {
            return None;
        }
        Some(self.rho * self.g * self.depth * theta.sin() * (l.powi(3) / 12.0 + yb * h0 * l + 0.5 * h0 * h0 * l + t * t * l.powi(3) / 24.0))
    }

    /// The slope of [`TiltedTank::moment`] at the level tank [N m/rad]: the free
    /// surface's lever `L^3/12` against the frozen fill's `-L h |y_c|`, the centroid
    /// `y_c = bottom + fill/2`: `rho g depth (L^3/12 + L h y_c)`.
    pub fn small_angle_slope(&self) -> f64 {
        let (l, h0) = (self.length, self.fill);
        self.rho * self.g * self.depth * (l.powi(3) / 12.0 + l * h0 * (self.bottom + 0.5 * h0))
    }

    /// The moment of a liquid linear in the tilt [N m]: [`TiltedTank::small_angle_slope`]
    /// times `theta`, what a first-order theory (the surface level in the world, the
    /// weight's lever to first order) gives at any tilt.
    pub fn moment_linear(&self, theta: f64) -> f64 {
        self.small_angle_slope() * theta
    }

    /// The moment about O of the fill frozen as it lies in the level tank, tilted with the
    /// tank by `theta` [N m]: the rectangle `length x fill`, its weight at its centroid
    /// `(0, bottom + fill/2)`, restoring (the opposite sign of `theta`) while the centroid
    /// is below O.
    pub fn moment_frozen(&self, theta: f64) -> f64 {
        let w = self.rho * self.g * self.length * self.fill * self.depth;
        let cy = self.bottom + 0.5 * self.fill;
        // Weight in the tank frame: w (-sin theta, -cos theta) at (0, cy); moment r x F.
        w * cy * theta.sin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two independent derivations agree while the bottom is wet; the SPEC's figure
    /// (+1.369 N m at 5 deg for water) and the small-angle slope.
    #[test]
    fn polygon_and_closed_form_agree_and_match_the_spec() {
        let t = TiltedTank::spheric9_water();
        for deg in [0.5f64, 2.0, 5.0, 10.0, -7.0] {
            let th = deg.to_radians();
            let (a, b) = (t.moment(th), t.moment_wet(th).unwrap());
            assert!((a - b).abs() < 1e-12 * b.abs(), "{deg} deg: {a} vs {b}");
            assert!(a * th > 0.0, "destabilising");
        }
        assert!((t.moment(5f64.to_radians()) - 1.369).abs() < 5e-4);
        // Past about 11.6 deg the bottom comes dry: no closed form, the polygon still.
        assert!(t.moment_wet(15f64.to_radians()).is_none());
        assert!(t.moment(15f64.to_radians()) > t.moment(10f64.to_radians()));
        let (a, _, _) = t.liquid_polygon(15f64.to_radians());
        assert!((a - 0.9 * 0.092).abs() < 1e-12);
    }

    /// The polygon's moment is destabilising, linear at small angles with the slope of
    /// [`TiltedTank::small_angle_slope`], and that slope is the free-surface lever
    /// `L^3/12 d rho g` against the frozen liquid's restoring `rho g L h d |y_c|`, with
    /// `y_c = -0.47 + 0.046` below O, written out.
    #[test]
    fn exact_tilt_moment_is_destabilising_and_small_angle_consistent() {
        let t = TiltedTank::spheric9_water();
        let (a, b) = (t.moment(0.01), t.moment(0.02));
        assert!(a > 0.0 && (b / a - 2.0).abs() < 0.01, "{a} {b}");
        let lin = 998.0 * 9.81 * 0.062 * (0.9f64.powi(3) / 12.0 - 0.9 * 0.092 * 0.424) * 0.01;
        assert!((a - lin).abs() < 0.01 * lin.abs(), "{a} vs {lin}");
        assert!((t.moment_linear(0.01) - lin).abs() < 1e-12 * lin, "{} vs {lin}", t.moment_linear(0.01));
        // The second-order terms: sin and the tan^2 of the closed form, under 1 % at 5 deg.
        let th = 5f64.to_radians();
        assert!((t.moment_linear(th) / t.moment(th) - 1.0).abs() < 0.01);
    }

    /// The frozen fill: the level tank's rectangle, 0.424 m below O, restoring, and at
    /// small angles the polygon's moment less the free surface's `L^3/12` lever.
    #[test]
    fn the_frozen_fill_restores_by_its_weight_below_o() {
        let t = TiltedTank::spheric9_water();
        let th = 5f64.to_radians();
        let w = 998.0 * 9.81 * 0.9 * 0.092 * 0.062;
        assert!((t.moment_frozen(th) - (-w * 0.424 * th.sin())).abs() < 1e-12 * w);
        assert!(t.moment_frozen(th) < 0.0 && t.moment_frozen(-th) > 0.0 && t.moment_frozen(0.0) == 0.0);
        let free = 998.0 * 9.81 * 0.062 * 0.9f64.powi(3) / 12.0;
        let e = 1e-3;
        assert!(((t.moment(e) - t.moment_frozen(e)) / e - free).abs() < 1e-3 * free);
    }
}
