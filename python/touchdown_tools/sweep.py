"""Landing-envelope sweeps through Touchdown.fmu, on Dask.

Each case is one landing driven by the 6-DOF master of touchdown_tools.land (`land.fly`): a
vertical and a horizontal touchdown speed (with its heading), a terrain slope, an initial
pitch and roll, a fidelity level and a bed seed. The cases are a grid (every combination of
the values given) or a Monte Carlo sample (`--cases N`: each continuous dimension drawn
uniformly between the smallest and largest value given, fidelity and seed drawn from their
lists). They run on a local Dask cluster (processes, `--workers W`), on an existing one
(`--scheduler ADDRESS`), or serially in this process (`--serial`). Every worker process
extracts the FMU once and keeps one FMU2Slave instance (threads = 1), reset with fmi2Reset
between cases; the FMU is deterministic, so a case gives the same bits wherever it runs.

    touchdown sweep --scene footpad-regolith-tiny --duration 0.03 \\
        --vz 2 3 4 --vh 0 0.5 1 --slope 0 10 --max-overload-g 100
    python -m touchdown_tools.sweep --cases 200 --vz 1 5 --vh 0 1.5 --heading 0 360 --slope 0 15
    python -m touchdown_tools.sweep --bench --cases 16 --scene footpad-regolith-tiny --duration 0.03

Writes <out>/sweep.csv and sweep.parquet (one row per case: inputs, peak overload, peak
angular acceleration, stroke, sinkage, max tilt, tip-over margin, bottomed out, pass/fail)
and envelope.png (pass/fail over vertical against horizontal speed, one panel per slope).

Tip-over margin: the lander's centre of mass is the lander frame's origin (the pad's
centre, as in land.py), `--cg-height` above the footprint (default: the pad's half height),
and the footprint reaches `--footprint-radius` from the axis (default: the pad's radius).
The centre of mass passes over the footprint's edge once the axis leans atan(radius /
cg_height) from the vertical; the margin is that angle less the largest tilt the landing
reached (a static criterion: it ignores the angular velocity). A landing whose tilt passes
the critical angle stops there as "tipped over" and is recorded as failed. Bottoming out:
stroke >= `--bottom-fraction` of the buffer's height; the footpad scenes have no buffer (the
stroke is 0), so they never bottom out.

A landing that fails (the FMU refused an input or a parameter, the lander tipped over) is a
row with `ok` false and its `error`, never dropped; a case passes when it landed, did not
bottom out and stays within every limit given (`--max-overload-g`, `--max-tilt-deg`, ...).
"""

import argparse
import atexit
import csv
import itertools
import json
import math
import os
import pathlib
import shutil
import socket
import sys
import time

import numpy as np

from . import repo_root

HERE = pathlib.Path(__file__).resolve().parent
ROOT = repo_root()

try:
    from . import land as L
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy import calloc, free
except ImportError as e:  # pragma: no cover - the message is the point
    sys.exit(f"touchdown_tools.sweep: {e} (install the package into a venv: "
             f"python3 -m venv .venv && .venv/bin/pip install ./python)")

