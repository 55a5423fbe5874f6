//! The FMI 2.0 functions called as an importer would, through the rlib: lifecycle, descent,
//! refusals, states, reset, and instances on two threads. Scenes are the tiny bed.

use std::ffi::{c_char, c_int, CStr, CString};

use fmi2_export::testing::Recorder;
use lander_interface::names::WRENCH;

use touchdown::scene::footpad::START_POS;
use touchdown_fmu::ctypes::*;
use touchdown_fmu::fmi2_exports::*;
use touchdown_fmu::variables::{by_name, DESCRIPTION};

use fmi2Status::*;

fn vr(name: &str) -> u32 {
    by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

struct Fmu {
    c: fmi2Component,
    log: Recorder,
}

impl Fmu {
    /// Instantiated only.
    fn instantiate() -> Self {
        Self::try_instantiate(
            DESCRIPTION.guid(),
            "file:///nonexistent/resources",
            fmi2CoSimulation,
        )
        .0
        .unwrap()
    }

    fn try_instantiate(g: &str, res: &str, kind: c_int) -> (Option<Self>, Vec<String>) {
        let log = Recorder::new();
        let name = CString::new("pad").unwrap();
        let g = CString::new(g).unwrap();
        let res = CString::new(res).unwrap();
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                kind,
                g.as_ptr(),
                res.as_ptr(),
                log.callbacks(),
                0,
                0,
            )
        };
        let msgs = log.messages();
        if c.is_null() {
            (None, msgs)
        } else {
            (Some(Self { c, log }), msgs)
        }
    }

    /// Initialized on the tiny scene, ready to step.
    fn ready(threads: i32) -> Self {
        let f = Self::instantiate();
        f.init(threads);
        f
    }

    /// Initialized on the tiny scene at fidelity level `fidelity` (1 analytic, 2 coarse).
    fn ready_at(fidelity: i32) -> Self {
        let f = Self::instantiate();
        assert_eq!(f.set_int("fidelity", fidelity), fmi2OK);
        f.init(1);
        f
    }

    fn init(&self, threads: i32) {
        self.init_on("footpad-regolith-tiny", threads);
    }

    /// Initialized on `scene` (a name or a file's path) with `threads` workers.
    fn init_on(&self, scene: &str, threads: i32) {
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(
                self.set_string("scene", scene),
                fmi2OK,
                "{:?}",
                self.messages()
            );
            assert_eq!(self.set_int("threads", threads), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(self.c),
                fmi2OK,
                "{:?}",
                self.messages()
            );
        }
    }

    fn set_real(&self, name: &str, x: f64) -> fmi2Status {
        unsafe { fmi2SetReal(self.c, &vr(name), 1, &x) }
    }
    fn set_int(&self, name: &str, x: i32) -> fmi2Status {
        unsafe { fmi2SetInteger(self.c, &vr(name), 1, &x) }
    }
    fn set_string(&self, name: &str, s: &str) -> fmi2Status {
        let s = CString::new(s).unwrap();
        unsafe { fmi2SetString(self.c, &vr(name), 1, &s.as_ptr()) }
    }
    fn get_reals(&self, names: &[&str]) -> Vec<f64> {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        let mut v = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) },
            fmi2OK
        );
        v
    }
    fn get_int(&self, name: &str) -> i32 {
        let mut v = 0;
        assert_eq!(
            unsafe { fmi2GetInteger(self.c, &vr(name), 1, &mut v) },
            fmi2OK
        );
        v
    }

    /// One step of a constant-speed descent from the start pose; returns every output.
    fn descend_step(&self, t: f64, h: f64, speed: f64) -> Vec<f64> {
        assert_eq!(
            self.set_real("lander.pos.z", START_POS[2] - speed * t),
            fmi2OK
        );
        assert_eq!(self.set_real("lander.vel.z", -speed), fmi2OK);
        assert_eq!(
            unsafe { fmi2DoStep(self.c, t, h, 1) },
            fmi2OK,
            "{:?}",
            self.messages()
        );
        self.outputs()
    }

    fn outputs(&self) -> Vec<f64> {
        let mut names = WRENCH.to_vec();
        names.extend(["soil.energy", "soil.sinkage", "energy.residual"]);
        let mut o = self.get_reals(&names);
        for n in ["bonds.broken", "particles.active", "dem.substeps"] {
            o.push(self.get_int(n) as f64);
        }
        o
    }

    fn descend(&self, t0: f64, steps: usize, h: f64) -> Vec<Vec<f64>> {
        (0..steps)
            .map(|k| self.descend_step(t0 + k as f64 * h, h, 0.4))
            .collect()
    }

    fn messages(&self) -> Vec<String> {
        self.log.messages()
    }

    fn logged(&self, s: &str) -> bool {
        self.messages().iter().any(|m| m.contains(s))
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.c) };
    }
}

