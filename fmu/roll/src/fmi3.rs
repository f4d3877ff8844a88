//! The same model behind the FMI 3.0 co-simulation interface (the second target).
//!
//! The functions share [`crate::slave::RollSlave`] with FMI 2.0. FMI 3.0 differs in
//! what matters here: value references are unique across types (the enumeration
//! `mass_motion` is `VR3_MASS_MOTION`, read and written as Int64; the string
//! `mass_motion_file` is `VR3_MASS_MOTION_FILE`; the independent `time` is
//! `VR3_TIME`, all in `slosh_fmu::roll`), the resources come as a folder path, the logger is not variadic, and
//! inputs are held over a step (FMI 3.0 has no input derivatives). Event mode, model
//! exchange, scheduled execution, clocks and the integer, boolean and binary types of
//! other widths are not offered: those functions return `fmi3Error` with a message.

use std::ffi::{c_char, c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use slosh_fmu::fmi2::Status;
use slosh_fmu::roll::{self, VR3_MASS_MOTION, VR3_MASS_MOTION_FILE, VR3_TIME};

use crate::slave::{c_str, Category, Fmi3LogMessage, Logger, RollSlave, SlaveError};
use crate::{null, slice, slice_mut, with};

type Instance = *mut c_void;
type Vrs = *const u32;

/// The value references and values of a scalar get or set: neither pointer null while
/// its count is positive, and one value per reference (every variable is a scalar).
///
/// # Safety
/// The pointers must be valid for their counts.
unsafe fn scalars<'a, T>(vr: Vrs, n: usize, values: *const T, n_values: usize) -> Result<(&'a [u32], &'a [T]), SlaveError> {
    let r = unsafe { slice(vr, n) }.ok_or_else(|| null("valueReferences"))?;
    let v = unsafe { slice(values, n_values) }.ok_or_else(|| null("values"))?;
    same_count(n, n_values)?;
    Ok((r, v))
}

/// [`scalars`] for a get: the values are written.
///
/// # Safety
/// As for [`scalars`].
unsafe fn scalars_mut<'a, T>(vr: Vrs, n: usize, values: *mut T, n_values: usize) -> Result<(&'a [u32], &'a mut [T]), SlaveError> {
    let r = unsafe { slice(vr, n) }.ok_or_else(|| null("valueReferences"))?;
    let v = unsafe { slice_mut(values, n_values) }.ok_or_else(|| null("values"))?;
    same_count(n, n_values)?;
    Ok((r, v))
}

fn same_count(n: usize, n_values: usize) -> Result<(), SlaveError> {
    if n != n_values {
        return Err(SlaveError::error(format!("{n} value references but {n_values} values (all are scalars)")));
    }
    Ok(())
}

/// `fmi3GetVersion`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(c: Instance, on: bool, n: usize, categories: *const *const c_char) -> c_int {
    unsafe { crate::fmi2SetDebugLogging(c, on as c_int, n, categories) }
}

/// `fmi3InstantiateCoSimulation` (no event mode; early return and intermediate
/// updates are not used).
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: Vrs,
    _n_required_intermediate: usize,
    env: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _intermediate_update: *const c_void,
) -> Instance {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer passes NUL-terminated strings or nulls.
        let (name, token, res) = unsafe { (c_str(name), c_str(token), c_str(resource_path)) };
        let name = name.map(|n| n.into_owned()).unwrap_or_default();
        let log = Logger::new_fmi3(env, log_message, &name, logging_on);
        let errors = Logger::new_fmi3(env, log_message, &name, true);
        let fail = |m: &str| {
            errors.log(Status::Error, Category::Error, &format!("fmi3InstantiateCoSimulation: {m}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName is missing");
        }
        if event_mode_used {
            return fail("event mode is not supported (hasEventMode=\"false\")");
        }
        let Some(token) = token else { return fail("instantiationToken is missing") };
        let resources = res.filter(|r| !r.is_empty()).map(|r| PathBuf::from(r.into_owned()));
        match RollSlave::with_resources(&name, &token, resources, log) {
            Ok(s) => Box::into_raw(Box::new(s)) as Instance,
            Err(e) => fail(&e.message),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateModelExchange`: not offered.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
) -> Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as above.
        let name = unsafe { c_str(name) }.map(|n| n.into_owned()).unwrap_or_default();
        Logger::new_fmi3(env, log_message, &name, true).log(Status::Error, Category::Error, "this FMU offers co-simulation only");
    }));
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: not offered.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log_message: Option<Fmi3LogMessage>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: as above.
        let name = unsafe { c_str(name) }.map(|n| n.into_owned()).unwrap_or_default();
        Logger::new_fmi3(env, log_message, &name, true).log(Status::Error, Category::Error, "this FMU offers co-simulation only");
    }));
    std::ptr::null_mut()
}

/// `fmi3FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: Instance) {
    unsafe { crate::fmi2FreeInstance(c) }
}

/// `fmi3EnterInitializationMode`: the start time; tolerance and stop time are not used.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> c_int {
    unsafe {
        with(c, "fmi3EnterInitializationMode", |s| {
            s.setup_experiment(start_time)?;
            s.enter_initialization()
        })
    }
}

/// `fmi3ExitInitializationMode`: straight to step mode (no event mode).
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: Instance) -> c_int {
    unsafe { with(c, "fmi3ExitInitializationMode", |s| s.exit_initialization()) }
}

