//! The regolith bed: grains finest under the impact point and growing stepwise outward and
//! downward; settled under lunar gravity to the packing of lunar soil (porosity about 0.52,
//! so a solid fraction near 0.48: Carrier et al. 1991, physics.md section 3). Spheres with
//! the study's friction 0.44 and rolling friction 0.2 pour loose, near 0.5 (measured 0.512
//! here); the band 0.45-0.60 admits that and rejects a bed that did not settle (a pour is
//! 0.28) or one packed denser than frictional spheres can (0.64 is random close packing).
//! Reproducible bit for bit from its seed and from its saved file.

use touchdown::scene::regolith::{build, BedSpec};
use touchdown::World;

fn small() -> BedSpec {
    BedSpec {
        radius: 0.06,
        depth: 0.035,
        fine_radius: 0.0025,
        growth: 1.5,
        fine_zone: 0.02,
        seed: 4,
        ..Default::default()
    }
}

#[test]
fn graded_bed_settles_to_a_sound_packing() {
    let spec = small();
    let bed = build(&spec, 1.62, &mut |_, _| {}).unwrap();
    let p = bed.world.particles();
    assert!(p.len() > 300, "{} grains", p.len());
    assert!(bed.per_zone.len() >= 2, "zones {:?}", bed.per_zone);
    // Grain size grows with distance from the impact point.
    let mean_r = |pred: &dyn Fn(usize) -> bool| {
        let v: Vec<f64> = (0..p.len())
            .filter(|&i| pred(i))
            .map(|i| p.radius[i])
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let top = bed.surface_z;
    let centre = mean_r(&|i| p.pos[i][0].hypot(p.pos[i][1]) < 0.015 && p.pos[i][2] > top - 0.012);
    let edge = mean_r(&|i| p.pos[i][0].hypot(p.pos[i][1]) > 0.045);
    assert!(
        (centre - 0.0025).abs() < 1e-9,
        "finest zone radius {centre}"
    );
    assert!(
        edge > 1.3 * centre,
        "edge grains {edge} should be coarser than {centre}"
    );
    // Settled: still, and packed between loose and close random packing.
    let ke: f64 = (0..p.len())
        .map(|i| 0.5 * p.mass[i] * p.vel[i].iter().map(|v| v * v).sum::<f64>())
        .sum();
    let pe_scale: f64 = (0..p.len()).map(|i| p.mass[i] * 1.62 * p.radius[i]).sum();
    assert!(ke < 1e-4 * pe_scale, "still moving: KE {ke:e} J");
    let vol: f64 = (0..p.len())
        .filter(|&i| {
            p.pos[i][0].hypot(p.pos[i][1]) < 0.03 && p.pos[i][2] < top - 0.01 && p.pos[i][2] > 0.005
        })
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3))
        .sum();
    let sample = std::f64::consts::PI * 0.03f64.powi(2) * (top - 0.015);
    let phi = vol / sample;
    eprintln!(
        "{} grains, zones {:?}, surface {top:.4} m, packing {phi:.3}",
        p.len(),
        bed.per_zone
    );
    assert!((0.45..0.60).contains(&phi), "packing fraction {phi}");
    assert!(
        (top - spec.depth).abs() < 0.5 * spec.depth,
        "surface at {top} for depth {}",
        spec.depth
    );
}

#[test]
fn bed_is_reproducible_and_reloads_bit_identically() {
    let spec = BedSpec {
        depth: 0.02,
        ..small()
    };
    let a = build(&spec, 1.62, &mut |_, _| {}).unwrap();
    let b = build(&spec, 1.62, &mut |_, _| {}).unwrap();
    assert_eq!(a.world.save(), b.world.save(), "same seed, different bed");
    let mut c = World::restore(&a.world.save()).unwrap();
    let mut d = World::restore(&a.world.save()).unwrap();
    c.step_n(200);
    d.step_n(200);
    assert_eq!(c.save(), d.save());
}

#[test]
fn impossible_beds_are_refused_naming_the_field() {
    let err = |s: BedSpec| build(&s, 1.62, &mut |_, _| {}).err().unwrap().to_string();
    assert!(err(BedSpec {
        radius: -1.0,
        ..small()
    })
    .contains("bed.radius"));
    assert!(err(BedSpec {
        slope_deg: 40.0,
        ..small()
    })
    .contains("bed.slope_deg"));
    assert!(err(BedSpec {
        growth: 0.5,
        ..small()
    })
    .contains("bed.growth"));
    assert!(err(BedSpec {
        max_particles: 10,
        ..small()
    })
    .contains("max_particles"));
    assert!(build(&small(), 0.0, &mut |_, _| {})
        .err()
        .unwrap()
        .to_string()
        .contains("gravity"));
}
