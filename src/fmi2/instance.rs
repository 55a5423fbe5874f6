//! One FMU instance: its state machine, checks, logging, parameters, inputs, and the model
//! (DEM coupling or analytic level, by the `fidelity` parameter) it drives.

use std::ffi::{c_int, CStr, CString};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use nalgebra::{Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

use super::ctypes::*;
use super::log_bridge;
use super::state::{self, Snapshot};
use super::variables::{self as vars, Causality, Kind, Slot, Start, Variable};
use crate::coupling::{Outputs, Pose, Twist, TwistRate};
use crate::fidelity::{Level, Model};
use crate::scene::catalog::{self, SceneParams};

/// State bits, one per state of the FMI 2.0 co-simulation state machine.
pub mod bits {
    /// Before instantiation and after freeing.
    pub const START_AND_END: u32 = 1 << 0;
    /// After fmi2Instantiate or fmi2Reset.
    pub const INSTANTIATED: u32 = 1 << 1;
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    pub const INITIALIZATION_MODE: u32 = 1 << 2;
    /// Ready for the next fmi2DoStep.
    pub const STEP_COMPLETE: u32 = 1 << 3;
    /// Inside fmi2DoStep (steps are synchronous, so never seen from outside).
    pub const STEP_IN_PROGRESS: u32 = 1 << 4;
    /// A step failed.
    pub const STEP_FAILED: u32 = 1 << 5;
    /// A step was cancelled.
    pub const STEP_CANCELED: u32 = 1 << 6;
    /// After fmi2Terminate.
    pub const TERMINATED: u32 = 1 << 7;
    /// A call answered fmi2Error: only reading, fmi2SetFMUstate, fmi2Reset or freeing help.
    pub const ERROR: u32 = 1 << 8;
    /// A call answered fmi2Fatal: only freeing is left.
    pub const FATAL: u32 = 1 << 9;
}
use bits::*;

const AFTER_INIT: u32 = STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
const LIVE_STATES: u32 = INSTANTIATED | INITIALIZATION_MODE | AFTER_INIT | STEP_IN_PROGRESS;

/// The states in which each FMI function may be called, as the Reference-FMUs have them.
pub fn mask(func: &str) -> u32 {
    match func {
        "fmi2SetDebugLogging" | "fmi2Reset" => LIVE_STATES,
        "fmi2FreeInstance" => LIVE_STATES | FATAL,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => INSTANTIATED,
        "fmi2ExitInitializationMode" => INITIALIZATION_MODE,
        "fmi2Terminate" => STEP_COMPLETE | STEP_FAILED,
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => {
            INITIALIZATION_MODE | AFTER_INIT
        }
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => {
            INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE
        }
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => INSTANTIATED | INITIALIZATION_MODE | AFTER_INIT,
        "fmi2GetDirectionalDerivative" => INITIALIZATION_MODE | AFTER_INIT,
        "fmi2SetRealInputDerivatives" => INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE,
        "fmi2GetRealOutputDerivatives" => AFTER_INIT,
        "fmi2DoStep" => STEP_COMPLETE,
        "fmi2CancelStep" => STEP_IN_PROGRESS,
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => {
            STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED | ERROR
        }
        _ => 0,
    }
}

/// Name of a state bit, for messages.
pub fn state_name(s: u32) -> &'static str {
    match s {
        START_AND_END => "StartAndEnd",
        INSTANTIATED => "Instantiated",
        INITIALIZATION_MODE => "InitializationMode",
        STEP_COMPLETE => "StepComplete",
        STEP_IN_PROGRESS => "StepInProgress",
        STEP_FAILED => "StepFailed",
        STEP_CANCELED => "StepCanceled",
        TERMINATED => "Terminated",
        ERROR => "Error",
        FATAL => "Fatal",
        _ => "unknown",
    }
}

/// Why a call did not succeed.
#[derive(Debug, Clone)]
pub struct Fail {
    /// Status to answer.
    pub status: fmi2Status,
    /// What went wrong, naming the variable or argument.
    pub msg: String,
    /// True when the call changed nothing (an illegal call sequence, a status that is not
    /// available): the instance keeps its state.
    pub harmless: bool,
}

impl Fail {
    /// An error: the instance goes to the Error state.
    pub fn error(msg: impl Into<String>) -> Self {
        Self {
            status: fmi2Status::fmi2Error,
            msg: msg.into(),
            harmless: false,
        }
    }
    /// An error that changed nothing.
    pub fn refused(msg: impl Into<String>) -> Self {
        Self {
            harmless: true,
            ..Self::error(msg)
        }
    }
    /// fmi2Discard: the call could not answer, the instance is intact.
    pub fn discard(msg: impl Into<String>) -> Self {
        Self {
            status: fmi2Status::fmi2Discard,
            msg: msg.into(),
            harmless: true,
        }
    }
}

