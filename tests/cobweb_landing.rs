//! The cobweb-buffered lander (tiny scene) through the coupling: the glued face carries the
//! hanging buffer's weight, the wrench balances the lander's momentum, the books close.

use touchdown::coupling::{Pose, Twist};
use touchdown::engine::particles::FIXED;
use touchdown::engine::vec3::*;
use touchdown::landing::{self, LandingConfig};

fn config() -> LandingConfig {
    LandingConfig {
        scene: "cobweb-lander-tiny".into(),
        speed: 3.6,
        h: 1e-4,
        duration: 0.03,
        threads: 1,
        ..Default::default()
    }
}

/// Held still in the air, the lander carries the weight of the buffer hanging from its
/// glued face: the mean force over 10 ms is the free buffer particles' weight. The buffer
/// starts unstressed and rings on its bonds; over 10 ms (many periods of a 30 mm column of
/// stiff bonds) the ringing's momentum is a small part of the weight's impulse: 2% is fair.
#[test]
fn the_glued_face_carries_the_hanging_buffer() {
    let cfg = config();
    let mut c = landing::coupling(&cfg).unwrap();
    let spec = c.spec().clone();
    let foil = c.world().materials().id("al5052-lander").unwrap();
    let ps = c.world().particles();
    let hanging: f64 = (0..ps.len())
        .filter(|&i| ps.material[i] == foil && ps.flags[i] & FIXED == 0)
        .map(|i| ps.mass[i])
        .sum();
    assert!(hanging > 0.0);
    // Lift it 5 mm clear of the bed so only the buffer's weight acts.
    let pose = Pose {
        pos: add(spec.start_pos, [0.0, 0.0, 0.005]),
        rot: spec.start_rot,
    };
    let (h, n) = (1e-4, 100);
    let mut impulse = [0.0; 3];
    for k in 0..n {
        let o = c
            .do_step(k as f64 * h, h, &pose, &Twist::default(), None)
            .unwrap();
        add_assign(&mut impulse, scale(o.force, h));
        assert_eq!(o.stroke, 0.0, "no crush in the air");
    }
    let mean = scale(impulse, 1.0 / (n as f64 * h));
    let weight = -hanging * cfg.gravity;
    assert!(
        (mean[2] - weight).abs() < 0.02 * weight.abs(),
        "mean force {mean:?} N vs hanging weight {weight} N"
    );
    assert!(mean[0].hypot(mean[1]) < 0.02 * weight.abs(), "{mean:?}");
}

/// A step held at rest at the start pose (what the FMU does while an SSP master's inputs
/// have not arrived) does not start the landing: the first moving step after it sets the
/// hanging buffer in motion with the lander, as a first step does, so its force is the one
/// a fresh coupling's first step gives, to within the buffer's weight times the step
/// (the held step let it sag that much longer). Launched at rest instead, the buffer would
/// be jerked to 3.6 m/s by its glued face: 1.25 kN on this 7 kg lander (measured).
#[test]
fn a_held_first_step_does_not_launch_the_buffer_at_rest() {
    let cfg = config();
    let h = cfg.h;
    let moving = Twist {
        vel: [0.0, 0.0, -cfg.speed],
        omega: [0.0; 3],
    };
    let mut fresh = landing::coupling(&cfg).unwrap();
    let spec = fresh.spec().clone();
    let first = |at: f64| Pose {
        pos: add(spec.start_pos, [0.0, 0.0, -cfg.speed * at]),
        rot: spec.start_rot,
    };
    let f_fresh = fresh.do_step(0.0, h, &first(0.0), &moving, None).unwrap();
    let mut held = landing::coupling(&cfg).unwrap();
    let still = held.hold_at_start(0.0, h).unwrap();
    let f_held = held.do_step(h, h, &first(0.0), &moving, None).unwrap();
    let foil = fresh.world().materials().id("al5052-lander").unwrap();
    let ps = fresh.world().particles();
    let weight: f64 = (0..ps.len())
        .filter(|&i| ps.material[i] == foil && ps.flags[i] & FIXED == 0)
        .map(|i| ps.mass[i] * cfg.gravity)
        .sum();
    eprintln!(
        "held {:?} N, then {:?} N; fresh first step {:?} N; buffer weight {weight} N",
        still.force, f_held.force, f_fresh.force
    );
    assert!(
        norm(sub(f_held.force, f_fresh.force)) < weight.max(1e-3),
        "after a held step {:?} N, a fresh first step {:?} N",
        f_held.force,
        f_fresh.force
    );
    assert!(norm(still.force) < 2.0 * weight, "held: {:?}", still.force);
}

/// A landing at 3.6 m/s: the contact impulse equals the lander's change of momentum less
/// gravity's (1%, as on the footpad), the buffer is crushed and absorbs work, and the
/// energy books close to 1% of the impact energy (measured: about 0.1%).
#[test]
fn landing_balances_momentum_and_energy() {
    let cfg = config();
    let c = landing::coupling(&cfg).unwrap();
    let l = landing::land(&cfg, c, |_| {}).unwrap();
    let m = l.mass;
    let h = l.config.h;
    let last = l.samples.last().unwrap();
    let t_end = last.t;
    let mut impulse = [0.0; 3];
    for s in &l.samples {
        add_assign(&mut impulse, scale(s.out.force, h));
    }
    let dp = scale(sub(last.body.vel, l.start.vel), m);
    let expect = sub(dp, scale([0.0, 0.0, -cfg.gravity], m * t_end));
    assert!(impulse[2] > 0.5 * m * cfg.speed, "{impulse:?}");
    assert!(
        norm(sub(impulse, expect)) < 0.01 * norm(impulse),
        "impulse {impulse:?} vs {expect:?}"
    );
    let e_in = l.start.kinetic_energy();
    let out = &last.out;
    assert!(out.buffer_energy > 0.0, "buffer absorbed nothing");
    assert!(
        out.buffer_energy + out.soil_energy < 1.1 * e_in + m * cfg.gravity * 0.05,
        "absorbed {} + {} J of {e_in} J",
        out.buffer_energy,
        out.soil_energy
    );
    assert!(out.stroke >= 0.0 && out.stroke < 0.03);
    assert!(
        out.residual.abs() < 0.01 * e_in,
        "residual {} J of {e_in} J",
        out.residual
    );
    assert!(out.sinkage > 0.0 && out.sinkage < 0.05, "{}", out.sinkage);
}
