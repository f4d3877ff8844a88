//! What exporting any FMU needs beside its `modelDescription.xml` and archive
//! ([`crate::describe`]): the FMI version ([`FmiVersion`]), finding an FMU library
//! that Cargo built next to the running program ([`find_library`]), writing one the
//! program embeds to a file ([`write_embedded_file`]), and its bytes without debug
//! information ([`stripped_library`]).
//!
//! The libraries are the cdylibs of the workspace crates `slosh-roll-fmu` and
//! `slosh-liquid-fmu`; each crate writes its own FMU (its interface is its component's).

use std::path::{Path, PathBuf};

use crate::error::FmuError;

/// Where an FMU library is expected, in search order, for a program at `exe`:
/// its folder, then that folder's `deps/` (where Cargo leaves the cdylib of a dependency).
pub fn library_candidates(exe: &Path, file: &str) -> Vec<PathBuf> {
    let mut v = Vec::new();
    if let Some(dir) = exe.parent() {
        v.push(dir.join(file));
        v.push(dir.join("deps").join(file));
        // A test or bench executable lives in deps/ itself.
        if dir.file_name().is_some_and(|n| n == "deps") {
            if let Some(up) = dir.parent() {
                v.push(up.join(file));
            }
        }
    }
    v
}

/// Finds the library `file` next to the running program (see [`library_candidates`]),
/// the newest if several exist; `what` names it in the error (`"the liquid FMU's"`).
pub fn find_library(file: &str, what: &str) -> Result<PathBuf, FmuError> {
    let exe = std::env::current_exe().map_err(|e| FmuError::Io { path: PathBuf::from("<current executable>"), source: e })?;
    let c: Vec<PathBuf> = library_candidates(&exe, file);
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
    let copy = dir.path().join(lib.file_name().unwrap_or(std::ffi::OsStr::new("library.so")));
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
    /// FMI 2.0: `<modelIdentifier>.fmu`, `binaries/linux64/`.
    V2,
    /// FMI 3.0: `<modelIdentifier>-fmi3.fmu`, `binaries/x86_64-linux/`.
    V3,
}
