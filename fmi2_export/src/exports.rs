//! The FMI 2.0 functions over any [`Model`]: pointer checks and conversions, the state check, the variable checks, a caught panic; [`crate::export_fmi2!`] exports them under their C names.
// Every function's pointer arguments follow the FMI 2.0 standard's contract for that
// function; the `# Safety` of each is the standard's text, not repeated here.
#![allow(clippy::missing_safety_doc, non_snake_case)]

use std::collections::BTreeMap;
use std::ffi::{c_char, c_int, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, Once};
use std::thread::ThreadId;

use crate::ctypes::*;
use crate::envelope::{self, Owner};
use crate::fail::{Fail, Res};
use crate::log_bridge;
use crate::machine::{self, bits::*, LIVE_STATES};
use crate::model::{Context, Model, LOG_EVENTS};
use crate::table::{Access, Causality, Kind, Variable};

/// Marks a live instance, to refuse a pointer that is not one (or was freed).
const LIVE: u64 = 0x4649_4e53_5441_4e43;

/// An FMU instance: the framework's part and the model.
#[repr(C)]
pub struct Instance<M: Model> {
    live: u64,
    /// What the framework keeps: logging, state, clock.
    pub ctx: Context,
    /// The model.
    pub model: M,
}

impl<M: Model> Instance<M> {
    /// The instance behind an fmi2Component, or None for null or a pointer that is not a
    /// live instance.
    ///
    /// # Safety
    /// `c` must be null or a pointer returned by `fmi2Instantiate`.
    pub unsafe fn from_ptr<'a>(c: fmi2Component) -> Option<&'a mut Self> {
        let i = (c as *mut Self).as_mut()?;
        (i.live == LIVE).then_some(i)
    }
}

impl<M: Model> Drop for Instance<M> {
    fn drop(&mut self) {
        self.live = 0;
    }
}

/// An FMU state as the importer holds it (an `fmi2FMUstate` points to one).
pub struct FmuState {
    /// The envelope's bytes (see [`crate::envelope`]).
    bytes: Vec<u8>,
}

/// Every FMU state handed out and not yet freed: its address and the id of the instance
/// that handed it out. A pointer is a state only while it is here, so a freed or foreign
/// pointer is refused without being read, and fmi2FreeInstance frees what its instance
/// still holds.
static STATES: Mutex<BTreeMap<usize, u64>> = Mutex::new(BTreeMap::new());

fn states() -> std::sync::MutexGuard<'static, BTreeMap<usize, u64>> {
    STATES.lock().unwrap_or_else(|e| e.into_inner())
}

/// How many FMU states instance `id` (see [`instance_id`]) has handed out and not freed;
/// 0 once the instance is freed. For the tests that nothing leaks.
pub fn live_fmu_states(id: u64) -> usize {
    states().values().filter(|&&o| o == id).count()
}

/// The id under which the instance behind `c` owns its FMU states (None for a pointer
/// that is not a live instance).
///
/// # Safety
/// `c` must be null or a pointer returned by `fmi2Instantiate`.
pub unsafe fn instance_id<M: Model>(c: fmi2Component) -> Option<u64> {
    Instance::<M>::from_ptr(c).map(|i| i.ctx.log_id)
}

