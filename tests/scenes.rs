//! Every built-in scene: built at its default parameters, its lander starts at rest just
//! clear of the ground (no force at the start pose, contact within 1 mm of descent), and the
//! scene holds only what it needs.

use touchdown::coupling::{Coupling, Pose, Twist};
use touchdown::engine::vec3::*;
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::engine::body::Shape;
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog::{self, SceneParams};
use touchdown::scene::spec::Ground;

/// Moves the lander down from its start pose in steps of 0.1 mm at 0.1 m/s and returns the
/// descent at which the first upward force appears, m.
fn first_contact(name: &str, slope: f64) -> f64 {
    let p = SceneParams {
        slope_deg: slope,
        ..Default::default()
    };
    let (w, spec) = catalog::build(name, &p, cache_folder(None).as_deref()).unwrap();
    let mut c = Coupling::new(w, spec.clone()).unwrap();
    let (v, h) = (0.1, 1e-3);
    for k in 0..20 {
        let d = v * h * k as f64;
        let pose = Pose {
            pos: sub(spec.start_pos, [0.0, 0.0, d]),
            rot: spec.start_rot,
        };
        let tw = Twist {
            vel: [0.0, 0.0, -v],
            omega: [0.0; 3],
        };
        let o = c.do_step(k as f64 * h, h, &pose, &tw, None).unwrap();
        if k == 0 {
            assert!(
                o.force == [0.0; 3],
                "{name}: a force at the start pose: {:?}",
                o.force
            );
        }
        if o.force[2] > 0.0 {
            return d;
        }
    }
    panic!("{name} on {slope} deg: no contact within 2 mm of descent");
}

/// The start clearance is 0.5 mm: contact must come after the first step and within 1 mm.
/// A buffer hanging from the lander rings on its bonds and drags on the lander when it
/// starts to move, so for the scenes with a buffer on a bed the clearance is checked in
/// geometry instead: the buffer's lowest point (or its footplate's) against the highest
/// grain under its disk (the four-leg lander's: under its reach, the first foot to land).
#[test]
fn every_scene_starts_just_clear_of_the_ground() {
    for name in catalog::SCENES {
        for slope in [0.0, 10.0] {
            let sc = catalog::scene(name).unwrap();
            if sc.buffer.is_some() && matches!(sc.ground, Ground::Bed(_)) {
                let gap = buffer_clearance(name, slope);
                assert!(
                    gap > 0.0 && gap <= 1e-3,
                    "{name} on {slope} deg: gap {gap} m"
                );
            } else {
                let d = first_contact(name, slope);
                assert!(
                    d > 0.0 && d <= 1e-3,
                    "{name} on {slope} deg: contact after {d} m"
                );
            }
        }
    }
}

/// Lowest buffer point less the highest grain under the buffer's disk, world frame, m.
fn buffer_clearance(name: &str, slope: f64) -> f64 {
    let p = SceneParams {
        slope_deg: slope,
        ..Default::default()
    };
    let (w, spec) = catalog::build(name, &p, cache_folder(None).as_deref()).unwrap();
    let to_world = |x: V3| {
        let v = spec.frame_rot * nalgebra::Vector3::from(x);
        add([v[0], v[1], v[2]], spec.frame_pos)
    };
    let ps = w.particles();
    let foil = w.materials().id(&foil_name(name)).unwrap();
    let radius = landing_radius(&spec);
    let mut lowest = f64::INFINITY;
    for b in &w.bodies().bodies {
        if let (true, Shape::Cylinder { half_height, .. }) =
            (b.name.contains("footplate"), &b.shape)
        {
            // Upright at the start pose: its lowest point is its face's.
            lowest = lowest.min(to_world(b.pos)[2] - half_height);
        }
    }
    let mut highest = f64::NEG_INFINITY;
    for i in 0..ps.len() {
        let x = to_world(ps.pos[i]);
        if ps.material[i] == foil {
            lowest = lowest.min(x[2] - ps.radius[i]);
        } else if x[0].hypot(x[1]) <= radius {
            highest = highest.max(x[2] + ps.radius[i]);
        }
    }
    lowest - highest
}

/// The name of scene `name`'s buffer foil.
fn foil_name(name: &str) -> String {
    catalog::scene(name)
        .unwrap()
        .buffer
        .map_or("al5052-lander".into(), |b| b.material.name)
}

fn landing_radius(spec: &touchdown::scene::lander::LanderSpec) -> f64 {
    touchdown::landing::pad_radius(spec)
}

/// A scene builds what it holds and nothing else: no buffer particles without a buffer,
/// no grains on a rigid ground.
#[test]
fn scenes_hold_only_what_they_need() {
    for name in catalog::SCENES {
        let (w, spec) =
            catalog::build(name, &SceneParams::default(), cache_folder(None).as_deref()).unwrap();
        let has_grains = w.materials().id("regolith").is_some();
        let has_foil = w.materials().id(&foil_name(name)).is_some();
        match *name {
            "hex-block" => assert!(!has_grains && has_foil && !w.bonds().is_empty()),
            n if n.starts_with("footpad") || n == "four-leg-lander" => {
                assert!(has_grains && !has_foil && w.bonds().is_empty() && spec.buffers.is_empty())
            }
            "four-leg-cobweb-lander" => assert!(has_grains && has_foil && spec.buffers.len() == 4),
            _ => assert!(has_grains && has_foil && spec.buffers.len() == 1),
        }
    }
}
