//! One LanderBody instance: the FMI 2.0 co-simulation state machine, argument checks, logging, FMU states, and the rigid body it steps.

use std::ffi::{c_int, CStr, CString};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::body::Body;
use crate::ctypes::*;
use crate::state;
use crate::variables::{self as vars, Causality, Slot, Variable, N_INPUTS, N_PARAMS};

/// State bits, one per state of the FMI 2.0 co-simulation state machine that an importer
/// can observe (steps are synchronous: StepInProgress, StepFailed and StepCanceled never
/// are).
pub mod bits {
    /// After fmi2Instantiate or fmi2Reset.
    pub const INSTANTIATED: u32 = 1 << 1;
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    pub const INITIALIZATION_MODE: u32 = 1 << 2;
    /// Ready for the next fmi2DoStep.
    pub const STEP_COMPLETE: u32 = 1 << 3;
    /// After fmi2Terminate.
    pub const TERMINATED: u32 = 1 << 7;
    /// A call answered fmi2Error: reading, fmi2SetFMUstate, fmi2Reset or freeing help.
    pub const ERROR: u32 = 1 << 8;
    /// A call answered fmi2Fatal: only freeing is left.
    pub const FATAL: u32 = 1 << 9;
}
use bits::*;

const AFTER_INIT: u32 = STEP_COMPLETE | TERMINATED | ERROR;
const LIVE_STATES: u32 = INSTANTIATED | INITIALIZATION_MODE | AFTER_INIT;

/// The states in which each FMI function may be called (FMI 2.0, section 4.2.4).
pub fn mask(func: &str) -> u32 {
    match func {
        "fmi2SetDebugLogging" | "fmi2Reset" => LIVE_STATES,
        "fmi2FreeInstance" => LIVE_STATES | FATAL,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => INSTANTIATED,
        "fmi2ExitInitializationMode" => INITIALIZATION_MODE,
        "fmi2Terminate" => STEP_COMPLETE,
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetString"
        | "fmi2GetDirectionalDerivative" => INITIALIZATION_MODE | AFTER_INIT,
        "fmi2SetReal"
        | "fmi2SetInteger"
        | "fmi2SetBoolean"
        | "fmi2SetString"
        | "fmi2SetRealInputDerivatives" => INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE,
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => LIVE_STATES,
        "fmi2GetRealOutputDerivatives" => AFTER_INIT,
        "fmi2DoStep" => STEP_COMPLETE,
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => AFTER_INIT,
        // Only in StepInProgress, which a synchronous step never leaves visible.
        "fmi2CancelStep" => 0,
        _ => 0,
    }
}

/// Name of a state bit, for messages.
pub fn state_name(s: u32) -> &'static str {
    match s {
        INSTANTIATED => "Instantiated",
        INITIALIZATION_MODE => "InitializationMode",
        STEP_COMPLETE => "StepComplete",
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
    /// True when the call changed nothing (an illegal call sequence, a refused argument
    /// that was checked before anything was touched): the instance keeps its state.
    pub harmless: bool,
}

impl Fail {
    /// An error that moves the instance to the Error state.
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

/// Marks a live instance, to refuse a pointer that is not one (or was freed).
const LIVE: u64 = 0x4c42_494e_5354_414e;

const CATEGORY_NAMES: [&CStr; 3] = [c"logEvents", c"logStatusWarning", c"logStatusError"];

/// Values an FMU state holds: parameters, inputs, the body (pos 3, rot 4, vel 3, omega 3)
/// and start time, stop time (flag, value), time.
const N_STATE: usize = N_PARAMS + N_INPUTS + 13 + 4;

/// A LanderBody instance.
#[repr(C)]
pub struct Instance {
    live: u64,
    name: CString,
    callbacks: fmi2CallbackFunctions,
    categories: [bool; 3],
    /// Current state bit.
    pub state: u32,
    params: [f64; N_PARAMS],
    inputs: [f64; N_INPUTS],
    body: Body,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
}

impl Drop for Instance {
    fn drop(&mut self) {
        self.live = 0;
    }
}

fn v3(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[0], x[1], x[2])
}

