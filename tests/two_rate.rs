//! Two-rate stepping (`engine::pipeline::TwoRate`): the loose grains' contacts with each
//! other and with bodies evaluated every `period` steps, as one impulse of `period` steps.
//!
//! What must hold, and why each tolerance is fair:
//! - linear and angular momentum are conserved to rounding (every force, slow or fast, is
//!   applied to both its particles in the same step): relative 1e-12, where a force applied
//!   to one side only, or a slow impulse of the wrong length, moves it by order 1;
//! - a slow contact still gives Hertz's contact time and the restitution it was built
//!   for: the slow step is held below the slow contacts' own stability limit, so it
//!   resolves a collision in about as many (outer) steps as a single-rate run at the
//!   landing's usual step does; 3% on the contact time and 2% on e (restitution.rs, at
//!   single rate, holds 2%), where a slow impulse scaled by the wrong factor moves e by
//!   tens of percent and a history advanced by the inner step instead of the outer halves
//!   the tangential spring;
//! - a grain dropped on a particle of the fast group (a fixed one: the group boundary) and
//!   one dropped on a loose grain's twin (slow) rebound alike;
//! - the energy ledger closes as well as at single rate, within a factor that allows for
//!   the outer step's coarser kicks;
//! - 1 and 2 threads give the same bits; a saved world continues bit for bit;
//! - the refusals name their reason.

mod common;

use common::*;
use touchdown::engine::body::BodySet;
use touchdown::engine::bond::{BondParams, BondSet};
use touchdown::engine::material::{Material, MaterialTable, RollingModel};
use touchdown::engine::particles::{ParticleSet, FIXED};
use touchdown::engine::timestep::DEFAULT_SAFETY;
use touchdown::{World, WorldSettings};

const R: f64 = 0.002;
const RHO: f64 = 2500.0;

fn grain(e: f64, mu: f64) -> Material {
    Material {
        name: "grain".into(),
        young: 1e8,
        poisson: 0.3,
        density: RHO,
        restitution: e,
        friction: mu,
        rolling_friction: 0.1,
        rolling_model: RollingModel::SpringDashpot,
    }
}

