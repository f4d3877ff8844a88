//! The exporting side of FMI, for any component: [`ComponentSlave`], one instance of a
//! [`SlaveModel`]'s component behind the FMI 2.0 and 3.0 co-simulation state machine,
//! with one logger ([`Logger`]) and one saved-state format.
//!
//! A model says what its FMU is (its token, its resources, the settings that decide how
//! its component is built) and builds the component; the slave does the rest: the
//! phases (`Instantiated`, `Initialization`, `StepMode`, `Terminated`, `Failed`) and the
//! calls each allows, inputs and parameters set before the component exists (kept and
//! applied when it is built), the time, and the FMU state (get, set, serialise), whose
//! component part is the component's own serialised state ([`Component::serialize_state`]).
//!
//! The slave speaks neither version's C: a failed call is a [`SlaveError`] with an
//! [`Outcome`] (which each version's layer turns into its own status) and a message
//! that names the calls it refers to in the words of the version the instance was made
//! with ([`Call::name`]; the [`Logger`] knows it). The `extern "C"` functions over it
//! are ordinary generic functions, [`crate::slave_c::fmi2`] and
//! [`crate::slave_c::fmi3`]; a cdylib exports them for its model with
//! [`crate::export_fmi!`]. There every call runs inside `catch_unwind` (a panic
//! becomes a fatal status and a failed instance, never an unwind into C).

use std::collections::BTreeMap;
use std::ffi::{c_int, CStr, CString};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use slosh_coupler::{Causality, Component, SavedState};

pub use crate::export::FmiVersion;
use crate::fmi2::{CallbackFunctions, LOG_CATEGORIES};

/// How a call ended, in neither version's words: FMI 2.0's layer returns it as an
/// `fmi2Status` ([`crate::fmi2::Status`]), FMI 3.0's as an `fmi3Status`
/// ([`crate::fmi3::Status`]); the values mean the same in both standards.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Outcome {
    /// All well.
    Ok,
    /// Something is not right, but the computation can go on.
    Warning,
    /// The call was not carried out (a step: repeat it shorter, or stop).
    Discard,
    /// The call failed; the instance may still be reset or freed.
    Error,
    /// The instance is unusable.
    Fatal,
}

/// A failed call: how it ended and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct SlaveError {
    /// The outcome returned to the importer (as its version's status).
    pub status: Outcome,
    /// Message sent to the logger.
    pub message: String,
}

impl SlaveError {
    /// An error ([`Outcome::Error`]) with a message.
    pub fn error(message: impl Into<String>) -> Self {
        Self { status: Outcome::Error, message: message.into() }
    }
}

/// The calls the slave's messages name: each is named in the words of the FMI version
/// the instance was made with ([`Call::name`]), so that an FMI 3.0 importer reads of
/// `fmi3SetFloat64` and `fmi3EnterInitializationMode`, an FMI 2.0 one of `fmi2SetReal`
/// and `fmi2SetupExperiment`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    /// `fmi2Instantiate`, `fmi3InstantiateCoSimulation`.
    Instantiate,
    /// `fmi2SetupExperiment`; FMI 3.0 gives the experiment to `fmi3EnterInitializationMode`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`, `fmi3EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi2ExitInitializationMode`, `fmi3ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi2Terminate`, `fmi3Terminate`.
    Terminate,
    /// `fmi2GetReal`, `fmi3GetFloat64`.
    GetReal,
    /// `fmi2SetReal`, `fmi3SetFloat64`.
    SetReal,
    /// `fmi2SetRealInputDerivatives` (FMI 3.0 has no input derivatives).
    SetRealInputDerivatives,
    /// `fmi2DoStep`, `fmi3DoStep`.
    DoStep,
    /// `fmi2GetFMUstate`, `fmi3GetFMUState`.
    GetFmuState,
    /// `fmi2SetFMUstate`, `fmi3SetFMUState`.
    SetFmuState,
    /// `fmi2SerializeFMUstate`, `fmi3SerializeFMUState`.
    SerializeFmuState,
    /// `fmi2DeSerializeFMUstate`, `fmi3DeserializeFMUState`.
    DeserializeFmuState,
}

