//! The packed FMUs through a third-party importer, fmi-rs (CATIA-Systems: the FMPy authors'
//! Rust library, the engine under the Modelica Association's fmusim): it unzips the archive,
//! parses and validates modelDescription.xml and loads `binaries/linux64/touchdown.so`
//! with libloading. Both FMUs' (and every cross-check variant's) model descriptions pass its
//! FMI 2.0 validation; its co-simulation `simulate` lands the tiny footpad from the
//! cross-check layout's input CSV and reproduces the packager's in-process reference run;
//! two instances side by side and from two threads, a step rolled back with get/set FMU
//! state, a serialized state round-tripped into a fresh instance, and reset and re-run, on
//! the tiny scene.
//!
//! Each test builds the FMU first (`cargo run --release -p fmu_build`, which takes seconds
//! once the beds are cached) unless `TOUCHDOWN_FMU` names one; where neither works it says
//! so on stderr and skips.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, LazyLock, OnceLock};

use fmi_rs::fmi2::log::DefaultLogger;
use fmi_rs::fmi2::types::{fmi2FMUstate, fmi2Status};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::ModelDescription;
use lander_interface::names::WRENCH;

const SPEED: f64 = 0.4; // m/s, constant descent
const H: f64 = 1e-3;
const TINY: &str = "footpad-regolith-tiny";
/// The largest difference `simulate_with_an_input_csv_reproduces_the_in_process_run`
/// allows, relative to each output's largest magnitude over the run. Not bit for bit: fmi-rs
/// interpolates the two input rows as v0 + s (v1 - v0) and steps by differences of
/// (k + 1) h, where the packager computed z0 - v t and stepped by h, an ulp apart; measured
/// 2.4e-12 (contact.torque.z, the output nearest zero), so 1e-10 leaves 40x.
const SIMULATE_TOL: f64 = 1e-10;
static OUTPUTS: LazyLock<Vec<&str>> = LazyLock::new(|| {
    let mut o = WRENCH.to_vec();
    o.extend(["energy.residual", "soil.sinkage"]);
    o
});

/// The packed FMU, built once per test binary; None (with the reason printed) where it
/// cannot be had.
fn fmu() -> Option<PathBuf> {
    static FMU: OnceLock<Option<PathBuf>> = OnceLock::new();
    FMU.get_or_init(|| {
        if let Some(p) = std::env::var_os("TOUCHDOWN_FMU") {
            let p = PathBuf::from(p);
            if p.exists() {
                return Some(p);
            }
            eprintln!("SKIP: TOUCHDOWN_FMU={} does not exist", p.display());
            return None;
        }
        // The workspace root, where fmu_build packs under target/fmu.
        let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
        let target = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .map(|p| if p.is_absolute() { p } else { root.join(p) })
            .unwrap_or_else(|| root.join("target"));
        let fmu = target.join("fmu").join("Touchdown.fmu");
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
        let built = Command::new(cargo)
            .current_dir(&root)
            .args(["run", "--release", "-q", "-p", "fmu_build"])
            .status();
        match built {
            Ok(s) if s.success() => {}
            Ok(s) => eprintln!("warning: fmu_build failed ({s}); using any FMU already packed"),
            Err(e) => eprintln!("warning: cannot run fmu_build ({e}); using any FMU already packed"),
        }
        if fmu.exists() {
            Some(fmu)
        } else {
            eprintln!(
                "SKIP: {} is not built and could not be built: run `cargo run --release -p fmu_build`",
                fmu.display()
            );
            None
        }
    })
    .clone()
}

macro_rules! require_fmu {
    () => {
        match fmu() {
            Some(p) => p,
            None => {
                eprintln!("SKIP: {}: no packed FMU", module_path!());
                return;
            }
        }
    };
}

struct Vrs {
    pos_z: u32,
    vel_z: u32,
    scene: u32,
    outputs: Vec<u32>,
}

