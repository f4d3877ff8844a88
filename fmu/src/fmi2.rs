//! The C types of the FMI 2.0 co-simulation interface, written from the semantics of
//! the standard's headers (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).
//!
//! Only what the exporter and the importer use is declared; the names follow the
//! standard's with the `fmi2` prefix dropped.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: an instance of the FMU, opaque to the importer.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's pointer handed back to the logger.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: a saved state, opaque to the importer.
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Real`.
pub type Real = f64;
/// `fmi2Integer`.
pub type Integer = c_int;
/// `fmi2Boolean` (an `int`: 0 false, 1 true).
pub type Boolean = c_int;
/// `fmi2Char`.
pub type Char = c_char;
/// `fmi2String`: a NUL-terminated string.
pub type FmiString = *const c_char;
/// `fmi2Byte`.
pub type Byte = c_char;

/// `fmi2True`.
pub const TRUE: Boolean = 1;
/// `fmi2False`.
pub const FALSE: Boolean = 0;

/// The platform tag returned by `fmi2GetTypesPlatform`.
pub const TYPES_PLATFORM: &[u8] = b"default\0";
/// The version returned by `fmi2GetVersion`.
pub const VERSION: &[u8] = b"2.0\0";

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// All well.
    Ok = 0,
    /// Something is not right, but the computation can go on.
    Warning = 1,
    /// The step was not carried out (co-simulation: repeat with a shorter step).
    Discard = 2,
    /// The call failed; the instance may still be reset or freed.
    Error = 3,
    /// The instance is unusable.
    Fatal = 4,
    /// An asynchronous step is still running.
    Pending = 5,
}

impl Status {
    /// The status from its C value; unknown values count as fatal.
    pub fn from_c(v: c_int) -> Self {
        match v {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            5 => Status::Pending,
            _ => Status::Fatal,
        }
    }

    /// The FMI 3.0 standard's name (`fmi3OK`, ...; FMI 3.0 has no pending status).
    pub fn name_fmi3(self) -> &'static str {
        match self {
            Status::Ok => "fmi3OK",
            Status::Warning => "fmi3Warning",
            Status::Discard => "fmi3Discard",
            Status::Error => "fmi3Error",
            Status::Fatal | Status::Pending => "fmi3Fatal",
        }
    }

    /// The name of the status in FMI `major` (2 or 3).
    pub fn name_in(self, major: u32) -> &'static str {
        if major == 3 {
            self.name_fmi3()
        } else {
            self.name()
        }
    }

    /// The standard's name (`fmi2OK`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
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

/// `fmi2Type`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmuType {
    /// Model exchange.
    ModelExchange = 0,
    /// Co-simulation.
    CoSimulation = 1,
}

/// `fmi2StatusKind`, the argument of the `fmi2Get*Status` functions.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StatusKind {
    /// The status of an asynchronous `fmi2DoStep`.
    DoStepStatus = 0,
    /// A string describing a pending step.
    PendingStatus = 1,
    /// The time of the last successful step.
    LastSuccessfulTime = 2,
    /// Whether the slave wants to end the simulation.
    Terminated = 3,
}

/// `fmi2CallbackLogger`: variadic in C (`message` is a printf format).
pub type CallbackLogger = Option<
    unsafe extern "C" fn(
        env: ComponentEnvironment,
        instance_name: FmiString,
        status: c_int,
        category: FmiString,
        message: FmiString,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory`.
pub type CallbackAllocateMemory = Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`.
pub type CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// `fmi2StepFinished`.
pub type StepFinished = Option<unsafe extern "C" fn(env: ComponentEnvironment, status: c_int)>;

/// `fmi2CallbackFunctions`: what the importer hands to `fmi2Instantiate`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CallbackFunctions {
    /// Message sink.
    pub logger: CallbackLogger,
    /// Memory allocation (the exporter here never uses it: Rust allocates).
    pub allocate_memory: CallbackAllocateMemory,
    /// Memory release.
    pub free_memory: CallbackFreeMemory,
    /// Asynchronous step completion (unused: steps are synchronous).
    pub step_finished: StepFinished,
    /// The importer's pointer handed back to the logger.
    pub component_environment: ComponentEnvironment,
}

/// The log categories the exported FMUs declare, with their descriptions.
pub const LOG_CATEGORIES: [(&str, &str); 5] = [
    ("logStatusWarning", "messages of calls that return fmi2Warning"),
    ("logStatusError", "messages of calls that return fmi2Error"),
    ("logStatusFatal", "messages of calls that return fmi2Fatal"),
    ("logCalls", "one line per interface call (debug)"),
    ("logAll", "every message"),
];
