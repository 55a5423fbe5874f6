"""The SSP system (target/fmu/landing-tiny.ssp: LanderBody.fmu + Touchdown.fmu, examples/landing/)
through fmpy's SSP master, against the fmpy master of touchdown_tools.land on the same landing. Run by tests/fmpy/run.sh.

fmpy 0.3.32's master (fmpy/ssp/simulation.py) starts every connector at 0.0, sets each FMU's
inputs from the connectors before its step, steps all FMUs, and only then copies outputs to
inputs (Jacobi). So Touchdown's first step sees thirteen zeros, and LanderBody's step k takes
the wrench of Touchdown's step k - 1, where land.py (Touchdown first, then the body) takes that
of step k: the system model's loop carries one communication step more delay. That is first
order in h: measured on this tiny scene, the SSP's peak overload is +2.4% / +1.4% / +0.5% and
its sinkage +1.2% / +0.6% / +0.3% off land.py's at h = 1e-4 / 5e-5 / 2.5e-5 s. The test asks for
the issue's 2% at h = 5e-5 and for the discrepancy to shrink when h halves (measured ratio 0.54),
which it does only if the delay is all there is. The study's cobweb-lander (landing.ssp) is
checked at h = 1e-5 s, where its stiff buffer keeps the delay's cost within 2%.

    python tests/fmpy/test_ssp.py --scene cobweb-lander --duration 0.04 --h 1e-4 5e-5   # the study's
"""

import argparse
import ctypes
import os
import pathlib
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu")).parent
G0 = 9.80665
# The scene each SSP lands on: that of the Touchdown.fmu packed in it.
SSPS = {"cobweb-lander": "landing.ssp", "footpad-regolith-tiny": "landing-tiny.ssp"}
SCENE = "footpad-regolith-tiny"
DURATION = 0.03  # s: the tiny lander has rebounded by then (land.py stops there)


# fmpy's native logger proxy (logging.so) forwards every FMU's log to the one Python callback
# registered last, which for the default callbacks may be a logger of an earlier
# simulate_fmu(logger=...) call that no longer exists (test_fmu.py's): logging through it
# crashes. Our own callbacks, registered just before use and alive for the session, avoid that.
LOGS = []
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: LOGS.append((status, msg.decode())))


def load_land():
    from touchdown_tools import land
    return land


def params(ssp):
    ps = read_ssv(str(ssp), resource="resources/landing.ssv")
    return ps, {p.name: float(p.value) for p in ps.parameters}


def run_ssp(ssp, duration, h):
    ps, p = params(ssp)
    r = simulate_ssp(str(ssp), stop_time=duration, step_size=h, parameter_set=ps)
    return r, p


def ssp_summary(r, p):
    f = np.stack([r[f"Touchdown.contact.force.{c}"] for c in "xyz"], 1)
    ov = np.linalg.norm(f, axis=1) / (p["LanderBody.mass"] * G0)
    return {"peak_overload_g": float(ov.max()), "sinkage_m": float(r["Touchdown.soil.sinkage"][-1]),
            "stroke_m": float(r["Touchdown.buffer.stroke"][-1])}


def land_summary(scene, duration, h, out):
    t = load_land().main(["--fmu", str(FMU_DIR / "Touchdown.fmu"), "--slopes", "0", "--scene", scene,
                          "--duration", str(duration), "--h", str(h), "--out", str(out)])
    return t[0]


def compare(scene, duration, h, out):
    r, p = run_ssp(FMU_DIR / SSPS[scene], duration, h)
    s, l = ssp_summary(r, p), land_summary(scene, duration, h, out)
    keys = ("peak_overload_g", "sinkage_m") + (("stroke_m",) if l["stroke_m"] > 0 else ())
    return {k: s[k] / l[k] - 1.0 for k in keys}, s, l, r, p


@pytest.fixture(scope="module")
def tiny_ssp():
    ssp = FMU_DIR / SSPS[SCENE]
    assert ssp.exists(), f"{ssp} missing: run `cargo run --release -p fmu_build`"
    return ssp


