"""Touchdown.fmu through real importers: fmpy validate and simulate, fmutool -check, and
fmpy's FMU2Slave for states, reset and two instances. Run by tests/fmpy/run.sh."""

import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
BIN = pathlib.Path(sys.executable).parent
SPEED = 0.4  # m/s, constant descent
TINY = {"scene": "footpad-regolith-tiny"}
DEFAULT_SCENE = "study-lander"

# Every FMI 2.0 common and co-simulation function, and nothing else, is exported.
EXPORTS = sorted(
    """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate fmi2FreeInstance
    fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode fmi2Terminate
    fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal
    fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate
    fmi2FreeFMUstate fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
    fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
    fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
    fmi2GetBooleanStatus fmi2GetStringStatus""".split()
)


def run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def md():
    assert FMU.exists(), f"{FMU} missing: run `cargo run --release -p fmu_build`"
    return read_model_description(str(FMU))


def start_z(scene="footpad-regolith-tiny"):
    """Where `scene` starts the lander (the start value of its own FMU variant's lander.pos.z;
    Touchdown.fmu's is its default scene's)."""
    from touchdown_tools.land import start_z as scene_start_z
    return scene_start_z(UNZIPPED, scene)


def descent_input(stop, scene="footpad-regolith-tiny", speed=SPEED):
    """fmpy input for a descent at `speed` from `scene`'s start height until `stop`."""
    z0 = start_z(scene)
    return np.array(
        [(0.0, z0, -speed), (stop, z0 - speed * stop, -speed)],
        dtype=[("time", float), ("lander.pos.z", float), ("lander.vel.z", float)],
    )


def test_fmpy_validate():
    r = run(BIN / "fmpy", "validate", FMU)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr


def test_fmutool_check():
    r = run(BIN / "fmutool", "-input", FMU, "-check")
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out, out
    assert "ERROR" not in out, out


def test_exports_exactly_the_fmi_functions(tmp_path):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not installed")
    with zipfile.ZipFile(FMU) as z:
        so = tmp_path / "touchdown.so"
        so.write_bytes(z.read("binaries/linux64/touchdown.so"))
    r = run(nm, "-D", "--defined-only", so)
    names = sorted(line.split()[-1] for line in r.stdout.splitlines() if line.strip())
    assert names == EXPORTS


LANDER_BODY = FMU.parent / "LanderBody.fmu"


def test_lander_body_validates_and_exports_exactly_the_fmi_functions(tmp_path):
    assert LANDER_BODY.exists(), f"{LANDER_BODY} missing: run `cargo run --release -p fmu_build`"
    r = run(BIN / "fmpy", "validate", LANDER_BODY)
    assert r.returncode == 0 and "No problems found" in r.stdout, r.stdout + r.stderr
    r = run(BIN / "fmutool", "-input", LANDER_BODY, "-check")
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out, out
    assert "ERROR" not in out, out
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not installed")
    with zipfile.ZipFile(LANDER_BODY) as z:
        so = tmp_path / "lander_body.so"
        so.write_bytes(z.read("binaries/linux64/lander_body.so"))
    r = run(nm, "-D", "--defined-only", so)
    names = sorted(line.split()[-1] for line in r.stdout.splitlines() if line.strip())
    assert names == EXPORTS, "no touchdown symbols, nothing but FMI 2.0"


INPUTS = [
    "lander.pos.x", "lander.pos.y", "lander.pos.z",
    "lander.rot.w", "lander.rot.x", "lander.rot.y", "lander.rot.z",
    "lander.vel.x", "lander.vel.y", "lander.vel.z",
    "lander.omega.x", "lander.omega.y", "lander.omega.z",
]


def descent_csv(path, z0, stop):
    # Two rows: fmpy interpolates continuous inputs linearly, so pos.z = z0 - v t exactly.
    def row(t):
        return [t, 0.0, 0.0, z0 - SPEED * t, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -SPEED, 0.0, 0.0, 0.0]

    lines = [",".join(["time"] + INPUTS)] + [",".join(repr(x) for x in row(t)) for t in (0.0, stop)]
    path.write_text("\n".join(lines) + "\n")


