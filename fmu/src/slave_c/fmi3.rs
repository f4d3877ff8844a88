//! The FMI 3.0 co-simulation functions over [`ComponentSlave<M>`], one generic function
//! per C function of the standard (`fmi3DoStep` is [`do_step`]), returning FMI 3.0's
//! own [`Status`] (`fmi3OK` ... `fmi3Fatal`). [`crate::export_fmi!`] defines the
//! `#[no_mangle]` symbols that call them.
//!
//! This layer is FMI 3.0's own, not a translation of FMI 2.0's: its instances are made
//! by [`instantiate_co_simulation`] and only they are accepted (an FMI 2.0 instance
//! passed to an `fmi3*` function is `fmi3Error`); its messages name FMI 3.0's
//! functions and arguments (the slave names the calls it refers to in the instance's
//! version, [`crate::slave::Call`]); its checks are those of the FMI 3.0 standard:
//! `nValues` must equal `nValueReferences` (every variable is a scalar), value
//! references are FMI 3.0's, unique across types (`time`, the enumerations read as
//! Int64 and the strings each their own), the independent variable `time` can be read
//! but not set, `fmi3DoStep` must be given its four output pointers, which it always
//! writes on success (no event handling asked for, no termination, no early return),
//! and instantiation refuses event mode (`hasEventMode="false"`).
//!
//! # Safety
//! Each function is `unsafe` for the standard's reason: the importer passes pointers
//! that are null or valid for the counts it gives (strings NUL-terminated). Instance
//! and FMU state pointers need no more than that: they are dereferenced only when the
//! registries hold them as live.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_void};
use std::path::PathBuf;

use super::{null, run, scalars, scalars_mut, slice, slice_mut};
use crate::export::FmiVersion;
use crate::fmi3::{FmiString, FmuState, Instance, InstanceEnvironment, LogMessageCallback, Status, ValueReference};
use crate::slave::{c_str, Category, ComponentSlave, Logger, Outcome, SlaveError, SlaveModel, R};

const V3: FmiVersion = FmiVersion::V3;

/// Runs `f` on the FMI 3.0 instance `c` ([`super::run`]) and gives its `fmi3Status`.
///
/// # Safety
/// As [`super::run`].
pub unsafe fn with<M: SlaveModel>(c: Instance, func: &'static str, f: impl FnOnce(&mut ComponentSlave<M>) -> R<()>) -> Status {
    // SAFETY: as the caller's.
    Status::from(unsafe { run::<M>(c, V3, func, f) })
}

/// A function the FMUs do not offer: `fmi3Error`, with `func: what` logged.
///
/// # Safety
/// As [`super::run`].
pub unsafe fn unsupported<M: SlaveModel>(c: Instance, func: &'static str, what: &'static str) -> Status {
    unsafe { with::<M>(c, func, |_| Err(SlaveError::error(what))) }
}

/// The FMI 2.0 integer value reference (the model's) behind the FMI 3.0 one `r`.
fn integer_vr<M: SlaveModel>(s: &ComponentSlave<M>, r: ValueReference) -> R<u32> {
    s.model().fmi3_integer(r).ok_or_else(|| SlaveError::error(format!("no Int64 or enumeration variable with value reference {r}")))
}

/// The FMI 2.0 string value reference (the model's) behind the FMI 3.0 one `r`.
fn string_vr<M: SlaveModel>(s: &ComponentSlave<M>, r: ValueReference) -> R<u32> {
    s.model().fmi3_string(r).ok_or_else(|| SlaveError::error(format!("no String variable with value reference {r}")))
}

/// `fmi3GetVersion`: `"3.0"`.
pub fn get_version() -> *const c_char {
    crate::fmi3::VERSION.as_ptr()
}

/// `fmi3SetDebugLogging`: `loggingOn` for the `nCategories` categories (none: all of them).
pub unsafe fn set_debug_logging<M: SlaveModel>(c: Instance, logging_on: bool, n: usize, categories: *const FmiString) -> Status {
    unsafe {
        with::<M>(c, "fmi3SetDebugLogging", |s| {
            let cats = slice(categories, n).ok_or_else(|| null("categories"))?;
            let names = cats.iter().map(|&p| c_str(p).map(|x| x.into_owned()).ok_or_else(|| null("categories[i]"))).collect::<R<Vec<String>>>()?;
            s.logger_mut().set(logging_on, &names)
        })
    }
}