thread_local! {
    // Calls into the FMU on this thread; a Cell of an integer, so the thread-local needs no
    // destructor that would outlive an unloaded library.
    static DEPTH: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// Where the last caught panic of each thread happened, for the log line.
static PANICS: Mutex<Vec<(ThreadId, String)>> = Mutex::new(Vec::new());

/// Installs, once, a panic hook that keeps the importer's stderr clean for panics inside
/// FMU calls and on the threads that work for an instance, and hands every other panic to
/// the previous hook.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let ours = DEPTH.try_with(|d| d.get() > 0).unwrap_or(false) || log_bridge::serving();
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

/// Runs `f` on the instance behind `c` after the state check, catching any panic; every
/// function that takes an instance goes through here. Public for the FMU crates' test
/// hooks (a deliberate panic inside a call).
#[doc(hidden)]
pub unsafe fn call<M: Model>(
    c: fmi2Component,
    func: &'static str,
    f: impl FnOnce(&mut M, &mut Context) -> Res,
) -> fmi2Status {
    install_panic_hook();
    // A null or foreign instance pointer cannot be logged to: there is no logger.
    let Some(inst) = Instance::<M>::from_ptr(c) else {
        return fmi2Status::fmi2Error;
    };
    let inst_ptr: *mut Instance<M> = inst;
    DEPTH.with(|d| d.set(d.get() + 1));
    let serving = log_bridge::serve(inst.ctx.log_id);
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the pointer was checked above; FMI gives an instance to one thread at a time.
        let inst = &mut *inst_ptr;
        machine::check(func, inst.ctx.state())?;
        f(&mut inst.model, &mut inst.ctx)
    }));
    drop(serving);
    DEPTH.with(|d| d.set(d.get() - 1));
    let inst = &mut *inst_ptr;
    let warned = inst.ctx.forward_log_records(func);
    match r {
        // The model's code warned (through `log`): the call did its work, with a remark,
        // which is what fmi2Warning says.
        Ok(Ok(())) if warned => fmi2Status::fmi2Warning,
        Ok(Ok(())) => fmi2Status::fmi2OK,
        Ok(Err(fail)) => inst.ctx.fail(func, fail, M::REFUSALS_KEEP_STATE),
        Err(payload) => {
            let msg = panic_text(&*payload);
            inst.ctx.fail(
                func,
                Fail::error(format!(
                    "internal error (caught panic: {msg}); reset the instance or restore a state"
                )),
                M::REFUSALS_KEEP_STATE,
            )
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fail::argument(format!(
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
        return Err(Fail::argument(format!(
            "{what} is null but its length is {n}"
        )));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

unsafe fn out<'a, T>(p: *mut T, what: &str) -> Res<&'a mut T> {
    p.as_mut()
        .ok_or_else(|| Fail::argument(format!("{what} is null")))
}

unsafe fn string(p: fmi2String) -> Option<String> {
    if p.is_null() {
        return None;
    }
    CStr::from_ptr(p).to_str().ok().map(str::to_owned)
}

/// The state behind `s` and the id of the instance that owns it; a pointer that is not a
/// live state is refused without being read, and the refusal changes nothing.
unsafe fn fmu_state<'a, M: Model>(s: fmi2FMUstate) -> Res<(&'a mut FmuState, u64)> {
    if s.is_null() {
        return Err(Fail::refused("the FMU state pointer is null"));
    }
    let Some(&owner) = states().get(&(s as usize)) else {
        return Err(Fail::refused(format!(
            "the FMU state pointer is not a live {} state (freed, or not from fmi2GetFMUstate or fmi2DeSerializeFMUstate)",
            M::description().model_name
        )));
    };
    // SAFETY: the registry holds only boxes from new_state that are not yet freed.
    Ok((&mut *(s as *mut FmuState), owner))
}

/// The state behind `s` for writing into: this instance's own, or refused.
unsafe fn own_state<'a, M: Model>(ctx: &Context, s: fmi2FMUstate) -> Res<&'a mut FmuState> {
    let (st, owner) = fmu_state::<M>(s)?;
    if owner != ctx.log_id {
        return Err(Fail::refused(
            "the FMU state belongs to another instance: only the instance that handed it out may overwrite or free it",
        ));
    }
    Ok(st)
}

fn owner<M: Model>() -> Owner<'static> {
    let d = M::description();
    Owner {
        name: d.model_name,
        magic: M::STATE_MAGIC,
        version: M::STATE_VERSION,
        guid: d.guid(),
    }
}

/// The variables behind `vrs`, each of a kind that `access` reads and writes.
fn lookup<M: Model>(vrs: &[u32], access: Access) -> Res<Vec<&'static Variable<M::Slot>>> {
    let d = M::description();
    vrs.iter()
        .map(|&vr| {
            let v = d
                .find(vr)
                .ok_or_else(|| Fail::argument(format!("unknown value reference {vr}")))?;
            if v.kind.access() != access {
                let article = if access == Access::Integer { "an" } else { "a" };
                let none = if d.variables.iter().any(|v| v.kind.access() == access) {
                    ""
                } else {
                    " (this FMU has none)"
                };
                return Err(Fail::argument(format!(
                    "value reference {vr} is the {} '{}', not {article} {}{none}",
                    v.kind.name(),
                    v.name,
                    access.name()
                )));
            }
            Ok(v)
        })
        .collect()
}

/// Refuses setting an output, or a parameter after initialization.
fn settable<S>(ctx: &Context, v: &Variable<S>) -> Res {
    match v.causality {
        Causality::Output => Err(Fail::argument(format!(
            "'{}' is an output and cannot be set",
            v.name
        ))),
        Causality::Parameter if ctx.state() & (INSTANTIATED | INITIALIZATION_MODE) == 0 => {
            Err(Fail::argument(format!(
                "parameter '{}' is fixed: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                v.name
            )))
        }
        _ => Ok(()),
    }
}

fn in_range<S>(v: &Variable<S>, x: f64) -> Res {
    let lo = v.min.unwrap_or(f64::NEG_INFINITY);
    let hi = v.max.unwrap_or(f64::INFINITY);
    if x < lo || x > hi {
        return Err(Fail::argument(format!(
            "{} = {x}{} is out of its range [{}, {}]",
            v.name,
            v.unit.map(|u| format!(" {u}")).unwrap_or_default(),
            lo,
            hi
        )));
    }
    Ok(())
}

/// The variables to set behind `vrs`, each settable now.
fn to_set<M: Model>(
    ctx: &Context,
    vrs: &[u32],
    access: Access,
) -> Res<Vec<&'static Variable<M::Slot>>> {
    let vars = lookup::<M>(vrs, access)?;
    for v in &vars {
        settable(ctx, v)?;
    }
    Ok(vars)
}