/// Result of an instance method.
pub type Res<T = ()> = Result<T, Fail>;

/// The parameters of an instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Scene name.
    pub scene: String,
    /// Fidelity item value.
    pub fidelity: i32,
    /// Terrain slope, deg.
    pub slope: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
    /// Random seed.
    pub seed: i32,
    /// Worker threads (0: all cores).
    pub threads: i32,
}

impl Default for Params {
    fn default() -> Self {
        let mut p = Self {
            scene: String::new(),
            fidelity: 0,
            slope: 0.0,
            gravity: 0.0,
            seed: 0,
            threads: 0,
        };
        // The start values come from the one table, so they cannot drift from the XML.
        for v in vars::VARIABLES {
            match (v.slot, v.start) {
                (Slot::Scene, Start::String(s)) => p.scene = s.into(),
                (Slot::Fidelity, Start::Integer(i)) => p.fidelity = i,
                (Slot::Slope, Start::Real(x)) => p.slope = x,
                (Slot::Gravity, Start::Real(x)) => p.gravity = x,
                (Slot::Seed, Start::Integer(i)) => p.seed = i,
                (Slot::Threads, Start::Integer(i)) => p.threads = i,
                _ => {}
            }
        }
        p
    }
}

fn start_inputs() -> [f64; 13] {
    let mut x = [0.0; 13];
    for v in vars::VARIABLES {
        if let (Slot::Input(i), Start::Real(s)) = (v.slot, v.start) {
            x[i] = s;
        }
    }
    x
}

/// A rayon pool whose worker threads are joined when it is dropped, so that nothing of the
/// instance outlives fmi2FreeInstance (fmpy unloads the library right after).
pub struct JoinedPool {
    pool: Option<Arc<rayon::ThreadPool>>,
    handles: Arc<Mutex<Vec<JoinHandle<()>>>>,
    /// Threads asked for (0: all cores).
    pub threads: usize,
}

impl JoinedPool {
    /// A pool of `threads` workers (0: all cores), named touchdown-N, whose `log` records
    /// go to instance `log_id`'s queue.
    pub fn new(threads: usize, log_id: u64) -> Result<Self, String> {
        let handles: Arc<Mutex<Vec<JoinHandle<()>>>> = Default::default();
        let h = handles.clone();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("touchdown-{i}"))
            .spawn_handler(move |t| {
                let mut b = std::thread::Builder::new();
                if let Some(name) = t.name() {
                    b = b.name(name.to_owned());
                }
                if let Some(size) = t.stack_size() {
                    b = b.stack_size(size);
                }
                h.lock().unwrap().push(b.spawn(move || {
                    log_bridge::serve_forever(log_id);
                    t.run()
                })?);
                Ok(())
            })
            .build()
            .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
        Ok(Self {
            pool: Some(Arc::new(pool)),
            handles,
            threads,
        })
    }

    /// The pool, for the world to run on.
    pub fn arc(&self) -> Arc<rayon::ThreadPool> {
        self.pool.clone().expect("pool is live until dropped")
    }
}

impl Drop for JoinedPool {
    fn drop(&mut self) {
        if let Some(p) = self.pool.take() {
            // Joining while a world still holds the pool would wait forever; the instance
            // drops its coupling first, so this only guards against a future mistake.
            if let Ok(p) = Arc::try_unwrap(p) {
                drop(p);
                for h in self.handles.lock().unwrap().drain(..) {
                    let _ = h.join();
                }
            }
        }
    }
}

/// Marks a live instance, to refuse a pointer that is not one (or was freed).
const LIVE: u64 = 0x5444_494e_5354_414e;

const CATEGORY_NAMES: [&CStr; 4] = [
    c"logEvents",
    c"logStatusWarning",
    c"logStatusError",
    c"logDem",
];

/// An FMU instance.
#[repr(C)]
pub struct Instance {
    live: u64,
    /// This instance's queue of `log` records (see `log_bridge`).
    pub log_id: u64,
    name: CString,
    callbacks: fmi2CallbackFunctions,
    logging_on: bool,
    categories: [bool; 4],
    /// Current state bit.
    pub state: u32,
    resources: Option<PathBuf>,
    p: Params,
    scene_c: CString,
    inputs: [f64; 13],
    rates: [f64; 13],
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    last_successful: f64,
    model: Option<Model>,
    built_for: Option<Params>,
    // Declared last so it drops after the coupling (see JoinedPool's Drop).
    pool: Option<JoinedPool>,
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.live = 0;
        self.model = None;
        self.pool = None;
    }
}

