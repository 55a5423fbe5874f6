//! A sphere launched sliding on a plane: friction turns it to rolling without slip at 5/7
//! of its launch speed (rigid-body mechanics, exact for any Coulomb coefficient); with
//! rolling friction a rolling sphere then stops over 7 v^2 / (10 mu_r g), from
//! a = -(5/7) mu_r g for the torque mu_r F_n R that both models apply once they slip.

mod common;

use common::*;
use touchdown::engine::material::RollingModel;

const G: f64 = 9.81;

fn resting_sphere(mu_r: f64, model: RollingModel, v0: f64, spin: bool) -> touchdown::World {
    let r = 0.005;
    let m = steel(0.5, 0.3, mu_r, model);
    let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    // Start at the static overlap so the sphere does not bounce.
    let delta = (mass * G / (4.0 / 3.0 * e_star(&m) * r.sqrt())).powf(2.0 / 3.0);
    let mut w = world(
        m,
        &[([0.0, 0.0, r - delta], [v0, 0.0, 0.0], r)],
        true,
        [0.0, 0.0, -G],
        None,
    );
    if spin {
        w.particles_mut().omega[0] = [0.0, v0 / r, 0.0];
    }
    w
}

#[test]
fn sliding_sphere_rolls_at_five_sevenths() {
    let v0 = 1.0;
    let mut w = resting_sphere(0.0, RollingModel::None, v0, false);
    let r = w.particles().radius[0];
    // Sliding ends at t = 2 v0 / (7 mu g); run well past it.
    let t_end = 3.0 * 2.0 * v0 / (7.0 * 0.3 * G);
    let steps = (t_end / w.dt()) as u64;
    w.step_n(steps);
    let p = w.particles();
    let v = p.vel[0][0];
    let slip = v - p.omega[0][1] * r;
    eprintln!("rolling at {v:.6} m/s, 5/7 v0 = {:.6}", 5.0 / 7.0 * v0);
    assert!(
        (v - 5.0 / 7.0 * v0).abs() < 0.01 * 5.0 / 7.0 * v0,
        "rolling speed {v}"
    );
    assert!(slip.abs() < 1e-3 * v0, "still slipping: {slip}");
}

fn stopping_distance(model: RollingModel) -> (f64, f64) {
    let (v0, mu_r) = (0.2, 0.05);
    let mut w = resting_sphere(mu_r, model, v0, true);
    let x0 = w.particles().pos[0][0];
    let predicted = 7.0 * v0 * v0 / (10.0 * mu_r * G);
    let max_steps = (2.0 * v0 / (5.0 / 7.0 * mu_r * G) / w.dt()) as u64;
    for _ in 0..max_steps {
        w.step();
        if w.particles().vel[0][0] <= 0.0 {
            break;
        }
    }
    assert!(
        w.particles().vel[0][0] <= 1e-3 * v0,
        "{model:?}: still rolling"
    );
    (w.particles().pos[0][0] - x0, predicted)
}

#[test]
fn rolling_friction_stops_the_sphere_where_predicted() {
    // Both models apply mu_r F_n R once rolling; the spring-dashpot one first winds its
    // spring through a rotation of M_max / k_r (micro-radians here), so 2% holds for both.
    for model in [RollingModel::ConstantTorque, RollingModel::SpringDashpot] {
        let (got, want) = stopping_distance(model);
        eprintln!("{model:?}: stopped after {got:.6} m, predicted {want:.6} m");
        assert!(
            (got - want).abs() < 0.02 * want,
            "{model:?}: stopped after {got:.5} m, predicted {want:.5} m"
        );
    }
}
