//! The roll FMU's interface and exporter, without its C functions: the crate that the
//! FMU's library (`slosh-roll-fmu`, which re-exports it) and the `slosh` program that
//! writes the FMU both use.
//!
//! * [`interface`]: the FMU's variables, derived from the component it runs
//!   (`StructureComponent<SphericRoll>`), its settings ([`interface::Settings`]), its
//!   `modelDescription.xml` and documentation for FMI 2.0 and 3.0.
//! * [`export`]: the `.fmu` archive.
//!
//! It is a crate of its own because a program may link only one library that defines
//! the FMI C symbols: `slosh` links the liquid FMUs' library (for their interface),
//! so the roll FMU's interface must come without the roll library's symbols.
#![deny(missing_docs)]

pub mod export;
pub mod interface;