/// `fmi3Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: Instance) -> c_int {
    unsafe { with(c, "fmi3Terminate", |s| s.terminate()) }
}

/// `fmi3Reset`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: Instance) -> c_int {
    unsafe { crate::fmi2Reset(c) }
}

/// `fmi3GetFloat64` (also the independent `time`).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(c: Instance, vr: Vrs, n: usize, values: *mut f64, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3GetFloat64", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = if r == VR3_TIME { s.time() } else { s.get_real(r)? };
            }
            Ok(())
        })
    }
}

/// `fmi3SetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(c: Instance, vr: Vrs, n: usize, values: *const f64, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3SetFloat64", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| if r == VR3_TIME { Err(SlaveError::error("time cannot be set")) } else { s.set_real(r, x) })
        })
    }
}

fn law_vr(r: u32) -> Result<u32, SlaveError> {
    if r == VR3_MASS_MOTION {
        Ok(roll::VR_MASS_MOTION)
    } else {
        Err(SlaveError::error(format!("no Int64 or enumeration variable with value reference {r}")))
    }
}

/// `fmi3GetInt64`: the enumeration `mass_motion`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt64(c: Instance, vr: Vrs, n: usize, values: *mut i64, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3GetInt64", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            for (o, &r) in out.iter_mut().zip(vr) {
                *o = s.get_integer(law_vr(r)?)? as i64;
            }
            Ok(())
        })
    }
}

/// `fmi3SetInt64`: the enumeration `mass_motion`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt64(c: Instance, vr: Vrs, n: usize, values: *const i64, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3SetInt64", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &x)| {
                let x = i32::try_from(x).map_err(|_| SlaveError::error(format!("mass_motion = {x} is not a law")))?;
                s.set_integer(law_vr(r)?, x)
            })
        })
    }
}

fn file_vr(r: u32) -> Result<u32, SlaveError> {
    if r == VR3_MASS_MOTION_FILE {
        Ok(roll::VR_MASS_MOTION_FILE)
    } else {
        Err(SlaveError::error(format!("no string variable with value reference {r}")))
    }
}

/// `fmi3GetString`: `mass_motion_file`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(c: Instance, vr: Vrs, n: usize, values: *mut *const c_char, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3GetString", |s| {
            let (vr, out) = scalars_mut(vr, n, values, n_values)?;
            let inner: Vec<u32> = vr.iter().map(|&r| file_vr(r)).collect::<Result<_, _>>()?;
            for (o, p) in out.iter_mut().zip(s.get_strings(&inner)?) {
                *o = p;
            }
            Ok(())
        })
    }
}

/// `fmi3SetString`: `mass_motion_file`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(c: Instance, vr: Vrs, n: usize, values: *const *const c_char, n_values: usize) -> c_int {
    unsafe {
        with(c, "fmi3SetString", |s| {
            let (vr, v) = scalars(vr, n, values, n_values)?;
            vr.iter().zip(v).try_for_each(|(&r, &p)| {
                let text = c_str(p).ok_or_else(|| null("values[i]"))?;
                s.set_string(file_vr(r)?, &text)
            })
        })
    }
}

/// `fmi3GetFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: Instance, state: *mut *mut c_void) -> c_int {
    unsafe { crate::fmi2GetFMUstate(c, state) }
}

/// `fmi3SetFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: Instance, state: *mut c_void) -> c_int {
    unsafe { crate::fmi2SetFMUstate(c, state) }
}

/// `fmi3FreeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: Instance, state: *mut *mut c_void) -> c_int {
    unsafe { crate::fmi2FreeFMUstate(c, state) }
}

/// `fmi3SerializedFMUStateSize`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: Instance, state: *mut c_void, size: *mut usize) -> c_int {
    unsafe { crate::fmi2SerializedFMUstateSize(c, state, size) }
}

/// `fmi3SerializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(c: Instance, state: *mut c_void, bytes: *mut u8, size: usize) -> c_int {
    unsafe { crate::fmi2SerializeFMUstate(c, state, bytes.cast(), size) }
}

