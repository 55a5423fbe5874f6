"""Lands the lander on Touchdown.fmu from fmpy, as the study did with ADAMS and EDEM.

An fmpy master (FMU2Slave) with its own 6-DOF rigid-body integrator: every communication
step [t, t + h] it hands the FMU the lander's pose and twist at t, calls fmi2DoStep, and
reads back the mean contact wrench over that step (impulse / h; the FMU's outputs are means
over the last step, a one-step delay the master absorbs by integrating the impulse over the
same step). The pose then moves with the twist it handed over (where the FMU left the
lander), the momenta take the step's contact and gravity impulse. This is the same scheme
as `touchdown land` in Rust, so the two give the same landing.

    python -m touchdown_tools.land              # slopes 0 5 10 15, the study lander
    python -m touchdown_tools.land --slopes 0 10 --scene footpad-regolith-tiny --duration 0.02

Writes results/land-py-<scene>-<slope>.csv per run, PNG plots of overload (g) and angular
acceleration against time when matplotlib is installed, and prints a summary table. The
centre of mass is the lander frame's origin. The study lander (the default) is the lander its
scene file names (the FMU's resources/scenes/study-lander.toml, `[lander]`), at full scale
(`[similitude]`: the FMU drives it at full scale): 1,200 kg, its origin at its centre of mass.
In the other scenes the origin lies 10 mm above the lowest point (the pad's centre, or inside
the cobweb buffer near its bottom); the default mass bears 4 kPa on the pad under lunar
gravity (as `touchdown land` chooses it), the inertia is a solid cylinder of the pad's radius
and twice its radius high.

As a module (touchdown_tools.sweep imports it): `fly(slave, md, ...)` runs one landing on an
instantiated FMU2Slave, with a horizontal velocity and an initial pitch and roll, and leaves
the instance terminated, ready for fmi2Reset and the next landing; `land(...)` is `fly` on a
fresh instance.
"""

import argparse
import csv
import math
import os
import pathlib
import sys
import time
import tomllib

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from . import repo_root

ROOT = repo_root()
G0 = 9.80665
BEARING_PRESSURE = 4000.0  # Pa
# Footprint radius of each scene, m (the cobweb's outer radius, the footpad's radius; the
# four-leg lander: the farthest rim of its feet), as `touchdown land` reads it from the
# scene's probes: the inertia's radius and the tilt's lever.
PAD_RADIUS = {"study-lander": 0.4, "cobweb-lander": 0.1, "cobweb-lander-tiny": 0.03,
              "footpad-regolith": 0.1, "footpad-regolith-tiny": 0.03,
              "four-leg-lander": 0.12 * math.sqrt(2) + 0.03, "hex-block": 0.05 * math.sqrt(2)}
# Area the default mass bears on at BEARING_PRESSURE, m2 (the scene's bearing_area).
BEARING_AREA = {s: math.pi * r ** 2 for s, r in PAD_RADIUS.items()}
BEARING_AREA["four-leg-lander"] = 4 * math.pi * 0.03 ** 2
BEARING_AREA["hex-block"] = 0.06 ** 2
# Height of the lander frame's origin above its lowest point, m, in every scene
# (src/scene/footpad.rs, src/scene/cobweb_lander.rs).
PAD_HALF_HEIGHT = 0.01
# The lowest point's clearance above the highest grain at the start, m (in the model).
START_CLEARANCE = 0.0005


def scene_file(unzipped, scene):
    """The built-in scene's file as the FMU ships it (resources/scenes/<scene>.toml), parsed."""
    return tomllib.loads((pathlib.Path(unzipped) / "resources" / "scenes" / f"{scene}.toml").read_text())