# Continuous dimensions of a case: key, flag, default, help.
DIMS = [
    ("vz_mps", "--vz", 3.6, "vertical touchdown speed, m/s (downwards)"),
    ("vh_mps", "--vh", 0.0, "horizontal touchdown speed, m/s"),
    ("heading_deg", "--heading", 0.0, "direction of the horizontal velocity from +x (downhill), deg"),
    ("slope_deg", "--slope", 0.0, "terrain slope, deg (the FMU takes [-30, 30])"),
    ("pitch_deg", "--pitch", 0.0, "initial pitch (about y), deg"),
    ("roll_deg", "--roll", 0.0, "initial roll (about x), deg"),
]
INPUT_KEYS = ["case", "scene", "fidelity", "seed"] + [d[0] for d in DIMS]
RESULT_KEYS = [
    "ok", "error", "passed", "reasons", "ending", "mass_kg", "peak_overload_g", "peak_overload_t_s",
    "peak_angular_acc_radps2", "stroke_m", "sinkage_m", "max_tilt_deg", "tip_over_margin_deg",
    "bottomed_out", "rebound_speed_mps", "energy_residual_j", "steps",
]
# Where and how a case ran: not part of its answer (left out when runs are compared).
RUN_KEYS = ["wall_s", "worker", "worker_loads", "worker_case"]
COLUMNS = INPUT_KEYS + RESULT_KEYS + RUN_KEYS
# Buffer height per scene, m (none: a footpad scene has no buffer and never bottoms out).
# The study lander's at full scale (the FMU drives it at full scale: `touchdown study`'s
# buffer_height_m, the model's 60.5 mm lattice times 4).
BUFFER_HEIGHT = {"study-lander": 0.242, "cobweb-lander": 0.0275, "cobweb-lander-tiny": 0.0275}  # modelled height, m
# Limits: flag, row key, sense.
LIMITS = [
    ("max_overload_g", "peak_overload_g", "max"),
    ("max_angular_acc", "peak_angular_acc_radps2", "max"),
    ("max_tilt_deg", "max_tilt_deg", "max"),
    ("max_sinkage", "sinkage_m", "max"),
    ("max_stroke", "stroke_m", "max"),
    ("min_tip_margin_deg", "tip_over_margin_deg", "min"),
]


# ---------------------------------------------------------------- one case, on any worker

_WORKER = {}


def _log_to(messages):
    def log(env, instance, status, category, message):
        messages.append((int(status), (message or b"").decode("utf-8", "replace")))
    return log


def _instance(fmu):
    """This process's FMU: extracted and instantiated on its first case, then reset."""
    w = _WORKER.get(fmu)
    if w is None:
        md = read_model_description(fmu)
        unzipped = extract(fmu)
        atexit.register(shutil.rmtree, unzipped, True)
        w = {"md": md, "dir": unzipped, "slave": None, "loads": 0, "cases": 0, "log": []}
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(_log_to(w["log"]))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy
            from ctypes import byref
            addLoggerProxy(byref(cb))
        except Exception:
            pass
        w["callbacks"] = cb
        _WORKER[fmu] = w
    s = w["slave"]
    if s is not None:
        try:
            s.reset()
        except Exception:
            try:
                s.freeInstance()
            except Exception:
                pass
            s = w["slave"] = None
    if s is None:
        md = w["md"]
        s = FMU2Slave(guid=md.guid, unzipDirectory=w["dir"],
                      modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"sweep-{os.getpid()}")
        s.instantiate(callbacks=w["callbacks"])
        w["slave"] = s
        w["loads"] += 1
    w["cases"] += 1
    return w


def _fidelity_value(md, name):
    var = next(v for v in md.modelVariables if v.name == "fidelity")
    items = {i.name: int(i.value) for i in var.declaredType.items}
    if name not in items:
        raise ValueError(f"fidelity '{name}' is not an item of Fidelity ({', '.join(items)})")
    return items[name]


def _f(x):
    return None if x is None else float(x)


def evaluate(row, cfg):
    """Bottoming out and pass/fail of a row against the limits in cfg."""
    reasons = []
    height = cfg.get("buffer_height")
    row["bottomed_out"] = bool(row["ok"] and height is not None and row["stroke_m"] is not None
                               and row["stroke_m"] >= cfg["bottom_fraction"] * height)
    if not row["ok"]:
        reasons.append("landing failed")
    else:
        if row["bottomed_out"]:
            reasons.append("bottomed out")
        for flag, key, sense in LIMITS:
            lim = cfg.get(flag)
            if lim is None:
                continue
            x = row[key]
            if (sense == "max" and not x <= lim) or (sense == "min" and not x >= lim):
                reasons.append(f"{key} {x:.6g} {'>' if sense == 'max' else '<'} {lim:g}")
    row["passed"] = not reasons
    row["reasons"] = "; ".join(reasons)
    return row


