//! The energy ledger. Elastic, frictionless spheres conserve energy (velocity Verlet is
//! symplectic: its error oscillates with the contacts and does not grow), so the total
//! drifts less than 1e-4 of itself over 1e5 steps. With every loss switched on, and a
//! kinematic piston doing work, the ledger accounts for everything but integration error:
//! the residual stays below 1e-3 of the energy that flowed. What is left is Verlet's error
//! on damped contacts, which do not return their elastic error the way elastic ones do:
//! second order in dt / t_c for a single impact (tested below), but in a gas at the default
//! step (about 18 steps per 0.5 m/s contact) it came to 1.1e-2 of the dissipation, and
//! 4.9e-3 at half that step. So the ledger test runs at a quarter of the default step.

mod common;

use common::*;
use touchdown::engine::bond::BondSet;
use touchdown::engine::material::{Material, MaterialTable, RollingModel};
use touchdown::engine::particles::ParticleSet;
use touchdown::{World, WorldSettings};

fn soft(e: f64, mu: f64, mu_r: f64, rolling: RollingModel) -> Material {
    Material {
        name: "soft".into(),
        young: 5e6,
        poisson: 0.3,
        density: 2500.0,
        restitution: e,
        friction: mu,
        rolling_friction: mu_r,
        rolling_model: rolling,
    }
}

fn gas(mat: Material, n: usize, gravity: [f64; 3], safety: f64) -> World {
    let mut mats = MaterialTable::new();
    let id = mats.add(mat.clone()).unwrap();
    let r = 0.0015;
    let half = 0.02;
    let mut ps = ParticleSet::new();
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for x in lattice(n, r, half, 0.0, 1) {
        let v = [
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
        ];
        ps.add(x, v, r, mat.density, id).unwrap();
    }
    let settings = WorldSettings {
        gravity,
        safety,
        ..Default::default()
    };
    World::new(mats, ps, BondSet::new(), box_walls(id, half), settings).unwrap()
}

#[test]
fn elastic_frictionless_gas_conserves_energy_over_1e5_steps() {
    let mut w = gas(
        soft(1.0, 0.0, 0.0, RollingModel::None),
        300,
        [0.0, 0.0, -9.81],
        0.2,
    );
    w.prime();
    let e0 = w.ledger().mechanical();
    let mut worst = 0.0f64;
    for _ in 0..100 {
        w.step_n(1000);
        worst = worst.max((w.ledger().mechanical() - e0).abs());
    }
    assert_eq!(w.steps(), 100_000);
    let drift = (w.ledger().mechanical() - e0).abs() / e0.abs();
    eprintln!(
        "energy drift after 1e5 steps {drift:e}, worst excursion {:e}",
        worst / e0.abs()
    );
    assert!(drift < 1e-4, "energy drifted by {drift:e} of {e0} J");
    // The walls did no work and nothing dissipated.
    assert!(w.ledger().work_bodies.abs() < 1e-12 * e0.abs());
}

#[test]
fn ledger_closes_with_every_loss_and_a_working_piston() {
    for model in [RollingModel::ConstantTorque, RollingModel::SpringDashpot] {
        let mut w = gas(soft(0.5, 0.44, 0.2, model), 300, [0.0, 0.0, -9.81], 0.05);
        // A piston (a kinematic plane facing down) comes down on the heap.
        let mat = 0;
        let top = plane("piston", mat, [0.0, 0.0, 0.03], [0.0, 0.0, -1.0]);
        let id = w.bodies_mut().add(top).unwrap();
        w.bodies_mut().bodies[id].vel = [0.0, 0.0, -0.05];
        // The same simulated time as 20,000 default steps.
        w.step_n(80_000);
        let l = *w.ledger();
        let flowed = l.dissipated() + l.work_bodies.abs();
        let rel = l.residual().abs() / flowed;
        eprintln!(
            "{model:?}: dissipated {:.3e} J (damping {:.2e}, friction {:.2e}, rolling {:.2e}), piston work {:.3e} J, residual {:.2e} of the flow",
            l.dissipated(), l.damping, l.friction, l.rolling, l.work_bodies, rel
        );
        assert!(
            l.work_bodies > 0.0,
            "the piston pushes, so it does positive work"
        );
        assert!(l.damping > 0.0 && l.friction > 0.0 && l.rolling > 0.0);
        assert!(
            rel < 1e-3,
            "{model:?}: residual {:e} J is {rel:e} of {flowed:e} J",
            l.residual()
        );
    }
}

#[test]
fn ledger_residual_is_second_order_in_the_time_step() {
    // One damped impact on a wall and one between two spheres (steel, e = 0.5, 1 m/s,
    // t_c about 35 us) at dt = t_c/87, t_c/175, t_c/350.
    let residual = |dt: f64, pair: bool| {
        let r = 0.005;
        let m = steel(0.5, 0.0, 0.0, RollingModel::None);
        let mut w = if pair {
            world(
                m,
                &[
                    ([-(r + 1e-7), 0.0, 0.0], [0.5, 0.0, 0.0], r),
                    ([r + 1e-7, 0.0, 0.0], [-0.5, 0.0, 0.0], r),
                ],
                false,
                [0.0; 3],
                Some(dt),
            )
        } else {
            world(
                m,
                &[([0.0, 0.0, r + 1e-7], [0.0, 0.0, -1.0], r)],
                true,
                [0.0; 3],
                Some(dt),
            )
        };
        w.step_n((2e-4 / dt) as u64);
        let l = *w.ledger();
        // Both cases start with all energy in the approach: a collision at e keeps e^2 of it.
        let want = (1.0 - 0.25) * l.initial;
        assert!(
            (l.dissipated() - want).abs() < 0.01 * want,
            "dissipated {} of {}",
            l.dissipated(),
            l.initial
        );
        l.residual().abs() / l.dissipated()
    };
    for pair in [false, true] {
        let r: Vec<f64> = [4e-7, 2e-7, 1e-7]
            .iter()
            .map(|&dt| residual(dt, pair))
            .collect();
        eprintln!(
            "pair {pair}: residual/dissipated {:.2e} {:.2e} {:.2e}",
            r[0], r[1], r[2]
        );
        // Second order: each halving of dt divides the error by about 4 (first order: 2).
        for k in 0..2 {
            let ratio = r[k] / r[k + 1];
            assert!((3.3..5.0).contains(&ratio), "pair {pair}: ratio {ratio}");
        }
        assert!(r[0] < 1e-3);
    }
}