def check_descent(res, h):
    t = res["time"]
    fz = res["contact.force.z"]
    # Touchdown after 0.5 mm at 0.4 m/s; the output at t is the mean over [t - h, t].
    assert fz[0] == 0.0 and np.all(fz[t <= 1.2e-3] == 0.0), fz[:3]
    assert fz[-1] > 10.0, f"no upward force at the end: {fz[-1]} N"
    assert np.all(fz > -1e-6), "the ground only pushes"
    late = t > 0.5 * t[-1]
    assert np.all(np.abs(res["contact.force.x"][late]) < 0.3 * fz[late])
    assert np.all(np.abs(res["contact.force.y"][late]) < 0.3 * fz[late])
    work = np.sum(fz[1:] * SPEED * h)
    assert abs(res["energy.residual"][-1]) < 0.05 * work, (res["energy.residual"][-1], work)
    sink = res["soil.sinkage"][-1]
    expect = SPEED * t[-1] - 0.0005
    assert abs(sink - expect) < 1e-4, (sink, expect)
    assert np.all(np.diff(res["soil.energy"]) >= -1e-12)
    assert np.all(res["dem.substeps"][1:] >= 1)


def test_simulate_constant_speed_descent_cli(md, tmp_path):
    stop, h = 0.03, 1e-3
    inp = tmp_path / "descent_in.csv"
    descent_csv(inp, start_z(), stop)
    out = tmp_path / "descent_out.csv"
    r = run(
        BIN / "fmpy", "simulate", FMU,
        "--stop-time", stop, "--step-size", h, "--output-interval", h,
        "--input-file", inp, "--output-file", out,
        "--start-values", "scene", "footpad-regolith-tiny",
    )
    assert r.returncode == 0, r.stdout + r.stderr
    res = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert abs(res["time"][-1] - stop) < 1e-9, "runs to the stop time"
    check_descent(res, h)


def test_each_fmu_starts_its_lander_where_its_scene_does(md):
    """The start value of lander.pos.z is the scene's start height: Touchdown.fmu's the
    default scene's (the study lander's centre of mass, 1.13 m up at full scale), each
    variant's (the cross-check layout's, the SSP's cobweb lander) its own scene's, and the
    fmpy master's start_z reads the same from the shipped scene files."""
    def z(m):
        return next(float(v.start) for v in m.modelVariables if v.name == "lander.pos.z")

    scene = next(v.start for v in md.modelVariables if v.name == "scene")
    assert scene == DEFAULT_SCENE
    assert z(md) == pytest.approx(start_z(DEFAULT_SCENE), abs=1e-12)
    assert 1.0 < z(md) < 1.3, "the study lander's centre of mass, at full scale"
    variants = list(FMU.parent.glob("crosscheck/**/*.fmu")) + [FMU.parent / "Touchdown-cobweb-lander.fmu"]
    assert len(variants) >= 4, variants
    for f in variants:
        m = read_model_description(str(f))
        s = next(v.start for v in m.modelVariables if v.name == "scene")
        assert s != DEFAULT_SCENE, f
        assert z(m) == pytest.approx(start_z(s), abs=1e-12), (f, s)
        assert z(m) == pytest.approx(0.0105, abs=1e-12), (f, s)


def test_default_scene_loads_its_shipped_bed(md, tmp_path):
    logs = []

    def logger(env, name, status, category, message):
        logs.append(message.decode())

    # At the study's 3.6 m/s: 36 mm down, the footplate 2 mm above the bed at the start. (At
    # 0.4 m/s the web would still hang from the lander, its weight the only force, when the
    # run ends: the footplate meets the bed 5 ms in and the time-scaled foil is slow to load.)
    stop, h = 0.01, 1e-3
    inp = descent_input(stop, DEFAULT_SCENE, speed=3.6)
    res = simulate_fmu(
        str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
        debug_logging=True, logger=logger,
    )
    ready = [m for m in logs if m.startswith(f"scene '{DEFAULT_SCENE}'") and " ready in " in m]
    assert ready, logs
    seconds = float(ready[0].split("ready in ")[1].split(" s")[0])
    assert seconds < 5.0, f"the shipped bed should load, not settle: {ready[0]}"
    assert res["particles.active"][-1] > 1000
    # The bed and the web push the 1,200 kg lander up: more than its lunar weight.
    assert res["contact.force.z"][-1] > 1200.0 * 1.62, res["contact.force.z"]


