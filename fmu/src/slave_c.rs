//! The FMI 2.0 and 3.0 co-simulation C functions over [`ComponentSlave`], for any
//! [`SlaveModel`]: the helpers here, and the macro [`crate::export_fmi!`] that a cdylib
//! invokes once with its model to define the `#[no_mangle]` functions (every one of the
//! 34 FMI 2.0 co-simulation functions, and the FMI 3.0 ones, so that one library serves
//! an FMI 2.0 and an FMI 3.0 FMU).
//!
//! Each function checks its pointers and runs the safe code inside `catch_unwind`
//! ([`with`]): a failure is a status with its reason sent to the importer's logger, a
//! panic is `Fatal` and a failed instance, never an unwind into C. Instance and FMU
//! state pointers are looked up in registries of the live ones before use, so a
//! freed, foreign or made-up pointer is `Error`, not undefined behaviour. The functions a
//! model does not offer (directional derivatives, output derivatives, asynchronous
//! steps; in FMI 3.0 event mode, model exchange, clocks and the types other than
//! Float64, Int64 and String) return `Error` with a logged message.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard};

use crate::fmi2::{Component, FmuState, Status};
use crate::slave::{Category, ComponentSlave, SlaveError, SlaveModel};

fn code(s: Status) -> c_int {
    s as c_int
}

/// The live instances of this library: address -> the model they are instances of.
/// An instance pointer is used only if it is here, so that a freed, foreign or made-up
/// pointer is answered with `Error` instead of being dereferenced. (A pointer freed and
/// then handed out again by the allocator to a new instance of the same model cannot be
/// told from that new instance: that much no registry can do.)
static INSTANCES: Mutex<BTreeMap<usize, TypeId>> = Mutex::new(BTreeMap::new());

/// The live FMU states of this library: address -> (model, owning instance).
static STATES: Mutex<BTreeMap<usize, (TypeId, usize)>> = Mutex::new(BTreeMap::new());

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // The maps hold plain numbers: a panic while one was locked leaves it consistent.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether `c` is a live instance of `M` made by this library.
pub fn is_live<M: SlaveModel>(c: Component) -> bool {
    lock(&INSTANCES).get(&(c as usize)) == Some(&TypeId::of::<M>())
}

/// A new instance on the heap, registered as live; its pointer for the importer.
pub fn register<M: SlaveModel>(s: ComponentSlave<M>) -> Component {
    let p = Box::into_raw(Box::new(s));
    lock(&INSTANCES).insert(p as usize, TypeId::of::<M>());
    p as Component
}

/// `fmi2FreeInstance`: frees a live instance of `M` and the FMU states it made (FMI:
/// all the memory of the instance); a null, freed or foreign pointer is left alone.
/// Returns whether `c` was a live instance.
///
/// # Safety
/// None beyond FMI's: `c` is any pointer; it is dereferenced only if live.
pub unsafe fn free_instance<M: SlaveModel>(c: Component) -> bool {
    if c.is_null() || lock(&INSTANCES).remove(&(c as usize)).is_none() {
        return false;
    }
    let owned: Vec<usize> = {
        let mut states = lock(&STATES);
        let mine: Vec<usize> = states.iter().filter(|(_, (_, o))| *o == c as usize).map(|(&a, _)| a).collect();
        for a in &mine {
            states.remove(a);
        }
        mine
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        for a in owned {
            // SAFETY: registered by `put_state` from a `Box` of this model's state, and
            // just removed from the registry, so freed once.
            drop(unsafe { Box::from_raw(a as *mut crate::slave::FmuState<M::Settings>) });
        }
        // SAFETY: registered by `register` from a `Box`, just removed: freed once.
        drop(unsafe { Box::from_raw(c as *mut ComponentSlave<M>) });
    }));
    true
}

/// The FMU state behind `state`, if it is a live state of `M` made by this library.
///
/// # Safety
/// None beyond FMI's: `state` is dereferenced only if live.
pub unsafe fn state<'a, M: SlaveModel>(state: FmuState) -> Result<&'a mut crate::slave::FmuState<M::Settings>, SlaveError> {
    if state.is_null() {
        return Err(null("FMUstate"));
    }
    match lock(&STATES).get(&(state as usize)) {
        Some((t, _)) if *t == TypeId::of::<M>() => {}
        _ => return Err(SlaveError::error("FMUstate is not a live state of this FMU (freed already, or never made by fmi2GetFMUstate or fmi2DeSerializeFMUstate)")),
    }
    // SAFETY: live, so a `Box` of this model's state not yet freed; FMI serialises calls.
    Ok(unsafe { &mut *(state as *mut crate::slave::FmuState<M::Settings>) })
}

