//! Stability at the extremes of every range a landing takes, on the small DEM scenes: the
//! communication step from 1e-5 to 0.05 s, touchdown speeds from 0.1 to 10 m/s, slopes to
//! 30 deg with horizontal speed, no gravity, and a time step forced past its limit. Each
//! case asserts finite outputs, an energy book that closes (the engine never makes energy
//! beyond its residual bound) and a physically sound result.
//!
//! The residual bound: the engine's ledger leaves about 1% of the energy it dissipates
//! unbooked at the default step (tests/energy.rs, a dissipative gas); a landing dissipates
//! at most its impact energy plus what gravity does, so 2% of that is the bound used here.

use touchdown::coupling::{Coupling, Outputs, Pose, Twist};
use touchdown::engine::body::Shape;
use touchdown::engine::particles::FIXED;
use touchdown::engine::vec3::*;
use touchdown::engine::EngineError;
use touchdown::fidelity::Model;
use touchdown::landing::{self, Ending, Landing, LandingConfig, Summary};
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog::{self, SceneParams};

fn finite(o: &Outputs) -> bool {
    o.force.iter().chain(&o.torque).all(|x| x.is_finite())
        && [
            o.stroke,
            o.buffer_energy,
            o.soil_energy,
            o.sinkage,
            o.residual,
        ]
        .iter()
        .all(|x| x.is_finite())
}

fn scene(name: &str, p: &SceneParams) -> Coupling {
    let (w, spec) = catalog::build(name, p, cache_folder(None).as_deref()).unwrap();
    Coupling::new(w, spec).unwrap()
}

/// The lander driven down at `speed` (m/s) from its start pose for `time` s in steps of `h`:
/// the motion is prescribed, so the summed impulse is the integral of the contact force
/// whatever h is.
fn prescribed(c: &mut Coupling, speed: f64, time: f64, h: f64) -> (f64, Outputs) {
    let spec = c.spec().clone();
    let n = (time / h).round() as usize;
    let mut impulse = 0.0;
    let mut out = c.outputs();
    for k in 0..n {
        let t = k as f64 * h;
        let pose = Pose {
            pos: sub(spec.start_pos, [0.0, 0.0, speed * t]),
            rot: spec.start_rot,
        };
        let tw = Twist {
            vel: [0.0, 0.0, -speed],
            omega: [0.0; 3],
        };
        out = c.do_step(t, h, &pose, &tw, None).unwrap();
        assert!(finite(&out), "h = {h} s, t = {t} s: {out:?}");
        impulse += out.force[2] * h;
    }
    (impulse, out)
}

/// Communication steps from 1e-5 s (a step shorter than the engine's own) to 0.05 s (the
/// whole 50 ms descent in one step, some 1,200 sub-steps on the footpad, 21,000 under the
/// cobweb): the impulse agrees within 1% with that at 1e-4 s. Fair because the force output
/// is the exact mean over each step and the motion is prescribed; only the sub-step
/// (h / ceil(h / dt)) differs between runs, which moves the bed's response by a fraction
/// of a percent.
#[test]
fn communication_steps_from_1e_5_to_0_05_s_give_one_impulse() {
    let p = SceneParams::default();
    for name in ["footpad-regolith-tiny", "cobweb-lander-tiny"] {
        let (speed, time) = (0.4, 0.05);
        let (reference, _) = prescribed(&mut scene(name, &p), speed, time, 1e-4);
        assert!(reference > 0.01, "{name}: it touched ({reference} N s)");
        for h in [1e-5, 1e-3, 1e-2, 0.05] {
            let mut c = scene(name, &p);
            let (imp, out) = prescribed(&mut c, speed, time, h);
            let dev = imp / reference - 1.0;
            assert!(
                dev.abs() < 0.01,
                "{name}: impulse {imp:.6} N s at h = {h} s vs {reference:.6} at 1e-4 s ({:+.3}%)",
                100.0 * dev
            );
            // The pad's work is about the mean force times the descent: the books close
            // to 2% of it.
            let work = imp / time * speed * time;
            assert!(
                out.residual.abs() < 0.02 * work,
                "{name}, h = {h} s: residual {} J of about {work} J put in",
                out.residual
            );
        }
    }
}

fn config(scene: &str, speed: f64, h: f64, duration: f64) -> LandingConfig {
    LandingConfig {
        scene: scene.into(),
        speed,
        h,
        duration,
        threads: 1,
        ..Default::default()
    }
}

