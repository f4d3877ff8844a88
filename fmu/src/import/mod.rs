//! Any FMI 2.0 or FMI 3.0 co-simulation FMU as a [`slosh_coupler::Component`].
//!
//! [`FmuComponent::new`] unzips the FMU into a temporary folder that lives as long as
//! the instance, reads `modelDescription.xml`, checks the FMI version, the kind and the
//! platform, loads `binaries/linux64/<modelIdentifier>.so` (FMI 2.0) or
//! `binaries/x86_64-linux/<modelIdentifier>.so` (FMI 3.0), binds the functions it calls
//! (a missing one is an error naming it) and instantiates it with a logger that collects
//! the FMU's messages; these accompany any error or fatal status. Everything is freed in
//! `Drop`: saved states, the instance, the library, the folder.
//!
//! FMI 3.0 differs where the component interface meets it: there are no input
//! derivatives (inputs are held over a step, [`Component::accepts_input_derivatives`]
//! is false), value references are unique across types, enumerations are Int64, and
//! `fmi3DoStep` may ask for event handling or for the end of the simulation, which a
//! co-simulation without event mode cannot give, so either is an error naming it (as is
//! an early return). FMUs that need event mode are refused at instantiation.
//!
//! The FMI 2.0 logger callback is variadic in C (`message` is a printf format). The importer
//! does not format it: its callback is a plain `extern "C"` function with the five
//! fixed parameters, which on the supported platform (x86-64 Linux, System V ABI)
//! receives the fixed arguments of a variadic call unchanged; it keeps the format
//! string itself, with `%%` read as `%` (exported slosh FMUs send their text that way,
//! already formatted). Arguments after the format are not read.
//!
//! FMUs built with PythonFMU embed Python: their library needs `libpython` loaded with
//! `RTLD_GLOBAL` first, and an interpreter that finds the `pythonfmu` package. Such an
//! FMU is recognised by `resources/slavemodule.txt` (or its generation tool); the
//! configured Python (the option, else `$SLOSH_PYTHON`, else `python3`) names its
//! `libpython` and its site-packages, which are put on `PYTHONPATH`.

/// Binds the exported function `$name` of `$lib` (loaded from the [`Origin`] `$path`) as the function
/// pointer type the binding's field has; a missing symbol is
/// [`FmuError::MissingSymbol`] naming it. Use only where that field's type is the one
/// the FMI standard gives the function.
macro_rules! fmi_symbol {
    ($lib:expr, $path:expr, $name:literal) => {{
        // SAFETY: the caller's field has the type the FMI standard gives the symbol.
        let s = unsafe { $lib.get(concat!($name, "\0").as_bytes()) }
            .map_err(|_| FmuError::MissingSymbol {
                path: $path.path.to_path_buf(),
                member: $path.member.map(str::to_string),
                symbol: $name.into(),
            })?;
        *s
    }};
}

mod fmi3;
mod model_description;

pub use model_description::{ModelDescription, ScalarVariable, VarType};

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

use crate::error::FmuError;
use crate::fmi2::{self, CallbackFunctions, FmuState, Status};

/// Where a library came from, for messages: the `.fmu` and the member inside it (the
/// unpacked copy is a temporary file, gone by the time anyone reads the message), or a
/// library file of its own.
pub(crate) struct Origin<'a> {
    /// The `.fmu`, or the library file.
    pub path: &'a Path,
    /// The library's member inside the `.fmu`.
    pub member: Option<&'a str>,
}

/// Checks that the shared library `lib` exports every function of the FMI 2.0 and the
/// FMI 3.0 co-simulation interfaces that the importer binds (what `slosh fmu export`
/// packs must import). Loading it runs its initialisers.
pub fn check_library(lib: &Path) -> Result<(), FmuError> {
    // SAFETY: loading the library runs its initialisers; it is the FMU's own library.
    let l = unsafe { libloading::os::unix::Library::open(Some(lib), libloading::os::unix::RTLD_NOW) }
        .map_err(|e| FmuError::Load { path: lib.to_path_buf(), message: e.to_string() })?;
    let l: libloading::Library = l.into();
    let origin = Origin { path: lib, member: None };
    Functions::bind(&l, &origin)?;
    fmi3::Functions::bind(&l, &origin)?;
    Ok(())
}

/// How to import an FMU.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// Pass `loggingOn = true` at instantiation (the FMU's debug messages).
    pub logging_on: bool,
    /// The Python whose `libpython` a PythonFMU-built FMU needs; `$SLOSH_PYTHON` or
    /// `python3` when not given.
    pub python: Option<PathBuf>,
}

