//! Packs the roll FMU: `modelDescription.xml` ([`crate::interface`]), the library, the
//! measured record and a short documentation, into a `.fmu` archive written by
//! [`slosh_fmu::describe::write_archive`] (deflated entries, forward slashes,
//! `binaries/linux64/RollSdof.so` for FMI 2.0, `binaries/x86_64-linux/` for FMI 3.0).
//!
//! The library is this crate's cdylib (`libslosh_roll_fmu.so`). Cargo builds it
//! together with the `slosh` program, which depends on this crate and embeds it (see
//! `slosh fmu export`); it also lies next to the program in the build folder
//! (`target/<profile>/` or its `deps/` folder), where [`find_roll_library`] looks for it.

use std::path::{Path, PathBuf};

use slosh_fmu::export::{find_library, stripped_library, FmiVersion};
use slosh_fmu::FmuError;

use crate::interface as roll;

/// The file name Cargo gives the roll FMU's library on Linux.
pub const LIBRARY_FILE: &str = "libslosh_roll_fmu.so";

/// Finds the roll FMU's library next to the running program
/// ([`slosh_fmu::export::library_candidates`]); the newest if several exist.
pub fn find_roll_library() -> Result<PathBuf, FmuError> {
    find_library(LIBRARY_FILE, "the roll FMU's")
}

/// Writes `<out_dir>/RollSdof.fmu` (FMI 2.0) from the library `lib` and the mass-motion
/// record `table` (shipped as `resources/spheric9_T1-94_A100mm.csv`); returns its path.
pub fn write_roll_fmu(lib: &Path, table: &Path, out_dir: &Path) -> Result<PathBuf, FmuError> {
    write_roll_fmu_version(lib, table, out_dir, FmiVersion::V2)
}

/// Writes the roll FMU for FMI 2.0 (`RollSdof.fmu`) or 3.0 (`RollSdof-fmi3.fmu`): the
/// same library serves both.
///
/// The library must export the FMI 2.0 and 3.0 functions (else
/// [`FmuError::MissingSymbol`] naming it, before anything is written); its debug
/// information is stripped for the FMU (see [`stripped_library`]).
pub fn write_roll_fmu_version(lib: &Path, table: &Path, out_dir: &Path, fmi: FmiVersion) -> Result<PathBuf, FmuError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| FmuError::Io { path, source }
    };
    if !lib.is_file() {
        return Err(FmuError::Io { path: lib.to_path_buf(), source: std::io::Error::new(std::io::ErrorKind::NotFound, "the FMU library does not exist") });
    }
    slosh_fmu::check_library(lib)?;
    let binary = stripped_library(lib)?;
    let record = std::fs::read(table).map_err(io(table))?;
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let version = env!("CARGO_PKG_VERSION");
    let (file, md) = match fmi {
        FmiVersion::V2 => (format!("{}.fmu", roll::MODEL_IDENTIFIER), roll::model_description(version)),
        FmiVersion::V3 => (format!("{}-fmi3.fmu", roll::MODEL_IDENTIFIER), roll::model_description_fmi3(version)),
    };
    let documentation = roll::documentation_html_for(version, fmi == FmiVersion::V3);
    let resources = vec![(roll::TABLE_RESOURCE.to_string(), record)];
    slosh_fmu::describe::write_archive(&out_dir.join(file), roll::MODEL_IDENTIFIER, fmi, md, binary, resources, documentation)
}
