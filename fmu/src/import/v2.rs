//! The FMI 2.0 side of the importer: the functions it binds, the instance they act on
//! (freed when dropped), the logger, and the status inquiries after `fmi2Discard`.

use std::ffi::{c_char, c_int, c_void, CStr};

use slosh_coupler::ValueRef;

use super::{status, Instance, LogSink, Origin, Ret, StepRefused};
use crate::error::FmuError;
use crate::fmi2::{self, CallbackFunctions, FmuState, Status};

type F<T> = unsafe extern "C" fn(fmi2::Component) -> T;
type GetReal = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *mut f64) -> c_int;
type GetInt = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *mut c_int) -> c_int;
type GetStr = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *mut *const c_char) -> c_int;
type SetReal = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const f64) -> c_int;
type SetInt = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const c_int) -> c_int;
type SetStr = unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const *const c_char) -> c_int;
type StatusOf<T> = unsafe extern "C" fn(fmi2::Component, c_int, *mut T) -> c_int;

/// The bound FMI 2.0 co-simulation functions.
#[allow(dead_code)] // every function is bound (the standard requires them), not every one is called
pub(super) struct Functions {
    get_types_platform: unsafe extern "C" fn() -> *const c_char,
    get_version: unsafe extern "C" fn() -> *const c_char,
    set_debug_logging: unsafe extern "C" fn(fmi2::Component, c_int, usize, *const *const c_char) -> c_int,
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const CallbackFunctions,
        c_int,
        c_int,
    ) -> fmi2::Component,
    free_instance: unsafe extern "C" fn(fmi2::Component),
    setup_experiment: unsafe extern "C" fn(fmi2::Component, c_int, f64, f64, c_int, f64) -> c_int,
    enter_initialization_mode: F<c_int>,
    exit_initialization_mode: F<c_int>,
    terminate: F<c_int>,
    reset: F<c_int>,
    get_real: GetReal,
    get_integer: GetInt,
    get_boolean: GetInt,
    get_string: GetStr,
    set_real: SetReal,
    set_integer: SetInt,
    set_boolean: SetInt,
    set_string: SetStr,
    get_fmu_state: unsafe extern "C" fn(fmi2::Component, *mut FmuState) -> c_int,
    set_fmu_state: unsafe extern "C" fn(fmi2::Component, FmuState) -> c_int,
    free_fmu_state: unsafe extern "C" fn(fmi2::Component, *mut FmuState) -> c_int,
    serialized_fmu_state_size: unsafe extern "C" fn(fmi2::Component, FmuState, *mut usize) -> c_int,
    serialize_fmu_state: unsafe extern "C" fn(fmi2::Component, FmuState, *mut c_char, usize) -> c_int,
    deserialize_fmu_state: unsafe extern "C" fn(fmi2::Component, *const c_char, usize, *mut FmuState) -> c_int,
    get_directional_derivative:
        unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> c_int,
    set_real_input_derivatives: unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const c_int, *const f64) -> c_int,
    get_real_output_derivatives: unsafe extern "C" fn(fmi2::Component, *const u32, usize, *const c_int, *mut f64) -> c_int,
    do_step: unsafe extern "C" fn(fmi2::Component, f64, f64, c_int) -> c_int,
    cancel_step: F<c_int>,
    get_status: StatusOf<c_int>,
    get_real_status: StatusOf<f64>,
    get_integer_status: StatusOf<c_int>,
    get_boolean_status: StatusOf<c_int>,
    get_string_status: StatusOf<*const c_char>,
}

impl Functions {
    /// Binds every function of the FMI 2.0 co-simulation interface; a missing one is an
    /// error naming it.
    pub(super) fn bind(lib: &libloading::Library, path: &Origin) -> Result<Self, FmuError> {
        // Every field has the type the FMI 2.0 standard gives its function.
        macro_rules! sym {
            ($name:literal) => {
                fmi_symbol!(lib, path, $name)
            };
        }
        Ok(Self {
            get_types_platform: sym!("fmi2GetTypesPlatform"),
            get_version: sym!("fmi2GetVersion"),
            set_debug_logging: sym!("fmi2SetDebugLogging"),
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
            terminate: sym!("fmi2Terminate"),
            reset: sym!("fmi2Reset"),
            get_real: sym!("fmi2GetReal"),
            get_integer: sym!("fmi2GetInteger"),
            get_boolean: sym!("fmi2GetBoolean"),
            get_string: sym!("fmi2GetString"),
            set_real: sym!("fmi2SetReal"),
            set_integer: sym!("fmi2SetInteger"),
            set_boolean: sym!("fmi2SetBoolean"),
            set_string: sym!("fmi2SetString"),
            get_fmu_state: sym!("fmi2GetFMUstate"),
            set_fmu_state: sym!("fmi2SetFMUstate"),
            free_fmu_state: sym!("fmi2FreeFMUstate"),
            serialized_fmu_state_size: sym!("fmi2SerializedFMUstateSize"),
            serialize_fmu_state: sym!("fmi2SerializeFMUstate"),
            deserialize_fmu_state: sym!("fmi2DeSerializeFMUstate"),
            get_directional_derivative: sym!("fmi2GetDirectionalDerivative"),
            set_real_input_derivatives: sym!("fmi2SetRealInputDerivatives"),
            get_real_output_derivatives: sym!("fmi2GetRealOutputDerivatives"),
            do_step: sym!("fmi2DoStep"),
            cancel_step: sym!("fmi2CancelStep"),
            get_status: sym!("fmi2GetStatus"),
            get_real_status: sym!("fmi2GetRealStatus"),
            get_integer_status: sym!("fmi2GetIntegerStatus"),
            get_boolean_status: sym!("fmi2GetBooleanStatus"),
            get_string_status: sym!("fmi2GetStringStatus"),
        })
    }
}


