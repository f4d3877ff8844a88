//! Packs the roll FMU: `modelDescription.xml`, the library, the measured record and a
//! short documentation into a `.fmu` zip archive that follows the FMI rules (deflated
//! entries, forward slashes, `binaries/linux64/<modelIdentifier>.so` for FMI 2.0,
//! `binaries/x86_64-linux/` for FMI 3.0).
//!
//! The library is the cdylib of the workspace crate `slosh-roll-fmu`
//! (`libslosh_roll_fmu.so`). Cargo builds it together with the `slosh` program, which
//! depends on that crate and embeds it (see `slosh fmu export`); it also lies next to
//! the program in the build folder (`target/<profile>/` or its `deps/` folder), where
//! [`find_roll_library`] looks for it (the tests use that).

use std::path::{Path, PathBuf};


use crate::error::FmuError;
use crate::roll;

/// The file name Cargo gives the roll FMU's library on Linux.
pub const LIBRARY_FILE: &str = "libslosh_roll_fmu.so";

/// Where the roll FMU's library is expected, in search order, for a program at `exe`:
/// its folder, then that folder's `deps/` (where Cargo leaves the cdylib of a dependency).
pub fn library_candidates(exe: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    if let Some(dir) = exe.parent() {
        v.push(dir.join(LIBRARY_FILE));
        v.push(dir.join("deps").join(LIBRARY_FILE));
        // A test or bench executable lives in deps/ itself.
        if dir.file_name().is_some_and(|n| n == "deps") {
            if let Some(up) = dir.parent() {
                v.push(up.join(LIBRARY_FILE));
            }
        }
    }
    v
}

/// Finds the roll FMU's library next to the running program (see [`library_candidates`]);
/// the newest if several exist.
pub fn find_roll_library() -> Result<PathBuf, FmuError> {
    find_library(LIBRARY_FILE, "the roll FMU's")
}

/// Finds the library `file` next to the running program as [`find_roll_library`] does;
/// `what` names it in the error (`"the liquid FMU's"`).
pub fn find_library(file: &str, what: &str) -> Result<PathBuf, FmuError> {
    let exe = std::env::current_exe().map_err(|e| FmuError::Io { path: PathBuf::from("<current executable>"), source: e })?;
    let c: Vec<PathBuf> = library_candidates(&exe).into_iter().map(|p| p.with_file_name(file)).collect();
    // Both places can hold a copy (the folder when the crate was built on its own, deps/
    // when it was built for `slosh`): take the newest.
    let newest = c
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok().filter(|m| m.is_file()).map(|m| (m.modified().ok(), p)))
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| p.clone());
    newest.ok_or_else(|| FmuError::Load {
        path: c.first().cloned().unwrap_or_default(),
        message: format!(
            "{what} library was not found (looked in: {}); build it with `cargo build --release` (it is part of the workspace) or pass its path",
            c.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        ),
    })
}

/// Bytes embedded in a program (`slosh` carries the FMU libraries and the measured
/// record) written to `file` in a new temporary folder, for the exporter, which reads
/// and checks files; the folder goes when the returned guard is dropped.
pub fn write_embedded_file(bytes: &[u8], file: &str) -> Result<(tempfile::TempDir, PathBuf), FmuError> {
    let dir = tempfile::Builder::new().prefix("slosh-fmu-lib-").tempdir().map_err(io(Path::new(file)))?;
    let path = dir.path().join(file);
    std::fs::write(&path, bytes).map_err(io(&path))?;
    Ok((dir, path))
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FmuError + '_ {
    move |source| FmuError::Io { path: path.to_path_buf(), source }
}

/// The bytes of the library `lib` without its debug information: a copy stripped with
/// `strip --strip-debug` (binutils; the dynamic symbols, which FMI needs, stay). Without
/// a working `strip` program the library goes in unstripped, as built.
pub fn stripped_library(lib: &Path) -> Result<Vec<u8>, FmuError> {
    let dir = tempfile::Builder::new().prefix("slosh-strip-").tempdir().map_err(io(lib))?;
    let copy = dir.path().join(LIBRARY_FILE);
    let ok = std::process::Command::new("strip")
        .arg("--strip-debug")
        .arg(lib)
        .arg("-o")
        .arg(&copy)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        std::fs::read(&copy).map_err(io(&copy))
    } else {
        std::fs::read(lib).map_err(io(lib))
    }
}

/// The FMI version of an exported FMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0: `RollSdof.fmu`, `binaries/linux64/`.
    V2,
    /// FMI 3.0: `RollSdof-fmi3.fmu`, `binaries/x86_64-linux/`.
    V3,
}

/// Writes `<out_dir>/RollSdof.fmu` from the library `lib` and the mass-motion record
/// `table` (shipped as `resources/spheric9_T1-94_A100mm.csv`); returns the FMU's path.
pub fn write_roll_fmu(lib: &Path, table: &Path, out_dir: &Path) -> Result<PathBuf, FmuError> {
    write_roll_fmu_version(lib, table, out_dir, FmiVersion::V2)
}

/// Writes the roll FMU for FMI 2.0 or 3.0 (the same library serves both).
///
/// The library must export the FMI 2.0 and 3.0 functions (else
/// [`FmuError::MissingSymbol`] naming it, before anything is written); its debug
/// information is stripped for the FMU (see [`stripped_library`]).
pub fn write_roll_fmu_version(lib: &Path, table: &Path, out_dir: &Path, fmi: FmiVersion) -> Result<PathBuf, FmuError> {
    if !lib.is_file() {
        return Err(FmuError::Io { path: lib.to_path_buf(), source: std::io::Error::new(std::io::ErrorKind::NotFound, "the FMU library does not exist") });
    }
    crate::import::check_library(lib)?;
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
    crate::describe::write_archive(&out_dir.join(file), roll::MODEL_IDENTIFIER, fmi, md, binary, resources, documentation)
}
