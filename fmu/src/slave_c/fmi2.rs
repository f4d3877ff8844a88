//! The FMI 2.0 co-simulation functions over [`ComponentSlave<M>`], one generic function
//! per C function of the standard (`fmi2DoStep` is [`do_step`]), returning
//! [`Status`] (`fmi2Status`). [`crate::export_fmi!`] defines the `#[no_mangle]`
//! symbols that call them.
//!
//! Every function that takes an instance runs through [`super::run`]: the instance must
//! be a live one made by [`instantiate`] (FMI 2.0), the pointers are checked before
//! use, a failure is logged with the function's name and a panic is `fmi2Fatal`.
//!
//! # Safety
//! Each function is `unsafe` for the standard's reason: the importer passes pointers
//! that are null or valid for the counts it gives (strings NUL-terminated). Instance
//! and FMU state pointers need no more than that: they are dereferenced only when the
//! registries hold them as live.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int};

use super::{null, run, slice, slice_mut};
use crate::export::FmiVersion;
use crate::fmi2::{Boolean, Byte, CallbackFunctions, Component, FmiString, FmuState, Integer, Real, Status, StatusKind, ValueReference, FALSE};
use crate::slave::{c_str, ComponentSlave, Logger, SlaveError, SlaveModel, R};

const V2: FmiVersion = FmiVersion::V2;

/// Runs `f` on the FMI 2.0 instance `c` ([`super::run`]) and gives its `fmi2Status`.
///
/// # Safety
/// As [`super::run`].
pub unsafe fn with<M: SlaveModel>(c: Component, func: &'static str, f: impl FnOnce(&mut ComponentSlave<M>) -> R<()>) -> Status {
    // SAFETY: as the caller's.
    Status::from(unsafe { run::<M>(c, V2, func, f) })
}

/// `fmi2GetTypesPlatform`: `"default"`.
pub fn get_types_platform() -> *const c_char {
    crate::fmi2::TYPES_PLATFORM.as_ptr().cast()
}

/// `fmi2GetVersion`: `"2.0"`.
pub fn get_version() -> *const c_char {
    crate::fmi2::VERSION.as_ptr().cast()
}

/// `fmi2SetDebugLogging`: `loggingOn` for the `n` categories (none: all of them).
pub unsafe fn set_debug_logging<M: SlaveModel>(c: Component, logging_on: Boolean, n: usize, categories: *const FmiString) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetDebugLogging", |s| {
            let cats = slice(categories, n).ok_or_else(|| null("categories"))?;
            let names: Vec<String> = cats.iter().map(|&p| c_str(p).map(|x| x.into_owned()).unwrap_or_default()).collect();
            s.logger_mut().set(logging_on != FALSE, &names)
        })
    }
}

/// `fmi2Instantiate`: a co-simulation instance, or null after logging why (through
/// the importer's logger, if it gave one).
pub unsafe fn instantiate<M: SlaveModel>(
    instance_name: FmiString,
    fmu_type: c_int,
    guid: FmiString,
    resource_location: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    super::no_unwind(std::ptr::null_mut(), || {
        // SAFETY: the importer passes valid strings or nulls, and a valid callback struct or null.
        let (name, guid, res, callbacks) = unsafe { (c_str(instance_name), c_str(guid), c_str(resource_location), functions.as_ref().copied()) };
        let name = name.map(|n| n.into_owned()).unwrap_or_default();
        let errors = Logger::new(callbacks, &name, true);
        super::instantiate::<M>(&errors, "fmi2Instantiate", || {
            if name.is_empty() {
                return Err(SlaveError::error("instanceName is missing"));
            }
            let guid = guid.ok_or_else(|| SlaveError::error("fmuGUID is missing"))?;
            let log = Logger::new(callbacks, &name, logging_on != FALSE);
            ComponentSlave::<M>::instantiate(&name, fmu_type, &guid, res.as_deref(), log)
        })
    })
}

/// `fmi2FreeInstance`: frees the instance and the FMU states it made; a null, freed or
/// foreign pointer is left alone.
pub unsafe fn free_instance<M: SlaveModel>(c: Component) {
    // SAFETY: `free_instance` dereferences `c` only if it is live.
    super::no_unwind((), || unsafe {
        super::free_instance::<M>(c, V2);
    })
}

/// `fmi2SetupExperiment`: the start time, and the stop time when defined (a step past
/// it is then an error). The tolerance is not used: the sub-step is a parameter.
pub unsafe fn setup_experiment<M: SlaveModel>(c: Component, _tolerance_defined: Boolean, _tolerance: Real, start_time: Real, stop_time_defined: Boolean, stop_time: Real) -> Status {
    let stop = (stop_time_defined != FALSE).then_some(stop_time);
    unsafe { with::<M>(c, "fmi2SetupExperiment", |s| s.setup_experiment(start_time, stop)) }
}

