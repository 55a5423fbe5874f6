//! Determinism: a 5,000-particle pour with bonded clusters and a moving body gives the same
//! bits on 1 and 2 threads, and continues bit-identically after a save and restore.

mod common;

use common::*;
use touchdown::engine::body::{Body, Shape};
use touchdown::engine::bond::{BondParams, BondSet};
use touchdown::engine::material::{MaterialTable, RollingModel};
use touchdown::engine::particles::ParticleSet;
use touchdown::{World, WorldSettings};

fn pour() -> World {
    pour_with(true)
}

/// The pour, keeping the energy ledger or not.
fn pour_with(ledger: bool) -> World {
    let mut mats = MaterialTable::new();
    let mut m = steel(0.6, 0.4, 0.1, RollingModel::SpringDashpot);
    m.young = 5e6;
    m.density = 2500.0;
    let id = mats.add(m).unwrap();
    let r = 0.0015;
    let half = 0.04;
    let mut ps = ParticleSet::new();
    for x in lattice(5000, r, half, 0.002, 11) {
        ps.add(x, [0.0, 0.0, -0.2], r, 2500.0, id).unwrap();
    }
    // Bond the lowest layers into clusters that will break on landing.
    let mut bonds = BondSet::new();
    let bp = BondParams {
        radius_multiplier: 0.8,
        normal_stiffness: 1e9,
        shear_stiffness: 4e8,
        tensile_strength: 2e3,
        shear_strength: 2e3,
        plastic_moment: f64::INFINITY,
        damping_time: 0.0,
    };
    let zs: Vec<f64> = ps.pos.iter().map(|p| p[2]).collect();
    let made = bonds
        .bond_within(&ps, 0.4 * r, &bp, &|i, j| zs[i] < 0.012 && zs[j] < 0.012)
        .unwrap();
    assert!(made > 1000, "bonded {made}");
    let mut bodies = box_walls(id, half);
    let mut paddle = Body::kinematic(
        "paddle",
        Shape::Box {
            half: [0.005, 0.03, 0.01],
        },
        id,
        [-0.03, 0.0, 0.01],
    );
    paddle.vel = [0.1, 0.0, 0.0];
    paddle.omega = [0.0, 0.0, 1.0];
    bodies.add(paddle).unwrap();
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -9.81],
        ledger,
        ..Default::default()
    };
    World::new(mats, ps, bonds, bodies, settings).unwrap()
}

fn fingerprint(w: &World) -> Vec<u64> {
    let p = w.particles();
    let mut out = Vec::new();
    for k in 0..p.len() {
        for v in [p.pos[k], p.vel[k], p.omega[k]] {
            out.extend(v.iter().map(|x| x.to_bits()));
        }
        out.push(p.id[k] as u64);
    }
    for b in &w.bodies().bodies {
        out.extend(b.force.iter().map(|x| x.to_bits()));
    }
    out.push(w.ledger().residual().to_bits());
    out.push(w.bonds().broken);
    out
}

fn run(threads: usize, steps: u64) -> World {
    let mut w = pour();
    w.set_pool(Some(World::make_pool(threads).unwrap()));
    w.step_n(steps);
    w
}

#[test]
fn same_bits_on_one_and_two_threads_and_after_restore() {
    let steps = 1500;
    let one = run(1, steps);
    let two = run(2, steps);
    assert!(one.bonds().broken > 0, "the test should break bonds");
    assert!(
        one.contacts().list.rebuilds > 1,
        "the test should rebuild the neighbour list"
    );
    assert!(one.touching_pairs() > 1000);
    assert_eq!(
        fingerprint(&one),
        fingerprint(&two),
        "1 and 2 threads differ"
    );

    // Save half-way, restore, finish: same bits as the straight run.
    let mut a = run(2, steps / 2);
    let saved = a.save();
    let mut b = World::restore(&saved).unwrap();
    b.set_pool(Some(World::make_pool(1).unwrap()));
    a.step_n(steps - steps / 2);
    b.step_n(steps - steps / 2);
    assert_eq!(fingerprint(&a), fingerprint(&one));
    assert_eq!(fingerprint(&b), fingerprint(&one), "restored run diverged");
}

/// Steps taken in a row (`step_n`, where the gather also makes the next step's drift when
/// nothing watches between them: no ledger, no sleep, no bond broken) are the same steps
/// taken one at a time, bit for bit, on 1 and 2 threads, bonds breaking on the way.
#[test]
fn steps_in_a_row_are_the_steps_one_at_a_time() {
    let steps = 600;
    let mut one_by_one = pour_with(false);
    one_by_one.set_pool(Some(World::make_pool(1).unwrap()));
    for _ in 0..steps {
        one_by_one.step();
    }
    assert!(one_by_one.bonds().broken > 0, "the test should break bonds");
    assert!(one_by_one.contacts().list.rebuilds > 1);
    for threads in [1, 2] {
        let mut row = pour_with(false);
        row.set_pool(Some(World::make_pool(threads).unwrap()));
        row.step_n(steps / 3);
        row.step_n(steps - steps / 3);
        assert_eq!(
            fingerprint(&row),
            fingerprint(&one_by_one),
            "{threads} thread(s): steps in a row differ from single steps"
        );
    }
}

/// Steered steps (the coupling's sub-steps: the caller reads forces and sets velocities
/// between them, the ledger's stored energies are not made) are the plain steps, bit for
/// bit, and a plain step after them leaves every figure of the ledger as the plain steps
/// do: its sums over steps (dissipation, work) are kept at every step.
#[test]
fn steered_steps_are_the_plain_steps_and_keep_the_books() {
    let steps = 400;
    let mut plain = pour();
    plain.set_pool(Some(World::make_pool(2).unwrap()));
    let mut steered = pour();
    steered.set_pool(Some(World::make_pool(2).unwrap()));
    for k in 0..steps {
        plain.step();
        if k + 1 < steps {
            steered.step_steered();
        } else {
            steered.step();
        }
    }
    assert!(plain.bonds().broken > 0, "the test should break bonds");
    assert!(plain.ledger().damping > 0.0 && plain.ledger().elastic_bond > 0.0);
    assert_eq!(fingerprint(&steered), fingerprint(&plain));
    assert_eq!(steered.ledger(), plain.ledger());
}

#[test]
fn corrupt_snapshot_is_refused_with_a_reason() {
    let mut w = pour();
    w.step_n(10);
    let mut saved = w.save();
    let k = saved.len() / 2;
    saved[k] ^= 0x40;
    let err = World::restore(&saved)
        .err()
        .expect("corrupt snapshot accepted")
        .to_string();
    assert!(err.contains("checksum"), "{err}");
    let err = World::restore(b"garbage").err().unwrap().to_string();
    assert!(err.contains("not a Touchdown"), "{err}");
    let mut v = w.save();
    v[8] = 99;
    assert!(World::restore(&v)
        .err()
        .unwrap()
        .to_string()
        .contains("version"));
}