#[test]
fn descent_force_rises_after_contact_and_points_up() {
    let f = Fmu::ready(1);
    let h = 1e-3;
    let out = f.descend(0.0, 25, h);
    // 0.5 mm clearance at 0.4 m/s: the first step ends before contact.
    assert_eq!(out[0][2], 0.0, "force before contact");
    let last = out.last().unwrap();
    assert!(last[2] > 10.0, "no upward force: {last:?}");
    assert!(last[0].abs() < 0.3 * last[2] && last[1].abs() < 0.3 * last[2]);
    let peak_rising = out.windows(5).last().map(|w| w[4][2] > w[0][2]).unwrap();
    assert!(peak_rising, "force should still rise while the pad sinks");
    assert!(last[7] > 0.005, "sinkage {}", last[7]);
    assert!(last[10] > 100.0, "particles.active {}", last[10]);
    assert!(last[11] >= 1.0, "dem.substeps {}", last[11]);
    let work: f64 = out.iter().map(|o| o[2] * 0.4 * h).sum();
    assert!(
        last[8].abs() < 0.05 * work,
        "residual {} J, work {work} J",
        last[8]
    );
    // Status calls a master uses.
    let mut t = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t) },
        fmi2OK
    );
    assert!((t - 0.025).abs() < 1e-12);
    let mut b = 7;
    assert_eq!(
        unsafe { fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut b) },
        fmi2OK
    );
    assert_eq!(b, fmi2False);
    // The last step's status (a step is never pending, so that is its final one).
    let mut s = fmi2Fatal;
    assert_eq!(
        unsafe { fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s) },
        fmi2OK
    );
    assert_eq!(s, fmi2OK);
    assert_eq!(
        unsafe { fmi2GetStatus(f.c, fmi2PendingStatus, &mut s) },
        fmi2Discard
    );
    assert_eq!(unsafe { fmi2Terminate(f.c) }, fmi2OK);
}

#[test]
fn wrong_call_sequences_are_refused_and_logged() {
    let f = Fmu::instantiate();
    unsafe {
        assert_eq!(fmi2DoStep(f.c, 0.0, 1e-3, 1), fmi2Error);
        assert!(f.logged("fmi2DoStep: illegal call sequence: not allowed in state Instantiated"));
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
        let mut x = 0.0;
        assert_eq!(
            fmi2GetReal(f.c, &vr("contact.force.z"), 1, &mut x),
            fmi2Error
        );
        // Refused calls change nothing: the normal sequence still works.
        f.init(1);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2Error);
        assert_eq!(fmi2CancelStep(f.c), fmi2Error);
        assert!(f.logged("fmi2CancelStep: no step is in progress"));
        // A step that does not continue the last one, and one past the stop time.
        assert_eq!(fmi2DoStep(f.c, 0.5, 1e-3, 1), fmi2Error);
        assert!(f.logged("does not continue the last step"));
    }
    let f = Fmu::instantiate();
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.002), fmi2OK);
        f.set_string("scene", "footpad-regolith-tiny");
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        assert_eq!(f.set_real("slope", 5.0), fmi2Error);
        assert!(f.logged("parameter 'slope' is fixed"));
    }
    let f = Fmu::instantiate();
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 1, 0.002), fmi2OK);
        f.set_string("scene", "footpad-regolith-tiny");
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
        // 0.001 + 0.001 reaches the stop time despite rounding; a third step passes it.
        assert_eq!(fmi2DoStep(f.c, 0.0, 1e-3, 1), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 1e-3, 1e-3, 1), fmi2OK);
        assert_eq!(fmi2DoStep(f.c, 2e-3, 1e-3, 1), fmi2Error);
        assert!(f.logged("passes the stop time"));
        // After an error only reading, restoring, resetting or freeing help.
        assert_eq!(fmi2DoStep(f.c, 2e-3, 1e-3, 1), fmi2Error);
        assert!(f.logged("not allowed in state Error"));
        let mut t = 0.0;
        assert_eq!(
            fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t),
            fmi2OK
        );
        assert!((t - 2e-3).abs() < 1e-15);
        assert_eq!(fmi2Reset(f.c), fmi2OK);
        f.init(1);
        assert_eq!(fmi2DoStep(f.c, 0.0, 1e-3, 1), fmi2OK);
    }
}

#[test]
fn two_rate_is_refused_out_of_range_and_where_no_grain_is_loose() {
    let f = Fmu::instantiate();
    assert_eq!(f.set_int("two_rate", 17), fmi2Error);
    assert!(
        f.logged("two_rate = 17 is out of its range"),
        "{:?}",
        f.messages()
    );
    // hex-block's particles are all bonded: nothing to make slow.
    let f = Fmu::instantiate();
    assert_eq!(f.set_string("scene", "hex-block"), fmi2OK);
    assert_eq!(f.set_int("two_rate", 4), fmi2OK);
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    assert!(f.logged("two_rate = 4"), "{:?}", f.messages());
    assert!(f.logged("loose grains"), "{:?}", f.messages());
    // Off (its start value) the same scene builds.
    let f = Fmu::instantiate();
    assert_eq!(f.set_string("scene", "hex-block"), fmi2OK);
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
}

