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

mod model_description;
mod v2;
mod v3;

pub use model_description::{ModelDescription, ScalarVariable, VarType};

use std::ffi::{c_char, c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use slosh_coupler::{Causality, Component, ComponentError, SavedState, ValueRef, Variable};

use crate::error::FmuError;
use crate::fmi2::{FmuState, Status};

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
    v2::Functions::bind(&l, &origin)?;
    v3::Functions::bind(&l, &origin)?;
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

/// A call that failed: the FMI function and the status it returned.
pub(super) struct Failed {
    function: &'static str,
    status: c_int,
}

/// The outcome of a call into an FMU: its value, or the function and status that failed.
pub(super) type Ret<T = ()> = Result<T, Failed>;

/// `fmiOK` and `fmiWarning` are success; any other status is `Failed`.
pub(super) fn status(function: &'static str, s: c_int) -> Ret {
    match Status::from_c(s) {
        Status::Ok | Status::Warning => Ok(()),
        _ => Err(Failed { function, status: s }),
    }
}

/// Why `doStep` did not complete.
pub(super) enum StepRefused {
    /// A failing status.
    Call(Failed),
    /// FMI 2.0 `fmi2Discard`, with the FMU's answers to `fmi2GetBooleanStatus(fmi2Terminated)`
    /// (or the status that inquiry returned) and `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    Discard { terminated: Result<bool, c_int>, last_successful_time: Option<f64> },
    /// FMI 3.0: the FMU asks to end the simulation.
    Terminate { reached: f64 },
    /// FMI 3.0: the FMU asks for event handling.
    Event,
    /// FMI 3.0: the step returned early.
    Early { reached: f64 },
}

/// A live FMU instance of one FMI version (`v2::V2`, `v3::V3`): the calls the component
/// makes, each a [`Ret`], with the instance freed when the value is dropped. Calls must
/// not be concurrent: [`Inner`] keeps the instance in a mutex.
pub(super) trait Instance: Send {
    /// 2 or 3.
    fn major(&self) -> u32;
    /// `SetDebugLogging` with these categories (all if none).
    fn set_debug_logging(&self, on: bool, categories: &[*const c_char]) -> Ret;
    /// `SetReal` (`SetFloat64`) of one variable.
    fn set_real(&self, vr: ValueRef, x: f64) -> Ret;
    /// `GetReal` (`GetFloat64`) of one variable.
    fn get_real(&self, vr: ValueRef) -> Ret<f64>;
    /// `SetInteger` (FMI 3.0: `SetInt64` if `wide`, else `SetInt32`).
    fn set_integer(&self, vr: ValueRef, wide: bool, x: i64) -> Ret;
    /// `GetInteger` (FMI 3.0: `GetInt64` if `wide`, else `GetInt32`).
    fn get_integer(&self, vr: ValueRef, wide: bool) -> Ret<i64>;
    /// `SetBoolean` of one variable.
    fn set_boolean(&self, vr: ValueRef, b: bool) -> Ret;
    /// `SetString` of one variable.
    fn set_string(&self, vr: ValueRef, s: &CStr) -> Ret;
    /// `fmi2SetRealInputDerivatives` of first order; `None` where the version has none.
    fn set_real_input_derivative(&self, vr: ValueRef, x: f64) -> Option<Ret>;
    /// Into initialisation mode at `start` (FMI 2.0: `SetupExperiment` first).
    fn enter_initialization(&self, start: f64) -> Ret;
    /// Out of initialisation mode.
    fn exit_initialization(&self) -> Ret;
    /// One communication step, with no early return and no event mode.
    fn do_step(&self, t: f64, dt: f64) -> Result<(), StepRefused>;
    /// `Terminate` (its status does not matter at the end).
    fn terminate(&self);
    /// A new saved state.
    fn get_state(&self) -> Ret<FmuState>;
    /// Restores a state this instance saved.
    fn set_state(&self, state: FmuState) -> Ret;
    /// Frees a state this instance saved.
    fn free_state(&self, state: &mut FmuState);
    /// The bytes of a saved state.
    fn serialize_state(&self, state: FmuState) -> Ret<Vec<u8>>;
    /// A saved state from bytes `serialize_state` made.
    fn deserialize_state(&self, bytes: &[u8]) -> Ret<FmuState>;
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

/// The live instance and what must outlive it. Fields drop in order: the instance
/// (freed by its own `Drop`) before the sink its logger writes into, the library its
/// functions live in and the folder the library was unpacked into.
struct Inner {
    name: String,
    major: u32,
    instance: Mutex<Box<dyn Instance>>,
    sink: Box<LogSink>,
    _lib: libloading::Library,
    dir: tempfile::TempDir,
}

impl Inner {
    fn messages(&self) -> Vec<String> {
        self.sink.messages.lock().map(|mut m| std::mem::take(&mut *m)).unwrap_or_default()
    }

    /// Runs `f` on the instance (calls serialised); a failure becomes an error naming the
    /// function and its status, with the FMU's messages.
    fn call<T>(&self, f: impl FnOnce(&dyn Instance) -> Ret<T>) -> Result<T, FmuError> {
        let r = {
            let g = self.instance.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            f(&**g)
        };
        r.map_err(|e| self.failed(e))
    }

    fn failed(&self, e: Failed) -> FmuError {
        FmuError::Call { instance: self.name.clone(), function: e.function, status: Status::from_c(e.status).name_in(self.major), messages: self.messages() }
    }
}

/// A saved state of an imported FMU; freed with `fmi2FreeFMUstate` (`fmi3FreeFMUState`)
/// when dropped, before the instance (it holds the instance alive).
struct StateHandle {
    state: FmuState,
    inner: Arc<Inner>,
}

// SAFETY: the state is only touched through the owning instance, under its lock.
unsafe impl Send for StateHandle {}

impl Drop for StateHandle {
    fn drop(&mut self) {
        let state = &mut self.state;
        let _ = self.inner.call(|i| {
            i.free_state(state);
            Ok(())
        });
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
        let sink_ptr: *const LogSink = &*sink;
        let instance: Option<Box<dyn Instance>> = if v3 {
            // FMI 3.0 gives the resources as a folder path with a trailing separator.
            let res = CString::new(format!("{}/", dir.path().join("resources").display())).unwrap_or_default();
            v3::V3::instantiate(&lib, &origin, &cname, &token, &res, options.logging_on, sink_ptr)?.map(|i| Box::new(i) as Box<dyn Instance>)
        } else {
            let res = CString::new(file_uri(&dir.path().join("resources"))).unwrap_or_default();
            v2::V2::instantiate(&lib, &origin, &cname, &token, &res, options.logging_on, sink_ptr)?.map(|i| Box::new(i) as Box<dyn Instance>)
        };
        let Some(instance) = instance else {
            let messages = sink.messages.lock().map(|m| m.clone()).unwrap_or_default();
            let function = if v3 { v3::V3::INSTANTIATE } else { v2::V2::INSTANTIATE };
            return Err(FmuError::Call { instance: name.into(), function, status: "a null instance", messages });
        };
        let inner = Inner { name: name.into(), major: instance.major(), instance: Mutex::new(instance), sink, _lib: lib, dir };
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
        let vr = v.value_ref;
        match (v.var_type, value) {
            (VarType::Real, ParamValue::Number(x)) => inner.call(|i| i.set_real(vr, *x)),
            (VarType::Integer | VarType::Int64 | VarType::Enumeration, ParamValue::Number(x)) => {
                let wide = self.wide(&v);
                let limit = if wide { 2f64.powi(53) } else { i32::MAX as f64 };
                if x.fract() != 0.0 || x.abs() > limit {
                    return Err(wrong("the number"));
                }
                inner.call(|i| i.set_integer(vr, wide, *x as i64))
            }
            (VarType::Boolean, ParamValue::Bool(b)) => inner.call(|i| i.set_boolean(vr, *b)),
            (VarType::String, ParamValue::Text(t)) => {
                let c = CString::new(t.as_str()).map_err(|_| wrong("the string"))?;
                inner.call(|i| i.set_string(vr, &c))
            }
            _ => Err(wrong("the value")),
        }
    }

    /// Whether an integer-like variable travels as 64 bits (FMI 3.0 Int64 and
    /// enumerations) rather than 32.
    fn wide(&self, v: &ScalarVariable) -> bool {
        v.var_type == VarType::Int64 || (v.var_type == VarType::Enumeration && self.inner.major == 3)
    }

    /// `fmi2SetDebugLogging` (`fmi3SetDebugLogging`): switches the named log categories
    /// (all if none) on or off.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<(), FmuError> {
        let c: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap_or_default()).collect();
        let p: Vec<*const c_char> = c.iter().map(|c| c.as_ptr()).collect();
        self.inner.call(|i| i.set_debug_logging(on, &p))
    }

    /// Reads an integer (or enumeration) variable by name; an FMI 3.0 Int64 outside
    /// the 32-bit range is an error.
    pub fn get_integer(&mut self, name: &str) -> Result<i32, FmuError> {
        let v = self.var(name)?.clone();
        let wide = self.inner.major == 3 && v.var_type != VarType::Integer;
        let value = self.inner.call(|i| i.get_integer(v.value_ref, wide))?;
        i32::try_from(value).map_err(|_| FmuError::Variable { instance: self.inner.name.clone(), message: format!("`{name}` = {value} does not fit 32 bits") })
    }

    /// The FMI version of the FMU: 2 or 3.
    pub fn fmi_major_version(&self) -> u32 {
        self.inner.major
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

/// The message for a step that did not complete.
fn refusal_text(inner: &Inner, t: f64, r: StepRefused) -> String {
    match r {
        StepRefused::Call(e) => inner.failed(e).to_string(),
        StepRefused::Discard { terminated, last_successful_time } => {
            let why = match terminated {
                Ok(true) => "the FMU asks to end the simulation (fmi2GetBooleanStatus(fmi2Terminated) = fmi2True)".to_string(),
                Ok(false) => "the FMU did not carry out the step (fmi2Terminated = fmi2False: it may accept a shorter step, which this master does not try)".to_string(),
                Err(s) => format!("the FMU did not carry out the step and gives no reason (fmi2GetBooleanStatus(fmi2Terminated) returned {})", Status::from_c(s).name()),
            };
            let when = last_successful_time.map(|t| format!("; its last successful time is t = {t} s")).unwrap_or_default();
            let messages = inner.messages();
            let said = if messages.is_empty() { String::new() } else { format!("; the FMU said: {}", messages.join(" | ")) };
            format!("fmi2DoStep returned fmi2Discard at t = {t} s: {why}{when}{said}")
        }
        StepRefused::Terminate { reached } => format!("fmi3DoStep asks to terminate the simulation (reached t = {reached} s)"),
        StepRefused::Event => "fmi3DoStep asks for event handling, which a co-simulation without event mode cannot give".into(),
        StepRefused::Early { reached } => format!("fmi3DoStep returned early at t = {reached} s, which was not allowed"),
    }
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
        self.inner.call(|i| i.set_real(vr, value)).map_err(|e| self.err(e))
    }

    fn get_real(&mut self, vr: ValueRef) -> Result<f64, ComponentError> {
        self.inner.call(|i| i.get_real(vr)).map_err(|e| self.err(e))
    }

    fn accepts_input_derivatives(&self) -> bool {
        self.inner.major == 2 && self.md.can_interpolate_inputs
    }

    fn set_real_input_derivative(&mut self, vr: ValueRef, value: f64) -> Result<(), ComponentError> {
        if !self.md.can_interpolate_inputs && self.inner.major == 2 {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "input derivatives (canInterpolateInputs is false)".into() });
        }
        let mut none = false;
        let r = self.inner.call(|i| {
            i.set_real_input_derivative(vr, value).unwrap_or_else(|| {
                none = true;
                Ok(())
            })
        });
        if none {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "input derivatives (FMI 3.0 holds inputs over a step)".into() });
        }
        r.map_err(|e| self.err(e))
    }

    fn enter_initialization(&mut self, start_time: f64) -> Result<(), ComponentError> {
        if self.entered.is_some() {
            return Ok(());
        }
        self.inner.call(|i| i.enter_initialization(start_time)).map_err(|e| self.err(e))?;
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
        self.inner.call(|i| i.exit_initialization()).map_err(|e| self.err(e))?;
        self.initialized = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, dt: f64) -> Result<(), ComponentError> {
        let r = {
            let g = self.inner.instance.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            g.do_step(t, dt)
        };
        r.map_err(|r| ComponentError::StepFailed { component: self.inner.name.clone(), time: t, message: refusal_text(&self.inner, t, r) })
    }

    fn can_save_state(&self) -> bool {
        self.md.can_get_and_set_state
    }

    fn save_state(&mut self) -> Result<SavedState, ComponentError> {
        if !self.md.can_get_and_set_state {
            return Err(self.no_state("saving its state"));
        }
        let state = self.inner.call(|i| i.get_state()).map_err(|e| self.err(e))?;
        Ok(SavedState::new(StateHandle { state, inner: self.inner.clone() }))
    }

    fn restore_state(&mut self, state: &SavedState) -> Result<(), ComponentError> {
        if !self.md.can_get_and_set_state {
            return Err(self.no_state("restoring its state"));
        }
        let h = self.state_of(state)?.state;
        self.inner.call(|i| i.set_state(h)).map_err(|e| self.err(e))
    }

    fn serialize_state(&mut self, state: &SavedState) -> Result<Vec<u8>, ComponentError> {
        if !self.md.can_serialize_state {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "state serialisation (canSerializeFMUstate is false)".into() });
        }
        let h = self.state_of(state)?.state;
        self.inner.call(|i| i.serialize_state(h)).map_err(|e| self.err(e))
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<SavedState, ComponentError> {
        if !self.md.can_serialize_state {
            return Err(ComponentError::Unsupported { component: self.inner.name.clone(), what: "state serialisation (canSerializeFMUstate is false)".into() });
        }
        let state = self.inner.call(|i| i.deserialize_state(bytes)).map_err(|e| self.err(e))?;
        Ok(SavedState::new(StateHandle { state, inner: self.inner.clone() }))
    }
}

impl Drop for FmuComponent {
    fn drop(&mut self) {
        if self.initialized {
            let _ = self.inner.call(|i| {
                i.terminate();
                Ok(())
            });
        }
    }
}