// ---- Inquiry ----------------------------------------------------------------------------

/// fmi2GetTypesPlatform: "default".
pub fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion: "2.0".
pub fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2SetDebugLogging: all categories, or the named ones.
pub unsafe fn fmi2SetDebugLogging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2SetDebugLogging", |_, ctx| {
        let known = M::description().log_categories;
        let mut idx = Vec::new();
        for &p in slice(categories, n, "categories")? {
            let c =
                string(p).ok_or_else(|| Fail::refused("a category name is null or not UTF-8"))?;
            let k = known.iter().position(|(n, _)| *n == c).ok_or_else(|| {
                let names: Vec<_> = known.iter().map(|(n, _)| *n).collect();
                Fail::refused(format!(
                    "unknown log category '{c}' (known: {})",
                    names.join(", ")
                ))
            })?;
            idx.push(k);
        }
        let on = logging_on != fmi2False;
        if idx.is_empty() {
            ctx.categories.iter_mut().for_each(|c| *c = on);
        }
        for k in idx {
            ctx.categories[k] = on;
        }
        Ok(())
    })
}

// ---- Creation and destruction -----------------------------------------------------------

/// Logs through the callbacks before an instance exists.
unsafe fn log_raw(f: &fmi2CallbackFunctions, name: fmi2String, msg: &str) {
    if let Some(logger) = f.logger {
        let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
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
pub unsafe fn fmi2Instantiate<M: Model>(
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
        let d = M::description();
        let name = string(instance_name).ok_or("instanceName is null or not UTF-8")?;
        let guid = string(guid).ok_or("fmuGUID is null or not UTF-8")?;
        if name.is_empty() {
            return Err("instanceName is empty".to_string());
        }
        if fmu_type != fmi2CoSimulation {
            return Err(format!(
                "fmuType {fmu_type}: this FMU implements co-simulation (fmi2CoSimulation = 1) only"
            ));
        }
        if !M::accepts_guid(&guid) {
            return Err(format!(
                "fmuGUID {guid} does not match this binary's {}: the modelDescription.xml belongs to another build",
                d.guid()
            ));
        }
        let resources = if M::USES_RESOURCES && !resource_location.is_null() {
            match string(resource_location).ok_or("fmuResourceLocation is not UTF-8")? {
                uri if uri.is_empty() => None,
                uri => Some(crate::resources::resource_path(&uri)?),
            }
        } else {
            None
        };
        let ctx = Context::new(&name, f, logging_on != 0, d.log_categories, resources)?;
        let model = M::instantiate(&ctx)?;
        ctx.log(
            fmi2Status::fmi2OK,
            LOG_EVENTS,
            &format!("fmi2Instantiate: '{name}' ({} {})", d.model_name, d.version),
        );
        let inst = Box::new(Instance {
            live: LIVE,
            ctx,
            model,
        });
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

/// fmi2FreeInstance: drops the model (which joins whatever threads it started) and frees the
/// FMU states the instance handed out that are still held.
pub unsafe fn fmi2FreeInstance<M: Model>(c: fmi2Component) {
    install_panic_hook();
    if Instance::<M>::from_ptr(c).is_none() {
        return;
    }
    DEPTH.with(|d| d.set(d.get() + 1));
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = Box::from_raw(c as *mut Instance<M>);
        let id = inst.ctx.log_id;
        drop(inst);
        // The states the importer still holds go with the instance (the standard makes
        // them invalid after fmi2FreeInstance).
        let held: Vec<usize> = {
            let mut reg = states();
            let mine: Vec<usize> = reg
                .iter()
                .filter(|(_, &o)| o == id)
                .map(|(&p, _)| p)
                .collect();
            for p in &mine {
                reg.remove(p);
            }
            mine
        };
        for p in held {
            drop(Box::from_raw(p as *mut FmuState));
        }
        // Whatever its worker threads logged on the way out has no one to go to.
        drop(log_bridge::take(id));
    }));
    DEPTH.with(|d| d.set(d.get() - 1));
}

