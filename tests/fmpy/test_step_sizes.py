"""The communication step does not change the impulse the FMU hands back. Run by
tests/fmpy/run.sh.

The same prescribed descent (constant speed onto the tiny bed) is simulated with fmpy at
communication steps of 1e-4, 1e-3 and 1e-2 s; the total impulse, the sum of
contact.force.z * h over the run, agrees within 1%.

Why 1% is fair: the force outputs are exact means over each communication step (impulse /
h), and the motion is prescribed (the master does not react to the force), so the summed
impulse is the integral of the contact force over [0, stop] whatever h is. It depends on h
only through the DEM sub-step: each communication step is cut into n = ceil(h / dt) equal
steps of h / n, so the engine's time step (and where the sub-steps fall) differs slightly
between the three runs, and the bed's response to a slightly different integration drifts
by a fraction of a percent. A larger difference would mean the pose or twist inputs are not
applied consistently across step sizes, which is what this test is for.
"""

import os
import pathlib

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
SPEED = 0.4  # m/s, constant descent
STOP = 0.03  # s: 28.75 ms of contact after touchdown at 1.25 ms
STEPS = (1e-4, 1e-3, 1e-2)
# The tiny footpad (a few hundred grains), the shipped full bed, and the small cobweb buffer;
# each run of the three step sizes takes a few seconds.
SCENES = ("footpad-regolith-tiny", "footpad-regolith", "cobweb-lander-tiny")
INPUTS = [
    "lander.pos.x", "lander.pos.y", "lander.pos.z",
    "lander.rot.w", "lander.rot.x", "lander.rot.y", "lander.rot.z",
    "lander.vel.x", "lander.vel.y", "lander.vel.z",
    "lander.omega.x", "lander.omega.y", "lander.omega.z",
]


@pytest.fixture(scope="module", params=SCENES)
def impulses(request):
    scene = request.param
    assert FMU.exists(), f"{FMU} missing: run `cargo run --release -p fmu_build`"
    md = read_model_description(str(FMU))
    # The scene's start height (Touchdown.fmu's start value is its default scene's).
    from fmpy import extract
    from touchdown_tools.land import start_z
    z0 = start_z(extract(str(FMU)), scene)
    # Two rows: fmpy interpolates continuous inputs linearly, so pos.z = z0 - v t exactly at
    # every communication point of every step size.
    def row(t):
        return (t, 0.0, 0.0, z0 - SPEED * t, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -SPEED, 0.0, 0.0, 0.0)

    inp = np.array([row(0.0), row(STOP)], dtype=[("time", float)] + [(n, float) for n in INPUTS])
    out = {}
    for h in STEPS:
        res = simulate_fmu(
            str(FMU), stop_time=STOP, step_size=h, output_interval=h, input=inp,
            start_values={"scene": scene},
            output=["contact.force.z", "dem.substeps"],
        )
        t, fz = res["time"], res["contact.force.z"]
        assert abs(t[-1] - STOP) < 1e-9, (h, t[-1])
        assert len(t) == round(STOP / h) + 1, (h, len(t))
        # Row k holds the mean force over [t_(k-1), t_k]; row 0 is the initial output.
        out[h] = (float(np.sum(fz[1:]) * h), int(res["dem.substeps"][-1]))
    print(f"\n{scene}: total impulse per communication step:")
    for h, (j, n) in out.items():
        print(f"  h = {h:g} s: {j:.6e} N s ({n} DEM steps per communication step)")
    return out


def test_impulse_is_positive(impulses):
    for h, (j, _) in impulses.items():
        assert j > 0.05, f"h = {h}: no contact impulse ({j} N s)"


@pytest.mark.parametrize("h", [1e-3, 1e-2])
def test_same_impulse_within_one_percent(impulses, h):
    ref = impulses[1e-4][0]
    j = impulses[h][0]
    assert abs(j - ref) <= 0.01 * abs(ref), (
        f"impulse at h = {h}: {j:.6e} N s vs {ref:.6e} N s at h = 1e-4 "
        f"({100 * (j - ref) / ref:+.3f} %)"
    )