/// A live FMI 2.0 co-simulation instance; `fmi2FreeInstance` when dropped (before the
/// library it came from is unloaded, and before the callbacks it was given).
pub(super) struct V2 {
    f: Functions,
    instance: fmi2::Component,
    _callbacks: Box<CallbackFunctions>,
}

// SAFETY: an FMI instance may be used from any thread as long as calls are not
// concurrent; the importer keeps it in a mutex.
unsafe impl Send for V2 {}

impl V2 {
    /// The function that instantiates.
    pub(super) const INSTANTIATE: &'static str = "fmi2Instantiate";

    /// Binds the functions of `lib` and instantiates a co-simulation instance with the
    /// importer's logger writing into `sink` (which must outlive the instance); `None`
    /// when the FMU returns a null instance.
    pub(super) fn instantiate(lib: &libloading::Library, origin: &Origin, name: &CStr, token: &CStr, resources_uri: &CStr, logging_on: bool, sink: *const LogSink) -> Result<Option<Self>, FmuError> {
        let f = Functions::bind(lib, origin)?;
        // SAFETY: see the module documentation of the importer: the fixed arguments of the
        // variadic call reach a function with the five fixed parameters unchanged on this ABI.
        let logger: fmi2::CallbackLogger =
            Some(unsafe { std::mem::transmute::<FixedLogger, unsafe extern "C" fn(_, _, _, _, _, ...)>(log_message as FixedLogger) });
        let callbacks = Box::new(CallbackFunctions {
            logger,
            allocate_memory: Some(calloc_cb),
            free_memory: Some(free_cb),
            step_finished: None,
            component_environment: sink as *mut c_void,
        });
        // SAFETY: all strings are NUL-terminated and outlive the call; the callbacks live
        // in the returned value and the sink outlives it.
        let instance = unsafe {
            (f.instantiate)(
                name.as_ptr(),
                fmi2::FmuType::CoSimulation as c_int,
                token.as_ptr(),
                resources_uri.as_ptr(),
                &*callbacks,
                fmi2::FALSE,
                if logging_on { fmi2::TRUE } else { fmi2::FALSE },
            )
        };
        Ok((!instance.is_null()).then(|| Self { f, instance, _callbacks: callbacks }))
    }

    /// The standard's answers after `fmi2Discard`: `fmi2GetBooleanStatus(fmi2Terminated)`
    /// (the FMU wants the simulation to end) and `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    fn discard_reason(&self) -> StepRefused {
        const LAST_SUCCESSFUL_TIME: c_int = 2;
        const TERMINATED: c_int = 3;
        let (mut terminated, mut last): (c_int, f64) = (0, f64::NAN);
        // SAFETY: status inquiries of the live instance into locals.
        let (st, sl) = unsafe {
            ((self.f.get_boolean_status)(self.instance, TERMINATED, &mut terminated), (self.f.get_real_status)(self.instance, LAST_SUCCESSFUL_TIME, &mut last))
        };
        StepRefused::Discard {
            terminated: status("fmi2GetBooleanStatus", st).map(|_| terminated != 0).map_err(|e| e.status),
            last_successful_time: status("fmi2GetRealStatus", sl).ok().map(|_| last).filter(|t| t.is_finite()),
        }
    }
}

impl Drop for V2 {
    fn drop(&mut self) {
        // SAFETY: the instance came from this library's instantiate function and is freed once.
        unsafe { (self.f.free_instance)(self.instance) }
    }
}

fn fmi_bool(b: bool) -> c_int {
    if b {
        fmi2::TRUE
    } else {
        fmi2::FALSE
    }
}

