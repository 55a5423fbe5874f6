//! Sleeping grains: a settled bed falls asleep, a sphere dropped on it wakes the grains it
//! disturbs and leaves the far ones asleep, and the impact it feels is the one of the same
//! run with sleeping off. The books stay closed, and the bits do not depend on the thread
//! count or on a save and restore in the middle.

mod common;

use common::*;
use touchdown::engine::bond::BondSet;
use touchdown::engine::material::{MaterialTable, RollingModel};
use touchdown::engine::particles::{ParticleSet, FIXED, SLEEPY};
use touchdown::engine::pipeline::Sleep;
use touchdown::{World, WorldSettings};

const R: f64 = 0.0015;
const HALF: f64 = 0.03;
const GRAINS: usize = 3000;
/// The dropped sphere: radius, m, and speed at first touch, m/s.
const BALL_R: f64 = 0.004;
const BALL_V: f64 = 0.5;
/// Time the bed rests before the ball is let go, s.
const REST: f64 = 0.05;
/// Gap the sphere falls before it touches, m.
const GAP: f64 = 0.003;

fn mats() -> MaterialTable {
    let mut mats = MaterialTable::new();
    let mut m = steel(0.7, 0.44, 0.2, RollingModel::SpringDashpot);
    m.young = 5e6;
    m.density = 2500.0;
    mats.add(m).unwrap();
    mats
}

/// The grains poured and settled with background damping, then at rest (velocities cleared)
/// and the highest grain's top, m.
fn settled() -> (ParticleSet, f64) {
    let mut ps = ParticleSet::new();
    for x in lattice(GRAINS, R, HALF, 0.0005, 7) {
        ps.add(x, [0.0; 3], R, 2500.0, 0).unwrap();
    }
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -9.81],
        global_damping: 30.0,
        ledger: false,
        ..Default::default()
    };
    let mut w = World::new(mats(), ps, BondSet::new(), box_walls(0, HALF), settings).unwrap();
    w.set_pool(Some(World::make_pool(2).unwrap()));
    let n = (0.25 / w.dt()) as u64;
    w.step_n(n);
    let mut ps = w.particles().clone();
    for k in 0..ps.len() {
        ps.vel[k] = [0.0; 3];
        ps.omega[k] = [0.0; 3];
    }
    let top = (0..ps.len())
        .map(|k| ps.pos[k][2] + ps.radius[k])
        .fold(f64::MIN, f64::max);
    (ps, top)
}

/// The settled bed with a heavy sphere just above its middle, moving down at `BALL_V`;
/// sleeping as given. The ball is the last particle.
fn drop_world(bed: &ParticleSet, top: f64, sleep: Option<Sleep>, threads: usize) -> World {
    let mut ps = bed.clone();
    let ball = ps
        .add([0.0, 0.0, top + BALL_R + GAP], [0.0; 3], BALL_R, 7800.0, 0)
        .unwrap();
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -9.81],
        sleep,
        ..Default::default()
    };
    let mut w = World::new(mats(), ps, BondSet::new(), box_walls(0, HALF), settings).unwrap();
    let id = w.particles().id[ball];
    w.sleep_loose_grains(sleep).unwrap();
    // The ball is a loose particle too; it is the probe, so it stays awake, held above the
    // bed while the bed comes to rest (and, with sleeping on, falls asleep).
    let b = w.particles().index_of(id).unwrap();
    w.particles_mut().flags[b] &= !SLEEPY;
    w.particles_mut().flags[b] |= FIXED;
    w.set_pool(Some(World::make_pool(threads).unwrap()));
    w
}

fn ball(w: &World) -> usize {
    let p = w.particles();
    (0..p.len())
        .max_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]))
        .unwrap()
}

/// What a drop gives: deepest reach of the ball below the bed's top (m), grains asleep when the ball first touches and at the end, and the ledger.
struct Drop {
    depth: f64,
    asleep_at_touch: usize,
    asleep_at_end: usize,
    residual: f64,
    input: f64,
    slept: f64,
}

fn drop(bed: &ParticleSet, top: f64, sleep: Option<Sleep>, rest: f64) -> Drop {
    let mut w = drop_world(bed, top, sleep, 2);
    w.step_n((rest / w.dt()) as u64);
    let b = ball(&w);
    let p = w.particles_mut();
    p.flags[b] &= !FIXED;
    p.vel[b] = [0.0, 0.0, -BALL_V];
    // Letting the ball go puts its energy on the books (unbooked as input) at the next
    // step: count the residual from after it.
    w.step();
    let residual0 = w.ledger().residual();
    let mut zmin = f64::MAX;
    let mut asleep_at_touch = None;
    let steps = (0.05 / w.dt()) as u64;
    for _ in 0..steps / 10 {
        w.step_n(10);
        let b = ball(&w);
        let z = w.particles().pos[b][2];
        if asleep_at_touch.is_none() && z - BALL_R < top {
            asleep_at_touch = Some(w.particles().asleep());
        }
        zmin = zmin.min(z);
    }
    let l = w.ledger();
    Drop {
        depth: top + BALL_R - zmin,
        asleep_at_touch: asleep_at_touch.unwrap_or(0),
        asleep_at_end: w.particles().asleep(),
        residual: l.residual() - residual0,
        input: l.input(),
        slept: l.sleep,
    }
}

