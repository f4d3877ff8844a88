//! The C types of the FMI 3.0 co-simulation interface that the exporter uses, written
//! from the semantics of the standard's headers (`fmi3PlatformTypes.h`,
//! `fmi3FunctionTypes.h`): its own status type, the logger callback and the opaque
//! pointers. FMI 3.0's own `bool`, `double`, `int64_t` and `size_t` arguments are
//! Rust's `bool`, `f64`, `i64` and `usize`.

use std::ffi::{c_char, c_int, c_void};

/// `fmi3Instance`: an instance of the FMU, opaque to the importer.
pub type Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: the importer's pointer handed back to its callbacks.
pub type InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`: a saved state, opaque to the importer.
pub type FmuState = *mut c_void;
/// `fmi3ValueReference`.
pub type ValueReference = u32;
/// `fmi3String`: a NUL-terminated string.
pub type FmiString = *const c_char;

/// The version returned by `fmi3GetVersion`.
pub const VERSION: &std::ffi::CStr = c"3.0";

/// `fmi3Status` (FMI 3.0 has no pending status: steps are synchronous or return early).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// `fmi3OK`: all well.
    Ok = 0,
    /// `fmi3Warning`: something is not right, but the computation can go on.
    Warning = 1,
    /// `fmi3Discard`: the call was not carried out (a step: repeat it shorter, or stop).
    Discard = 2,
    /// `fmi3Error`: the call failed; the instance may still be reset or freed.
    Error = 3,
    /// `fmi3Fatal`: the instance is unusable.
    Fatal = 4,
}

impl Status {
    /// The standard's name (`fmi3OK`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi3OK",
            Status::Warning => "fmi3Warning",
            Status::Discard => "fmi3Discard",
            Status::Error => "fmi3Error",
            Status::Fatal => "fmi3Fatal",
        }
    }
}

impl From<crate::slave::Outcome> for Status {
    fn from(o: crate::slave::Outcome) -> Self {
        use crate::slave::Outcome;
        match o {
            Outcome::Ok => Status::Ok,
            Outcome::Warning => Status::Warning,
            Outcome::Discard => Status::Discard,
            Outcome::Error => Status::Error,
            Outcome::Fatal => Status::Fatal,
        }
    }
}

/// `fmi3LogMessageCallback` (not variadic: the message is already formatted).
pub type LogMessageCallback = unsafe extern "C" fn(env: InstanceEnvironment, status: c_int, category: FmiString, message: FmiString);

/// The log categories the exported FMI 3.0 FMUs declare, with their descriptions (the
/// names are those of FMI 2.0's [`crate::fmi2::LOG_CATEGORIES`], in the same order).
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusWarning", "messages of calls that return fmi3Warning"),
    ("logStatusError", "messages of calls that return fmi3Error"),
    ("logStatusFatal", "messages of calls that return fmi3Fatal"),
    ("logCalls", "one line per interface call (debug)"),
    ("logAll", "every message"),
];