/// A bonded 3x3x3 block (the fast group) flying at `v` into a cloud of loose grains at
/// rest, with no gravity and no bodies: nothing outside the particles acts on them.
fn block_into_cloud(v: f64) -> World {
    let mut mats = MaterialTable::new();
    let id = mats.add(grain(0.7, 0.44)).unwrap();
    let mut ps = ParticleSet::new();
    let pitch = 2.0 * R;
    for k in 0..27 {
        let (i, j, l) = ((k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64);
        ps.add(
            [-0.03 + pitch * i, pitch * (j - 1.0), pitch * (l - 1.0)],
            [v, 0.3 * v, 0.0],
            R,
            RHO,
            id,
        )
        .unwrap();
    }
    for (k, x) in lattice(150, R, 0.012, -0.012, 7).into_iter().enumerate() {
        let spin = if k % 3 == 0 { 5.0 } else { 0.0 };
        ps.add(x, [0.0, 0.0, 0.0], R, RHO, id).unwrap();
        ps.omega[27 + k] = [spin, -spin, 0.5 * spin];
    }
    let s_n = 1e8 / (2.0 * R);
    let bp = BondParams {
        radius_multiplier: 1.0,
        normal_stiffness: s_n,
        shear_stiffness: s_n / 2.6,
        tensile_strength: 1e12,
        shear_strength: 1e12,
        plastic_moment: f64::INFINITY,
        damping_time: 0.0,
    };
    let mut bonds = BondSet::new();
    for a in 0..27 {
        for b in a + 1..27 {
            let d = touchdown::engine::vec3::sub(ps.pos[a], ps.pos[b]);
            if touchdown::engine::vec3::norm(d) < 1.01 * pitch {
                bonds.add(&ps, a, b, &bp).unwrap();
            }
        }
    }
    let settings = WorldSettings {
        gravity: [0.0; 3],
        max_impact_speed: 2.0 * v,
        ledger: true,
        ..Default::default()
    };
    World::new(mats, ps, bonds, BodySet::default(), settings).unwrap()
}

/// The longest period at the world's safety factor on the grains' own limit (what these
/// tests stress; `auto` stays within a quarter of it), at most 16.
fn longest_period(w: &World) -> u32 {
    let limit = w.slow_limits().unwrap().min().0;
    ((DEFAULT_SAFETY * limit / w.dt()).floor() as u32).clamp(1, 16)
}

fn momenta(w: &World) -> ([f64; 3], [f64; 3]) {
    let ps = w.particles();
    let (mut p, mut l) = ([0.0; 3], [0.0; 3]);
    for i in 0..ps.len() {
        let (x, v, m) = (ps.pos[i], ps.vel[i], ps.mass[i]);
        for a in 0..3 {
            p[a] += m * v[a];
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            l[a] += m * (x[b] * v[c] - x[c] * v[b]) + ps.inertia[i] * ps.omega[i][a];
        }
    }
    (p, l)
}

fn mag(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn momentum_is_conserved_to_rounding_and_the_ledger_closes() {
    let v = 1.0;
    let mut residual = Vec::new();
    for period in [1, 0] {
        let mut w = block_into_cloud(v);
        let period = if period == 0 {
            let p = longest_period(&w);
            assert!(
                p >= 4,
                "the bonds should bind the step, not the grains: {p}"
            );
            p
        } else {
            period
        };
        w.set_two_rate(period).unwrap();
        let (p0, l0) = momenta(&w);
        // Long enough for the block to plough through the cloud.
        let steps = (0.04 / v / w.dt()) as u64;
        w.step_n(steps);
        assert!(
            w.touching_pairs() > 20,
            "the block should be among the grains"
        );
        let (p1, l1) = momenta(&w);
        let ps = w.particles();
        let p_scale: f64 = (0..ps.len()).map(|i| ps.mass[i] * mag(ps.vel[i])).sum();
        let l_scale = p_scale * 0.03;
        let dp = mag([p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]]);
        let dl = mag([l1[0] - l0[0], l1[1] - l0[1], l1[2] - l0[2]]);
        assert!(
            dp < 1e-12 * p_scale,
            "period {period}: momentum moved by {dp:e} of {p_scale:e}"
        );
        assert!(
            dl < 1e-12 * l_scale,
            "period {period}: angular momentum moved by {dl:e}"
        );
        let led = w.ledger();
        residual.push(led.residual().abs() / led.input());
        if period > 1 {
            // One evaluation per slow step, and one when the first step primed the forces.
            assert_eq!(w.two_rate().slow_steps, steps / period as u64 + 1);
        }
    }
    // Single rate closes to about 1e-4 of the energy in here; the outer kicks may add to it
    // but not by orders of magnitude.
    assert!(
        residual[0] < 1e-3,
        "single rate: residual {:e} of the input",
        residual[0]
    );
    assert!(
        residual[1] < 1e-2 && residual[1] < 20.0 * residual[0].max(1e-4),
        "two-rate: residual {:e} of the input against {:e} at single rate",
        residual[1],
        residual[0]
    );
}

/// Two equal loose grains head-on at `v` each, stepped at `period` with the step set so
/// that the slow step is `frac` of the slow contacts' stability limit. Returns (contact
/// time, restitution). The slow step at the default safety is what `--two-rate auto` gives.
fn head_on(period: u32, frac: f64) -> (f64, f64) {
    let v = 0.5;
    let mut w = world(
        grain(0.7, 0.0),
        &[
            ([-R - 1e-6, 0.0, 0.0], [v, 0.0, 0.0], R),
            ([R + 1e-6, 0.0, 0.0], [-v, 0.0, 0.0], R),
        ],
        false,
        [0.0; 3],
        None,
    );
    let limit = w.slow_limits().unwrap().min().0;
    w.set_step(frac * limit / period as f64).unwrap();
    w.set_two_rate(period).unwrap();
    let (mut t_in, mut t_out) = (None, None);
    for _ in 0..2_000_000 {
        w.step();
        let ps = w.particles();
        let gap = (ps.pos[0][0] - ps.pos[1][0]).abs() - 2.0 * R;
        if gap < 0.0 && t_in.is_none() {
            t_in = Some(w.time());
        }
        if gap > 0.0 && t_in.is_some() {
            t_out = Some(w.time());
            break;
        }
    }
    let ps = w.particles();
    let e = (ps.vel[1][0] - ps.vel[0][0]).abs() / (2.0 * v);
    (t_out.unwrap() - t_in.unwrap(), e)
}

#[test]
fn a_slow_contact_keeps_hertz_contact_time_and_restitution() {
    // Hertz's contact time of an elastic impact, 2.87 (m*^2 / (R* E*^2 v))^(1/5), with the
    // dashpot's lengthening at e = 0.7 taken from the single-rate run at a fine step.
    let m = RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    let e_star = 1e8 / (2.0 * (1.0 - 0.09));
    let t_hertz = 2.87 * ((m / 2.0).powi(2) / (R / 2.0 * e_star * e_star * 1.0)).powf(0.2);
    let (t_ref, e_ref) = head_on(1, 0.02);
    assert!(
        (t_ref / t_hertz - 1.0).abs() < 0.15,
        "single rate: contact {t_ref:e} s against Hertz's elastic {t_hertz:e} s"
    );
    assert!((e_ref - 0.7).abs() < 0.014, "single rate: e = {e_ref}");
    for period in [4, 8, 16] {
        let (t, e) = head_on(period, DEFAULT_SAFETY);
        assert!(
            (t / t_ref - 1.0).abs() < 0.03,
            "period {period}: contact {t:e} s against {t_ref:e} s"
        );
        assert!((e / 0.7 - 1.0).abs() < 0.02, "period {period}: e = {e}");
    }
}

/// A grain dropped at `v` onto a fixed particle (the fast group: a contact across the
/// group boundary) or onto a plane (a slow grain-body contact), at `period`. Rebound ratio.
fn drop_on(fixed_particle: bool, period: u32) -> f64 {
    let v = 1.0;
    let mut spheres = vec![([0.0, 0.0, 3.0 * R + 1e-6], [0.0, 0.0, -v], R)];
    if fixed_particle {
        spheres.push(([0.0, 0.0, R], [0.0; 3], R));
    }
    let mut w = world(grain(0.7, 0.3), &spheres, !fixed_particle, [0.0; 3], None);
    if fixed_particle {
        w.particles_mut().flags[1] |= FIXED;
    }
    let limit = w.slow_limits().unwrap().min().0;
    w.set_step(DEFAULT_SAFETY * limit / period as f64).unwrap();
    w.set_two_rate(period).unwrap();
    let drop = |w: &World| {
        let ps = w.particles();
        (0..ps.len()).find(|&i| ps.flags[i] & FIXED == 0).unwrap()
    };
    let mut touched = false;
    for _ in 0..2_000_000 {
        w.step();
        let i = drop(&w);
        let z = w.particles().pos[i][2];
        if z < 3.0 * R - 1e-7 {
            touched = true;
        }
        if touched && z > 3.0 * R + 1e-6 {
            break;
        }
    }
    let i = drop(&w);
    w.particles().vel[i][2] / v
}

#[test]
fn a_grain_rebounds_alike_across_the_group_boundary_and_off_a_body() {
    // Against a fixed particle the law's reduced mass is the pair's, half the grain's,
    // where the fixed one's is infinite, so even single rate rebounds above e (0.78 at e =
    // 0.7): that contact is the fast group's and the same at any period, which is what is
    // checked; the plane's contact is slow and must still give e.
    let fixed_ref = drop_on(true, 1);
    for period in [4, 8, 16] {
        let on_fixed = drop_on(true, period);
        let on_plane = drop_on(false, period);
        assert!(
            (on_fixed / fixed_ref - 1.0).abs() < 0.02,
            "period {period}: on a fixed grain {on_fixed} against {fixed_ref} at single rate"
        );
        assert!(
            (on_plane / 0.7 - 1.0).abs() < 0.02,
            "period {period}: on the plane e = {on_plane}"
        );
    }
}

#[test]
fn threads_and_a_saved_state_give_the_same_bits() {
    let run = |threads: usize, split: bool| {
        let mut w = block_into_cloud(1.0);
        let p = longest_period(&w);
        w.set_two_rate(p).unwrap();
        w.set_pool(Some(World::make_pool(threads).unwrap()));
        // Not a multiple of the period: the save lands between slow steps.
        w.step_n(1003);
        if split {
            let bytes = w.save();
            w = World::restore(&bytes).unwrap();
            w.set_pool(Some(World::make_pool(threads).unwrap()));
        }
        w.step_n(2000);
        let ps = w.particles();
        (
            ps.pos.clone(),
            ps.vel.clone(),
            ps.omega.clone(),
            w.ledger().residual(),
            w.two_rate(),
        )
    };
    let one = run(1, false);
    assert_eq!(one, run(2, false), "1 and 2 threads differ");
    assert_eq!(one, run(2, true), "a restored world went its own way");
}

#[test]
fn period_one_is_single_rate_bit_for_bit() {
    let mut a = block_into_cloud(1.0);
    let mut b = block_into_cloud(1.0);
    b.set_two_rate(6).unwrap();
    b.step_n(10);
    b.set_two_rate(1).unwrap();
    a.step_n(10);
    // Not the same history (b ran ten steps at period 6), so restart both from a's state.
    let saved = a.save();
    let mut a = World::restore(&saved).unwrap();
    let mut b = World::restore(&saved).unwrap();
    b.set_two_rate(1).unwrap();
    a.step_n(500);
    b.step_n(500);
    assert_eq!(a.particles().pos, b.particles().pos);
    assert_eq!(a.ledger().residual(), b.ledger().residual());
}

#[test]
fn refusals_name_their_reason() {
    let mut w = block_into_cloud(1.0);
    for bad in [0, 17] {
        let e = w.set_two_rate(bad).unwrap_err().to_string();
        assert!(e.contains("1..=16"), "{e}");
    }
    let limit = w.slow_limits().unwrap().min().0;
    let too_long = (limit / w.dt()).ceil() as u32 + 1;
    if too_long <= 16 {
        let e = w.set_two_rate(too_long).unwrap_err().to_string();
        assert!(e.contains("loose grains"), "{e}");
    }
    w.set_two_rate(2).unwrap();
    let e = w
        .set_sleep(Some(touchdown::engine::pipeline::Sleep::at(1e-3, 20)))
        .unwrap_err()
        .to_string();
    assert!(e.contains("two-rate"), "{e}");
    // Two loose grains: the slow and the fast limits are the same contacts', so a step
    // within the fast limit can still make the slow step too long.
    let mut pair = world(
        grain(0.7, 0.3),
        &[([0.0; 3], [0.0; 3], R), ([3.0 * R, 0.0, 0.0], [0.0; 3], R)],
        false,
        [0.0; 3],
        None,
    );
    pair.set_two_rate(2).unwrap();
    let fast = pair.limits().min().0;
    let e = pair.set_step(0.9 * fast).unwrap_err().to_string();
    assert!(e.contains("loose grains"), "{e}");
    // A world of bonded and fixed particles only has nothing to make slow.
    let mut fixed = world(
        grain(0.7, 0.3),
        &[([0.0; 3], [0.0; 3], R)],
        false,
        [0.0; 3],
        None,
    );
    fixed.particles_mut().flags[0] |= FIXED;
    let e = fixed.set_two_rate(4).unwrap_err().to_string();
    assert!(e.contains("no"), "{e}");
}
