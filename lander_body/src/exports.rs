//! The exported FMI 2.0 functions, unprefixed: pointer checks and conversions, the state check, a caught panic; the work is the instance's.
// Every function's pointer arguments follow the FMI 2.0 standard's contract for that
// function; the `# Safety` of each is the standard's text, not repeated here.
#![allow(clippy::missing_safety_doc, non_snake_case)]

use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};

use crate::ctypes::*;
use crate::instance::{Fail, Instance, Res};
use crate::state::{FmuState, LIVE};
use crate::variables as vars;

/// The functions that take an instance, for the test that each is checked.
pub const INSTANCE_FUNCTIONS: &[&str] = &[
    "fmi2SetDebugLogging",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

thread_local! {
    // Calls into the FMU on this thread; a Cell of an integer, so the thread-local needs no
    // destructor that would outlive an unloaded library.
    static DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// The message of the last panic caught inside a call (calls come one at a time per
/// instance; a race between instances at worst mixes up two log lines).
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Installs, once, a panic hook that keeps the importer's stderr clean for panics inside
/// FMU calls (they are logged instead) and hands every other panic to the previous hook.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.try_with(|d| d.get() > 0).unwrap_or(false) {
                if let Ok(mut p) = LAST_PANIC.lock() {
                    *p = Some(info.to_string().replace('\n', " "));
                }
            } else {
                prev(info);
            }
        }));
    });
}

/// Runs `f` on the instance behind `c` after the state check, catching any panic.
unsafe fn call(
    c: fmi2Component,
    func: &'static str,
    f: impl FnOnce(&mut Instance) -> Res,
) -> fmi2Status {
    install_panic_hook();
    // A null or foreign instance pointer cannot be logged to: there is no logger.
    let Some(inst) = Instance::from_ptr(c) else {
        return fmi2Status::fmi2Error;
    };
    let inst_ptr: *mut Instance = inst;
    DEPTH.with(|d| d.set(d.get() + 1));
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: checked above; FMI gives an instance to one thread at a time.
        let inst = &mut *inst_ptr;
        inst.check(func)?;
        f(inst)
    }));
    DEPTH.with(|d| d.set(d.get() - 1));
    let inst = &mut *inst_ptr;
    match r {
        Ok(Ok(())) => fmi2Status::fmi2OK,
        Ok(Err(fail)) => inst.fail(func, fail),
        Err(_) => {
            let msg = LAST_PANIC
                .lock()
                .ok()
                .and_then(|mut p| p.take())
                .unwrap_or_else(|| "unknown panic".into());
            inst.fail(
                func,
                Fail::error(format!(
                    "internal error (caught panic: {msg}); reset the instance or restore a state"
                )),
            )
        }
    }
}

/// Panics inside an FMI call on the instance, to test that the panic is caught, logged and
/// turned into fmi2Error. Not an FMI function and not exported from the library.
#[doc(hidden)]
pub unsafe fn panic_inside_call(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2DoStep", |_| panic!("deliberate test panic"))
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fail::refused(format!(
            "{what} is null but its length is {n}"
        )));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Fail::refused(format!(
            "{what} is null but its length is {n}"
        )));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

unsafe fn out<'a, T>(p: *mut T, what: &str) -> Res<&'a mut T> {
    p.as_mut()
        .ok_or_else(|| Fail::refused(format!("{what} is null")))
}

unsafe fn fmu_state<'a>(s: fmi2FMUstate) -> Res<&'a mut FmuState> {
    match (s as *mut FmuState).as_mut() {
        Some(st) if st.live == LIVE => Ok(st),
        Some(_) => Err(Fail::refused(
            "the FMU state pointer is not a live LanderBody state (freed?)",
        )),
        None => Err(Fail::refused("the FMU state pointer is null")),
    }
}

/// The answer to a reference to a type this FMU has no variable of.
fn none_of(kind: &str, vrs: &[u32]) -> Res {
    match vrs.first() {
        None => Ok(()),
        Some(&vr) => Err(Fail::refused(match vars::find(vr) {
            None => format!("unknown value reference {vr}"),
            Some(v) => format!(
                "value reference {vr} is the Real '{}', not {kind} (this FMU has only Reals)",
                v.name
            ),
        })),
    }
}

// ---- Inquiry, creation and destruction ---------------------------------------------------

