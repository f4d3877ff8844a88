//! The safe side of the exported FMU: one instance of the roll model behind the FMI
//! 2.0 co-simulation state machine.
//!
//! The model inside is `slosh_structure::StructureComponent<SphericRoll>`,
//! built exactly as `slosh run` builds a `spheric_roll` structure, so the FMU and the
//! native program compute the same numbers.

use std::ffi::{c_int, CStr, CString};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use slosh_structure::StructureComponent;
use slosh_coupler::{Component, SavedState};
use slosh_fmu::fmi2::{CallbackFunctions, Status, LOG_CATEGORIES};
use slosh_fmu::roll::{self, Kind, Law};
use slosh_structure::{MassMotion, RollParams, Sinusoid, SphericRoll, Still, TableColumns, Tabulated};

/// A failed call: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct SlaveError {
    /// Status returned to the importer.
    pub status: Status,
    /// Message sent to the logger.
    pub message: String,
}

impl SlaveError {
    /// An `fmi2Error` with a message.
    pub fn error(message: impl Into<String>) -> Self {
        Self { status: Status::Error, message: message.into() }
    }
}

type R<T> = Result<T, SlaveError>;

/// `message`, written by the slave shared with FMI 2.0, in FMI 3.0's words: the
/// functions and statuses the FMI 3.0 importer called or got (`fmi2SetReal` is
/// `fmi3SetFloat64`, `fmi2Error` is `fmi3Error`, ...).
pub fn fmi3_names(message: &str) -> String {
    const NAMES: [(&str, &str); 12] = [
        ("fmi2SetRealInputDerivatives", "input derivatives (which FMI 3.0 does not have)"),
        ("fmi2GetReal", "fmi3GetFloat64"),
        ("fmi2SetReal", "fmi3SetFloat64"),
        ("fmi2GetInteger", "fmi3GetInt64"),
        ("fmi2SetInteger", "fmi3SetInt64"),
        ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
        ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
        ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
        ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
        ("FMUstate", "FMUState"),
        ("fmi2True", "true"),
        ("fmi2False", "false"),
    ];
    let mut m = message.to_string();
    for (a, b) in NAMES {
        m = m.replace(a, b);
    }
    m.replace("fmi2", "fmi3")
}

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
pub type Fmi3LogMessage = unsafe extern "C" fn(env: *mut std::ffi::c_void, status: c_int, category: *const std::ffi::c_char, message: *const std::ffi::c_char);

/// Where messages go.
#[derive(Clone, Copy)]
enum Sink {
    None,
    Fmi2(CallbackFunctions),
    Fmi3(*mut std::ffi::c_void, Fmi3LogMessage),
}

/// Sends messages to the importer's logger callback, filtered by category.
pub struct Logger {
    sink: Sink,
    instance: CString,
    enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    /// An FMI 2.0 logger for `instance`; errors and warnings on, call tracing when `logging_on`.
    pub fn new(callbacks: Option<CallbackFunctions>, instance: &str, logging_on: bool) -> Self {
        let instance = CString::new(instance.replace('\0', "")).unwrap_or_default();
        let sink = callbacks.map(Sink::Fmi2).unwrap_or(Sink::None);
        Self { sink, instance, enabled: [true, true, true, logging_on, false] }
    }

    /// An FMI 3.0 logger (`logMessage` with its instance environment).
    pub fn new_fmi3(env: *mut std::ffi::c_void, log: Option<Fmi3LogMessage>, instance: &str, logging_on: bool) -> Self {
        let mut l = Self::new(None, instance, logging_on);
        if let Some(f) = log {
            l.sink = Sink::Fmi3(env, f);
        }
        l
    }

