//! Components that need no physics: a table of signals played back as outputs.
//!
//! The physics crates own their adapters: `slosh_fluid::LiquidComponent` turns any
//! liquid model into a component, `slosh_structure::StructureComponent` any roll model.

mod signal_table;

pub use signal_table::SignalTable;