// SAFETY (every method): the calls act on the live instance with arrays of the counts
// given, and on states this instance made.
impl Instance for V2 {
    fn major(&self) -> u32 {
        2
    }
    fn set_debug_logging(&self, on: bool, categories: &[*const c_char]) -> Ret {
        status("fmi2SetDebugLogging", unsafe { (self.f.set_debug_logging)(self.instance, fmi_bool(on), categories.len(), categories.as_ptr()) })
    }
    fn set_real(&self, vr: ValueRef, x: f64) -> Ret {
        status("fmi2SetReal", unsafe { (self.f.set_real)(self.instance, &vr, 1, &x) })
    }
    fn get_real(&self, vr: ValueRef) -> Ret<f64> {
        let mut out = 0.0;
        status("fmi2GetReal", unsafe { (self.f.get_real)(self.instance, &vr, 1, &mut out) }).map(|_| out)
    }
    fn set_integer(&self, vr: ValueRef, _wide: bool, x: i64) -> Ret {
        status("fmi2SetInteger", unsafe { (self.f.set_integer)(self.instance, &vr, 1, &(x as c_int)) })
    }
    fn get_integer(&self, vr: ValueRef, _wide: bool) -> Ret<i64> {
        let mut out: c_int = 0;
        status("fmi2GetInteger", unsafe { (self.f.get_integer)(self.instance, &vr, 1, &mut out) }).map(|_| out as i64)
    }
    fn set_boolean(&self, vr: ValueRef, b: bool) -> Ret {
        status("fmi2SetBoolean", unsafe { (self.f.set_boolean)(self.instance, &vr, 1, &fmi_bool(b)) })
    }
    fn set_string(&self, vr: ValueRef, s: &CStr) -> Ret {
        status("fmi2SetString", unsafe { (self.f.set_string)(self.instance, &vr, 1, &s.as_ptr()) })
    }
    fn set_real_input_derivative(&self, vr: ValueRef, x: f64) -> Option<Ret> {
        let order: c_int = 1;
        Some(status("fmi2SetRealInputDerivatives", unsafe { (self.f.set_real_input_derivatives)(self.instance, &vr, 1, &order, &x) }))
    }
    fn enter_initialization(&self, start: f64) -> Ret {
        status("fmi2SetupExperiment", unsafe { (self.f.setup_experiment)(self.instance, fmi2::FALSE, 0.0, start, fmi2::FALSE, 0.0) })?;
        status("fmi2EnterInitializationMode", unsafe { (self.f.enter_initialization_mode)(self.instance) })
    }
    fn exit_initialization(&self) -> Ret {
        status("fmi2ExitInitializationMode", unsafe { (self.f.exit_initialization_mode)(self.instance) })
    }
    fn do_step(&self, t: f64, dt: f64) -> Result<(), StepRefused> {
        let s = unsafe { (self.f.do_step)(self.instance, t, dt, fmi2::TRUE) };
        if Status::from_c(s) == Status::Discard {
            return Err(self.discard_reason());
        }
        status("fmi2DoStep", s).map_err(StepRefused::Call)
    }
    fn terminate(&self) {
        unsafe { (self.f.terminate)(self.instance) };
    }
    fn get_state(&self) -> Ret<FmuState> {
        let mut state: FmuState = std::ptr::null_mut();
        status("fmi2GetFMUstate", unsafe { (self.f.get_fmu_state)(self.instance, &mut state) }).map(|_| state)
    }
    fn set_state(&self, state: FmuState) -> Ret {
        status("fmi2SetFMUstate", unsafe { (self.f.set_fmu_state)(self.instance, state) })
    }
    fn free_state(&self, state: &mut FmuState) {
        unsafe { (self.f.free_fmu_state)(self.instance, state) };
    }
    fn serialize_state(&self, state: FmuState) -> Ret<Vec<u8>> {
        let mut size = 0usize;
        status("fmi2SerializedFMUstateSize", unsafe { (self.f.serialized_fmu_state_size)(self.instance, state, &mut size) })?;
        let mut buf = vec![0u8; size];
        status("fmi2SerializeFMUstate", unsafe { (self.f.serialize_fmu_state)(self.instance, state, buf.as_mut_ptr().cast(), size) }).map(|_| buf)
    }
    fn deserialize_state(&self, bytes: &[u8]) -> Ret<FmuState> {
        let mut state: FmuState = std::ptr::null_mut();
        status("fmi2DeSerializeFMUstate", unsafe { (self.f.deserialize_fmu_state)(self.instance, bytes.as_ptr().cast(), bytes.len(), &mut state) }).map(|_| state)
    }
}

type FixedLogger = unsafe extern "C" fn(fmi2::ComponentEnvironment, *const c_char, c_int, *const c_char, *const c_char);

/// The importer's FMI 2.0 logger (see the importer's module documentation on the
/// variadic signature).
unsafe extern "C" fn log_message(
    env: fmi2::ComponentEnvironment,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the `LogSink` this importer passed at instantiation, alive
        // as long as the instance; the strings are the FMU's NUL-terminated ones.
        let sink = unsafe { &*(env as *const LogSink) };
        let text = |p: *const c_char| if p.is_null() { String::new() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() };
        sink.push(format!("[{}] [{}] {}", Status::from_c(status).name(), text(category), text(message).replace("%%", "%")));
    });
}

unsafe extern "C" fn calloc_cb(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain C allocation, as FMI's allocateMemory asks (zeroed).
    unsafe { libc_calloc(n, size) }
}

unsafe extern "C" fn free_cb(p: *mut c_void) {
    // SAFETY: `p` came from `calloc_cb` (or is null).
    unsafe { libc_free(p) }
}

extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}
