//! Cell-linked list over particles sorted by cell, and flat (compressed-row)
//! neighbour lists built from it.

use nalgebra::SVector;
use rayon::prelude::*;

/// Rows per parallel piece of the list builds. On two threads a parallel loop ends when
/// its last piece does, so a piece must be short next to the loop (a row costs a scan of
/// 3^D cells, a fraction of a microsecond in 2D): 64 rows keep the wait at the end of a
/// build to some ten microseconds, and the 2850 rows of the 2D wall list in some 45 pieces.
const ROWS: usize = 64;

/// A uniform grid of cubic cells, padded by one cell on every side so that the
/// 3^D neighbour cells of an interior cell always exist.
#[derive(Clone, Debug)]
pub struct Grid<const D: usize> {
    origin: SVector<f64, D>,
    cell: f64,
    dims: [usize; D],
    strides: [usize; D],
    offsets: Vec<isize>,
}

impl<const D: usize> Grid<D> {
    /// A grid covering `[lo, hi]` with cells of side `cell` (at least the search radius).
    pub fn new(lo: SVector<f64, D>, hi: SVector<f64, D>, cell: f64) -> Self {
        let mut dims = [0usize; D];
        let mut strides = [0usize; D];
        let mut s = 1;
        for k in 0..D {
            dims[k] = ((hi[k] - lo[k]) / cell).ceil() as usize + 4;
            strides[k] = s;
            s *= dims[k];
        }
        let origin = lo - SVector::<f64, D>::repeat(1.5 * cell);
        let mut offsets = vec![0isize];
        for stride in strides {
            let mut next = Vec::new();
            for o in &offsets {
                for d in -1isize..=1 {
                    next.push(o + d * stride as isize);
                }
            }
            offsets = next;
        }
        offsets.sort_unstable();
        Self { origin, cell, dims, strides, offsets }
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.dims.iter().product()
    }

    /// The cell of a point, or `None` outside the interior of the grid.
    #[inline]
    pub fn cell_of(&self, x: &SVector<f64, D>) -> Option<usize> {
        let mut c = 0;
        for k in 0..D {
            let f = ((x[k] - self.origin[k]) / self.cell).floor();
            if !(f >= 1.0 && f < (self.dims[k] - 1) as f64) {
                return None;
            }
            c += f as usize * self.strides[k];
        }
        Some(c)
    }

    /// Linear offsets of the 3^D neighbour cells (including the cell itself), ascending.
    pub fn offsets(&self) -> &[isize] {
        &self.offsets
    }
}

/// Particles binned by cell: `order[start[c]..start[c+1]]` are the particles of cell c.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    /// First entry of each cell (length n_cells + 1).
    pub start: Vec<u32>,
    /// Particle cells, in particle order.
    pub cells: Vec<u32>,
}