#[test]
fn bad_values_are_refused_naming_the_problem() {
    let f = Fmu::instantiate();
    assert_eq!(f.set_string("scene", "lunar-base"), fmi2Error);
    assert!(f.logged("unknown scene 'lunar-base'"));
    // `fine` (3) is accepted, but a scene without a bed has no fine level: refused when
    // the scene is built, by name.
    let f = Fmu::instantiate();
    assert_eq!(f.set_int("fidelity", 3), fmi2OK);
    assert_eq!(f.set_string("scene", "hex-block"), fmi2OK);
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2Error);
    }
    assert!(
        f.logged("'hex-block' has no regolith bed"),
        "{:?}",
        f.messages()
    );
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(f.set_int("fidelity", 42), fmi2Error);
    assert!(f.logged("not an item of Fidelity"));
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(f.set_real("gravity", -1.0), fmi2Error);
    assert!(f.logged("gravity = -1 m/s2 is out of its range"));
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(
        unsafe { fmi2SetReal(f.c, &vr("scene"), 1, &1.0) },
        fmi2Error
    );
    assert!(f.logged("is the String 'scene', not a Real"));
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(unsafe { fmi2SetReal(f.c, &9999, 1, &1.0) }, fmi2Error);
    assert!(f.logged("unknown value reference 9999"));
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(f.set_real("contact.force.z", 1.0), fmi2Error);
    assert!(f.logged("'contact.force.z' is an output"));
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(
        unsafe { fmi2SetString(f.c, &vr("scene"), 1, &std::ptr::null()) },
        fmi2Error
    );
    assert!(f.logged("null string"));

    let f = Fmu::ready(1);
    assert_eq!(f.set_real("lander.pos.z", f64::NAN), fmi2Error);
    assert!(f.logged("lander.pos.z = NaN is not finite"));
    let f = Fmu::ready(1);
    assert_eq!(f.set_real("lander.vel.x", f64::INFINITY), fmi2Error);
    assert!(f.logged("lander.vel.x = inf is not finite"));
    let f = Fmu::ready(1);
    // fmpy's SSP master starts every connector at 0, a quaternion of zeros included.
    for n in [
        "lander.rot.w",
        "lander.rot.x",
        "lander.rot.y",
        "lander.rot.z",
    ] {
        assert_eq!(f.set_real(n, 0.0), fmi2OK);
    }
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 1e-3, 1) }, fmi2Error);
    assert!(f.logged("has length 0, not 1"));
    let f = Fmu::ready(1);
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, -1e-3, 1) }, fmi2Error);
    assert!(f.logged("must be positive"));
    let f = Fmu::ready(1);
    assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, f64::NAN, 1) }, fmi2Error);

    let (i, msgs) = Fmu::try_instantiate(
        "{00000000-0000-0000-0000-000000000000}",
        "file:///x",
        fmi2CoSimulation,
    );
    assert!(
        i.is_none() && msgs.iter().any(|m| m.contains("does not match")),
        "{msgs:?}"
    );
    let (i, msgs) = Fmu::try_instantiate(DESCRIPTION.guid(), "file:///x", fmi2ModelExchange);
    assert!(
        i.is_none() && msgs.iter().any(|m| m.contains("co-simulation")),
        "{msgs:?}"
    );
    let (i, msgs) =
        Fmu::try_instantiate(DESCRIPTION.guid(), "http://example.com/r", fmi2CoSimulation);
    assert!(
        i.is_none() && msgs.iter().any(|m| m.contains("not a file URI")),
        "{msgs:?}"
    );
    let (i, _) = Fmu::try_instantiate(
        DESCRIPTION.guid(),
        "file:/tmp/with%20space/",
        fmi2CoSimulation,
    );
    assert!(i.is_some());
}

#[test]
fn logging_follows_the_categories() {
    let f = Fmu::instantiate();
    let cats = [CString::new("logDem").unwrap()];
    let ptrs: Vec<_> = cats.iter().map(|c| c.as_ptr()).collect();
    unsafe {
        assert_eq!(fmi2SetDebugLogging(f.c, 1, 1, ptrs.as_ptr()), fmi2OK);
    }
    f.init(1);
    f.descend(0.0, 2, 1e-3);
    let log = f.log.lock().unwrap().clone();
    assert!(log
        .iter()
        .any(|m| m.1 == "logDem" && m.2.contains("DEM steps")));
    assert!(!log.iter().any(|m| m.1 == "logEvents"), "logEvents is off");
    drop(log);
    let bad = [CString::new("logEverything").unwrap()];
    let ptrs: Vec<_> = bad.iter().map(|c| c.as_ptr()).collect();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, 1, 1, ptrs.as_ptr()) },
        fmi2Error
    );
    assert!(f.logged("unknown log category 'logEverything'"));
}

#[test]
fn get_set_state_rolls_back_exactly() {
    let f = Fmu::ready(1);
    f.descend(0.0, 5, 1e-3);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), fmi2OK);
        assert!(!st.is_null());
        let a = f.descend(0.005, 4, 1e-3);
        assert_eq!(fmi2SetFMUstate(f.c, st), fmi2OK);
        let b = f.descend(0.005, 4, 1e-3);
        assert_eq!(a, b, "rollback must reproduce the outputs bit for bit");
        // A non-null state is reused, not leaked.
        let before = st;
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), fmi2OK);
        assert_eq!(st, before);
        assert_eq!(fmi2FreeFMUstate(f.c, &mut st), fmi2OK);
        assert!(st.is_null());
    }
}