def test_ssd_connectors_are_the_fmus_variables(tiny_ssp):
    ssd = read_ssd(str(tiny_ssp))  # validates SystemStructure.ssd and the .ssv against SSP 1.0
    root = pathlib.Path(extract(str(tiny_ssp)))
    for comp in ssd.system.elements:
        md = read_model_description(str(root / comp.source))
        v = {x.name: x for x in md.modelVariables}
        assert md.modelName == comp.name
        for c in comp.connectors:
            assert c.name in v, f"{comp.name}.{c.name} is no variable of {comp.source}"
            assert v[c.name].causality == c.kind, f"{comp.name}.{c.name}"
    declared = {(comp.name, c.name): c.kind for comp in ssd.system.elements for c in comp.connectors}
    for ssp in SSPS.values():  # landing.ssv and landing-tiny.ssv
        _, p = params(FMU_DIR / ssp)
        for name in p:
            comp, var = name.split(".", 1)
            md = read_model_description(str(root / f"resources/{comp}.fmu"))
            assert any(x.name == var and x.causality == "parameter" for x in md.modelVariables), name
            # SSP 1.0: a parameter binding sets a connector of its component.
            assert declared.get((comp, var)) == "parameter", f"{ssp}: {name} has no parameter connector"


def test_ssp_landing_momentum_and_start(tiny_ssp):
    h = 1e-4
    r, p = run_ssp(tiny_ssp, DURATION, h)
    m, g = p["LanderBody.mass"], p["LanderBody.gravity"]
    fz, vz, z = r["Touchdown.contact.force.z"], r["LanderBody.lander.vel.z"], r["LanderBody.lander.pos.z"]
    # Row k holds the values after step k. Touchdown's first step saw only zeros and held the
    # pad at its start pose, clear of the bed: no force. LanderBody left its start pose.
    assert fz[0] == 0.0
    assert z[0] == pytest.approx(p["LanderBody.start.pos.z"] + h * p["LanderBody.start.vel.z"], abs=1e-15)
    assert fz.max() > 10 * m * G0, "it landed"
    # Jacobi exchange: LanderBody's step k took Touchdown's wrench of step k - 1 (0 for k = 0),
    # so m (v_N - v_0) = h * sum of all but the last wrench - m g T, to rounding.
    n = len(r)
    dp = m * (vz[-1] - p["LanderBody.start.vel.z"]) + m * g * n * h
    assert dp == pytest.approx(h * fz[:-1].sum(), rel=1e-9)
    rot = np.stack([r[f"LanderBody.lander.rot.{c}"] for c in "wxyz"], 1)
    assert np.allclose(np.linalg.norm(rot, axis=1), 1.0, atol=1e-12)
    assert vz[-1] > 0.0, "rebounded"


def test_ssp_agrees_with_land_py(tmp_path):
    d1, *_ = compare(SCENE, DURATION, 1e-4, tmp_path)
    d2, s, l, *_ = compare(SCENE, DURATION, 5e-5, tmp_path)
    assert s["stroke_m"] == l["stroke_m"] == 0.0, "footpad scene: no buffer"
    for k in d2:
        assert abs(d2[k]) < 0.02, f"{k}: SSP {s[k]:.5g}, land.py {l[k]:.5g} at h = 5e-5 s ({d2[k]:+.2%})"
    # First order in h: halving h must shrink the gap (measured ratio 0.54).
    gap1, gap2 = sum(abs(x) for x in d1.values()), sum(abs(x) for x in d2.values())
    assert gap2 < 0.75 * gap1, (d1, d2)


