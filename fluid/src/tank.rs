//! The rectangular tank in its own frame and the initial fill.
//!
//! Frame (SPEC): x along the bottom to the right, y up, origin at the rotation axis
//! O. The tank spans `x in [-L/2, L/2]`, `y in [bottom, bottom + height]`.

use nalgebra::{Vector2, Vector3};

/// A closed rectangular tank, centred on x = 0.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tank {
    /// Inner length along x \[m\].
    pub length: f64,
    /// Inner height \[m\].
    pub height: f64,
    /// y of the inner bottom relative to O \[m\] (negative: below O).
    pub bottom: f64,
}

impl Default for Tank {
    /// The SPHERIC Test 9 tank ([`slosh_spheric9::data`]).
    fn default() -> Self {
        let t = slosh_spheric9::data().tank;
        Self { length: t.length, height: t.height, bottom: t.bottom() }
    }
}

impl Tank {
    /// Lowest corner.
    pub fn lo(&self) -> Vector2<f64> {
        Vector2::new(-0.5 * self.length, self.bottom)
    }
    /// Highest corner.
    pub fn hi(&self) -> Vector2<f64> {
        Vector2::new(0.5 * self.length, self.bottom + self.height)
    }
    /// Whether a point is inside, with a tolerance `tol` beyond the walls.
    pub fn contains(&self, x: f64, y: f64, tol: f64) -> bool {
        let (lo, hi) = (self.lo(), self.hi());
        x >= lo.x - tol && x <= hi.x + tol && y >= lo.y - tol && y <= hi.y + tol
    }
    /// The level `c` of the free surface `u . r = c` (u = world up in tank coordinates,
    /// for a tank turned by `phi`) that holds the area `length * fill` (bisection on the
    /// clipped rectangle's area).
    pub fn surface_level(&self, phi: f64, fill: f64) -> f64 {
        let u = Vector2::new(phi.sin(), phi.cos());
        let target = self.length * fill;
        let corners = self.corners();
        let (mut a, mut b) = (-2.0 * (self.length + self.height) - 10.0, 2.0 * (self.length + self.height) + 10.0);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if clipped_area(&corners, u, m) < target {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }
    fn corners(&self) -> [Vector2<f64>; 4] {
        let (lo, hi) = (self.lo(), self.hi());
        [lo, Vector2::new(hi.x, lo.y), hi, Vector2::new(lo.x, hi.y)]
    }
}

/// Area of the convex polygon `poly` where `u . r <= c` (shoelace of the clipped polygon).
fn clipped_area(poly: &[Vector2<f64>], u: Vector2<f64>, c: f64) -> f64 {
    let mut out: Vec<Vector2<f64>> = Vec::new();
    for k in 0..poly.len() {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        let (dp, dq) = (u.dot(&p) - c, u.dot(&q) - c);
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0) != (dq < 0.0) && dp != dq {
            out.push(p + (q - p) * (dp / (dp - dq)));
        }
    }
    let mut a = 0.0;
    for k in 0..out.len() {
        let (p, q) = (out[k], out[(k + 1) % out.len()]);
        a += p.x * q.y - q.x * p.y;
    }
    0.5 * a.abs()
}

/// Wall (dummy) particles around the tank: `layers` rows outside each wall, corners
/// filled, at spacing `dx` across the wall and the nearest spacing that divides the
/// wall's length along it. Returns positions and volumes (per unit depth).
pub fn wall_particles(tank: &Tank, dx: f64, layers: usize) -> (Vec<Vector2<f64>>, Vec<f64>) {
    let (lo, hi) = (tank.lo(), tank.hi());
    let nb = (tank.length / dx).round().max(1.0) as usize;
    let sb = tank.length / nb as f64;
    let ns = (tank.height / dx).round().max(1.0) as usize;
    let ss = tank.height / ns as f64;
    let mut x = Vec::new();
    let mut vol = Vec::new();
    for k in 0..layers {
        let off = (k as f64 + 0.5) * dx;
        for i in 0..nb {
            let xi = lo.x + (i as f64 + 0.5) * sb;
            x.push(Vector2::new(xi, lo.y - off));
            x.push(Vector2::new(xi, hi.y + off));
            vol.extend([sb * dx, sb * dx]);
        }
        for j in 0..ns {
            let yj = lo.y + (j as f64 + 0.5) * ss;
            x.push(Vector2::new(lo.x - off, yj));
            x.push(Vector2::new(hi.x + off, yj));
            vol.extend([ss * dx, ss * dx]);
        }
        for l in 0..layers {
            let off2 = (l as f64 + 0.5) * dx;
            for (cx, cy) in [(lo.x - off, lo.y - off2), (hi.x + off, lo.y - off2), (lo.x - off, hi.y + off2), (hi.x + off, hi.y + off2)] {
                x.push(Vector2::new(cx, cy));
                vol.push(dx * dx);
            }
        }
    }
    (x, vol)
}