    /// Whether a message of `category` would be sent.
    pub fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize] || self.enabled[ALL]
    }

    /// `fmi2SetDebugLogging`: no categories means all of them.
    pub fn set(&mut self, on: bool, categories: &[String]) -> R<()> {
        if categories.is_empty() {
            self.enabled = [on; LOG_CATEGORIES.len()];
            return Ok(());
        }
        for c in categories {
            let k = LOG_CATEGORIES.iter().position(|(n, _)| n == c).ok_or_else(|| {
                SlaveError::error(format!(
                    "fmi2SetDebugLogging: unknown log category `{c}` (known: {})",
                    LOG_CATEGORIES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
                ))
            })?;
            self.enabled[k] = on;
        }
        Ok(())
    }

    /// Sends `message` if its category is enabled.
    pub fn log(&self, status: Status, category: Category, message: &str) {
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
                    f(cb.component_environment, self.instance.as_ptr(), status as c_int, cat.as_ptr(), msg.as_ptr());
                }
            }
            Sink::Fmi3(env, f) => {
                let msg = CString::new(fmi3_names(message).replace('\0', " ")).unwrap_or_default();
                // SAFETY: the importer promised a valid callback for the instance's life.
                unsafe { f(env, status as c_int, cat.as_ptr(), msg.as_ptr()) };
            }
        }
    }
}

/// The FMI state machine's states (co-simulation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    StepMode,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a failed step or a panic: only reset and free remain.
    Failed,
}

/// The FMU's settings: the model parameters plus the law, initial state and sub-step.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The model parameters.
    pub params: RollParams,
    /// Largest RK4 sub-step \[s\].
    pub max_substep: f64,
    /// Initial roll angle \[rad\].
    pub phi_start: f64,
    /// Initial roll rate [rad/s].
    pub phi_dot_start: f64,
    /// Sinusoid amplitude \[m\].
    pub amplitude: f64,
    /// Sinusoid period \[s\].
    pub period: f64,
    /// Sinusoid phase \[deg\].
    pub phase_deg: f64,
    /// Sinusoid ramp \[s\].
    pub ramp: f64,
    /// Position of a still mass \[m\].
    pub xi_still: f64,
    /// The `mass_motion` enumeration value.
    pub law: i32,
    /// The table law's file.
    pub file: String,
}

impl Default for Settings {
    /// The start values of `modelDescription.xml` (one source: [`roll::variables`]).
    fn default() -> Self {
        let mut s = Settings {
            params: RollParams::default(),
            max_substep: 0.0,
            phi_start: 0.0,
            phi_dot_start: 0.0,
            amplitude: 0.0,
            period: 0.0,
            phase_deg: 0.0,
            ramp: 0.0,
            xi_still: 0.0,
            law: 0,
            file: String::new(),
        };
        for v in roll::variables() {
            match v.kind {
                Kind::Real { start: Some(x), .. } if v.causality == "parameter" => {
                    if let Some(slot) = s.real_mut(v.value_ref) {
                        *slot = x;
                    }
                }
                Kind::Law { start } => s.law = start,
                Kind::Text { start } => s.file = start.to_string(),
                _ => {}
            }
        }
        s
    }
}

impl Settings {
    /// The real setting with value reference `vr`, if it is one.
    pub fn real_mut(&mut self, vr: u32) -> Option<&mut f64> {
        let p = &mut self.params;
        Some(match vr {
            8 => &mut p.i0,
            9 => &mut p.m,
            10 => &mut p.s_g,
            11 => &mut p.k_df,
            12 => &mut p.b_phi,
            13 => &mut p.g,
            roll::VR_MAX_SUBSTEP => &mut self.max_substep,
            roll::VR_PHI_START => &mut self.phi_start,
            roll::VR_PHI_DOT_START => &mut self.phi_dot_start,
            roll::VR_AMPLITUDE => &mut self.amplitude,
            roll::VR_PERIOD => &mut self.period,
            roll::VR_PHASE_DEG => &mut self.phase_deg,
            roll::VR_RAMP => &mut self.ramp,
            roll::VR_XI_STILL => &mut self.xi_still,
            _ => return None,
        })
    }

    fn reals(&self) -> Vec<f64> {
        let p = &self.params;
        vec![
            p.i0,
            p.m,
            p.s_g,
            p.k_df,
            p.b_phi,
            p.g,
            self.max_substep,
            self.phi_start,
            self.phi_dot_start,
            self.amplitude,
            self.period,
            self.phase_deg,
            self.ramp,
            self.xi_still,
        ]
    }

    fn from_reals(r: &[f64], law: i32, file: String) -> Option<Self> {
        if r.len() != 14 {
            return None;
        }
        Some(Settings {
            params: RollParams { i0: r[0], m: r[1], s_g: r[2], k_df: r[3], b_phi: r[4], g: r[5] },
            max_substep: r[6],
            phi_start: r[7],
            phi_dot_start: r[8],
            amplitude: r[9],
            period: r[10],
            phase_deg: r[11],
            ramp: r[12],
            xi_still: r[13],
            law,
            file,
        })
    }
}

