//! Hertz impact of a sphere on a flat and on another sphere against Johnson's closed forms
//! (physics.md section 5): contact duration, peak overlap and peak force within 2% at three
//! speeds. The engine integrates the same law the closed forms solve, so the only error is
//! the time step's (t_c / 2000 here, far below 0.1%) and the detection of the contact's
//! start and end to within one step; 2% is the bound and leaves room for neither
//! to hide a wrong law (a missing factor of R* or m* moves these by 15% or more).

mod common;

use common::*;
use touchdown::engine::material::RollingModel;

struct Impact {
    duration: f64,
    peak_overlap: f64,
    peak_force: f64,
}

fn closed_form(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> Impact {
    let delta = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    Impact {
        duration: 2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v)).powf(0.2),
        peak_overlap: delta,
        peak_force: 4.0 / 3.0 * e_star * r_eff.sqrt() * delta.powf(1.5),
    }
}

fn check(what: &str, got: f64, want: f64) {
    let err = (got - want).abs() / want;
    assert!(
        err < 0.02,
        "{what}: got {got:e}, closed form {want:e}, error {:.3}%",
        err * 100.0
    );
}

#[test]
fn physics_md_example_steel_on_steel_at_1_mps() {
    // The worked example of physics.md: 5 mm steel sphere on a steel flat at 1 m/s.
    let m = steel(1.0, 0.0, 0.0, RollingModel::None);
    let mass = 7800.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.005f64.powi(3);
    let c = closed_form(mass, 0.005, e_star(&m), 1.0);
    assert!((c.peak_overlap - 11.7e-6).abs() < 0.1e-6);
    assert!((c.peak_force - 436.0).abs() < 2.0);
    assert!((c.duration - 34.5e-6).abs() < 0.2e-6);
}

#[test]
fn sphere_on_flat_three_speeds() {
    for v in [0.3, 1.0, 3.0] {
        let m = steel(1.0, 0.0, 0.0, RollingModel::None);
        let r = 0.005;
        let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let want = closed_form(mass, r, e_star(&m), v);
        let dt = want.duration / 2000.0;
        let mut w = world(
            m,
            &[([0.0, 0.0, r + 1e-7], [0.0, 0.0, -v], r)],
            true,
            [0.0; 3],
            Some(dt),
        );
        let (mut t_in, mut t_out, mut dmax, mut fmax) = (None, None, 0.0f64, 0.0f64);
        for _ in 0..20_000 {
            w.step();
            let z = w.particles().pos[0][2];
            let delta = r - z;
            let f = w.bodies().bodies[0].force[2].abs();
            if delta > 0.0 && t_in.is_none() {
                t_in = Some(w.time());
            }
            if delta <= 0.0 && t_in.is_some() {
                t_out = Some(w.time());
                break;
            }
            dmax = dmax.max(delta);
            fmax = fmax.max(f);
        }
        let duration = t_out.expect("sphere left the flat") - t_in.unwrap();
        check(&format!("duration at {v} m/s"), duration, want.duration);
        check(&format!("peak overlap at {v} m/s"), dmax, want.peak_overlap);
        check(&format!("peak force at {v} m/s"), fmax, want.peak_force);
    }
}

#[test]
fn sphere_on_sphere_three_speeds() {
    for v in [0.3, 1.0, 3.0] {
        let m = steel(1.0, 0.0, 0.0, RollingModel::None);
        let r = 0.005;
        let mass = m.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        // Relative approach speed v; m* = m/2, R* = r/2.
        let want = closed_form(0.5 * mass, 0.5 * r, e_star(&m), v);
        let dt = want.duration / 2000.0;
        let gap = 1e-7;
        let mut w = world(
            m,
            &[
                ([-(r + gap), 0.0, 0.0], [0.5 * v, 0.0, 0.0], r),
                ([r + gap, 0.0, 0.0], [-0.5 * v, 0.0, 0.0], r),
            ],
            false,
            [0.0; 3],
            Some(dt),
        );
        let (mut t_in, mut t_out, mut dmax, mut fmax) = (None, None, 0.0f64, 0.0f64);
        for _ in 0..20_000 {
            w.step();
            let p = w.particles();
            let (a, b) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
            let delta = 2.0 * r - (p.pos[b][0] - p.pos[a][0]);
            if delta > 0.0 && t_in.is_none() {
                t_in = Some(w.time());
            }
            if delta <= 0.0 && t_in.is_some() {
                t_out = Some(w.time());
                break;
            }
            dmax = dmax.max(delta);
            fmax = fmax.max(p.force[a][0].abs());
        }
        let duration = t_out.expect("spheres separated") - t_in.unwrap();
        check(&format!("duration at {v} m/s"), duration, want.duration);
        check(&format!("peak overlap at {v} m/s"), dmax, want.peak_overlap);
        check(&format!("peak force at {v} m/s"), fmax, want.peak_force);
    }
}
