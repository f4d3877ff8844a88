//! The errors of FMU import and export.

use std::path::PathBuf;

/// An error of FMU import or export.
#[derive(Debug, thiserror::Error)]
pub enum FmuError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a readable zip archive.
    #[error("{path}: not an FMU (not a readable zip archive: {message})")]
    NotAZip {
        /// The file.
        path: PathBuf,
        /// The zip reader's message.
        message: String,
    },
    /// The archive has no `modelDescription.xml` at its root.
    #[error("{path}: the FMU has no modelDescription.xml")]
    NoModelDescription {
        /// The FMU.
        path: PathBuf,
    },
    /// `modelDescription.xml` is not well-formed or lacks something required.
    #[error("{path}: invalid modelDescription.xml{}: {message}", line.map(|l| format!(" (line {l})")).unwrap_or_default())]
    InvalidModelDescription {
        /// The FMU.
        path: PathBuf,
        /// The line in the XML, where known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The FMI version is neither 2.0 nor 3.x.
    #[error("{path}: FMI version {version:?} is not supported (2.0 and 3.0 are)")]
    UnsupportedVersion {
        /// The FMU.
        path: PathBuf,
        /// The `fmiVersion` attribute.
        version: String,
    },
    /// The FMU does not offer co-simulation.
    #[error("{path}: the FMU offers no co-simulation interface (only {kinds})")]
    UnsupportedKind {
        /// The FMU.
        path: PathBuf,
        /// What it offers.
        kinds: String,
    },
    /// No binary for this platform inside the FMU.
    #[error("{path}: no binary for platform {platform} (expected `{expected}`; the FMU has: {found})")]
    NoBinary {
        /// The FMU.
        path: PathBuf,
        /// The platform folder.
        platform: String,
        /// The entry looked for.
        expected: String,
        /// The binaries it has.
        found: String,
    },
    /// The shared library could not be loaded.
    #[error("{path}: cannot load the FMU's library: {message}")]
    Load {
        /// The library.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// A required FMI function is not exported by the library.
    #[error("{path}: {} does not export `{symbol}`, which FMI requires", member.as_ref().map(|m| format!("the FMU's library `{m}`")).unwrap_or_else(|| "the library".into()))]
    MissingSymbol {
        /// The `.fmu` (or the library file itself, when it is not inside one).
        path: PathBuf,
        /// The library's member inside the `.fmu` (`binaries/linux64/<id>.so`), if any.
        member: Option<String>,
        /// The function's name.
        symbol: String,
    },
    /// An FMI call returned an error or fatal status.
    #[error("{instance}: {function} returned {status}{}", if messages.is_empty() { String::new() } else { format!("; the FMU said: {}", messages.join(" | ")) })]
    Call {
        /// The instance.
        instance: String,
        /// The FMI function.
        function: &'static str,
        /// The status's name.
        status: &'static str,
        /// The FMU's log messages since the previous call.
        messages: Vec<String>,
    },
    /// A variable named in the set-up does not exist or has the wrong type.
    #[error("{instance}: {message}")]
    Variable {
        /// The instance.
        instance: String,
        /// What is wrong.
        message: String,
    },
    /// The PythonFMU runtime (libpython) could not be prepared.
    #[error("cannot prepare the Python runtime for a PythonFMU: {0}")]
    Python(String),
    /// Writing the FMU archive failed.
    #[error("{path}: cannot write the FMU: {message}")]
    Package {
        /// The archive.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}