/// A saved FMU state (`fmi2FMUstate` points to one).
#[derive(Debug)]
pub struct FmuState {
    settings: Settings,
    phase: Phase,
    start_time: f64,
    q: f64,
    component: Option<SavedState>,
}

const MAGIC: &[u8; 8] = b"SLOSHRS1";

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

/// One instance of the roll FMU.
pub struct RollSlave {
    log: Logger,
    name: String,
    resources: Option<PathBuf>,
    settings: Settings,
    start_time: f64,
    phase: Phase,
    component: Option<StructureComponent<SphericRoll>>,
    dirty: bool,
    q: f64,
    table: Option<(PathBuf, Arc<Tabulated>)>,
    strings: Vec<CString>,
}

impl RollSlave {
    /// `fmi2Instantiate`: checks the kind and GUID and reads the resource location.
    pub fn instantiate(name: &str, fmu_type: c_int, guid: &str, resource_uri: Option<&str>, log: Logger) -> R<Self> {
        if fmu_type != 1 {
            return Err(SlaveError::error(format!("fmi2Instantiate: fmuType {fmu_type} is not fmi2CoSimulation (1); this FMU offers co-simulation only")));
        }
        let resources = match resource_uri {
            Some(u) if !u.is_empty() => Some(resource_dir(u)?),
            _ => None,
        };
        Self::with_resources(name, guid, resources, log)
    }