/// Parses `resourceLocation`: `file:///abs`, `file://localhost/abs` or `file:/abs`, with
/// percent-escapes decoded.
pub fn resource_path(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if r.starts_with('/') {
            r
        } else if let Some(r) = r.strip_prefix("localhost") {
            r
        } else {
            return Err(format!(
                "resourceLocation '{uri}' names a remote host; only local file URIs are supported"
            ));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else {
        return Err(format!(
            "resourceLocation '{uri}' is not a file URI (file:///...)"
        ));
    };
    if !rest.starts_with('/') {
        return Err(format!(
            "resourceLocation '{uri}' is not an absolute file URI"
        ));
    }
    let b = rest.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("resourceLocation '{uri}' has a bad percent-escape"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(out)))
}

impl Instance {
    /// A new instance in the Instantiated state; refuses a wrong GUID, a non-co-simulation
    /// type or a resource location that is not a file URI.
    pub fn new(
        name: &str,
        fmu_type: c_int,
        guid: &str,
        resource_location: Option<&str>,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
    ) -> Result<Box<Self>, String> {
        if name.is_empty() {
            return Err("instanceName is empty".into());
        }
        if fmu_type != fmi2CoSimulation {
            return Err(format!(
                "fmuType {fmu_type}: this FMU implements co-simulation (fmi2CoSimulation = 1) only"
            ));
        }
        if guid != vars::guid() {
            return Err(format!(
                "fmuGUID {guid} does not match this binary's {}: the modelDescription.xml belongs to another build",
                vars::guid()
            ));
        }
        let resources = match resource_location {
            None | Some("") => None,
            Some(uri) => Some(resource_path(uri)?),
        };
        let p = Self::start_params(resources.as_deref())?;
        Ok(Box::new(Self {
            live: LIVE,
            log_id: log_bridge::new_id(),
            name: CString::new(name).map_err(|_| "instanceName contains NUL")?,
            callbacks,
            logging_on,
            categories: [logging_on; 4],
            state: INSTANTIATED,
            resources,
            scene_c: CString::new(p.scene.clone()).unwrap(),
            p,
            inputs: start_inputs(),
            rates: [0.0; 13],
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            last_successful: 0.0,
            model: None,
            built_for: None,
            pool: None,
        }))
    }

    /// The instance behind an fmi2Component, or None for null or a pointer that is not a
    /// live instance.
    ///
    /// # Safety
    /// `c` must be null or a pointer returned by `fmi2Instantiate`.
    pub unsafe fn from_ptr<'a>(c: fmi2Component) -> Option<&'a mut Instance> {
        let i = (c as *mut Instance).as_mut()?;
        (i.live == LIVE).then_some(i)
    }

    /// Logs through the importer's logger: errors always, anything else only when its
    /// category is on. The message goes as the argument of a "%s" format, never as the format.
    pub fn log(&self, status: fmi2Status, category: usize, msg: &str) {
        let always = status >= fmi2Status::fmi2Error;
        if !(always || self.categories[category]) {
            return;
        }
        if let Some(logger) = self.callbacks.logger {
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the importer gave us this logger for this environment; the strings
            // live until it returns.
            unsafe {
                logger(
                    self.callbacks.componentEnvironment,
                    self.name.as_ptr(),
                    status as c_int,
                    CATEGORY_NAMES[category].as_ptr(),
                    c"%s".as_ptr(),
                    m.as_ptr(),
                );
            }
        }
    }

    /// Hands the engine's `log` records queued during `func` to the importer's logger:
    /// warnings under logStatusWarning, the rest under logEvents.
    pub fn forward_engine_log(&self, func: &str) {
        for (level, text) in log_bridge::take(self.log_id) {
            let (status, cat) = if level <= log::Level::Warn {
                (fmi2Status::fmi2Warning, vars::LOG_WARNING)
            } else {
                (fmi2Status::fmi2OK, vars::LOG_EVENTS)
            };
            self.log(status, cat, &format!("{func}: {text}"));
        }
    }

    /// Logs a failure of `func` and moves the state as FMI wants; returns the status.
    pub fn fail(&mut self, func: &str, f: Fail) -> fmi2Status {
        let cat = if f.status >= fmi2Status::fmi2Error {
            vars::LOG_ERROR
        } else {
            vars::LOG_WARNING
        };
        self.log(f.status, cat, &format!("{func}: {}", f.msg));
        if !f.harmless {
            match f.status {
                fmi2Status::fmi2Error => self.state = ERROR,
                fmi2Status::fmi2Fatal => self.state = FATAL,
                _ => {}
            }
        }
        f.status
    }