/// `fmi3DeserializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(c: Instance, bytes: *const u8, size: usize, state: *mut *mut c_void) -> c_int {
    unsafe { crate::fmi2DeSerializeFMUstate(c, bytes.cast(), size, state) }
}

/// `fmi3DoStep`: synchronous, never early, never asks for events or termination.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: Instance,
    t: f64,
    h: f64,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> c_int {
    unsafe {
        with(c, "fmi3DoStep", |s| {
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

macro_rules! unsupported {
    ($name:ident ( $($arg:ident : $ty:ty),* ) $what:literal) => {
        #[doc = concat!("`", stringify!($name), "`: not offered (", $what, "); returns `fmi3Error`.")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Instance $(, $arg: $ty)*) -> c_int {
            $(let _ = $arg;)*
            unsafe { with(c, stringify!($name), |_| Err(SlaveError::error(concat!(stringify!($name), ": ", $what)))) }
        }
    };
}

unsupported!(fmi3EnterEventMode() "the FMU has no event mode");
unsupported!(fmi3GetFloat32(vr: Vrs, n: usize, v: *mut f32, nv: usize) "no Float32 variables");
unsupported!(fmi3GetInt8(vr: Vrs, n: usize, v: *mut i8, nv: usize) "no Int8 variables");
unsupported!(fmi3GetUInt8(vr: Vrs, n: usize, v: *mut u8, nv: usize) "no UInt8 variables");
unsupported!(fmi3GetInt16(vr: Vrs, n: usize, v: *mut i16, nv: usize) "no Int16 variables");
unsupported!(fmi3GetUInt16(vr: Vrs, n: usize, v: *mut u16, nv: usize) "no UInt16 variables");
unsupported!(fmi3GetInt32(vr: Vrs, n: usize, v: *mut i32, nv: usize) "no Int32 variables");
unsupported!(fmi3GetUInt32(vr: Vrs, n: usize, v: *mut u32, nv: usize) "no UInt32 variables");
unsupported!(fmi3GetUInt64(vr: Vrs, n: usize, v: *mut u64, nv: usize) "no UInt64 variables");
unsupported!(fmi3GetBoolean(vr: Vrs, n: usize, v: *mut bool, nv: usize) "no Boolean variables");
unsupported!(fmi3GetBinary(vr: Vrs, n: usize, sizes: *mut usize, v: *mut *const u8, nv: usize) "no Binary variables");
unsupported!(fmi3GetClock(vr: Vrs, n: usize, v: *mut bool) "no clocks");
unsupported!(fmi3SetFloat32(vr: Vrs, n: usize, v: *const f32, nv: usize) "no Float32 variables");
unsupported!(fmi3SetInt8(vr: Vrs, n: usize, v: *const i8, nv: usize) "no Int8 variables");
unsupported!(fmi3SetUInt8(vr: Vrs, n: usize, v: *const u8, nv: usize) "no UInt8 variables");
unsupported!(fmi3SetInt16(vr: Vrs, n: usize, v: *const i16, nv: usize) "no Int16 variables");
unsupported!(fmi3SetUInt16(vr: Vrs, n: usize, v: *const u16, nv: usize) "no UInt16 variables");
unsupported!(fmi3SetInt32(vr: Vrs, n: usize, v: *const i32, nv: usize) "no Int32 variables");
unsupported!(fmi3SetUInt32(vr: Vrs, n: usize, v: *const u32, nv: usize) "no UInt32 variables");
unsupported!(fmi3SetUInt64(vr: Vrs, n: usize, v: *const u64, nv: usize) "no UInt64 variables");
unsupported!(fmi3SetBoolean(vr: Vrs, n: usize, v: *const bool, nv: usize) "no Boolean variables");
unsupported!(fmi3SetBinary(vr: Vrs, n: usize, sizes: *const usize, v: *const *const u8, nv: usize) "no Binary variables");
unsupported!(fmi3SetClock(vr: Vrs, n: usize, v: *const bool) "no clocks");
unsupported!(fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize) "the dependencies are in modelDescription.xml");
unsupported!(fmi3GetVariableDependencies(dependent: u32, ei_dependent: *mut usize, independents: *mut u32, ei_independents: *mut usize, kinds: *mut c_int, n: usize) "the dependencies are in modelDescription.xml");
unsupported!(fmi3GetDirectionalDerivative(unknowns: Vrs, n_unknowns: usize, knowns: Vrs, n_knowns: usize, seed: *const f64, n_seed: usize, sens: *mut f64, n_sens: usize) "providesDirectionalDerivatives is false");
unsupported!(fmi3GetAdjointDerivative(unknowns: Vrs, n_unknowns: usize, knowns: Vrs, n_knowns: usize, seed: *const f64, n_seed: usize, sens: *mut f64, n_sens: usize) "providesAdjointDerivatives is false");
unsupported!(fmi3EnterConfigurationMode() "no structural parameters");
unsupported!(fmi3ExitConfigurationMode() "no structural parameters");
unsupported!(fmi3GetIntervalDecimal(vr: Vrs, n: usize, intervals: *mut f64, qualifiers: *mut c_int) "no clocks");
unsupported!(fmi3GetIntervalFraction(vr: Vrs, n: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int) "no clocks");
unsupported!(fmi3GetShiftDecimal(vr: Vrs, n: usize, shifts: *mut f64) "no clocks");
unsupported!(fmi3GetShiftFraction(vr: Vrs, n: usize, counters: *mut u64, resolutions: *mut u64) "no clocks");
unsupported!(fmi3SetIntervalDecimal(vr: Vrs, n: usize, intervals: *const f64) "no clocks");
unsupported!(fmi3SetIntervalFraction(vr: Vrs, n: usize, counters: *const u64, resolutions: *const u64) "no clocks");
unsupported!(fmi3SetShiftDecimal(vr: Vrs, n: usize, shifts: *const f64) "no clocks");
unsupported!(fmi3SetShiftFraction(vr: Vrs, n: usize, counters: *const u64, resolutions: *const u64) "no clocks");
unsupported!(fmi3EvaluateDiscreteStates() "no discrete states");
unsupported!(fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c2: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64) "no event mode");
unsupported!(fmi3EnterContinuousTimeMode() "co-simulation only");
unsupported!(fmi3CompletedIntegratorStep(no_set: bool, enter_event: *mut bool, terminate: *mut bool) "co-simulation only");
unsupported!(fmi3SetTime(t: f64) "co-simulation only");
unsupported!(fmi3SetContinuousStates(x: *const f64, n: usize) "co-simulation only");
unsupported!(fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetEventIndicators(z: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetContinuousStates(x: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize) "co-simulation only");
unsupported!(fmi3GetNumberOfEventIndicators(n: *mut usize) "co-simulation only");
unsupported!(fmi3GetNumberOfContinuousStates(n: *mut usize) "co-simulation only");
unsupported!(fmi3EnterStepMode() "the FMU has no event mode: it is in step mode after initialisation");
unsupported!(fmi3GetOutputDerivatives(vr: Vrs, n: usize, orders: *const i32, v: *mut f64, nv: usize) "maxOutputDerivativeOrder is 0");
unsupported!(fmi3ActivateModelPartition(clock: u32, t: f64) "co-simulation only");

#[cfg(test)]
mod tests {
    use super::*;

    /// Every scalar get and set refuses a value count that differs from the reference
    /// count, and null arrays, with fmi3Error; matching calls work.
    #[test]
    fn scalar_calls_check_their_counts() {
        let token = std::ffi::CString::new(roll::GUID).unwrap();
        let e = Status::Error as c_int;
        unsafe {
            let c = fmi3InstantiateCoSimulation(
                c"x".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                std::ptr::null(),
            );
            assert!(!c.is_null());
            let t = [VR3_TIME, VR3_TIME];
            let mut f = [0.0f64; 2];
            assert_eq!(fmi3GetFloat64(c, t.as_ptr(), 2, f.as_mut_ptr(), 2), 0);
            assert_eq!(fmi3GetFloat64(c, t.as_ptr(), 2, f.as_mut_ptr(), 1), e);
            assert_eq!(fmi3GetFloat64(c, t.as_ptr(), 1, std::ptr::null_mut(), 1), e);
            let law = [VR3_MASS_MOTION];
            let mut i = [0i64; 2];
            assert_eq!(fmi3GetInt64(c, law.as_ptr(), 1, i.as_mut_ptr(), 1), 0);
            assert_eq!(fmi3GetInt64(c, law.as_ptr(), 1, i.as_mut_ptr(), 2), e);
            assert_eq!(fmi3SetInt64(c, law.as_ptr(), 1, [i[0], 0].as_ptr(), 2), e);
            assert_eq!(fmi3SetInt64(c, law.as_ptr(), 1, [i[0]].as_ptr(), 1), 0);
            let file = [VR3_MASS_MOTION_FILE];
            let mut p = [std::ptr::null::<c_char>(); 2];
            assert_eq!(fmi3GetString(c, file.as_ptr(), 1, p.as_mut_ptr(), 1), 0);
            assert_eq!(fmi3GetString(c, file.as_ptr(), 1, p.as_mut_ptr(), 2), e);
            assert_eq!(fmi3SetString(c, file.as_ptr(), 1, p.as_ptr(), 0), e);
            fmi3FreeInstance(c);
        }
    }
}