    /// An instance with its resources folder given as a path (FMI 3.0's `resourcePath`).
    pub fn with_resources(name: &str, token: &str, resources: Option<PathBuf>, log: Logger) -> R<Self> {
        if token != roll::GUID {
            return Err(SlaveError::error(format!("instantiation token {token} does not match this FMU's {}", roll::GUID)));
        }
        Ok(Self {
            log,
            name: name.to_string(),
            resources,
            settings: Settings::default(),
            start_time: 0.0,
            phase: Phase::Instantiated,
            component: None,
            dirty: true,
            q: 0.0,
            table: None,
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

    /// The state machine's state.
    pub fn phase(&self) -> Phase {
        self.phase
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

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start_time: f64) -> R<()> {
        self.expect("fmi2SetupExperiment", &[Phase::Instantiated])?;
        if !start_time.is_finite() {
            return Err(SlaveError::error(format!("fmi2SetupExperiment: startTime = {start_time} is not finite")));
        }
        self.start_time = start_time;
        self.dirty = true;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`: builds the model from the settings.
    pub fn enter_initialization(&mut self) -> R<()> {
        self.expect("fmi2EnterInitializationMode", &[Phase::Instantiated])?;
        self.phase = Phase::Initialization;
        self.ensure_built()
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> R<()> {
        self.expect("fmi2ExitInitializationMode", &[Phase::Initialization])?;
        self.ensure_built()?;
        let t0 = self.start_time;
        self.comp()?.initialize(t0).map_err(|e| SlaveError::error(e.to_string()))?;
        self.phase = Phase::StepMode;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> R<()> {
        self.expect("fmi2Terminate", &[Phase::StepMode])?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation, with default settings.
    pub fn reset(&mut self) {
        self.settings = Settings::default();
        self.start_time = 0.0;
        self.phase = Phase::Instantiated;
        self.component = None;
        self.dirty = true;
        self.q = 0.0;
    }

    fn comp(&mut self) -> R<&mut StructureComponent<SphericRoll>> {
        self.component.as_mut().ok_or_else(|| SlaveError::error("the model is not built yet (call fmi2EnterInitializationMode first)"))
    }

    fn table(&mut self, file: &str) -> R<Arc<Tabulated>> {
        let path = if Path::new(file).is_absolute() {
            PathBuf::from(file)
        } else {
            let dir = self.resources.as_ref().ok_or_else(|| {
                SlaveError::error(format!("mass_motion_file `{file}` is relative but no resource location was given at instantiation"))
            })?;
            dir.join(file)
        };
        if let Some((p, t)) = &self.table {
            if *p == path {
                return Ok(t.clone());
            }
        }
        let t = Arc::new(
            Tabulated::from_csv(&path, &TableColumns::default()).map_err(|e| SlaveError::error(format!("mass_motion_file: {e}")))?,
        );
        self.table = Some((path, t.clone()));
        Ok(t)
    }

    /// Builds the model from the settings if they changed since the last build.
    fn ensure_built(&mut self) -> R<()> {
        if !self.dirty && self.component.is_some() {
            return Ok(());
        }
        let s = self.settings.clone();
        let bad = |e: slosh_structure::StructureError| SlaveError::error(e.to_string());
        let motion: Arc<dyn MassMotion> = match Law::from_value(s.law) {
            Some(Law::Table) => self.table(&s.file)?,
            Some(Law::Sinusoid) => Arc::new(Sinusoid::new(s.amplitude, s.period, s.phase_deg.to_radians(), s.ramp).map_err(bad)?),
            Some(Law::Still) => Arc::new(Still { xi: s.xi_still }),
            None => return Err(SlaveError::error(format!("mass_motion = {} is not a law (1 table, 2 sinusoid, 3 still)", s.law))),
        };
        s.params.validate().map_err(bad)?;
        let model = SphericRoll::new(s.params, motion, self.start_time, s.phi_start, s.phi_dot_start, s.max_substep).map_err(bad)?;
        let mut c = StructureComponent::new(&self.name, model);
        c.set_real(roll::VR_Q_FLUID, self.q).map_err(|e| SlaveError::error(e.to_string()))?;
        self.component = Some(c);
        self.dirty = false;
        Ok(())
    }

    fn settable(&self, what: &str) -> R<()> {
        match self.phase {
            Phase::Instantiated | Phase::Initialization => Ok(()),
            p => Err(SlaveError::error(format!("parameter `{what}` cannot change in state {p:?} (only before fmi2ExitInitializationMode)"))),
        }
    }

    fn real_name(vr: u32) -> String {
        roll::variables()
            .into_iter()
            .find(|v| v.value_ref == vr && matches!(v.kind, Kind::Real { .. }))
            .map(|v| v.name.to_string())
            .unwrap_or_else(|| format!("#{vr}"))
    }

    /// `fmi2SetReal` of one variable.
    pub fn set_real(&mut self, vr: u32, value: f64) -> R<()> {
        if vr == roll::VR_Q_FLUID {
            self.expect("fmi2SetReal(Q_fluid)", &[Phase::Instantiated, Phase::Initialization, Phase::StepMode])?;
            if !value.is_finite() {
                return Err(SlaveError::error(format!("Q_fluid = {value} is not finite")));
            }
            self.q = value;
            if let Some(c) = self.component.as_mut() {
                c.set_real(vr, value).map_err(|e| SlaveError::error(e.to_string()))?;
            }
            return Ok(());
        }
        if self.settings.real_mut(vr).is_none() {
            return Err(SlaveError::error(format!("fmi2SetReal: real variable {} cannot be set", Self::real_name(vr))));
        }
        self.settable(&Self::real_name(vr))?;
        if !value.is_finite() {
            return Err(SlaveError::error(format!("fmi2SetReal: {} = {value} is not finite", Self::real_name(vr))));
        }
        if let Some(slot) = self.settings.real_mut(vr) {
            *slot = value;
        }
        self.dirty = true;
        Ok(())
    }

    /// `fmi2GetReal` of one variable.
    pub fn get_real(&mut self, vr: u32) -> R<f64> {
        if let Some(v) = self.settings.real_mut(vr) {
            return Ok(*v);
        }
        if vr == roll::VR_Q_FLUID && self.component.is_none() {
            return Ok(self.q);
        }
        if vr > 7 {
            return Err(SlaveError::error(format!("fmi2GetReal: no real variable with value reference {vr}")));
        }
        self.expect(
            "fmi2GetReal of a calculated variable",
            &[Phase::Initialization, Phase::StepMode, Phase::Terminated],
        )?;
        self.ensure_built()?;
        self.comp()?.get_real(vr).map_err(|e| SlaveError::error(e.to_string()))
    }

    /// `fmi2SetRealInputDerivatives` of one input.
    pub fn set_input_derivative(&mut self, vr: u32, order: c_int, value: f64) -> R<()> {
        if vr != roll::VR_Q_FLUID {
            return Err(SlaveError::error(format!("fmi2SetRealInputDerivatives: {} is not an input", Self::real_name(vr))));
        }
        if order != 1 {
            return Err(SlaveError::error(format!("fmi2SetRealInputDerivatives: order {order} is not supported (only 1)")));
        }
        self.expect("fmi2SetRealInputDerivatives", &[Phase::Initialization, Phase::StepMode])?;
        self.ensure_built()?;
        self.comp()?.set_real_input_derivative(vr, value).map_err(|e| SlaveError::error(e.to_string()))
    }

    /// `fmi2SetInteger` of one variable.
    pub fn set_integer(&mut self, vr: u32, value: i32) -> R<()> {
        if vr != roll::VR_MASS_MOTION {
            return Err(SlaveError::error(format!("fmi2SetInteger: no integer variable with value reference {vr}")));
        }
        self.settable("mass_motion")?;
        if Law::from_value(value).is_none() {
            return Err(SlaveError::error(format!("mass_motion = {value} is not a law (1 table, 2 sinusoid, 3 still)")));
        }
        self.settings.law = value;
        self.dirty = true;
        Ok(())
    }

    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&self, vr: u32) -> R<i32> {
        if vr != roll::VR_MASS_MOTION {
            return Err(SlaveError::error(format!("fmi2GetInteger: no integer variable with value reference {vr}")));
        }
        Ok(self.settings.law)
    }

    /// `fmi2SetString` of one variable.
    pub fn set_string(&mut self, vr: u32, value: &str) -> R<()> {
        if vr != roll::VR_MASS_MOTION_FILE {
            return Err(SlaveError::error(format!("fmi2SetString: no string variable with value reference {vr}")));
        }
        self.settable("mass_motion_file")?;
        self.settings.file = value.to_string();
        self.dirty = true;
        Ok(())
    }

    /// `fmi2GetString` of several variables: the pointers stay valid until the next call.
    pub fn get_strings(&mut self, vrs: &[u32]) -> R<Vec<*const std::ffi::c_char>> {
        self.strings.clear();
        for &vr in vrs {
            if vr != roll::VR_MASS_MOTION_FILE {
                return Err(SlaveError::error(format!("fmi2GetString: no string variable with value reference {vr}")));
            }
            self.strings.push(CString::new(self.settings.file.replace('\0', "")).unwrap_or_default());
        }
        Ok(self.strings.iter().map(|s| s.as_ptr()).collect())
    }

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, t: f64, h: f64) -> R<()> {
        self.expect("fmi2DoStep", &[Phase::StepMode])?;
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return Err(SlaveError::error(format!("fmi2DoStep: communicationStepSize = {h} at t = {t} must be positive and finite")));
        }
        let r = self.comp()?.do_step(t, h);
        r.map_err(|e| {
            self.phase = Phase::Failed;
            SlaveError::error(e.to_string())
        })
    }

    /// The time of the last completed step (`fmi2LastSuccessfulTime`).
    pub fn time(&self) -> f64 {
        self.component.as_ref().map(|c| c.model().state().t).unwrap_or(self.start_time)
    }

    /// `fmi2GetFMUstate`: a complete copy of the instance's state.
    pub fn get_state(&mut self) -> R<FmuState> {
        self.expect("fmi2GetFMUstate", &[Phase::Instantiated, Phase::Initialization, Phase::StepMode, Phase::Terminated])?;
        let component = match self.component.as_mut() {
            Some(c) if !self.dirty => Some(c.save_state().map_err(|e| SlaveError::error(e.to_string()))?),
            _ => None,
        };
        Ok(FmuState { settings: self.settings.clone(), phase: self.phase, start_time: self.start_time, q: self.q, component })
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&mut self, s: &FmuState) -> R<()> {
        self.expect("fmi2SetFMUstate", &[Phase::Instantiated, Phase::Initialization, Phase::StepMode, Phase::Terminated])?;
        self.settings = s.settings.clone();
        self.start_time = s.start_time;
        self.q = s.q;
        self.dirty = true;
        self.component = None;
        if let Some(saved) = &s.component {
            self.ensure_built()?;
            let t0 = self.start_time;
            let c = self.comp()?;
            if matches!(s.phase, Phase::StepMode | Phase::Terminated) {
                c.initialize(t0).map_err(|e| SlaveError::error(e.to_string()))?;
            }
            c.restore_state(saved).map_err(|e| SlaveError::error(e.to_string()))?;
        }
        self.phase = s.phase;
        Ok(())
    }

    /// `fmi2SerializeFMUstate`: the bytes of a saved state.
    pub fn serialize(&mut self, s: &FmuState) -> R<Vec<u8>> {
        let mut out = MAGIC.to_vec();
        let phase: u8 = match s.phase {
            Phase::Instantiated => 0,
            Phase::Initialization => 1,
            Phase::StepMode => 2,
            Phase::Terminated => 3,
            Phase::Failed => return Err(SlaveError::error("cannot serialise the state of a failed instance")),
        };
        out.push(phase);
        for x in s.settings.reals().into_iter().chain([s.start_time, s.q]) {
            out.extend_from_slice(&x.to_bits().to_le_bytes());
        }
        out.extend_from_slice(&s.settings.law.to_le_bytes());
        let file = s.settings.file.as_bytes();
        out.extend_from_slice(&(file.len() as u64).to_le_bytes());
        out.extend_from_slice(file);
        match (&s.component, self.component.as_mut()) {
            (Some(saved), Some(c)) => {
                out.push(1);
                out.extend(c.serialize_state(saved).map_err(|e| SlaveError::error(e.to_string()))?);
            }
            (Some(_), None) => return Err(SlaveError::error("cannot serialise a model state before the model is built")),
            (None, _) => out.push(0),
        }
        Ok(out)
    }

    /// `fmi2DeSerializeFMUstate`: a saved state from bytes made by [`RollSlave::serialize`].
    pub fn deserialize(&mut self, bytes: &[u8]) -> R<FmuState> {
        let bad = |m: &str| SlaveError::error(format!("fmi2DeSerializeFMUstate: {m}"));
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(8).ok_or_else(|| bad("too short"))? != MAGIC {
            return Err(bad("not a state of this FMU (wrong header)"));
        }
        let phase = match r.take(1).ok_or_else(|| bad("truncated"))?[0] {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::StepMode,
            3 => Phase::Terminated,
            p => return Err(bad(&format!("unknown phase {p}"))),
        };
        let mut reals = Vec::new();
        for _ in 0..16 {
            reals.push(f64::from_bits(r.u64().ok_or_else(|| bad("truncated"))?));
        }
        let law = i32::from_le_bytes(r.take(4).ok_or_else(|| bad("truncated"))?.try_into().map_err(|_| bad("truncated"))?);
        let n = r.u64().ok_or_else(|| bad("truncated"))? as usize;
        let file = String::from_utf8(r.take(n).ok_or_else(|| bad("truncated"))?.to_vec()).map_err(|_| bad("file name is not UTF-8"))?;
        let settings = Settings::from_reals(&reals[..14], law, file).ok_or_else(|| bad("settings"))?;
        let has = r.take(1).ok_or_else(|| bad("truncated"))?[0];
        let component = if has == 1 {
            let rest = &bytes[r.at..];
            // The component's own deserialiser needs a built model of this kind.
            if self.component.is_none() {
                let keep = (self.settings.clone(), self.start_time, self.dirty);
                self.settings = settings.clone();
                self.start_time = reals[14];
                self.dirty = true;
                let built = self.ensure_built();
                (self.settings, self.start_time, self.dirty) = (keep.0, keep.1, true);
                built?;
            }
            Some(self.comp()?.deserialize_state(rest).map_err(|e| bad(&e.to_string()))?)
        } else {
            None
        };
        Ok(FmuState { settings, phase, start_time: reals[14], q: reals[15], component })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let s = self.b.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(s)
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn slave() -> RollSlave {
        RollSlave::instantiate("t", 1, roll::GUID, None, Logger::new(None, "t", false)).unwrap()
    }

    /// A slave with the sinusoid law (no resources needed), initialised at 0.
    fn running(k_df: f64) -> RollSlave {
        let mut s = slave();
        s.set_integer(roll::VR_MASS_MOTION, Law::Sinusoid as i32).unwrap();
        s.set_real(11, k_df).unwrap();
        s.setup_experiment(0.0).unwrap();
        s.enter_initialization().unwrap();
        s.exit_initialization().unwrap();
        s
    }

    #[test]
    fn resource_uris_are_decoded() {
        assert_eq!(resource_dir("file:///tmp/a%20b/resources").unwrap(), PathBuf::from("/tmp/a b/resources"));
        assert_eq!(resource_dir("file:/tmp/r").unwrap(), PathBuf::from("/tmp/r"));
        assert_eq!(resource_dir("file://localhost/tmp/r").unwrap(), PathBuf::from("/tmp/r"));
        assert!(resource_dir("http://example.org/r").unwrap_err().message.contains("not a file:// URI"));
    }

    #[test]
    fn instantiate_checks_kind_and_guid() {
        let log = || Logger::new(None, "t", false);
        assert!(RollSlave::instantiate("t", 0, roll::GUID, None, log()).is_err_and(|e| e.message.contains("co-simulation only")));
        assert!(RollSlave::instantiate("t", 1, "{0}", None, log()).is_err_and(|e| e.message.contains("does not match")));
    }

    #[test]
    fn defaults_are_the_model_description_start_values() {
        let s = Settings::default();
        assert_eq!(s.params, RollParams::default());
        assert_eq!((s.max_substep, s.law, s.file.as_str()), (5e-4, Law::Table as i32, roll::TABLE_RESOURCE));
        assert_eq!((s.amplitude, s.period), (-0.1, 1.957));
    }

    #[test]
    fn the_state_machine_refuses_out_of_order_calls() {
        let mut s = slave();
        assert!(s.get_real(1).unwrap_err().message.contains("not allowed in state Instantiated"));
        assert!(s.do_step(0.0, 1e-3).is_err());
        assert!(s.set_integer(roll::VR_MASS_MOTION, 9).unwrap_err().message.contains("not a law"));
        // The table law without a resource location: a clear error at initialisation.
        assert!(s.enter_initialization().unwrap_err().message.contains("no resource location"));
        let mut s = running(0.54);
        assert!(s.set_real(8, 30.0).unwrap_err().message.contains("cannot change"));
        assert!(s.set_real(roll::VR_Q_FLUID, f64::NAN).is_err());
        assert!(s.set_input_derivative(roll::VR_Q_FLUID, 2, 1.0).unwrap_err().message.contains("order 2"));
        assert!(s.do_step(0.0, -1.0).is_err());
        assert!(s.do_step(0.5, 1e-3).unwrap_err().message.contains("model is at t = 0"));
        assert_eq!(s.phase(), Phase::Failed);
    }

    /// A state serialised by one instance, deserialised by a fresh one, continues
    /// to the bit like the original.
    #[test]
    fn serialised_states_move_between_instances() {
        let mut a = running(0.2);
        for k in 0..700 {
            a.set_real(roll::VR_Q_FLUID, (k as f64 * 0.01).sin()).unwrap();
            a.do_step(k as f64 * 1e-3, 1e-3).unwrap();
        }
        let st = a.get_state().unwrap();
        let bytes = a.serialize(&st).unwrap();
        let mut b = slave();
        let st_b = b.deserialize(&bytes).unwrap();
        b.set_state(&st_b).unwrap();
        assert_eq!(b.phase(), Phase::StepMode);
        for k in 700..1400 {
            for s in [&mut a, &mut b] {
                s.set_real(roll::VR_Q_FLUID, (k as f64 * 0.01).sin()).unwrap();
                s.do_step(k as f64 * 1e-3, 1e-3).unwrap();
            }
            for vr in 1..=5 {
                assert_eq!(a.get_real(vr).unwrap().to_bits(), b.get_real(vr).unwrap().to_bits());
            }
        }
        assert!(a.get_real(1).unwrap().abs() > 1e-4, "the model did not move");
        assert!(b.deserialize(&bytes[..bytes.len() - 3]).is_err());
        assert!(b.deserialize(b"not a state at all").unwrap_err().message.contains("header"));
    }

    #[test]
    fn logging_categories_filter_messages() {
        let mut l = Logger::new(None, "t", false);
        assert!(l.enabled(Category::Error) && !l.enabled(Category::Calls));
        l.set(true, &["logCalls".into()]).unwrap();
        assert!(l.enabled(Category::Calls));
        l.set(false, &[]).unwrap();
        assert!(!l.enabled(Category::Error));
        assert!(l.set(true, &["logNothing".into()]).unwrap_err().message.contains("unknown log category"));
    }
}