/// `fmi3InstantiateCoSimulation`: a co-simulation instance, or null after logging why
/// (through `logMessage`, if given). `instanceName` must be a non-empty string and
/// `instantiationToken` given; `resourcePath` is the resources folder as a path (null:
/// none); event mode is refused (`hasEventMode="false"`); early return and
/// intermediate updates are not used (`providesIntermediateUpdate="false"`), but a
/// positive `nRequiredIntermediateVariables` must come with its array.
pub unsafe fn instantiate_co_simulation<M: SlaveModel>(
    name: FmiString,
    token: FmiString,
    resource_path: FmiString,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    required_intermediate: *const ValueReference,
    n_required_intermediate: usize,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    _intermediate_update: *const c_void,
) -> Instance {
    super::no_unwind(std::ptr::null_mut(), || {
        // SAFETY: the importer passes NUL-terminated strings or nulls.
        let (name, token, res) = unsafe { (c_str(name), c_str(token), c_str(resource_path)) };
        let name = name.map(|n| n.into_owned()).unwrap_or_default();
        let errors = Logger::new_fmi3(env, log_message, &name, true);
        super::instantiate::<M>(&errors, "fmi3InstantiateCoSimulation", || {
            if name.trim().is_empty() {
                return Err(SlaveError::error("instanceName is missing or blank"));
            }
            if event_mode_used {
                return Err(SlaveError::error("event mode is not supported (hasEventMode=\"false\")"));
            }
            if n_required_intermediate > 0 && required_intermediate.is_null() {
                return Err(null("requiredIntermediateVariables"));
            }
            let token = token.ok_or_else(|| SlaveError::error("instantiationToken is missing"))?;
            let resources = res.filter(|r| !r.is_empty()).map(|r| PathBuf::from(r.into_owned()));
            ComponentSlave::<M>::with_resources(&name, &token, resources, Logger::new_fmi3(env, log_message, &name, logging_on))
        })
    })
}

/// An instantiation of an interface type the FMUs do not offer: null, with the reason
/// logged through `logMessage`.
fn refuse_instantiation(name: FmiString, env: InstanceEnvironment, log_message: Option<LogMessageCallback>, func: &str) -> Instance {
    super::no_unwind((), || {
        // SAFETY: the importer passes a NUL-terminated string or null.
        let name = unsafe { c_str(name) }.map(|n| n.into_owned()).unwrap_or_default();
        Logger::new_fmi3(env, log_message, &name, true).log(Outcome::Error, Category::Error, &format!("{func}: this FMU offers co-simulation only"));
    });
    std::ptr::null_mut()
}

/// `fmi3InstantiateModelExchange`: not offered; null.
pub unsafe fn instantiate_model_exchange(
    name: FmiString,
    _token: FmiString,
    _resource_path: FmiString,
    _visible: bool,
    _logging_on: bool,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
) -> Instance {
    refuse_instantiation(name, env, log_message, "fmi3InstantiateModelExchange")
}

/// `fmi3InstantiateScheduledExecution`: not offered; null.
pub unsafe fn instantiate_scheduled_execution(
    name: FmiString,
    _token: FmiString,
    _resource_path: FmiString,
    _visible: bool,
    _logging_on: bool,
    env: InstanceEnvironment,
    log_message: Option<LogMessageCallback>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Instance {
    refuse_instantiation(name, env, log_message, "fmi3InstantiateScheduledExecution")
}

/// `fmi3FreeInstance`: frees the instance and the FMU states it made; a null, freed or
/// foreign pointer (an FMI 2.0 instance too) is left alone.
pub unsafe fn free_instance<M: SlaveModel>(c: Instance) {
    // SAFETY: `free_instance` dereferences `c` only if it is live.
    super::no_unwind((), || unsafe {
        super::free_instance::<M>(c, V3);
    })
}

/// `fmi3EnterInitializationMode`: the start time, and the stop time when defined (a
/// step past it is then an error), then builds the component; the tolerance is not used.
pub unsafe fn enter_initialization_mode<M: SlaveModel>(c: Instance, _tolerance_defined: bool, _tolerance: f64, start_time: f64, stop_time_defined: bool, stop_time: f64) -> Status {
    unsafe {
        with::<M>(c, "fmi3EnterInitializationMode", |s| {
            s.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
            s.enter_initialization()
        })
    }
}

/// `fmi3ExitInitializationMode`: straight to step mode (no event mode).
pub unsafe fn exit_initialization_mode<M: SlaveModel>(c: Instance) -> Status {
    unsafe { with::<M>(c, "fmi3ExitInitializationMode", |s| s.exit_initialization()) }
}

/// `fmi3Terminate`.
pub unsafe fn terminate<M: SlaveModel>(c: Instance) -> Status {
    unsafe { with::<M>(c, "fmi3Terminate", |s| s.terminate()) }
}

/// `fmi3Reset`: back to the state after instantiation.
pub unsafe fn reset<M: SlaveModel>(c: Instance) -> Status {
    unsafe {
        with::<M>(c, "fmi3Reset", |s| {
            s.reset();
            Ok(())
        })
    }
}

/// `fmi3GetFloat64`: the real variables, and the independent variable `time`.
pub unsafe fn get_float64<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *mut f64, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3GetFloat64", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = if r == s.fmi3_time_vr() { s.time() } else { s.get_real(r)? };
            }
            Ok(())
        })
    }
}

/// `fmi3SetFloat64`: the inputs and real parameters (the independent variable `time`
/// cannot be set).
pub unsafe fn set_float64<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *const f64, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3SetFloat64", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| {
                if r == s.fmi3_time_vr() {
                    Err(SlaveError::error("the independent variable time cannot be set"))
                } else {
                    s.set_real(r, x)
                }
            })
        })
    }
}