/// A value for a parameter of any FMI type (a case file's JSON number, boolean or string).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A number: a real, or an integer/enumeration if it is whole.
    Number(f64),
    /// A boolean.
    Bool(bool),
    /// A string.
    Text(String),
}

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
struct Functions {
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
    fn bind(lib: &libloading::Library, path: &Origin) -> Result<Self, FmuError> {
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

/// How many of the FMU's messages are kept between two errors.
const MAX_MESSAGES: usize = 1000;

/// Where the logger callbacks put the FMU's messages.
#[derive(Default)]
struct LogSink {
    messages: Mutex<Vec<String>>,
}

impl LogSink {
    fn push(&self, line: String) {
        if let Ok(mut m) = self.messages.lock() {
            // Keep the newest messages only: a debug-logging FMU may write one per call.
            if m.len() >= MAX_MESSAGES {
                m.drain(..MAX_MESSAGES / 2);
            }
            m.push(line);
        }
    }
}

/// The importer's logger (see the module documentation on the variadic signature).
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

type FixedLogger = unsafe extern "C" fn(fmi2::ComponentEnvironment, *const c_char, c_int, *const c_char, *const c_char);

/// The functions of the FMU's FMI version.
enum Api {
    /// FMI 2.0.
    V2(Box<Functions>),
    /// FMI 3.0.
    V3(Box<fmi3::Functions>),
}

/// The loaded library and the live instance; freed together in `Drop`.
struct Inner {
    name: String,
    api: Api,
    instance: fmi2::Component,
    sink: Box<LogSink>,
    _callbacks: Option<Box<CallbackFunctions>>,
    /// Serialises calls into the instance (a saved state may be dropped on another thread).
    lock: Mutex<()>,
    lib: Option<libloading::Library>,
    dir: tempfile::TempDir,
}

// SAFETY: the instance pointer is only used under `lock`, and an FMI instance may be
// used from any thread as long as calls are not concurrent.
unsafe impl Send for Inner {}
// SAFETY: as above.
unsafe impl Sync for Inner {}

impl Inner {
    fn messages(&self) -> Vec<String> {
        self.sink.messages.lock().map(|mut m| std::mem::take(&mut *m)).unwrap_or_default()
    }

    fn check(&self, function: &'static str, status: c_int) -> Result<(), FmuError> {
        match Status::from_c(status) {
            Status::Ok | Status::Warning => Ok(()),
            s => {
                let major = if matches!(self.api, Api::V3(_)) { 3 } else { 2 };
                Err(FmuError::Call { instance: self.name.clone(), function, status: s.name_in(major), messages: self.messages() })
            }
        }
    }
}

impl Drop for Inner {
    fn drop(&mut self) {
        let _g = self.lock.lock();
        // SAFETY: the instance came from this library's instantiate function and is
        // freed once.
        unsafe {
            match &self.api {
                Api::V2(f) => (f.free_instance)(self.instance),
                Api::V3(f) => (f.free_instance)(self.instance),
            }
        }
        drop(self.lib.take());
    }
}

/// A saved state of an imported FMU; freed with `fmi2FreeFMUstate` (`fmi3FreeFMUState`)
/// when dropped.
struct StateHandle {
    state: FmuState,
    inner: Arc<Inner>,
}

// SAFETY: the state is only touched through the owning instance, under its lock.
unsafe impl Send for StateHandle {}

impl Drop for StateHandle {
    fn drop(&mut self) {
        let _g = self.inner.lock.lock();
        // SAFETY: the state was made by this instance and is freed once.
        unsafe {
            match &self.inner.api {
                Api::V2(f) => (f.free_fmu_state)(self.inner.instance, &mut self.state),
                Api::V3(f) => (f.free_fmu_state)(self.inner.instance, &mut self.state),
            }
        };
    }
}

/// An FMI 2.0 or 3.0 co-simulation FMU behind the component interface.
pub struct FmuComponent {
    inner: Arc<Inner>,
    md: ModelDescription,
    variables: Vec<Variable>,
    /// The start time of the initialisation, once entered.
    entered: Option<f64>,
    initialized: bool,
}

impl std::fmt::Debug for FmuComponent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuComponent").field("name", &self.inner.name).field("model", &self.md.model_name).finish()
    }
}

fn is_python_fmu(dir: &Path, md: &ModelDescription) -> bool {
    dir.join("resources").join("slavemodule.txt").is_file() || md.generation_tool.to_ascii_lowercase().contains("pythonfmu")
}

