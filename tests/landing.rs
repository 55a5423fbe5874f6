//! A short landing on the tiny footpad scene through the Rust 6-DOF master: momentum balance,
//! direction of the force, the end of sinking, determinism.

use touchdown::engine::vec3::*;
use touchdown::landing::{self, Ending, Landing, LandingConfig};
use touchdown::scene::catalog::{self, BedLevel, SceneParams};

fn config(threads: usize) -> LandingConfig {
    LandingConfig {
        scene: "footpad-regolith-tiny".into(),
        speed: 3.6,
        h: 1e-4,
        duration: 0.03,
        threads,
        ..Default::default()
    }
}

fn run(threads: usize) -> Landing {
    let cfg = config(threads);
    let c = landing::coupling(&cfg).unwrap();
    landing::land(&cfg, c, |_| {}).unwrap()
}

#[test]
fn momentum_direction_and_end_of_sinking() {
    let l = run(1);
    // The engine's stages account for its time, and it ran: shares of one.
    let sh = l.shares.expect("a DEM landing reports its stages");
    let sum = sh.contacts + sh.neighbours + sh.integration + sh.bodies + sh.bonds + sh.ledger;
    assert!((sum - 1.0).abs() < 1e-9, "shares sum to {sum}: {sh:?}");
    assert!((sh.kick_drift + sh.gather - sh.integration).abs() < 1e-9);
    assert!(l.engine_s > 0.0 && sh.contacts > 0.0, "{sh:?}");
    let h = l.config.h;
    let m = l.mass;
    let g = [0.0, 0.0, -l.config.gravity];
    let t_end = l.samples.last().unwrap().t;
    // Impulse of the contact force = change of momentum - gravity impulse.
    let mut impulse = [0.0; 3];
    for s in &l.samples {
        add_assign(&mut impulse, scale(s.out.force, h));
    }
    let dp = scale(sub(l.samples.last().unwrap().body.vel, l.start.vel), m);
    let expect = sub(dp, scale(g, m * t_end));
    assert!(impulse[2] > 0.5 * m * l.config.speed, "{impulse:?}");
    assert!(
        norm(sub(impulse, expect)) < 0.01 * norm(impulse),
        "impulse {impulse:?} vs momentum change less gravity impulse {expect:?}"
    );
    // The ground pushes up; on flat ground mostly up. The contact damping may pull a
    // little as the last grains let go (a fraction of a newton against kilonewtons).
    let fmax = l.samples.iter().map(|s| s.out.force[2]).fold(0.0, f64::max);
    for s in &l.samples {
        let f = s.out.force;
        assert!(f[2] >= -1e-3 * fmax, "downward force at t = {}: {f:?}", s.t);
        if f[2] > 0.01 * fmax {
            assert!(
                f[0].hypot(f[1]) <= 0.5 * f[2],
                "lateral force at t = {}: {f:?}",
                s.t
            );
        }
    }
    let peak = l
        .samples
        .iter()
        .max_by(|a, b| a.overload_g.total_cmp(&b.overload_g))
        .unwrap();
    assert!(peak.overload_g > 1.0, "{}", peak.overload_g);
    // It stops sinking: it turns round (rebound or rest), and the sinkage is final.
    assert!(
        matches!(l.ending, Ending::Rebound | Ending::Rest),
        "{:?}",
        l.ending
    );
    let last = l.samples.last().unwrap();
    assert!(
        last.body.vel[2] >= -1e-3,
        "still sinking: {:?}",
        last.body.vel
    );
    let sink = last.out.sinkage;
    assert!(sink > 0.001 && sink < 0.04, "sinkage {sink} m");
    let deepest = l
        .samples
        .iter()
        .map(|s| s.body.pos[2])
        .fold(f64::INFINITY, f64::min);
    assert!(last.body.pos[2] >= deepest);
    // The energy the master lost is the soil's, up to the ledger's residual.
    let lost = l.start.kinetic_energy() - last.kinetic - last.potential;
    assert!(
        (lost - last.out.soil_energy).abs() < 0.1 * l.start.kinetic_energy(),
        "lost {lost} J, soil {} J",
        last.out.soil_energy
    );
}

