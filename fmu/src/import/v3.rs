//! The FMI 3.0 co-simulation functions the importer calls, with their C signatures as
//! the standard's `fmi3FunctionTypes.h` gives them (written from its semantics), and the
//! importer's FMI 3.0 logger.
//!
//! FMI 3.0 booleans are C `bool`; value references are unique across types; the
//! logger takes the message as a finished string (not a format); and `fmi3DoStep`
//! reports through out-parameters whether the FMU asks for event handling or for the
//! end of the simulation, or returned early.

use std::ffi::{c_char, c_int, c_void, CStr};

use slosh_coupler::ValueRef;

use super::{status, Instance, LogSink, Origin, Ret, StepRefused};
use crate::error::FmuError;
use crate::fmi2::{FmuState, Status};

/// `fmi3Instance`.
type Inst = *mut c_void;
/// `fmi3FMUState`.
type State = *mut c_void;
type Vrs = *const u32;

/// `fmi3LogMessageCallback`.
pub(super) type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char);

/// The bound functions.
pub(super) struct Functions {
    pub set_debug_logging: unsafe extern "C" fn(Inst, bool, usize, *const *const c_char) -> c_int,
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
    ) -> Inst,
    pub free_instance: unsafe extern "C" fn(Inst),
    pub enter_initialization_mode: unsafe extern "C" fn(Inst, bool, f64, f64, bool, f64) -> c_int,
    pub exit_initialization_mode: unsafe extern "C" fn(Inst) -> c_int,
    pub terminate: unsafe extern "C" fn(Inst) -> c_int,
    pub get_float64: unsafe extern "C" fn(Inst, Vrs, usize, *mut f64, usize) -> c_int,
    pub set_float64: unsafe extern "C" fn(Inst, Vrs, usize, *const f64, usize) -> c_int,
    pub get_int32: unsafe extern "C" fn(Inst, Vrs, usize, *mut i32, usize) -> c_int,
    pub set_int32: unsafe extern "C" fn(Inst, Vrs, usize, *const i32, usize) -> c_int,
    pub get_int64: unsafe extern "C" fn(Inst, Vrs, usize, *mut i64, usize) -> c_int,
    pub set_int64: unsafe extern "C" fn(Inst, Vrs, usize, *const i64, usize) -> c_int,
    pub set_boolean: unsafe extern "C" fn(Inst, Vrs, usize, *const bool, usize) -> c_int,
    pub set_string: unsafe extern "C" fn(Inst, Vrs, usize, *const *const c_char, usize) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(Inst, *mut State) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(Inst, State) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(Inst, *mut State) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(Inst, State, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(Inst, State, *mut u8, usize) -> c_int,
    pub deserialize_fmu_state: unsafe extern "C" fn(Inst, *const u8, usize, *mut State) -> c_int,
    #[allow(clippy::type_complexity)]
    pub do_step: unsafe extern "C" fn(Inst, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
}

impl Functions {
    /// Binds every function above; a missing one is an error naming it.
    pub(super) fn bind(lib: &libloading::Library, path: &Origin) -> Result<Self, FmuError> {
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
unsafe extern "C" fn log_message(env: *mut c_void, status: c_int, category: *const c_char, message: *const c_char) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `LogSink` this importer passed at instantiation, alive
        // as long as the instance; the strings are the FMU's NUL-terminated ones.
        let sink = unsafe { &*(env as *const LogSink) };
        let text = |p: *const c_char| if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() };
        sink.push(format!("[{}] [{}] {}", Status::from_c(status).name_fmi3(), text(category), text(message)));
    });
}

/// A live FMI 3.0 co-simulation instance; `fmi3FreeInstance` when dropped (before the
/// library it came from is unloaded).
pub(super) struct V3 {
    f: Functions,
    instance: Inst,
}

// SAFETY: an FMI instance may be used from any thread as long as calls are not
// concurrent; the importer keeps it in a mutex.
unsafe impl Send for V3 {}

impl V3 {
    /// The function that instantiates.
    pub(super) const INSTANTIATE: &'static str = "fmi3InstantiateCoSimulation";

    /// Binds the functions of `lib` and instantiates a co-simulation instance (no event
    /// mode, no early return) with the importer's logger writing into `sink` (which must
    /// outlive the instance); `None` when the FMU returns a null instance.
    pub(super) fn instantiate(lib: &libloading::Library, origin: &Origin, name: &CStr, token: &CStr, resources: &CStr, logging_on: bool, sink: *const LogSink) -> Result<Option<Self>, FmuError> {
        let f = Functions::bind(lib, origin)?;
        // SAFETY: all strings are NUL-terminated and outlive the call; the sink outlives
        // the instance.
        let instance = unsafe {
            (f.instantiate)(name.as_ptr(), token.as_ptr(), resources.as_ptr(), false, logging_on, false, false, std::ptr::null(), 0, sink as *mut c_void, Some(log_message), std::ptr::null())
        };
        Ok((!instance.is_null()).then(|| Self { f, instance }))
    }
}