static PYTHON_READY: OnceLock<Result<(), String>> = OnceLock::new();

/// Loads `libpython` with `RTLD_GLOBAL` (once per process; never unloaded, since an
/// embedded interpreter cannot be unloaded safely) and puts the Python's site-packages
/// on `PYTHONPATH` for the interpreter the FMU starts.
fn prepare_python(python: Option<&Path>) -> Result<(), FmuError> {
    let r = PYTHON_READY.get_or_init(|| {
        let py = python
            .map(Path::to_path_buf)
            .or_else(|| std::env::var_os("SLOSH_PYTHON").map(PathBuf::from))
            .unwrap_or_else(|| PathBuf::from("python3"));
        let script = "import os, site, sysconfig\n\
                      print(os.path.join(sysconfig.get_config_var('LIBDIR') or '', sysconfig.get_config_var('INSTSONAME') or sysconfig.get_config_var('LDLIBRARY') or ''))\n\
                      print(os.pathsep.join(site.getsitepackages()))";
        let out = std::process::Command::new(&py)
            .args(["-c", script])
            .output()
            .map_err(|e| format!("cannot run `{}`: {e}", py.display()))?;
        if !out.status.success() {
            return Err(format!("`{}` failed: {}", py.display(), String::from_utf8_lossy(&out.stderr)));
        }
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        let mut lines = text.lines();
        let lib = lines.next().unwrap_or_default().to_string();
        let site = lines.next().unwrap_or_default().to_string();
        // SAFETY: loading libpython runs no initialiser with preconditions of ours.
        let handle = unsafe {
            libloading::os::unix::Library::open(Some(&lib), libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL)
        }
        .map_err(|e| format!("cannot load `{lib}` (from `{}`) with RTLD_GLOBAL: {e}", py.display()))?;
        std::mem::forget(handle);
        let old = std::env::var("PYTHONPATH").unwrap_or_default();
        if !site.is_empty() && !old.split(':').any(|p| p == site) {
            let new = if old.is_empty() { site } else { format!("{site}:{old}") };
            std::env::set_var("PYTHONPATH", new);
        }
        Ok(())
    });
    r.clone().map_err(FmuError::Python)
}

fn file_uri(p: &Path) -> String {
    const SET: &percent_encoding::AsciiSet =
        &percent_encoding::NON_ALPHANUMERIC.remove(b'/').remove(b'-').remove(b'_').remove(b'.').remove(b'~');
    format!("file://{}", percent_encoding::utf8_percent_encode(&p.to_string_lossy(), SET))
}