impl CellList {
    /// Bins `x` into `grid` (counting sort). Returns the permutation that sorts the
    /// particles by cell (stable), or the index of a particle outside the grid.
    pub fn build<const D: usize>(grid: &Grid<D>, x: &[SVector<f64, D>]) -> Result<(Self, Vec<u32>), usize> {
        let nc = grid.n_cells();
        // The cells in parallel (u32::MAX outside the grid), the first outsider by index.
        let cells: Vec<u32> = x.par_iter().with_min_len(2048).map(|p| grid.cell_of(p).map_or(u32::MAX, |c| c as u32)).collect();
        if let Some(i) = cells.par_iter().with_min_len(2048).position_first(|&c| c == u32::MAX) {
            return Err(i);
        }
        let mut start = vec![0u32; nc + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for c in 0..nc {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut perm = vec![0u32; x.len()];
        for (i, &c) in cells.iter().enumerate() {
            perm[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Ok((Self { start, cells }, perm))
    }

    /// The cell list of the particles reordered by `perm` (new i = old `perm[i]`): the
    /// same cell starts, each particle's cell moved with it. With the permutation that
    /// [`CellList::build`] returned, this is what building from the sorted particles
    /// gives, without binning them again.
    pub fn permuted(self, perm: &[u32]) -> Self {
        let cells = perm.par_iter().with_min_len(2048).map(|&i| self.cells[i as usize]).collect();
        Self { start: self.start, cells }
    }
}

/// Neighbour lists in compressed rows: the neighbours of i are
/// `index[offset[i]..offset[i+1]]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourList {
    /// Row starts (length n + 1).
    pub offset: Vec<u32>,
    /// Neighbour indices.
    pub index: Vec<u32>,
}

impl NeighbourList {
    /// Neighbours of i.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.index[self.offset[i] as usize..self.offset[i + 1] as usize]
    }

    /// Total number of pairs stored.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// Whether no pairs are stored.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// The entries `(i, j)` for which `keep(i, j)` holds, each row in its order.
    pub fn filter_rows(&self, keep: impl Fn(usize, u32) -> bool + Sync) -> Self {
        let n = self.offset.len().saturating_sub(1);
        let counts: Vec<u32> = (0..n).into_par_iter().with_min_len(ROWS).map(|i| self.of(i).iter().filter(|&&j| keep(i, j)).count() as u32).collect();
        let offset = prefix_sums(&counts);
        let mut index = vec![0u32; offset[n] as usize];
        fill_rows(&offset, &mut index, |i, out| {
            let mut k = 0;
            for &j in self.of(i) {
                if keep(i, j) {
                    out[k] = j;
                    k += 1;
                }
            }
        });
        Self { offset, index }
    }

    /// For each query point `q[i]`, the points `x[j]` (binned in `cells`, which must be
    /// sorted by cell) with `|q_i - x_j| < radius`, excluding j == i when `same` is set.
    /// The order within a row is the cell order, then index order: deterministic and
    /// independent of the number of threads.
    ///
    /// With `period[k] > 0` coordinate k is periodic with that period (which must exceed
    /// twice the radius): each query is also made at its images `q +- period[k]` (and,
    /// with several periodic coordinates, at their combinations), in the order 0, -, +
    /// along each periodic coordinate, the last one innermost.
    pub fn build<const D: usize>(grid: &Grid<D>, cells: &CellList, x: &[SVector<f64, D>], q: &[SVector<f64, D>], radius: f64, same: bool, period: &[f64; 3])
        -> Self {
        let r2 = radius * radius;
        let offs = grid.offsets();
        let mut shifts = vec![[0.0f64; 3]];
        for k in 0..D {
            if period[k] > 0.0 {
                let mut next = Vec::with_capacity(3 * shifts.len());
                for s in &shifts {
                    for sh in [0.0, -1.0, 1.0] {
                        let mut t = *s;
                        t[k] = sh * period[k];
                        next.push(t);
                    }
                }
                shifts = next;
            }
        }
        let scan = |i: usize, out: &mut dyn FnMut(u32)| {
            for sh in &shifts {
                let mut p = q[i];
                for k in 0..D {
                    if sh[k] != 0.0 {
                        p[k] += sh[k];
                    }
                }
                let Some(c) = grid.cell_of(&p) else { continue };
                for &o in offs {
                    let cc = (c as isize + o) as usize;
                    let (a, b) = (cells.start[cc] as usize, cells.start[cc + 1] as usize);
                    for (j, xj) in x[a..b].iter().enumerate() {
                        let j = a + j;
                        if same && j == i {
                            continue;
                        }
                        if (p - xj).norm_squared() < r2 {
                            out(j as u32);
                        }
                    }
                }
            }
        };
        let n = q.len();
        let counts: Vec<u32> = (0..n)
            .into_par_iter()
            .with_min_len(ROWS)
            .map(|i| {
                let mut k = 0u32;
                scan(i, &mut |_| k += 1);
                k
            })
            .collect();
        let offset = prefix_sums(&counts);
        let mut index = vec![0u32; offset[n] as usize];
        fill_rows(&offset, &mut index, |i, out| {
            let mut k = 0;
            scan(i, &mut |j| {
                out[k] = j;
                k += 1;
            });
        });
        Self { offset, index }
    }
}

/// Row starts from row lengths: `[0, c0, c0 + c1, ...]`.
pub fn prefix_sums(counts: &[u32]) -> Vec<u32> {
    let mut offset = Vec::with_capacity(counts.len() + 1);
    offset.push(0u32);
    let mut s = 0u32;
    for c in counts {
        s += c;
        offset.push(s);
    }
    offset
}

/// Fills a flat array of rows (row i is `data[offset[i]..offset[i+1]]`) in parallel,
/// blocks of [`ROWS`] rows at a time: `fill(i, row)` writes row i. Which thread writes a
/// row does not change what is written, so the result is thread-count independent.
pub fn fill_rows<T: Send>(offset: &[u32], data: &mut [T], fill: impl Fn(usize, &mut [T]) + Sync) {
    let block = ROWS;
    let n = offset.len().saturating_sub(1);
    let mut slices = Vec::with_capacity(n / block + 1);
    let mut rest: &mut [T] = data;
    for b0 in (0..n).step_by(block) {
        let b1 = (b0 + block).min(n);
        let (head, tail) = rest.split_at_mut((offset[b1] - offset[b0]) as usize);
        slices.push((b0, b1, head));
        rest = tail;
    }
    slices.into_par_iter().for_each(|(b0, b1, out)| {
        let base = offset[b0];
        for i in b0..b1 {
            fill(i, &mut out[(offset[i] - base) as usize..(offset[i + 1] - base) as usize]);
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Compared with an O(N^2) search over random points, as sets per row.
    #[test]
    fn matches_brute_force() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 3000;
        let x: Vec<Vector2<f64>> = (0..n).map(|_| Vector2::new(rnd() * 0.9 - 0.45, rnd() * 0.2 - 0.47)).collect();
        let q: Vec<Vector2<f64>> = (0..500).map(|_| Vector2::new(rnd() * 0.9 - 0.45, rnd() * 0.2 - 0.47)).collect();
        let radius = 0.013;
        let grid = Grid::new(Vector2::new(-0.46, -0.48), Vector2::new(0.46, -0.26), radius * 1.05);
        let (unsorted, perm) = CellList::build(&grid, &x).unwrap();
        let xs: Vec<_> = perm.iter().map(|&i| x[i as usize]).collect();
        let (cl, perm2) = CellList::build(&grid, &xs).unwrap();
        assert!(perm2.iter().enumerate().all(|(i, &p)| p as usize == i), "sorted input stays in place");
        // Permuting the unsorted list gives the list of the sorted points, as the solver's
        // rebuild relies on.
        let moved = unsorted.permuted(&perm);
        assert_eq!((&moved.start, &moved.cells), (&cl.start, &cl.cells));
        for (pts, same) in [(&xs, true), (&q, false)] {
            let nl = NeighbourList::build(&grid, &cl, &xs, pts, radius, same, &[0.0; 3]);
            let mut total = 0;
            for (i, p) in pts.iter().enumerate() {
                let mut brute: Vec<u32> = (0..n)
                    .filter(|&j| !(same && j == i) && (p - xs[j]).norm_squared() < radius * radius)
                    .map(|j| j as u32)
                    .collect();
                let mut got = nl.of(i).to_vec();
                brute.sort_unstable();
                got.sort_unstable();
                assert_eq!(got, brute, "row {i}");
                total += got.len();
            }
            assert!(total > pts.len(), "the test must exercise real neighbours");
        }
        // A point outside the grid is reported.
        let bad = vec![Vector2::new(5.0, 0.0)];
        assert_eq!(CellList::build(&grid, &bad).unwrap_err(), 0);
    }

    /// Periodic along x and z (3D), the grid widened by the radius beyond the domain on
    /// the periodic axes (as the 3D solver does): every pair within the radius by the
    /// minimum image, each once, against an O(N^2) search.
    #[test]
    fn periodic_in_two_axes_matches_brute_force() {
        use nalgebra::Vector3;
        let mut seed = 777u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (lx, ly, lz, radius) = (0.1, 0.05, 0.06, 0.012);
        let x: Vec<Vector3<f64>> = (0..2000).map(|_| Vector3::new(rnd() * lx, rnd() * ly, rnd() * lz)).collect();
        let period = [lx, 0.0, lz];
        let grid = Grid::new(Vector3::new(-radius, 0.0, -radius), Vector3::new(lx + radius, ly, lz + radius), radius * 1.05);
        let (_, perm) = CellList::build(&grid, &x).unwrap();
        let xs: Vec<_> = perm.iter().map(|&i| x[i as usize]).collect();
        let (cl, _) = CellList::build(&grid, &xs).unwrap();
        let nl = NeighbourList::build(&grid, &cl, &xs, &xs, radius, true, &period);
        let img = |mut r: Vector3<f64>| {
            r.x -= lx * (r.x / lx).round();
            r.z -= lz * (r.z / lz).round();
            r
        };
        let mut seam = 0;
        for i in 0..xs.len() {
            let mut brute: Vec<u32> = (0..xs.len()).filter(|&j| j != i && img(xs[i] - xs[j]).norm_squared() < radius * radius).map(|j| j as u32).collect();
            let mut got = nl.of(i).to_vec();
            brute.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, brute, "row {i}");
            seam += got.iter().filter(|&&j| (xs[i] - xs[j as usize]).norm_squared() >= radius * radius).count();
        }
        assert!(seam > 100, "the test must find pairs across the seams ({seam})");
    }
}