/// fmi2GetTypesPlatform: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: null on failure (logged through the given logger when there is one).
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    install_panic_hook();
    let Some(cb) = functions.as_ref().copied() else {
        return std::ptr::null_mut();
    };
    let text = |p: fmi2String| -> Option<String> {
        (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
    };
    let name = text(instance_name).unwrap_or_default();
    let made = catch_unwind(AssertUnwindSafe(|| {
        let guid = text(guid).ok_or("fmuGUID is null")?;
        Instance::new(&name, fmu_type, &guid, cb, logging_on != 0)
    }));
    match made {
        Ok(Ok(inst)) => Box::into_raw(inst).cast(),
        Ok(Err(msg)) => {
            log_without_instance(&cb, &name, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        }
        Err(_) => {
            log_without_instance(&cb, &name, "fmi2Instantiate: internal error (caught panic)");
            std::ptr::null_mut()
        }
    }
}

unsafe fn log_without_instance(cb: &fmi2CallbackFunctions, name: &str, msg: &str) {
    if let Some(logger) = cb.logger {
        let n = std::ffi::CString::new(name.replace('\0', " ")).unwrap_or_default();
        let m = std::ffi::CString::new(msg.replace('\0', " ")).unwrap_or_default();
        logger(
            cb.componentEnvironment,
            n.as_ptr(),
            fmi2Status::fmi2Error as c_int,
            c"logStatusError".as_ptr(),
            c"%s".as_ptr(),
            m.as_ptr(),
        );
    }
}

/// fmi2FreeInstance: frees the instance; nothing of it remains.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if Instance::from_ptr(c).is_none() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Instance))));
}

/// fmi2SetDebugLogging.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetDebugLogging", |i| {
        let cats = slice(categories, n, "categories")?
            .iter()
            .map(|&p| {
                if p.is_null() {
                    Err(Fail::refused("a category name is null"))
                } else {
                    Ok(CStr::from_ptr(p).to_string_lossy().into_owned())
                }
            })
            .collect::<Res<Vec<_>>>()?;
        i.set_debug_logging(logging_on != 0, &cats)
    })
}

// ---- Initialization, termination, reset --------------------------------------------------

/// fmi2SetupExperiment (the tolerance is not used: the integrator has a fixed scheme).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetupExperiment", |i| {
        i.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
    })
}

/// fmi2EnterInitializationMode.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2EnterInitializationMode", |i| {
        i.enter_initialization_mode()
    })
}

/// fmi2ExitInitializationMode.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2ExitInitializationMode", |i| {
        i.exit_initialization_mode()
    })
}

/// fmi2Terminate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Terminate", |i| i.terminate())
}

/// fmi2Reset.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2Reset", |i| i.reset())
}

// ---- Getting and setting values ----------------------------------------------------------

/// fmi2GetReal.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetReal", |i| {
        i.get_real(slice(vr, n, "vr")?, slice_mut(value, n, "value")?)
    })
}

/// fmi2GetInteger: this FMU has no Integer variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2GetInteger", |_| {
        none_of("an Integer", slice(vr, n, "vr")?)
    })
}

/// fmi2GetBoolean: this FMU has no Boolean variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2GetBoolean", |_| {
        none_of("a Boolean", slice(vr, n, "vr")?)
    })
}

/// fmi2GetString: this FMU has no String variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetString", |_| {
        none_of("a String", slice(vr, n, "vr")?)
    })
}

/// fmi2SetReal.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetReal", |i| {
        i.set_real(slice(vr, n, "vr")?, slice(value, n, "value")?)
    })
}

/// fmi2SetInteger: this FMU has no Integer variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2SetInteger", |_| {
        none_of("an Integer", slice(vr, n, "vr")?)
    })
}

/// fmi2SetBoolean: this FMU has no Boolean variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2SetBoolean", |_| {
        none_of("a Boolean", slice(vr, n, "vr")?)
    })
}

/// fmi2SetString: this FMU has no String variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    _value: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetString", |_| {
        none_of("a String", slice(vr, n, "vr")?)
    })
}

// ---- FMU states --------------------------------------------------------------------------

/// fmi2GetFMUstate: reuses a non-null `*state`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2GetFMUstate", |i| {
        let slot = out(state, "FMUstate")?;
        let bytes = i.snapshot();
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(FmuState { live: LIVE, bytes })).cast();
        } else {
            fmu_state(*slot)?.bytes = bytes;
        }
        Ok(())
    })
}

/// fmi2SetFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2SetFMUstate", |i| {
        let bytes = fmu_state(state)?.bytes.clone();
        i.restore(&bytes)
    })
}