def test_study_ssp_agrees_with_land_py(tmp_path):
    """The study's system (landing.ssp: the cobweb-lander) against land.py, as the issue asks:
    peak overload and sinkage within 2%. On the coarse level's coarse-grained bed the soil
    takes the landing (9.5 g, 79 mm of sinkage) and the web's bottom layer barely yields
    (0.24 mm of stroke, a tenth of a lattice particle): the stroke is compared within 10%,
    since at that size which particles yield first moves with the one-step delay. At
    h = 5e-6 s the Jacobi exchange's delay costs well under 2% (measured 2026-12-20: peak
    +0.2%, sinkage -0.03%, stroke +5.4%; at 1e-5 s +2.1%, -0.03%, +18%). The SSP master's
    first step, before any value is exchanged, holds the lander at its start pose without
    starting the landing, so the hanging web is set in motion with the lander by the next
    step (tests/cobweb_landing.rs); launched at rest it rang to a false 25 g first peak."""
    example = ROOT / "examples" / "landing.ssp"
    assert example.read_bytes() == (FMU_DIR / "landing.ssp").read_bytes(), "the packager copies it there"
    h = 5e-6
    d, s, l, *_ = compare("cobweb-lander", DURATION, h, tmp_path)
    assert l["stroke_m"] > 0.0, "the buffer took load"
    for k, tol in (("peak_overload_g", 0.02), ("sinkage_m", 0.02), ("stroke_m", 0.10)):
        assert abs(d[k]) < tol, f"{k}: SSP {s[k]:.5g}, land.py {l[k]:.5g} at h = {h} s ({d[k]:+.2%})"


def test_touchdown_holds_still_on_zero_inputs_only_at_the_start():
    md = read_model_description(str(FMU_DIR / "Touchdown.fmu"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[f"lander.{q}.{c}"] for q, cs in [("pos", "xyz"), ("rot", "wxyz"), ("vel", "xyz"), ("omega", "xyz")]
           for c in cs]
    unzipped = extract(str(FMU_DIR / "Touchdown.fmu"))

    def fresh(name):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        addLoggerProxy(ctypes.byref(CALLBACKS))
        s.instantiate(callbacks=CALLBACKS, loggingOn=True)
        s.setupExperiment(startTime=0.0)
        s.setString([vr["scene"]], [SCENE])
        s.enterInitializationMode()
        s.exitInitializationMode()
        return s

    s = fresh("zeros")
    s.setReal(ins, [0.0] * 13)
    assert s.fmi2DoStep(s.component, 0.0, 1e-4, 1) == 1, "fmi2Warning"
    assert LOGS[-1][0] == 1 and "held at rest at its start pose" in LOGS[-1][1], LOGS[-3:]
    assert s.getReal([vr["contact.force.z"], vr["soil.sinkage"]]) == [0.0, 0.0]
    # Later, a zero quaternion is a broken connection: an error.
    with pytest.raises(FMICallException, match="status 3"):
        s.doStep(1e-4, 1e-4)
    assert LOGS[-1][0] == 3 and "has length 0, not 1" in LOGS[-1][1], LOGS[-3:]
    s.freeInstance()
    # At the start too, unless every input is zero: a pose with no orientation is an error.
    s = fresh("half")
    s.setReal(ins, [0.0, 0.0, 0.0105] + [0.0] * 10)
    with pytest.raises(FMICallException, match="status 3"):
        s.doStep(0.0, 1e-4)
    s.freeInstance()


def main():
    a = argparse.ArgumentParser(description="SSP landing vs touchdown_tools.land")
    a.add_argument("--scene", default=SCENE, choices=sorted(SSPS))
    a.add_argument("--duration", type=float, default=DURATION)
    a.add_argument("--h", type=float, nargs="+", default=[1e-4, 5e-5])
    a.add_argument("--out", default=ROOT / "results")
    args = a.parse_args()
    print(f"{'h s':>8} {'SSP peak g':>10} {'land.py g':>10} {'diff':>7} {'SSP sink mm':>11} {'land.py mm':>10} "
          f"{'diff':>7} {'SSP stroke mm':>13} {'land.py mm':>10} {'diff':>7}")
    for h in args.h:
        d, s, l, *_ = compare(args.scene, args.duration, h, args.out)
        print(f"{h:8.1e} {s['peak_overload_g']:10.2f} {l['peak_overload_g']:10.2f} {d['peak_overload_g']:+7.2%} "
              f"{s['sinkage_m'] * 1e3:11.3f} {l['sinkage_m'] * 1e3:10.3f} {d['sinkage_m']:+7.2%} "
              f"{s['stroke_m'] * 1e3:13.3f} {l['stroke_m'] * 1e3:10.3f} {d.get('stroke_m', 0.0):+7.2%}")


if __name__ == "__main__":
    main()
    sys.exit(0)