def slave(md, name="a"):
    s = FMU2Slave(
        guid=md.guid, unzipDirectory=UNZIPPED, modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.setString([vr(md, "scene")], ["footpad-regolith-tiny"])
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


def vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def steps(md, s, t0, n, h=1e-3):
    z0, out = start_z(), []
    refs = [vr(md, n_) for n_ in ("contact.force.x", "contact.force.y", "contact.force.z", "energy.residual")]
    for k in range(n):
        t = t0 + k * h
        s.setReal([vr(md, "lander.pos.z"), vr(md, "lander.vel.z")], [z0 - SPEED * t, -SPEED])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h, noSetFMUStatePriorToCurrentPoint=False)
        out.append(s.getReal(refs))
    return out


UNZIPPED = None


@pytest.fixture(scope="module", autouse=True)
def unzipped(tmp_path_factory):
    global UNZIPPED
    from fmpy import extract

    UNZIPPED = extract(str(FMU), str(tmp_path_factory.mktemp("fmu")))
    yield


def test_two_instances_states_reset(md):
    a, b = slave(md, "a"), slave(md, "b")
    steps(md, a, 0.0, 5)
    ra = steps(md, b, 0.0, 5)
    # Rollback: save, step, restore, step again: identical.
    st = a.getFMUstate()
    x = steps(md, a, 0.005, 3)
    a.setFMUstate(st)
    y = steps(md, a, 0.005, 3)
    assert x == y
    # Serialized into the other instance, which then continues the same way.
    blob = a.serializeFMUstate(st)
    a.freeFMUstate(st)
    st_b = b.deSerializeFMUstate(blob)
    b.setFMUstate(st_b)
    b.freeFMUstate(st_b)
    assert steps(md, b, 0.005, 3) == x
    # Reset and rerun.
    b.reset()
    b.setupExperiment(startTime=0.0)
    b.setString([vr(md, "scene")], ["footpad-regolith-tiny"])
    b.enterInitializationMode()
    b.exitInitializationMode()
    assert steps(md, b, 0.0, 5) == ra
    for s in (a, b):
        s.terminate()
        s.freeInstance()


@pytest.mark.parametrize("slope", [10.0, -10.0])
def test_slope_settles_a_new_bed_and_pushes_up(md, slope):
    # A slope other than the shipped beds' settles a bed under tilted gravity at
    # initialization. The tiny bed has some six grains across the pad, too coarse for the
    # sign of the lateral force to follow the slope; that check belongs to a full bed.
    stop, h = 0.03, 1e-3
    inp = descent_input(stop)
    res = simulate_fmu(
        str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
        start_values={"scene": "footpad-regolith-tiny", "slope": slope},
    )
    fx, fz = res["contact.force.x"], res["contact.force.z"]
    assert fz[0] == 0.0 and fz[-1] > 10.0
    assert np.all(np.abs(fx[1:]) < 0.5 * fz[1:] + 1e-9), (fx, fz)


def test_shipped_materials_are_the_scenes_foils(tmp_path):
    """resources/materials/*.toml must be the very foils the built-in scenes use: a small
    compression with the shipped file gives the same curve, bit for bit, as one with the
    built-in material of that name."""
    exe = ROOT / "target" / "release" / "touchdown"
    if not exe.exists():
        pytest.skip("target/release/touchdown not built")
    foils = {"al5052-lander": "1", "al5052-study": "2"}  # foil: its particles per side
    with zipfile.ZipFile(FMU) as z:
        names = [n for n in z.namelist() if n.startswith("resources/materials/")]
        assert sorted(names) == ["resources/materials/al5052-brittle.toml",
                                 "resources/materials/al5052-lander.toml",
                                 "resources/materials/al5052-study.toml"], names
        for foil in foils:
            (tmp_path / f"{foil}.toml").write_bytes(z.read(f"resources/materials/{foil}.toml"))
    for foil, per_side in foils.items():
        runs = {}
        for label, material in (("file", tmp_path / f"{foil}.toml"), ("builtin", foil)):
            r = subprocess.run(
                [str(exe), "compress", "--core", "3/8-.002", "--resolution", per_side,
                 "--footprint-mm", "20", "--height-mm", "17", "--strain", "0.05", "--samples",
                 "10", "--frames", "0", "--material", str(material), "--json", "--out",
                 str(tmp_path / f"{foil}-{label}")],
                capture_output=True, text=True, timeout=300, cwd=tmp_path)
            assert r.returncode == 0, r.stderr
            runs[label] = (tmp_path / f"{foil}-{label}" / "curve.csv").read_text()
        assert runs["file"] == runs["builtin"], foil


