//! The SPHERIC roll model as an FMI 2.0 and 3.0 co-simulation FMU: the library that
//! goes into `binaries/linux64/RollSdof.so` (and `binaries/x86_64-linux/` for FMI 3.0)
//! of the FMUs written by `slosh fmu export`.
//!
//! Every FMI 2.0 co-simulation function and the FMI 3.0 ones are defined here by
//! [`slosh_fmu::export_fmi!`] over the generic slave `ComponentSlave<RollModel>`
//! ([`slave::RollSlave`]): pointers checked, the safe code inside `catch_unwind` (a panic
//! becomes `Fatal`, never an unwind into C), failures reported through the importer's
//! logger. What is particular to the roll model is [`slave::RollModel`]. FMI 3.0's value
//! references are unique across types: the enumeration `mass_motion` is
//! `VR3_MASS_MOTION` (read and written as Int64), the string `mass_motion_file`
//! `VR3_MASS_MOTION_FILE`, the independent `time` `VR3_TIME` ([`interface`]).
#![deny(missing_docs)]
#![allow(clippy::missing_safety_doc)]

pub mod slave;

/// The FMU's interface and exporter, from the crate that the `slosh` program links
/// without this library's FMI symbols.
pub use slosh_roll_interface::{export, interface};

slosh_fmu::export_fmi!(slave::RollModel);

#[cfg(test)]
mod tests {
    use super::*;
    use slosh_fmu::fmi2::{self, CallbackFunctions, FmiString, Status};
    use crate::interface::{self as roll, VR3_MASS_MOTION, VR3_MASS_MOTION_FILE, VR3_TIME};
    use std::ffi::{c_char, c_int, c_void};
    use std::sync::Mutex;

    static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

    unsafe extern "C" fn sink(_env: *mut c_void, _i: FmiString, _s: c_int, cat: FmiString, msg: FmiString) {
        let c = unsafe { std::ffi::CStr::from_ptr(cat) }.to_string_lossy().into_owned();
        let m = unsafe { std::ffi::CStr::from_ptr(msg) }.to_string_lossy().into_owned();
        LOG.lock().unwrap().push(format!("{c}: {m}"));
    }

    type Fixed = unsafe extern "C" fn(*mut c_void, FmiString, c_int, FmiString, FmiString);

