//! FMI co-simulation for slosh: export (FMI 2.0 and 3.0) and import (FMI 2.0 and 3.0).
//!
//! * [`fmi2`]: the C types of the interface, written from the standard.
//! * [`roll`] and [`export`]: the roll model's FMU, its `modelDescription.xml` and the
//!   `.fmu` archive (the library itself is the workspace crate `slosh-roll-fmu`).
//! * [`FmuComponent`]: any FMI 2.0 or 3.0 co-simulation FMU as a
//!   [`slosh_coupler::Component`].
#![deny(missing_docs)]

mod error;
pub mod export;
pub mod fmi2;
mod import;
pub mod roll;

pub use error::FmuError;
pub use import::{FmuComponent, ImportOptions, ModelDescription, ParamValue, ScalarVariable, VarType};