    /// Checks that `func` may be called in the current state.
    pub fn check(&self, func: &str) -> Res {
        if mask(func) & self.state != 0 {
            return Ok(());
        }
        let why = if func == "fmi2CancelStep" {
            "no step is in progress: fmi2DoStep runs to completion before it returns".to_string()
        } else {
            format!(
                "illegal call sequence: not allowed in state {}",
                state_name(self.state)
            )
        };
        Err(Fail::refused(why))
    }

    fn event(&self, msg: &str) {
        self.log(fmi2Status::fmi2OK, vars::LOG_EVENTS, msg);
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Res {
        let mut idx = Vec::new();
        for c in categories {
            let k = vars::LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == c)
                .ok_or_else(|| {
                    let known: Vec<_> = vars::LOG_CATEGORIES.iter().map(|(n, _)| *n).collect();
                    Fail::refused(format!(
                        "unknown log category '{c}' (known: {})",
                        known.join(", ")
                    ))
                })?;
            idx.push(k);
        }
        self.logging_on = on;
        if idx.is_empty() {
            self.categories = [on; 4];
        } else {
            for k in idx {
                self.categories[k] = on;
            }
        }
        Ok(())
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Res {
        if !start.is_finite() {
            return Err(Fail::error(format!("startTime {start} is not finite")));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(Fail::error(format!(
                    "stopTime {s} must be finite and not before startTime {start}"
                )));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        self.last_successful = start;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Res {
        self.state = INITIALIZATION_MODE;
        Ok(())
    }

    /// fmi2ExitInitializationMode: builds the scene (if a read during initialization has
    /// not already) and makes the instance ready to step.
    pub fn exit_initialization_mode(&mut self) -> Res {
        self.ensure_built()?;
        self.time = self.start_time;
        self.last_successful = self.start_time;
        self.state = STEP_COMPLETE;
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Res {
        self.state = TERMINATED;
        Ok(())
    }

    /// The parameters' start values: the variable table's, with the `scene` a packaged FMU
    /// names in resources/default_scene.txt (the packager writes it where the FMU's
    /// modelDescription.xml gives another scene, as the cross-check layout does).
    fn start_params(resources: Option<&std::path::Path>) -> Result<Params, String> {
        let mut p = Params::default();
        if let Some(r) = resources {
            if let Ok(text) = std::fs::read_to_string(r.join("default_scene.txt")) {
                let scene = text.trim();
                if !vars::SCENES.contains(&scene) {
                    return Err(format!(
                        "resources/default_scene.txt names '{scene}', which is not a built-in scene"
                    ));
                }
                p.scene = scene.to_string();
            }
        }
        Ok(p)
    }

    /// fmi2Reset: back to the just-instantiated state (the logging settings and the thread
    /// pool are kept; the scene is built again at initialization).
    pub fn reset(&mut self) -> Res {
        self.model = None;
        self.built_for = None;
        self.p = Self::start_params(self.resources.as_deref()).map_err(Fail::error)?;
        self.scene_c = CString::new(self.p.scene.clone()).unwrap();
        self.inputs = start_inputs();
        self.rates = [0.0; 13];
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.last_successful = 0.0;
        self.state = INSTANTIATED;
        self.event("fmi2Reset: back to the instantiated state");
        Ok(())
    }

    fn scene_params(&self) -> Res<SceneParams> {
        catalog::scene(&self.p.scene).map_err(|e| Fail::error(scene_error(&self.p.scene, e)))?;
        check_fidelity(self.p.fidelity).map_err(Fail::error)?;
        Ok(SceneParams {
            seed: self.p.seed as u64,
            slope_deg: self.p.slope,
            gravity: self.p.gravity,
        })
    }

    fn ensure_built(&mut self) -> Res {
        if self.model.is_some() && self.built_for.as_ref() == Some(&self.p) {
            return Ok(());
        }
        let params = self.scene_params()?;
        let level = level_of(self.p.fidelity).map_err(Fail::error)?;
        self.model = None;
        let threads = self.p.threads as usize;
        if self.pool.as_ref().map(|p| p.threads) != Some(threads) {
            self.pool = None;
            self.pool = Some(JoinedPool::new(threads, self.log_id).map_err(Fail::error)?);
        }
        let pool = self.pool.as_ref().unwrap().arc();
        let dir = self.resources.as_ref().map(|r| r.join("beds"));
        let t0 = Instant::now();
        if level == Level::Fine {
            self.event(&format!(
                "scene '{}' at fidelity 'fine': the study's graded bed is settled once per \
                 process, tens of minutes for the 0.1 m footprint, unless resources/beds \
                 holds it (a bed file `touchdown land --fidelity fine` writes)",
                self.p.scene
            ));
        }
        if level != Level::Fine && level != Level::Analytic && catalog::is_file(&self.p.scene) {
            self.event(&format!(
                "scene file '{}': the FMU ships the built-in scenes' beds only, so a bed this \
                 file names or lays out is settled once per process (seconds for the tiny \
                 beds, minutes for large ones) unless resources/beds holds it",
                self.p.scene
            ));
        }
        // Settling runs rayon loops: inside our pool, never rayon's global one, whose threads
        // would outlive the library.
        let m = Model::build(level, &self.p.scene, &params, dir.as_deref(), Some(pool))
            .map_err(|e| Fail::error(format!("scene '{}' ({level}): {e}", self.p.scene)))?;
        self.event(&format!(
            "scene '{}' at fidelity '{level}' ready in {:.2} s: {} particles, inner step {:.3e} s, {} worker threads",
            self.p.scene,
            t0.elapsed().as_secs_f64(),
            m.particles(),
            m.nominal_dt(),
            self.pool.as_ref().unwrap().arc().current_num_threads()
        ));
        self.model = Some(m);
        self.built_for = Some(self.p.clone());
        Ok(())
    }

    fn outputs(&mut self) -> Res<Outputs> {
        if self.state == INITIALIZATION_MODE {
            self.ensure_built()?;
        }
        Ok(self.model.as_ref().map(|c| c.outputs()).unwrap_or_default())
    }

    fn lookup(vr: u32, want: &[Kind]) -> Res<&'static Variable> {
        let v =
            vars::find(vr).ok_or_else(|| Fail::error(format!("unknown value reference {vr}")))?;
        if !want.contains(&v.kind) {
            let article = if want[0] == Kind::Integer { "an" } else { "a" };
            return Err(Fail::error(format!(
                "value reference {vr} is the {} '{}', not {article} {}",
                v.kind.name(),
                v.name,
                want[0].name()
            )));
        }
        Ok(v)
    }

    fn settable(&self, v: &Variable) -> Res {
        match v.causality {
            Causality::Output => Err(Fail::error(format!(
                "'{}' is an output and cannot be set",
                v.name
            ))),
            Causality::Parameter
                if self.state & (INSTANTIATED | INITIALIZATION_MODE) == 0 =>
            {
                Err(Fail::error(format!(
                    "parameter '{}' is fixed: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                    v.name
                )))
            }
            _ => Ok(()),
        }
    }

    fn in_range(v: &Variable, x: f64) -> Res {
        let lo = v.min.unwrap_or(f64::NEG_INFINITY);
        let hi = v.max.unwrap_or(f64::INFINITY);
        if x < lo || x > hi {
            return Err(Fail::error(format!(
                "{} = {x}{} is out of its range [{}, {}]",
                v.name,
                v.unit.map(|u| format!(" {u}")).unwrap_or_default(),
                lo,
                hi
            )));
        }
        Ok(())
    }

    /// fmi2GetReal.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Res {
        let mut outs = None;
        for (k, &vr) in vrs.iter().enumerate() {
            let v = Self::lookup(vr, &[Kind::Real])?;
            out[k] = match v.slot {
                Slot::Input(i) => self.inputs[i],
                Slot::RealOutput(i) => {
                    if outs.is_none() {
                        outs = Some(self.outputs()?);
                    }
                    vars::real_outputs(outs.as_ref().unwrap())[i]
                }
                Slot::Slope => self.p.slope,
                Slot::Gravity => self.p.gravity,
                _ => unreachable!("the table gives Real slots only to Reals"),
            };
        }
        Ok(())
    }

    /// fmi2GetInteger (Integers and Enumerations).
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Res {
        let mut outs = None;
        for (k, &vr) in vrs.iter().enumerate() {
            let v = Self::lookup(vr, &[Kind::Integer, Kind::Enumeration])?;
            out[k] = match v.slot {
                Slot::IntegerOutput(i) => {
                    if outs.is_none() {
                        outs = Some(self.outputs()?);
                    }
                    vars::integer_outputs(outs.as_ref().unwrap())[i]
                }
                Slot::Fidelity => self.p.fidelity,
                Slot::Seed => self.p.seed,
                Slot::Threads => self.p.threads,
                _ => unreachable!("the table gives Integer slots only to Integers"),
            };
        }
        Ok(())
    }

    /// fmi2GetBoolean (and fmi2SetBoolean): the FMU has no Boolean variable, so any
    /// reference is an error.
    pub fn no_booleans(&self, vrs: &[u32]) -> Res {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => Err(match vars::find(vr) {
                None => Fail::error(format!("unknown value reference {vr}")),
                Some(v) => Fail::error(format!(
                    "value reference {vr} is the {} '{}', not a Boolean (this FMU has none)",
                    v.kind.name(),
                    v.name
                )),
            }),
        }
    }

    /// fmi2GetString: pointers into strings the instance keeps until the value changes.
    pub fn get_string(&mut self, vrs: &[u32], out: &mut [fmi2String]) -> Res {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = Self::lookup(vr, &[Kind::String])?;
            out[k] = match v.slot {
                Slot::Scene => self.scene_c.as_ptr(),
                _ => unreachable!("the table gives String slots only to Strings"),
            };
        }
        Ok(())
    }