/// Stores `new` in `*slot` for the instance `owner`: a new registered state when
/// `*slot` is null, else over the live state `*slot` points to.
///
/// # Safety
/// `slot` must be null or valid for a read and a write (FMI's `FMUstate*`).
pub unsafe fn put_state<M: SlaveModel>(owner: &ComponentSlave<M>, slot: *mut FmuState, new: crate::slave::FmuState<M::Settings>) -> Result<(), SlaveError> {
    if slot.is_null() {
        return Err(null("FMUstate"));
    }
    // SAFETY: guaranteed by the caller.
    let current = unsafe { *slot };
    if current.is_null() {
        let p = Box::into_raw(Box::new(new));
        lock(&STATES).insert(p as usize, (TypeId::of::<M>(), owner as *const _ as usize));
        // SAFETY: guaranteed by the caller.
        unsafe { *slot = p as FmuState };
    } else {
        // SAFETY: `state` checks that it is live.
        *unsafe { state::<M>(current) }? = new;
    }
    Ok(())
}

/// `fmi2FreeFMUstate`: frees the live state `*slot` and sets `*slot` to null; a null
/// `slot` or `*slot` is nothing to free.
///
/// # Safety
/// `slot` must be null or valid for a read and a write.
pub unsafe fn free_state<M: SlaveModel>(slot: *mut FmuState) -> Result<(), SlaveError> {
    // SAFETY: guaranteed by the caller.
    if slot.is_null() || unsafe { *slot }.is_null() {
        return Ok(());
    }
    // SAFETY: as above.
    let p = unsafe { *slot };
    // SAFETY: `state` checks that it is live.
    unsafe { state::<M>(p) }?;
    lock(&STATES).remove(&(p as usize));
    // SAFETY: live until the line above, a `Box` of this model's state: freed once.
    drop(unsafe { Box::from_raw(p as *mut crate::slave::FmuState<M::Settings>) });
    // SAFETY: guaranteed by the caller.
    unsafe { *slot = std::ptr::null_mut() };
    Ok(())
}

/// Runs `f` on the instance behind `c`: live-instance check, `catch_unwind`, logging.
/// A null, freed or foreign `c` is `Error` (with no logger to tell: it belongs to the
/// instance). A call that succeeds is logged under `logCalls` (when enabled) after it
/// ran; one that fails logs its failure only, under its status's category.
///
/// # Safety
/// None beyond FMI's: `c` is dereferenced only if it is a live instance of `M`.
pub unsafe fn with<M: SlaveModel>(c: Component, func: &'static str, f: impl FnOnce(&mut ComponentSlave<M>) -> Result<(), SlaveError>) -> c_int {
    if c.is_null() || !is_live::<M>(c) {
        return code(Status::Error);
    }
    let p = c as *mut ComponentSlave<M>;
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: live (checked above); the importer serialises calls per instance.
        let s = unsafe { &mut *p };
        f(s)
    }));
    // SAFETY: as above; the closure has ended.
    let s = unsafe { &mut *p };
    let logged = catch_unwind(AssertUnwindSafe(|| match &r {
        Ok(Ok(())) => {
            if s.logger().enabled(Category::Calls) {
                s.logger().log(Status::Ok, Category::Calls, func);
            }
            code(Status::Ok)
        }
        Ok(Err(e)) => {
            let cat = match e.status {
                Status::Warning => Category::Warning,
                Status::Fatal => Category::Fatal,
                _ => Category::Error,
            };
            // A message that already starts with the function's name is not prefixed again.
            let named = crate::slave::fmi3_names(&e.message).starts_with(&format!("{}:", crate::slave::fmi3_names(func)));
            let message = if named { e.message.clone() } else { format!("{func}: {}", e.message) };
            s.logger().log(e.status, cat, &message);
            code(e.status)
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|m| m.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            s.fail();
            s.logger().log(Status::Fatal, Category::Fatal, &format!("{func}: internal error: {what}"));
            code(Status::Fatal)
        }
    }));
    match logged {
        Ok(status) => status,
        // The logger itself panicked: nothing more to tell, the instance is unusable.
        Err(_) => {
            s.fail();
            code(Status::Fatal)
        }
    }
}

/// A slice from a C array; `None` if the pointer is null while `n > 0`.
///
/// # Safety
/// `p` must point to `n` valid elements when not null.
pub unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice from a C array; `None` if the pointer is null while `n > 0`.
///
/// # Safety
/// `p` must point to `n` valid elements when not null.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The error of a null pointer argument.
pub fn null(what: &str) -> SlaveError {
    SlaveError::error(format!("argument `{what}` is a null pointer"))
}

/// The value references and values of a scalar get or set: neither pointer null while
/// its count is positive, and one value per reference (every variable is a scalar).
///
/// # Safety
/// The pointers must be valid for their counts.
pub unsafe fn scalars<'a, T>(vr: *const u32, n: usize, values: *const T, n_values: usize) -> Result<(&'a [u32], &'a [T]), SlaveError> {
    let r = unsafe { slice(vr, n) }.ok_or_else(|| null("valueReferences"))?;
    let v = unsafe { slice(values, n_values) }.ok_or_else(|| null("values"))?;
    same_count(n, n_values)?;
    Ok((r, v))
}

/// [`scalars`] for a get: the values are written.
///
/// # Safety
/// As for [`scalars`].
pub unsafe fn scalars_mut<'a, T>(vr: *const u32, n: usize, values: *mut T, n_values: usize) -> Result<(&'a [u32], &'a mut [T]), SlaveError> {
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