#[test]
fn serialized_state_continues_in_a_fresh_instance() {
    let f = Fmu::ready(1);
    f.descend(0.0, 5, 1e-3);
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0;
    let mut buf;
    unsafe {
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(f.c, st, &mut size), fmi2OK);
        buf = vec![0 as c_char; size];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, st, buf.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!(fmi2FreeFMUstate(f.c, &mut st), fmi2OK);
    }
    let a = f.descend(0.005, 4, 1e-3);

    let g = Fmu::instantiate();
    let mut st2: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(g.c, buf.as_ptr(), size, &mut st2),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(g.c, st2), fmi2OK, "{:?}", g.messages());
        assert_eq!(fmi2FreeFMUstate(g.c, &mut st2), fmi2OK);
    }
    let b = g.descend(0.005, 4, 1e-3);
    assert_eq!(a, b);

    // A damaged state is refused with a message, and nothing is allocated.
    let k = size - 5;
    buf[k] ^= 0x11;
    let mut st3: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(g.c, buf.as_ptr(), size, &mut st3) },
        fmi2Error
    );
    assert!(st3.is_null());
    assert!(g.logged("FMU state is corrupt"));
}

#[test]
fn reset_reruns_identically() {
    let f = Fmu::ready(1);
    let a = f.descend(0.0, 6, 1e-3);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    let mut s = std::ptr::null();
    assert_eq!(
        unsafe { fmi2GetString(f.c, &vr("scene"), 1, &mut s) },
        fmi2Error,
        "no reading before initialization"
    );
    f.init(1);
    unsafe {
        assert_eq!(fmi2GetString(f.c, &vr("scene"), 1, &mut s), fmi2OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "footpad-regolith-tiny");
    }
    let b = f.descend(0.0, 6, 1e-3);
    assert_eq!(a, b);
}

#[test]
fn variable_steps_give_the_same_impulse() {
    let impulse = |h: f64, steps: usize| {
        let f = Fmu::ready(1);
        (0..steps)
            .map(|k| f.descend_step(k as f64 * h, h, 0.4)[2] * h)
            .sum::<f64>()
    };
    let a = impulse(1e-3, 20);
    let b = impulse(5e-4, 40);
    assert!((a - b).abs() < 0.02 * a, "{a} vs {b} N s");
}

#[test]
fn two_instances_on_two_threads_agree() {
    let run = |threads: i32| {
        std::thread::spawn(move || {
            let f = Fmu::ready(threads);
            f.descend(0.0, 12, 1e-3)
        })
    };
    let a = run(1);
    let b = run(2);
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    assert_eq!(
        a, b,
        "results must not depend on the thread count or on another instance"
    );
}

#[test]
fn panics_are_caught_logged_and_recoverable() {
    for in_pool in [false, true] {
        let f = Fmu::ready(2);
        let st = unsafe { touchdown_fmu::panic_inside_call(f.c, in_pool) };
        assert_eq!(st, fmi2Error);
        assert!(f.logged("caught panic"), "{:?}", f.messages());
        assert!(f.logged("deliberate test panic"), "{:?}", f.messages());
        // The instance is in the Error state; a reset brings it back.
        assert_eq!(unsafe { fmi2DoStep(f.c, 0.0, 1e-3, 1) }, fmi2Error);
        assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
        f.init(2);
        f.descend(0.0, 2, 1e-3);
    }
}

#[test]
fn input_derivatives_first_order_on_inputs_only() {
    let f = Fmu::ready(1);
    let (v, order, x) = (vr("lander.vel.z"), 1, 2.0);
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(f.c, &v, 1, &order, &x) },
        fmi2OK
    );
    f.descend(0.0, 2, 1e-3);
    // A second derivative is ignored with a warning; the first one beside it is taken, and
    // the run goes on as one that was given the first derivative alone.
    let twin = Fmu::ready(1);
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(twin.c, &v, 1, &order, &x) },
        fmi2OK
    );
    twin.descend(0.0, 2, 1e-3);
    let (vs, orders, xs) = ([v, v], [1, 2], [3.0, 40.0]);
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()),
            fmi2OK
        )
    };
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(f.c, vs.as_ptr(), 2, orders.as_ptr(), xs.as_ptr()) },
        fmi2Warning
    );
    assert!(
        f.logged("derivatives of order 2 of 'lander.vel.z' ignored: only first derivatives are interpolated"),
        "{:?}",
        f.messages()
    );
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(twin.c, &v, 1, &order, &3.0) },
        fmi2OK
    );
    assert_eq!(f.descend(0.002, 3, 1e-3), twin.descend(0.002, 3, 1e-3));
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(f.c, &v, 1, &0, &x) },
        fmi2Error
    );
    assert!(f.logged("derivative order 0 of 'lander.vel.z': orders start at 1"));
    let f = Fmu::ready(1);
    let out = vr("contact.force.z");
    assert_eq!(
        unsafe { fmi2SetRealInputDerivatives(f.c, &out, 1, &order, &x) },
        fmi2Error
    );
    assert!(f.logged("not an input"));
    let mut d = 0.0;
    assert_eq!(
        unsafe { fmi2GetRealOutputDerivatives(f.c, &out, 1, &order, &mut d) },
        fmi2Error
    );
}

/// The serialized FMU state of `f`.
fn serialized(f: &Fmu) -> Vec<c_char> {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), fmi2OK);
        assert_eq!(fmi2SerializedFMUstateSize(f.c, st, &mut size), fmi2OK);
        let mut buf = vec![0 as c_char; size];
        assert_eq!(
            fmi2SerializeFMUstate(f.c, st, buf.as_mut_ptr(), size),
            fmi2OK
        );
        assert_eq!(fmi2FreeFMUstate(f.c, &mut st), fmi2OK);
        buf
    }
}