/// fmi2FreeFMUstate: frees `*state` and sets it to null.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, "fmi2FreeFMUstate", |_| {
        let slot = out(state, "FMUstate")?;
        if slot.is_null() {
            return Ok(());
        }
        let st = fmu_state(*slot)?;
        st.live = 0;
        drop(Box::from_raw(st as *mut FmuState));
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

/// fmi2SerializedFMUstateSize.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call(c, "fmi2SerializedFMUstateSize", |_| {
        *out(size, "size")? = fmu_state(state)?.bytes.len();
        Ok(())
    })
}

/// fmi2SerializeFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call(c, "fmi2SerializeFMUstate", |_| {
        let src = &fmu_state(state)?.bytes;
        if size < src.len() {
            return Err(Fail::refused(format!(
                "buffer of {size} bytes; the state needs {}",
                src.len()
            )));
        }
        let dst = slice_mut(bytes.cast::<u8>(), src.len(), "serializedState")?;
        dst.copy_from_slice(src);
        Ok(())
    })
}

/// fmi2DeSerializeFMUstate: checks the bytes (header, version, CRC-32, model) first.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, "fmi2DeSerializeFMUstate", |_| {
        let src = slice(bytes.cast::<u8>(), size, "serializedState")?.to_vec();
        // Refuse damaged bytes here rather than at fmi2SetFMUstate.
        let mut probe = Instance::new(
            "probe",
            fmi2CoSimulation,
            vars::guid(),
            no_callbacks(),
            false,
        )
        .map_err(Fail::refused)?;
        probe.restore(&src)?;
        let slot = out(state, "FMUstate")?;
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(FmuState {
                live: LIVE,
                bytes: src,
            }))
            .cast();
        } else {
            fmu_state(*slot)?.bytes = src;
        }
        Ok(())
    })
}

fn no_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

// ---- Derivatives, which this FMU does not provide ----------------------------------------

/// fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative="false").
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetDirectionalDerivative", |_| {
        Err(Fail::refused(
            "directional derivatives are not provided (providesDirectionalDerivative=\"false\")",
        ))
    })
}

/// fmi2SetRealInputDerivatives: not supported (canInterpolateInputs="false"): the wrench
/// is a mean over the step, so there is nothing to interpolate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetRealInputDerivatives", |_| {
        if n == 0 {
            return Ok(());
        }
        Err(Fail::refused(
            "input derivatives are not supported (canInterpolateInputs=\"false\"): the wrench inputs are means over the step",
        ))
    })
}

/// fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder="0").
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetRealOutputDerivatives", |_| {
        if n == 0 {
            return Ok(());
        }
        Err(Fail::refused(
            "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
        ))
    })
}

// ---- Stepping and status -----------------------------------------------------------------

/// fmi2DoStep: synchronous; `noSetFMUStatePriorToCurrentPoint` changes nothing, since a
/// state costs a few hundred bytes however it is used.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2DoStep", |i| i.do_step(t, h))
}

/// fmi2CancelStep: steps are synchronous, so there is never one to cancel.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    call(c, "fmi2CancelStep", |_| Ok(()))
}

/// fmi2GetStatus: fmi2Discard, since no step is ever pending.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2Status,
) -> fmi2Status {
    call(c, "fmi2GetStatus", |_| {
        Err(Fail::discard(format!(
            "status kind {kind} is not available: fmi2DoStep never returns fmi2Pending"
        )))
    })
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetRealStatus", |i| {
        let x = i.real_status(kind)?;
        *out(value, "value")? = x;
        Ok(())
    })
}

/// fmi2GetIntegerStatus: no Integer status exists in FMI 2.0 co-simulation.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2GetIntegerStatus", |_| {
        Err(Fail::discard(format!(
            "status kind {kind} has no Integer value"
        )))
    })
}

/// fmi2GetBooleanStatus: fmi2Terminated is always false (the FMU never ends a run early).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2GetBooleanStatus", |_| {
        if kind != fmi2Terminated {
            return Err(Fail::discard(format!(
                "status kind {kind} has no Boolean value (only fmi2Terminated)"
            )));
        }
        *out(value, "value")? = 0;
        Ok(())
    })
}

/// fmi2GetStringStatus: fmi2PendingStatus is never available (no step is pending).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetStringStatus", |_| {
        Err(Fail::discard(format!(
            "status kind {kind} is not available: no step is ever pending"
        )))
    })
}