impl Call {
    /// The C function's name in FMI `fmi`.
    pub fn name(self, fmi: FmiVersion) -> &'static str {
        let (v2, v3) = match self {
            Call::Instantiate => ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
            Call::SetupExperiment => ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
            Call::EnterInitializationMode => ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
            Call::ExitInitializationMode => ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
            Call::Terminate => ("fmi2Terminate", "fmi3Terminate"),
            Call::GetReal => ("fmi2GetReal", "fmi3GetFloat64"),
            Call::SetReal => ("fmi2SetReal", "fmi3SetFloat64"),
            Call::SetRealInputDerivatives => ("fmi2SetRealInputDerivatives", "input derivatives (which FMI 3.0 does not have)"),
            Call::DoStep => ("fmi2DoStep", "fmi3DoStep"),
            Call::GetFmuState => ("fmi2GetFMUstate", "fmi3GetFMUState"),
            Call::SetFmuState => ("fmi2SetFMUstate", "fmi3SetFMUState"),
            Call::SerializeFmuState => ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
            Call::DeserializeFmuState => ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
        };
        match fmi {
            FmiVersion::V2 => v2,
            FmiVersion::V3 => v3,
        }
    }
}

/// A slave call's result.
pub type R<T> = Result<T, SlaveError>;

/// The log categories, indexed as in [`LOG_CATEGORIES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    /// `logStatusWarning`.
    Warning = 0,
    /// `logStatusError`.
    Error = 1,
    /// `logStatusFatal`.
    Fatal = 2,
    /// `logCalls`.
    Calls = 3,
}

const ALL: usize = 4;

/// The FMI 3.0 `fmi3LogMessageCallback` (not variadic).
pub type Fmi3LogMessage = crate::fmi3::LogMessageCallback;

/// Where messages go.
#[derive(Clone, Copy)]
enum Sink {
    None,
    Fmi2(CallbackFunctions),
    Fmi3(*mut std::ffi::c_void, Fmi3LogMessage),
}

/// Sends messages to the importer's logger callback, filtered by category; knows the
/// FMI version of the instance it logs for (its statuses and its words).
pub struct Logger {
    sink: Sink,
    fmi: FmiVersion,
    instance: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

// SAFETY: the callbacks and the environment pointer are the importer's, valid for the
// instance's life; FMI serialises the calls on one instance, which may move between threads.
unsafe impl Send for Logger {}

impl Logger {
    /// An FMI 2.0 logger for `instance`; errors and warnings on, call tracing when `logging_on`.
    pub fn new(callbacks: Option<CallbackFunctions>, instance: &str, logging_on: bool) -> Self {
        let instance = CString::new(instance.replace('\0', "")).unwrap_or_default();
        let sink = callbacks.map(Sink::Fmi2).unwrap_or(Sink::None);
        Self { sink, fmi: FmiVersion::V2, instance, enabled: [true, true, true, logging_on, false] }
    }

    /// An FMI 3.0 logger (`logMessage` with its instance environment).
    pub fn new_fmi3(env: *mut std::ffi::c_void, log: Option<Fmi3LogMessage>, instance: &str, logging_on: bool) -> Self {
        let mut l = Self::new(None, instance, logging_on);
        l.fmi = FmiVersion::V3;
        if let Some(f) = log {
            l.sink = Sink::Fmi3(env, f);
        }
        l
    }

    /// The FMI version of the instance.
    pub fn fmi(&self) -> FmiVersion {
        self.fmi
    }

    /// Whether a message of `category` would be sent.
    pub fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize] || self.enabled[ALL]
    }

    /// `fmi2SetDebugLogging`, `fmi3SetDebugLogging`: no categories means all of them.
    pub fn set(&mut self, on: bool, categories: &[String]) -> R<()> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for c in categories {
            let k = LOG_CATEGORIES.iter().position(|(n, _)| n == c).ok_or_else(|| {
                SlaveError::error(format!(
                    "unknown log category `{c}` (known: {})",
                    LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ))
            })?;
            self.enabled[k] = on;
        }
        Ok(())
    }

    /// Sends `message` if its category is enabled.
    pub fn log(&self, status: Outcome, category: Category, message: &str) {
        if !self.enabled(category) {
            return;
        }
        let cat = CString::new(LOG_CATEGORIES[category as usize].0).unwrap_or_default();
        match self.sink {
            Sink::None => {}
            Sink::Fmi2(cb) => {
                let Some(f) = cb.logger else { return };
                // The message is already formatted: it goes as the format itself with every
                // `%` doubled, so that a printf-style logger prints it unchanged and a logger
                // that reads only the format string sees the whole text.
                let msg = CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
                // SAFETY: the importer promised a valid logger for the instance's life; the
                // format has no conversion, so no variadic argument is read.
                unsafe {
                    f(cb.component_environment, self.instance.as_ptr(), crate::fmi2::Status::from(status) as c_int, cat.as_ptr(), msg.as_ptr());
                }
            }
            Sink::Fmi3(env, f) => {
                let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
                // SAFETY: the importer promised a valid callback for the instance's life.
                unsafe { f(env, crate::fmi3::Status::from(status) as c_int, cat.as_ptr(), msg.as_ptr()) };
            }
        }
    }
}