def run_case(case, cfg):
    """One landing; always returns a row (a failed landing has ok = False and its error)."""
    t0 = time.perf_counter()
    row = {k: case.get(k) for k in INPUT_KEYS}
    row.update({k: None for k in RESULT_KEYS})
    row.update(ok=False, ending=None)
    w = _instance(cfg["fmu"])
    w["log"].clear()
    scene = case["scene"]
    radius = cfg["footprint_radius"] or L.PAD_RADIUS[scene]
    cg = cfg["cg_height"] or L.PAD_HALF_HEIGHT
    critical = math.degrees(math.atan2(radius, cg))
    try:
        params = {"fidelity": _fidelity_value(w["md"], case["fidelity"]),
                  "seed": case["seed"], "threads": cfg["threads"]}
        vh, hd = case["vh_mps"], math.radians(case["heading_deg"])
        mass, rows, ending, _ = L.fly(
            w["slave"], w["md"], scene, case["slope_deg"], case["vz_mps"], cfg["mass"], cfg["h"],
            cfg["duration"], cfg["gravity"], vel_h=(vh * math.cos(hd), vh * math.sin(hd)),
            pitch=case["pitch_deg"], roll=case["roll_deg"], params=params,
            stop_tilt_deg=critical)
        s = L.summary(rows, mass, case["vz_mps"], case["slope_deg"])
        col = {n: i for i, n in enumerate(L.HEADER)}
        qx, qy = rows[:, col["rot_x"]], rows[:, col["rot_y"]]
        zz = np.clip(1.0 - 2.0 * (qx * qx + qy * qy), -1.0, 1.0)
        max_tilt = float(np.degrees(np.arccos(zz)).max())
        row.update(
            ok=ending != "tipped-over", ending=ending, mass_kg=float(mass),
            peak_overload_g=_f(s["peak_overload_g"]), peak_overload_t_s=_f(s["peak_overload_t"]),
            peak_angular_acc_radps2=_f(s["peak_angular_acc_radps2"]),
            stroke_m=_f(s["stroke_m"]), sinkage_m=_f(s["sinkage_m"]), max_tilt_deg=max_tilt,
            tip_over_margin_deg=critical - max_tilt, rebound_speed_mps=_f(s["rebound_speed_mps"]),
            energy_residual_j=_f(s["energy_residual_j"]), steps=int(len(rows) - 1))
        if ending == "tipped-over":
            row["error"] = (f"tipped over: tilt {max_tilt:.1f} deg passed the critical "
                            f"{critical:.1f} deg at t = {rows[-1, 0]:.4g} s")
    except Exception as e:  # the FMU refused, or the landing failed: record it
        fmu_msgs = [m for st, m in w["log"] if st >= 3]
        row["error"] = f"{type(e).__name__}: {e}" + (f" [FMU: {' | '.join(fmu_msgs)}]" if fmu_msgs else "")
        row["ending"] = "error"
    evaluate(row, cfg)
    row.update(wall_s=time.perf_counter() - t0, worker=f"{socket.gethostname()}:{os.getpid()}",
               worker_loads=w["loads"], worker_case=w["cases"])
    return row


# ---------------------------------------------------------------- cases

def make_cases(a):
    base = {"scene": a.scene}
    if a.case_file:
        with open(a.case_file) as f:
            given = json.load(f)
        cases = []
        for c in given:
            unknown = set(c) - set(INPUT_KEYS)
            if unknown:
                raise SystemExit(f"--case-file: unknown keys {sorted(unknown)} (known: {INPUT_KEYS})")
            d = {"fidelity": a.fidelity[0], "seed": a.seed[0], **base,
                 **{k: getattr(a, k)[0] for k, *_ in DIMS}}
            d.update(c)
            cases.append(d)
    elif a.cases is not None:
        rng = np.random.default_rng(a.sample_seed)
        cases = []
        for _ in range(a.cases):
            d = dict(base)
            for k, *_ in DIMS:
                lo, hi = min(getattr(a, k)), max(getattr(a, k))
                x = rng.uniform(lo, hi)
                d[k] = float(lo if lo == hi else x)
            d["fidelity"] = str(a.fidelity[int(rng.integers(len(a.fidelity)))])
            d["seed"] = int(a.seed[int(rng.integers(len(a.seed)))])
            cases.append(d)
    else:
        cases = []
        for fid, seed, *xs in itertools.product(a.fidelity, a.seed, *[getattr(a, k) for k, *_ in DIMS]):
            d = dict(base, fidelity=fid, seed=int(seed))
            d.update({k: float(x) for (k, *_), x in zip(DIMS, xs)})
            cases.append(d)
    for i, c in enumerate(cases):
        c["case"] = i
        for k, *_ in DIMS:
            c[k] = float(c[k])
        c["seed"] = int(c["seed"])
    return cases


