//! What an FMU crate writes: the [`Model`] trait, and the [`Context`] the framework hands it (logging, state, clock, resources).

use std::cell::Cell;
use std::ffi::{c_int, CString};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::ctypes::{fmi2CallbackFunctions, fmi2Status, fmi2String};
use crate::envelope::Clock;
use crate::fail::{Fail, Res};
use crate::table::Variable;
use crate::xml::Description;

/// Category index of `logEvents` (every description's first category).
pub const LOG_EVENTS: usize = 0;
/// Category index of `logStatusWarning` (the second).
pub const LOG_WARNING: usize = 1;
/// Category index of `logStatusError` (the third).
pub const LOG_ERROR: usize = 2;

/// An FMU's model: what it does at each FMI call once the framework has checked the call
/// (state, pointers, value references, kinds, causality, finiteness, ranges, the
/// communication point). The get and set methods get variables of their own kind only;
/// a set method gets every value checked and sets all or none.
pub trait Model: Sized + 'static {
    /// Where a variable's value lives in the model.
    type Slot: Copy + std::fmt::Debug + PartialEq + Sync + 'static;

    /// The model description and variable table.
    fn description() -> &'static Description<Self::Slot>;

    /// Opens every saved state of this model (8 bytes).
    const STATE_MAGIC: &'static [u8; 8];
    /// Layout version of the saved states; a state of another version is refused.
    const STATE_VERSION: u32;
    /// Whether an argument the framework refuses (a null pointer, an unknown value
    /// reference, an output set, a bad step) leaves the instance in its state, or puts it
    /// in the Error state as an fmi2Error does by the standard.
    const REFUSALS_KEEP_STATE: bool = false;
    /// Whether fmi2Instantiate parses `fmuResourceLocation` (and refuses one that is not a
    /// local file URI); a model that reads no resources ignores it.
    const USES_RESOURCES: bool = false;

    /// Whether fmi2Instantiate takes this `fmuGUID`: the description's own by default; a
    /// model packed with variant model descriptions (other start values, each with its own
    /// GUID) accepts theirs too.
    fn accepts_guid(guid: &str) -> bool {
        guid == Self::description().guid()
    }

    /// A new model at its start values; an error refuses the instantiation.
    fn instantiate(ctx: &Context) -> Result<Self, String>;
    /// fmi2EnterInitializationMode.
    fn enter_initialization_mode(&mut self, _ctx: &Context) -> Res {
        Ok(())
    }
    /// fmi2ExitInitializationMode: the model takes its parameters.
    fn exit_initialization_mode(&mut self, ctx: &Context) -> Res;
    /// fmi2Terminate.
    fn terminate(&mut self, _ctx: &Context) -> Res {
        Ok(())
    }
    /// fmi2Reset: back to the start values.
    fn reset(&mut self, ctx: &Context) -> Res;

    /// fmi2GetReal on Real variables.
    fn get_real(&mut self, ctx: &Context, vars: &[&Variable<Self::Slot>], out: &mut [f64]) -> Res;
    /// fmi2GetInteger on Integer and Enumeration variables.
    fn get_integer(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _out: &mut [i32],
    ) -> Res {
        Err(Fail::error("the model reads no Integers (internal error)"))
    }
    /// fmi2GetBoolean on Boolean variables.
    fn get_boolean(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _out: &mut [bool],
    ) -> Res {
        Err(Fail::error("the model reads no Booleans (internal error)"))
    }
    /// fmi2GetString on String variables: pointers that stay valid until the variable is
    /// set again.
    fn get_string(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _out: &mut [fmi2String],
    ) -> Res {
        Err(Fail::error("the model reads no Strings (internal error)"))
    }
    /// fmi2SetReal, all or none.
    fn set_real(&mut self, ctx: &Context, vars: &[&Variable<Self::Slot>], values: &[f64]) -> Res;
    /// fmi2SetInteger, all or none.
    fn set_integer(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _values: &[i32],
    ) -> Res {
        Err(Fail::error("the model sets no Integers (internal error)"))
    }
    /// fmi2SetBoolean, all or none.
    fn set_boolean(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _values: &[bool],
    ) -> Res {
        Err(Fail::error("the model sets no Booleans (internal error)"))
    }
    /// fmi2SetString, all or none; the strings are copies.
    fn set_string(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _values: &[String],
    ) -> Res {
        Err(Fail::error("the model sets no Strings (internal error)"))
    }
    /// fmi2SetRealInputDerivatives with first derivatives of Real inputs (called only where
    /// the description says canInterpolateInputs).
    fn set_input_derivatives(
        &mut self,
        _ctx: &Context,
        _vars: &[&Variable<Self::Slot>],
        _values: &[f64],
    ) -> Res {
        Err(Fail::error(
            "the model takes no input derivatives (internal error)",
        ))
    }

    /// fmi2DoStep over [t, t + h], the communication point checked. `Ok` or an fmi2Warning
    /// completes the step (the clock moves to t + h); anything else leaves the clock. An
    /// fmi2Discard ([`Fail::discard`]) promises that the model is as it was at `t`, so the
    /// master can retry with a smaller step (the instance goes to StepFailed with
    /// fmi2LastSuccessfulTime = t); an fmi2Error is for a model that cannot go on.
    fn do_step(&mut self, ctx: &Context, t: f64, h: f64) -> Res;

    /// The model's part of an FMU state.
    fn save(&self, ctx: &Context) -> Vec<u8>;
    /// Restores the model from [`Model::save`]'s bytes (this instance's or another's);
    /// `clock` is the state's. Nothing changes when it fails.
    fn restore(&mut self, ctx: &Context, clock: &Clock, bytes: &[u8]) -> Res;
}