/// The FMI state machine's states (co-simulation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// After instantiation or a reset.
    Instantiated,
    /// Between entering and leaving initialisation mode.
    Initialization,
    /// Stepping.
    StepMode,
    /// After terminating.
    Terminated,
    /// After a failed step or a panic: only reset and free remain.
    Failed,
}

/// Parses the resource location URI given at instantiation into a folder.
pub fn resource_dir(uri: &str) -> R<PathBuf> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| uri.strip_prefix("file:/").map(|r| format!("/{r}")))
        .ok_or_else(|| SlaveError::error(format!("fmuResourceLocation `{uri}` is not a file:// URI of a local folder")))?;
    let decoded = percent_encoding::percent_decode_str(&rest)
        .decode_utf8()
        .map_err(|e| SlaveError::error(format!("fmuResourceLocation `{uri}`: {e}")))?;
    Ok(PathBuf::from(decoded.into_owned()))
}

/// Reads a C string argument; null gives `None`.
///
/// # Safety
/// `p` must be null or point to a NUL-terminated string.
pub unsafe fn c_str<'a>(p: *const std::ffi::c_char) -> Option<std::borrow::Cow<'a, str>> {
    if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy())
    }
}

/// What an FMU is, beside the component the slave runs: the part of an FMU that differs
/// from one model to the next.
///
/// The model is made at instantiation (from the token and the resources folder); its
/// [`SlaveModel::Settings`] are what the importer may change before initialisation
/// besides the component's own parameters (for the roll model: the mass-motion law, its
/// file, the sub-step); [`SlaveModel::build`] makes the component from them.
pub trait SlaveModel: Send + Sized + 'static {
    /// The component inside.
    type C: Component;
    /// The settings the component is built from; part of the FMU state.
    type Settings: Clone + PartialEq + Send + Serialize + DeserializeOwned + 'static;

    /// The model at instantiation: checks the instantiation token (the GUID of FMI 2.0)
    /// and reads what it needs from the resources folder.
    fn instantiate(token: &str, resources: Option<&Path>) -> R<Self>;

    /// The settings after instantiation and after a reset.
    fn default_settings(&self) -> Self::Settings;

    /// Builds the component named `name` from `settings`, starting at `start_time`.
    fn build(&mut self, name: &str, settings: &Self::Settings, start_time: f64) -> R<Self::C>;

    /// The FMU's real variables: `(name, value reference, causality, start value)`;
    /// those of the component (with the start values of its inputs and parameters) and
    /// the model's real settings.
    fn real_variables(&self) -> Vec<(String, u32, Causality, Option<f64>)>;

    /// The real setting with value reference `vr`, if it is one.
    fn real_setting<'a>(&self, _settings: &'a mut Self::Settings, _vr: u32) -> Option<&'a mut f64> {
        None
    }

    /// Sets the integer setting `vr` (the model has none by default).
    fn set_integer(&self, _settings: &mut Self::Settings, vr: u32, _value: i32) -> R<()> {
        Err(SlaveError::error(format!("no integer variable with value reference {vr}")))
    }

    /// The integer setting `vr`.
    fn get_integer(&self, _settings: &Self::Settings, vr: u32) -> R<i32> {
        Err(SlaveError::error(format!("no integer variable with value reference {vr}")))
    }

    /// Sets the string setting `vr`.
    fn set_string(&self, _settings: &mut Self::Settings, vr: u32, _value: &str) -> R<()> {
        Err(SlaveError::error(format!("no string variable with value reference {vr}")))
    }

    /// The string setting `vr`.
    fn get_string(&self, _settings: &Self::Settings, vr: u32) -> R<String> {
        Err(SlaveError::error(format!("no string variable with value reference {vr}")))
    }

    /// The FMI 3.0 value reference of the independent variable `time`.
    fn fmi3_time_vr(&self) -> u32;

    /// The component's own time, if it keeps one (else the slave counts `t + h`).
    fn component_time(&self, _component: &Self::C) -> Option<f64> {
        None
    }

    /// The name of the integer setting `vr`, for messages.
    fn integer_name(&self, vr: u32) -> String {
        format!("integer #{vr}")
    }

    /// The name of the string setting `vr`, for messages.
    fn string_name(&self, vr: u32) -> String {
        format!("string #{vr}")
    }

    /// The FMI 2.0 integer value reference behind an FMI 3.0 `Int64` one (FMI 3.0's are
    /// unique across types), if there is one.
    fn fmi3_integer(&self, _vr3: u32) -> Option<u32> {
        None
    }

    /// The FMI 2.0 string value reference behind an FMI 3.0 one, if there is one.
    fn fmi3_string(&self, _vr3: u32) -> Option<u32> {
        None
    }
}