/// The FMI 2.0 integer value reference behind the FMI 3.0 one `r`.
pub fn integer_vr<M: SlaveModel>(s: &ComponentSlave<M>, r: u32) -> Result<u32, SlaveError> {
    s.model().fmi3_integer(r).ok_or_else(|| SlaveError::error(format!("no Int64 or enumeration variable with value reference {r}")))
}

/// The FMI 2.0 string value reference behind the FMI 3.0 one `r`.
pub fn string_vr<M: SlaveModel>(s: &ComponentSlave<M>, r: u32) -> Result<u32, SlaveError> {
    s.model().fmi3_string(r).ok_or_else(|| SlaveError::error(format!("no string variable with value reference {r}")))
}

/// One FMI 3.0 function the FMUs do not offer: it returns `fmi3Error` with a message.
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($model:ty; $name:ident ( $($arg:ident : $ty:ty),* ) $what:literal) => {
        #[doc = concat!("`", stringify!($name), "`: not offered (", $what, "); returns `fmi3Error`.")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut ::std::ffi::c_void $(, $arg: $ty)*) -> ::std::ffi::c_int {
            $(let _ = $arg;)*
            unsafe { $crate::slave_c::with::<$model>(c, stringify!($name), |_| Err($crate::slave::SlaveError::error(concat!(stringify!($name), ": ", $what)))) }
        }
    };
}