def scene_lander(unzipped, scene):
    """(mass kg, principal inertia kg m2, origin's start height m, start clearance m) of the
    lander `scene` names in its `[lander]`, in the units the FMU drives it in (a
    `[similitude]` model's at full scale); None for a scene that names none."""
    doc = scene_file(unzipped, scene)
    lander = doc.get("lander")
    if lander is None:
        return None
    lam = doc.get("similitude", {}).get("length_scale", 1.0)
    # As the scene raises its origin to the centre of mass (src/scene/lander.rs).
    z = (PAD_HALF_HEIGHT + START_CLEARANCE + (lander["com_height_m"] - PAD_HALF_HEIGHT)) / lam
    return (lander["mass_kg"] / lam ** 3, [i / lam ** 5 for i in lander["inertia_kg_m2"]], z,
            START_CLEARANCE / lam)


def start_z(unzipped, scene):
    """Where `scene` starts the lander frame's origin, m: the start value of `lander.pos.z`
    in the scene's own FMU variant (touchdown_fmu::variables::start_z)."""
    lander = scene_lander(unzipped, scene)
    return lander[2] if lander else PAD_HALF_HEIGHT + START_CLEARANCE

INPUTS = [
    "lander.pos.x", "lander.pos.y", "lander.pos.z",
    "lander.rot.w", "lander.rot.x", "lander.rot.y", "lander.rot.z",
    "lander.vel.x", "lander.vel.y", "lander.vel.z",
    "lander.omega.x", "lander.omega.y", "lander.omega.z",
]
OUTPUTS = [
    "contact.force.x", "contact.force.y", "contact.force.z",
    "contact.torque.x", "contact.torque.y", "contact.torque.z",
    "buffer.stroke", "soil.sinkage", "buffer.energy", "soil.energy", "energy.residual",
]
HEADER = [
    "t", "pos_x", "pos_y", "pos_z", "rot_w", "rot_x", "rot_y", "rot_z",
    "vel_x", "vel_y", "vel_z", "omega_x", "omega_y", "omega_z",
    "force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z",
    "overload_g", "angular_acc", "stroke", "sinkage",
    "kinetic_energy", "potential_energy", "buffer_energy", "soil_energy", "energy_residual",
]


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    ])


def qrot(q):
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def qexp(v):
    a = np.linalg.norm(v)
    if a == 0.0:
        return np.array([1.0, 0.0, 0.0, 0.0])
    return np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * v / a])


class Body:
    """A rigid lander: mass, principal inertia, pose and twist in the world frame."""

    def __init__(self, mass, inertia, pos, rot, vel):
        self.m, self.I = mass, np.diag(inertia)
        self.pos, self.rot = np.array(pos, float), np.array(rot, float)
        self.vel, self.omega = np.array(vel, float), np.zeros(3)

    def inertia_world(self):
        r = qrot(self.rot)
        return r @ self.I @ r.T

    def kinetic(self):
        return 0.5 * self.m * self.vel @ self.vel + 0.5 * self.omega @ self.inertia_world() @ self.omega

    def step(self, h, force, torque, g):
        l0 = self.inertia_world() @ self.omega
        self.pos = self.pos + h * self.vel
        q = qmul(qexp(h * self.omega), self.rot)
        self.rot = q / np.linalg.norm(q)
        self.vel = self.vel + h * (force / self.m + g)
        self.omega = np.linalg.solve(self.inertia_world(), l0 + h * torque)


def land(fmu, unzipped, md, scene, slope, speed, mass, h, duration, gravity, cg_height=0.0):
    """One landing on a fresh instance of the FMU (instantiated here, freed at the end)."""
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"land-{slope}")
    s.instantiate()
    try:
        return fly(s, md, scene, slope, speed, mass, h, duration, gravity, cg_height=cg_height)
    finally:
        s.freeInstance()


def tilt_pose(pos, rot, pitch, roll, radius, origin_height=PAD_HALF_HEIGHT):
    """The start pose pitched (about y) and rolled (about x), in deg, and raised so the pad's
    lowest point is no lower than the upright pad's face: the same clearance to the bed.
    `origin_height` is the lander frame's origin above the pad's face, m."""
    if pitch == 0.0 and roll == 0.0:
        return np.array(pos, float), np.array(rot, float)
    qp = np.array([math.cos(math.radians(pitch) / 2), 0.0, math.sin(math.radians(pitch) / 2), 0.0])
    qr = np.array([math.cos(math.radians(roll) / 2), math.sin(math.radians(roll) / 2), 0.0, 0.0])
    q = qmul(qmul(qp, qr), np.array(rot, float))
    q = q / np.linalg.norm(q)
    cos_t = min(1.0, max(-1.0, qrot(q)[2, 2]))
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    lift = origin_height * (cos_t - 1.0) + radius * sin_t
    return np.array(pos, float) + np.array([0.0, 0.0, max(0.0, lift)]), q