#[test]
fn a_still_bed_sleeps_and_the_dropped_sphere_sinks_as_deep_as_in_the_awake_bed() {
    let (bed, top) = settled();
    // The sinkage of a ball into a loose bed is chaotic: a bed let rest 1 ms longer gives
    // a depth 0.6% different. So both are run from three rest times and their means are
    // compared, within the 1% for a landing's observables.
    let (mut off, mut on) = (Vec::new(), Vec::new());
    for rest in [REST, REST + 1e-3, REST + 1e-2] {
        off.push(drop(&bed, top, None, rest));
        on.push(drop(&bed, top, Some(Sleep::default()), rest));
    }
    let mean = |v: &[Drop]| v.iter().map(|d| d.depth).sum::<f64>() / v.len() as f64;
    let (d_off, d_on) = (mean(&off), mean(&on));
    for (a, b) in off.iter().zip(&on) {
        println!(
            "depth {:.5e} / {:.5e} m, asleep at touch {} end {} of {GRAINS}, slept {:.3e} J, \
             residual {:.3e} / {:.3e} of {:.3e} J",
            a.depth,
            b.depth,
            b.asleep_at_touch,
            b.asleep_at_end,
            b.slept,
            a.residual,
            b.residual,
            b.input
        );
        assert_eq!(a.asleep_at_touch + a.asleep_at_end, 0);
        // Most of the still bed sleeps before the ball arrives; the impact wakes grains.
        assert!(b.asleep_at_touch > GRAINS / 2, "{}", b.asleep_at_touch);
        assert!(b.asleep_at_end < b.asleep_at_touch);
        assert!(b.slept > 0.0);
        // The books close with sleeping as without, the energy sleep took booked.
        for d in [a, b] {
            assert!(
                d.residual.abs() < 1e-3 * d.input,
                "{} of {}",
                d.residual,
                d.input
            );
        }
    }
    let dd = (d_on - d_off).abs() / d_off;
    println!("mean depth {d_off:.5e} / {d_on:.5e} m: {:.2}%", 100.0 * dd);
    assert!(dd < 0.01, "the mean depth moved by {:.3}%", 100.0 * dd);
}

fn bits(w: &World) -> Vec<u64> {
    let p = w.particles();
    let mut out = Vec::new();
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by_key(|&k| p.id[k]);
    for k in order {
        for c in 0..3 {
            out.push(p.pos[k][c].to_bits());
            out.push(p.vel[k][c].to_bits());
            out.push(p.omega[k][c].to_bits());
        }
        out.push(p.flags[k] as u64);
    }
    let l = w.ledger();
    out.push(l.residual().to_bits());
    out.push(l.sleep.to_bits());
    out.push(l.elastic().to_bits());
    out
}

#[test]
fn sleeping_is_deterministic_across_threads_and_a_save_and_restore() {
    let (bed, top) = settled();
    let n = (0.03 / drop_world(&bed, top, None, 1).dt()) as u64;
    let run = |threads| {
        let mut w = drop_world(&bed, top, Some(Sleep::default()), threads);
        w.step_n(n);
        w
    };
    let one = run(1);
    let two = run(2);
    assert!(one.particles().asleep() > 0);
    assert_eq!(bits(&one), bits(&two), "1 and 2 threads differ");
    let mut half = drop_world(&bed, top, Some(Sleep::default()), 2);
    half.step_n(n / 2);
    let mut back = World::restore(&half.save()).unwrap();
    back.set_pool(Some(World::make_pool(2).unwrap()));
    back.step_n(n - n / 2);
    assert_eq!(bits(&one), bits(&back), "a restored run differs");
}

#[test]
fn sleep_settings_are_checked_and_turning_it_off_wakes_every_grain() {
    let (bed, top) = settled();
    let mut w = drop_world(&bed, top, Some(Sleep::default()), 2);
    w.step_n(200);
    assert!(w.particles().asleep() > 0);
    w.set_sleep(None).unwrap();
    assert_eq!(w.particles().asleep(), 0);
    for bad in [
        Sleep::at(0.0, 20),
        Sleep::at(f64::NAN, 20),
        Sleep::at(1e-2, 0),
        Sleep {
            speed: 1e-2,
            steps: 20,
            wake_speed: 5e-3,
        },
    ] {
        let e = w.set_sleep(Some(bad)).unwrap_err().to_string();
        assert!(e.contains("sleep"), "{e}");
    }
}

#[test]
fn a_damping_that_is_not_a_finite_rate_is_refused_by_name() {
    let (bed, top) = settled();
    let mut w = drop_world(&bed, top, None, 1);
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let e = w.set_damping(bad, true).unwrap_err().to_string();
        assert!(e.contains("global_damping"), "{e}");
    }
    assert_eq!(
        w.world_settings().global_damping,
        0.0,
        "a refusal changes nothing"
    );
    w.set_damping(8.0, false).unwrap();
    assert_eq!(w.world_settings().global_damping, 8.0);
    assert!(!w.world_settings().ledger);
}
