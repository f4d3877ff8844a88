//! The co-simulation core: the FMU-shaped component interface and the master that
//! steps connected components with a coupling scheme. It knows no physics.
//!
//! The physics crates depend on this one, not the other way round: `slosh-fluid`
//! turns any liquid model into a [`Component`] (`LiquidComponent`), `slosh-structure`
//! any roll model (`StructureComponent`); FMUs become components in `slosh-fmu`.
//!
//! Coupling: [`Scheme`] (explicit serial, explicit parallel, implicit), [`Predictor`]
//! of the interface values, [`ConvergenceMeasure`] and [`accelerators::Accelerator`]
//! for the implicit iteration, and [`stability`] for what theory says about them.
//! [`interface`] names the variables the liquid and the structure exchange (names
//! and units only; the core never reads them).
#![deny(missing_docs)]

pub mod accelerators;
mod component;
pub mod components;
mod convergence;
mod cosim;
mod error;
pub mod interface;
mod predictor;
pub mod stability;
mod system;

pub use accelerators::{Accelerator, AcceleratorConfig};
pub use component::{get_by_name, set_by_name, Causality, Component, SavedState, ValueRef, Variable};
pub use convergence::{ConvergenceMeasure, ResidualNorm};
pub use cosim::{Checkpoint, CoSimulation, Implicit, MasterState, OnNonConvergence, Scheme, StepReport};
pub use error::{ComponentError, CouplingError};
pub use predictor::Predictor;
pub use system::{Connection, Port, System};