// ---- Lifecycle --------------------------------------------------------------------------

/// fmi2SetupExperiment: the start and stop times (the tolerance is not used).
pub unsafe fn fmi2SetupExperiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2SetupExperiment", |_, ctx| {
        let stop = (stop_time_defined != 0).then_some(stop_time);
        if !start.is_finite() {
            return Err(Fail::argument(format!("startTime {start} is not finite")));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(Fail::argument(format!(
                    "stopTime {s} must be finite and not before startTime {start}"
                )));
            }
        }
        let k = &mut ctx.clock;
        k.start_time = start;
        k.stop_time = stop;
        k.time = start;
        k.last_successful = start;
        Ok(())
    })
}

/// fmi2EnterInitializationMode.
pub unsafe fn fmi2EnterInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2EnterInitializationMode", |m, ctx| {
        m.enter_initialization_mode(ctx)?;
        ctx.clock.state = INITIALIZATION_MODE;
        Ok(())
    })
}

/// fmi2ExitInitializationMode: the model takes its parameters; ready to step.
pub unsafe fn fmi2ExitInitializationMode<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2ExitInitializationMode", |m, ctx| {
        m.exit_initialization_mode(ctx)?;
        let k = &mut ctx.clock;
        k.time = k.start_time;
        k.last_successful = k.start_time;
        k.state = STEP_COMPLETE;
        Ok(())
    })
}

/// fmi2Terminate.
pub unsafe fn fmi2Terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2Terminate", |m, ctx| {
        m.terminate(ctx)?;
        ctx.clock.state = TERMINATED;
        Ok(())
    })
}

/// fmi2Reset: back to the just-instantiated state (the logging settings are kept).
pub unsafe fn fmi2Reset<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2Reset", |m, ctx| {
        m.reset(ctx)?;
        ctx.clock = Default::default();
        ctx.last_step = None;
        Ok(())
    })
}

// ---- Getting and setting variables ------------------------------------------------------