/// Wall particles of a channel periodic along x: `layers` rows below the bottom and
/// above the top only, at the spacing dividing the length.
pub fn channel_walls(tank: &Tank, dx: f64, layers: usize) -> (Vec<Vector2<f64>>, Vec<f64>) {
    let (lo, hi) = (tank.lo(), tank.hi());
    let nb = (tank.length / dx).round().max(1.0) as usize;
    let sb = tank.length / nb as f64;
    let mut x = Vec::new();
    for k in 0..layers {
        let off = (k as f64 + 0.5) * dx;
        for i in 0..nb {
            let xi = lo.x + (i as f64 + 0.5) * sb;
            x.push(Vector2::new(xi, lo.y - off));
            x.push(Vector2::new(xi, hi.y + off));
        }
    }
    let vol = vec![sb * dx; x.len()];
    (x, vol)
}

/// Fluid particle positions on a lattice of spacing about `dx` (the nearest spacing
/// dividing the tank's length along x, `dx` in y), below the free surface that is
/// level in the world for the tank turned by `phi` and holds `length * fill` of area.
/// Also returns, for each particle, its depth below that surface along world up.
pub fn fill(tank: &Tank, dx: f64, fill: f64, phi: f64) -> (Vec<Vector2<f64>>, Vec<f64>) {
    fill_column(tank, dx, fill, phi, None)
}

/// As [`fill`], but with `width = Some(w)` only a column `w` wide against the left
/// wall is filled (to the height `fill`, the tank level; a dam break).
pub fn fill_column(tank: &Tank, dx: f64, fill: f64, phi: f64, width: Option<f64>) -> (Vec<Vector2<f64>>, Vec<f64>) {
    let lo = tank.lo();
    let nb = (tank.length / dx).round().max(1.0) as usize;
    let sb = tank.length / nb as f64;
    let ny = (tank.height / dx + 1e-9).floor() as usize;
    let u = Vector2::new(phi.sin(), phi.cos());
    let c = if width.is_some() { lo.y + fill } else { tank.surface_level(phi, fill) };
    let x_max = width.map_or(f64::INFINITY, |w| lo.x + w);
    let mut x = Vec::new();
    let mut depth = Vec::new();
    for j in 0..ny {
        for i in 0..nb {
            let p = Vector2::new(lo.x + (i as f64 + 0.5) * sb, lo.y + (j as f64 + 0.5) * dx);
            let d = c - u.dot(&p);
            if d > 0.0 && p.x < x_max {
                x.push(p);
                depth.push(d);
            }
        }
    }
    (x, depth)
}

/// Coordinates of one axis of the 3D wall lattice: `layers` points outside each end at
/// spacing `dx` across the wall, and `n` points inside at the spacing `len / n`; each
/// with its spacing (the particle's extent along the axis).
fn wall_axis(lo: f64, len: f64, n: usize, dx: f64, layers: usize) -> Vec<(f64, f64, bool)> {
    let s = len / n as f64;
    let mut out = Vec::with_capacity(n + 2 * layers);
    for k in (0..layers).rev() {
        out.push((lo - (k as f64 + 0.5) * dx, dx, false));
    }
    for i in 0..n {
        out.push((lo + (i as f64 + 0.5) * s, s, true));
    }
    for k in 0..layers {
        out.push((lo + len + (k as f64 + 0.5) * dx, dx, false));
    }
    out
}

/// Wall (dummy) particles of the closed 3D box: the tank's rectangle extruded over
/// `z in [-depth/2, depth/2]`, with `layers` layers outside all six faces (bottom, lid,
/// left, right, front, back), edges and corners filled. Along each axis the spacing is
/// `dx` across a wall and the nearest spacing dividing the inner extent along it (the
/// 2D walls' rule, [`wall_particles`], in each direction); a particle's volume is the
/// product of its three spacings.
///
/// `reach` leaves out the wall particles the liquid can never reach: with
/// `reach = Some(r)` the liquid is held to `y <= bottom + r` (the solver stops with an
/// error if a particle rises above it), and every wall particle at
/// `y >= bottom + r + support` is dropped. Those are farther than the kernel support
/// from any place the liquid may be, so they never enter a sum: the forces, the moment
/// and the pressures are the same as with every wall particle. `None` keeps them all,
/// the lid included.
pub fn box_wall_particles(tank: &Tank, depth: f64, dx: f64, layers: usize, reach: Option<(f64, f64)>) -> (Vec<Vector3<f64>>, Vec<f64>) {
    box_walls(tank, depth, dx, layers, layers, reach)
}

/// The wall particles of [`box_wall_particles`] without the front and back faces, for
/// a tank periodic along z with the period `depth`: the bottom, lid, left and right
/// walls (edges included) over the `round(depth / dx)` layers of the fill across
/// `z in [-depth/2, depth/2]`, once; `reach` as there.
pub fn box_wall_particles_periodic_z(tank: &Tank, depth: f64, dx: f64, layers: usize, reach: Option<(f64, f64)>) -> (Vec<Vector3<f64>>, Vec<f64>) {
    box_walls(tank, depth, dx, layers, 0, reach)
}