fn vrs(md: &ModelDescription) -> Vrs {
    let vr = |name: &str| {
        md.variable_by_name(name)
            .unwrap_or_else(|_| panic!("{name} is not in the packed modelDescription.xml"))
            .valueReference
    };
    Vrs {
        pos_z: vr("lander.pos.z"),
        vel_z: vr("lander.vel.z"),
        scene: vr("scene"),
        outputs: OUTPUTS.iter().map(|n| vr(n)).collect(),
    }
}

/// Where the tiny scene starts the lander (its variant's start value of `lander.pos.z`;
/// Touchdown.fmu's is the default scene's).
fn z0() -> f64 {
    touchdown::scene::footpad::START_POS[2]
}

/// An FMU unzipped by fmi-rs into a folder of its own, and its parsed model description.
struct Import {
    dir: PathBuf,
    md: Arc<ModelDescription>,
}

impl Drop for Import {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn unzip(path: &Path) -> Import {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "touchdown-fmi-rs-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    fmi_rs::zip::extract_zip_archive(path, &dir)
        .unwrap_or_else(|e| panic!("fmi-rs unzips {}: {e}", path.display()));
    let md = ModelDescription::from_path(&dir.join("modelDescription.xml"))
        .unwrap_or_else(|e| panic!("fmi-rs parses {}: {e}", path.display()));
    Import {
        dir,
        md: Arc::new(md),
    }
}

fn fmi_version(imp: &Import) -> String {
    fmi_rs::model_description::peek_fmi_version(&imp.dir.join("modelDescription.xml"))
        .expect("fmiVersion")
}

fn import(path: &Path) -> Import {
    let imp = unzip(path);
    assert_eq!(imp.md.guid, touchdown_fmu::variables::DESCRIPTION.guid());
    assert!(imp.md.coSimulation.is_some());
    imp
}

fn ok(s: fmi2Status, what: &str) {
    assert_eq!(s, fmi2Status::Ok, "{what}");
}

/// fmi2Instantiate of the imported FMU's co-simulation model under its own GUID.
fn try_instantiate(imp: &Import, name: &str) -> Result<Arc<FMU2<CS>>, String> {
    let cs = imp.md.coSimulation.as_ref().expect("co-simulation");
    FMU2::<CS>::new(
        &imp.dir,
        &cs.modelIdentifier,
        name,
        &imp.md.guid,
        false,
        false,
        false,
        Arc::new(DefaultLogger::default()),
        true,
    )
    .map_err(|e| e.to_string())
}

fn instantiate(imp: &Import, name: &str) -> Arc<FMU2<CS>> {
    try_instantiate(imp, name).expect("fmi2Instantiate through fmi-rs")
}

fn initialized(imp: &Import, name: &str) -> Arc<FMU2<CS>> {
    let s = instantiate(imp, name);
    init(&s, &vrs(&imp.md));
    s
}

fn init(s: &FMU2<CS>, v: &Vrs) {
    ok(s.setupExperiment(None, 0.0, None), "fmi2SetupExperiment");
    ok(s.setString(&[v.scene], &[TINY]), "fmi2SetString scene");
    ok(s.enterInitializationMode(), "fmi2EnterInitializationMode");
    ok(s.exitInitializationMode(), "fmi2ExitInitializationMode");
}

/// `n` steps of the constant-speed descent from `k0`; the outputs after each step.
fn steps(s: &FMU2<CS>, v: &Vrs, k0: usize, n: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(n);
    for k in k0..k0 + n {
        let t = k as f64 * H;
        ok(
            s.setReal(&[v.pos_z, v.vel_z], &[z0() - SPEED * t, -SPEED]),
            "fmi2SetReal",
        );
        ok(s.doStep(t, H, 0), "fmi2DoStep");
        let mut y = vec![0.0; v.outputs.len()];
        ok(s.getReal(&v.outputs, &mut y), "fmi2GetReal");
        out.push(y);
    }
    out
}

fn get_state(s: &FMU2<CS>) -> fmi2FMUstate {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    ok(s.getFMUstate(&mut st), "fmi2GetFMUstate");
    assert!(!st.is_null());
    st
}

fn serialize(s: &FMU2<CS>, st: fmi2FMUstate) -> Vec<u8> {
    let mut n = 0usize;
    ok(
        s.serializedFMUstateSize(st, &mut n),
        "fmi2SerializedFMUstateSize",
    );
    let mut bytes = vec![0u8; n];
    ok(s.serializeFMUstate(st, &mut bytes), "fmi2SerializeFMUstate");
    bytes
}

fn deserialize(s: &FMU2<CS>, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    match s.deSerializeFMUstate(bytes, &mut st) {
        fmi2Status::Ok => Ok(st),
        e => Err(e),
    }
}

/// Bitwise equality (NaN-safe), with the first difference in the message.
fn assert_same(a: &[Vec<f64>], b: &[Vec<f64>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: step counts");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        for (i, (p, q)) in x.iter().zip(y).enumerate() {
            assert!(
                p.to_bits() == q.to_bits(),
                "{what}: step {k}, {}: {p} vs {q}",
                OUTPUTS[i]
            );
        }
    }
}