/// Lands and hands back the world's state too, and the energy the bed holds at the end
/// beyond what it held at the start (grains still moving, lifted or pressed), J. Counted on
/// a bare pad only, where every particle is the bed's: a buffer's crush work (its
/// `buffer.energy`) already holds what the buffer stores, and the ledger does not tell the
/// buffer's particles from the bed's.
fn land(cfg: &LandingConfig) -> (Landing, Summary, Model, f64) {
    let mut m = landing::model(cfg).unwrap();
    let stored = |m: &Model| match m {
        Model::Dem(c, _) if c.spec().buffers.is_empty() => c.world().ledger().mechanical(),
        Model::Dem(..) => 0.0,
        _ => panic!("DEM expected"),
    };
    let before = stored(&m);
    let l = landing::land_on(cfg, &mut m, |s| {
        assert!(finite(&s.out), "t = {}: {:?}", s.t, s.out);
    })
    .unwrap();
    let s = l.summary();
    let bed = stored(&m) - before;
    (l, s, m, bed)
}

/// The energy books close: the engine's residual within 2% of what came in (module doc);
/// the lander's energy at the end, the buffer's and the soil's take what came in, less the
/// engine's residual, plus the explicit exchange's own gain, within that bound too.
fn books_close(name: &str, l: &Landing, s: &Summary, bed: f64) {
    let last = l.samples.last().unwrap();
    let fall = l.mass * l.config.gravity * (l.start.pos[2] - last.body.pos[2]).max(0.0);
    let came_in = s.impact_energy_j + fall;
    assert!(
        s.energy_residual_j.abs() < 0.02 * came_in,
        "{name}: residual {} J of {came_in} J",
        s.energy_residual_j
    );
    let left = last.body.kinetic_energy()
        + l.mass * l.config.gravity * (last.body.pos[2] - l.start.pos[2]);
    let taken = s.buffer_energy_j + s.soil_energy_j;
    // What the bed still holds at the end (grains moving, lifted, contacts pressed: much
    // where the landing ends mid-plough, as a tip-over does), the engine's residual and
    // the exchange's gain are booked; the gap left is the pad's share of the contact
    // springs (the ledger counts them all with the bed) and the exchange's error beyond its
    // estimate. Measured: 1.9% of what came in at 10 m/s on the footpad, under 1%
    // elsewhere.
    let gap = 0.5 * l.mass * norm2(l.start.vel) - left - taken - bed - s.energy_residual_j
        + s.coupling_energy_j;
    eprintln!(
        "{name}: in {came_in:.4} J, residual {:.4}, bed keeps {bed:.4}, gap {gap:.4}, exchange {:.4}",
        s.energy_residual_j, s.coupling_energy_j
    );
    assert!(
        gap.abs() < 0.025 * came_in + norm(last.out.force) * 1e-3,
        "{name}: in {came_in} J, lander keeps {left}, buffer {} + soil {}, bed {bed}, residual {}, exchange {}: gap {gap} J",
        s.buffer_energy_j,
        s.soil_energy_j,
        s.energy_residual_j,
        s.coupling_energy_j
    );
}

/// No grain has gone through the container: inside its wall's radius (plus a radius) and
/// above its floor.
fn contained(name: &str, m: &Model) {
    let Model::Dem(c, _) = m else {
        panic!("DEM expected")
    };
    let w = c.world();
    let ps = w.particles();
    let lander: Vec<usize> = c.spec().bodies.iter().map(|b| b.id).collect();
    for (id, b) in w.bodies().bodies.iter().enumerate() {
        // The container, not the lander's housing (the bed lies outside that).
        if lander.contains(&id) {
            continue;
        }
        if let Shape::Cylinder {
            radius,
            half_height,
            wall: true,
        } = b.shape
        {
            let axis: V3 = (b.rot * nalgebra::Vector3::new(0.0, 0.0, 1.0)).into();
            for i in (0..ps.len()).filter(|&i| ps.flags[i] & FIXED == 0) {
                let d = sub(ps.pos[i], b.pos);
                let along = dot(d, axis);
                let radial = norm(sub(d, scale(axis, along)));
                // A grain thrown over the rim is not one that went through the wall.
                if along.abs() <= half_height {
                    assert!(
                        radial < radius + 1.01 * ps.radius[i],
                        "{name}: grain {i} outside its wall ({radial} m from the axis, wall {radius} m)"
                    );
                }
            }
        }
    }
    for i in (0..ps.len()).filter(|&i| ps.flags[i] & FIXED == 0) {
        assert!(
            ps.pos[i][2] > -ps.radius[i],
            "{name}: grain {i} under the floor at {:?}",
            ps.pos[i]
        );
    }
}