fn box_walls(tank: &Tank, depth: f64, dx: f64, layers: usize, layers_z: usize, reach: Option<(f64, f64)>) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let (lo, _) = (tank.lo(), tank.hi());
    let ax = wall_axis(lo.x, tank.length, (tank.length / dx).round().max(1.0) as usize, dx, layers);
    let ay = wall_axis(lo.y, tank.height, (tank.height / dx).round().max(1.0) as usize, dx, layers);
    let az = wall_axis(-0.5 * depth, depth, (depth / dx).round().max(1.0) as usize, dx, layers_z);
    let y_max = reach.map_or(f64::INFINITY, |(r, support)| tank.bottom + r + support);
    let mut x = Vec::new();
    let mut vol = Vec::new();
    for &(zk, sz, iz) in &az {
        for &(yj, sy, iy) in &ay {
            if yj >= y_max {
                continue;
            }
            for &(xi, sx, ix) in &ax {
                if ix && iy && iz {
                    continue;
                }
                x.push(Vector3::new(xi, yj, zk));
                vol.push(sx * sy * sz);
            }
        }
    }
    (x, vol)
}

/// The 3D fill: the 2D lattice of [`fill`] (below the surface level in the world for
/// the tank turned by `phi`, holding `length * fill` of area) repeated over
/// `round(depth / dx)` layers across `z in [-depth/2, depth/2]`. Also returns each
/// particle's depth below the surface along world up.
pub fn fill_box(tank: &Tank, depth: f64, dx: f64, fill_depth: f64, phi: f64) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let (x2, d2) = fill(tank, dx, fill_depth, phi);
    let nz = (depth / dx).round().max(1.0) as usize;
    let sz = depth / nz as f64;
    let mut x = Vec::with_capacity(x2.len() * nz);
    let mut d = Vec::with_capacity(x2.len() * nz);
    for k in 0..nz {
        let z = -0.5 * depth + (k as f64 + 0.5) * sz;
        for (p, &dd) in x2.iter().zip(&d2) {
            x.push(Vector3::new(p.x, p.y, z));
            d.push(dd);
        }
    }
    (x, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn level_fill_holds_the_area() {
        let t = Tank::default();
        let c = t.surface_level(0.0, 0.092);
        assert!((c - (t.bottom + 0.092)).abs() < 1e-12);
        let (x, _) = fill(&t, 0.0046, 0.092, 0.0);
        assert_eq!(x.len(), (0.9f64 / 0.0046).round() as usize * 20);
        // Tilted: the area below the surface is unchanged.
        let c10 = t.surface_level(0.2, 0.092);
        assert!((clipped_area(&t.corners(), Vector2::new(0.2f64.sin(), 0.2f64.cos()), c10) - 0.9 * 0.092).abs() < 1e-12);
    }

    /// The 3D box: its wall particles fill the shell `layers` thick around all six
    /// faces exactly (count and total volume), none inside the tank; the fill is the 2D
    /// lattice times the layers across the depth.
    #[test]
    fn box_walls_cover_six_faces_and_reach_drops_only_the_far_ones() {
        let t = Tank::default();
        let (depth, dx, layers) = (0.062, 0.092 / 8.0, 4usize);
        let (x, vol) = box_wall_particles(&t, depth, dx, layers, None);
        let (nx, ny, nz) = ((0.9f64 / dx).round() as usize, (0.508f64 / dx).round() as usize, (depth / dx).round() as usize);
        let n_all = (nx + 2 * layers) * (ny + 2 * layers) * (nz + 2 * layers) - nx * ny * nz;
        assert_eq!(x.len(), n_all);
        let l = layers as f64 * dx;
        let shell = (0.9 + 2.0 * l) * (0.508 + 2.0 * l) * (depth + 2.0 * l) - 0.9 * 0.508 * depth;
        let v: f64 = vol.iter().sum();
        assert!((v - shell).abs() < 1e-9 * shell, "{v} vs {shell}");
        assert!(x.iter().all(|p| !(p.x.abs() < 0.45 && p.y > t.bottom && p.y < t.bottom + 0.508 && p.z.abs() < 0.5 * depth)));
        // Every face is there: the lid's outer layer and the front wall's.
        assert!(x.iter().any(|p| p.y > t.bottom + 0.508 + (layers as f64 - 1.0) * dx));
        assert!(x.iter().any(|p| p.z < -0.5 * depth - (layers as f64 - 1.0) * dx && p.y > 0.0));
        // A reach of 0.2 m with a support of 3.2 dx keeps exactly the rows below 0.2 m + support.
        let support = 3.2 * dx;
        let (xr, _) = box_wall_particles(&t, depth, dx, layers, Some((0.2, support)));
        let cut = t.bottom + 0.2 + support;
        assert_eq!(xr.len(), x.iter().filter(|p| p.y < cut).count());
        assert!(xr.len() < x.len() / 2, "{} of {}", xr.len(), x.len());
        let (f, d) = fill_box(&t, depth, dx, 0.092, 0.0);
        assert_eq!(f.len(), nx * 8 * nz);
        assert!(d.iter().all(|&d| d > 0.0 && d < 0.092));
    }
}