/// `fmi3GetInt64`: the model's integer (enumeration) settings.
pub unsafe fn get_int64<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *mut i64, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3GetInt64", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = i64::from(s.get_integer(integer_vr(s, r)?)?);
            }
            Ok(())
        })
    }
}

/// `fmi3SetInt64`: the model's integer (enumeration) settings.
pub unsafe fn set_int64<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *const i64, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3SetInt64", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| {
                let x = i32::try_from(x).map_err(|_| SlaveError::error(format!("value {x} does not fit the 32-bit integer of this FMU")))?;
                s.set_integer(integer_vr(s, r)?, x)
            })
        })
    }
}

/// `fmi3GetString`: the model's string settings; the strings stay valid until the next call.
pub unsafe fn get_string<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *mut FmiString, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3GetString", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            let inner: Vec<u32> = vr.iter().map(|&r| string_vr(s, r)).collect::<R<_>>()?;
            for (o, p) in out.iter_mut().zip(s.get_strings(&inner)?) {
                *o = p;
            }
            Ok(())
        })
    }
}

/// `fmi3SetString`: the model's string settings.
pub unsafe fn set_string<M: SlaveModel>(c: Instance, vr: *const ValueReference, n: usize, values: *const FmiString, n_values: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3SetString", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &p)| {
                let text = c_str(p).ok_or_else(|| null("values[i]"))?;
                s.set_string(string_vr(s, r)?, &text)
            })
        })
    }
}

/// `fmi3GetFMUState`: allocates a new state when `*FMUState` is null, else overwrites it.
pub unsafe fn get_fmu_state<M: SlaveModel>(c: Instance, state: *mut FmuState) -> Status {
    unsafe {
        with::<M>(c, "fmi3GetFMUState", |s| {
            if state.is_null() {
                return Err(null("FMUState"));
            }
            let new = s.get_state()?;
            super::put_state(s, state, new)
        })
    }
}

/// `fmi3SetFMUState`.
pub unsafe fn set_fmu_state<M: SlaveModel>(c: Instance, state: FmuState) -> Status {
    unsafe { with::<M>(c, "fmi3SetFMUState", |s| s.set_state(super::state::<M>(state, V3)?)) }
}

/// `fmi3FreeFMUState`: frees `*FMUState` and sets it to null (a null one is nothing to free).
pub unsafe fn free_fmu_state<M: SlaveModel>(c: Instance, state: *mut FmuState) -> Status {
    unsafe { with::<M>(c, "fmi3FreeFMUState", |_| super::free_state::<M>(state, V3)) }
}

/// `fmi3SerializedFMUStateSize`.
pub unsafe fn serialized_fmu_state_size<M: SlaveModel>(c: Instance, state: FmuState, size: *mut usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3SerializedFMUStateSize", |s| {
            let st = super::state::<M>(state, V3)?;
            if size.is_null() {
                return Err(null("size"));
            }
            *size = s.serialize(st)?.len();
            Ok(())
        })
    }
}

/// `fmi3SerializeFMUState`: the state's bytes into `serializedState`, of exactly their size.
pub unsafe fn serialize_fmu_state<M: SlaveModel>(c: Instance, state: FmuState, bytes: *mut u8, size: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi3SerializeFMUState", |s| {
            let data = s.serialize(super::state::<M>(state, V3)?)?;
            if data.len() != size {
                return Err(SlaveError::error(format!("size = {size} bytes, the state needs {} (fmi3SerializedFMUStateSize)", data.len())));
            }
            let out = slice_mut(bytes, size).ok_or_else(|| null("serializedState"))?;
            out.copy_from_slice(&data);
            Ok(())
        })
    }
}

/// `fmi3DeserializeFMUState`: allocates a new state when `*FMUState` is null, else overwrites it.
pub unsafe fn deserialize_fmu_state<M: SlaveModel>(c: Instance, bytes: *const u8, size: usize, state: *mut FmuState) -> Status {
    unsafe {
        with::<M>(c, "fmi3DeserializeFMUState", |s| {
            if state.is_null() {
                return Err(null("FMUState"));
            }
            let data = slice(bytes, size).ok_or_else(|| null("serializedState"))?;
            let new = s.deserialize(data)?;
            super::put_state(s, state, new)
        })
    }
}

/// `fmi3DoStep`: synchronous, never early, never asks for event handling or
/// termination; `lastSuccessfulTime` is the instance's time after the step. The four
/// output pointers must be given; they are written after the step, whatever its outcome.
pub unsafe fn do_step<M: SlaveModel>(
    c: Instance,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Status {
    unsafe {
        with::<M>(c, "fmi3DoStep", |s| {
            for (p, what) in [(event_handling_needed, "eventHandlingNeeded"), (terminate_simulation, "terminateSimulation"), (early_return, "earlyReturn")] {
                if p.is_null() {
                    return Err(null(what));
                }
            }
            if last_successful_time.is_null() {
                return Err(null("lastSuccessfulTime"));
            }
            let r = s.do_step(t, h);
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            *last_successful_time = s.time();
            r
        })
    }
}
