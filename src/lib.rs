//! `slosh`: partitioned co-simulation of a rolling sloshing tank (SPHERIC Test 9), as
//! a library. The program `slosh` (`src/main.rs`) is a thin command line over it: it
//! parses the arguments and calls these modules.
//!
//! - [`case`]: the case file, typed and validated ([`case::Case::load_with`]).
//! - [`build`]: the case's components and the co-simulation that couples them.
//! - [`run`]: the run loop, its checkpoints and resume. [`run::run_with`] returns the
//!   summary and, when asked ([`run::RunOptions::record`]), the in-memory
//!   [`record::Record`] of the time series; the files a run writes (`timeseries.csv`,
//!   `coupling.csv`, `summary.json`, the plots) are observers of the loop
//!   ([`run::Observer`]), and a caller can add its own ([`run::run_observed`]).
//! - [`record`]: the time series of a run, in memory or read back from a run's folder.
//! - [`sweep`], [`identify`], [`benchmark`], [`stability`], [`analyse`], [`validate`]:
//!   the studies made of runs; [`reference`], [`plot`], [`moment_plot`], [`vv`]: their
//!   figures; [`limits`]: what a run will cost; [`bench`]: the solver's speed;
//!   [`fmu_cmd`]: FMU export.
//! - [`embed`]: the library as another program embeds it (the Python package): cases
//!   from JSON documents, runs in memory with components of the caller's in the slots.
//!
//! ```no_run
//! let case = slosh::case::Case::load_with(std::path::Path::new("cases/spheric9_water_linear.json"), &[])?;
//! let r = slosh::run::run(&case, std::path::Path::new("results/water_linear"), false)?;
//! let record = r.record.expect("run::run keeps the record");
//! let phi = record.series(slosh::record::Column::Phi)?;
//! println!("{} rows, last roll {} rad", record.len(), phi[phi.len() - 1]);
//! # Ok::<(), anyhow::Error>(())
//! ```
#![warn(missing_docs)]
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)] // units in brackets and <placeholders> are help text for clap

/// `println!` that drops what a closed stdout cannot take instead of panicking ([`out`]).
#[macro_export]
macro_rules! println {
    () => { $crate::out::stdout(format_args!("\n")) };
    ($($t:tt)*) => { $crate::out::stdout(format_args!("{}\n", format_args!($($t)*))) };
}
/// `print!` that drops what a closed stdout cannot take ([`out`]).
#[macro_export]
macro_rules! print {
    ($($t:tt)*) => { $crate::out::stdout(format_args!($($t)*)) };
}
/// `eprintln!` that drops what a closed stderr cannot take ([`out`]).
#[macro_export]
macro_rules! eprintln {
    () => { $crate::out::stderr(format_args!("\n")) };
    ($($t:tt)*) => { $crate::out::stderr(format_args!("{}\n", format_args!($($t)*))) };
}
/// `eprint!` that drops what a closed stderr cannot take ([`out`]).
#[macro_export]
macro_rules! eprint {
    ($($t:tt)*) => { $crate::out::stderr(format_args!($($t)*)) };
}

pub mod analyse;
pub mod bench;
pub mod benchmark;
pub mod build;
pub mod calibration;
pub mod case;
pub mod case_read;
pub mod drive;
pub mod embed;
pub mod fmu_cmd;
pub mod identify;
pub mod limits;
pub mod lock;
pub mod moment_plot;
pub mod num;
pub mod out;
pub mod plot;
pub mod record;
pub mod reference;
pub mod run;
pub mod stability;
pub mod sweep;
pub mod validate;
pub mod vv;