/// 0.1 m/s on the coarse-grained tiny bed (5 mm grains under the pad, 10 mm round them): the
/// light pad hops (it leaves at 0.07 m/s) and rocks on the grains, then settles: over its last 0.2 s it moves less than half a millimetre and the ground
/// carries its weight. It never bounces faster than it came.
#[test]
fn a_gentle_touchdown_settles_and_carries_the_weight() {
    let name = "footpad-regolith-tiny";
    let cfg = LandingConfig {
        until_rest: true,
        ..config(name, 0.1, 1e-4, 1.0)
    };
    let (l, s, m, bed) = land(&cfg);
    assert!(
        s.rebound_speed_mps < cfg.speed,
        "rebound {} m/s",
        s.rebound_speed_mps
    );
    let tail: Vec<_> = l
        .samples
        .iter()
        .filter(|x| x.t > l.samples.last().unwrap().t - 0.2)
        .collect();
    let z: Vec<f64> = tail.iter().map(|x| x.body.pos[2]).collect();
    let span =
        z.iter().cloned().fold(f64::MIN, f64::max) - z.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        span < 5e-4,
        "still moving: {span} m over the last 0.2 s ({:?})",
        l.ending
    );
    let mean_fz = tail.iter().map(|x| x.out.force[2]).sum::<f64>() / tail.len() as f64;
    let weight = l.mass * cfg.gravity;
    // The bed's grains still creep and the pad rocks on them, hence 5%.
    assert!(
        (mean_fz / weight - 1.0).abs() < 0.05,
        "mean force {mean_fz} N at rest vs weight {weight} N"
    );
    // It must bed in, and be carried as a shallow footing: a sinkage under the pad's
    // diameter (Terzaghi's bearing capacity is for footings no deeper than they are wide;
    // deeper is punching through). At 4 kPa on 37 deg grains under lunar gravity the
    // capacity lies between general shear (3 mm of embedment) and local shear (84 mm), so
    // theory sets no tighter bound, and the realisation does not either: six 10 mm grains
    // across the pad give 19-38 mm over bed seeds 1-3 (and did before the pour kept its
    // contacts' histories, 19-35 mm), the surface being read at the highest grain under it.
    let pad_diameter = 0.06;
    assert!(
        s.sinkage_m > 0.0 && s.sinkage_m < pad_diameter,
        "sinkage {}",
        s.sinkage_m
    );
    assert!(s.peak_overload_g < 2.0, "{} g", s.peak_overload_g);
    books_close(name, &l, &s, bed);
    contained(name, &m);
}

/// 10 m/s, at a communication step that follows the force's rise (1e-5 s): the ground and
/// the crushed core stop the lander, no grain leaves the container, the books close.
#[test]
fn a_hard_touchdown_is_stopped_and_keeps_its_grains() {
    for name in ["footpad-regolith-tiny", "cobweb-lander-tiny", "hex-block"] {
        let cfg = config(name, 10.0, 1e-5, 0.03);
        let (l, s, m, bed) = land(&cfg);
        let last = l.samples.last().unwrap();
        assert!(
            last.body.vel[2] > -0.5,
            "{name}: still falling at {:?} after {:?}",
            last.body.vel,
            l.ending
        );
        assert!(s.peak_overload_g > 50.0, "{name}: {} g", s.peak_overload_g);
        // The exchange's gain at this step stays small beside the impact energy.
        assert!(
            s.coupling_energy_j < 0.03 * s.impact_energy_j,
            "{name}: exchange made {} J of {}",
            s.coupling_energy_j,
            s.impact_energy_j
        );
        books_close(name, &l, &s, bed);
        contained(name, &m);
        if name == "hex-block" {
            // On a rigid floor the buffer takes it all: a deep crush.
            assert!(s.stroke_m > 0.4 * 0.03, "stroke {}", s.stroke_m);
            assert_eq!(s.sinkage_m, 0.0);
        }
    }
}