/// Deserializes `buf` into `g` and sets it; returns fmi2SetFMUstate's status.
fn set_serialized(g: &Fmu, buf: &[c_char]) -> fmi2Status {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(g.c, buf.as_ptr(), buf.len(), &mut st),
            fmi2OK
        );
        let s = fmi2SetFMUstate(g.c, st);
        assert_eq!(fmi2FreeFMUstate(g.c, &mut st), fmi2OK);
        s
    }
}

/// The one switch: the same variables and calls at fidelity analytic (1) and coarse (2) on
/// the tiny scene. Both push the descending pad up (a positive upward impulse after
/// contact, force still rising at the end); only the DEM has particles, so the switch
/// really changed the model.
#[test]
fn both_levels_push_up_through_the_same_calls() {
    for fidelity in [1, 2] {
        let f = Fmu::ready_at(fidelity);
        let h = 1e-3;
        let out = f.descend(0.0, 25, h);
        assert_eq!(out[0][2], 0.0, "fidelity {fidelity}: force before contact");
        let impulse: f64 = out.iter().map(|o| o[2] * h).sum();
        let last = out.last().unwrap();
        println!("fidelity {fidelity}: impulse {impulse:.3} N s, last {last:?}");
        // Pressed 10 mm into the bed at 0.4 m/s, the pad meets more resistance the deeper
        // it goes: the force at the end is above the force halfway.
        let mid = &out[out.len() / 2];
        assert!(
            impulse > 0.0 && last[2] > mid[2] && mid[2] > 0.0,
            "fidelity {fidelity}: halfway {mid:?}, last {last:?}"
        );
        assert!(last[7] > 0.005, "fidelity {fidelity}: sinkage {}", last[7]);
        if fidelity == 1 {
            assert_eq!(last[10], 0.0, "the analytic level has no particles");
        } else {
            assert!(last[10] > 100.0, "particles.active {}", last[10]);
        }
    }
}

/// A state carries its level and parameters, and an instance takes them all: an analytic
/// state set into a coarse instance makes it analytic and it continues bit for bit as the
/// saving instance does, and the other way round.
#[test]
fn a_state_of_one_level_restores_that_level_in_the_other() {
    let a = Fmu::ready_at(1);
    a.descend(0.0, 5, 1e-3);
    let buf = serialized(&a);
    let cont = a.descend(0.005, 4, 1e-3);

    let same = Fmu::ready_at(1);
    assert_eq!(set_serialized(&same, &buf), fmi2OK, "{:?}", same.messages());
    assert_eq!(same.descend(0.005, 4, 1e-3), cont);

    let dem = Fmu::ready_at(2);
    assert_eq!(set_serialized(&dem, &buf), fmi2OK, "{:?}", dem.messages());
    assert_eq!(dem.get_int("fidelity"), 1, "the state's fidelity");
    assert_eq!(dem.descend(0.005, 4, 1e-3), cont);

    let dem2 = Fmu::ready_at(2);
    dem2.descend(0.0, 3, 1e-3);
    let buf2 = serialized(&dem2);
    let cont2 = dem2.descend(0.003, 3, 1e-3);
    assert!(cont2.last().unwrap()[7] >= 0.0);
    let ana = Fmu::ready_at(1);
    assert_eq!(set_serialized(&ana, &buf2), fmi2OK, "{:?}", ana.messages());
    assert_eq!(ana.get_int("fidelity"), 2);
    assert_eq!(ana.descend(0.003, 3, 1e-3), cont2);
}

/// Deserializes `buf` into `g` and sets it; the worst of the two statuses (the state freed).
fn try_set_serialized(g: &Fmu, buf: &[u8]) -> fmi2Status {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        let d = fmi2DeSerializeFMUstate(g.c, buf.as_ptr() as *const c_char, buf.len(), &mut st);
        if st.is_null() {
            return d;
        }
        let s = fmi2SetFMUstate(g.c, st);
        assert_eq!(fmi2FreeFMUstate(g.c, &mut st), fmi2OK);
        d.max(s)
    }
}

/// A foreign state (damaged bytes, another GUID, another layout, a Touchdown envelope whose
/// model bytes are not a model) is refused with fmi2Error, naming why, and the instance
/// steps on exactly as one that never saw it.
#[test]
fn a_foreign_state_is_refused_and_the_instance_goes_on() {
    let f = Fmu::ready(1);
    let twin = Fmu::ready(1);
    f.descend(0.0, 3, 1e-3);
    twin.descend(0.0, 3, 1e-3);
    let good: Vec<u8> = serialized(&f).iter().map(|&b| b as u8).collect();
    let mut corrupt = good.clone();
    let k = corrupt.len() / 2;
    corrupt[k] ^= 0x20;
    let mut layout = good.clone();
    layout[8] ^= 0x01;
    let owner = fmi2_export::envelope::Owner {
        name: "Touchdown",
        magic: b"TDFMUST\0",
        version: 8,
        guid: DESCRIPTION.guid(),
    };
    let clock = fmi2_export::envelope::decode(&owner, &good).unwrap().0;
    let guid = fmi2_export::envelope::encode(
        &fmi2_export::envelope::Owner {
            guid: "{another-build}",
            ..owner
        },
        &clock,
        &[0; 16],
    );
    let garbage = fmi2_export::envelope::encode(&owner, &clock, &[0xff; 40]);
    for (bytes, why) in [
        (&corrupt, "corrupt"),
        (&layout, "layout version"),
        (&guid, "written by another model"),
        (&garbage, "FMU state payload unreadable"),
    ] {
        assert_eq!(try_set_serialized(&f, bytes), fmi2Error, "{why}");
        assert!(
            f.messages().last().unwrap().contains(why),
            "{why}: {:?}",
            f.messages()
        );
    }
    assert_eq!(f.descend(0.003, 4, 1e-3), twin.descend(0.003, 4, 1e-3));
}