/// A saved FMU state (`fmi2FMUstate` points to one).
#[derive(Debug)]
pub struct FmuState<S> {
    settings: S,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    pending: BTreeMap<u32, f64>,
    component: Option<SavedState>,
}

/// The serialised form of an [`FmuState`]: the slave's part around the component's own bytes.
#[derive(Serialize, Deserialize)]
struct Wire<S> {
    magic: [u8; 8],
    settings: S,
    phase: Phase,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    pending: Vec<(u32, f64)>,
    component: Option<Vec<u8>>,
}

/// The first bytes of every serialised state of a [`ComponentSlave`]: the format's
/// name and version. Version 2 added the stop time and the checksum.
pub const STATE_MAGIC: [u8; 8] = *b"SLOSHFS2";

/// The header of the first format (no stop time, no checksum), refused by name.
const STATE_MAGIC_V1: [u8; 8] = *b"SLOSHFS1";

/// The bytes of the checksum that ends every serialised state.
pub const CHECKSUM_BYTES: usize = 8;

/// The checksum of a serialised state: 64-bit FNV-1a over every byte before it
/// (little-endian at the end of the state). Each step of FNV-1a is a bijection of
/// its state for a given byte, so a state with any one byte changed never matches;
/// a truncated or lengthened one practically never does.
pub fn state_checksum(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

/// One instance of a model's FMU.
pub struct ComponentSlave<M: SlaveModel> {
    log: Logger,
    name: String,
    model: M,
    settings: M::Settings,
    start_time: f64,
    /// The stop time of `fmi2SetupExperiment` (FMI 3.0: `fmi3EnterInitializationMode`)
    /// when the importer defined one: a step past it is an error.
    stop_time: Option<f64>,
    time: f64,
    phase: Phase,
    component: Option<M::C>,
    /// Inputs and component parameters set before the component exists (or since its
    /// settings changed), applied when it is built.
    pending: BTreeMap<u32, f64>,
    dirty: bool,
    strings: Vec<CString>,
}

impl<M: SlaveModel> std::fmt::Debug for ComponentSlave<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ComponentSlave").field("name", &self.name).field("phase", &self.phase).field("time", &self.time).finish_non_exhaustive()
    }
}

impl<M: SlaveModel> ComponentSlave<M> {
    /// `fmi2Instantiate`: checks the kind, reads the resource location URI.
    pub fn instantiate(name: &str, fmu_type: c_int, token: &str, resource_uri: Option<&str>, log: Logger) -> R<Self> {
        if fmu_type != 1 {
            return Err(SlaveError::error(format!("fmuType {fmu_type} is not fmi2CoSimulation (1); this FMU offers co-simulation only")));
        }
        let resources = match resource_uri {
            Some(u) if !u.is_empty() => Some(resource_dir(u)?),
            _ => None,
        };
        Self::with_resources(name, token, resources, log)
    }

