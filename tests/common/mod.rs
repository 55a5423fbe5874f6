//! Small scenes shared by the physics tests, and (`cli`) the binary as the CLI tests run it.
#![allow(dead_code)]

pub mod cli;

use touchdown::engine::body::{Body, BodySet, Shape};
use touchdown::engine::bond::BondSet;
use touchdown::engine::material::{Material, MaterialTable, RollingModel};
use touchdown::engine::particles::ParticleSet;
use touchdown::{World, WorldSettings};

/// Steel as physics.md section 5 uses it.
pub fn steel(e: f64, mu: f64, mu_r: f64, rolling: RollingModel) -> Material {
    Material {
        name: "steel".into(),
        young: 210e9,
        poisson: 0.3,
        density: 7800.0,
        restitution: e,
        friction: mu,
        rolling_friction: mu_r,
        rolling_model: rolling,
    }
}

/// Effective modulus of two identical materials, Pa.
pub fn e_star(m: &Material) -> f64 {
    m.young / (2.0 * (1.0 - m.poisson * m.poisson))
}

/// One material, the given particles, and optionally a fixed floor plane at z = 0.
pub fn world(
    mat: Material,
    spheres: &[([f64; 3], [f64; 3], f64)],
    floor: bool,
    gravity: [f64; 3],
    dt: Option<f64>,
) -> World {
    let mut mats = MaterialTable::new();
    let id = mats.add(mat.clone()).unwrap();
    let mut ps = ParticleSet::new();
    for &(x, v, r) in spheres {
        ps.add(x, v, r, mat.density, id).unwrap();
    }
    let mut bodies = BodySet::default();
    if floor {
        bodies
            .add(Body::kinematic("floor", Shape::Plane, id, [0.0; 3]))
            .unwrap();
    }
    let settings = WorldSettings {
        gravity,
        dt,
        ..Default::default()
    };
    World::new(mats, ps, BondSet::new(), bodies, settings).unwrap()
}

/// A fixed plane through `point` whose particle side faces along `normal`.
pub fn plane(name: &str, mat: u16, point: [f64; 3], normal: [f64; 3]) -> Body {
    use nalgebra::{UnitQuaternion, Vector3};
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::from(normal))
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    Body::kinematic(name, Shape::Plane, mat, point).with_rotation(rot)
}

/// An open-topped box of planes: floor at z = 0, walls at x, y = +-half.
pub fn box_walls(mat: u16, half: f64) -> BodySet {
    let mut b = BodySet::default();
    b.add(plane("floor", mat, [0.0; 3], [0.0, 0.0, 1.0]))
        .unwrap();
    b.add(plane("x-", mat, [-half, 0.0, 0.0], [1.0, 0.0, 0.0]))
        .unwrap();
    b.add(plane("x+", mat, [half, 0.0, 0.0], [-1.0, 0.0, 0.0]))
        .unwrap();
    b.add(plane("y-", mat, [0.0, -half, 0.0], [0.0, 1.0, 0.0]))
        .unwrap();
    b.add(plane("y+", mat, [0.0, half, 0.0], [0.0, -1.0, 0.0]))
        .unwrap();
    b
}

/// `n` spheres of radius `r` on a jittered lattice filling [-half, half]^2 x [z0, ...].
pub fn lattice(n: usize, r: f64, half: f64, z0: f64, seed: u64) -> Vec<[f64; 3]> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let pitch = 2.2 * r;
    let per = ((2.0 * (half - r)) / pitch).floor().max(1.0) as usize;
    (0..n)
        .map(|k| {
            let (ix, iy, iz) = (k % per, (k / per) % per, k / (per * per));
            let j = 0.05 * r;
            [
                -half + r + pitch * (ix as f64 + 0.5) + rng.gen_range(-j..j),
                -half + r + pitch * (iy as f64 + 0.5) + rng.gen_range(-j..j),
                z0 + r + pitch * iz as f64 + rng.gen_range(-j..j),
            ]
        })
        .collect()
}