# ---------------------------------------------------------------- runners

class _Bar:
    """tqdm when installed, else a line on stderr per case; nothing when quiet."""

    def __init__(self, total, quiet, desc):
        self.bar, self.n, self.total, self.t0, self.quiet = None, 0, total, time.perf_counter(), quiet
        if quiet:
            return
        try:
            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="case", desc=desc, file=sys.stderr, smoothing=0)
        except ImportError:
            pass

    def update(self):
        self.n += 1
        if self.bar is not None:
            self.bar.update()
        elif not self.quiet:
            dt = time.perf_counter() - self.t0
            print(f"{self.n}/{self.total} cases, {self.n / dt:.2f} cases/s", file=sys.stderr)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_serial(cases, cfg, quiet=False):
    bar = _Bar(len(cases), quiet, "serial")
    rows = []
    for c in cases:
        rows.append(run_case(c, cfg))
        bar.update()
    bar.close()
    return rows


def _dask():
    try:
        import distributed  # noqa: F401
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as e:
        sys.exit(f"touchdown_tools.sweep: Dask is missing ({e}) in {sys.executable}: "
                 f"pip install 'dask[distributed]' (tests/fmpy/run.sh does), or run with --serial")
    return Client, LocalCluster, as_completed


def local_cluster(workers):
    import logging
    _, LocalCluster, _ = _dask()
    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=logging.ERROR)


def run_dask(cases, cfg, scheduler=None, cluster=None, quiet=False):
    """The cases on a Dask cluster: `scheduler` (an address) or `cluster` (a LocalCluster)."""
    Client, _, as_completed = _dask()
    client = Client(scheduler if scheduler else cluster)
    try:
        # The workers import this package by name: ship it (new workers get it too).
        client.upload_file(str(_package_zip()))
        futures = client.map(run_case, cases, cfg=cfg, key=[f"case-{c['case']}" for c in cases],
                             pure=False, retries=3)
        by_key = {f.key: c for f, c in zip(futures, cases)}
        bar = _Bar(len(cases), quiet, "dask")
        rows = {}
        for fut in as_completed(futures):
            c = by_key[fut.key]
            try:
                rows[c["case"]] = fut.result()
            except Exception as e:  # the task itself was lost (KilledWorker after retries)
                r = {k: c.get(k) for k in INPUT_KEYS}
                r.update({k: None for k in RESULT_KEYS + RUN_KEYS})
                r.update(ok=False, ending="error", error=f"task failed: {type(e).__name__}: {e}")
                rows[c["case"]] = evaluate(r, cfg)
            fut.release()
            bar.update()
        bar.close()
        del futures
        return [rows[c["case"]] for c in cases]
    finally:
        client.close()


# ---------------------------------------------------------------- outputs

def _clean(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def write_table(rows, out):
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "sweep.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else repr(r[k]) if isinstance(r[k], float) else r[k])
                        for k in COLUMNS})
    import pyarrow as pa
    import pyarrow.parquet as pq
    types = {"case": pa.int64(), "seed": pa.int64(), "steps": pa.int64(), "worker_loads": pa.int64(),
             "worker_case": pa.int64(), "ok": pa.bool_(), "passed": pa.bool_(),
             "bottomed_out": pa.bool_(), "scene": pa.string(), "fidelity": pa.string(),
             "error": pa.string(), "reasons": pa.string(), "ending": pa.string(),
             "worker": pa.string()}
    schema = pa.schema([(k, types.get(k, pa.float64())) for k in COLUMNS])
    pq.write_table(pa.Table.from_pylist([{k: r.get(k) for k in COLUMNS} for r in rows],
                                        schema=schema), out / "sweep.parquet")
    return out / "sweep.csv", out / "sweep.parquet"