    #[test]
    fn null_instances_and_pointers_are_errors_not_crashes() {
        let e = Status::Error as c_int;
        unsafe {
            assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 1), e);
            assert_eq!(fmi2GetReal(std::ptr::null_mut(), std::ptr::null(), 1, std::ptr::null_mut()), e);
            assert_eq!(fmi2SetFMUstate(std::ptr::null_mut(), std::ptr::null_mut()), e);
            fmi2FreeInstance(std::ptr::null_mut());
            assert!(fmi2Instantiate(std::ptr::null(), 1, std::ptr::null(), std::ptr::null(), std::ptr::null(), 0, 0).is_null());
        }
    }

    /// Through the C functions: messages reach the logger, filtered by the categories
    /// set with fmi2SetDebugLogging; a bad call returns fmi2Error with its reason logged.
    #[test]
    fn calls_log_through_the_callback_by_category() {
        let logger: fmi2::CallbackLogger = Some(unsafe { std::mem::transmute::<Fixed, unsafe extern "C" fn(_, _, _, _, _, ...)>(sink as Fixed) });
        let cb = CallbackFunctions { logger, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
        let guid = std::ffi::CString::new(crate::interface::GUID).unwrap();
        unsafe {
            let c = fmi2Instantiate(c"x".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 1);
            assert!(!c.is_null());
            let vr = [crate::interface::VR_MASS_MOTION];
            assert_eq!(fmi2SetInteger(c, vr.as_ptr(), 1, [3].as_ptr()), 0);
            assert_eq!(fmi2EnterInitializationMode(c), 0);
            assert_eq!(fmi2ExitInitializationMode(c), 0);
            let n_calls = LOG.lock().unwrap().iter().filter(|m| m.starts_with("logCalls")).count();
            assert!(n_calls >= 3);
            let cats = [c"logCalls".as_ptr()];
            assert_eq!(fmi2SetDebugLogging(c, 0, 1, cats.as_ptr()), 0);
            LOG.lock().unwrap().clear();
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), 0);
            assert!(LOG.lock().unwrap().is_empty(), "{:?}", LOG.lock().unwrap());
            let mut st: fmi2::FmuState = std::ptr::null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut st), 0);
            assert_eq!(fmi2FreeFMUstate(c, &mut st), 0);
            assert!(st.is_null());
            // A step from the wrong time: fmi2Error, the reason logged, the instance unusable.
            assert_eq!(fmi2DoStep(c, 5.0, 1e-3, 1), Status::Error as c_int);
            let log = LOG.lock().unwrap().clone();
            assert!(log.iter().any(|m| m.starts_with("logStatusError: fmi2DoStep: ") && m.contains("model is at t = 0.001")), "{log:?}");
            assert_eq!(fmi2GetFMUstate(c, &mut st), Status::Error as c_int);
            assert_eq!(fmi2Reset(c), 0);
            fmi2FreeInstance(c);
        }
    }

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

    static LOG3: Mutex<Vec<(c_int, String)>> = Mutex::new(Vec::new());

    unsafe extern "C" fn sink3(_env: *mut c_void, status: c_int, _cat: FmiString, msg: FmiString) {
        let m = unsafe { std::ffi::CStr::from_ptr(msg) }.to_string_lossy().into_owned();
        LOG3.lock().unwrap().push((status, m));
    }

    /// FMI 3.0 is its own layer: its instances are not FMI 2.0's (and the other way
    /// round), its messages name FMI 3.0's functions, its statuses are `fmi3Status`.
    #[test]
    fn fmi3_is_its_own_layer() {
        let token = std::ffi::CString::new(roll::GUID).unwrap();
        let (ok, error) = (slosh_fmu::fmi3::Status::Ok as c_int, slosh_fmu::fmi3::Status::Error as c_int);
        unsafe {
            let inst = |name: &std::ffi::CStr, event_mode: bool| {
                fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    std::ptr::null(),
                    false,
                    false,
                    event_mode,
                    false,
                    std::ptr::null(),
                    0,
                    std::ptr::null_mut(),
                    Some(sink3),
                    std::ptr::null(),
                )
            };
            assert!(inst(c"  ", false).is_null(), "a blank instance name");
            assert!(inst(c"x", true).is_null(), "event mode");
            let c = inst(c"x", false);
            assert!(!c.is_null());
            // An FMI 3.0 instance is not an FMI 2.0 one, nor the other way round.
            assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 1), Status::Error as c_int);
            fmi2FreeInstance(c);
            let c2 = fmi2Instantiate(c"y".as_ptr(), 1, token.as_ptr(), std::ptr::null(), std::ptr::null(), 0, 0);
            assert!(!c2.is_null());
            assert_eq!(fmi3Terminate(c2), error);
            fmi3FreeInstance(c2);
            assert_eq!(fmi2Terminate(c2), Status::Error as c_int, "fmi3FreeInstance left the FMI 2.0 instance alone");
            fmi2FreeInstance(c2);
            // The FMI 3.0 instance survived fmi2FreeInstance.
            assert_eq!(fmi3SetInt64(c, [VR3_MASS_MOTION].as_ptr(), 1, [3i64].as_ptr(), 1), ok);
            assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 0.002), ok);
            assert_eq!(fmi3ExitInitializationMode(c), ok);
            let (mut ev, mut term, mut early, mut last) = (true, true, true, -1.0);
            assert_eq!(fmi3DoStep(c, 0.0, 0.002, true, &mut ev, &mut term, &mut early, &mut last), ok);
            assert_eq!((ev, term, early, last), (false, false, false, 0.002));
            LOG3.lock().unwrap().clear();
            assert_eq!(fmi3DoStep(c, 0.002, 0.002, true, &mut ev, &mut term, &mut early, &mut last), error);
            assert_eq!(fmi3DoStep(c, 0.002, 0.002, true, std::ptr::null_mut(), &mut term, &mut early, &mut last), error);
            assert_eq!(fmi3SetFloat64(c, [VR3_TIME].as_ptr(), 1, [1.0].as_ptr(), 1), error);
            assert_eq!(fmi3EnterEventMode(c), error);
            let log = LOG3.lock().unwrap().clone();
            assert!(log.iter().all(|(s, m)| *s == error && !m.contains("fmi2")), "{log:?}");
            assert!(log[0].1.starts_with("fmi3DoStep: ") && log[0].1.contains("past the stopTime = 0.002 s defined in fmi3EnterInitializationMode"), "{log:?}");
            assert!(log[1].1.contains("eventHandlingNeeded"), "{log:?}");
            assert!(log[2].1.starts_with("fmi3SetFloat64: ") && log[2].1.contains("time cannot be set"), "{log:?}");
            assert!(log[3].1.starts_with("fmi3EnterEventMode: "), "{log:?}");
            let mut st: *mut c_void = std::ptr::null_mut();
            assert_eq!(fmi3GetFMUState(c, &mut st), ok);
            let freed = st;
            assert_eq!(fmi3FreeFMUState(c, &mut st), ok);
            LOG3.lock().unwrap().clear();
            assert_eq!(fmi3SetFMUState(c, freed), error);
            let log = LOG3.lock().unwrap().clone();
            assert!(log.iter().any(|(_, m)| m.contains("FMUState is not a live state") && m.contains("fmi3GetFMUState")), "{log:?}");
            fmi3FreeInstance(c);
        }
    }
}
