//! The FMI 3.0 co-simulation functions the importer calls, with their C signatures as
//! the standard's `fmi3FunctionTypes.h` gives them (written from its semantics), and the
//! importer's FMI 3.0 logger.
//!
//! FMI 3.0 booleans are C `bool`; value references are unique across types; the
//! logger takes the message as a finished string (not a format); and `fmi3DoStep`
//! reports through out-parameters whether the FMU asks for event handling or for the
//! end of the simulation, or returned early.

use std::ffi::{c_char, c_int, c_void, CStr};

use crate::error::FmuError;
use crate::fmi2::Status;

/// `fmi3Instance`.
pub(super) type Instance = *mut c_void;
/// `fmi3FMUState`.
pub(super) type State = *mut c_void;
type Vrs = *const u32;

/// `fmi3LogMessageCallback`.
pub(super) type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// The bound functions.
pub(super) struct Functions {
    pub set_debug_logging: unsafe extern "C" fn(Instance, bool, usize, *const *const c_char) -> c_int,
    #[allow(clippy::type_complexity)]
    pub instantiate: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        Vrs,
        usize,
        *mut c_void,
        Option<LogMessage>,
        *const c_void,
    ) -> Instance,
    pub free_instance: unsafe extern "C" fn(Instance),
    pub enter_initialization_mode: unsafe extern "C" fn(Instance, bool, f64, f64, bool, f64) -> c_int,
    pub exit_initialization_mode: unsafe extern "C" fn(Instance) -> c_int,
    pub terminate: unsafe extern "C" fn(Instance) -> c_int,
    pub get_float64: unsafe extern "C" fn(Instance, Vrs, usize, *mut f64, usize) -> c_int,
    pub set_float64: unsafe extern "C" fn(Instance, Vrs, usize, *const f64, usize) -> c_int,
    pub get_int32: unsafe extern "C" fn(Instance, Vrs, usize, *mut i32, usize) -> c_int,
    pub set_int32: unsafe extern "C" fn(Instance, Vrs, usize, *const i32, usize) -> c_int,
    pub get_int64: unsafe extern "C" fn(Instance, Vrs, usize, *mut i64, usize) -> c_int,
    pub set_int64: unsafe extern "C" fn(Instance, Vrs, usize, *const i64, usize) -> c_int,
    pub set_boolean: unsafe extern "C" fn(Instance, Vrs, usize, *const bool, usize) -> c_int,
    pub set_string: unsafe extern "C" fn(Instance, Vrs, usize, *const *const c_char, usize) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(Instance, *mut State) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(Instance, State) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(Instance, *mut State) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Instance, State, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(Instance, State, *mut u8, usize) -> c_int,
    pub deserialize_fmu_state: unsafe extern "C" fn(Instance, *const u8, usize, *mut State) -> c_int,
    #[allow(clippy::type_complexity)]
    pub do_step: unsafe extern "C" fn(Instance, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
}

impl Functions {
    /// Binds every function above; a missing one is an error naming it.
    pub(super) fn bind(lib: &libloading::Library, path: &super::Origin) -> Result<Self, FmuError> {
        // Every field has the type the FMI 3.0 standard gives its function.
        macro_rules! sym {
            ($name:literal) => {
                fmi_symbol!(lib, path, $name)
            };
        }
        Ok(Self {
            set_debug_logging: sym!("fmi3SetDebugLogging"),
            instantiate: sym!("fmi3InstantiateCoSimulation"),
            free_instance: sym!("fmi3FreeInstance"),
            enter_initialization_mode: sym!("fmi3EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi3ExitInitializationMode"),
            terminate: sym!("fmi3Terminate"),
            get_float64: sym!("fmi3GetFloat64"),
            set_float64: sym!("fmi3SetFloat64"),
            get_int32: sym!("fmi3GetInt32"),
            set_int32: sym!("fmi3SetInt32"),
            get_int64: sym!("fmi3GetInt64"),
            set_int64: sym!("fmi3SetInt64"),
            set_boolean: sym!("fmi3SetBoolean"),
            set_string: sym!("fmi3SetString"),
            get_fmu_state: sym!("fmi3GetFMUState"),
            set_fmu_state: sym!("fmi3SetFMUState"),
            free_fmu_state: sym!("fmi3FreeFMUState"),
            serialized_fmu_state_size: sym!("fmi3SerializedFMUStateSize"),
            serialize_fmu_state: sym!("fmi3SerializeFMUState"),
            deserialize_fmu_state: sym!("fmi3DeserializeFMUState"),
            do_step: sym!("fmi3DoStep"),
        })
    }
}

/// The importer's FMI 3.0 logger: the message arrives formatted.
pub(super) unsafe extern "C" fn log_message(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `LogSink` this importer passed at instantiation, alive
        // as long as the instance; the strings are the FMU's NUL-terminated ones.
        let sink = unsafe { &*(env as *const super::LogSink) };
        let text = |p: *const c_char| if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() };
        sink.push(format!("[{}] [{}] {}", Status::from_c(status).name_fmi3(), text(category), text(message)));
    });
}
