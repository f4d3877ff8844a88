//! The integration tests of `slosh`, one test binary: each former test file is a module
//! here (its tests keep their names, under the module's: `fluid_cases::...`), so the
//! library and its dependencies are linked into one binary instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>`.
//!
//! The tests run as threads of one process, so none may change what the process shares:
//! no environment variables set, no current directory changed, no signal handlers or
//! settling-progress hooks installed in process; every test writes into its own
//! temporary folder or `fmu_common::scratch` folder of its own name. A `slosh` program
//! run by a test is a process of its own, which may be signalled.

mod common;
mod fmu_common;

mod analyse_cli;
mod at_rest;
mod bench_cli;
mod benchmark_cli;
mod cli_errors;
mod coupling_cli;
mod coupling_schemes;
mod empty_tank;
mod fluid_cases;
mod fmu_checks;
mod fmu_fmpy;
mod fmu_import;
mod fmu_liquid;
mod identify_cli;
mod library;
mod mutated_cases;
mod reference_fmus;
mod robust_cli;
mod shallow_water_cli;
mod slot_matrix;
mod sph_3d_cli;
mod sweep_cli;
mod validate_cli;
