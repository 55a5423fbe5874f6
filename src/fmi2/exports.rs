//! The exported FMI 2.0 functions: pointer checks and conversions, a state check, a caught panic; the work is the instance's.
// Every function's pointer arguments follow the FMI 2.0 standard's contract for that
// function; the `# Safety` of each is the standard's text, not repeated here.
#![allow(clippy::missing_safety_doc, non_snake_case)]

use std::ffi::{c_char, c_int, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};
use std::thread::ThreadId;

use super::ctypes::*;
use super::instance::{Fail, Instance, Res};
use super::log_bridge;
use super::state::{self, FmuState};
use super::variables as vars;

/// The functions that take an instance, for the test that each has a state mask.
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

/// Where the last caught panic of each thread happened, for the log line.
static PANICS: Mutex<Vec<(ThreadId, String)>> = Mutex::new(Vec::new());

/// Installs, once, a panic hook that keeps the importer's stderr clean for panics inside
/// FMU calls and their worker threads, and hands every other panic to the previous hook.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let ours = DEPTH.try_with(|d| d.get() > 0).unwrap_or(false)
                || std::thread::current()
                    .name()
                    .is_some_and(|n| n.starts_with("touchdown-"));
            if ours {
                if let Ok(mut p) = PANICS.lock() {
                    let id = std::thread::current().id();
                    p.retain(|(t, _)| *t != id);
                    p.push((id, info.to_string().replace('\n', " ")));
                }
            } else {
                prev(info);
            }
        }));
    });
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    let id = std::thread::current().id();
    if let Ok(mut p) = PANICS.lock() {
        if let Some(k) = p.iter().position(|(t, _)| *t == id) {
            return p.remove(k).1;
        }
    }
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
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
    let serving = log_bridge::serve(inst.log_id);
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the pointer was checked above; FMI gives an instance to one thread at a time.
        let inst = &mut *inst_ptr;
        inst.check(func)?;
        f(inst)
    }));
    drop(serving);
    DEPTH.with(|d| d.set(d.get() - 1));
    let inst = &mut *inst_ptr;
    inst.forward_engine_log(func);
    match r {
        Ok(Ok(())) => fmi2Status::fmi2OK,
        Ok(Err(fail)) => inst.fail(func, fail),
        Err(payload) => {
            let msg = panic_text(&*payload);
            inst.fail(
                func,
                Fail::error(format!(
                    "internal error (caught panic: {msg}); reset the instance or restore a state"
                )),
            )
        }
    }
}

/// Panics inside an FMI call on the instance, on the calling thread or (with `in_pool`) on
/// one of its worker threads, to test that the panic is caught, logged and turned into
/// fmi2Error. Not an FMI function and not exported from the library.
#[doc(hidden)]
pub unsafe fn panic_inside_call(c: fmi2Component, in_pool: bool) -> fmi2Status {
    call(c, "fmi2DoStep", |i| {
        if in_pool {
            i.panic_in_pool();
        }
        panic!("deliberate test panic");
    })
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is null but its length is {n}")));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Fail::error(format!("{what} is null but its length is {n}")));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

unsafe fn out<'a, T>(p: *mut T, what: &str) -> Res<&'a mut T> {
    p.as_mut()
        .ok_or_else(|| Fail::error(format!("{what} is null")))
}

unsafe fn string(p: fmi2String) -> Option<String> {
    if p.is_null() {
        return None;
    }
    CStr::from_ptr(p).to_str().ok().map(str::to_owned)
}

unsafe fn fmu_state<'a>(s: fmi2FMUstate) -> Res<&'a mut FmuState> {
    match (s as *mut FmuState).as_mut() {
        Some(st) if st.live == state::LIVE => Ok(st),
        Some(_) => Err(Fail::error(
            "the FMU state pointer is not a live Touchdown state (freed?)",
        )),
        None => Err(Fail::error("the FMU state pointer is null")),
    }
}

// ---- Inquiry ----------------------------------------------------------------------------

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

/// fmi2SetDebugLogging.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetDebugLogging", |i| {
        let cats = slice(categories, n, "categories")?;
        let names = cats
            .iter()
            .map(|&p| {
                string(p).ok_or_else(|| Fail::refused("a category name is null or not UTF-8"))
            })
            .collect::<Res<Vec<_>>>()?;
        i.set_debug_logging(logging_on != fmi2False, &names)
    })
}

