//! A bonded chain as a cantilever: clamped at one end, loaded at the tip.
//!
//! Deflection: the chain of N bonds of length L = 2r is a beam of E = S_n L and I = pi R_B^4 / 4
//! (the bond's bending stiffness S_n J/2 per unit rotation is E I / L). Euler-Bernoulli gives
//! P (N L)^3 / (3 E I). The discrete chain differs by 1/(4 N^2) (hinges at bond centres) and
//! by shear flexibility (3/16)(S_n/S_t)/N^2: with N = 12 both are below 0.4%, inside the 5%
//! the issue allows, which still catches a wrong factor in the moment law (2x).
//!
//! Breakage: the bond at the clamp carries M = P (2N - 1) r and breaks when
//! 2 M R_B / J = sigma_c, so P_break = sigma_c J / (2 R_B (2N - 1) r). The load ramps slowly
//! with background damping so the chain stays quasi-static; 1% as the issue asks.

mod common;

use touchdown::engine::body::BodySet;
use touchdown::engine::bond::{BondParams, BondSet};
use touchdown::engine::material::{Material, MaterialTable, RollingModel};
use touchdown::engine::particles::{ParticleSet, FIXED};
use touchdown::{World, WorldSettings};

const N: usize = 12;
const R: f64 = 0.001;
const RAMP_PERIODS: f64 = 200.0;

fn chain(sigma_c: f64, damping: f64) -> (World, BondParams) {
    let mut mats = MaterialTable::new();
    let id = mats
        .add(Material {
            name: "foil".into(),
            young: 70e9,
            poisson: 0.3,
            density: 2700.0,
            restitution: 0.5,
            friction: 0.3,
            rolling_friction: 0.0,
            rolling_model: RollingModel::None,
        })
        .unwrap();
    let mut ps = ParticleSet::new();
    for k in 0..=N {
        ps.add([2.0 * R * k as f64, 0.0, 0.0], [0.0; 3], R, 2700.0, id)
            .unwrap();
    }
    ps.flags[0] |= FIXED;
    let bp = BondParams {
        radius_multiplier: 1.0,
        normal_stiffness: 1e13,
        shear_stiffness: 1e13 / 2.6,
        tensile_strength: sigma_c,
        shear_strength: 1e12,
        plastic_moment: f64::INFINITY,
        damping_time: 0.0,
    };
    let mut bonds = BondSet::new();
    let made = bonds.bond_within(&ps, 1e-6, &bp, &|_, _| true).unwrap();
    assert_eq!(made, N, "a chain has one bond per neighbour pair");
    let settings = WorldSettings {
        gravity: [0.0; 3],
        global_damping: damping,
        ..Default::default()
    };
    (
        World::new(mats, ps, bonds, BodySet::default(), settings).unwrap(),
        bp,
    )
}

fn tip(w: &World) -> usize {
    w.particles().index_of(N as u32).unwrap()
}

#[test]
fn tip_deflection_matches_euler_bernoulli() {
    let (_, bp) = chain(1e15, 0.0);
    let l = 2.0 * R;
    let e = bp.normal_stiffness * l;
    let i = std::f64::consts::PI * R.powi(4) / 4.0;
    let span = N as f64 * l;
    // A load that bends the tip by about 0.5% of the span: small deflection.
    let want_defl = 0.005 * span;
    let p = want_defl * 3.0 * e * i / span.powi(3);
    // Damp near critical for the first mode so the chain settles.
    let omega1 =
        3.516 * (e * i / (2700.0 * std::f64::consts::PI * R * R * 2.0 / 3.0 * span.powi(4))).sqrt();
    let (mut w, _) = chain(1e15, omega1);
    let t = tip(&w);
    w.particles_mut().ext_force[t] = [0.0, 0.0, -p];
    let settle = (40.0 / omega1 / w.dt()) as u64;
    w.step_n(settle);
    let t = tip(&w);
    let defl = -w.particles().pos[t][2];
    let err = (defl - want_defl).abs() / want_defl;
    eprintln!(
        "tip deflection {defl:e} m, Euler-Bernoulli {want_defl:e} m, error {:.3}%",
        err * 100.0
    );
    assert!(
        err < 0.05,
        "tip deflection {defl:e} m, Euler-Bernoulli {want_defl:e} m ({:.2}%)",
        err * 100.0
    );
    assert_eq!(w.bonds().broken, 0);
}

#[test]
fn chain_breaks_where_bending_stress_reaches_strength() {
    let sigma_c = 2e8;
    let (_, bp) = chain(sigma_c, 0.0);
    let rb = bp.radius_multiplier * R;
    let j = std::f64::consts::PI * rb.powi(4) / 2.0;
    let p_break = sigma_c * j / (2.0 * rb * (2.0 * N as f64 - 1.0) * R);
    let l = 2.0 * R;
    let e = bp.normal_stiffness * l;
    let i = j / 2.0;
    let span = N as f64 * l;
    let omega1 =
        3.516 * (e * i / (2700.0 * std::f64::consts::PI * R * R * 2.0 / 3.0 * span.powi(4))).sqrt();
    let (mut w, _) = chain(sigma_c, omega1);
    // Ramp to 1.2 P_break over RAMP_PERIODS periods of the first mode: quasi-static.
    let ramp_time = RAMP_PERIODS * 2.0 * std::f64::consts::PI / omega1;
    let steps = (ramp_time / w.dt()) as u64;
    let mut broke_at = None;
    for k in 0..steps {
        let p = 1.2 * p_break * k as f64 / steps as f64;
        let t = tip(&w);
        w.particles_mut().ext_force[t] = [0.0, 0.0, -p];
        w.step();
        if w.bonds().broken > 0 {
            broke_at = Some(p);
            break;
        }
    }
    let p = broke_at.expect("the chain should break before 1.2 P_break");
    // The first bond to go is the one at the clamp.
    let first = w.bonds().bonds.iter().position(|b| !b.intact).unwrap();
    let ids = (
        w.particles().id[w.bonds().bonds[first].i as usize],
        w.particles().id[w.bonds().bonds[first].j as usize],
    );
    assert_eq!((ids.0.min(ids.1), ids.0.max(ids.1)), (0, 1));
    let err = (p - p_break).abs() / p_break;
    eprintln!(
        "broke at {p:e} N, predicted {p_break:e} N, error {:.3}%",
        err * 100.0
    );
    assert!(
        err < 0.01,
        "broke at {p:e} N, predicted {p_break:e} N ({:.2}%)",
        err * 100.0
    );
}