    /// An instance with its resources folder given as a path (FMI 3.0's `resourcePath`).
    pub fn with_resources(name: &str, token: &str, resources: Option<PathBuf>, log: Logger) -> R<Self> {
        let model = M::instantiate(token, resources.as_deref())?;
        let settings = model.default_settings();
        Ok(Self {
            log,
            name: name.to_string(),
            model,
            settings,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            phase: Phase::Instantiated,
            component: None,
            pending: BTreeMap::new(),
            dirty: true,
            strings: Vec::new(),
        })
    }

    /// The logger.
    pub fn logger(&self) -> &Logger {
        &self.log
    }

    /// The logger, mutably.
    pub fn logger_mut(&mut self) -> &mut Logger {
        &mut self.log
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The settings now.
    pub fn settings(&self) -> &M::Settings {
        &self.settings
    }

    /// The state machine's state.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Marks the instance unusable (after a panic).
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    fn expect(&self, func: &str, allowed: &[Phase]) -> R<()> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(SlaveError::error(format!("{func} is not allowed in state {:?}", self.phase)))
        }
    }

    /// The name of `call` in the instance's FMI version.
    fn call(&self, call: Call) -> &'static str {
        call.name(self.log.fmi())
    }

    fn comp(&mut self) -> R<&mut M::C> {
        let enter = self.call(Call::EnterInitializationMode);
        self.component.as_mut().ok_or_else(|| SlaveError::error(format!("the model is not built yet (call {enter} first)")))
    }

    fn variable(&self, vr: u32) -> Option<(String, Causality, Option<f64>)> {
        self.model.real_variables().into_iter().find(|v| v.1 == vr).map(|v| (v.0, v.2, v.3))
    }

    fn real_name(&self, vr: u32) -> String {
        self.variable(vr).map(|v| v.0).unwrap_or_else(|| format!("#{vr}"))
    }

    /// A component's error as the slave's, with a variable the component names by its
    /// value reference named as the FMU's `modelDescription.xml` does.
    fn named(&self, e: slosh_coupler::ComponentError) -> SlaveError {
        match e {
            slosh_coupler::ComponentError::BadAccess { component, value_ref, reason } => SlaveError::error(format!(
                "component `{component}`: variable `{}` (value reference {value_ref}) {reason}",
                self.real_name(value_ref)
            )),
            e => SlaveError::error(e.to_string()),
        }
    }

    fn settable(&self, what: &str) -> R<()> {
        match self.phase {
            Phase::Instantiated | Phase::Initialization => Ok(()),
            p => Err(SlaveError::error(format!("parameter `{what}` cannot change in state {p:?} (only before {})", self.call(Call::ExitInitializationMode)))),
        }
    }

    /// Builds the component from the settings if they changed since the last build,
    /// then applies the inputs and parameters set so far.
    fn ensure_built(&mut self) -> R<()> {
        if !self.dirty && self.component.is_some() {
            return Ok(());
        }
        let mut c = self.model.build(&self.name, &self.settings, self.start_time)?;
        for (&vr, &x) in &self.pending {
            c.set_real(vr, x).map_err(|e| self.named(e))?;
        }
        self.component = Some(c);
        self.dirty = false;
        Ok(())
    }

    /// `fmi2SetupExperiment` (FMI 3.0: the experiment of `fmi3EnterInitializationMode`):
    /// the start time, and the stop time when the importer defines one
    /// (`stopTimeDefined`); a step that would end past it is then refused
    /// ([`ComponentSlave::do_step`]), as FMI 2.0 and 3.0 require.
    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> R<()> {
        self.expect(self.call(Call::SetupExperiment), &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(SlaveError::error(format!("startTime = {start_time} is not finite")));
        }
        if let Some(stop) = stop_time {
            if !(stop.is_finite() && stop >= start_time) {
                return Err(SlaveError::error(format!("stopTime = {stop} must be finite and not before startTime = {start_time}")));
            }
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        self.time = start_time;
        self.dirty = true;
        Ok(())
    }

    /// The stop time the importer defined, if it did.
    pub fn stop_time(&self) -> Option<f64> {
        self.stop_time
    }

    /// `fmi2EnterInitializationMode`: builds the component from the settings.
    pub fn enter_initialization(&mut self) -> R<()> {
        self.expect(self.call(Call::EnterInitializationMode), &[Phase::Instantiated])?;
        self.phase = Phase::Initialization;
        self.ensure_built()
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> R<()> {
        self.expect(self.call(Call::ExitInitializationMode), &[Phase::Initialization])?;
        self.ensure_built()?;
        let t0 = self.start_time;
        self.comp()?.initialize(t0).map_err(|e| SlaveError::error(e.to_string()))?;
        self.time = t0;
        self.phase = Phase::StepMode;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> R<()> {
        self.expect(self.call(Call::Terminate), &[Phase::StepMode])?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation, with default settings.
    pub fn reset(&mut self) {
        self.settings = self.model.default_settings();
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.phase = Phase::Instantiated;
        self.component = None;
        self.pending.clear();
        self.dirty = true;
    }

    /// Sets one real variable (`fmi2SetReal`, `fmi3SetFloat64`).
    pub fn set_real(&mut self, vr: u32, value: f64) -> R<()> {
        let mut scratch = self.settings.clone();
        if self.model.real_setting(&mut scratch, vr).is_some() {
            self.settable(&self.real_name(vr))?;
            if !value.is_finite() {
                return Err(SlaveError::error(format!("{} = {value} is not finite", self.real_name(vr))));
            }
            if let Some(slot) = self.model.real_setting(&mut self.settings, vr) {
                *slot = value;
            }
            self.dirty = true;
            return Ok(());
        }
        let Some((name, causality, _)) = self.variable(vr) else {
            return Err(SlaveError::error(format!("no real variable with value reference {vr}")));
        };
        match causality {
            Causality::Input => {
                self.expect(&format!("{}({name})", self.call(Call::SetReal)), &[Phase::Instantiated, Phase::Initialization, Phase::StepMode])?;
                if !value.is_finite() {
                    return Err(SlaveError::error(format!("{name} = {value} is not finite")));
                }
            }
            Causality::Parameter => {
                self.settable(&name)?;
                if !value.is_finite() {
                    return Err(SlaveError::error(format!("{name} = {value} is not finite")));
                }
            }
            _ => return Err(SlaveError::error(format!("real variable {name} cannot be set"))),
        }
        if let Some(c) = self.component.as_mut() {
            if let Err(e) = c.set_real(vr, value) {
                return Err(self.named(e));
            }
        }
        self.pending.insert(vr, value);
        Ok(())
    }

    /// One real variable (`fmi2GetReal`, `fmi3GetFloat64`).
    pub fn get_real(&mut self, vr: u32) -> R<f64> {
        let mut scratch = self.settings.clone();
        if let Some(v) = self.model.real_setting(&mut scratch, vr) {
            return Ok(*v);
        }
        let Some((_, causality, start)) = self.variable(vr) else {
            return Err(SlaveError::error(format!("no real variable with value reference {vr}")));
        };
        if matches!(causality, Causality::Input | Causality::Parameter) && (self.component.is_none() || self.dirty) {
            return Ok(self.pending.get(&vr).copied().or(start).unwrap_or(0.0));
        }
        self.expect(&format!("{} of a calculated variable", self.call(Call::GetReal)), &[Phase::Initialization, Phase::StepMode, Phase::Terminated])?;
        self.ensure_built()?;
        let r = self.comp()?.get_real(vr);
        r.map_err(|e| self.named(e))
    }

    /// `fmi2SetRealInputDerivatives` of one input.
    pub fn set_input_derivative(&mut self, vr: u32, order: c_int, value: f64) -> R<()> {
        if !matches!(self.variable(vr), Some((_, Causality::Input, _))) {
            return Err(SlaveError::error(format!("{} is not an input", self.real_name(vr))));
        }
        if order != 1 {
            return Err(SlaveError::error(format!("order {order} of {} is not supported (only 1)", self.real_name(vr))));
        }
        self.expect(self.call(Call::SetRealInputDerivatives), &[Phase::Initialization, Phase::StepMode])?;
        if !value.is_finite() {
            return Err(SlaveError::error(format!("the derivative of {} = {value} is not finite", self.real_name(vr))));
        }
        self.ensure_built()?;
        let r = self.comp()?.set_real_input_derivative(vr, value);
        r.map_err(|e| self.named(e))
    }

    /// Sets one integer variable (`fmi2SetInteger`; FMI 3.0: `fmi3SetInt64` of an enumeration).
    pub fn set_integer(&mut self, vr: u32, value: i32) -> R<()> {
        let mut s = self.settings.clone();
        self.model.get_integer(&s, vr)?;
        self.settable(&self.model.integer_name(vr))?;
        self.model.set_integer(&mut s, vr, value)?;
        self.settings = s;
        self.dirty = true;
        Ok(())
    }

    /// One integer variable (`fmi2GetInteger`; FMI 3.0: `fmi3GetInt64` of an enumeration).
    pub fn get_integer(&self, vr: u32) -> R<i32> {
        self.model.get_integer(&self.settings, vr)
    }

    /// Sets one string variable (`fmi2SetString`, `fmi3SetString`).
    pub fn set_string(&mut self, vr: u32, value: &str) -> R<()> {
        let mut s = self.settings.clone();
        self.model.get_string(&s, vr)?;
        self.settable(&self.model.string_name(vr))?;
        self.model.set_string(&mut s, vr, value)?;
        self.settings = s;
        self.dirty = true;
        Ok(())
    }

    /// Several string variables (`fmi2GetString`, `fmi3GetString`): the pointers stay
    /// valid until the next call.
    pub fn get_strings(&mut self, vrs: &[u32]) -> R<Vec<*const std::ffi::c_char>> {
        self.strings.clear();
        for &vr in vrs {
            let s = self.model.get_string(&self.settings, vr)?;
            self.strings.push(CString::new(s.replace('\0', "")).unwrap_or_default());
        }
        Ok(self.strings.iter().map(|s| s.as_ptr()).collect())
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, t: f64, h: f64) -> R<()> {
        self.expect(self.call(Call::DoStep), &[Phase::StepMode])?;
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(SlaveError::error(format!("communicationStepSize = {h} at t = {t} must be positive and finite")));
        }
        if let Some(stop) = self.stop_time {
            // A master's t + h drifts by a few ulps from the stop time it aims at: a
            // step that ends within 1e-9 of the larger of the stop time and the step
            // is at the stop time, not past it.
            if t + h - stop > 1e-9 * stop.abs().max(h) {
                return Err(SlaveError::error(format!(
                    "the step from t = {t} by {h} ends at {} s, past the stopTime = {stop} s defined in {}; the step was not taken",
                    t + h,
                    self.call(Call::SetupExperiment)
                )));
            }
        }
        let r = self.comp()?.do_step(t, h);
        match r {
            Ok(()) => {
                self.time = t + h;
                Ok(())
            }
            Err(e) => {
                self.phase = Phase::Failed;
                Err(SlaveError::error(e.to_string()))
            }
        }
    }

    /// The time of the last completed step (`fmi2LastSuccessfulTime`).
    pub fn time(&self) -> f64 {
        match &self.component {
            Some(c) if !self.dirty => self.model.component_time(c).unwrap_or(self.time),
            _ => self.time,
        }
    }

    /// The FMI 3.0 value reference of `time`.
    pub fn fmi3_time_vr(&self) -> u32 {
        self.model.fmi3_time_vr()
    }

    /// `fmi2GetFMUstate`: a complete copy of the instance's state.
    pub fn get_state(&mut self) -> R<FmuState<M::Settings>> {
        self.expect(self.call(Call::GetFmuState), &[Phase::Instantiated, Phase::Initialization, Phase::StepMode, Phase::Terminated])?;
        let component = match self.component.as_mut() {
            Some(c) if !self.dirty => Some(c.save_state().map_err(|e| SlaveError::error(e.to_string()))?),
            _ => None,
        };
        Ok(FmuState {
            settings: self.settings.clone(),
            phase: self.phase,
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            pending: self.pending.clone(),
            component,
        })
    }

    /// `fmi2SetFMUstate`. The component is rebuilt only when it does not exist or was
    /// built from other settings or another start; otherwise its state is restored in
    /// place, which is what makes repeated rollbacks of an expensive component cheap.
    pub fn set_state(&mut self, s: &FmuState<M::Settings>) -> R<()> {
        self.expect(self.call(Call::SetFmuState), &[Phase::Instantiated, Phase::Initialization, Phase::StepMode, Phase::Terminated])?;
        let reuse = self.component.is_some()
            && !self.dirty
            && self.settings == s.settings
            && self.start_time.to_bits() == s.start_time.to_bits()
            && matches!(self.phase, Phase::StepMode | Phase::Terminated)
            && matches!(s.phase, Phase::StepMode | Phase::Terminated);
        self.settings = s.settings.clone();
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.time = s.time;
        self.pending = s.pending.clone();
        if !reuse {
            self.dirty = true;
            self.component = None;
        }
        if let Some(saved) = &s.component {
            if !reuse {
                self.ensure_built()?;
                let t0 = self.start_time;
                if matches!(s.phase, Phase::StepMode | Phase::Terminated) {
                    self.comp()?.initialize(t0).map_err(|e| SlaveError::error(e.to_string()))?;
                }
            }
            self.comp()?.restore_state(saved).map_err(|e| SlaveError::error(e.to_string()))?;
        }
        self.phase = s.phase;
        Ok(())
    }

    /// `fmi2SerializeFMUstate`: the bytes of a saved state.
    pub fn serialize(&mut self, s: &FmuState<M::Settings>) -> R<Vec<u8>> {
        if s.phase == Phase::Failed {
            return Err(SlaveError::error("cannot serialise the state of a failed instance"));
        }
        let component = match (&s.component, self.component.as_mut()) {
            (Some(saved), Some(c)) => Some(c.serialize_state(saved).map_err(|e| SlaveError::error(e.to_string()))?),
            (Some(_), None) => return Err(SlaveError::error("cannot serialise a model state before the model is built")),
            (None, _) => None,
        };
        let w = Wire {
            magic: STATE_MAGIC,
            settings: s.settings.clone(),
            phase: s.phase,
            start_time: s.start_time,
            stop_time: s.stop_time,
            time: s.time,
            pending: s.pending.iter().map(|(&k, &v)| (k, v)).collect(),
            component,
        };
        let mut bytes = postcard::to_stdvec(&w).map_err(|e| SlaveError::error(format!("the state cannot be serialised: {e}")))?;
        let sum = state_checksum(&bytes);
        bytes.extend_from_slice(&sum.to_le_bytes());
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate`: a saved state from bytes made by [`ComponentSlave::serialize`].
    pub fn deserialize(&mut self, bytes: &[u8]) -> R<FmuState<M::Settings>> {
        let bad = |m: &str| SlaveError::error(m);
        let serialize = self.call(Call::SerializeFmuState);
        if bytes.len() >= 8 && bytes[..8] == STATE_MAGIC_V1 {
            return Err(bad("the state has the format of an older build of this FMU (header SLOSHFS1, without checksum), which this build does not read"));
        }
        if bytes.len() < 8 || bytes[..8] != STATE_MAGIC {
            return Err(bad("not a state of this FMU (wrong header)"));
        }
        if bytes.len() < 8 + CHECKSUM_BYTES {
            return Err(bad(&format!("the state is {} bytes long, too short to hold its checksum: it was cut short", bytes.len())));
        }
        let (body, tail) = bytes.split_at(bytes.len() - CHECKSUM_BYTES);
        let stored = u64::from_le_bytes(tail.try_into().expect("eight bytes"));
        let computed = state_checksum(body);
        if stored != computed {
            return Err(bad(&format!(
                "the state's checksum does not match its {} bytes (stored {stored:016x}, computed {computed:016x}): the bytes were changed or cut after {serialize} wrote them; the state was refused",
                bytes.len()
            )));
        }
        let (w, rest): (Wire<M::Settings>, _) = postcard::take_from_bytes(body).map_err(|e| bad(&format!("not a state of this FMU: {e}")))?;
        if !rest.is_empty() {
            return Err(bad(&format!("not a state of this FMU: {} bytes after the state", rest.len())));
        }
        let component = match &w.component {
            Some(b) => {
                // The component's own deserialiser needs a component built as the state's.
                let same = self.component.is_some() && !self.dirty && self.settings == w.settings && self.start_time.to_bits() == w.start_time.to_bits();
                if same {
                    Some(self.comp()?.deserialize_state(b).map_err(|e| bad(&e.to_string()))?)
                } else {
                    let mut c = self.model.build(&self.name, &w.settings, w.start_time)?;
                    Some(c.deserialize_state(b).map_err(|e| bad(&e.to_string()))?)
                }
            }
            None => None,
        };
        Ok(FmuState {
            settings: w.settings,
            phase: w.phase,
            start_time: w.start_time,
            stop_time: w.stop_time,
            time: w.time,
            pending: w.pending.into_iter().collect(),
            component,
        })
    }
}