#[test]
fn two_runs_are_identical_whatever_the_threads() {
    let a = run(1);
    let b = run(1);
    let c = run(2);
    assert_eq!(a.rows(), b.rows());
    assert_eq!(a.rows(), c.rows());
    let dir = std::env::temp_dir().join(format!("td-landing-{}", std::process::id()));
    a.write(&dir.join("a")).unwrap();
    b.write(&dir.join("b")).unwrap();
    let ca = std::fs::read(dir.join("a/landing.csv")).unwrap();
    let cb = std::fs::read(dir.join("b/landing.csv")).unwrap();
    assert_eq!(ca, cb);
    let (header, rows) = touchdown::output::csv::read_table(&dir.join("a/landing.csv")).unwrap();
    assert_eq!(header, Landing::HEADER);
    assert_eq!(rows.len(), a.samples.len() + 1);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_inputs_name_the_flag() {
    let bad = |f: fn(&mut LandingConfig), flag: &str| {
        let mut c = config(1);
        f(&mut c);
        let e = c.validate().unwrap_err();
        assert!(e.contains(flag), "{e} should name {flag}");
    };
    bad(|c| c.slope_deg = f64::NAN, "--slope");
    bad(|c| c.slope_deg = 31.0, "--slope");
    bad(|c| c.slope_deg = -1.0, "--slope");
    bad(|c| c.speed = -1.0, "--speed");
    bad(|c| c.speed = f64::NAN, "--speed");
    bad(|c| c.mass = Some(0.0), "--mass");
    bad(|c| c.h = f64::INFINITY, "--h");
    bad(|c| c.duration = -1.0, "--duration");
    bad(|c| c.scene = "moon".into(), "--scene");
}

#[test]
fn the_landing_measures_its_bed_and_says_when_it_is_too_small() {
    use touchdown::landing::{BedGeometry, BED_DEPTH_MEASURED, BED_RADIUS_CONVERGED};
    use touchdown::scene::bed::BedSize;
    let l = run(1);
    let bed = l.bed.expect("a DEM scene with a bed");
    // The tiny scene at the coarse level: a 0.03 m pad in the coarse-grained tiny bed's
    // 0.075 m container.
    assert!((bed.pad_radius_m - BedSize::CoarseGrainedTiny.pad_radius()).abs() < 1e-12);
    assert_eq!(bed.radius_m, BedSize::CoarseGrainedTiny.container_radius());
    // Its grains (5 and 10 mm) fill the container to their solid height over a packing
    // fraction between 0.66 (dense) and 0.5 (loose), plus up to a largest diameter of rough
    // top.
    let (w, _) = catalog::build_at(
        "footpad-regolith-tiny",
        &SceneParams::default(),
        None,
        BedLevel::Coarse,
    )
    .unwrap();
    let ps = w.particles();
    let volume: f64 = ps
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let largest = ps.radius.iter().cloned().fold(0.0, f64::max);
    let solid = volume / (std::f64::consts::PI * bed.radius_m.powi(2));
    assert!(
        bed.depth_m > solid / 0.66 && bed.depth_m < solid / 0.5 + 2.0 * largest,
        "{bed:?}, solid height {solid}"
    );
    // The core's solid fraction (spheres' volume over bulk volume), between random loose
    // (0.5) and random close (0.66) packing of frictional spheres, and its bulk density
    // that fraction of the grains' 3,100 kg/m3.
    assert!(
        (0.5..0.66).contains(&bed.solid_fraction),
        "solid fraction {}",
        bed.solid_fraction
    );
    assert!(
        (bed.bulk_density_kg_m3 / (3100.0 * bed.solid_fraction) - 1.0).abs() < 1e-9,
        "{bed:?}"
    );
    // 2.5 radii wide and 3.1 deep: past the measured bounds, no caution.
    assert_eq!(bed.caution(), None);
    // The scenes' named tiny bed (300 grains 5 cm deep in a 0.045 m container) is too small.
    let small = BedGeometry {
        pad_radius_m: 0.03,
        radius_m: BedSize::Tiny.container_radius(),
        depth_m: 0.05,
        fastest_grain_mps: 0.0,
        moving_grains: 0,
        still_grains: 300,
        grains: 300,
        solid_fraction: 0.6,
        bulk_density_kg_m3: 1860.0,
    };
    let c = small.caution().expect("the named tiny bed is too small");
    assert!(c.contains("1.50 footprint radii out"), "{c}");
    assert!(c.contains("footprint radii deep"), "{c}");
    // A bed as wide and as deep as the measured bounds: no caution.
    let big = BedGeometry {
        pad_radius_m: 0.1,
        radius_m: 0.1 * BED_RADIUS_CONVERGED,
        depth_m: 0.1 * BED_DEPTH_MEASURED,
        fastest_grain_mps: 0.0,
        moving_grains: 0,
        still_grains: 300,
        grains: 300,
        solid_fraction: 0.6,
        bulk_density_kg_m3: 1860.0,
    };
    assert_eq!(big.caution(), None);
    let shallow = BedGeometry {
        depth_m: 0.05,
        ..big
    };
    let c = shallow.caution().unwrap();
    assert!(
        c.contains("0.50 footprint radii deep") && !c.contains("wall"),
        "{c}"
    );
    // The analytic level has no bed.
    let cfg = LandingConfig {
        fidelity: touchdown::fidelity::Level::Analytic,
        ..config(1)
    };
    let a = landing::land(&cfg, landing::model(&cfg).unwrap(), |_| {}).unwrap();
    assert!(a.bed.is_none());
}

/// A landing whose energy books do not close says so: the residual beside the impact
/// energy, against the 5% past which `books_caution` warns (the landing tests hold every
/// scene within 2%), and a NaN residual counts as not closing.
#[test]
fn books_that_do_not_close_are_flagged() {
    let s = run(1).summary();
    assert!(s.books_caution().is_none(), "{:?}", s.books_caution());
    let e = s.impact_energy_j;
    for (residual, flagged) in [(0.04 * e, false), (-0.06 * e, true), (f64::NAN, true)] {
        let t = touchdown::landing::Summary {
            energy_residual_j: residual,
            ..s.clone()
        };
        assert_eq!(
            t.books_caution().is_some(),
            flagged,
            "residual {residual} J of {e} J"
        );
    }
    let msg = touchdown::landing::Summary {
        energy_residual_j: 0.5 * e,
        ..s
    }
    .books_caution()
    .unwrap();
    assert!(msg.contains("the energy books do not close"), "{msg}");
}