/// The states an instance handed out and the importer still holds are freed with it.
#[test]
fn states_still_held_are_freed_with_the_instance() {
    let f = Fmu::ready(1);
    f.descend(0.0, 2, 1e-3);
    let mut held = [std::ptr::null_mut(); 2];
    for s in &mut held {
        assert_eq!(unsafe { fmi2GetFMUstate(f.c, s) }, fmi2OK);
    }
    let id = unsafe { fmi2_export::exports::instance_id::<touchdown_fmu::Touchdown>(f.c) }.unwrap();
    assert_eq!(fmi2_export::exports::live_fmu_states(id), 2);
    drop(f);
    assert_eq!(fmi2_export::exports::live_fmu_states(id), 0);
}

/// A communication step longer than the engine takes in one step (more sub-steps than its
/// limit) is answered with fmi2Discard before anything moves: fmi2LastSuccessfulTime is the
/// step's start, and smaller steps from there (straight away, or after the standard's
/// fmi2SetFMUstate) give the run of an instance that never tried, at both levels.
#[test]
fn a_step_too_long_is_discarded_and_smaller_steps_succeed() {
    for fidelity in [1, 2] {
        let f = Fmu::ready_at(fidelity);
        let straight = Fmu::ready_at(fidelity);
        f.descend(0.0, 2, 1e-3);
        let want = straight.descend(0.0, 6, 1e-3);
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        unsafe { assert_eq!(fmi2GetFMUstate(f.c, &mut st), fmi2OK) };
        assert_eq!(
            f.set_real("lander.pos.z", START_POS[2] - 0.4 * 0.002),
            fmi2OK
        );
        assert_eq!(unsafe { fmi2DoStep(f.c, 0.002, 1e4, 1) }, fmi2Discard);
        assert!(
            f.logged("step at t = 0.002 s not taken: communication step 10000 s"),
            "{:?}",
            f.messages()
        );
        let (mut t, mut s, mut done) = (f64::NAN, fmi2OK, fmi2True);
        unsafe {
            assert_eq!(
                fmi2GetRealStatus(f.c, fmi2LastSuccessfulTime, &mut t),
                fmi2OK
            );
            assert_eq!(fmi2GetStatus(f.c, fmi2DoStepStatus, &mut s), fmi2OK);
            assert_eq!(fmi2GetBooleanStatus(f.c, fmi2Terminated, &mut done), fmi2OK);
        }
        assert_eq!((t, s, done), (0.002, fmi2Discard, fmi2False));
        assert_eq!(f.outputs(), want[1], "fidelity {fidelity}: nothing moved");
        // Straight on with the inputs as they are: the step the straight run took.
        assert_eq!(unsafe { fmi2DoStep(f.c, 0.002, 1e-3, 1) }, fmi2OK);
        assert_eq!(f.outputs(), want[2], "fidelity {fidelity}");
        assert_eq!(f.descend(0.003, 3, 1e-3), want[3..].to_vec());
        // The standard's way: the state saved before the step, then a smaller one.
        unsafe { assert_eq!(fmi2SetFMUstate(f.c, st), fmi2OK) };
        assert_eq!(f.descend(0.002, 4, 1e-3), want[2..].to_vec());
        unsafe { assert_eq!(fmi2FreeFMUstate(f.c, &mut st), fmi2OK) };
    }
}

/// `threads` starts at 2, not at every core.
#[test]
fn threads_start_at_two() {
    let f = Fmu::instantiate();
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, 1, 0, std::ptr::null()) },
        fmi2OK
    );
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(f.set_string("scene", "footpad-regolith-tiny"), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(f.get_int("threads"), 2);
        assert_eq!(fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    assert!(f.logged(", 2 worker threads"), "{:?}", f.messages());
}

/// The `scene` parameter takes a scene file's path: a copy of the tiny footpad scene's
/// file gives the built-in scene's outputs bit for bit, and a malformed file is refused at
/// the fmi2SetString that names it, with the key in the log, leaving the parameter as it was.
#[test]
fn a_scene_file_is_a_scene() {
    let dir = std::env::temp_dir().join("touchdown-fmi2-scene-file");
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../scenes/footpad-regolith-tiny.toml"),
    )
    .unwrap();
    let good = dir.join("pad.toml");
    std::fs::write(&good, &text).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text.replace("size", "sise")).unwrap();

    let run = |scene: &str| {
        let f = Fmu::instantiate();
        unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(f.set_string("scene", scene), fmi2OK, "{:?}", f.messages());
            assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
            assert_eq!(
                fmi2ExitInitializationMode(f.c),
                fmi2OK,
                "{:?}",
                f.messages()
            );
        }
        f.descend(0.0, 10, 1e-3)
    };
    let from_file = run(good.to_str().unwrap());
    let built_in = run("footpad-regolith-tiny");
    assert_eq!(from_file, built_in);
    assert!(from_file.last().unwrap()[2] > 0.0, "the pad met the bed");

    let f = Fmu::instantiate();
    assert_eq!(f.set_string("scene", bad.to_str().unwrap()), fmi2Error);
    assert!(f.logged("unknown field `sise`"), "{:?}", f.messages());
    let mut s: *const c_char = std::ptr::null();
    assert_eq!(
        unsafe { fmi2GetString(f.c, &vr("scene"), 1, &mut s) },
        fmi2OK
    );
    let now = unsafe { CStr::from_ptr(s) }.to_str().unwrap();
    assert_eq!(now, touchdown_fmu::variables::DEFAULT_SCENE);
}