    /// fmi2SetReal: checks every value first, then sets them all (or none).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        let mut todo = Vec::with_capacity(vrs.len());
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::lookup(vr, &[Kind::Real])?;
            self.settable(v)?;
            if !x.is_finite() {
                return Err(Fail::error(format!("{} = {x} is not finite", v.name)));
            }
            Self::in_range(v, x)?;
            todo.push((v.slot, x));
        }
        for (slot, x) in todo {
            match slot {
                Slot::Input(i) => self.inputs[i] = x,
                Slot::Slope => self.p.slope = x,
                Slot::Gravity => self.p.gravity = x,
                _ => unreachable!(),
            }
        }
        Ok(())
    }

    /// fmi2SetInteger (Integers and Enumerations), all or none.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Res {
        let mut todo = Vec::with_capacity(vrs.len());
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::lookup(vr, &[Kind::Integer, Kind::Enumeration])?;
            self.settable(v)?;
            if v.slot == Slot::Fidelity {
                check_fidelity(x).map_err(Fail::error)?;
            }
            Self::in_range(v, x as f64)?;
            todo.push((v.slot, x));
        }
        for (slot, x) in todo {
            match slot {
                Slot::Fidelity => self.p.fidelity = x,
                Slot::Seed => self.p.seed = x,
                Slot::Threads => self.p.threads = x,
                _ => unreachable!(),
            }
        }
        Ok(())
    }

    /// fmi2SetString: copies at once.
    pub fn set_string(&mut self, vrs: &[u32], values: &[Option<String>]) -> Res {
        let mut todo = Vec::with_capacity(vrs.len());
        for (&vr, x) in vrs.iter().zip(values) {
            let v = Self::lookup(vr, &[Kind::String])?;
            self.settable(v)?;
            let x = x
                .as_ref()
                .ok_or_else(|| Fail::error(format!("{}: null string (or not UTF-8)", v.name)))?;
            if v.slot == Slot::Scene {
                // A scene file is read (and checked) now, so a bad one fails at the call
                // that names it; it is read again when the scene is built.
                catalog::scene(x).map_err(|e| Fail::error(scene_error(x, e)))?;
            }
            todo.push((v.slot, x.clone()));
        }
        for (slot, x) in todo {
            if slot == Slot::Scene {
                self.scene_c =
                    CString::new(x.clone()).map_err(|_| Fail::error("scene contains NUL"))?;
                self.p.scene = x;
            }
        }
        Ok(())
    }

    /// fmi2SetRealInputDerivatives: first derivatives of the velocity inputs make the twist
    /// change linearly over the next step; those of the pose inputs are accepted and unused,
    /// since within a step the pose follows the velocity inputs.
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Res {
        let mut todo = Vec::with_capacity(vrs.len());
        for ((&vr, &order), &x) in vrs.iter().zip(orders).zip(values) {
            let v = Self::lookup(vr, &[Kind::Real])?;
            let Slot::Input(i) = v.slot else {
                return Err(Fail::error(format!(
                    "'{}' is not an input: only inputs have derivatives",
                    v.name
                )));
            };
            if order != 1 {
                return Err(Fail::error(format!(
                    "derivative order {order} of '{}': only first derivatives are interpolated",
                    v.name
                )));
            }
            if !x.is_finite() {
                return Err(Fail::error(format!(
                    "derivative of {} = {x} is not finite",
                    v.name
                )));
            }
            todo.push((i, x));
        }
        for (i, x) in todo {
            self.rates[i] = x;
        }
        Ok(())
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> Res {
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::error(format!(
                "communicationStepSize {h} s must be positive and finite"
            )));
        }
        if !t.is_finite() {
            return Err(Fail::error(format!(
                "currentCommunicationPoint {t} is not finite"
            )));
        }
        // Masters accumulate t in floating point (0.03000000000000002 for 0.03).
        let tol = 1e-9 * t.abs().max(1.0);
        if (t - self.time).abs() > tol {
            return Err(Fail::error(format!(
                "currentCommunicationPoint {t} s does not continue the last step, which ended at {} s (to go back, restore an FMU state first)",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(Fail::error(format!(
                    "the step [{t}, {}] s passes the stop time {stop} s",
                    t + h
                )));
            }
        }
        let x = &self.inputs;
        // An SSP master (fmpy 0.3.32's) sets every input from its connector, all 0.0, before
        // the first step and exchanges values only after it: thirteen exact zeros at the
        // first communication point are no pose but "nothing arrived yet". That step holds
        // the lander at rest at its start pose and answers fmi2Warning; any other
        // non-unit quaternion stays an error.
        let unset = x.iter().all(|&v| v == 0.0) && (t - self.start_time).abs() <= tol;
        let q = Quaternion::new(x[3], x[4], x[5], x[6]);
        let len = q.norm();
        if !unset && (len.is_nan() || (len - 1.0).abs() > 1e-3) {
            return Err(Fail::error(format!(
                "lander.rot = ({}, {}, {}, {}) has length {len}, not 1: the orientation must be a unit quaternion (w = 1 for none)",
                x[3], x[4], x[5], x[6]
            )));
        }
        let pose = Pose {
            pos: [x[0], x[1], x[2]],
            rot: UnitQuaternion::from_quaternion(q),
        };
        let twist = Twist {
            vel: [x[7], x[8], x[9]],
            omega: [x[10], x[11], x[12]],
        };
        let r = &self.rates;
        let rate = TwistRate {
            acc: [r[7], r[8], r[9]],
            alpha: [r[10], r[11], r[12]],
        };
        let c = self
            .model
            .as_mut()
            .ok_or_else(|| Fail::error("the scene is not built (internal error)"))?;
        self.state = STEP_IN_PROGRESS;
        let t0 = Instant::now();
        let res = if unset {
            c.hold_at_start(t, h)
        } else {
            c.do_step(t, h, &pose, &twist, Some(&rate))
        };
        self.state = STEP_COMPLETE;
        let o = res.map_err(|e| Fail::error(format!("step at t = {t} s: {e}")))?;
        self.rates = [0.0; 13];
        self.time = t + h;
        self.last_successful = t + h;
        if self.categories[vars::LOG_DEM] {
            self.log(
                fmi2Status::fmi2OK,
                vars::LOG_DEM,
                &format!(
                    "t = {:.6} s: {} DEM steps in {:.3} ms, force ({:.4e}, {:.4e}, {:.4e}) N, sinkage {:.3e} m, energy residual {:.3e} J",
                    t + h,
                    o.substeps,
                    t0.elapsed().as_secs_f64() * 1e3,
                    o.force[0],
                    o.force[1],
                    o.force[2],
                    o.sinkage,
                    o.residual
                ),
            );
        }
        if unset {
            return Err(Fail {
                status: fmi2Status::fmi2Warning,
                msg: format!("all inputs are 0 at the first communication point t = {t} s (lander.rot = 0 is no orientation: inputs not exchanged yet?); the lander was held at rest at its start pose for this step"),
                harmless: true,
            });
        }
        Ok(())
    }

    /// fmi2GetRealStatus.
    pub fn real_status(&self, kind: c_int) -> Res<f64> {
        if kind == fmi2LastSuccessfulTime {
            Ok(self.last_successful)
        } else {
            Err(Fail::discard(format!(
                "status kind {kind} has no Real value (only fmi2LastSuccessfulTime)"
            )))
        }
    }

    /// fmi2GetBooleanStatus: the FMU never asks to end the simulation early.
    pub fn boolean_status(&self, kind: c_int) -> Res<bool> {
        if kind == fmi2Terminated {
            Ok(false)
        } else {
            Err(Fail::discard(format!(
                "status kind {kind} has no Boolean value (only fmi2Terminated)"
            )))
        }
    }

    /// Panics on a worker thread of the instance's pool (for the panic test).
    #[doc(hidden)]
    pub fn panic_in_pool(&self) {
        if let Some(p) = &self.pool {
            p.arc().install(|| {
                use rayon::prelude::*;
                (0..64).into_par_iter().for_each(|k| {
                    if k == 63 {
                        panic!("deliberate test panic on a worker");
                    }
                })
            });
        }
    }

    /// The complete state as bytes.
    pub fn snapshot(&self) -> Vec<u8> {
        state::encode(&Snapshot {
            guid: vars::guid().into(),
            state: self.state,
            params: self.p.clone(),
            built_for: self.built_for.clone(),
            inputs: self.inputs,
            rates: self.rates,
            start_time: self.start_time,
            stop_time: self.stop_time,
            time: self.time,
            last_successful: self.last_successful,
            model: self.model.as_ref().map(|c| c.save()),
        })
    }

    /// Restores a state from bytes written by [`Instance::snapshot`] (this instance's or
    /// another's); nothing changes when they are refused.
    pub fn restore(&mut self, bytes: &[u8]) -> Res {
        let s = state::decode(bytes, vars::guid()).map_err(Fail::error)?;
        if s.state & (FATAL | START_AND_END) != 0 || s.state.count_ones() != 1 {
            return Err(Fail::error(format!(
                "FMU state holds the invalid instance state {:#x}",
                s.state
            )));
        }
        // A state carries one level's model: refuse one of another level than this
        // instance's `fidelity`, rather than switch the level behind the master's back.
        let level = level_of(s.params.fidelity).map_err(Fail::error)?;
        if s.params.fidelity != self.p.fidelity {
            let mine = Level::from_value(self.p.fidelity)
                .map(|l| l.name())
                .unwrap_or("unknown");
            return Err(Fail::error(format!(
                "FMU state was saved at fidelity '{level}' ({}), but this instance is set to '{mine}' ({}): a state holds one level's model; set fidelity = {} (before initialization) to restore it",
                s.params.fidelity, self.p.fidelity, s.params.fidelity
            )));
        }
        let mut model = match &s.model {
            Some(b) => {
                Some(Model::restore(b, level).map_err(|e| Fail::error(format!("FMU state: {e}")))?)
            }
            None => None,
        };
        if let Some(c) = model.as_mut() {
            if self.pool.is_none() {
                self.pool = Some(
                    JoinedPool::new(s.params.threads as usize, self.log_id).map_err(Fail::error)?,
                );
            }
            c.set_pool(Some(self.pool.as_ref().unwrap().arc()));
        }
        self.model = model;
        self.scene_c =
            CString::new(s.params.scene.clone()).map_err(|_| Fail::error("scene contains NUL"))?;
        self.p = s.params;
        self.built_for = s.built_for;
        self.inputs = s.inputs;
        self.rates = s.rates;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.time = s.time;
        self.last_successful = s.last_successful;
        self.state = s.state;
        Ok(())
    }
}