/// A 30 deg slope with horizontal speed down it and across it: the lander slides or tips
/// and the summary says how far and how much, with the force pushing out of the ground and
/// friction holding against the slide.
#[test]
fn a_steep_slope_with_drift_reports_slide_and_lean() {
    let name = "footpad-regolith-tiny";
    for vh in [[1.0, 0.0], [-1.0, 0.5]] {
        let cfg = LandingConfig {
            slope_deg: 30.0,
            vel_h: vh,
            ..config(name, 2.0, 1e-4, 0.2)
        };
        let (l, s, m, bed) = land(&cfg);
        let up = [30f64.to_radians().sin(), 0.0, 30f64.to_radians().cos()];
        assert!(
            matches!(
                l.ending,
                Ending::Rebound | Ending::Rest | Ending::TippedOver | Ending::Duration
            ),
            "{:?}",
            l.ending
        );
        assert!(
            s.slide_m > 0.0 && s.slide_m < 0.5,
            "{vh:?}: slide {}",
            s.slide_m
        );
        assert!(s.max_tilt_deg >= 29.0, "{vh:?}: lean {}", s.max_tilt_deg);
        // The ground stopped the approach along its normal, and what held the slide (base
        // friction, the grains the pad ploughs) pushed against it. Single samples may point
        // anywhere while the pad ploughs; the impulses may not.
        let v0 = l.start.vel;
        let vt0 = sub(v0, scale(up, dot(v0, up)));
        let (mut normal, mut along) = (0.0, 0.0);
        for x in &l.samples {
            normal += dot(x.out.force, up) * cfg.h;
            along += dot(x.out.force, vt0) / norm(vt0) * cfg.h;
        }
        // Drifting down the slope on the coarse grains, the pad's leading edge digs in and it
        // tips over (the landing ends there) while still sinking at 0.7 m/s: the ground has
        // then pushed out of it, but not yet stopped it.
        let approach = l.mass * -dot(v0, up);
        assert!(
            normal > 0.0 && (normal > approach || l.ending == Ending::TippedOver),
            "{vh:?}: normal impulse {normal} N s, approach momentum {approach} ({:?})",
            l.ending
        );
        if l.ending == Ending::TippedOver {
            assert!(
                s.max_tilt_deg > landing::TIP_OVER_DEG,
                "{vh:?}: tipped at {}",
                s.max_tilt_deg
            );
        }
        assert!(along < 0.0, "{vh:?}: impulse {along} N s along the drift");
        books_close(name, &l, &s, bed);
        contained(name, &m);
    }
}

/// Without gravity a bed cannot be settled: the scene is refused with a message that says
/// so; the bed-less hex-block lands, crushes and flies off.
#[test]
fn zero_gravity_refuses_a_bed_and_runs_a_specimen() {
    let p = SceneParams {
        gravity: 0.0,
        ..Default::default()
    };
    for name in [
        "footpad-regolith-tiny",
        "cobweb-lander-tiny",
        "four-leg-lander",
    ] {
        let e = catalog::build(name, &p, cache_folder(None).as_deref())
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains("settled") && e.contains("gravity"),
            "{name}: {e}"
        );
    }
    let cfg = LandingConfig {
        gravity: 0.0,
        ..config("hex-block", 2.0, 1e-4, 0.03)
    };
    let (l, s, m, bed) = land(&cfg);
    assert!(matches!(l.ending, Ending::Rebound), "{:?}", l.ending);
    assert!(s.stroke_m > 0.0 && s.buffer_energy_j > 0.0);
    books_close("hex-block", &l, &s, bed);
    contained("hex-block", &m);
}

/// A time step forced past the stability limit is refused with a message naming the limit;
/// just under it is taken.
#[test]
fn a_step_past_the_limit_is_refused_naming_it() {
    for name in ["footpad-regolith-tiny", "cobweb-lander-tiny", "hex-block"] {
        let (mut w, _) =
            catalog::build(name, &SceneParams::default(), cache_folder(None).as_deref()).unwrap();
        let (limit, which) = w.limits().min();
        let e = w.set_step(1.01 * limit).unwrap_err();
        assert!(matches!(e, EngineError::Unstable { .. }), "{name}: {e}");
        let msg = e.to_string();
        assert!(
            msg.contains(which) && msg.contains("limit"),
            "{name}: {msg}"
        );
        w.set_step(0.99 * limit).unwrap();
    }
}
