"""The bed cache across processes: two fresh `fmpy.simulate_fmu` processes on a slope the FMU
does not ship, the `beds` parameter naming an empty folder. The first settles the bed and
keeps it there (one whole file, no temporary file left); the second reads it instead of
settling (its log says so, and has no settle in it) and lands bit for bit as the first.
Run by tests/fmpy/run.sh.

As a script it measures the first and second initialisation of a scene (docs/src/measured.md):
    python tests/fmpy/test_bed_cache.py SCENE SLOPE
"""

import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
SLOPE = 7.5  # deg: the FMU ships its beds at 0 only

# One landing in a fresh interpreter, so that nothing of the library outlives the process:
# prints the log, the build time the FMU reports and the outputs.
CHILD = r"""
import json, sys, time
import numpy as np
from fmpy import read_model_description, simulate_fmu
fmu, scene, slope, beds = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
md = read_model_description(fmu)
from fmpy import extract
from touchdown_tools.land import start_z
z0 = start_z(extract(fmu), scene)  # the scene's start height, not Touchdown.fmu's default's
stop, h, v = 0.01, 1e-3, 0.4
inp = np.array([(0.0, z0, -v), (stop, z0 - v * stop, -v)],
               dtype=[("time", float), ("lander.pos.z", float), ("lander.vel.z", float)])
logs = []
def logger(env, name, status, category, message):
    logs.append(message.decode())
t0 = time.perf_counter()
res = simulate_fmu(fmu, stop_time=stop, step_size=h, output_interval=h, input=inp,
                   start_values={"scene": scene, "slope": slope, "beds": beds},
                   debug_logging=True, logger=logger)
wall = time.perf_counter() - t0
ready = [m for m in logs if " ready in " in m]
init = float(ready[0].split(" ready in ")[1].split(" s")[0]) if ready else None
print(json.dumps({"logs": logs, "init_s": init, "wall_s": wall,
                  "fz": [float(x) for x in res["contact.force.z"]],
                  "sinkage": [float(x) for x in res["soil.sinkage"]]}))
"""


def land(scene, slope, beds):
    r = subprocess.run([sys.executable, "-c", CHILD, str(FMU), scene, str(slope), str(beds)],
                       capture_output=True, text=True, timeout=3000)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_a_second_process_reads_the_bed_the_first_settled(tmp_path):
    beds = tmp_path / "beds"
    first = land("footpad-regolith-tiny", SLOPE, beds)
    settled = [m for m in first["logs"] if "settling bed " in m]
    assert settled, first["logs"]
    kept = [m for m in first["logs"] if "settled bed kept in " in m]
    assert kept, first["logs"]
    files = sorted(p.name for p in beds.iterdir())
    assert len(files) == 1 and files[0].endswith(".bed"), files  # no temporary or lock file
    bed = beds / files[0]
    assert str(bed) in kept[0], kept
    written = bed.stat().st_mtime_ns

    second = land("footpad-regolith-tiny", SLOPE, beds)
    assert not [m for m in second["logs"] if "settling bed " in m], second["logs"]
    assert [m for m in second["logs"] if f"settled bed read from {bed}" in m], second["logs"]
    assert bed.stat().st_mtime_ns == written, "the second process rewrote the bed"
    assert sorted(p.name for p in beds.iterdir()) == files
    # The bed read is the bed settled: the same landing, bit for bit.
    assert second["fz"] == first["fz"] and second["sinkage"] == first["sinkage"]
    assert first["fz"][-1] > 0.0


def test_an_unwritable_beds_folder_warns_and_the_landing_runs(tmp_path):
    blocked = tmp_path / "a-file"
    blocked.write_text("")
    r = land("footpad-regolith-tiny", SLOPE, blocked)
    assert [m for m in r["logs"] if "could not be kept" in m], r["logs"]
    assert r["fz"][-1] > 0.0


if __name__ == "__main__":
    scene, slope = sys.argv[1], float(sys.argv[2])
    with tempfile.TemporaryDirectory() as d:
        a = land(scene, slope, pathlib.Path(d) / "beds")
        b = land(scene, slope, pathlib.Path(d) / "beds")
    print(f"{scene} at slope {slope} deg, fidelity coarse, {FMU}")
    print(f"first process:  initialisation {a['init_s']:.2f} s, simulate_fmu {a['wall_s']:.2f} s")
    print(f"second process: initialisation {b['init_s']:.2f} s, simulate_fmu {b['wall_s']:.2f} s")
    print(f"initialisation {a['init_s'] / b['init_s']:.0f}x faster the second time")