/// fmi2GetReal.
pub unsafe fn fmi2GetReal<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2GetReal", |m, ctx| {
        let vars = lookup::<M>(slice(vr, nvr, "vr")?, Access::Real)?;
        m.get_real(ctx, &vars, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2GetInteger (also Enumerations).
pub unsafe fn fmi2GetInteger<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    call::<M>(c, "fmi2GetInteger", |m, ctx| {
        let vars = lookup::<M>(slice(vr, nvr, "vr")?, Access::Integer)?;
        m.get_integer(ctx, &vars, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2GetBoolean.
pub unsafe fn fmi2GetBoolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call::<M>(c, "fmi2GetBoolean", |m, ctx| {
        let vars = lookup::<M>(slice(vr, nvr, "vr")?, Access::Boolean)?;
        if vars.is_empty() {
            return Ok(());
        }
        let mut b = vec![false; vars.len()];
        m.get_boolean(ctx, &vars, &mut b)?;
        for (o, x) in slice_mut(value, nvr, "value")?.iter_mut().zip(b) {
            *o = if x { fmi2True } else { fmi2False };
        }
        Ok(())
    })
}

/// fmi2GetString: the strings stay valid until the variable is set again.
pub unsafe fn fmi2GetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2GetString", |m, ctx| {
        let vars = lookup::<M>(slice(vr, nvr, "vr")?, Access::String)?;
        m.get_string(ctx, &vars, slice_mut(value, nvr, "value")?)
    })
}

/// fmi2SetReal: NaN, infinities and out-of-range values are refused, naming the variable.
pub unsafe fn fmi2SetReal<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2SetReal", |m, ctx| {
        let vars = to_set::<M>(ctx, slice(vr, nvr, "vr")?, Access::Real)?;
        let values = slice(value, nvr, "value")?;
        for (v, &x) in vars.iter().zip(values) {
            if !x.is_finite() {
                return Err(Fail::argument(format!("{} = {x} is not finite", v.name)));
            }
            in_range(v, x)?;
        }
        m.set_real(ctx, &vars, values)
    })
}

/// fmi2SetInteger (also Enumerations, checked against their items).
pub unsafe fn fmi2SetInteger<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    call::<M>(c, "fmi2SetInteger", |m, ctx| {
        let vars = to_set::<M>(ctx, slice(vr, nvr, "vr")?, Access::Integer)?;
        let values = slice(value, nvr, "value")?;
        for (v, &x) in vars.iter().zip(values) {
            if let Kind::Enumeration(t) = v.kind {
                let e = M::description().enumerations.iter().find(|e| e.name == t);
                if let Some(e) = e.filter(|e| !e.items.iter().any(|(_, val, _)| *val == x)) {
                    let items: Vec<_> =
                        e.items.iter().map(|(n, v, _)| format!("{v} {n}")).collect();
                    return Err(Fail::argument(format!(
                        "{} = {x} is not an item of {t} ({})",
                        v.name,
                        items.join(", ")
                    )));
                }
            }
            in_range(v, x as f64)?;
        }
        m.set_integer(ctx, &vars, values)
    })
}

/// fmi2SetBoolean.
pub unsafe fn fmi2SetBoolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    call::<M>(c, "fmi2SetBoolean", |m, ctx| {
        let vars = to_set::<M>(ctx, slice(vr, nvr, "vr")?, Access::Boolean)?;
        if vars.is_empty() {
            return Ok(());
        }
        let values: Vec<bool> = slice(value, nvr, "value")?
            .iter()
            .map(|&b| b != fmi2False)
            .collect();
        m.set_boolean(ctx, &vars, &values)
    })
}

/// fmi2SetString: copies the strings at once; a null string is an error.
pub unsafe fn fmi2SetString<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2SetString", |m, ctx| {
        let vars = to_set::<M>(ctx, slice(vr, nvr, "vr")?, Access::String)?;
        let values = slice(value, nvr, "value")?
            .iter()
            .zip(&vars)
            .map(|(&p, v)| {
                string(p).ok_or_else(|| {
                    Fail::argument(format!("{}: null string (or not UTF-8)", v.name))
                })
            })
            .collect::<Res<Vec<_>>>()?;
        m.set_string(ctx, &vars, &values)
    })
}

// ---- FMU states -------------------------------------------------------------------------

fn new_state(owner: u64, bytes: Vec<u8>) -> fmi2FMUstate {
    let p = Box::into_raw(Box::new(FmuState { bytes }));
    states().insert(p as usize, owner);
    p as fmi2FMUstate
}

