//! The FMI 2.0 and 3.0 co-simulation C functions over [`ComponentSlave`], for any
//! [`SlaveModel`], as ordinary generic functions: [`fmi2`] holds one per FMI 2.0
//! function (`fmi2::do_step::<M>` behind `fmi2DoStep`), [`fmi3`] one per FMI 3.0
//! function, each its own layer with its own status type ([`crate::fmi2::Status`],
//! [`crate::fmi3::Status`]), its own messages and its own argument checks. What both
//! share is here: the registries of live instances and FMU states, the runner of a
//! call ([`run`]) and the checks of C arrays.
//!
//! The macro [`crate::export_fmi!`], invoked once by a cdylib with its model, only
//! defines the `#[no_mangle] extern "C"` symbols (the 34 FMI 2.0 co-simulation
//! functions and the FMI 3.0 ones, so that one library serves an FMI 2.0 and an
//! FMI 3.0 FMU), each a one-line call of the generic function.
//!
//! Each function checks its pointers and runs the safe code inside `catch_unwind`
//! ([`run`]): a failure is a status with its reason sent to the importer's logger, a
//! panic is a fatal status and a failed instance, never an unwind into C. Instance and
//! FMU state pointers are looked up in registries of the live ones before use, so a
//! freed, foreign or made-up pointer, or an instance of the other FMI version, is an
//! error, not undefined behaviour. The functions a model does not offer (directional
//! derivatives, output derivatives, asynchronous steps; in FMI 3.0 event mode, model
//! exchange, clocks and the types other than Float64, Int64 and String) return an
//! error with a logged message.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard};

use crate::export::FmiVersion;
use crate::slave::{Category, ComponentSlave, Logger, Outcome, SlaveError, SlaveModel, R};

pub mod fmi2;
pub mod fmi3;

/// The live instances of this library: address -> the model they are instances of
/// and the FMI version they were made with. An instance pointer is used only if it is
/// here, so that a freed, foreign or made-up pointer is answered with an error instead
/// of being dereferenced. (A pointer freed and then handed out again by the allocator
/// to a new instance of the same model cannot be told from that new instance: that
/// much no registry can do.)
static INSTANCES: Mutex<BTreeMap<usize, (TypeId, FmiVersion)>> = Mutex::new(BTreeMap::new());

/// The live FMU states of this library: address -> (model, owning instance).
static STATES: Mutex<BTreeMap<usize, (TypeId, usize)>> = Mutex::new(BTreeMap::new());

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // The maps hold plain numbers: a panic while one was locked leaves it consistent.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether `c` is a live instance of `M` made by this library through FMI `fmi`.
pub fn is_live<M: SlaveModel>(c: *mut c_void, fmi: FmiVersion) -> bool {
    lock(&INSTANCES).get(&(c as usize)) == Some(&(TypeId::of::<M>(), fmi))
}

/// A new instance on the heap, registered as live for its logger's FMI version; its
/// pointer for the importer.
pub fn register<M: SlaveModel>(s: ComponentSlave<M>) -> *mut c_void {
    let fmi = s.logger().fmi();
    let p = Box::into_raw(Box::new(s));
    lock(&INSTANCES).insert(p as usize, (TypeId::of::<M>(), fmi));
    p.cast()
}

