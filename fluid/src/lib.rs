//! The liquid in the rolling tank: the [`Liquid`] trait, its models, and the one
//! adapter ([`LiquidComponent`]) that makes any of them a co-simulation component.
//!
//! | liquid model | type | what it is |
//! |---|---|---|
//! | `sph` | [`SphLiquid`] | weakly-compressible SPH (below), generic over the dimension |
//! | `shallow_water` | [`ShallowWaterLiquid`] | nonlinear depth-averaged flow (finite volumes) |
//! | `linear_sloshing` | [`LinearSloshingLiquid`] | linear potential-flow modes |
//! | `rigid_liquid` | [`RigidLiquid`] | the liquid frozen as a rigid body |
//!
//! Adding a liquid model is one file implementing [`Liquid`] plus one case-file entry.
//!
//! # The SPH solver
//!
//! Written dimension-generic (`const D: usize` over nalgebra's `SVector<f64, D>`); the
//! tank set-up ([`SphConfig`]) builds the 2D tank ([`SphConfig::build`]) or the 3D box
//! with real front and back walls ([`SphConfig::build_3d`]). Each physics part sits
//! behind its own trait with one implementation per file, named after the method:
//!
//! | role | trait | implementation |
//! |---|---|---|
//! | smoothing | [`Kernel`] | [`WendlandC2`] |
//! | pressure | [`EquationOfState`] | [`Tait`] |
//! | density diffusion | [`DensityDiffusion`] | [`Fourtakas2019`] |
//! | viscosity | [`Viscosity`] | [`Morris1997`] (laminar + optional Monaghan) |
//! | walls | [`WallBoundary`] | [`Adami2012`] |
//! | time stepping | [`Integrator`] | [`Symplectic`] (two evaluations a step), [`Pec`] (one); [`SphTimeScheme`] chooses |
//!
//! The solver works in the tank frame (walls at rest; gravity turned by -phi plus
//! the frame's Euler, centrifugal and Coriolis accelerations) and returns the liquid's
//! moment on the tank about the roll axis from the fluid-wall forces. Particles are a
//! structure of arrays, sorted by cell; neighbour lists are compressed rows with a
//! skin; forces are rayon gathers with reductions in index order, so one and two
//! threads give the same bits.
//!
//! The pair physics is written once: the physics traits' pair functions and the
//! fluid-fluid, fluid-wall and wall-sum terms (`pair.rs`) are generic over the lane type
//! ([`lanes::Real`]: one neighbour at a time as `f64`, four at once as [`lanes::F4`]),
//! and the one gather of each kind runs on either with the same bits. A new viscosity
//! model is one generic function.
#![deny(missing_docs)]

mod adami2012;
mod component;
mod config;
mod density_diffusion;
pub mod depth_friction;
pub mod linear_sloshing;
mod eos;
mod error;
mod fourtakas2019;
mod integrator;
mod kernel;
pub mod lanes;
pub mod liquid;
mod morris1997;
pub mod neighbours;
mod pair;
mod pec;
mod particles;
pub mod plates;
mod roll_inputs;
pub mod rigid_liquid;
pub mod shallow_water;
pub mod spec;
mod solver;
mod sph_liquid;
pub mod sps;
mod symplectic;
mod tait;
pub mod tank;
mod viscosity;
mod vtk;
mod wall;
mod wendland_c2;

pub use adami2012::Adami2012;
pub use component::LiquidComponent;
pub use config::{laplacian_lattice_moment, laplacian_lattice_moment_3d, SphConfig, TankSph};
pub use density_diffusion::DensityDiffusion;
pub use eos::EquationOfState;
pub use error::FluidError;
pub use fourtakas2019::Fourtakas2019;
pub use integrator::{Evaluate, Integrator, SphTimeScheme};
pub use kernel::Kernel;
pub use liquid::{decode_state, encode_state, Liquid, LiquidVariable, RollKinematics, VariableKind};
pub use morris1997::Morris1997;
pub use particles::{Particles, Rates};
pub use plates::PlateFlow;
pub use solver::{set_settle_progress, Counters, Kinematics, Lanes, PairMode, Parts, Settings, SettleProgress, Solver, SolverState};
pub use sph_liquid::{Snapshots, SphLiquid, SphLiquidState, TankSphD, PARTICLES, WALL_PARTICLES};
pub use linear_sloshing::{LinearSloshingLiquid, LinearSloshingState};
pub use rigid_liquid::{RigidLiquid, RigidLiquidParams, RigidLiquidState};
pub use spec::LiquidSpec;
pub use sps::{Sps, Turbulence, TurbulenceModel};
pub use shallow_water::{ShallowWater, ShallowWaterLiquid, ShallowWaterParams, ShallowWaterState, SwFriction, SwTimeScheme};
pub use pec::Pec;
pub use symplectic::Symplectic;
pub use tait::Tait;
pub use tank::Tank;
pub use viscosity::Viscosity;
pub use vtk::{write_pvd, write_vtk, write_vtp, PointField};
pub use wall::{WallBoundary, WallState, WallSums};
pub use wendland_c2::WendlandC2;