impl Instance {
    /// A new instance in the Instantiated state; refuses a wrong GUID or a
    /// non-co-simulation type. The resource location is not needed and not read.
    pub fn new(
        name: &str,
        fmu_type: c_int,
        guid: &str,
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
        let params = vars::start_params();
        Ok(Box::new(Self {
            live: LIVE,
            name: CString::new(name).map_err(|_| "instanceName contains NUL")?,
            callbacks,
            categories: [logging_on; 3],
            state: INSTANTIATED,
            params,
            inputs: [0.0; N_INPUTS],
            body: initial_body(&params).expect("the table's start values are a valid body"),
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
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

    /// Logs through the importer's logger: errors always, anything else when its category
    /// is on. The message goes as the argument of a "%s" format, never as the format.
    pub fn log(&self, status: fmi2Status, category: usize, msg: &str) {
        if !(status >= fmi2Status::fmi2Error || self.categories[category]) {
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
        Err(Fail::refused(if func == "fmi2CancelStep" {
            "no step is in progress: fmi2DoStep runs to completion before it returns".into()
        } else {
            format!(
                "illegal call sequence: not allowed in state {}",
                state_name(self.state)
            )
        }))
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Res {
        let mut idx = Vec::new();
        for c in categories {
            let k = vars::LOG_CATEGORIES
                .iter()
                .position(|(n, _)| n == c)
                .ok_or_else(|| Fail::refused(format!("unknown log category '{c}'")))?;
            idx.push(k);
        }
        if idx.is_empty() {
            self.categories = [on; 3];
        }
        for k in idx {
            self.categories[k] = on;
        }
        Ok(())
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Res {
        if !start.is_finite() {
            return Err(Fail::refused(format!("startTime {start} is not finite")));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(Fail::refused(format!(
                    "stopTime {s} must be finite and not before startTime {start}"
                )));
            }
        }
        self.start_time = start;
        self.stop_time = stop;
        self.time = start;
        Ok(())
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Res {
        self.state = INITIALIZATION_MODE;
        Ok(())
    }

    /// fmi2ExitInitializationMode: the body takes its start values.
    pub fn exit_initialization_mode(&mut self) -> Res {
        self.body = initial_body(&self.params).map_err(Fail::error)?;
        self.time = self.start_time;
        self.state = STEP_COMPLETE;
        self.log(
            fmi2Status::fmi2OK,
            vars::LOG_EVENTS,
            &format!(
                "initialized: mass {} kg at ({}, {}, {}) m moving ({}, {}, {}) m/s",
                self.body.mass,
                self.body.pos.x,
                self.body.pos.y,
                self.body.pos.z,
                self.body.vel.x,
                self.body.vel.y,
                self.body.vel.z
            ),
        );
        Ok(())
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Res {
        self.state = TERMINATED;
        Ok(())
    }

    /// fmi2Reset: back to the just-instantiated state, start values and all.
    pub fn reset(&mut self) -> Res {
        self.params = vars::start_params();
        self.inputs = [0.0; N_INPUTS];
        self.body = initial_body(&self.params).map_err(Fail::error)?;
        self.start_time = 0.0;
        self.stop_time = None;
        self.time = 0.0;
        self.state = INSTANTIATED;
        Ok(())
    }

    fn lookup(vr: u32) -> Res<&'static Variable> {
        vars::find(vr).ok_or_else(|| Fail::refused(format!("unknown value reference {vr}")))
    }

    fn outputs(&self) -> Res<[f64; vars::N_OUTPUTS]> {
        // In initialization mode the outputs are the start state, so a master that reads
        // them before the first step (an SSP master exchanging initial values) gets a pose
        // Touchdown accepts.
        let b = if self.state == INITIALIZATION_MODE {
            initial_body(&self.params).map_err(Fail::refused)?
        } else {
            self.body
        };
        let q = b.rot.quaternion();
        Ok([
            b.pos.x, b.pos.y, b.pos.z, q.w, q.i, q.j, q.k, b.vel.x, b.vel.y, b.vel.z, b.omega.x,
            b.omega.y, b.omega.z,
        ])
    }

    /// fmi2GetReal.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Res {
        let outs = self.outputs()?;
        for (k, &vr) in vrs.iter().enumerate() {
            out[k] = match Self::lookup(vr)?.slot {
                Slot::Param(i) => self.params[i],
                Slot::Input(i) => self.inputs[i],
                Slot::Output(i) => outs[i],
            };
        }
        Ok(())
    }

    /// fmi2SetReal: checks every value first, then sets them all (or none).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Res {
        let mut todo = Vec::with_capacity(vrs.len());
        for (&vr, &x) in vrs.iter().zip(values) {
            let v = Self::lookup(vr)?;
            match v.causality {
                Causality::Output => {
                    return Err(Fail::refused(format!(
                        "'{}' is an output and cannot be set",
                        v.name
                    )))
                }
                Causality::Parameter if self.state & (INSTANTIATED | INITIALIZATION_MODE) == 0 => {
                    return Err(Fail::refused(format!(
                        "parameter '{}' is fixed: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                        v.name
                    )))
                }
                _ => {}
            }
            if !x.is_finite() {
                return Err(Fail::refused(format!("{} = {x} is not finite", v.name)));
            }
            if v.min.is_some_and(|m| x < m) {
                return Err(Fail::refused(format!(
                    "{} = {x} is below its minimum {}",
                    v.name,
                    v.min.unwrap()
                )));
            }
            todo.push((v.slot, x));
        }
        for (slot, x) in todo {
            match slot {
                Slot::Param(i) => self.params[i] = x,
                Slot::Input(i) => self.inputs[i] = x,
                Slot::Output(_) => unreachable!("refused above"),
            }
        }
        Ok(())
    }

    /// fmi2DoStep: the body takes the step under the wrench inputs and gravity.
    pub fn do_step(&mut self, t: f64, h: f64) -> Res {
        if !(h.is_finite() && h > 0.0) {
            return Err(Fail::refused(format!(
                "communicationStepSize {h} s must be positive and finite"
            )));
        }
        // Masters accumulate t in floating point (0.03000000000000002 for 0.03).
        let tol = 1e-9 * t.abs().max(1.0);
        if !(t.is_finite() && (t - self.time).abs() <= tol) {
            return Err(Fail::refused(format!(
                "currentCommunicationPoint {t} s does not continue the last step, which ended at {} s (to go back, restore an FMU state first)",
                self.time
            )));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + tol {
                return Err(Fail::refused(format!(
                    "the step [{t}, {}] s passes the stop time {stop} s",
                    t + h
                )));
            }
        }
        let u = &self.inputs;
        let g = Vector3::new(0.0, 0.0, -self.params[vars::P_GRAVITY]);
        let mut b = self.body;
        b.step(h, v3(&u[0..3]), v3(&u[3..6]), g);
        let finite = [b.pos, b.vel, b.omega]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
            && b.rot.coords.iter().all(|x| x.is_finite());
        if !finite {
            return Err(Fail::error(format!(
                "the body's state is no longer finite after the step at t = {t} s (a force or step this large cannot be integrated)"
            )));
        }
        self.body = b;
        self.time = t + h;
        Ok(())
    }

    /// fmi2GetRealStatus.
    pub fn real_status(&self, kind: c_int) -> Res<f64> {
        if kind == fmi2LastSuccessfulTime {
            Ok(self.time)
        } else {
            Err(Fail::discard(format!(
                "status kind {kind} has no Real value (only fmi2LastSuccessfulTime)"
            )))
        }
    }

    /// The complete state as bytes.
    pub fn snapshot(&self) -> Vec<u8> {
        let b = &self.body;
        let q = b.rot.quaternion();
        let mut x = Vec::with_capacity(N_STATE);
        x.extend_from_slice(&self.params);
        x.extend_from_slice(&self.inputs);
        x.extend_from_slice(b.pos.as_slice());
        x.extend_from_slice(&[q.w, q.i, q.j, q.k]);
        x.extend_from_slice(b.vel.as_slice());
        x.extend_from_slice(b.omega.as_slice());
        x.push(self.start_time);
        x.push(if self.stop_time.is_some() { 1.0 } else { 0.0 });
        x.push(self.stop_time.unwrap_or(0.0));
        x.push(self.time);
        state::encode(vars::guid(), self.state, &x)
    }

    /// Restores a state from bytes written by [`Instance::snapshot`] (this instance's or
    /// another's); nothing changes when they are refused.
    pub fn restore(&mut self, bytes: &[u8]) -> Res {
        let (s, x) = state::decode(bytes, vars::guid(), N_STATE).map_err(Fail::refused)?;
        if s & LIVE_STATES == 0 || s.count_ones() != 1 {
            return Err(Fail::refused(format!(
                "FMU state holds the invalid instance state {s:#x}"
            )));
        }
        let mut params = [0.0; N_PARAMS];
        params.copy_from_slice(&x[..N_PARAMS]);
        let mut k = N_PARAMS;
        let mut inputs = [0.0; N_INPUTS];
        inputs.copy_from_slice(&x[k..k + N_INPUTS]);
        k += N_INPUTS;
        let body = Body {
            mass: params[vars::P_MASS],
            inertia: v3(&params[vars::P_INERTIA..]),
            pos: v3(&x[k..]),
            rot: UnitQuaternion::new_unchecked(Quaternion::new(
                x[k + 3],
                x[k + 4],
                x[k + 5],
                x[k + 6],
            )),
            vel: v3(&x[k + 7..]),
            omega: v3(&x[k + 10..]),
        };
        k += 13;
        self.params = params;
        self.inputs = inputs;
        self.body = body;
        self.start_time = x[k];
        self.stop_time = (x[k + 1] != 0.0).then_some(x[k + 2]);
        self.time = x[k + 3];
        self.state = s;
        Ok(())
    }
}

/// The body at its start values, or why they are not a rigid body.
fn initial_body(p: &[f64; N_PARAMS]) -> Result<Body, String> {
    let m = p[vars::P_MASS];
    if !(m.is_finite() && m > 0.0) {
        return Err(format!("mass = {m} kg: must be positive"));
    }
    let i = v3(&p[vars::P_INERTIA..]);
    // A rigid body's principal moments are positive and each at most the sum of the other
    // two (a thin plate reaches equality); a hair of slack for rounded inputs.
    let slack = 1e-9 * i.sum();
    if i.iter().any(|&x| !(x.is_finite() && x > 0.0))
        || i.x > i.y + i.z + slack
        || i.y > i.x + i.z + slack
        || i.z > i.x + i.y + slack
    {
        return Err(format!(
            "inertia = ({}, {}, {}) kg m2 is not a rigid body's: the moments must be positive and each at most the sum of the other two",
            i.x, i.y, i.z
        ));
    }
    let r = &p[vars::P_ROT..vars::P_ROT + 4];
    let q = Quaternion::new(r[0], r[1], r[2], r[3]);
    let len = q.norm();
    if !(len.is_finite() && (len - 1.0).abs() <= 1e-3) {
        return Err(format!(
            "start.rot = ({}, {}, {}, {}) has length {len}, not 1: the orientation must be a unit quaternion (w = 1 for none)",
            r[0], r[1], r[2], r[3]
        ));
    }
    Ok(Body {
        mass: m,
        inertia: i,
        pos: v3(&p[vars::P_POS..]),
        rot: UnitQuaternion::from_quaternion(q),
        vel: v3(&p[vars::P_VEL..]),
        omega: v3(&p[vars::P_OMEGA..]),
    })
}