/// Puts `bytes` into `*slot`: a new state where it is null, else this instance's state there.
unsafe fn store_state<M: Model>(ctx: &Context, slot: &mut fmi2FMUstate, bytes: Vec<u8>) -> Res {
    if slot.is_null() {
        *slot = new_state(ctx.log_id, bytes);
    } else {
        own_state::<M>(ctx, *slot)?.bytes = bytes;
    }
    Ok(())
}

/// fmi2GetFMUstate: reuses a non-null `*state` (one of this instance's).
pub unsafe fn fmi2GetFMUstate<M: Model>(c: fmi2Component, st: *mut fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2GetFMUstate", |m, ctx| {
        let slot = out(st, "FMUstate")?;
        let bytes = envelope::encode(&owner::<M>(), &ctx.clock, &m.save(ctx));
        store_state::<M>(ctx, slot, bytes)
    })
}

/// fmi2SetFMUstate: the whole instance as it was saved (its parameters included), or a
/// refusal that changes nothing: the instance stays in its state, usable.
pub unsafe fn fmi2SetFMUstate<M: Model>(c: fmi2Component, st: fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2SetFMUstate", |m, ctx| {
        let (s, _) = fmu_state::<M>(st)?;
        let (clock, bytes) = envelope::decode(&owner::<M>(), &s.bytes).map_err(Fail::refused)?;
        if clock.state & LIVE_STATES == 0 || clock.state.count_ones() != 1 {
            return Err(Fail::refused(format!(
                "FMU state holds the invalid instance state {:#x}",
                clock.state
            )));
        }
        // The model's restore changes nothing when it fails, so its refusal keeps the
        // instance as it was, whatever status it chose.
        m.restore(ctx, &clock, bytes).map_err(|f| Fail {
            harmless: true,
            ..f
        })?;
        ctx.clock = clock;
        Ok(())
    })
}

/// fmi2FreeFMUstate: sets `*state` to null; a state of another instance is refused.
pub unsafe fn fmi2FreeFMUstate<M: Model>(c: fmi2Component, st: *mut fmi2FMUstate) -> fmi2Status {
    call::<M>(c, "fmi2FreeFMUstate", |_, ctx| {
        let Some(slot) = st.as_mut() else {
            return Ok(());
        };
        if slot.is_null() {
            return Ok(());
        }
        let s = own_state::<M>(ctx, *slot)?;
        states().remove(&(*slot as usize));
        drop(Box::from_raw(s as *mut FmuState));
        *slot = std::ptr::null_mut();
        Ok(())
    })
}

/// fmi2SerializedFMUstateSize.
pub unsafe fn fmi2SerializedFMUstateSize<M: Model>(
    c: fmi2Component,
    st: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    call::<M>(c, "fmi2SerializedFMUstateSize", |_, _| {
        *out(size, "size")? = fmu_state::<M>(st)?.0.bytes.len();
        Ok(())
    })
}

/// fmi2SerializeFMUstate: `size` must be at least fmi2SerializedFMUstateSize.
pub unsafe fn fmi2SerializeFMUstate<M: Model>(
    c: fmi2Component,
    st: fmi2FMUstate,
    buf: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    call::<M>(c, "fmi2SerializeFMUstate", |_, _| {
        let (s, _) = fmu_state::<M>(st)?;
        if size < s.bytes.len() {
            return Err(Fail::argument(format!(
                "buffer of {size} bytes is too small for the {}-byte state",
                s.bytes.len()
            )));
        }
        let dst = slice_mut(buf as *mut u8, s.bytes.len(), "serializedState")?;
        dst.copy_from_slice(&s.bytes);
        Ok(())
    })
}

/// fmi2DeSerializeFMUstate: refuses a damaged, foreign or other-model state, saying why,
/// and changing nothing.
pub unsafe fn fmi2DeSerializeFMUstate<M: Model>(
    c: fmi2Component,
    buf: *const fmi2Byte,
    size: usize,
    st: *mut fmi2FMUstate,
) -> fmi2Status {
    call::<M>(c, "fmi2DeSerializeFMUstate", |_, ctx| {
        let bytes = slice(buf as *const u8, size, "serializedState")?.to_vec();
        envelope::decode(&owner::<M>(), &bytes).map_err(Fail::refused)?;
        let slot = out(st, "FMUstate")?;
        store_state::<M>(ctx, slot, bytes)
    })
}

/// fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false).
pub unsafe fn fmi2GetDirectionalDerivative<M: Model>(
    c: fmi2Component,
    _unknown: *const fmi2ValueReference,
    _n_unknown: usize,
    _known: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2GetDirectionalDerivative", |_, _| {
        Err(Fail::refused(
            "directional derivatives are not provided (providesDirectionalDerivative = false)",
        ))
    })
}

// ---- Co-simulation ----------------------------------------------------------------------

/// fmi2SetRealInputDerivatives: first derivatives of Real inputs, where the description
/// says canInterpolateInputs; derivatives of a higher order
/// are ignored with fmi2Warning, as the standard lets an FMU do with what it cannot use.
pub unsafe fn fmi2SetRealInputDerivatives<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2SetRealInputDerivatives", |m, ctx| {
        if nvr == 0 {
            return Ok(());
        }
        if !M::description().can_interpolate_inputs {
            return Err(Fail::refused(
                "input derivatives are not supported (canInterpolateInputs = false)",
            ));
        }
        let vars = lookup::<M>(slice(vr, nvr, "vr")?, Access::Real)?;
        let orders = slice(order, nvr, "order")?;
        let values = slice(value, nvr, "value")?;
        let mut first = (Vec::new(), Vec::new());
        let mut ignored = Vec::new();
        for ((v, &order), &x) in vars.iter().zip(orders).zip(values) {
            if v.causality != Causality::Input {
                return Err(Fail::argument(format!(
                    "'{}' is not an input: only inputs have derivatives",
                    v.name
                )));
            }
            if order < 1 {
                return Err(Fail::argument(format!(
                    "derivative order {order} of '{}': orders start at 1",
                    v.name
                )));
            }
            if order > 1 {
                ignored.push(format!("order {order} of '{}'", v.name));
                continue;
            }
            if !x.is_finite() {
                return Err(Fail::argument(format!(
                    "derivative of {} = {x} is not finite",
                    v.name
                )));
            }
            first.0.push(*v);
            first.1.push(x);
        }
        if !first.0.is_empty() {
            m.set_input_derivatives(ctx, &first.0, &first.1)?;
        }
        if !ignored.is_empty() {
            return Err(Fail::warning(format!(
                "derivatives of {} ignored: only first derivatives are interpolated",
                ignored.join(", ")
            )));
        }
        Ok(())
    })
}

/// fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder = 0).
pub unsafe fn fmi2GetRealOutputDerivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2GetRealOutputDerivatives", |_, _| {
        if nvr == 0 {
            return Ok(());
        }
        Err(Fail::refused(
            "output derivatives are not provided (maxOutputDerivativeOrder = 0)",
        ))
    })
}

/// fmi2DoStep: checks the communication point and step, then the model steps; synchronous.
/// A model's fmi2Discard (a step it could not take but the instance survives, left at `t`)
/// puts the instance in StepFailed with fmi2LastSuccessfulTime = `t`; from there the
/// standard's way on is fmi2SetFMUstate, and since nothing moved, fmi2DoStep from `t` with
/// a smaller step is taken too.
pub unsafe fn fmi2DoStep<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let status = call::<M>(c, "fmi2DoStep", |m, ctx| {
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::argument(format!(
                "communicationStepSize {h} s must be positive and finite"
            )));
        }
        if !t.is_finite() {
            return Err(Fail::argument(format!(
                "currentCommunicationPoint {t} is not finite"
            )));
        }
        // Masters accumulate t in floating point (0.03000000000000002 for 0.03).
        let tol = step_tolerance(t);
        if (t - ctx.clock.time).abs() > tol {
            return Err(Fail::argument(format!(
                "currentCommunicationPoint {t} s does not continue the last step, which ended at {} s (to go back, restore an FMU state first)",
                ctx.clock.time
            )));
        }
        if let Some(stop) = ctx.clock.stop_time {
            if t + h > stop + tol {
                return Err(Fail::argument(format!(
                    "the step [{t}, {}] s passes the stop time {stop} s",
                    t + h
                )));
            }
        }
        ctx.clock.state = STEP_IN_PROGRESS;
        let r = m.do_step(ctx, t, h);
        ctx.clock.state = STEP_COMPLETE;
        match &r {
            Ok(()) => {}
            Err(f) if f.status == fmi2Status::fmi2Warning => {}
            Err(f) if f.status == fmi2Status::fmi2Discard => {
                // The model is as it was at t: that is the last time a step reached.
                ctx.clock.state = STEP_FAILED;
                ctx.clock.last_successful = ctx.clock.time;
                return r;
            }
            Err(_) => return r,
        }
        ctx.clock.time = t + h;
        ctx.clock.last_successful = t + h;
        r
    });
    if let Some(inst) = Instance::<M>::from_ptr(c) {
        inst.ctx.last_step = Some(status);
    }
    status
}