// ---- Creation and destruction -----------------------------------------------------------

/// Logs through the callbacks before an instance exists.
unsafe fn log_raw(f: &fmi2CallbackFunctions, name: fmi2String, msg: &str) {
    if let Some(logger) = f.logger {
        let m = std::ffi::CString::new(msg.replace('\0', " ")).unwrap_or_default();
        let name = if name.is_null() { c"".as_ptr() } else { name };
        logger(
            f.componentEnvironment,
            name,
            fmi2Status::fmi2Error as c_int,
            c"logStatusError".as_ptr(),
            c"%s".as_ptr(),
            m.as_ptr(),
        );
    }
}

/// fmi2Instantiate: null on failure, with the reason logged.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    install_panic_hook();
    log_bridge::install();
    let Some(f) = functions.as_ref().copied() else {
        return std::ptr::null_mut();
    };
    if f.logger.is_none() {
        return std::ptr::null_mut();
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let r = catch_unwind(AssertUnwindSafe(|| {
        let name = string(instance_name).ok_or("instanceName is null or not UTF-8")?;
        let guid = string(guid).ok_or("fmuGUID is null or not UTF-8")?;
        let res = if resource_location.is_null() {
            None
        } else {
            Some(string(resource_location).ok_or("fmuResourceLocation is not UTF-8")?)
        };
        let inst = Instance::new(&name, fmu_type, &guid, res.as_deref(), f, logging_on != 0)?;
        inst.log(
            fmi2Status::fmi2OK,
            vars::LOG_EVENTS,
            &format!(
                "fmi2Instantiate: '{name}' (Touchdown {})",
                env!("CARGO_PKG_VERSION")
            ),
        );
        Ok::<_, String>(Box::into_raw(inst) as fmi2Component)
    }));
    DEPTH.with(|d| d.set(d.get() - 1));
    match r {
        Ok(Ok(p)) => p,
        Ok(Err(msg)) => {
            log_raw(&f, instance_name, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        }
        Err(payload) => {
            let msg = panic_text(&*payload);
            log_raw(
                &f,
                instance_name,
                &format!("fmi2Instantiate: internal error (caught panic: {msg})"),
            );
            std::ptr::null_mut()
        }
    }
}

/// fmi2FreeInstance: drops the engine and joins the instance's worker threads.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    install_panic_hook();
    if Instance::from_ptr(c).is_none() {
        return;
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = Box::from_raw(c as *mut Instance);
        let id = inst.log_id;
        drop(inst);
        // Whatever its worker threads logged on the way out has no one to go to.
        drop(log_bridge::take(id));
    }));
    DEPTH.with(|d| d.set(d.get() - 1));
}

// ---- Lifecycle --------------------------------------------------------------------------

/// fmi2SetupExperiment.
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

/// fmi2ExitInitializationMode: builds the scene.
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

// ---- Getting and setting variables ------------------------------------------------------

/// fmi2GetReal.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetReal", |i| {
        i.get_real(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2GetInteger (also Enumerations).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2GetInteger", |i| {
        i.get_integer(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2GetBoolean: the FMU has no Boolean variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2GetBoolean", |i| {
        i.no_booleans(slice(vr, nvr, "vr")?)
    })
}

/// fmi2GetString: the strings stay valid until the variable is set again.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetString", |i| {
        i.get_string(slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2SetReal: NaN, infinities and out-of-range values are refused, naming the variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetReal", |i| {
        i.set_real(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
    })
}

/// fmi2SetInteger (also Enumerations, range-checked against their items).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    call(c, "fmi2SetInteger", |i| {
        i.set_integer(slice(vr, nvr, "vr")?, slice(value, nvr, "value")?)
    })
}

/// fmi2SetBoolean: the FMU has no Boolean variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    _value: *const fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2SetBoolean", |i| {
        i.no_booleans(slice(vr, nvr, "vr")?)
    })
}

/// fmi2SetString: copies the strings at once; a null string is an error.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call(c, "fmi2SetString", |i| {
        let values: Vec<Option<String>> = slice(value, nvr, "value")?
            .iter()
            .map(|&p| string(p))
            .collect();
        i.set_string(slice(vr, nvr, "vr")?, &values)
    })
}