/// What the framework keeps of an instance and lends the model at each call.
pub struct Context {
    name: CString,
    callbacks: fmi2CallbackFunctions,
    pub(crate) categories: Vec<bool>,
    category_names: Vec<CString>,
    resources: Option<PathBuf>,
    /// This instance's queue of `log` records (see [`crate::log_bridge`]).
    pub log_id: u64,
    /// State and clock.
    pub(crate) clock: Clock,
    /// The status of the last fmi2DoStep (fmi2GetStatus's fmi2DoStepStatus).
    pub(crate) last_step: Option<fmi2Status>,
    /// Whether a warning record was handed over during the current call.
    warned: Cell<bool>,
}

impl Context {
    pub(crate) fn new(
        name: &str,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
        categories: &[(&str, &str)],
        resources: Option<PathBuf>,
    ) -> Result<Self, String> {
        Ok(Self {
            name: CString::new(name).map_err(|_| "instanceName contains NUL")?,
            callbacks,
            categories: vec![logging_on; categories.len()],
            category_names: categories
                .iter()
                .map(|(n, _)| CString::new(*n).expect("category names have no NUL"))
                .collect(),
            resources,
            log_id: crate::log_bridge::new_id(),
            clock: Clock::default(),
            last_step: None,
            warned: Cell::new(false),
        })
    }

    /// The current state bit (see [`crate::machine::bits`]).
    pub fn state(&self) -> u32 {
        self.clock.state
    }

    /// The state and clock.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// The resource folder, where the model reads resources and the importer gave one.
    pub fn resources(&self) -> Option<&Path> {
        self.resources.as_deref()
    }

    /// The instance name.
    pub fn instance_name(&self) -> &str {
        self.name.to_str().unwrap_or("")
    }

    /// Whether category `category` is logged.
    pub fn logging(&self, category: usize) -> bool {
        self.categories.get(category).copied().unwrap_or(false)
    }

    /// Logs through the importer's logger: discards and worse always, anything else (warnings
    /// included) only when its category is on. Warnings logged unasked crashed fmpy's SSP
    /// master, whose logger proxy can be gone by then. The message goes as the argument of
    /// a "%s" format, never as the format.
    pub fn log(&self, status: fmi2Status, category: usize, msg: &str) {
        let always = status >= fmi2Status::fmi2Discard;
        if !(always || self.logging(category)) {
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
                    self.category_names[category].as_ptr(),
                    c"%s".as_ptr(),
                    m.as_ptr(),
                );
            }
        }
    }

    /// Logs a lifecycle event under logEvents.
    pub fn event(&self, msg: &str) {
        self.log(fmi2Status::fmi2OK, LOG_EVENTS, msg);
    }

    /// Hands the `log` records queued during `func` to the importer's logger: warnings
    /// under logStatusWarning, the rest under logEvents. Returns whether a warning was
    /// handed over during the call (here or by [`Context::run_reporting`]), and forgets it.
    pub(crate) fn forward_log_records(&self, func: &str) -> bool {
        self.hand_over(func);
        self.warned.replace(false)
    }

    fn hand_over(&self, func: &str) {
        for (level, text) in crate::log_bridge::take(self.log_id) {
            let (status, cat) = if level <= log::Level::Warn {
                self.warned.set(true);
                (fmi2Status::fmi2Warning, LOG_WARNING)
            } else {
                (fmi2Status::fmi2OK, LOG_EVENTS)
            };
            self.log(status, cat, &format!("{func}: {text}"));
        }
    }

    /// Runs `work`, a long computation inside call `func` (a bed settled in
    /// fmi2ExitInitializationMode), on a helper thread that serves this instance, while the
    /// calling thread, the one the importer's logger expects, hands over the model's `log`
    /// records as they come and, every `every`, logs under logEvents how long `what` has
    /// run. Returns what `work` returns; a panic in `work` goes on on the calling thread.
    pub fn run_reporting<T: Send>(
        &self,
        func: &str,
        what: &str,
        every: Duration,
        work: impl FnOnce() -> T + Send,
    ) -> T {
        let id = self.log_id;
        let t0 = Instant::now();
        let r = std::thread::scope(|s| {
            let h = s.spawn(move || {
                let _serving = crate::log_bridge::serve(id);
                work()
            });
            let mut said = Duration::ZERO;
            while !h.is_finished() {
                std::thread::sleep(Duration::from_millis(20).min(every));
                self.hand_over(func);
                let ran = t0.elapsed();
                if ran >= said + every && !h.is_finished() {
                    said = ran;
                    self.event(&format!(
                        "{func}: {what}: {:.0} s so far",
                        ran.as_secs_f64()
                    ));
                }
            }
            h.join()
        });
        self.hand_over(func);
        match r {
            Ok(v) => v,
            Err(payload) => std::panic::resume_unwind(payload),
        }
    }

    /// Logs a failure of `func` and moves the state as FMI wants; returns the status.
    pub(crate) fn fail(&mut self, func: &str, f: Fail, refusals_keep_state: bool) -> fmi2Status {
        let cat = if f.status >= fmi2Status::fmi2Error {
            LOG_ERROR
        } else {
            LOG_WARNING
        };
        self.log(f.status, cat, &format!("{func}: {}", f.msg));
        let keeps = f.harmless || (f.refused_argument && refusals_keep_state);
        if !keeps {
            match f.status {
                fmi2Status::fmi2Error => self.clock.state = crate::machine::bits::ERROR,
                fmi2Status::fmi2Fatal => self.clock.state = crate::machine::bits::FATAL,
                _ => {}
            }
        }
        f.status
    }
}