impl FmuComponent {
    /// Imports the FMU at `path` as component `name` (instantiated, parameters settable).
    pub fn new(name: &str, path: &Path, options: &ImportOptions) -> Result<Self, FmuError> {
        let io = |source| FmuError::Io { path: path.to_path_buf(), source };
        let file = std::fs::File::open(path).map_err(io)?;
        let mut zip = zip::ZipArchive::new(file).map_err(|e| FmuError::NotAZip { path: path.to_path_buf(), message: e.to_string() })?;
        let dir = tempfile::Builder::new().prefix("slosh-fmu-").tempdir().map_err(io)?;
        zip.extract(dir.path()).map_err(|e| FmuError::NotAZip { path: path.to_path_buf(), message: e.to_string() })?;
        let md_path = dir.path().join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(FmuError::NoModelDescription { path: path.to_path_buf() });
        }
        let text = std::fs::read_to_string(&md_path).map_err(|e| FmuError::InvalidModelDescription {
            path: path.to_path_buf(),
            line: None,
            message: e.to_string(),
        })?;
        let md = ModelDescription::parse(&text, path)?;
        let v3 = match md.fmi_version.as_str() {
            "2.0" => false,
            v if v.starts_with("3.") => true,
            _ => return Err(FmuError::UnsupportedVersion { path: path.to_path_buf(), version: md.fmi_version }),
        };
        let platform = if v3 { "x86_64-linux" } else { "linux64" };
        let Some(id) = md.co_simulation.clone() else {
            let kinds = if md.model_exchange { "model exchange" } else { "nothing" };
            return Err(FmuError::UnsupportedKind { path: path.to_path_buf(), kinds: kinds.into() });
        };
        let bin_dir = dir.path().join("binaries").join(platform);
        let lib_path = bin_dir.join(format!("{id}.so"));
        let member = format!("binaries/{platform}/{id}.so");
        let origin = Origin { path, member: Some(&member) };
        if !lib_path.is_file() {
            let mut found: Vec<String> = Vec::new();
            for i in 0..zip.len() {
                if let Ok(f) = zip.by_index(i) {
                    if f.name().starts_with("binaries/") && !f.is_dir() {
                        found.push(f.name().to_string());
                    }
                }
            }
            return Err(FmuError::NoBinary {
                path: path.to_path_buf(),
                platform: platform.into(),
                expected: format!("binaries/{platform}/{id}.so"),
                found: if found.is_empty() { "none".into() } else { found.join(", ") },
            });
        }
        if is_python_fmu(dir.path(), &md) {
            prepare_python(options.python.as_deref())?;
        }
        // SAFETY: loading an FMU runs its initialisers; that is what importing an FMU means.
        let lib = unsafe { libloading::os::unix::Library::open(Some(&lib_path), libloading::os::unix::RTLD_NOW) }
            .map_err(|e| FmuError::Load { path: path.to_path_buf(), message: format!("`{member}`: {e}") })?;
        let lib: libloading::Library = lib.into();
        let sink = Box::<LogSink>::default();
        let cname = CString::new(name).map_err(|_| FmuError::Variable { instance: name.into(), message: "instance name contains NUL".into() })?;
        let token = CString::new(md.guid.clone()).unwrap_or_default();
        let (api, instance, callbacks, function) = if v3 {
            let fns = fmi3::Functions::bind(&lib, &origin)?;
            // FMI 3.0 gives the resources as a folder path with a trailing separator.
            let res = CString::new(format!("{}/", dir.path().join("resources").display())).unwrap_or_default();
            // SAFETY: all strings are NUL-terminated and outlive the call; the sink
            // outlives the instance (it is freed after it, in `Inner`).
            let instance = unsafe {
                (fns.instantiate)(
                    cname.as_ptr(),
                    token.as_ptr(),
                    res.as_ptr(),
                    false,
                    options.logging_on,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    (&*sink as *const LogSink) as *mut c_void,
                    Some(fmi3::log_message),
                    std::ptr::null(),
                )
            };
            (Api::V3(Box::new(fns)), instance, None, "fmi3InstantiateCoSimulation")
        } else {
            let fns = Functions::bind(&lib, &origin)?;
            // SAFETY: see the module documentation: the fixed arguments of the variadic
            // call reach a function with the five fixed parameters unchanged on this ABI.
            let logger: fmi2::CallbackLogger =
                Some(unsafe { std::mem::transmute::<FixedLogger, unsafe extern "C" fn(_, _, _, _, _, ...)>(log_message as FixedLogger) });
            let callbacks = Box::new(CallbackFunctions {
                logger,
                allocate_memory: Some(calloc_cb),
                free_memory: Some(free_cb),
                step_finished: None,
                component_environment: (&*sink as *const LogSink) as *mut c_void,
            });
            let res = CString::new(file_uri(&dir.path().join("resources"))).unwrap_or_default();
            // SAFETY: all strings are NUL-terminated and outlive the call; the callbacks
            // and the sink outlive the instance (both are freed after it, in `Inner`).
            let instance = unsafe {
                (fns.instantiate)(
                    cname.as_ptr(),
                    fmi2::FmuType::CoSimulation as c_int,
                    token.as_ptr(),
                    res.as_ptr(),
                    &*callbacks,
                    fmi2::FALSE,
                    if options.logging_on { fmi2::TRUE } else { fmi2::FALSE },
                )
            };
            (Api::V2(Box::new(fns)), instance, Some(callbacks), "fmi2Instantiate")
        };
        if instance.is_null() {
            let messages = sink.messages.lock().map(|m| m.clone()).unwrap_or_default();
            return Err(FmuError::Call { instance: name.into(), function, status: "a null instance", messages });
        }
        let inner = Inner { name: name.into(), api, instance, sink, _callbacks: callbacks, lock: Mutex::new(()), lib: Some(lib), dir };
        let variables = md
            .variables
            .iter()
            .filter(|v| v.var_type == VarType::Real)
            .map(|v| {
                let c = match v.causality.as_str() {
                    "parameter" | "calculatedParameter" => Causality::Parameter,
                    "input" => Causality::Input,
                    "output" => Causality::Output,
                    _ => Causality::Local,
                };
                Variable::new(&v.name, v.value_ref, c, &v.unit, &v.description)
            })
            .collect();
        Ok(Self { inner: Arc::new(inner), md, variables, entered: None, initialized: false })
    }

    /// The FMU's model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// The folder the FMU was unpacked into (removed when the component is dropped).
    pub fn unpacked_dir(&self) -> &Path {
        self.inner.dir.path()
    }

    /// The FMU's log messages collected since the last error or the last call of this.
    pub fn take_messages(&self) -> Vec<String> {
        self.inner.messages()
    }

    fn var(&self, name: &str) -> Result<&ScalarVariable, FmuError> {
        self.md.variable(name).ok_or_else(|| FmuError::Variable {
            instance: self.inner.name.clone(),
            message: format!(
                "the FMU has no variable `{name}` (it has: {})",
                self.md.variables.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ")
            ),
        })
    }

    /// Sets a variable of any type by name (before initialisation for parameters).
    pub fn set_parameter(&mut self, name: &str, value: &ParamValue) -> Result<(), FmuError> {
        let v = self.var(name)?.clone();
        let inner = &self.inner;
        let wrong = |what: &str| FmuError::Variable {
            instance: inner.name.clone(),
            message: format!("variable `{name}` is {:?}: {what} {value:?} does not fit", v.var_type),
        };
        let vr = [v.value_ref];
        let cstring;
        let _g = inner.lock.lock();
        // SAFETY: the arrays hold one element each, as the counts say.
        let (status, func) = unsafe {
            match (&inner.api, v.var_type, value) {
                (Api::V2(f), VarType::Real, ParamValue::Number(x)) => ((f.set_real)(inner.instance, vr.as_ptr(), 1, x), "fmi2SetReal"),
                (Api::V3(f), VarType::Real, ParamValue::Number(x)) => ((f.set_float64)(inner.instance, vr.as_ptr(), 1, x, 1), "fmi3SetFloat64"),
                (api, VarType::Integer | VarType::Int64 | VarType::Enumeration, ParamValue::Number(x)) => {
                    let wide = v.var_type == VarType::Int64 || (v.var_type == VarType::Enumeration && matches!(api, Api::V3(_)));
                    let limit = if wide { 2f64.powi(53) } else { i32::MAX as f64 };
                    if x.fract() != 0.0 || x.abs() > limit {
                        return Err(wrong("the number"));
                    }
                    match api {
                        Api::V2(f) => ((f.set_integer)(inner.instance, vr.as_ptr(), 1, &(*x as c_int)), "fmi2SetInteger"),
                        Api::V3(f) if wide => ((f.set_int64)(inner.instance, vr.as_ptr(), 1, &(*x as i64), 1), "fmi3SetInt64"),
                        Api::V3(f) => ((f.set_int32)(inner.instance, vr.as_ptr(), 1, &(*x as i32), 1), "fmi3SetInt32"),
                    }
                }
                (Api::V2(f), VarType::Boolean, ParamValue::Bool(b)) => {
                    let i = if *b { fmi2::TRUE } else { fmi2::FALSE };
                    ((f.set_boolean)(inner.instance, vr.as_ptr(), 1, &i), "fmi2SetBoolean")
                }
                (Api::V3(f), VarType::Boolean, ParamValue::Bool(b)) => ((f.set_boolean)(inner.instance, vr.as_ptr(), 1, b, 1), "fmi3SetBoolean"),
                (api, VarType::String, ParamValue::Text(t)) => {
                    cstring = CString::new(t.as_str()).map_err(|_| wrong("the string"))?;
                    let p = cstring.as_ptr();
                    match api {
                        Api::V2(f) => ((f.set_string)(inner.instance, vr.as_ptr(), 1, &p), "fmi2SetString"),
                        Api::V3(f) => ((f.set_string)(inner.instance, vr.as_ptr(), 1, &p, 1), "fmi3SetString"),
                    }
                }
                _ => return Err(wrong("the value")),
            }
        };
        inner.check(func, status)
    }

    /// `fmi2SetDebugLogging` (`fmi3SetDebugLogging`): switches the named log categories
    /// (all if none) on or off.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), FmuError> {
        let c: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap_or_default()).collect();
        let p: Vec<*const c_char> = c.iter().map(|c| c.as_ptr()).collect();
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: `p` holds `p.len()` NUL-terminated strings alive for the call.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.set_debug_logging)(i.instance, if on { fmi2::TRUE } else { fmi2::FALSE }, p.len(), p.as_ptr()), "fmi2SetDebugLogging"),
                Api::V3(f) => ((f.set_debug_logging)(i.instance, on, p.len(), p.as_ptr()), "fmi3SetDebugLogging"),
            }
        };
        i.check(func, s)
    }

    /// Reads an integer (or enumeration) variable by name; an FMI 3.0 Int64 outside
    /// the 32-bit range is an error.
    pub fn get_integer(&mut self, name: &str) -> Result<i32, FmuError> {
        let v = self.var(name)?.clone();
        let vr = [v.value_ref];
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: one value reference, one output.
        let (s, func, value) = unsafe {
            match &i.api {
                Api::V2(f) => {
                    let mut out: c_int = 0;
                    ((f.get_integer)(i.instance, vr.as_ptr(), 1, &mut out), "fmi2GetInteger", out as i64)
                }
                Api::V3(f) if v.var_type == VarType::Integer => {
                    let mut out = 0i32;
                    ((f.get_int32)(i.instance, vr.as_ptr(), 1, &mut out, 1), "fmi3GetInt32", out as i64)
                }
                Api::V3(f) => {
                    let mut out = 0i64;
                    ((f.get_int64)(i.instance, vr.as_ptr(), 1, &mut out, 1), "fmi3GetInt64", out)
                }
            }
        };
        i.check(func, s)?;
        i32::try_from(value).map_err(|_| FmuError::Variable { instance: i.name.clone(), message: format!("`{name}` = {value} does not fit 32 bits") })
    }

    /// The FMI version of the FMU: 2 or 3.
    pub fn fmi_major_version(&self) -> u32 {
        match self.inner.api {
            Api::V2(_) => 2,
            Api::V3(_) => 3,
        }
    }

    fn err(&self, e: FmuError) -> ComponentError {
        ComponentError::Failed { component: self.inner.name.clone(), message: e.to_string() }
    }

    fn state_of<'a>(&self, s: &'a SavedState) -> Result<&'a StateHandle, ComponentError> {
        let h = s.downcast_ref::<StateHandle>().ok_or_else(|| self.err(FmuError::Variable {
            instance: self.inner.name.clone(),
            message: "the saved state is not one of an imported FMU".into(),
        }))?;
        if !Arc::ptr_eq(&h.inner, &self.inner) {
            return Err(self.err(FmuError::Variable { instance: self.inner.name.clone(), message: "the saved state belongs to another FMU instance".into() }));
        }
        Ok(h)
    }

    fn no_state(&self, what: &str) -> ComponentError {
        ComponentError::Unsupported {
            component: self.inner.name.clone(),
            what: format!(
                "{what}: the FMU `{}` declares {}=\"false\", so an implicit scheme cannot repeat its steps",
                self.md.model_name,
                if self.fmi_major_version() == 3 { "canGetAndSetFMUState" } else { "canGetAndSetFMUstate" }
            ),
        }
    }
}

