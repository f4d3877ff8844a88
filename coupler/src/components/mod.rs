//! Adapters that turn models into [`crate::Component`]s: one generic adapter for every
//! liquid ([`LiquidComponent`] over [`slosh_fluid::Liquid`]), one for every roll model
//! ([`StructureComponent`]), and the prescribed signals.

mod liquid;
mod prescribed;
mod roll_inputs;
mod signal_table;
mod structure;

pub use liquid::LiquidComponent;
pub use prescribed::{PrescribedMotion, PrescribedRoll};
pub use signal_table::SignalTable;
pub use structure::{StructureComponent, STRUCTURE_OUTPUTS};
