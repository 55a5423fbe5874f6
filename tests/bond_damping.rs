//! A damped bond ([`BondParams::damping_time`]): two free spheres bonded end to end, pulled
//! apart along their axis, ring as a damped oscillator. With the bond's axial stiffness
//! k = S_n A and the pair's reduced mass m / 2, omega = sqrt(2 k / m); a dashpot of tau k
//! gives zeta = tau omega / 2. Successive peaks of the stretch fall by
//! exp(-2 pi zeta / sqrt(1 - zeta^2)) and come a damped period 2 pi / (omega sqrt(1 -
//! zeta^2)) apart. At 200 steps a period the leapfrog's own error in both is below 1e-3;
//! the tolerance 1% still catches a dashpot on the wrong rate or of the wrong size (a
//! factor 2 moves the decrement by 2x). The dashpot's work is booked as damping in the
//! ledger, which must close to 1% of the energy put in at 200 steps a period, the error
//! halving with the step (the dashpot is explicit: first order).

use touchdown::engine::body::BodySet;
use touchdown::engine::bond::{BondParams, BondSet};
use touchdown::engine::material::{Material, MaterialTable, RollingModel};
use touchdown::engine::particles::ParticleSet;
use touchdown::{World, WorldSettings};

const R: f64 = 0.001;
const RHO: f64 = 2500.0;
const ZETA: f64 = 0.1;

fn pair(zeta: f64, steps: f64) -> (World, f64) {
    let mut mats = MaterialTable::new();
    let id = mats
        .add(Material {
            name: "grain".into(),
            young: 1e9,
            poisson: 0.3,
            density: RHO,
            restitution: 0.7,
            friction: 0.4,
            rolling_friction: 0.0,
            rolling_model: RollingModel::None,
        })
        .unwrap();
    let mut ps = ParticleSet::new();
    let v0 = 0.01;
    ps.add([0.0; 3], [-v0, 0.0, 0.0], R, RHO, id).unwrap();
    ps.add([2.0 * R, 0.0, 0.0], [v0, 0.0, 0.0], R, RHO, id)
        .unwrap();
    let s_n = 1e9 / (2.0 * R);
    let k = s_n * std::f64::consts::PI * R * R;
    let m = ps.mass[0];
    let omega = (2.0 * k / m).sqrt();
    let bp = BondParams {
        radius_multiplier: 1.0,
        normal_stiffness: s_n,
        shear_stiffness: s_n / 2.6,
        tensile_strength: 1e12,
        shear_strength: 1e12,
        plastic_moment: f64::INFINITY,
        damping_time: 2.0 * zeta / omega,
    };
    let mut bonds = BondSet::new();
    bonds.add(&ps, 0, 1, &bp).unwrap();
    let settings = WorldSettings {
        gravity: [0.0; 3],
        dt: Some(std::f64::consts::TAU / omega / steps),
        ledger: true,
        ..Default::default()
    };
    let w = World::new(mats, ps, bonds, BodySet::default(), settings).unwrap();
    (w, omega)
}

/// The stretch (distance less 2 r) over `periods` undamped periods, one sample a step.
fn ring(w: &mut World, omega: f64, periods: f64) -> Vec<(f64, f64)> {
    let n = (periods * std::f64::consts::TAU / omega / w.dt()).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        w.step();
        let p = w.particles();
        let d = (p.pos[1][0] - p.pos[0][0]).abs() - 2.0 * R;
        out.push((w.time(), d));
    }
    out
}

/// Local maxima of the stretch, refined by a parabola through the three samples.
fn peaks(s: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    for k in 1..s.len() - 1 {
        let (a, b, c) = (s[k - 1].1, s[k].1, s[k + 1].1);
        if b > a && b >= c && b > 0.0 {
            let den = a - 2.0 * b + c;
            let off = 0.5 * (a - c) / den;
            let dt = s[k].0 - s[k - 1].0;
            p.push((s[k].0 + off * dt, b - 0.25 * (a - c) * off));
        }
    }
    p
}

#[test]
fn a_damped_bond_rings_down_as_a_damped_oscillator() {
    let (mut w, omega) = pair(ZETA, 200.0);
    let p = w.particles();
    let e0: f64 = (0..2).map(|i| 0.5 * p.mass[i] * p.vel[i][0].powi(2)).sum();
    let s = ring(&mut w, omega, 6.0);
    let p = peaks(&s);
    assert!(p.len() >= 4, "peaks {p:?}");
    let root = (1.0 - ZETA * ZETA).sqrt();
    let want_ratio = (-std::f64::consts::TAU * ZETA / root).exp();
    let want_period = std::f64::consts::TAU / (omega * root);
    for k in 1..p.len() {
        let ratio = p[k].1 / p[k - 1].1;
        let period = p[k].0 - p[k - 1].0;
        assert!(
            (ratio - want_ratio).abs() < 0.01 * want_ratio,
            "peak ratio {ratio} vs {want_ratio}"
        );
        assert!(
            (period - want_period).abs() < 0.01 * want_period,
            "period {period} vs {want_period}"
        );
    }
    // Six periods at zeta 0.1 dissipate all but e^-7.5 of the energy: as damping.
    let l = w.ledger();
    assert!(
        l.damping > 0.99 * e0 && l.damping < e0,
        "damped {} J of {e0} J",
        l.damping
    );
    // The dashpot is explicit, so its books close to first order in the step: measured
    // -6.3e-3 of e0 at 200 steps a period, and half that at twice the steps.
    let r200 = l.residual();
    assert!(r200.abs() < 0.01 * e0, "residual {r200} J of {e0} J");
    let (mut w, _) = pair(ZETA, 400.0);
    ring(&mut w, omega, 6.0);
    let r400 = w.ledger().residual();
    let order = r200 / r400;
    assert!(
        (1.8..2.2).contains(&order),
        "residual {r200} J at 200 steps a period, {r400} J at 400: not first order"
    );
}

/// Without damping the same pair rings on: every peak as high as the first (to the
/// leapfrog's 1e-3), and nothing is booked as damping.
#[test]
fn an_undamped_bond_rings_on() {
    let (mut w, omega) = pair(0.0, 200.0);
    let p = peaks(&ring(&mut w, omega, 6.0));
    for q in &p[1..] {
        assert!((q.1 - p[0].1).abs() < 1e-3 * p[0].1, "{q:?} vs {:?}", p[0]);
    }
    assert_eq!(w.ledger().damping, 0.0);
}

#[test]
fn a_negative_damping_time_is_refused() {
    let mut ps = ParticleSet::new();
    ps.add([0.0; 3], [0.0; 3], R, RHO, 0).unwrap();
    ps.add([2.0 * R, 0.0, 0.0], [0.0; 3], R, RHO, 0).unwrap();
    let bp = BondParams {
        radius_multiplier: 1.0,
        normal_stiffness: 1e12,
        shear_stiffness: 1e12,
        tensile_strength: 1e6,
        shear_strength: 1e6,
        plastic_moment: f64::INFINITY,
        damping_time: -1e-6,
    };
    let e = BondSet::new().add(&ps, 0, 1, &bp).unwrap_err();
    assert!(e.to_string().contains("damping_time"), "{e}");
}