/// `fmi2EnterInitializationMode`: builds the component.
pub unsafe fn enter_initialization_mode<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2EnterInitializationMode", |s| s.enter_initialization()) }
}

/// `fmi2ExitInitializationMode`: initialises the component, then step mode.
pub unsafe fn exit_initialization_mode<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2ExitInitializationMode", |s| s.exit_initialization()) }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2Terminate", |s| s.terminate()) }
}

/// `fmi2Reset`: back to the state after instantiation.
pub unsafe fn reset<M: SlaveModel>(c: Component) -> Status {
    unsafe {
        with::<M>(c, "fmi2Reset", |s| {
            s.reset();
            Ok(())
        })
    }
}

/// `fmi2GetReal` of `n` variables.
pub unsafe fn get_real<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *mut Real) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetReal", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let out = slice_mut(value, n).ok_or_else(|| null("value"))?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = s.get_real(r)?;
            }
            Ok(())
        })
    }
}

/// `fmi2GetInteger` of `n` variables (the model's integer settings).
pub unsafe fn get_integer<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *mut Integer) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetInteger", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let out = slice_mut(value, n).ok_or_else(|| null("value"))?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = s.get_integer(r)?;
            }
            Ok(())
        })
    }
}

/// `fmi2GetBoolean`: the FMUs have no boolean variables (only `n = 0` succeeds).
pub unsafe fn get_boolean<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *mut Boolean) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetBoolean", |_| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            slice_mut(value, n).ok_or_else(|| null("value"))?;
            match vr.first() {
                Some(r) => Err(SlaveError::error(format!("no boolean variable with value reference {r}"))),
                None => Ok(()),
            }
        })
    }
}

/// `fmi2GetString` of `n` variables: the strings stay valid until the next call.
pub unsafe fn get_string<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *mut FmiString) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetString", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let out = slice_mut(value, n).ok_or_else(|| null("value"))?;
            for (o, p) in out.iter_mut().zip(s.get_strings(vr)?) {
                *o = p;
            }
            Ok(())
        })
    }
}

/// `fmi2SetReal` of `n` variables.
pub unsafe fn set_real<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *const Real) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetReal", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let v = slice(value, n).ok_or_else(|| null("value"))?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| s.set_real(r, x))
        })
    }
}

/// `fmi2SetInteger` of `n` variables.
pub unsafe fn set_integer<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *const Integer) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetInteger", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let v = slice(value, n).ok_or_else(|| null("value"))?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| s.set_integer(r, x))
        })
    }
}

/// `fmi2SetBoolean`: the FMUs have no boolean variables (only `n = 0` succeeds).
pub unsafe fn set_boolean<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *const Boolean) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetBoolean", |_| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            slice(value, n).ok_or_else(|| null("value"))?;
            match vr.first() {
                Some(r) => Err(SlaveError::error(format!("no boolean variable with value reference {r}"))),
                None => Ok(()),
            }
        })
    }
}

/// `fmi2SetString` of `n` variables.
pub unsafe fn set_string<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, value: *const FmiString) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetString", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let v = slice(value, n).ok_or_else(|| null("value"))?;
            vr.iter().zip(v).try_for_each(|(&r, &p)| {
                let text = c_str(p).ok_or_else(|| null("value[i]"))?;
                s.set_string(r, &text)
            })
        })
    }
}