def test_shipped_scene_files_are_the_built_in_scenes(md, tmp_path):
    """resources/scenes/*.toml are the built-in scenes as files: every built-in one is there,
    and a descent through fmpy on the shipped footpad-regolith-tiny.toml, named by its path,
    gives the built-in scene's outputs bit for bit; a copy with a misspelt key is refused, the
    log naming the key."""
    with zipfile.ZipFile(FMU) as z:
        names = sorted(n for n in z.namelist() if n.startswith("resources/scenes/"))
        (tmp_path / "pad.toml").write_bytes(z.read("resources/scenes/footpad-regolith-tiny.toml"))
    assert names == sorted(
        f"resources/scenes/{s}.toml"
        for s in ("study-lander", "cobweb-lander", "cobweb-lander-tiny", "footpad-regolith",
                  "footpad-regolith-tiny", "hex-block", "four-leg-lander",
                  "four-leg-cobweb-lander")
    ), names
    stop, h = 0.01, 1e-3
    inp = descent_input(stop)
    out = {}
    for label, scene in (("file", str(tmp_path / "pad.toml")), ("builtin", "footpad-regolith-tiny")):
        res = simulate_fmu(
            str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
            start_values={"scene": scene},
        )
        out[label] = res
    assert out["file"]["contact.force.z"][-1] > 0.0
    for name in ("contact.force.z", "soil.sinkage", "energy.residual"):
        assert np.array_equal(out["file"][name], out["builtin"][name]), name

    bad = tmp_path / "bad.toml"
    bad.write_text((tmp_path / "pad.toml").read_text().replace("size", "sise"))
    # Through simulate_fmu with a logger of our own: fmpy's default callbacks route the
    # message through a logger proxy that an earlier simulate_fmu(logger=...) leaves
    # pointing at a freed Python callback, and the error message would land there.
    logs = []

    def logger(env, name, status, category, message):
        logs.append(message.decode())

    with pytest.raises(Exception):
        simulate_fmu(
            str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
            start_values={"scene": str(bad)}, debug_logging=True, logger=logger,
        )
    assert any("unknown field `sise`" in m for m in logs), logs


def test_engine_warnings_reach_fmpys_logger(md, tmp_path):
    """The engine's own warnings (here a pour cut short: a laid-out bed given 0.06 s to
    settle, whose grains fall for about a second) reach the importer's logger through the
    built library, as fmi2Warning under logStatusWarning, and the run goes on."""
    scene = tmp_path / "unsettled.toml"
    scene.write_text(
        "[bed]\npad_radius_m = 0.03\nzones = [\n{ grain_radius_m = 0.005 }\n]\nsettle_s = 0.06\n"
    )
    logs = []

    def logger(env, name, status, category, message):
        logs.append((status, category.decode(), message.decode()))

    stop, h = 0.005, 1e-3
    inp = descent_input(stop)
    res = simulate_fmu(
        str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
        # A fresh bed cache: the warning comes with the settle (a read only notes it).
        start_values={"scene": str(scene), "beds": str(tmp_path / "beds")},
        debug_logging=True, logger=logger,
    )
    assert abs(res["time"][-1] - stop) < 1e-9, "the run goes on"
    warned = [m for m in logs if "had not settled" in m[2]]
    assert warned, logs
    status, category, message = warned[0]
    assert status == 1 and category == "logStatusWarning", warned[0]
    assert "settle_s" in message, message


# What Touchdown logged to the slaves of slave_at: (status, category). Their logger is a
# ctypes callback of this module's, kept alive here, not fmpy's default one, which goes
# through a logger proxy that an earlier simulate_fmu(logger=...) leaves pointing at a freed
# callback; the message itself is the "%s" format's variadic argument, which ctypes does not
# pass on.
LOGGED = []


def _log(env, name, status, category, fmt):
    LOGGED.append((status, category.decode()))