/// Defines every FMI 2.0 and FMI 3.0 co-simulation function (`#[no_mangle]`) of a
/// cdylib over `ComponentSlave<$model>`; invoke it once, at the crate's root.
#[macro_export]
macro_rules! export_fmi {
    ($model:ty) => {
        /// `fmi2GetTypesPlatform`.
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::fmi2::TYPES_PLATFORM.as_ptr().cast()
        }

        /// `fmi2GetVersion`.
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi2::VERSION.as_ptr().cast()
        }

        /// `fmi2SetDebugLogging`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(c: $crate::fmi2::Component, logging_on: $crate::fmi2::Boolean, n: usize, categories: *const $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetDebugLogging", |s| {
                    let cats = $crate::slave_c::slice(categories, n).ok_or_else(|| $crate::slave_c::null("categories"))?;
                    let names: Vec<String> = cats.iter().map(|&p| $crate::slave::c_str(p).map(|x| x.into_owned()).unwrap_or_default()).collect();
                    s.logger_mut().set(logging_on != $crate::fmi2::FALSE, &names)
                })
            }
        }

        /// `fmi2Instantiate`: null on failure (after logging why, if a logger was given).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::fmi2::FmiString,
            fmu_type: ::std::ffi::c_int,
            guid: $crate::fmi2::FmiString,
            resource_location: $crate::fmi2::FmiString,
            functions: *const $crate::fmi2::CallbackFunctions,
            _visible: $crate::fmi2::Boolean,
            logging_on: $crate::fmi2::Boolean,
        ) -> $crate::fmi2::Component {
            let r = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| {
                // SAFETY: the importer passes valid strings or nulls, and a valid callback struct or null.
                let (name, guid, res) = unsafe { ($crate::slave::c_str(instance_name), $crate::slave::c_str(guid), $crate::slave::c_str(resource_location)) };
                let callbacks = if functions.is_null() { None } else { Some(unsafe { *functions }) };
                let name = name.map(|n| n.into_owned()).unwrap_or_default();
                let log = $crate::slave::Logger::new(callbacks, &name, logging_on != $crate::fmi2::FALSE);
                if name.is_empty() {
                    log.log($crate::fmi2::Status::Error, $crate::slave::Category::Error, "fmi2Instantiate: instanceName is missing");
                    return std::ptr::null_mut();
                }
                let Some(guid) = guid else {
                    log.log($crate::fmi2::Status::Error, $crate::slave::Category::Error, "fmi2Instantiate: fmuGUID is missing");
                    return std::ptr::null_mut();
                };
                let log2 = $crate::slave::Logger::new(callbacks, &name, true);
                match $crate::slave::ComponentSlave::<$model>::instantiate(&name, fmu_type, &guid, res.as_deref(), log) {
                    Ok(s) => $crate::slave_c::register(s),
                    Err(e) => {
                        log2.log(e.status, $crate::slave::Category::Error, &e.message);
                        std::ptr::null_mut()
                    }
                }
            }));
            r.unwrap_or(std::ptr::null_mut())
        }

        /// `fmi2FreeInstance`: frees the instance and the FMU states it made; a null,
        /// freed or foreign pointer is left alone.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::fmi2::Component) {
            unsafe { $crate::slave_c::free_instance::<$model>(c) };
        }

        /// `fmi2SetupExperiment`: the start time, and the stop time when defined (a step
        /// past it is then an error). The tolerance is not used: the sub-step is a parameter.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::fmi2::Component,
            _tolerance_defined: $crate::fmi2::Boolean,
            _tolerance: $crate::fmi2::Real,
            start_time: $crate::fmi2::Real,
            stop_time_defined: $crate::fmi2::Boolean,
            stop_time: $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            let stop = (stop_time_defined != $crate::fmi2::FALSE).then_some(stop_time);
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2SetupExperiment", |s| s.setup_experiment(start_time, stop)) }
        }

        /// `fmi2EnterInitializationMode`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2EnterInitializationMode", |s| s.enter_initialization()) }
        }

        /// `fmi2ExitInitializationMode`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2ExitInitializationMode", |s| s.exit_initialization()) }
        }

        /// `fmi2Terminate`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2Terminate", |s| s.terminate()) }
        }

        /// `fmi2Reset`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2Reset", |s| {
                    s.reset();
                    Ok(())
                })
            }
        }

        /// `fmi2GetReal`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetReal", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let out = $crate::slave_c::slice_mut(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    for (o, &r) in out.iter_mut().zip(vr) {
                        *o = s.get_real(r)?;
                    }
                    Ok(())
                })
            }
        }

        /// `fmi2GetInteger`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetInteger", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let out = $crate::slave_c::slice_mut(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    for (o, &r) in out.iter_mut().zip(vr) {
                        *o = s.get_integer(r)?;
                    }
                    Ok(())
                })
            }
        }

        /// `fmi2GetBoolean`: the FMU has no boolean variables.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetBoolean", |_| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    $crate::slave_c::slice_mut(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    match vr.first() {
                        Some(r) => Err($crate::slave::SlaveError::error(format!("no boolean variable with value reference {r}"))),
                        None => Ok(()),
                    }
                })
            }
        }

        /// `fmi2GetString`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetString", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let out = $crate::slave_c::slice_mut(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    for (o, p) in out.iter_mut().zip(s.get_strings(vr)?) {
                        *o = p;
                    }
                    Ok(())
                })
            }
        }

        /// `fmi2SetReal`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetReal", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let v = $crate::slave_c::slice(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    vr.iter().zip(v).try_for_each(|(&r, &x)| s.set_real(r, x))
                })
            }
        }

        /// `fmi2SetInteger`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetInteger", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let v = $crate::slave_c::slice(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    vr.iter().zip(v).try_for_each(|(&r, &x)| s.set_integer(r, x))
                })
            }
        }

        /// `fmi2SetBoolean`: the FMU has no boolean variables.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetBoolean", |_| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    $crate::slave_c::slice(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    match vr.first() {
                        Some(r) => Err($crate::slave::SlaveError::error(format!("no boolean variable with value reference {r}"))),
                        None => Ok(()),
                    }
                })
            }
        }

        /// `fmi2SetString`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetString", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let v = $crate::slave_c::slice(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    vr.iter().zip(v).try_for_each(|(&r, &p)| {
                        let text = $crate::slave::c_str(p).ok_or_else(|| $crate::slave_c::null("value[i]"))?;
                        s.set_string(r, &text)
                    })
                })
            }
        }

        /// `fmi2GetFMUstate`: allocates a new state when `*state` is null, else overwrites it.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(c: $crate::fmi2::Component, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetFMUstate", |s| {
                    if state.is_null() {
                        return Err($crate::slave_c::null("FMUstate"));
                    }
                    let new = s.get_state()?;
                    $crate::slave_c::put_state(s, state, new)
                })
            }
        }

        /// `fmi2SetFMUstate`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetFMUstate", |s| {
                    s.set_state($crate::slave_c::state::<$model>(state)?)
                })
            }
        }

        /// `fmi2FreeFMUstate`: frees `*state` and sets it to null.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(c: $crate::fmi2::Component, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2FreeFMUstate", |_| $crate::slave_c::free_state::<$model>(state))
            }
        }

        /// `fmi2SerializedFMUstateSize`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState, size: *mut usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SerializedFMUstateSize", |s| {
                    let st = $crate::slave_c::state::<$model>(state)?;
                    if size.is_null() {
                        return Err($crate::slave_c::null("size"));
                    }
                    *size = s.serialize(st)?.len();
                    Ok(())
                })
            }
        }

        /// `fmi2SerializeFMUstate`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState, bytes: *mut $crate::fmi2::Byte, size: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SerializeFMUstate", |s| {
                    let data = s.serialize($crate::slave_c::state::<$model>(state)?)?;
                    if data.len() != size {
                        return Err($crate::slave::SlaveError::error(format!("the buffer holds {size} bytes, the state needs {}", data.len())));
                    }
                    let out = $crate::slave_c::slice_mut(bytes as *mut u8, size).ok_or_else(|| $crate::slave_c::null("serializedState"))?;
                    out.copy_from_slice(&data);
                    Ok(())
                })
            }
        }

        /// `fmi2DeSerializeFMUstate`: allocates a new state when `*state` is null, else overwrites it.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: $crate::fmi2::Component, bytes: *const $crate::fmi2::Byte, size: usize, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2DeSerializeFMUstate", |s| {
                    if state.is_null() {
                        return Err($crate::slave_c::null("FMUstate"));
                    }
                    let data = $crate::slave_c::slice(bytes as *const u8, size).ok_or_else(|| $crate::slave_c::null("serializedState"))?;
                    let new = s.deserialize(data)?;
                    $crate::slave_c::put_state(s, state, new)
                })
            }
        }

        /// `fmi2GetDirectionalDerivative`: not provided (`providesDirectionalDerivative="false"`).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::fmi2::Component,
            _unknown: *const $crate::fmi2::ValueReference,
            _n_unknown: usize,
            _known: *const $crate::fmi2::ValueReference,
            _n_known: usize,
            _dv_known: *const $crate::fmi2::Real,
            _dv_unknown: *mut $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2GetDirectionalDerivative", |_| Err($crate::slave::SlaveError::error("directional derivatives are not provided by this FMU"))) }
        }

        /// `fmi2SetRealInputDerivatives`: first-order derivatives of the inputs (an input then
        /// varies linearly over the next step).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::fmi2::Component,
            vr: *const $crate::fmi2::ValueReference,
            n: usize,
            order: *const $crate::fmi2::Integer,
            value: *const $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2SetRealInputDerivatives", |s| {
                    let vr = $crate::slave_c::slice(vr, n).ok_or_else(|| $crate::slave_c::null("vr"))?;
                    let order = $crate::slave_c::slice(order, n).ok_or_else(|| $crate::slave_c::null("order"))?;
                    let v = $crate::slave_c::slice(value, n).ok_or_else(|| $crate::slave_c::null("value"))?;
                    (0..n).try_for_each(|i| s.set_input_derivative(vr[i], order[i], v[i]))
                })
            }
        }

        /// `fmi2GetRealOutputDerivatives`: not provided (`maxOutputDerivativeOrder="0"`).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::fmi2::Component,
            _vr: *const $crate::fmi2::ValueReference,
            _n: usize,
            _order: *const $crate::fmi2::Integer,
            _value: *mut $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2GetRealOutputDerivatives", |_| Err($crate::slave::SlaveError::error("output derivatives are not provided (maxOutputDerivativeOrder = 0)"))) }
        }

        /// `fmi2DoStep`: synchronous; the state is kept, so rollback with `fmi2SetFMUstate` works
        /// whatever `noSetFMUStatePriorToCurrentPoint` says.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(c: $crate::fmi2::Component, t: $crate::fmi2::Real, h: $crate::fmi2::Real, _no_set_prior: $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2DoStep", |s| s.do_step(t, h)) }
        }

        /// `fmi2CancelStep`: steps are synchronous, there is nothing to cancel.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2CancelStep", |_| Err($crate::slave::SlaveError::error("steps are synchronous: there is no running step to cancel"))) }
        }

        /// `fmi2GetStatus`: only meaningful after an `fmi2Pending` step, which never happens.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, _value: *mut ::std::ffi::c_int) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2GetStatus", |_| Err($crate::slave::SlaveError::error(format!("status kind {kind} is not available: steps are synchronous")))) }
        }

        /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetRealStatus", |s| {
                    if value.is_null() {
                        return Err($crate::slave_c::null("value"));
                    }
                    if kind != $crate::fmi2::StatusKind::LastSuccessfulTime as ::std::ffi::c_int {
                        return Err($crate::slave::SlaveError::error(format!("real status kind {kind} is not available (only fmi2LastSuccessfulTime)")));
                    }
                    *value = s.time();
                    Ok(())
                })
            }
        }

        /// `fmi2GetIntegerStatus`: no integer status exists in FMI 2.0 co-simulation.
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, _value: *mut $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2GetIntegerStatus", |_| Err($crate::slave::SlaveError::error(format!("integer status kind {kind} is not available")))) }
        }

        /// `fmi2GetBooleanStatus`: `fmi2Terminated` (always false: the model never asks to stop).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi2GetBooleanStatus", |_| {
                    if value.is_null() {
                        return Err($crate::slave_c::null("value"));
                    }
                    if kind != $crate::fmi2::StatusKind::Terminated as ::std::ffi::c_int {
                        return Err($crate::slave::SlaveError::error(format!("boolean status kind {kind} is not available (only fmi2Terminated)")));
                    }
                    *value = $crate::fmi2::FALSE;
                    Ok(())
                })
            }
        }

        /// `fmi2GetStringStatus`: `fmi2PendingStatus` never applies (steps are synchronous).
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, _value: *mut $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi2GetStringStatus", |_| Err($crate::slave::SlaveError::error(format!("string status kind {kind} is not available: steps are synchronous")))) }
        }

        /// `fmi3GetVersion`.
        #[no_mangle]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            c"3.0".as_ptr()
        }

        /// `fmi3SetDebugLogging`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetDebugLogging(c: *mut ::std::ffi::c_void, on: bool, n: usize, categories: *const *const ::std::ffi::c_char) -> ::std::ffi::c_int {
            unsafe { fmi2SetDebugLogging(c, on as ::std::ffi::c_int, n, categories) }
        }

        /// `fmi3InstantiateCoSimulation` (no event mode; early return and intermediate
        /// updates are not used).
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            name: *const ::std::ffi::c_char,
            token: *const ::std::ffi::c_char,
            resource_path: *const ::std::ffi::c_char,
            _visible: bool,
            logging_on: bool,
            event_mode_used: bool,
            _early_return_allowed: bool,
            _required_intermediate: *const u32,
            _n_required_intermediate: usize,
            env: *mut ::std::ffi::c_void,
            log_message: Option<$crate::slave::Fmi3LogMessage>,
            _intermediate_update: *const ::std::ffi::c_void,
        ) -> *mut ::std::ffi::c_void {
            let r = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| {
                // SAFETY: the importer passes NUL-terminated strings or nulls.
                let (name, token, res) = unsafe { ($crate::slave::c_str(name), $crate::slave::c_str(token), $crate::slave::c_str(resource_path)) };
                let name = name.map(|n| n.into_owned()).unwrap_or_default();
                let log = $crate::slave::Logger::new_fmi3(env, log_message, &name, logging_on);
                let errors = $crate::slave::Logger::new_fmi3(env, log_message, &name, true);
                let fail = |m: &str| {
                    errors.log($crate::fmi2::Status::Error, $crate::slave::Category::Error, &format!("fmi3InstantiateCoSimulation: {m}"));
                    std::ptr::null_mut()
                };
                if name.is_empty() {
                    return fail("instanceName is missing");
                }
                if event_mode_used {
                    return fail("event mode is not supported (hasEventMode=\"false\")");
                }
                let Some(token) = token else { return fail("instantiationToken is missing") };
                let resources = res.filter(|r| !r.is_empty()).map(|r| ::std::path::PathBuf::from(r.into_owned()));
                match $crate::slave::ComponentSlave::<$model>::with_resources(&name, &token, resources, log) {
                    Ok(s) => $crate::slave_c::register(s),
                    Err(e) => fail(&e.message),
                }
            }));
            r.unwrap_or(std::ptr::null_mut())
        }

        /// `fmi3InstantiateModelExchange`: not offered.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            name: *const ::std::ffi::c_char,
            _token: *const ::std::ffi::c_char,
            _resource_path: *const ::std::ffi::c_char,
            _visible: bool,
            _logging_on: bool,
            env: *mut ::std::ffi::c_void,
            log_message: Option<$crate::slave::Fmi3LogMessage>,
        ) -> *mut ::std::ffi::c_void {
            let _ = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| {
                // SAFETY: as above.
                let name = unsafe { $crate::slave::c_str(name) }.map(|n| n.into_owned()).unwrap_or_default();
                $crate::slave::Logger::new_fmi3(env, log_message, &name, true).log($crate::fmi2::Status::Error, $crate::slave::Category::Error, "this FMU offers co-simulation only");
            }));
            std::ptr::null_mut()
        }

        /// `fmi3InstantiateScheduledExecution`: not offered.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            name: *const ::std::ffi::c_char,
            _token: *const ::std::ffi::c_char,
            _resource_path: *const ::std::ffi::c_char,
            _visible: bool,
            _logging_on: bool,
            env: *mut ::std::ffi::c_void,
            log_message: Option<$crate::slave::Fmi3LogMessage>,
            _clock_update: *const ::std::ffi::c_void,
            _lock_preemption: *const ::std::ffi::c_void,
            _unlock_preemption: *const ::std::ffi::c_void,
        ) -> *mut ::std::ffi::c_void {
            let _ = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| {
                // SAFETY: as above.
                let name = unsafe { $crate::slave::c_str(name) }.map(|n| n.into_owned()).unwrap_or_default();
                $crate::slave::Logger::new_fmi3(env, log_message, &name, true).log($crate::fmi2::Status::Error, $crate::slave::Category::Error, "this FMU offers co-simulation only");
            }));
            std::ptr::null_mut()
        }

        /// `fmi3FreeInstance`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeInstance(c: *mut ::std::ffi::c_void) {
            unsafe { fmi2FreeInstance(c) }
        }

        /// `fmi3EnterInitializationMode`: the start time, and the stop time when defined
        /// (a step past it is then an error); the tolerance is not used.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            c: *mut ::std::ffi::c_void,
            _tolerance_defined: bool,
            _tolerance: f64,
            start_time: f64,
            stop_time_defined: bool,
            stop_time: f64,
        ) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3EnterInitializationMode", |s| {
                    s.setup_experiment(start_time, stop_time_defined.then_some(stop_time))?;
                    s.enter_initialization()
                })
            }
        }

        /// `fmi3ExitInitializationMode`: straight to step mode (no event mode).
        #[no_mangle]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi3ExitInitializationMode", |s| s.exit_initialization()) }
        }

        /// `fmi3Terminate`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Terminate(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::with::<$model>(c, "fmi3Terminate", |s| s.terminate()) }
        }

        /// `fmi3Reset`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Reset(c: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { fmi2Reset(c) }
        }

        /// `fmi3GetFloat64` (also the independent `time`).
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFloat64(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *mut f64, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3GetFloat64", |s| {
                    let (vr, out) = $crate::slave_c::scalars_mut(vr, n, values, n_values)?;
                    for (o, &r) in out.iter_mut().zip(vr) {
                        *o = if r == s.fmi3_time_vr() { s.time() } else { s.get_real(r)? };
                    }
                    Ok(())
                })
            }
        }

        /// `fmi3SetFloat64`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFloat64(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *const f64, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3SetFloat64", |s| {
                    let (vr, v) = $crate::slave_c::scalars(vr, n, values, n_values)?;
                    vr.iter().zip(v).try_for_each(|(&r, &x)| if r == s.fmi3_time_vr() { Err($crate::slave::SlaveError::error("time cannot be set")) } else { s.set_real(r, x) })
                })
            }
        }

        /// `fmi3GetInt64`: the model's integer (enumeration) settings.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt64(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *mut i64, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3GetInt64", |s| {
                    let (vr, out) = $crate::slave_c::scalars_mut(vr, n, values, n_values)?;
                    for (o, &r) in out.iter_mut().zip(vr) {
                        *o = s.get_integer($crate::slave_c::integer_vr(s, r)?)? as i64;
                    }
                    Ok(())
                })
            }
        }

        /// `fmi3SetInt64`: the model's integer (enumeration) settings.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt64(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *const i64, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3SetInt64", |s| {
                    let (vr, v) = $crate::slave_c::scalars(vr, n, values, n_values)?;
                    vr.iter().zip(v).try_for_each(|(&r, &x)| {
                        let x = i32::try_from(x).map_err(|_| $crate::slave::SlaveError::error(format!("value {x} does not fit the 32-bit integer of this FMU")))?;
                        s.set_integer($crate::slave_c::integer_vr(s, r)?, x)
                    })
                })
            }
        }

        /// `fmi3GetString`: the model's string settings.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetString(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *mut *const ::std::ffi::c_char, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3GetString", |s| {
                    let (vr, out) = $crate::slave_c::scalars_mut(vr, n, values, n_values)?;
                    let inner: Vec<u32> = vr.iter().map(|&r| $crate::slave_c::string_vr(s, r)).collect::<Result<_, _>>()?;
                    for (o, p) in out.iter_mut().zip(s.get_strings(&inner)?) {
                        *o = p;
                    }
                    Ok(())
                })
            }
        }

        /// `fmi3SetString`: the model's string settings.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetString(c: *mut ::std::ffi::c_void, vr: *const u32, n: usize, values: *const *const ::std::ffi::c_char, n_values: usize) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3SetString", |s| {
                    let (vr, v) = $crate::slave_c::scalars(vr, n, values, n_values)?;
                    vr.iter().zip(v).try_for_each(|(&r, &p)| {
                        let text = $crate::slave::c_str(p).ok_or_else(|| $crate::slave_c::null("values[i]"))?;
                        s.set_string($crate::slave_c::string_vr(s, r)?, &text)
                    })
                })
            }
        }

        /// `fmi3GetFMUState`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFMUState(c: *mut ::std::ffi::c_void, state: *mut *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { fmi2GetFMUstate(c, state) }
        }

        /// `fmi3SetFMUState`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFMUState(c: *mut ::std::ffi::c_void, state: *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { fmi2SetFMUstate(c, state) }
        }

        /// `fmi3FreeFMUState`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut ::std::ffi::c_void, state: *mut *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { fmi2FreeFMUstate(c, state) }
        }

        /// `fmi3SerializedFMUStateSize`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: *mut ::std::ffi::c_void, state: *mut ::std::ffi::c_void, size: *mut usize) -> ::std::ffi::c_int {
            unsafe { fmi2SerializedFMUstateSize(c, state, size) }
        }

        /// `fmi3SerializeFMUState`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializeFMUState(c: *mut ::std::ffi::c_void, state: *mut ::std::ffi::c_void, bytes: *mut u8, size: usize) -> ::std::ffi::c_int {
            unsafe { fmi2SerializeFMUstate(c, state, bytes.cast(), size) }
        }

        /// `fmi3DeserializeFMUState`.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(c: *mut ::std::ffi::c_void, bytes: *const u8, size: usize, state: *mut *mut ::std::ffi::c_void) -> ::std::ffi::c_int {
            unsafe { fmi2DeSerializeFMUstate(c, bytes.cast(), size, state) }
        }

        /// `fmi3DoStep`: synchronous, never early, never asks for events or termination.
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DoStep(
            c: *mut ::std::ffi::c_void,
            t: f64,
            h: f64,
            _no_set_prior: bool,
            event_handling_needed: *mut bool,
            terminate_simulation: *mut bool,
            early_return: *mut bool,
            last_successful_time: *mut f64,
        ) -> ::std::ffi::c_int {
            unsafe {
                $crate::slave_c::with::<$model>(c, "fmi3DoStep", |s| {
                    for (p, what) in [(event_handling_needed, "eventHandlingNeeded"), (terminate_simulation, "terminateSimulation"), (early_return, "earlyReturn")] {
                        if p.is_null() {
                            return Err($crate::slave_c::null(what));
                        }
                    }
                    if last_successful_time.is_null() {
                        return Err($crate::slave_c::null("lastSuccessfulTime"));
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

        $crate::__fmi3_unsupported!($model; fmi3EnterEventMode() "the FMU has no event mode");
        $crate::__fmi3_unsupported!($model; fmi3GetFloat32(vr: *const u32, n: usize, v: *mut f32, nv: usize) "no Float32 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetInt8(vr: *const u32, n: usize, v: *mut i8, nv: usize) "no Int8 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetUInt8(vr: *const u32, n: usize, v: *mut u8, nv: usize) "no UInt8 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetInt16(vr: *const u32, n: usize, v: *mut i16, nv: usize) "no Int16 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetUInt16(vr: *const u32, n: usize, v: *mut u16, nv: usize) "no UInt16 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetInt32(vr: *const u32, n: usize, v: *mut i32, nv: usize) "no Int32 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetUInt32(vr: *const u32, n: usize, v: *mut u32, nv: usize) "no UInt32 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetUInt64(vr: *const u32, n: usize, v: *mut u64, nv: usize) "no UInt64 variables");
        $crate::__fmi3_unsupported!($model; fmi3GetBoolean(vr: *const u32, n: usize, v: *mut bool, nv: usize) "no Boolean variables");
        $crate::__fmi3_unsupported!($model; fmi3GetBinary(vr: *const u32, n: usize, sizes: *mut usize, v: *mut *const u8, nv: usize) "no Binary variables");
        $crate::__fmi3_unsupported!($model; fmi3GetClock(vr: *const u32, n: usize, v: *mut bool) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3SetFloat32(vr: *const u32, n: usize, v: *const f32, nv: usize) "no Float32 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetInt8(vr: *const u32, n: usize, v: *const i8, nv: usize) "no Int8 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetUInt8(vr: *const u32, n: usize, v: *const u8, nv: usize) "no UInt8 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetInt16(vr: *const u32, n: usize, v: *const i16, nv: usize) "no Int16 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetUInt16(vr: *const u32, n: usize, v: *const u16, nv: usize) "no UInt16 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetInt32(vr: *const u32, n: usize, v: *const i32, nv: usize) "no Int32 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetUInt32(vr: *const u32, n: usize, v: *const u32, nv: usize) "no UInt32 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetUInt64(vr: *const u32, n: usize, v: *const u64, nv: usize) "no UInt64 variables");
        $crate::__fmi3_unsupported!($model; fmi3SetBoolean(vr: *const u32, n: usize, v: *const bool, nv: usize) "no Boolean variables");
        $crate::__fmi3_unsupported!($model; fmi3SetBinary(vr: *const u32, n: usize, sizes: *const usize, v: *const *const u8, nv: usize) "no Binary variables");
        $crate::__fmi3_unsupported!($model; fmi3SetClock(vr: *const u32, n: usize, v: *const bool) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize) "the dependencies are in modelDescription.xml");
        $crate::__fmi3_unsupported!($model; fmi3GetVariableDependencies(dependent: u32, ei_dependent: *mut usize, independents: *mut u32, ei_independents: *mut usize, kinds: *mut ::std::ffi::c_int, n: usize) "the dependencies are in modelDescription.xml");
        $crate::__fmi3_unsupported!($model; fmi3GetDirectionalDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sens: *mut f64, n_sens: usize) "providesDirectionalDerivatives is false");
        $crate::__fmi3_unsupported!($model; fmi3GetAdjointDerivative(unknowns: *const u32, n_unknowns: usize, knowns: *const u32, n_knowns: usize, seed: *const f64, n_seed: usize, sens: *mut f64, n_sens: usize) "providesAdjointDerivatives is false");
        $crate::__fmi3_unsupported!($model; fmi3EnterConfigurationMode() "no structural parameters");
        $crate::__fmi3_unsupported!($model; fmi3ExitConfigurationMode() "no structural parameters");
        $crate::__fmi3_unsupported!($model; fmi3GetIntervalDecimal(vr: *const u32, n: usize, intervals: *mut f64, qualifiers: *mut ::std::ffi::c_int) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3GetIntervalFraction(vr: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut ::std::ffi::c_int) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3GetShiftDecimal(vr: *const u32, n: usize, shifts: *mut f64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3GetShiftFraction(vr: *const u32, n: usize, counters: *mut u64, resolutions: *mut u64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3SetIntervalDecimal(vr: *const u32, n: usize, intervals: *const f64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3SetIntervalFraction(vr: *const u32, n: usize, counters: *const u64, resolutions: *const u64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3SetShiftDecimal(vr: *const u32, n: usize, shifts: *const f64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3SetShiftFraction(vr: *const u32, n: usize, counters: *const u64, resolutions: *const u64) "no clocks");
        $crate::__fmi3_unsupported!($model; fmi3EvaluateDiscreteStates() "no discrete states");
        $crate::__fmi3_unsupported!($model; fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c2: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64) "no event mode");
        $crate::__fmi3_unsupported!($model; fmi3EnterContinuousTimeMode() "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3CompletedIntegratorStep(no_set: bool, enter_event: *mut bool, terminate: *mut bool) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3SetTime(t: f64) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3SetContinuousStates(x: *const f64, n: usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetContinuousStateDerivatives(dx: *mut f64, n: usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetEventIndicators(z: *mut f64, n: usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetContinuousStates(x: *mut f64, n: usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetNumberOfEventIndicators(n: *mut usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3GetNumberOfContinuousStates(n: *mut usize) "co-simulation only");
        $crate::__fmi3_unsupported!($model; fmi3EnterStepMode() "the FMU has no event mode: it is in step mode after initialisation");
        $crate::__fmi3_unsupported!($model; fmi3GetOutputDerivatives(vr: *const u32, n: usize, orders: *const i32, v: *mut f64, nv: usize) "maxOutputDerivativeOrder is 0");
        $crate::__fmi3_unsupported!($model; fmi3ActivateModelPartition(clock: u32, t: f64) "co-simulation only");
    };
}