fn assert_touches_down(run: &[Vec<f64>]) {
    let fz = run.last().unwrap()[2];
    assert!(
        fz > 1.0,
        "no upward contact force after the descent: {fz} N"
    );
}

/// Every FMU fmu_build packs: Touchdown.fmu, LanderBody.fmu and the cross-check variants.
fn packed_fmus(touchdown: &Path) -> Vec<PathBuf> {
    let dir = touchdown.parent().unwrap();
    let mut v = vec![touchdown.to_path_buf(), dir.join("LanderBody.fmu")];
    let base = dir.join("crosscheck/fmus/2.0/cs/linux64/Touchdown");
    for version in std::fs::read_dir(&base).into_iter().flatten().flatten() {
        for model in std::fs::read_dir(version.path())
            .into_iter()
            .flatten()
            .flatten()
        {
            let name = model.file_name().to_string_lossy().into_owned();
            v.push(model.path().join(format!("{name}.fmu")));
        }
    }
    v
}

#[test]
fn every_packed_model_description_passes_fmi_rs_validation() {
    let path = require_fmu!();
    let fmus = packed_fmus(&path);
    assert!(
        fmus.len() >= 5,
        "Touchdown, LanderBody, three cross-check models: {fmus:?}"
    );
    let mut guids = std::collections::HashSet::new();
    for fmu in &fmus {
        let imp = unzip(fmu);
        let problems: Vec<String> = imp.md.validate().into_iter().map(|p| p.message).collect();
        assert!(problems.is_empty(), "{}: {problems:?}", fmu.display());
        assert_eq!(fmi_version(&imp), "2.0", "{}", fmu.display());
        let cs = imp.md.coSimulation.as_ref().expect("co-simulation");
        let lib = imp
            .dir
            .join("binaries/linux64")
            .join(format!("{}.so", cs.modelIdentifier));
        assert!(lib.is_file(), "{}: no {}", fmu.display(), lib.display());
        assert!(
            guids.insert(imp.md.guid.clone()),
            "{}: GUID shared",
            fmu.display()
        );
        // fmi-rs loads the binary and instantiates it under that GUID.
        let s = try_instantiate(&imp, "validate")
            .unwrap_or_else(|e| panic!("{}: fmi2Instantiate: {e}", fmu.display()));
        assert_eq!(s.getVersion(), "2.0");
    }
}

