"""touchdown_tools.land (the fmpy master), briefly: one slope on the tiny scene, a short landing; the CSV must be
sound, and the fmpy master must agree with `touchdown land` (the same scheme in Rust).
Run by `tests/fmpy/run.sh tests/fmpy/test_land.py` (or pytest in the venv)."""

import csv
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU = pathlib.Path(os.environ.get("TOUCHDOWN_FMU", ROOT / "target" / "fmu" / "Touchdown.fmu"))
SCENE = "footpad-regolith-tiny"


def load_example():
    from touchdown_tools import land
    return land


@pytest.fixture(scope="module")
def landed(tmp_path_factory):
    assert FMU.exists(), f"{FMU} missing: run `cargo run --release -p fmu_build`"
    out = tmp_path_factory.mktemp("land")
    table = load_example().main(["--fmu", str(FMU), "--slopes", "0", "--scene", SCENE,
                                 "--duration", "0.03", "--out", str(out)])
    return out, table


def test_csv_is_sound(landed):
    out, table = landed
    path = out / f"land-py-{SCENE}-0.csv"
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        rows = np.array([[float(x) for x in row] for row in r])
    col = {n: i for i, n in enumerate(header)}
    assert header[0] == "t" and "overload_g" in col and "soil_energy" in col
    assert np.all(np.isfinite(rows))
    t = rows[:, 0]
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert abs(rows[0, col["vel_z"]] + 3.6) < 1e-12
    fz = rows[:, col["force_z"]]
    # No force before touchdown (0.5 mm at 3.6 m/s: the first step), then the ground pushes up.
    assert fz[1] == 0.0 and fz.max() > 0.0
    assert np.all(fz >= -1e-3 * fz.max())
    # Momentum: contact impulse = m dv - m g T (the master integrates the mean force).
    s = table[0]
    h, m, g = t[1] - t[0], s["mass"], 1.62
    impulse = fz[1:].sum() * h
    dp = m * (rows[-1, col["vel_z"]] - rows[0, col["vel_z"]]) + m * g * t[-1]
    assert abs(impulse - dp) < 0.01 * abs(impulse)
    # It turned round: rebound or at least no longer sinking; the energy went to the soil.
    assert rows[-1, col["vel_z"]] > -1e-3
    assert 0.0 < rows[-1, col["sinkage"]] < 0.04
    assert np.all(np.diff(rows[:, col["soil_energy"]]) >= -1e-9)
    assert s["peak_overload_g"] > 1.0 and s["soil_energy_j"] > 0.0
    quat = rows[:, col["rot_w"]:col["rot_z"] + 1]
    assert np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-9)


def test_agrees_with_the_rust_master(landed, tmp_path):
    exe = ROOT / "target" / "release" / "touchdown"
    if not exe.exists():
        pytest.skip("target/release/touchdown not built")
    r = subprocess.run([str(exe), "land", "--scene", SCENE, "--duration", "0.03", "--json",
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=600,
                       cwd=ROOT)
    assert r.returncode == 0, r.stderr
    rust = json.loads(r.stdout.strip().splitlines()[-1])
    py = landed[1][0]
    for k in ("peak_overload_g", "sinkage_m", "soil_energy_j", "rebound_speed_mps"):
        assert math.isclose(py[k], rust[k], rel_tol=1e-6, abs_tol=1e-9), (k, py[k], rust[k])


def test_the_study_lander_through_the_fmu_is_the_model_read_at_full_scale(tmp_path):
    """The FMU drives its default scene, the quarter-scale study lander, at full scale: the
    fmpy master flies the 1,200 kg lander at 3.6 m/s with steps of 1e-4 s, and must land as
    `touchdown land` lands the model (18.75 kg at 1.8 m/s, steps of 5e-5 s) read at full
    scale. Every factor of the quarter scale is a power of two, so the two are the same
    landing to rounding; 1e-6 is test_agrees_with_the_rust_master's bound. 20 ms at full scale
    (10 ms in the model) takes the lander 2 mm down to the bed and 30 mm into the landing."""
    exe = ROOT / "target" / "release" / "touchdown"
    if not exe.exists():
        pytest.skip("target/release/touchdown not built")
    table = load_example().main(["--fmu", str(FMU), "--slopes", "0", "--scene", "study-lander",
                                 "--duration", "0.02", "--h", "1e-4", "--out", str(tmp_path)])
    py = table[0]
    r = subprocess.run([str(exe), "land", "--scene", "study-lander", "--duration", "0.01",
                        "--h", "5e-5", "--json", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    full = json.loads(r.stdout.strip().splitlines()[-1])["full_scale"]
    assert py["mass"] == full["mass_kg"] == 1200.0
    assert py["peak_overload_g"] > 1.0, "it met the bed"
    for k in ("peak_overload_g", "sinkage_m", "soil_energy_j", "buffer_energy_j"):
        assert math.isclose(py[k], full[k], rel_tol=1e-6, abs_tol=1e-9), (k, py[k], full[k])
