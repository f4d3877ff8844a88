//! FMI co-simulation for slosh: export (FMI 2.0 and 3.0) and import (FMI 2.0 and 3.0).
//!
//! * [`fmi2`] and [`fmi3`]: the C types of each version's interface (its own status
//!   type among them), written from the standards.
//! * [`export`] and [`describe`]: what writing an FMU takes, for any component (the
//!   FMI version, the library, its `modelDescription.xml` and the `.fmu` archive); the
//!   roll FMU (crate `slosh-roll-fmu`) and the liquid FMUs (`slosh-liquid-fmu`) derive
//!   their interfaces from their components and write their FMUs with it.
//! * [`slave`] and [`slave_c`]: the exporting side for any component,
//!   [`slave::ComponentSlave`] behind the FMI 2.0 and 3.0 C functions, ordinary generic
//!   functions in [`slave_c::fmi2`] and [`slave_c::fmi3`] (each version its own layer);
//!   a cdylib defines their `#[no_mangle]` symbols with [`export_fmi!`].
//! * [`FmuComponent`]: any FMI 2.0 or 3.0 co-simulation FMU as a
//!   [`slosh_coupler::Component`].
#![deny(missing_docs)]

mod error;
pub mod describe;
pub mod export;
pub mod fmi2;
pub mod fmi3;
mod import;
pub mod slave;
pub mod slave_c;

pub use error::FmuError;
pub use import::{check_library, FmuComponent, ImportOptions, ModelDescription, ParamValue, ScalarVariable, VarType};