/// Why an FMI 2.0 `fmi2DoStep` returned `fmi2Discard`: the standard's answer is
/// `fmi2GetBooleanStatus(fmi2Terminated)` (the FMU wants the simulation to end) and
/// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`; both are asked, and the FMU's messages
/// are added.
fn discard_reason(f: &Functions, i: &Inner, t: f64) -> String {
    const LAST_SUCCESSFUL_TIME: c_int = 2;
    const TERMINATED: c_int = 3;
    let (mut terminated, mut last): (c_int, f64) = (0, f64::NAN);
    // SAFETY: status inquiries of the live instance into locals.
    let (st, sl) = unsafe {
        ((f.get_boolean_status)(i.instance, TERMINATED, &mut terminated), (f.get_real_status)(i.instance, LAST_SUCCESSFUL_TIME, &mut last))
    };
    let ok = |s: c_int| matches!(Status::from_c(s), Status::Ok | Status::Warning);
    let why = match (ok(st), terminated != 0) {
        (true, true) => "the FMU asks to end the simulation (fmi2GetBooleanStatus(fmi2Terminated) = fmi2True)".to_string(),
        (true, false) => "the FMU did not carry out the step (fmi2Terminated = fmi2False: it may accept a shorter step, which this master does not try)".to_string(),
        (false, _) => format!("the FMU did not carry out the step and gives no reason (fmi2GetBooleanStatus(fmi2Terminated) returned {})", Status::from_c(st).name()),
    };
    let when = if ok(sl) && last.is_finite() { format!("; its last successful time is t = {last} s") } else { String::new() };
    let messages = i.messages();
    let said = if messages.is_empty() { String::new() } else { format!("; the FMU said: {}", messages.join(" | ")) };
    format!("fmi2DoStep returned fmi2Discard at t = {t} s: {why}{when}{said}")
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

impl Component for FmuComponent {
    fn instance_name(&self) -> &str {
        &self.inner.name
    }

    fn variables(&self) -> &[Variable] {
        &self.variables
    }

    fn non_real_variable_type(&self, name: &str) -> Option<String> {
        self.md.variable(name).filter(|v| v.var_type != VarType::Real).map(|v| v.type_name.clone())
    }

    fn set_real(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: one value reference, one value.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.set_real)(i.instance, &vr, 1, &value), "fmi2SetReal"),
                Api::V3(f) => ((f.set_float64)(i.instance, &vr, 1, &value, 1), "fmi3SetFloat64"),
            }
        };
        i.check(func, s).map_err(|e| self.err(e))
    }

    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        let mut out = 0.0;
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: one value reference, one output.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.get_real)(i.instance, &vr, 1, &mut out), "fmi2GetReal"),
                Api::V3(f) => ((f.get_float64)(i.instance, &vr, 1, &mut out, 1), "fmi3GetFloat64"),
            }
        };
        i.check(func, s).map_err(|e| self.err(e))?;
        Ok(out)
    }

    fn accepts_input_derivatives(&self) -> bool {
        matches!(self.inner.api, Api::V2(_)) && self.md.can_interpolate_inputs
    }

    fn set_real_input_derivative(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        let Api::V2(f) = &self.inner.api else {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "input derivatives (FMI 3.0 holds inputs over a step)".into() });
        };
        if !self.md.can_interpolate_inputs {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "input derivatives (canInterpolateInputs is false)".into() });
        }
        let order: c_int = 1;
        let _g = self.inner.lock.lock();
        // SAFETY: one value reference, one order, one value.
        let s = unsafe { (f.set_real_input_derivatives)(self.inner.instance, &vr, 1, &order, &value) };
        self.inner.check("fmi2SetRealInputDerivatives", s).map_err(|e| self.err(e))
    }

    fn enter_initialization(&mut self, start_time: f64) -> Result<(), ComponentError> {
        if self.entered.is_some() {
            return Ok(());
        }
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: calls on the live instance in the order the standard asks.
        let r = unsafe {
            match &i.api {
                Api::V2(f) => i
                    .check("fmi2SetupExperiment", (f.setup_experiment)(i.instance, fmi2::FALSE, 0.0, start_time, fmi2::FALSE, 0.0))
                    .and_then(|_| i.check("fmi2EnterInitializationMode", (f.enter_initialization_mode)(i.instance))),
                Api::V3(f) => {
                    i.check("fmi3EnterInitializationMode", (f.enter_initialization_mode)(i.instance, false, 0.0, start_time, false, 0.0))
                }
            }
        };
        drop(_g);
        r.map_err(|e| self.err(e))?;
        self.entered = Some(start_time);
        Ok(())
    }

    fn initialize(&mut self, start_time: f64) -> Result<(), ComponentError> {
        match self.entered {
            None => self.enter_initialization(start_time)?,
            Some(t) if t != start_time => {
                return Err(self.err(FmuError::Variable {
                    instance: self.inner.name.clone(),
                    message: format!("initialisation entered at t = {t} s cannot end at t = {start_time} s"),
                }))
            }
            Some(_) => {}
        }
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: the instance is in initialisation mode.
        let r = unsafe {
            match &i.api {
                Api::V2(f) => i.check("fmi2ExitInitializationMode", (f.exit_initialization_mode)(i.instance)),
                Api::V3(f) => i.check("fmi3ExitInitializationMode", (f.exit_initialization_mode)(i.instance)),
            }
        };
        drop(_g);
        r.map_err(|e| self.err(e))?;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        let i = &self.inner;
        let failed = |message: String| ComponentError::StepFailed { component: i.name.clone(), time: t, message };
        let _g = i.lock.lock();
        match &i.api {
            Api::V2(f) => {
                // SAFETY: a step of the live instance.
                let s = unsafe { (f.do_step)(i.instance, t, dt, fmi2::TRUE) };
                if Status::from_c(s) == Status::Discard {
                    return Err(failed(discard_reason(f, i, t)));
                }
                i.check("fmi2DoStep", s).map_err(|e| failed(e.to_string()))
            }
            Api::V3(f) => {
                let (mut event, mut terminate, mut early, mut reached) = (false, false, false, t);
                // SAFETY: a step of the live instance; the out-parameters are locals.
                let s = unsafe { (f.do_step)(i.instance, t, dt, true, &mut event, &mut terminate, &mut early, &mut reached) };
                i.check("fmi3DoStep", s).map_err(|e| failed(e.to_string()))?;
                if terminate {
                    return Err(failed(format!("fmi3DoStep asks to terminate the simulation (reached t = {reached} s)")));
                }
                if event {
                    return Err(failed("fmi3DoStep asks for event handling, which a co-simulation without event mode cannot give".into()));
                }
                if early {
                    return Err(failed(format!("fmi3DoStep returned early at t = {reached} s, which was not allowed")));
                }
                Ok(())
            }
        }
    }

    fn can_save_state(&self) -> bool {
        self.md.can_get_and_set_state
    }

    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        if !self.md.can_get_and_set_state {
            return Err(self.no_state("saving its state"));
        }
        let mut state: FmuState = std::ptr::null_mut();
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: a null `state` asks the FMU for a new one.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.get_fmu_state)(i.instance, &mut state), "fmi2GetFMUstate"),
                Api::V3(f) => ((f.get_fmu_state)(i.instance, &mut state), "fmi3GetFMUState"),
            }
        };
        i.check(func, s).map_err(|e| self.err(e))?;
        drop(_g);
        Ok(SavedState::new(StateHandle { state, inner: self.inner.clone() }))
    }

    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        if !self.md.can_get_and_set_state {
            return Err(self.no_state("restoring its state"));
        }
        let h = self.state_of(state)?;
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: the state was made by this instance and is alive.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.set_fmu_state)(i.instance, h.state), "fmi2SetFMUstate"),
                Api::V3(f) => ((f.set_fmu_state)(i.instance, h.state), "fmi3SetFMUState"),
            }
        };
        i.check(func, s).map_err(|e| self.err(e))
    }

    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        if !self.md.can_serialize_state {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "state serialisation (canSerializeFMUstate is false)".into() });
        }
        let h = self.state_of(state)?;
        let i = &self.inner;
        let _g = i.lock.lock();
        let mut size = 0usize;
        // SAFETY: the state is alive; the buffer has the size the FMU asked for.
        let bytes = unsafe {
            match &i.api {
                Api::V2(f) => i.check("fmi2SerializedFMUstateSize", (f.serialized_fmu_state_size)(i.instance, h.state, &mut size)).and_then(|_| {
                    let mut buf = vec![0u8; size];
                    i.check("fmi2SerializeFMUstate", (f.serialize_fmu_state)(i.instance, h.state, buf.as_mut_ptr().cast(), size)).map(|_| buf)
                }),
                Api::V3(f) => i.check("fmi3SerializedFMUStateSize", (f.serialized_fmu_state_size)(i.instance, h.state, &mut size)).and_then(|_| {
                    let mut buf = vec![0u8; size];
                    i.check("fmi3SerializeFMUState", (f.serialize_fmu_state)(i.instance, h.state, buf.as_mut_ptr(), size)).map(|_| buf)
                }),
            }
        };
        drop(_g);
        bytes.map_err(|e| self.err(e))
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        if !self.md.can_serialize_state {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "state serialisation (canSerializeFMUstate is false)".into() });
        }
        let mut state: FmuState = std::ptr::null_mut();
        let i = &self.inner;
        let _g = i.lock.lock();
        // SAFETY: the bytes are read only; a null `state` asks for a new one.
        let (s, func) = unsafe {
            match &i.api {
                Api::V2(f) => ((f.deserialize_fmu_state)(i.instance, bytes.as_ptr().cast(), bytes.len(), &mut state), "fmi2DeSerializeFMUstate"),
                Api::V3(f) => ((f.deserialize_fmu_state)(i.instance, bytes.as_ptr(), bytes.len(), &mut state), "fmi3DeserializeFMUState"),
            }
        };
        i.check(func, s).map_err(|e| self.err(e))?;
        drop(_g);
        Ok(SavedState::new(StateHandle { state, inner: self.inner.clone() }))
    }
}

impl Drop for FmuComponent {
    fn drop(&mut self) {
        if self.initialized {
            let _g = self.inner.lock.lock();
            // SAFETY: ending the simulation of the live instance; the status does not matter.
            unsafe {
                match &self.inner.api {
                    Api::V2(f) => (f.terminate)(self.inner.instance),
                    Api::V3(f) => (f.terminate)(self.inner.instance),
                }
            };
        }
    }
}