/// Frees a live instance of `M` made through FMI `fmi` and the FMU states it made
/// (FMI: all the memory of the instance); a null, freed or foreign pointer is left
/// alone. Returns whether `c` was such a live instance.
///
/// # Safety
/// None beyond FMI's: `c` is any pointer; it is dereferenced only if live.
pub unsafe fn free_instance<M: SlaveModel>(c: *mut c_void, fmi: FmiVersion) -> bool {
    {
        let mut live = lock(&INSTANCES);
        if c.is_null() || live.get(&(c as usize)) != Some(&(TypeId::of::<M>(), fmi)) {
            return false;
        }
        live.remove(&(c as usize));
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

/// The words of each FMI version for the FMU state and the calls that make one.
fn state_words(fmi: FmiVersion) -> (&'static str, &'static str) {
    match fmi {
        FmiVersion::V2 => ("FMUstate", "fmi2GetFMUstate or fmi2DeSerializeFMUstate"),
        FmiVersion::V3 => ("FMUState", "fmi3GetFMUState or fmi3DeserializeFMUState"),
    }
}

/// The FMU state behind `state`, if it is a live state of `M` made by this library;
/// the error in the words of FMI `fmi`.
///
/// # Safety
/// None beyond FMI's: `state` is dereferenced only if live.
pub unsafe fn state<'a, M: SlaveModel>(state: *mut c_void, fmi: FmiVersion) -> R<&'a mut crate::slave::FmuState<M::Settings>> {
    let (name, makers) = state_words(fmi);
    if state.is_null() {
        return Err(null(name));
    }
    match lock(&STATES).get(&(state as usize)) {
        Some((t, _)) if *t == TypeId::of::<M>() => {}
        _ => return Err(SlaveError::error(format!("{name} is not a live state of this FMU (freed already, or never made by {makers})"))),
    }
    // SAFETY: live, so a `Box` of this model's state not yet freed; FMI serialises calls.
    Ok(unsafe { &mut *(state as *mut crate::slave::FmuState<M::Settings>) })
}

/// Stores `new` in `*slot` for the instance `owner`: a new registered state when
/// `*slot` is null, else over the live state `*slot` points to.
///
/// # Safety
/// `slot` must be null or valid for a read and a write (FMI's `FMUstate*`).
pub unsafe fn put_state<M: SlaveModel>(owner: &ComponentSlave<M>, slot: *mut *mut c_void, new: crate::slave::FmuState<M::Settings>) -> R<()> {
    let fmi = owner.logger().fmi();
    if slot.is_null() {
        return Err(null(state_words(fmi).0));
    }
    // SAFETY: guaranteed by the caller.
    let current = unsafe { *slot };
    if current.is_null() {
        let p = Box::into_raw(Box::new(new));
        lock(&STATES).insert(p as usize, (TypeId::of::<M>(), owner as *const _ as usize));
        // SAFETY: guaranteed by the caller.
        unsafe { *slot = p.cast() };
    } else {
        // SAFETY: `state` checks that it is live.
        *unsafe { state::<M>(current, fmi) }? = new;
    }
    Ok(())
}

/// Frees the live state `*slot` and sets `*slot` to null; a null `slot` or `*slot` is
/// nothing to free (both FMI versions say so).
///
/// # Safety
/// `slot` must be null or valid for a read and a write.
pub unsafe fn free_state<M: SlaveModel>(slot: *mut *mut c_void, fmi: FmiVersion) -> R<()> {
    // SAFETY: guaranteed by the caller.
    if slot.is_null() || unsafe { *slot }.is_null() {
        return Ok(());
    }
    // SAFETY: as above.
    let p = unsafe { *slot };
    // SAFETY: `state` checks that it is live.
    unsafe { state::<M>(p, fmi) }?;
    lock(&STATES).remove(&(p as usize));
    // SAFETY: live until the line above, a `Box` of this model's state: freed once.
    drop(unsafe { Box::from_raw(p as *mut crate::slave::FmuState<M::Settings>) });
    // SAFETY: guaranteed by the caller.
    unsafe { *slot = std::ptr::null_mut() };
    Ok(())
}

/// `f()`, or `fallback` if it panics: for the C functions that have no instance to
/// fail or log to (instantiation, freeing), so that no panic unwinds into C.
pub fn no_unwind<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

/// The text of a panic's payload.
fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic.downcast_ref::<&str>().map(|m| m.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` on the instance behind `c`, an instance of `M` made through FMI `fmi`:
/// live-instance check, `catch_unwind`, logging. A null, freed or foreign `c`, or one
/// of the other version, is [`Outcome::Error`] (with no logger to tell: it belongs to
/// the instance). A call that succeeds is logged under `logCalls` (when enabled) after
/// it ran; one that fails logs its failure only, `func: message`, under its status's
/// category; a panic fails the instance and is [`Outcome::Fatal`].
///
/// # Safety
/// None beyond FMI's: `c` is dereferenced only if it is a live instance of `M`.
pub unsafe fn run<M: SlaveModel>(c: *mut c_void, fmi: FmiVersion, func: &'static str, f: impl FnOnce(&mut ComponentSlave<M>) -> R<()>) -> Outcome {
    if c.is_null() || !is_live::<M>(c, fmi) {
        return Outcome::Error;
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
                s.logger().log(Outcome::Ok, Category::Calls, func);
            }
            Outcome::Ok
        }
        Ok(Err(e)) => {
            let cat = match e.status {
                Outcome::Warning => Category::Warning,
                Outcome::Fatal => Category::Fatal,
                _ => Category::Error,
            };
            // A message that already starts with the function's name is not prefixed again.
            let message = if e.message.starts_with(&format!("{func}:")) { e.message.clone() } else { format!("{func}: {}", e.message) };
            s.logger().log(e.status, cat, &message);
            e.status
        }
        Err(panic) => {
            s.fail();
            s.logger().log(Outcome::Fatal, Category::Fatal, &format!("{func}: internal error: {}", panic_text(panic.as_ref())));
            Outcome::Fatal
        }
    }));
    match logged {
        Ok(status) => status,
        // The logger itself panicked: nothing more to tell, the instance is unusable.
        Err(_) => {
            s.fail();
            Outcome::Fatal
        }
    }
}

/// Makes an instance with `make` inside `catch_unwind` and registers it; a failure is
/// logged to `errors` as `func: message` (whatever the categories the importer asked
/// for: nothing else tells why the instance is null) and gives null, as does a panic.
pub fn instantiate<M: SlaveModel>(errors: &Logger, func: &str, make: impl FnOnce() -> R<ComponentSlave<M>>) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| match make() {
        Ok(s) => register(s),
        Err(e) => {
            errors.log(e.status, Category::Error, &format!("{func}: {}", e.message));
            std::ptr::null_mut()
        }
    }));
    match r {
        Ok(p) => p,
        Err(panic) => {
            let text = panic_text(panic.as_ref());
            let _ = catch_unwind(AssertUnwindSafe(|| errors.log(Outcome::Fatal, Category::Fatal, &format!("{func}: internal error: {text}"))));
            std::ptr::null_mut()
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

/// The value references and values of an FMI 3.0 scalar get or set: neither pointer
/// null while its count is positive, and one value per reference (every variable is a
/// scalar, so `nValues` must equal `nValueReferences`).
///
/// # Safety
/// The pointers must be valid for their counts.
pub unsafe fn scalars<'a, T>(vr: *const u32, n: usize, values: *const T, n_values: usize) -> R<(&'a [u32], &'a [T])> {
    // SAFETY: guaranteed by the caller.
    let r = unsafe { slice(vr, n) }.ok_or_else(|| null("valueReferences"))?;
    // SAFETY: guaranteed by the caller.
    let v = unsafe { slice(values, n_values) }.ok_or_else(|| null("values"))?;
    same_count(n, n_values)?;
    Ok((r, v))
}

/// [`scalars`] for a get: the values are written.
///
/// # Safety
/// As for [`scalars`].
pub unsafe fn scalars_mut<'a, T>(vr: *const u32, n: usize, values: *mut T, n_values: usize) -> R<(&'a [u32], &'a mut [T])> {
    // SAFETY: guaranteed by the caller.
    let r = unsafe { slice(vr, n) }.ok_or_else(|| null("valueReferences"))?;
    // SAFETY: guaranteed by the caller.
    let v = unsafe { slice_mut(values, n_values) }.ok_or_else(|| null("values"))?;
    same_count(n, n_values)?;
    Ok((r, v))
}

fn same_count(n: usize, n_values: usize) -> R<()> {
    if n != n_values {
        return Err(SlaveError::error(format!("{n} value references but {n_values} values (all are scalars)")));
    }
    Ok(())
}


/// One FMI 3.0 function the FMUs do not offer: its symbol, which returns `fmi3Error`
/// with a message ([`fmi3::unsupported`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi3_unsupported {
    ($model:ty; $name:ident ( $($arg:ident : $ty:ty),* ) $what:literal) => {
        #[doc = concat!("`", stringify!($name), "`: not offered (", $what, "); returns `fmi3Error`.")]
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: $crate::fmi3::Instance $(, $arg: $ty)*) -> ::std::ffi::c_int {
            $(let _ = $arg;)*
            unsafe { $crate::slave_c::fmi3::unsupported::<$model>(c, stringify!($name), $what) as ::std::ffi::c_int }
        }
    };
}

/// Defines every FMI 2.0 and FMI 3.0 co-simulation function (`#[no_mangle] extern
/// "C"`) of a cdylib for `ComponentSlave<$model>`; invoke it once, at the crate's root.
///
/// Each symbol only calls its generic function in [`slave_c::fmi2`](crate::slave_c::fmi2)
/// or [`slave_c::fmi3`](crate::slave_c::fmi3) (`fmi2DoStep` calls
/// `fmi2::do_step::<$model>`), where the work, the checks and the documentation are.
#[macro_export]
macro_rules! export_fmi {
    ($model:ty) => {
        /// `fmi2GetTypesPlatform`: [`slosh_fmu::slave_c::fmi2::get_types_platform`].
        #[no_mangle]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::slave_c::fmi2::get_types_platform()
        }

        /// `fmi2GetVersion`: [`slosh_fmu::slave_c::fmi2::get_version`].
        #[no_mangle]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::slave_c::fmi2::get_version()
        }

        /// `fmi2SetDebugLogging`: [`slosh_fmu::slave_c::fmi2::set_debug_logging`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetDebugLogging(c: $crate::fmi2::Component, logging_on: $crate::fmi2::Boolean, n: usize, categories: *const $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_debug_logging::<$model>(c, logging_on, n, categories) as ::std::ffi::c_int }
        }

        /// `fmi2Instantiate`: [`slosh_fmu::slave_c::fmi2::instantiate`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::fmi2::FmiString,
            fmu_type: ::std::ffi::c_int,
            guid: $crate::fmi2::FmiString,
            resource_location: $crate::fmi2::FmiString,
            functions: *const $crate::fmi2::CallbackFunctions,
            visible: $crate::fmi2::Boolean,
            logging_on: $crate::fmi2::Boolean,
        ) -> $crate::fmi2::Component {
            unsafe { $crate::slave_c::fmi2::instantiate::<$model>(instance_name, fmu_type, guid, resource_location, functions, visible, logging_on) }
        }

        /// `fmi2FreeInstance`: [`slosh_fmu::slave_c::fmi2::free_instance`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::fmi2::Component) {
            unsafe { $crate::slave_c::fmi2::free_instance::<$model>(c) }
        }

        /// `fmi2SetupExperiment`: [`slosh_fmu::slave_c::fmi2::setup_experiment`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::fmi2::Component,
            tolerance_defined: $crate::fmi2::Boolean,
            tolerance: $crate::fmi2::Real,
            start_time: $crate::fmi2::Real,
            stop_time_defined: $crate::fmi2::Boolean,
            stop_time: $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::setup_experiment::<$model>(c, tolerance_defined, tolerance, start_time, stop_time_defined, stop_time) as ::std::ffi::c_int }
        }

        /// `fmi2EnterInitializationMode`: [`slosh_fmu::slave_c::fmi2::enter_initialization_mode`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::enter_initialization_mode::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2ExitInitializationMode`: [`slosh_fmu::slave_c::fmi2::exit_initialization_mode`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::exit_initialization_mode::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2Terminate`: [`slosh_fmu::slave_c::fmi2::terminate`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Terminate(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::terminate::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2Reset`: [`slosh_fmu::slave_c::fmi2::reset`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2Reset(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::reset::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2GetReal`: [`slosh_fmu::slave_c::fmi2::get_real`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetReal(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_real::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetInteger`: [`slosh_fmu::slave_c::fmi2::get_integer`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetInteger(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_integer::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetBoolean`: [`slosh_fmu::slave_c::fmi2::get_boolean`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBoolean(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_boolean::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetString`: [`slosh_fmu::slave_c::fmi2::get_string`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetString(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *mut $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_string::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2SetReal`: [`slosh_fmu::slave_c::fmi2::set_real`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetReal(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_real::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2SetInteger`: [`slosh_fmu::slave_c::fmi2::set_integer`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetInteger(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_integer::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2SetBoolean`: [`slosh_fmu::slave_c::fmi2::set_boolean`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetBoolean(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_boolean::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2SetString`: [`slosh_fmu::slave_c::fmi2::set_string`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetString(c: $crate::fmi2::Component, vr: *const $crate::fmi2::ValueReference, n: usize, value: *const $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_string::<$model>(c, vr, n, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetFMUstate`: [`slosh_fmu::slave_c::fmi2::get_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetFMUstate(c: $crate::fmi2::Component, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi2SetFMUstate`: [`slosh_fmu::slave_c::fmi2::set_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi2FreeFMUstate`: [`slosh_fmu::slave_c::fmi2::free_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2FreeFMUstate(c: $crate::fmi2::Component, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::free_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi2SerializedFMUstateSize`: [`slosh_fmu::slave_c::fmi2::serialized_fmu_state_size`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState, size: *mut usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::serialized_fmu_state_size::<$model>(c, state, size) as ::std::ffi::c_int }
        }

        /// `fmi2SerializeFMUstate`: [`slosh_fmu::slave_c::fmi2::serialize_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(c: $crate::fmi2::Component, state: $crate::fmi2::FmuState, bytes: *mut $crate::fmi2::Byte, size: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::serialize_fmu_state::<$model>(c, state, bytes, size) as ::std::ffi::c_int }
        }

        /// `fmi2DeSerializeFMUstate`: [`slosh_fmu::slave_c::fmi2::de_serialize_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: $crate::fmi2::Component, bytes: *const $crate::fmi2::Byte, size: usize, state: *mut $crate::fmi2::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::de_serialize_fmu_state::<$model>(c, bytes, size, state) as ::std::ffi::c_int }
        }

        /// `fmi2GetDirectionalDerivative`: [`slosh_fmu::slave_c::fmi2::get_directional_derivative`].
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
            unsafe { $crate::slave_c::fmi2::get_directional_derivative::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2SetRealInputDerivatives`: [`slosh_fmu::slave_c::fmi2::set_real_input_derivatives`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::fmi2::Component,
            vr: *const $crate::fmi2::ValueReference,
            n: usize,
            order: *const $crate::fmi2::Integer,
            value: *const $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::set_real_input_derivatives::<$model>(c, vr, n, order, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetRealOutputDerivatives`: [`slosh_fmu::slave_c::fmi2::get_real_output_derivatives`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::fmi2::Component,
            _vr: *const $crate::fmi2::ValueReference,
            _n: usize,
            _order: *const $crate::fmi2::Integer,
            _value: *mut $crate::fmi2::Real,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_real_output_derivatives::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2DoStep`: [`slosh_fmu::slave_c::fmi2::do_step`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2DoStep(c: $crate::fmi2::Component, t: $crate::fmi2::Real, h: $crate::fmi2::Real, no_set_prior: $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::do_step::<$model>(c, t, h, no_set_prior) as ::std::ffi::c_int }
        }

        /// `fmi2CancelStep`: [`slosh_fmu::slave_c::fmi2::cancel_step`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2CancelStep(c: $crate::fmi2::Component) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::cancel_step::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi2GetStatus`: [`slosh_fmu::slave_c::fmi2::get_status`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut ::std::ffi::c_int) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_status::<$model>(c, kind, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetRealStatus`: [`slosh_fmu::slave_c::fmi2::get_real_status`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetRealStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::Real) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_real_status::<$model>(c, kind, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetIntegerStatus`: [`slosh_fmu::slave_c::fmi2::get_integer_status`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::Integer) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_integer_status::<$model>(c, kind, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetBooleanStatus`: [`slosh_fmu::slave_c::fmi2::get_boolean_status`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::Boolean) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_boolean_status::<$model>(c, kind, value) as ::std::ffi::c_int }
        }

        /// `fmi2GetStringStatus`: [`slosh_fmu::slave_c::fmi2::get_string_status`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi2GetStringStatus(c: $crate::fmi2::Component, kind: ::std::ffi::c_int, value: *mut $crate::fmi2::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi2::get_string_status::<$model>(c, kind, value) as ::std::ffi::c_int }
        }

        /// `fmi3GetVersion`: [`slosh_fmu::slave_c::fmi3::get_version`].
        #[no_mangle]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::slave_c::fmi3::get_version()
        }

        /// `fmi3SetDebugLogging`: [`slosh_fmu::slave_c::fmi3::set_debug_logging`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetDebugLogging(c: $crate::fmi3::Instance, logging_on: bool, n: usize, categories: *const $crate::fmi3::FmiString) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::set_debug_logging::<$model>(c, logging_on, n, categories) as ::std::ffi::c_int }
        }

        /// `fmi3InstantiateCoSimulation`: [`slosh_fmu::slave_c::fmi3::instantiate_co_simulation`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
            name: $crate::fmi3::FmiString,
            token: $crate::fmi3::FmiString,
            resource_path: $crate::fmi3::FmiString,
            visible: bool,
            logging_on: bool,
            event_mode_used: bool,
            early_return_allowed: bool,
            required_intermediate: *const $crate::fmi3::ValueReference,
            n_required_intermediate: usize,
            env: $crate::fmi3::InstanceEnvironment,
            log_message: Option<$crate::fmi3::LogMessageCallback>,
            intermediate_update: *const ::std::ffi::c_void,
        ) -> $crate::fmi3::Instance {
            unsafe {
                $crate::slave_c::fmi3::instantiate_co_simulation::<$model>(
                    name,
                    token,
                    resource_path,
                    visible,
                    logging_on,
                    event_mode_used,
                    early_return_allowed,
                    required_intermediate,
                    n_required_intermediate,
                    env,
                    log_message,
                    intermediate_update,
                )
            }
        }

        /// `fmi3InstantiateModelExchange`: [`slosh_fmu::slave_c::fmi3::instantiate_model_exchange`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(
            name: $crate::fmi3::FmiString,
            token: $crate::fmi3::FmiString,
            resource_path: $crate::fmi3::FmiString,
            visible: bool,
            logging_on: bool,
            env: $crate::fmi3::InstanceEnvironment,
            log_message: Option<$crate::fmi3::LogMessageCallback>,
        ) -> $crate::fmi3::Instance {
            unsafe { $crate::slave_c::fmi3::instantiate_model_exchange(name, token, resource_path, visible, logging_on, env, log_message) }
        }

        /// `fmi3InstantiateScheduledExecution`: [`slosh_fmu::slave_c::fmi3::instantiate_scheduled_execution`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
            name: $crate::fmi3::FmiString,
            token: $crate::fmi3::FmiString,
            resource_path: $crate::fmi3::FmiString,
            visible: bool,
            logging_on: bool,
            env: $crate::fmi3::InstanceEnvironment,
            log_message: Option<$crate::fmi3::LogMessageCallback>,
            clock_update: *const ::std::ffi::c_void,
            lock_preemption: *const ::std::ffi::c_void,
            unlock_preemption: *const ::std::ffi::c_void,
        ) -> $crate::fmi3::Instance {
            unsafe {
                $crate::slave_c::fmi3::instantiate_scheduled_execution(name, token, resource_path, visible, logging_on, env, log_message, clock_update, lock_preemption, unlock_preemption)
            }
        }

        /// `fmi3FreeInstance`: [`slosh_fmu::slave_c::fmi3::free_instance`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeInstance(c: $crate::fmi3::Instance) {
            unsafe { $crate::slave_c::fmi3::free_instance::<$model>(c) }
        }

        /// `fmi3EnterInitializationMode`: [`slosh_fmu::slave_c::fmi3::enter_initialization_mode`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(
            c: $crate::fmi3::Instance,
            tolerance_defined: bool,
            tolerance: f64,
            start_time: f64,
            stop_time_defined: bool,
            stop_time: f64,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::enter_initialization_mode::<$model>(c, tolerance_defined, tolerance, start_time, stop_time_defined, stop_time) as ::std::ffi::c_int }
        }

        /// `fmi3ExitInitializationMode`: [`slosh_fmu::slave_c::fmi3::exit_initialization_mode`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(c: $crate::fmi3::Instance) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::exit_initialization_mode::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi3Terminate`: [`slosh_fmu::slave_c::fmi3::terminate`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Terminate(c: $crate::fmi3::Instance) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::terminate::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi3Reset`: [`slosh_fmu::slave_c::fmi3::reset`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3Reset(c: $crate::fmi3::Instance) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::reset::<$model>(c) as ::std::ffi::c_int }
        }

        /// `fmi3GetFloat64`: [`slosh_fmu::slave_c::fmi3::get_float64`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFloat64(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *mut f64, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::get_float64::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3SetFloat64`: [`slosh_fmu::slave_c::fmi3::set_float64`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFloat64(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *const f64, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::set_float64::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3GetInt64`: [`slosh_fmu::slave_c::fmi3::get_int64`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetInt64(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *mut i64, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::get_int64::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3SetInt64`: [`slosh_fmu::slave_c::fmi3::set_int64`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetInt64(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *const i64, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::set_int64::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3GetString`: [`slosh_fmu::slave_c::fmi3::get_string`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetString(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *mut $crate::fmi3::FmiString, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::get_string::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3SetString`: [`slosh_fmu::slave_c::fmi3::set_string`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetString(c: $crate::fmi3::Instance, vr: *const $crate::fmi3::ValueReference, n: usize, values: *const $crate::fmi3::FmiString, n_values: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::set_string::<$model>(c, vr, n, values, n_values) as ::std::ffi::c_int }
        }

        /// `fmi3GetFMUState`: [`slosh_fmu::slave_c::fmi3::get_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3GetFMUState(c: $crate::fmi3::Instance, state: *mut $crate::fmi3::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::get_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi3SetFMUState`: [`slosh_fmu::slave_c::fmi3::set_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SetFMUState(c: $crate::fmi3::Instance, state: $crate::fmi3::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::set_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi3FreeFMUState`: [`slosh_fmu::slave_c::fmi3::free_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3FreeFMUState(c: $crate::fmi3::Instance, state: *mut $crate::fmi3::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::free_fmu_state::<$model>(c, state) as ::std::ffi::c_int }
        }

        /// `fmi3SerializedFMUStateSize`: [`slosh_fmu::slave_c::fmi3::serialized_fmu_state_size`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: $crate::fmi3::Instance, state: $crate::fmi3::FmuState, size: *mut usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::serialized_fmu_state_size::<$model>(c, state, size) as ::std::ffi::c_int }
        }

        /// `fmi3SerializeFMUState`: [`slosh_fmu::slave_c::fmi3::serialize_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3SerializeFMUState(c: $crate::fmi3::Instance, state: $crate::fmi3::FmuState, bytes: *mut u8, size: usize) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::serialize_fmu_state::<$model>(c, state, bytes, size) as ::std::ffi::c_int }
        }

        /// `fmi3DeserializeFMUState`: [`slosh_fmu::slave_c::fmi3::deserialize_fmu_state`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(c: $crate::fmi3::Instance, bytes: *const u8, size: usize, state: *mut $crate::fmi3::FmuState) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::deserialize_fmu_state::<$model>(c, bytes, size, state) as ::std::ffi::c_int }
        }

        /// `fmi3DoStep`: [`slosh_fmu::slave_c::fmi3::do_step`].
        #[no_mangle]
        pub unsafe extern "C" fn fmi3DoStep(
            c: $crate::fmi3::Instance,
            t: f64,
            h: f64,
            no_set_prior: bool,
            event_handling_needed: *mut bool,
            terminate_simulation: *mut bool,
            early_return: *mut bool,
            last_successful_time: *mut f64,
        ) -> ::std::ffi::c_int {
            unsafe { $crate::slave_c::fmi3::do_step::<$model>(c, t, h, no_set_prior, event_handling_needed, terminate_simulation, early_return, last_successful_time) as ::std::ffi::c_int }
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