def tilt_deg(rot):
    """Angle between the lander's axis (body z) and the world vertical, deg."""
    return math.degrees(math.acos(min(1.0, max(-1.0, qrot(rot)[2, 2]))))


def fly(s, md, scene, slope, speed, mass, h, duration, gravity, vel_h=(0.0, 0.0), pitch=0.0,
        roll=0.0, params=None, stop_tilt_deg=None, cg_height=0.0):
    """One landing on an instantiated FMU2Slave `s` (fresh, or after fmi2Reset), which it
    sets up, initializes and terminates. `vel_h` is the horizontal velocity (x, y) at
    touchdown, m/s; `pitch` and `roll` the initial attitude, deg; `params` more parameters
    by name ({"fidelity": 2, "seed": 1, "threads": 1}, Integer-valued); `stop_tilt_deg` ends
    the landing ("tipped-over") once the lander's axis leans further than that from the
    vertical; `cg_height` puts the centre of mass that far above the lander frame's origin
    on its axis, m (the rows then hold the centre of mass's pose and twist; the FMU gets
    the origin's, and its torque about the origin is moved to the centre of mass).
    Returns (mass, rows, ending, wall_s)."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    start = {v.name: float(v.start) for v in md.modelVariables if v.name in INPUTS}
    named = scene_lander(s.unzipDirectory, scene)
    start["lander.pos.z"] = named[2] if named else PAD_HALF_HEIGHT + START_CLEARANCE
    # The origin above the pad's face: the start height less the clearance (at the scale
    # the FMU is driven in).
    origin_height = named[2] - named[3] if named else PAD_HALF_HEIGHT
    radius = PAD_RADIUS[scene]
    if named:
        # The scene's lander; another mass scales its inertia with it.
        mass = mass or named[0]
        inertia = [i * mass / named[0] for i in named[1]]
    else:
        mass = mass or BEARING_PRESSURE * BEARING_AREA[scene] / gravity
        hgt = 2 * radius
        ixx = mass * (3 * radius ** 2 + hgt ** 2) / 12
        inertia = [ixx, ixx, 0.5 * mass * radius ** 2]
    s.setupExperiment(startTime=0.0)
    s.setString([vr["scene"]], [scene])
    s.setReal([vr["slope"], vr["gravity"]], [slope, gravity])
    for name, x in (params or {}).items():
        s.setInteger([vr[name]], [int(x)])
    s.enterInitializationMode()
    s.exitInitializationMode()
    pos, rot = tilt_pose([start[f"lander.pos.{c}"] for c in "xyz"],
                         [start[f"lander.rot.{c}"] for c in "wxyz"], pitch, roll, radius,
                         origin_height)
    vel = [0.0, 0.0, -speed] if tuple(vel_h) == (0.0, 0.0) else [vel_h[0], vel_h[1], -speed]
    cg = np.array([0.0, 0.0, cg_height])
    pos = np.asarray(pos, dtype=float) + qrot(np.asarray(rot, dtype=float)) @ cg
    body = Body(mass, inertia, pos, rot, vel)
    z0, g = body.pos[2], np.array([0.0, 0.0, -gravity])
    up = np.array([math.sin(math.radians(slope)), 0.0, math.cos(math.radians(slope))])
    in_refs = [vr[n] for n in INPUTS]
    out_refs = [vr[n] for n in OUTPUTS]
    rows = [[0.0, *body.pos, *body.rot, *body.vel, *body.omega] + [0.0] * 10
            + [body.kinetic(), 0.0, 0.0, 0.0, 0.0]]
    touched, ending, t0 = False, "duration", time.perf_counter()
    n = max(1, round(duration / h))
    for k in range(n):
        t = k * h
        arm = qrot(body.rot) @ cg  # from the origin to the centre of mass
        s.setReal(in_refs, [*(body.pos - arm), *body.rot,
                            *(body.vel - np.cross(body.omega, arm)), *body.omega])
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        o = s.getReal(out_refs)
        f, tq = np.array(o[0:3]), np.array(o[3:6])
        tq = tq - np.cross(arm, f)
        w0 = body.omega
        body.step(h, f, tq, g)
        overload = np.linalg.norm(f) / (mass * G0)
        alpha = np.linalg.norm(body.omega - w0) / h
        rows.append([(k + 1) * h, *body.pos, *body.rot, *body.vel, *body.omega, *f, *tq,
                     overload, alpha, o[6], o[7], body.kinetic(), mass * gravity * (body.pos[2] - z0),
                     o[8], o[9], o[10]])
        free = np.linalg.norm(f) <= 1e-9 * mass * G0
        touched |= not free
        if stop_tilt_deg is not None and tilt_deg(body.rot) > stop_tilt_deg:
            ending = "tipped-over"
            break
        if touched and free and body.vel @ up > 0.0:
            ending = "rebound"
            break
    wall = time.perf_counter() - t0
    s.terminate()
    return mass, np.array(rows), ending, wall


def overload_peaks(t, ov):
    """The distinct overload peaks, in time order: local maxima of the overload above 30% of
    its largest that are separated from the previous peak by a dip below 70% of the smaller
    of the two (the study reads one peak on flat ground, two on a slope)."""
    top = float(ov.max()) if len(ov) else 0.0
    peaks, dip = [], math.inf
    for k in range(1, len(ov) - 1):
        dip = min(dip, ov[k])
        if ov[k] >= ov[k - 1] and ov[k] > ov[k + 1] and ov[k] >= 0.3 * top:
            if not peaks or dip < 0.7 * min(peaks[-1][1], ov[k]):
                peaks.append((float(t[k]), float(ov[k])))
                dip = math.inf
            elif ov[k] > peaks[-1][1]:
                peaks[-1] = (float(t[k]), float(ov[k]))
                dip = math.inf
    return peaks


def summary(rows, mass, speed, slope):
    col = {n: i for i, n in enumerate(HEADER)}
    t, ov, aa = rows[:, 0], rows[:, col["overload_g"]], rows[:, col["angular_acc"]]
    up = np.array([math.sin(math.radians(slope)), 0.0, math.cos(math.radians(slope))])
    vup = rows[:, col["vel_x"]:col["vel_z"] + 1] @ up
    touched = np.cumsum(ov > 0) > 0
    i, j = int(np.argmax(ov)), int(np.argmax(aa))
    last = rows[-1]
    return {
        "peak_overload_g": ov[i], "peak_overload_t": t[i],
        "peaks": overload_peaks(t, ov),
        "peak_angular_acc_radps2": aa[j], "peak_angular_acc_t": t[j],
        "stroke_m": last[col["stroke"]], "sinkage_m": last[col["sinkage"]],
        "rebound_speed_mps": max(0.0, float(vup[touched].max())) if touched.any() else 0.0,
        "impact_energy_j": 0.5 * mass * speed ** 2,
        "buffer_energy_j": last[col["buffer_energy"]], "soil_energy_j": last[col["soil_energy"]],
        "energy_residual_j": last[col["energy_residual"]],
    }


def plot(path, rows, title):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    col = {n: i for i, n in enumerate(HEADER)}
    fig, ax = plt.subplots(figsize=(9, 5.5))
    ax.plot(rows[:, 0], rows[:, col["overload_g"]], "r-", label="overload (g)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("overload (g)")
    ax2 = ax.twinx()
    ax2.plot(rows[:, 0], rows[:, col["angular_acc"]], "b-", label="angular acceleration")
    ax2.set_ylabel("angular acceleration (rad/s$^2$)")
    ax.set_title(title)
    fig.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fmu", default=os.environ.get("TOUCHDOWN_FMU", ROOT / "target/fmu/Touchdown.fmu"))
    p.add_argument("--slopes", type=float, nargs="+", default=[0.0, 5.0, 10.0, 15.0])
    p.add_argument("--speed", type=float, default=3.6, help="vertical touchdown speed, m/s")
    p.add_argument("--scene", default="study-lander", choices=sorted(PAD_RADIUS))
    p.add_argument("--mass", type=float, default=None, help="lander mass, kg")
    p.add_argument("--h", type=float, default=1e-4, help="communication step, s")
    p.add_argument("--duration", type=float, default=0.3, help="longest simulated time, s")
    p.add_argument("--gravity", type=float, default=1.62)
    p.add_argument("--cg-height", type=float, default=0.0,
                   help="centre of mass above the lander frame's origin, m (0: at it)")
    p.add_argument("--out", default=ROOT / "results")
    a = p.parse_args(argv)
    for name, x, ok in [("--speed", a.speed, a.speed >= 0), ("--h", a.h, a.h > 0),
                        ("--duration", a.duration, a.duration > 0),
                        ("--mass", a.mass, a.mass is None or a.mass > 0)]:
        if x is not None and not (math.isfinite(x) and ok):
            p.error(f"{name}: bad value {x}")
    for s in a.slopes:
        if not (math.isfinite(s) and 0.0 <= s <= 30.0):
            p.error(f"--slopes: {s} is outside [0, 30] deg")
    fmu = pathlib.Path(a.fmu)
    if not fmu.exists():
        p.error(f"--fmu: {fmu} missing (cargo run --release -p fmu_build)")
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu))
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    table = []
    for slope in a.slopes:
        mass, rows, ending, wall = land(fmu, unzipped, md, a.scene, slope, a.speed, a.mass,
                                        a.h, a.duration, a.gravity, a.cg_height)
        cg = f"-cg{a.cg_height:g}" if a.cg_height else ""
        stem = out / f"land-py-{a.scene}-{slope:g}{cg}"
        with open(f"{stem}.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(HEADER)
            w.writerows(rows.tolist())
        plotted = plot(f"{stem}.png", rows, f"{a.scene}: {a.speed} m/s on {slope:g} deg")
        s = summary(rows, mass, a.speed, slope)
        s.update(slope=slope, mass=mass, ending=ending, wall_s=wall, csv=f"{stem}.csv",
                 png=f"{stem}.png" if plotted else None)
        table.append(s)
    print(f"{'slope':>5} {'mass':>7} {'peak g':>8} {'at s':>7} {'peak alpha':>10} {'at s':>7} "
          f"{'stroke':>7} {'sink m':>7} {'rebound':>7} {'E_in J':>8} {'buf J':>6} {'soil J':>7} "
          f"{'resid J':>7} {'end':>8} {'wall s':>6}")
    for s in table:
        print(f"{s['slope']:5g} {s['mass']:7.2f} {s['peak_overload_g']:8.2f} {s['peak_overload_t']:7.4f} "
              f"{s['peak_angular_acc_radps2']:10.1f} {s['peak_angular_acc_t']:7.4f} {s['stroke_m']:7.4f} "
              f"{s['sinkage_m']:7.4f} {s['rebound_speed_mps']:7.3f} {s['impact_energy_j']:8.2f} "
              f"{s['buffer_energy_j']:6.2f} {s['soil_energy_j']:7.2f} {s['energy_residual_j']:7.3f} "
              f"{s['ending']:>8} {s['wall_s']:6.2f}")
    for s in table:
        peaks = ", ".join(f"{g:.1f} g at {tp:.4f} s" for tp, g in s["peaks"])
        print(f"  slope {s['slope']:g}: {len(s['peaks'])} overload peak(s): {peaks}")
    if not any(s["png"] for s in table):
        print("(matplotlib not installed: CSVs only, no plots)")
    return table


def script():
    """The `touchdown-land` command."""
    main()
    return 0


if __name__ == "__main__":
    sys.exit(script())