/// `fmi2GetFMUstate`: allocates a new state when `*state` is null, else overwrites it.
pub unsafe fn get_fmu_state<M: SlaveModel>(c: Component, state: *mut FmuState) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetFMUstate", |s| {
            if state.is_null() {
                return Err(null("FMUstate"));
            }
            let new = s.get_state()?;
            super::put_state(s, state, new)
        })
    }
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: SlaveModel>(c: Component, state: FmuState) -> Status {
    unsafe { with::<M>(c, "fmi2SetFMUstate", |s| s.set_state(super::state::<M>(state, V2)?)) }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to null.
pub unsafe fn free_fmu_state<M: SlaveModel>(c: Component, state: *mut FmuState) -> Status {
    unsafe { with::<M>(c, "fmi2FreeFMUstate", |_| super::free_state::<M>(state, V2)) }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: SlaveModel>(c: Component, state: FmuState, size: *mut usize) -> Status {
    unsafe {
        with::<M>(c, "fmi2SerializedFMUstateSize", |s| {
            let st = super::state::<M>(state, V2)?;
            if size.is_null() {
                return Err(null("size"));
            }
            *size = s.serialize(st)?.len();
            Ok(())
        })
    }
}

/// `fmi2SerializeFMUstate`: the state's bytes into a buffer of exactly their size.
pub unsafe fn serialize_fmu_state<M: SlaveModel>(c: Component, state: FmuState, bytes: *mut Byte, size: usize) -> Status {
    unsafe {
        with::<M>(c, "fmi2SerializeFMUstate", |s| {
            let data = s.serialize(super::state::<M>(state, V2)?)?;
            if data.len() != size {
                return Err(SlaveError::error(format!("the buffer holds {size} bytes, the state needs {}", data.len())));
            }
            let out = slice_mut(bytes as *mut u8, size).ok_or_else(|| null("serializedState"))?;
            out.copy_from_slice(&data);
            Ok(())
        })
    }
}

/// `fmi2DeSerializeFMUstate`: allocates a new state when `*state` is null, else overwrites it.
pub unsafe fn de_serialize_fmu_state<M: SlaveModel>(c: Component, bytes: *const Byte, size: usize, state: *mut FmuState) -> Status {
    unsafe {
        with::<M>(c, "fmi2DeSerializeFMUstate", |s| {
            if state.is_null() {
                return Err(null("FMUstate"));
            }
            let data = slice(bytes as *const u8, size).ok_or_else(|| null("serializedState"))?;
            let new = s.deserialize(data)?;
            super::put_state(s, state, new)
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
pub unsafe fn get_directional_derivative<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2GetDirectionalDerivative", |_| Err(SlaveError::error("directional derivatives are not provided by this FMU"))) }
}

/// `fmi2SetRealInputDerivatives`: first-order derivatives of the inputs (an input then
/// varies linearly over the next step).
pub unsafe fn set_real_input_derivatives<M: SlaveModel>(c: Component, vr: *const ValueReference, n: usize, order: *const Integer, value: *const Real) -> Status {
    unsafe {
        with::<M>(c, "fmi2SetRealInputDerivatives", |s| {
            let vr = slice(vr, n).ok_or_else(|| null("vr"))?;
            let order = slice(order, n).ok_or_else(|| null("order"))?;
            let v = slice(value, n).ok_or_else(|| null("value"))?;
            (0..n).try_for_each(|i| s.set_input_derivative(vr[i], order[i], v[i]))
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
pub unsafe fn get_real_output_derivatives<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2GetRealOutputDerivatives", |_| Err(SlaveError::error("output derivatives are not provided (maxOutputDerivativeOrder = 0)"))) }
}

/// `fmi2DoStep`: synchronous; the state is kept, so rollback with `fmi2SetFMUstate`
/// works whatever `noSetFMUStatePriorToCurrentPoint` says.
pub unsafe fn do_step<M: SlaveModel>(c: Component, t: Real, h: Real, _no_set_prior: Boolean) -> Status {
    unsafe { with::<M>(c, "fmi2DoStep", |s| s.do_step(t, h)) }
}

/// `fmi2CancelStep`: steps are synchronous, there is nothing to cancel.
pub unsafe fn cancel_step<M: SlaveModel>(c: Component) -> Status {
    unsafe { with::<M>(c, "fmi2CancelStep", |_| Err(SlaveError::error("steps are synchronous: there is no running step to cancel"))) }
}

/// `fmi2GetStatus`: only meaningful after an `fmi2Pending` step, which never happens.
pub unsafe fn get_status<M: SlaveModel>(c: Component, kind: c_int, _value: *mut c_int) -> Status {
    unsafe { with::<M>(c, "fmi2GetStatus", |_| Err(SlaveError::error(format!("status kind {kind} is not available: steps are synchronous")))) }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
pub unsafe fn get_real_status<M: SlaveModel>(c: Component, kind: c_int, value: *mut Real) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetRealStatus", |s| {
            if value.is_null() {
                return Err(null("value"));
            }
            if kind != StatusKind::LastSuccessfulTime as c_int {
                return Err(SlaveError::error(format!("real status kind {kind} is not available (only fmi2LastSuccessfulTime)")));
            }
            *value = s.time();
            Ok(())
        })
    }
}

/// `fmi2GetIntegerStatus`: no integer status exists in FMI 2.0 co-simulation.
pub unsafe fn get_integer_status<M: SlaveModel>(c: Component, kind: c_int, _value: *mut Integer) -> Status {
    unsafe { with::<M>(c, "fmi2GetIntegerStatus", |_| Err(SlaveError::error(format!("integer status kind {kind} is not available")))) }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (always false: the model never asks to stop).
pub unsafe fn get_boolean_status<M: SlaveModel>(c: Component, kind: c_int, value: *mut Boolean) -> Status {
    unsafe {
        with::<M>(c, "fmi2GetBooleanStatus", |_| {
            if value.is_null() {
                return Err(null("value"));
            }
            if kind != StatusKind::Terminated as c_int {
                return Err(SlaveError::error(format!("boolean status kind {kind} is not available (only fmi2Terminated)")));
            }
            *value = FALSE;
            Ok(())
        })
    }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` never applies (steps are synchronous).
pub unsafe fn get_string_status<M: SlaveModel>(c: Component, kind: c_int, _value: *mut FmiString) -> Status {
    unsafe { with::<M>(c, "fmi2GetStringStatus", |_| Err(SlaveError::error(format!("string status kind {kind} is not available: steps are synchronous")))) }
}