impl Drop for V3 {
    fn drop(&mut self) {
        // SAFETY: the instance came from this library's instantiate function and is freed once.
        unsafe { (self.f.free_instance)(self.instance) }
    }
}

// SAFETY (every method): the calls act on the live instance with arrays of the counts
// given, and on states this instance made.
impl Instance for V3 {
    fn major(&self) -> u32 {
        3
    }
    fn set_debug_logging(&self, on: bool, categories: &[*const c_char]) -> Ret {
        status("fmi3SetDebugLogging", unsafe { (self.f.set_debug_logging)(self.instance, on, categories.len(), categories.as_ptr()) })
    }
    fn set_real(&self, vr: ValueRef, x: f64) -> Ret {
        status("fmi3SetFloat64", unsafe { (self.f.set_float64)(self.instance, &vr, 1, &x, 1) })
    }
    fn get_real(&self, vr: ValueRef) -> Ret<f64> {
        let mut out = 0.0;
        status("fmi3GetFloat64", unsafe { (self.f.get_float64)(self.instance, &vr, 1, &mut out, 1) }).map(|_| out)
    }
    fn set_integer(&self, vr: ValueRef, wide: bool, x: i64) -> Ret {
        if wide {
            status("fmi3SetInt64", unsafe { (self.f.set_int64)(self.instance, &vr, 1, &x, 1) })
        } else {
            status("fmi3SetInt32", unsafe { (self.f.set_int32)(self.instance, &vr, 1, &(x as i32), 1) })
        }
    }
    fn get_integer(&self, vr: ValueRef, wide: bool) -> Ret<i64> {
        if wide {
            let mut out = 0i64;
            status("fmi3GetInt64", unsafe { (self.f.get_int64)(self.instance, &vr, 1, &mut out, 1) }).map(|_| out)
        } else {
            let mut out = 0i32;
            status("fmi3GetInt32", unsafe { (self.f.get_int32)(self.instance, &vr, 1, &mut out, 1) }).map(|_| out as i64)
        }
    }
    fn set_boolean(&self, vr: ValueRef, b: bool) -> Ret {
        status("fmi3SetBoolean", unsafe { (self.f.set_boolean)(self.instance, &vr, 1, &b, 1) })
    }
    fn set_string(&self, vr: ValueRef, s: &CStr) -> Ret {
        status("fmi3SetString", unsafe { (self.f.set_string)(self.instance, &vr, 1, &s.as_ptr(), 1) })
    }
    fn set_real_input_derivative(&self, _vr: ValueRef, _x: f64) -> Option<Ret> {
        None
    }
    fn enter_initialization(&self, start: f64) -> Ret {
        status("fmi3EnterInitializationMode", unsafe { (self.f.enter_initialization_mode)(self.instance, false, 0.0, start, false, 0.0) })
    }
    fn exit_initialization(&self) -> Ret {
        status("fmi3ExitInitializationMode", unsafe { (self.f.exit_initialization_mode)(self.instance) })
    }
    fn do_step(&self, t: f64, dt: f64) -> Result<(), StepRefused> {
        let (mut event, mut terminate, mut early, mut reached) = (false, false, false, t);
        let s = unsafe { (self.f.do_step)(self.instance, t, dt, true, &mut event, &mut terminate, &mut early, &mut reached) };
        status("fmi3DoStep", s).map_err(StepRefused::Call)?;
        if terminate {
            Err(StepRefused::Terminate { reached })
        } else if event {
            Err(StepRefused::Event)
        } else if early {
            Err(StepRefused::Early { reached })
        } else {
            Ok(())
        }
    }
    fn terminate(&self) {
        unsafe { (self.f.terminate)(self.instance) };
    }
    fn get_state(&self) -> Ret<FmuState> {
        let mut state: FmuState = std::ptr::null_mut();
        status("fmi3GetFMUState", unsafe { (self.f.get_fmu_state)(self.instance, &mut state) }).map(|_| state)
    }
    fn set_state(&self, state: FmuState) -> Ret {
        status("fmi3SetFMUState", unsafe { (self.f.set_fmu_state)(self.instance, state) })
    }
    fn free_state(&self, state: &mut FmuState) {
        unsafe { (self.f.free_fmu_state)(self.instance, state) };
    }
    fn serialize_state(&self, state: FmuState) -> Ret<Vec<u8>> {
        let mut size = 0usize;
        status("fmi3SerializedFMUStateSize", unsafe { (self.f.serialized_fmu_state_size)(self.instance, state, &mut size) })?;
        let mut buf = vec![0u8; size];
        status("fmi3SerializeFMUState", unsafe { (self.f.serialize_fmu_state)(self.instance, state, buf.as_mut_ptr(), size) }).map(|_| buf)
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Ret<FmuState> {
        let mut state: FmuState = std::ptr::null_mut();
        status("fmi3DeserializeFMUState", unsafe { (self.f.deserialize_fmu_state)(self.instance, bytes.as_ptr(), bytes.len(), &mut state) }).map(|_| state)
    }
}