/// fmi-rs's co-simulation `simulate` (fmusim's loop: start values, setup, initialization,
/// then steps of the output interval with the input CSV interpolated linearly) on the
/// cross-check layout's FootpadRegolithTiny model, against `_ref.csv`, which the packager
/// wrote from its in-process run of the same exports with the same inputs.
#[test]
fn simulate_with_an_input_csv_reproduces_the_in_process_run() {
    use fmi_rs::sim::fmi2::{
        cs::simulate, csv::read_csv, input::StaticInput, recorder::Recorder, SimulationSettings,
        Trajectories,
    };
    let path = require_fmu!();
    let model = "FootpadRegolithTiny";
    let dir = packed_fmus(&path)
        .into_iter()
        .find(|p| p.file_stem().is_some_and(|s| s == model))
        .expect("the cross-check layout holds FootpadRegolithTiny")
        .parent()
        .unwrap()
        .to_path_buf();
    let imp = unzip(&dir.join(format!("{model}.fmu")));
    let read = |name: String| {
        std::fs::read_to_string(dir.join(&name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let opt: std::collections::HashMap<String, f64> = read(format!("{model}_ref.opt"))
        .lines()
        .filter_map(|l| l.split_once(','))
        .map(|(k, v)| (k.trim().to_string(), v.trim().parse().unwrap()))
        .collect();
    let input = read_csv(read(format!("{model}_in.csv")).as_bytes(), imp.md.clone())
        .expect("fmi-rs reads the input CSV");
    let reference = read(format!("{model}_ref.csv"));
    let mut lines = reference.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|n| n.trim_matches('"').to_string())
        .collect();
    let want: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let indices = names
        .iter()
        .map(|n| imp.md.variable_index_by_name(n).unwrap())
        .collect();
    // fmi-rs's `simulate` takes its recorder (a RefCell inside, so not Sync) as an Arc; the
    // run stays on this thread.
    #[allow(clippy::arc_with_non_send_sync)]
    let recorder = Arc::new(Recorder::new(Trajectories::new(imp.md.clone(), indices)));
    let settings = SimulationSettings {
        unzipdir: imp.dir.clone(),
        model_description: imp.md.clone(),
        start_time: opt["StartTime"],
        stop_time: opt["StopTime"],
        logging_on: false,
        set_stop_time: true,
        output_interval: opt["StepSize"],
        log_time_scale: false,
        tolerance: opt["RelTol"],
        set_tolerance: false,
        start_values: vec![],
        log_fmi_calls: false,
        input_file: None,
        early_return_allowed: false,
        event_mode_used: false,
        log_file: None,
        initial_fmu_state_file: None,
        final_fmu_state_file: None,
    };
    simulate(
        &settings,
        Some(Arc::new(StaticInput::new(input, opt["RelTol"]))),
        recorder.clone(),
    )
    .expect("fmi-rs simulates the landing");
    let got = recorder.trajectories.borrow();
    assert_eq!(got.time.len(), want.len(), "rows");
    let mut worst = (0.0f64, String::new());
    for (j, name) in names.iter().enumerate() {
        let scale = want.iter().map(|r| r[j + 1].abs()).fold(0.0, f64::max);
        for (k, row) in want.iter().enumerate() {
            assert_eq!(got.time[k], row[0], "time of row {k}");
            let y = got.rows[k][j].to_f64().unwrap();
            let d = (y - row[j + 1]).abs() / scale.max(f64::MIN_POSITIVE);
            if d > worst.0 {
                worst = (
                    d,
                    format!("{name} at t = {}: {y} vs {}", row[0], row[j + 1]),
                );
            }
        }
    }
    eprintln!(
        "fmi-rs simulate vs the in-process run: worst {:e} ({})",
        worst.0, worst.1
    );
    assert!(worst.0 <= SIMULATE_TOL, "{}", worst.1);
    let fz = names.iter().position(|n| n == "contact.force.z").unwrap();
    assert!(want.last().unwrap()[fz + 1] > 1.0, "the reference lands");
}

#[test]
fn loads_through_fmi_rs() {
    let path = require_fmu!();
    let imp = import(&path);
    assert_eq!(fmi_version(&imp), "2.0");
    assert_eq!(imp.md.modelName, "Touchdown");
    let s = instantiate(&imp, "probe");
    assert_eq!(s.getVersion(), "2.0");
    assert_eq!(s.getTypesPlatform(), "default");
    init(&s, &vrs(&imp.md));
    ok(s.terminate(), "fmi2Terminate");
}

#[test]
fn two_instances_side_by_side_agree() {
    let path = require_fmu!();
    let imp = import(&path);
    let v = vrs(&imp.md);
    let a = initialized(&imp, "a");
    let b = initialized(&imp, "b");
    // Interleaved: a step of a, then a step of b, so each sees the other's calls in between.
    let (mut ra, mut rb) = (Vec::new(), Vec::new());
    for k in 0..8 {
        ra.extend(steps(&a, &v, k, 1));
        rb.extend(steps(&b, &v, k, 1));
    }
    assert_touches_down(&ra);
    assert_same(&ra, &rb, "two interleaved instances");
}

#[test]
fn instances_on_two_threads_agree() {
    let path = require_fmu!();
    let imp = import(&path);
    let v = vrs(&imp.md);
    let serial = steps(&initialized(&imp, "serial"), &v, 0, 8);
    // Each thread imports the same archive itself (its own unzip, the same library file
    // name): the instances run at once in one process.
    let runs: Vec<Vec<Vec<f64>>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..2)
            .map(|i| {
                let path = path.clone();
                sc.spawn(move || {
                    let imp = import(&path);
                    let v = vrs(&imp.md);
                    let s = initialized(&imp, &format!("thread{i}"));
                    let r = steps(&s, &v, 0, 8);
                    ok(s.terminate(), "fmi2Terminate");
                    r
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in &runs {
        assert_same(&serial, r, "an instance on its own thread");
    }
}

#[test]
fn rollback_with_get_set_fmu_state_is_exact() {
    let path = require_fmu!();
    let imp = import(&path);
    let v = vrs(&imp.md);
    let a = initialized(&imp, "a");
    steps(&a, &v, 0, 5);
    let mut st = get_state(&a);
    let first = steps(&a, &v, 5, 3);
    ok(a.setFMUstate(st), "fmi2SetFMUstate");
    let again = steps(&a, &v, 5, 3);
    assert_touches_down(&first);
    assert_same(&first, &again, "rolled back and stepped again");
    // A single step rolled back many times gives the same answer each time.
    for _ in 0..3 {
        ok(a.setFMUstate(st), "fmi2SetFMUstate");
        assert_same(&first[..1], &steps(&a, &v, 5, 1), "one step, rolled back");
    }
    ok(a.freeFMUstate(&mut st), "fmi2FreeFMUstate");
}

#[test]
fn serialized_state_round_trips_into_a_fresh_instance() {
    let path = require_fmu!();
    let imp = import(&path);
    let v = vrs(&imp.md);
    let a = initialized(&imp, "a");
    steps(&a, &v, 0, 5);
    let mut st = get_state(&a);
    let bytes = serialize(&a, st);
    ok(a.freeFMUstate(&mut st), "fmi2FreeFMUstate");
    assert!(!bytes.is_empty());
    let expect = steps(&a, &v, 5, 4);
    // A fresh instance (instantiated and initialized, never stepped) takes the state.
    let b = initialized(&imp, "fresh");
    let sb = deserialize(&b, &bytes).expect("fmi2DeSerializeFMUstate");
    ok(b.setFMUstate(sb), "fmi2SetFMUstate of a deserialized state");
    assert_same(
        &expect,
        &steps(&b, &v, 5, 4),
        "deserialized into a fresh instance",
    );
    // So does one from another import of the same archive.
    let imp2 = import(&path);
    let c = initialized(&imp2, "other-import");
    let sc = deserialize(&c, &bytes).expect("fmi2DeSerializeFMUstate");
    ok(c.setFMUstate(sc), "fmi2SetFMUstate");
    assert_same(
        &expect,
        &steps(&c, &v, 5, 4),
        "deserialized through another import",
    );
    // A damaged state is refused.
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x55;
    assert!(deserialize(&c, &bad).is_err(), "a damaged state is refused");
}

#[test]
fn reset_and_rerun_repeats_the_run() {
    let path = require_fmu!();
    let imp = import(&path);
    let v = vrs(&imp.md);
    let a = initialized(&imp, "a");
    let first = steps(&a, &v, 0, 8);
    ok(a.terminate(), "fmi2Terminate");
    ok(a.reset(), "fmi2Reset");
    init(&a, &v);
    assert_same(&first, &steps(&a, &v, 0, 8), "reset and re-run");
    // Reset straight from stepping, without terminate.
    ok(a.reset(), "fmi2Reset while stepping");
    init(&a, &v);
    assert_same(
        &first,
        &steps(&a, &v, 0, 8),
        "reset from stepping and re-run",
    );
    ok(a.terminate(), "fmi2Terminate");
}
