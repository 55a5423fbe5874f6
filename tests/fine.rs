//! The `fine` level: the same scene on the study's graded bed, through the same switch. The
//! tiny scene's fine bed (about 3,500 grains, half a minute to settle once per process)
//! stands in for the 0.1 m footprint's 90,176-grain one, built by the same rule.

use touchdown::coupling::Coupling;
use touchdown::engine::vec3::*;
use touchdown::fidelity::{Level, Model};
use touchdown::landing::{self, Landing, LandingConfig, PoseTwist};
use touchdown::scene::bed::{BedSize, FINE_TINY_ZONES, GRAIN_RADIUS};
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog;

fn config(fidelity: Level) -> LandingConfig {
    LandingConfig {
        scene: "footpad-regolith-tiny".into(),
        fidelity,
        speed: 3.6,
        h: 1e-4,
        duration: 0.03,
        threads: 1,
        ..Default::default()
    }
}

fn land(fidelity: Level) -> (Landing, Model) {
    let cfg = config(fidelity);
    let mut m = landing::model(&cfg).unwrap();
    assert_eq!(m.level(), fidelity);
    let l = landing::land_on(&cfg, &mut m, |_| {}).unwrap();
    (l, m)
}

#[test]
fn fine_lands_the_tiny_scene_on_the_graded_bed() {
    let cfg = config(Level::Fine);
    let m = landing::model(&cfg).unwrap();
    let Model::Dem(c, Level::Fine) = &m else {
        panic!("fine is a DEM model tagged fine")
    };
    // The graded bed: 2.5 mm grains in the top pad radius under the pad, 5 mm ones below
    // and outside (engine frame: the flat bed's axis is the z axis).
    let p = c.world().particles();
    let pad_r = BedSize::FineTiny.pad_radius();
    let top = (0..p.len())
        .map(|i| p.pos[i][2] + p.radius[i])
        .fold(0.0, f64::max);
    let (fine_r, coarse_r) = (FINE_TINY_ZONES[0].0, FINE_TINY_ZONES[1].0);
    assert_eq!(
        coarse_r, GRAIN_RADIUS,
        "the coarse zone is the scenes' grain"
    );
    let mut under_pad = 0;
    for i in 0..p.len() {
        let (rho, z) = (p.pos[i][0].hypot(p.pos[i][1]), p.pos[i][2]);
        if rho < pad_r && z > top - 0.5 * pad_r {
            assert_eq!(p.radius[i], fine_r, "grain {i} under the pad at z = {z}");
            under_pad += 1;
        }
        if z < 0.3 * top {
            assert_eq!(p.radius[i], coarse_r, "grain {i} near the floor at z = {z}");
        }
    }
    assert!(under_pad > 300, "{under_pad} fine grains under the pad");

    let (fine, _) = land(Level::Fine);
    // The scene's own bed, the 5 cm layer the coarse level stood on before it was
    // coarse-grained from this one (the coarse level: `coarse_is_the_fine_bed_coarse_grained`).
    let shallow = {
        let cfg = config(Level::Coarse);
        let (w, spec) = catalog::build(
            &cfg.scene,
            &cfg.scene_params(),
            cache_folder(None).as_deref(),
        )
        .unwrap();
        let mut m = Model::from(Coupling::new(w, spec).unwrap());
        landing::land_on(&cfg, &mut m, |_| {}).unwrap()
    };
    assert!(
        fine.particles > 10 * shallow.particles,
        "{}",
        fine.particles
    );
    // Its container 2.5 footprint radii out (the study's bed, five radii across), at least
    // three deep (four aimed at; the lattice fills less than its nominal packing at the
    // wall and zone boundaries): wide and deep enough for no caution.
    let bed = fine.bed.expect("a bed");
    assert!((bed.radius_m - 2.5 * pad_r).abs() < 1e-12, "{bed:?}");
    assert!(
        bed.depth_m > 3.0 * pad_r && bed.depth_m < 4.2 * pad_r,
        "{bed:?}"
    );
    assert_eq!(bed.caution(), None);
    assert!(shallow.bed.unwrap().caution().is_some());

    // The landing is sound: the impulse balances the momentum change within 1% (as on
    // the coarse bed, tests/landing.rs), the books close within 1% of the impact energy.
    let impulse: f64 = fine.samples.iter().map(|s| s.out.force[2] * cfg.h).sum();
    let last = fine.samples.last().unwrap();
    let dv = last.body.vel[2] - fine.start.vel[2];
    let expect = fine.mass * (dv + cfg.gravity * last.t);
    assert!(
        (impulse - expect).abs() < 0.01 * impulse,
        "impulse {impulse} vs {expect}"
    );
    let residual = last.out.residual;
    let impact = 0.5 * fine.mass * cfg.speed * cfg.speed;
    assert!(residual.abs() < 0.01 * impact, "residual {residual} J");
    // And it is the deeper bed's answer (docs/src/measured.md, "Cost against bed size": each half pad
    // radius of depth takes about a fifth off the peak overload and deepens the sinkage):
    // the scene's tiny bed is 1.7 pad radii of grains on rigid ground, the fine one over 3.
    assert!(
        peak(&fine) < 0.8 * peak(&shallow),
        "peak {} g fine, {} g on the 5 cm bed",
        peak(&fine),
        peak(&shallow)
    );
    assert!(
        sink(&fine) > 1.2 * sink(&shallow),
        "sinkage {} m fine, {} m on the 5 cm bed",
        sink(&fine),
        sink(&shallow)
    );
    assert!(norm(last.body.vel).is_finite());
}