fn scene_error(name: &str, e: crate::engine::EngineError) -> String {
    match e {
        crate::engine::EngineError::InvalidParameter(m) if catalog::is_file(name) => m,
        _ => format!(
            "unknown scene '{name}': the built-in scenes are {}, or give a scene file's path \
             (ending in .toml; relative paths start from the importer's working directory)",
            vars::SCENES.join(", ")
        ),
    }
}

fn check_fidelity(x: i32) -> Result<(), String> {
    if !vars::FIDELITY_ITEMS.iter().any(|(_, v, _)| *v == x) {
        let items: Vec<_> = vars::FIDELITY_ITEMS
            .iter()
            .map(|(n, v, _)| format!("{v} {n}"))
            .collect();
        return Err(format!(
            "fidelity = {x} is not an item of Fidelity ({})",
            items.join(", ")
        ));
    }
    Ok(())
}

/// The level of a `fidelity` value that this build runs.
fn level_of(x: i32) -> Result<Level, String> {
    check_fidelity(x)?;
    Level::from_value(x).ok_or_else(|| format!("fidelity = {x} has no level (internal error)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris() {
        assert_eq!(
            resource_path("file:///a/b%20c/").unwrap(),
            PathBuf::from("/a/b c/")
        );
        assert_eq!(resource_path("file:/a/b").unwrap(), PathBuf::from("/a/b"));
        assert_eq!(
            resource_path("file://localhost/a").unwrap(),
            PathBuf::from("/a")
        );
        assert!(resource_path("http://x/a")
            .unwrap_err()
            .contains("not a file URI"));
        assert!(resource_path("file://host/a")
            .unwrap_err()
            .contains("remote host"));
        assert!(resource_path("file:///a%2")
            .unwrap_err()
            .contains("percent"));
    }

    #[test]
    fn fidelity_messages_name_the_level() {
        assert!(check_fidelity(9).unwrap_err().contains("not an item"));
        assert!(
            check_fidelity(1).is_ok() && check_fidelity(2).is_ok() && check_fidelity(3).is_ok()
        );
        // The FMU's items are the ladder's levels, value for value.
        for (name, v, _) in vars::FIDELITY_ITEMS {
            assert_eq!(Level::from_value(*v).map(|l| l.name()), Some(*name));
        }
    }

    #[test]
    fn every_fmi_function_has_a_mask() {
        for f in super::super::exports::INSTANCE_FUNCTIONS {
            assert_ne!(mask(f), 0, "{f} has no state mask");
        }
    }
}