def plot_envelope(rows, path, title):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    slopes = sorted({r["slope_deg"] for r in rows})
    if len(slopes) <= 6:
        panels = [(f"slope {s:g} deg", [r for r in rows if r["slope_deg"] == s]) for s in slopes]
    else:  # a Monte Carlo sample: four slope bands
        edges = np.linspace(slopes[0], slopes[-1], 5)
        panels = []
        for i in range(4):
            lo, hi = edges[i], edges[i + 1]
            sel = [r for r in rows if lo <= r["slope_deg"] < hi or (i == 3 and r["slope_deg"] == hi)]
            panels.append((f"slope {lo:.3g}-{hi:.3g} deg", sel))
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels) + 0.8, 4.2),
                             squeeze=False, sharex=True, sharey=True)
    for ax, (label, sel) in zip(axes[0], panels):
        for kind, style, name in [("pass", dict(c="tab:green", marker="o"), "pass"),
                                  ("fail", dict(c="tab:red", marker="x"), "fail (limits)"),
                                  ("error", dict(c="black", marker="^"), "landing failed")]:
            pts = [r for r in sel if (r["passed"] and kind == "pass")
                   or (r["ok"] and not r["passed"] and kind == "fail")
                   or (not r["ok"] and kind == "error")]
            ax.scatter([r["vh_mps"] for r in pts], [r["vz_mps"] for r in pts], s=28, label=name,
                       **style)
        ax.set_title(label)
        ax.set_xlabel("horizontal speed (m/s)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("vertical speed (m/s)")
    axes[0][-1].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------- command line

def parser():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("--fmu", default=os.environ.get("TOUCHDOWN_FMU", ROOT / "target/fmu/Touchdown.fmu"))
    p.add_argument("--scene", default=None, help="built-in scene (default: the FMU's default scene)")
    for k, flag, default, help_ in DIMS:
        p.add_argument(flag, dest=k, type=float, nargs="+", default=[default], help=help_)
    p.add_argument("--fidelity", nargs="+", default=None,
                   help="fidelity levels by name (default: the FMU's start value); passed through, refusals recorded")
    p.add_argument("--seed", type=int, nargs="+", default=[1], help="bed seeds (the FMU's seed)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--grid", action="store_true", help="every combination of the values given (the default)")
    mode.add_argument("--cases", type=int, help="a Monte Carlo sample of N cases within the values' ranges")
    mode.add_argument("--case-file", help="a JSON list of cases (objects with any of the input keys)")
    p.add_argument("--sample-seed", type=int, default=0, help="seed of the Monte Carlo sample")
    p.add_argument("--duration", type=float, default=0.3, help="longest simulated time per landing, s")
    p.add_argument("--h", type=float, default=1e-4, help="communication step, s")
    p.add_argument("--mass", type=float, default=None, help="lander mass, kg (default: land.py's)")
    p.add_argument("--gravity", type=float, default=1.62)
    p.add_argument("--threads", type=int, default=1, help="the FMU's threads per instance (1: no oversubscription)")
    p.add_argument("--footprint-radius", type=float, default=None, help="tip-over: footprint radius, m (default: the pad's)")
    p.add_argument("--cg-height", type=float, default=None, help="tip-over: centre of mass above the footprint, m (default: the pad's half height)")
    p.add_argument("--buffer-height", type=float, default=None, help="buffer height, m (default: the scene's; footpads have none)")
    p.add_argument("--bottom-fraction", type=float, default=0.95, help="bottomed out at this fraction of the buffer height")
    p.add_argument("--max-overload-g", type=float, help="limit: peak overload, g")
    p.add_argument("--max-angular-acc", type=float, help="limit: peak angular acceleration, rad/s2")
    p.add_argument("--max-tilt-deg", type=float, help="limit: largest tilt from the vertical, deg")
    p.add_argument("--max-sinkage", type=float, help="limit: sinkage, m")
    p.add_argument("--max-stroke", type=float, help="limit: buffer stroke, m")
    p.add_argument("--min-tip-margin-deg", type=float, default=0.0, help="limit: tip-over margin, deg (default 0)")
    run = p.add_mutually_exclusive_group()
    run.add_argument("--serial", action="store_true", help="no Dask: every case in this process")
    run.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    run.add_argument("--bench", action="store_true", help="serial, then a local cluster of --workers: walls and speedup")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local cluster")
    p.add_argument("--out", default=None, help="output folder (default results/sweep-<scene>)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv=None):
    p = parser()
    a = p.parse_args(argv)
    fmu = pathlib.Path(a.fmu)
    if not fmu.exists():
        p.error(f"--fmu: {fmu} missing (cargo run --release -p fmu_build)")
    md = read_model_description(str(fmu))
    start = {v.name: v.start for v in md.modelVariables}
    a.scene = a.scene or start["scene"]
    if a.scene not in L.PAD_RADIUS:
        p.error(f"--scene: {a.scene} is not one of {sorted(L.PAD_RADIUS)}")
    if a.fidelity is None:
        var = next(v for v in md.modelVariables if v.name == "fidelity")
        a.fidelity = [next(i.name for i in var.declaredType.items if int(i.value) == int(var.start))]
    for name, x, ok in [("--h", a.h, a.h > 0), ("--duration", a.duration, a.duration > 0),
                        ("--workers", a.workers, a.workers >= 1), ("--threads", a.threads, a.threads >= 0),
                        ("--cases", a.cases, a.cases is None or a.cases >= 1)]:
        if x is not None and not (math.isfinite(x) and ok):
            p.error(f"{name}: bad value {x}")
    cfg = {"fmu": str(fmu.resolve()), "mass": a.mass, "h": a.h, "duration": a.duration,
           "gravity": a.gravity, "threads": a.threads, "footprint_radius": a.footprint_radius,
           "cg_height": a.cg_height, "bottom_fraction": a.bottom_fraction,
           "buffer_height": a.buffer_height if a.buffer_height is not None else BUFFER_HEIGHT.get(a.scene or "cobweb-lander")}
    cfg.update({flag: getattr(a, flag) for flag, _, _ in LIMITS})
    cases = make_cases(a)
    quiet = a.quiet

    if a.bench:
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        serial = run_serial(cases, cfg, quiet)
        t_serial = time.perf_counter() - t0
        t1 = time.perf_counter()
        cluster = local_cluster(a.workers)
        t_start = time.perf_counter() - t1
        try:
            t2 = time.perf_counter()
            dist = run_dask(cases, cfg, cluster=cluster, quiet=quiet)
            t_dask = time.perf_counter() - t2
        finally:
            cluster.close()
        same = strip(serial) == strip(dist)
        res = {"cases": len(cases), "workers": a.workers, "serial_wall_s": t_serial,
               "dask_wall_s": t_dask, "cluster_start_s": t_start, "speedup": t_serial / t_dask,
               "speedup_with_start": t_serial / (t_dask + t_start), "identical_rows": same,
               "cpus": os.cpu_count(), "load_avg_1min": [load0, os.getloadavg()[0]]}
        if a.json:
            print(json.dumps(res))
        else:
            print(f"{len(cases)} cases on {a.scene}: serial {t_serial:.2f} s, dask ({a.workers} workers) "
                  f"{t_dask:.2f} s (+ {t_start:.2f} s to start the cluster): speedup {res['speedup']:.2f}x "
                  f"({res['speedup_with_start']:.2f}x with the start); rows identical: {same}; "
                  f"{os.cpu_count()} CPUs, 1-min load average {load0:.2f} before, "
                  f"{res['load_avg_1min'][1]:.2f} after")
        return 0 if same else 1

    t0 = time.perf_counter()
    if a.serial:
        mode, rows = "serial", run_serial(cases, cfg, quiet)
    elif a.scheduler:
        mode, rows = "dask", run_dask(cases, cfg, scheduler=a.scheduler, quiet=quiet)
    else:
        cluster = local_cluster(a.workers)
        try:
            mode, rows = "dask-local", run_dask(cases, cfg, cluster=cluster, quiet=quiet)
        finally:
            cluster.close()
    wall = time.perf_counter() - t0
    out = pathlib.Path(a.out) if a.out else ROOT / "results" / f"sweep-{a.scene}"
    csv_path, pq_path = write_table(rows, out)
    png = plot_envelope(rows, out / "envelope.png",
                        f"{a.scene}: {sum(r['passed'] for r in rows)}/{len(rows)} pass")
    failed = [{"case": r["case"], "error": r["error"]} for r in rows if not r["ok"]]
    if a.json:
        doc = {"rows": [{k: _clean(r.get(k)) for k in COLUMNS} for r in rows], "failed": failed,
               "cases": len(rows), "passed": sum(bool(r["passed"]) for r in rows), "mode": mode,
               "wall_s": wall, "csv": str(csv_path), "parquet": str(pq_path),
               "plot": str(png) if png else None}
        print(json.dumps(doc, allow_nan=False))
    else:
        print(f"{'case':>4} {'vz':>5} {'vh':>5} {'hdg':>5} {'slope':>5} {'pitch':>5} {'roll':>5} "
              f"{'fid':>6} {'seed':>4} {'peak g':>8} {'alpha':>9} {'stroke':>7} {'sink m':>7} "
              f"{'tilt':>6} {'margin':>6} {'pass':>5}")
        for r in rows:
            num = (lambda k, fmt: format(r[k], fmt) if r[k] is not None else "-")
            print(f"{r['case']:4d} {r['vz_mps']:5.2f} {r['vh_mps']:5.2f} {r['heading_deg']:5.0f} "
                  f"{r['slope_deg']:5.1f} {r['pitch_deg']:5.1f} {r['roll_deg']:5.1f} {r['fidelity']:>6} "
                  f"{r['seed']:4d} {num('peak_overload_g', '8.2f'):>8} {num('peak_angular_acc_radps2', '9.1f'):>9} "
                  f"{num('stroke_m', '7.4f'):>7} {num('sinkage_m', '7.4f'):>7} {num('max_tilt_deg', '6.2f'):>6} "
                  f"{num('tip_over_margin_deg', '6.1f'):>6} {'yes' if r['passed'] else 'no':>5}")
        for f_ in failed:
            print(f"case {f_['case']}: {f_['error']}")
        print(f"{sum(r['passed'] for r in rows)}/{len(rows)} pass, {len(failed)} landings failed; "
              f"{mode}, {wall:.2f} s; {csv_path}, {pq_path}" + (f", {png}" if png else ""))
    return 0


def strip(rows):
    """Rows without where and how long they ran: what must agree bit for bit between runs."""
    return [{k: v for k, v in r.items() if k not in RUN_KEYS} for r in rows]


def _package_zip():
    """This package as a zip for `Client.upload_file`, in a folder removed at exit."""
    import tempfile
    import zipfile
    d = pathlib.Path(tempfile.mkdtemp(prefix="touchdown-tools-"))
    atexit.register(shutil.rmtree, d, True)
    z = d / "touchdown_tools.zip"
    with zipfile.ZipFile(z, "w") as f:
        for p in sorted(HERE.glob("*.py")):
            f.write(p, f"touchdown_tools/{p.name}")
    return z


def script():
    """The `touchdown-sweep` command (and `python -m touchdown_tools.sweep`)."""
    # Run as the module `touchdown_tools.sweep`, not `__main__`, so Dask pickles run_case by
    # reference and the workers keep one FMU instance per process in that module's _WORKER.
    from touchdown_tools import sweep as _self
    return _self.main()


if __name__ == "__main__":
    sys.exit(script())