def _callbacks():
    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(_log)
    cb.allocateMemory = defaultCallbacks.allocateMemory
    cb.freeMemory = defaultCallbacks.freeMemory
    return cb


CALLBACKS = _callbacks()


def slave_at(md, name, fidelity):
    s = FMU2Slave(
        guid=md.guid, unzipDirectory=UNZIPPED, modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate(callbacks=CALLBACKS)
    s.setupExperiment(startTime=0.0)
    s.setString([vr(md, "scene")], ["footpad-regolith-tiny"])
    s.setInteger([vr(md, "fidelity")], [fidelity])
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


def test_states_by_the_standard_through_fmpy(md):
    """Through fmpy: an analytic state serialized into a coarse instance makes it analytic and
    it continues as the saving instance does; damaged bytes are refused and the instance steps
    on unchanged; a step too long for the engine is fmi2Discard with fmi2LastSuccessfulTime at
    its start, and a smaller step from there succeeds; a state still held at freeInstance is
    the library's to free."""
    from fmpy.fmi1 import FMICallException

    a, b = slave_at(md, "a", 1), slave_at(md, "b", 2)
    fid = vr(md, "fidelity")
    steps(md, a, 0.0, 3)
    blob = a.serializeFMUstate(a.getFMUstate())
    cont = steps(md, a, 0.003, 3)
    st = b.deSerializeFMUstate(blob)
    b.setFMUstate(st)
    b.freeFMUstate(st)
    assert b.getInteger([fid]) == [1]
    assert steps(md, b, 0.003, 3) == cont

    bad = bytearray(blob)
    bad[len(bad) // 2] ^= 0x20
    with pytest.raises(FMICallException):
        b.deSerializeFMUstate(bytes(bad))
    assert LOGGED[-1] == (3, "logStatusError"), LOGGED
    assert steps(md, b, 0.006, 2) == steps(md, a, 0.006, 2)

    with pytest.raises(FMICallException) as e:
        b.doStep(currentCommunicationPoint=0.008, communicationStepSize=1e4)
    assert e.value.status == 2, e.value  # fmi2Discard
    assert b.getRealStatus(2) == 0.008  # fmi2LastSuccessfulTime
    assert b.getStatus(0) == 2  # fmi2DoStepStatus: the discarded step
    assert LOGGED[-1] == (2, "logStatusWarning"), LOGGED  # logged with no category on
    b.doStep(currentCommunicationPoint=0.008, communicationStepSize=1e-3)
    a.doStep(currentCommunicationPoint=0.008, communicationStepSize=1e-3)
    refs = [vr(md, "contact.force.z"), vr(md, "energy.residual")]
    assert b.getReal(refs) == a.getReal(refs)

    a.getFMUstate()  # held, not freed: freeInstance frees it
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_two_rate_parameter(md, tmp_path):
    """`two_rate` at its automatic setting on the tiny cobweb lander lands as single rate
    does: the same prescribed descent, so the same sinkage, and a contact force whose mean
    over the run agrees within 5% (the bound the landing speed-up holds its answers to;
    the slow contacts change only how finely the grains' contacts are stepped). Its
    refusals are checked in touchdown_fmu/tests/fmi2_exports.rs, where the messages can be
    read (a logger given to simulate_fmu here would leave fmpy's default one dangling for
    the tests after it)."""
    stop, h = 0.02, 1e-3
    inp = descent_input(stop, "cobweb-lander-tiny")

    def land(two_rate):
        return simulate_fmu(
            str(FMU), stop_time=stop, step_size=h, output_interval=h, input=inp,
            start_values={"scene": "cobweb-lander-tiny", "two_rate": two_rate},
        )

    single, auto = land(1), land(0)
    f1, f0 = single["contact.force.z"], auto["contact.force.z"]
    assert f1.mean() > 10.0, f1
    assert abs(f0.mean() / f1.mean() - 1.0) < 0.05, (f0.mean(), f1.mean())
    assert abs(auto["soil.sinkage"][-1] - single["soil.sinkage"][-1]) < 1e-3
    # Each communication step ends on a slow step: its sub-steps are a whole number of slow
    # steps, at least as many as single rate takes.
    assert np.all(auto["dem.substeps"][1:] >= single["dem.substeps"][1:])