/// The engine's warnings reach the importer's logger: a laid-out bed given 0.06 s to settle
/// (its grains fall for about a second) is still falling when the landing starts, and the
/// pour's warning (logged on a worker thread, inside the instance's pool) arrives as an
/// fmi2Warning under logStatusWarning, naming the call and the key that would fix it, and the
/// call returns fmi2Warning.
#[test]
fn the_engines_warnings_reach_the_importers_logger() {
    let dir = std::env::temp_dir().join("touchdown-fmi2-engine-log");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("unsettled.toml");
    std::fs::write(
        &scene,
        "[bed]\npad_radius_m = 0.03\nzones = [\n{ grain_radius_m = 0.005 }\n]\nsettle_s = 0.06\n",
    )
    .unwrap();
    // Warnings are logged when their category is on (all of them here).
    let f = Fmu::instantiate();
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()),
            fmi2OK
        );
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(f.set_string("scene", scene.to_str().unwrap()), fmi2OK);
        // A fresh bed cache: the warning comes with the settle (a read only notes it).
        let beds = dir.join(format!("beds-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&beds);
        assert_eq!(f.set_string("beds", beds.to_str().unwrap()), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(
            fmi2ExitInitializationMode(f.c),
            fmi2Warning,
            "{:?}",
            f.messages()
        );
    }
    let me = std::thread::current().id();
    assert!(
        f.log.stamps().iter().all(|s| s.1 == me),
        "logged on the calling thread"
    );
    assert!(
        f.descend(0.0, 2, 1e-3).len() == 2,
        "the warning leaves it ready to step"
    );
    let log = f.log.lock().unwrap().clone();
    let w = log
        .iter()
        .find(|m| m.2.contains("had not settled"))
        .unwrap_or_else(|| panic!("no pour warning in {log:?}"));
    assert_eq!(w.0, fmi2Warning as c_int);
    assert_eq!(w.1, "logStatusWarning");
    assert!(w.2.starts_with("fmi2ExitInitializationMode: "), "{}", w.2);
    assert!(w.2.contains("settle_s"), "{}", w.2);
}

/// The bed cache through the `beds` parameter, on a slope the FMU does not ship: the first
/// instance settles the bed and keeps it in the folder `beds` names (one whole file), the
/// next instance reads it instead of settling and lands bit for bit as the first; and no bed
/// outlives its instances in the library's memory: with the file gone, a third instance
/// settles again.
#[test]
fn beds_names_the_bed_cache_and_no_bed_outlives_its_instance() {
    let dir = std::env::temp_dir().join(format!("touchdown-fmi2-beds-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let folder = dir.to_str().unwrap();
    let run = || {
        let f = Fmu::instantiate();
        unsafe {
            assert_eq!(
                fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()),
                fmi2OK
            );
        }
        assert_eq!(f.set_string("beds", folder), fmi2OK);
        assert_eq!(f.set_real("slope", 7.5), fmi2OK);
        f.init(1);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(
            unsafe { fmi2GetString(f.c, &vr("beds"), 1, &mut s) },
            fmi2OK
        );
        assert_eq!(unsafe { CStr::from_ptr(s) }.to_str().unwrap(), folder);
        let out = f.descend(0.0, 3, 1e-3);
        let settled = f.logged("settling bed ");
        let read = f.logged(&format!("settled bed read from {folder}"));
        (out, settled, read, f.messages())
    };
    let (first, settled, read, log) = run();
    assert!(settled && !read, "{log:?}");
    let files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        files.len() == 1 && files[0].extension().is_some_and(|x| x == "bed"),
        "{files:?}"
    );
    assert!(log
        .iter()
        .any(|m| m.contains(&format!("settled bed kept in {}", files[0].display()))));
    let (second, settled, read, log) = run();
    assert!(!settled && read, "{log:?}");
    assert_eq!(second, first);
    std::fs::remove_file(&files[0]).unwrap();
    let (third, settled, _, log) = run();
    assert!(settled, "a bed was kept in memory: {log:?}");
    assert_eq!(third, first);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A scaled scene (the study lander, a quarter-scale Froude model) is driven at full scale:
/// the master flies the 1,200 kg lander at 3.6 m/s in full-scale metres and seconds, and
/// reads full-scale newtons and joules. The library's model, stepped by hand in the model's
/// units (lengths a quarter, times and speeds half), is the reference: the FMU's force must
/// be 64 times its force, torque and energies 256 times, stroke and sinkage 4 times. The
/// analytic level keeps it cheap; the factors are the boundary's, the same at every level.
/// A saved state carries the scale: a fresh instance (of another scene) set to it goes on
/// at full scale.
#[test]
fn a_scaled_scene_is_driven_at_full_scale() {
    use touchdown::coupling::{Pose, Twist};
    use touchdown::fidelity::{Level, Model};
    use touchdown::scene::catalog::SceneParams;
    let f = Fmu::instantiate();
    assert_eq!(f.set_int("fidelity", 1), fmi2OK);
    assert_eq!(
        unsafe { fmi2SetDebugLogging(f.c, fmi2True, 0, std::ptr::null()) },
        fmi2OK
    );
    f.init_on("study-lander", 1);
    assert!(f.logged("driven at full scale"), "{:?}", f.messages());
    let mut m = Model::build_in(
        Level::Analytic,
        "study-lander",
        &SceneParams::default(),
        Default::default(),
        None,
    )
    .unwrap();
    let z0 = m.spec().start_pos[2];
    let rot = m.spec().start_rot;
    let (h, speed) = (2e-4, 3.6);
    let names = [
        "contact.force.z",
        "contact.torque.y",
        "buffer.stroke",
        "buffer.energy",
        "soil.energy",
        "soil.sinkage",
    ];
    // Full scale: tilted 2 deg about y so that the torque is not zero.
    let q = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.035, 0.0) * rot;
    let step = |f: &Fmu, k: usize| {
        let t = k as f64 * h;
        let z = z0 / 0.25 - speed * t;
        for (n, x) in [
            ("lander.pos.z", z),
            ("lander.rot.w", q.w),
            ("lander.rot.x", q.i),
            ("lander.rot.y", q.j),
            ("lander.rot.z", q.k),
            ("lander.vel.z", -speed),
        ] {
            assert_eq!(f.set_real(n, x), fmi2OK, "{n}");
        }
        let s = unsafe { fmi2DoStep(f.c, t, h, 1) };
        assert_eq!(s, fmi2OK, "{:?}", f.messages());
        f.get_reals(&names)
    };
    let mut last = vec![];
    let mut fmu = vec![];
    for k in 0..300 {
        let t = k as f64 * h;
        let pose = Pose {
            pos: [0.0, 0.0, 0.25 * (z0 / 0.25 - speed * t)],
            rot: q,
        };
        let twist = Twist {
            vel: [0.0, 0.0, -0.5 * speed],
            omega: [0.0; 3],
        };
        let o = m.do_step(0.5 * t, 0.5 * h, &pose, &twist, None).unwrap();
        last = vec![
            o.force[2],
            o.torque[1],
            o.stroke,
            o.buffer_energy,
            o.soil_energy,
            o.sinkage,
        ];
        fmu = step(&f, k);
    }
    let factors = [64.0, 256.0, 4.0, 256.0, 256.0, 4.0];
    assert!(
        last[0] > 0.0 && last[1] != 0.0 && last[2] > 0.0 && last[5] > 0.0,
        "{last:?}"
    );
    for ((x, y), (n, k)) in fmu.iter().zip(&last).zip(names.iter().zip(factors)) {
        assert!(
            (x - k * y).abs() <= 1e-9 * (k * y).abs(),
            "{n}: FMU {x}, model {y} x {k}"
        );
    }
    // The state carries the scale.
    let buf = serialized(&f);
    let a = step(&f, 300);
    let g = Fmu::instantiate();
    assert_eq!(set_serialized(&g, &buf), fmi2OK, "{:?}", g.messages());
    assert_eq!(step(&g, 300), a);
}

/// A fresh instance starts the lander where its scene does: the plain FMU at the default
/// scene's start (the study lander's centre of mass, at full scale), a variant whose
/// resources/default_scene.txt names cobweb-lander at that scene's 10.5 mm, as its own XML
/// says; fmi2Reset goes back to the same.
#[test]
fn a_fresh_instance_starts_the_lander_where_its_scene_does() {
    // Inputs can be read from initialization mode on (an input read builds nothing).
    let read_z = |f: &Fmu| {
        unsafe {
            assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(f.c), fmi2OK);
        }
        f.get_reals(&["lander.pos.z"])[0]
    };
    let plain = Fmu::instantiate();
    assert_eq!(read_z(&plain), touchdown_fmu::variables::DEFAULT_START_Z);
    let dir = std::env::temp_dir().join(format!("touchdown-fmi2-variant-{}", std::process::id()));
    let res = dir.join("resources");
    std::fs::create_dir_all(&res).unwrap();
    std::fs::write(res.join("default_scene.txt"), "cobweb-lander\n").unwrap();
    let guid = touchdown_fmu::variables::variant_guid("cobweb-lander").unwrap();
    let uri = format!("file://{}", res.display());
    let (f, msgs) = Fmu::try_instantiate(&guid, &uri, fmi2CoSimulation);
    let f = f.unwrap_or_else(|| panic!("{msgs:?}"));
    assert_eq!(read_z(&f), START_POS[2]);
    assert_eq!(f.set_real("lander.pos.z", 0.5), fmi2OK);
    assert_eq!(f.get_reals(&["lander.pos.z"])[0], 0.5);
    assert_eq!(unsafe { fmi2Reset(f.c) }, fmi2OK);
    assert_eq!(read_z(&f), START_POS[2]);
    drop(f);
    std::fs::remove_dir_all(&dir).unwrap();
}
