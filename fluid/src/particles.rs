//! Particles as a structure of arrays.

use nalgebra::SVector;
use rayon::prelude::*;

/// Particles per parallel piece of [`Particles::permute`] and [`Rates::permute`].
const CHUNK: usize = 2048;

/// Copies `src` into `dst` (same length) in parallel.
fn copy<T: Copy + Send + Sync>(dst: &mut Vec<T>, src: &[T]) {
    if dst.len() != src.len() {
        dst.clone_from(&src.to_vec());
        return;
    }
    dst.par_chunks_mut(4096).zip(src.par_chunks(4096)).for_each(|(d, s)| d.copy_from_slice(s));
}

/// Fluid particles: positions, velocities and densities in separate arrays, all of
/// the same mass. Fields are private; slices give access.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles<const D: usize> {
    x: Vec<SVector<f64, D>>,
    v: Vec<SVector<f64, D>>,
    rho: Vec<f64>,
    mass: f64,
}

impl<const D: usize> Particles<D> {
    /// Particles at `x` with densities `rho`, at rest, each of mass `mass`.
    pub fn new(x: Vec<SVector<f64, D>>, rho: Vec<f64>, mass: f64) -> Self {
        assert_eq!(x.len(), rho.len());
        let v = vec![SVector::zeros(); x.len()];
        Self { x, v, rho, mass }
    }
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// The particle mass (per unit depth in 2D) [kg/m^(3-D)].
    pub fn mass(&self) -> f64 {
        self.mass
    }
    /// Positions \[m\].
    pub fn x(&self) -> &[SVector<f64, D>] {
        &self.x
    }
    /// Velocities [m/s].
    pub fn v(&self) -> &[SVector<f64, D>] {
        &self.v
    }
    /// Densities [kg/m^3].
    pub fn rho(&self) -> &[f64] {
        &self.rho
    }
    /// Positions, mutable.
    pub fn x_mut(&mut self) -> &mut [SVector<f64, D>] {
        &mut self.x
    }
    /// Velocities, mutable.
    pub fn v_mut(&mut self) -> &mut [SVector<f64, D>] {
        &mut self.v
    }
    /// Densities, mutable.
    pub fn rho_mut(&mut self) -> &mut [f64] {
        &mut self.rho
    }
    /// All three arrays, mutable at once.
    pub fn split_mut(&mut self) -> (&mut [SVector<f64, D>], &mut [SVector<f64, D>], &mut [f64]) {
        (&mut self.x, &mut self.v, &mut self.rho)
    }
    /// Reorders every array by `perm` (new i = old perm\[i\]).
    pub fn permute(&mut self, perm: &[u32]) {
        // The three arrays in one parallel pass (one fork-join rather than three).
        let mut x = vec![SVector::zeros(); perm.len()];
        let mut v = vec![SVector::zeros(); perm.len()];
        let mut rho = vec![0.0; perm.len()];
        (x.par_chunks_mut(CHUNK), v.par_chunks_mut(CHUNK), rho.par_chunks_mut(CHUNK), perm.par_chunks(CHUNK)).into_par_iter().for_each(|(x, v, rho, perm)| {
            for (k, &i) in perm.iter().enumerate() {
                let i = i as usize;
                (x[k], v[k], rho[k]) = (self.x[i], self.v[i], self.rho[i]);
            }
        });
        (self.x, self.v, self.rho) = (x, v, rho);
    }
    /// Copies another set of the same size into this one without reallocating.
    pub fn copy_from(&mut self, o: &Self) {
        copy(&mut self.x, &o.x);
        copy(&mut self.v, &o.v);
        copy(&mut self.rho, &o.rho);
        self.mass = o.mass;
    }
}

/// Time derivatives of the particle state from one force evaluation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Rates<const D: usize> {
    /// Accelerations [m/s^2].
    pub a: Vec<SVector<f64, D>>,
    /// Density rates [kg/m^3/s].
    pub drho: Vec<f64>,
}

impl<const D: usize> Rates<D> {
    /// Zero rates for n particles.
    pub fn zeros(n: usize) -> Self {
        Self { a: vec![SVector::zeros(); n], drho: vec![0.0; n] }
    }
    /// Reorders by `perm`.
    pub fn permute(&mut self, perm: &[u32]) {
        // Both arrays in one parallel pass.
        let mut a = vec![SVector::zeros(); perm.len()];
        let mut drho = vec![0.0; perm.len()];
        (a.par_chunks_mut(CHUNK), drho.par_chunks_mut(CHUNK), perm.par_chunks(CHUNK)).into_par_iter().for_each(|(a, drho, perm)| {
            for (k, &i) in perm.iter().enumerate() {
                let i = i as usize;
                (a[k], drho[k]) = (self.a[i], self.drho[i]);
            }
        });
        (self.a, self.drho) = (a, drho);
    }
}