/// How far a communication point may stray from the clock by rounding: 1e-9 relative.
pub fn step_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// fmi2CancelStep: steps are synchronous, so there is never one to cancel.
pub unsafe fn fmi2CancelStep<M: Model>(c: fmi2Component) -> fmi2Status {
    call::<M>(c, "fmi2CancelStep", |_, _| Ok(()))
}

/// fmi2GetStatus: fmi2DoStepStatus gives the last fmi2DoStep's status (a step is never
/// pending, so that is its final one); other kinds have no status value.
pub unsafe fn fmi2GetStatus<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Status,
) -> fmi2Status {
    call::<M>(c, "fmi2GetStatus", |_, ctx| {
        if kind != fmi2DoStepStatus {
            return Err(Fail::discard(format!(
                "status kind {kind} has no fmi2Status value (only fmi2DoStepStatus)"
            )));
        }
        let last = ctx
            .last_step
            .ok_or_else(|| Fail::discard("fmi2DoStepStatus: no fmi2DoStep has been called yet"))?;
        *out(value, "value")? = last;
        Ok(())
    })
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime, the end of the last step that succeeded
/// (after an fmi2Discard, the time the instance stayed at).
pub unsafe fn fmi2GetRealStatus<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Real,
) -> fmi2Status {
    call::<M>(c, "fmi2GetRealStatus", |_, ctx| {
        if kind != fmi2LastSuccessfulTime {
            return Err(Fail::discard(format!(
                "status kind {kind} has no Real value (only fmi2LastSuccessfulTime)"
            )));
        }
        *out(value, "value")? = ctx.clock.last_successful;
        Ok(())
    })
}

/// fmi2GetIntegerStatus: there is no Integer status.
pub unsafe fn fmi2GetIntegerStatus<M: Model>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2Integer,
) -> fmi2Status {
    call::<M>(c, "fmi2GetIntegerStatus", |_, _| {
        Err(Fail::discard(format!(
            "status kind {kind} has no Integer value"
        )))
    })
}

/// fmi2GetBooleanStatus: fmi2Terminated is always false: a discarded step leaves an
/// instance that can go on, and the FMU never asks to end a run early.
pub unsafe fn fmi2GetBooleanStatus<M: Model>(
    c: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    call::<M>(c, "fmi2GetBooleanStatus", |_, _| {
        if kind != fmi2Terminated {
            return Err(Fail::discard(format!(
                "status kind {kind} has no Boolean value (only fmi2Terminated)"
            )));
        }
        *out(value, "value")? = fmi2False;
        Ok(())
    })
}

/// fmi2GetStringStatus: fmi2Discard, since no step is ever pending.
pub unsafe fn fmi2GetStringStatus<M: Model>(
    c: fmi2Component,
    kind: c_int,
    _value: *mut fmi2String,
) -> fmi2Status {
    call::<M>(c, "fmi2GetStringStatus", |_, _| {
        Err(Fail::discard(format!(
            "status kind {kind} is not available: fmi2DoStep never returns fmi2Pending"
        )))
    })
}