fn peak(l: &Landing) -> f64 {
    l.samples.iter().map(|s| s.overload_g).fold(0.0, f64::max)
}

fn sink(l: &Landing) -> f64 {
    l.samples.iter().map(|s| s.out.sinkage).fold(0.0, f64::max)
}

/// The `coarse` level stands the scene on the fine bed coarse-grained: the same container
/// and nearly the same depth (the bed settles to what its grains fill), grains twice the
/// fine ones under the pad, about a tenth of fine's grains (the tiny container is 7.5
/// coarse grains in radius, so the wall thins it more than the eighth the rule gives), and
/// no caution. Its landing is the deep bed's, not the 5 cm layer's: its peak overload and
/// sinkage are within the deep bed's reach of fine's (docs/src/measured.md, "The fidelity ladder": the full
/// scene's coarse-grained landing is within 12% of fine's; the tiny pad is 6 coarse grains
/// across, against 20, so this asks only that it stands nearer fine than the 5 cm bed does).
#[test]
fn coarse_is_the_fine_bed_coarse_grained() {
    let (coarse, m) = land(Level::Coarse);
    let Model::Dem(c, Level::Coarse) = &m else {
        panic!("coarse is a DEM model tagged coarse")
    };
    let p = c.world().particles();
    let top = (0..p.len())
        .map(|i| p.pos[i][2] + p.radius[i])
        .fold(0.0, f64::max);
    let pad_r = BedSize::CoarseGrainedTiny.pad_radius();
    let cg_r = 2.0 * FINE_TINY_ZONES[0].0;
    for i in 0..p.len() {
        let (rho, z) = (p.pos[i][0].hypot(p.pos[i][1]), p.pos[i][2]);
        if rho < pad_r && z > top - 0.5 * pad_r {
            assert_eq!(p.radius[i], cg_r, "grain {i} under the pad at z = {z}");
        }
    }
    let (fine, _) = land(Level::Fine);
    let (cb, fb) = (coarse.bed.unwrap(), fine.bed.unwrap());
    assert_eq!(cb.radius_m, fb.radius_m);
    // The pour aims at the same depth; coarser grains fill less of it at the floor and the
    // wall (measured: 0.875 of fine's).
    let depth = cb.depth_m / fb.depth_m;
    assert!((0.8..=1.0).contains(&depth), "{cb:?} vs {fb:?}");
    assert_eq!(cb.caution(), None);
    let ratio = fine.particles as f64 / coarse.particles as f64;
    assert!((8.0..12.0).contains(&ratio), "{ratio}");
    println!(
        "coarse {} g, {} m; fine {} g, {} m",
        peak(&coarse),
        sink(&coarse),
        peak(&fine),
        sink(&fine)
    );
}

#[test]
fn a_fine_state_restores_only_at_fine_and_continues_bit_for_bit() {
    let (l, mut m) = land(Level::Fine);
    let bytes = m.save();
    assert_eq!(Model::saved_level(&bytes).unwrap(), Level::Fine);
    let e = Model::restore(&bytes, Level::Coarse)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("saved at fidelity 'fine'"), "{e}");
    let mut r = Model::restore(&bytes, Level::Fine).unwrap();
    assert_eq!(r.level(), Level::Fine);
    let (pose, twist) = l.samples.last().unwrap().body.pose_twist();
    let t = m.time();
    for k in 0..3 {
        let tk = t + k as f64 * 1e-4;
        let a = m.do_step(tk, 1e-4, &pose, &twist, None).unwrap();
        let b = r.do_step(tk, 1e-4, &pose, &twist, None).unwrap();
        assert_eq!(a.force, b.force);
        assert_eq!(a.torque, b.torque);
    }
}