// ---- FMU states -------------------------------------------------------------------------

/// fmi2GetFMUstate: reuses a non-null `*state`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, st: *mut fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2GetFMUstate", |i| {
        let slot = out(st, "FMUstate")?;
        let bytes = i.snapshot();
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(FmuState {
                live: state::LIVE,
                bytes,
            })) as fmi2FMUstate;
        } else {
            fmu_state(*slot)?.bytes = bytes;
        }
        Ok(())
    })
}

/// fmi2SetFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, st: fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2SetFMUstate", |i| {
        let s = fmu_state(st)?;
        i.restore(&s.bytes)
    })
}

/// fmi2FreeFMUstate: sets `*state` to null.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, st: *mut fmi2FMUstate) -> fmi2Status {
    call(c, "fmi2FreeFMUstate", |_| {
        let Some(slot) = st.as_mut() else {
            return Ok(());
        };
        if slot.is_null() {
            return Ok(());
        }
        let s = fmu_state(*slot)?;
        s.live = 0;
        drop(Box::from_raw(s as *mut FmuState));
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

/// fmi2SerializedFMUstateSize.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    st: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call(c, "fmi2SerializedFMUstateSize", |_| {
        *out(size, "size")? = fmu_state(st)?.bytes.len();
        Ok(())
    })
}

/// fmi2SerializeFMUstate: `size` must be at least fmi2SerializedFMUstateSize.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    st: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call(c, "fmi2SerializeFMUstate", |_| {
        let s = fmu_state(st)?;
        if size < s.bytes.len() {
            return Err(Fail::error(format!(
                "buffer of {size} bytes is too small for the {}-byte state",
                s.bytes.len()
            )));
        }
        let dst = slice_mut(buf as *mut u8, s.bytes.len(), "serializedState")?;
        dst.copy_from_slice(&s.bytes);
        Ok(())
    })
}

/// fmi2DeSerializeFMUstate: refuses a damaged, foreign or other-model state, saying why.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    st: *mut fmi2FMUstate,
) -> fmi2Status {
    call(c, "fmi2DeSerializeFMUstate", |_| {
        let bytes = slice(buf as *const u8, size, "serializedState")?.to_vec();
        state::decode(&bytes, vars::guid()).map_err(Fail::error)?;
        let slot = out(st, "FMUstate")?;
        if slot.is_null() {
            *slot = Box::into_raw(Box::new(FmuState {
                live: state::LIVE,
                bytes,
            })) as fmi2FMUstate;
        } else {
            fmu_state(*slot)?.bytes = bytes;
        }
        Ok(())
    })
}

/// fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false).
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
            "directional derivatives are not provided (providesDirectionalDerivative = false)",
        ))
    })
}

// ---- Co-simulation ----------------------------------------------------------------------

/// fmi2SetRealInputDerivatives: first derivatives of the velocity inputs.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    call(c, "fmi2SetRealInputDerivatives", |i| {
        i.set_input_derivatives(
            slice(vr, nvr, "vr")?,
            slice(order, nvr, "order")?,
            slice(value, nvr, "value")?,
        )
    })
}

/// fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call(c, "fmi2GetRealOutputDerivatives", |_| {
        Err(Fail::refused(
            "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
        ))
    })
}

/// fmi2DoStep: moves the lander over [t, t + h] and sub-cycles the engine.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2DoStep", |i| {
        i.do_step(current_communication_point, communication_step_size)
    })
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
        let v = i.real_status(kind)?;
        *out(value, "value")? = v;
        Ok(())
    })
}

/// fmi2GetIntegerStatus: there is no Integer status.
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

/// fmi2GetBooleanStatus: fmi2Terminated is always false.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call(c, "fmi2GetBooleanStatus", |i| {
        let v = i.boolean_status(kind)?;
        *out(value, "value")? = if v { fmi2True } else { fmi2False };
        Ok(())
    })
}

/// fmi2GetStringStatus: fmi2Discard, since no step is ever pending.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    call(c, "fmi2GetStringStatus", |_| {
        Err(Fail::discard(format!(
            "status kind {kind} is not available: fmi2DoStep never returns fmi2Pending"
        )))
    })
}
