//! The benchmark scenes: the LIGGGHTS anchor's settled bed and a bonded honeycomb lattice.

use crate::engine::body::{Body, BodySet, Shape};
use crate::engine::bond::{BondParams, BondSet};
use crate::engine::material::{Material, MaterialTable, PairOverride, RollingModel};
use crate::engine::particles::ParticleSet;
use crate::engine::EngineError;
use crate::world::{World, WorldSettings};
use nalgebra::{UnitQuaternion, Vector3};

/// The anchor deck's numbers (shared/anchors/liggghts/README.md).
pub mod anchor {
    /// Particle radius, m.
    pub const RADIUS: f64 = 0.0015;
    /// Density, kg/m3.
    pub const DENSITY: f64 = 2500.0;
    /// Box half width, m.
    pub const HALF: f64 = 0.04;
    /// Insertion height, m.
    pub const HEIGHT: f64 = 0.08;
    /// Time step, s.
    pub const DT: f64 = 2e-5;
    /// Verlet skin, m.
    pub const SKIN: f64 = 0.0005;
    /// Settling steps before the timed run.
    pub const SETTLE: u64 = 15_000;
}

fn plane(name: &str, mat: u16, point: [f64; 3], normal: [f64; 3]) -> Body {
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &Vector3::from(normal))
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    Body::kinematic(name, Shape::Plane, mat, point).with_rotation(rot)
}

/// The anchor bed before pouring: `n` spheres packed at random in the box, falling at
/// 0.2 m/s, Hertz-Mindlin with constant-torque rolling friction between particles and
/// none against the walls, as the LIGGGHTS deck has it.
pub fn anchor_bed(n: usize, seed: u64) -> Result<World, EngineError> {
    use anchor::*;
    let mut mats = MaterialTable::new();
    let grain = Material {
        name: "glass-bead".into(),
        young: 5e6,
        poisson: 0.3,
        density: DENSITY,
        restitution: 0.7,
        friction: 0.44,
        rolling_friction: 0.2,
        rolling_model: RollingModel::ConstantTorque,
    };
    let g = mats.add(grain.clone())?;
    let w = mats.add(Material {
        name: "wall".into(),
        ..grain
    })?;
    mats.set_pair(
        g,
        w,
        PairOverride {
            rolling_model: Some(RollingModel::None),
            ..Default::default()
        },
    )?;
    let centres = super::pack::random_pack(
        n,
        RADIUS,
        [-HALF, -HALF, 0.0],
        [HALF, HALF, HEIGHT],
        seed,
        20_000,
    )?;
    if centres.len() < n {
        return Err(EngineError::InvalidParameter(format!(
            "only {} of {n} spheres fit the insertion region",
            centres.len()
        )));
    }
    let mut ps = ParticleSet::new();
    for c in centres {
        ps.add(c, [0.0, 0.0, -0.2], RADIUS, DENSITY, g)?;
    }
    let mut bodies = BodySet::default();
    bodies.add(plane("floor", w, [0.0; 3], [0.0, 0.0, 1.0]))?;
    bodies.add(plane("x-", w, [-HALF, 0.0, 0.0], [1.0, 0.0, 0.0]))?;
    bodies.add(plane("x+", w, [HALF, 0.0, 0.0], [-1.0, 0.0, 0.0]))?;
    bodies.add(plane("y-", w, [0.0, -HALF, 0.0], [0.0, 1.0, 0.0]))?;
    bodies.add(plane("y+", w, [0.0, HALF, 0.0], [0.0, -1.0, 0.0]))?;
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -9.81],
        dt: Some(DT),
        skin: Some(SKIN),
        ledger: false,
        ..Default::default()
    };
    World::new(mats, ps, BondSet::new(), bodies, settings)
}

/// A honeycomb-like bonded lattice: hexagonal cells of side `side` whose walls are rows of
/// touching spheres of radius `r`, `layers` high, bonded along the walls and up the height,
/// standing on a floor under a platen that descends at `speed` (m/s).
pub fn bonded_lattice(
    cols: usize,
    rows: usize,
    layers: usize,
    speed: f64,
) -> Result<World, EngineError> {
    let r = 0.0005;
    let side = 10.0 * 2.0 * r;
    let mut mats = MaterialTable::new();
    let al = mats.add(Material {
        name: "aluminium".into(),
        young: 70e9,
        poisson: 0.33,
        density: 2700.0,
        restitution: 0.5,
        friction: 0.3,
        rolling_friction: 0.05,
        rolling_model: RollingModel::SpringDashpot,
    })?;
    // Wall centre lines of a hexagonal tiling (pointy-top hexagons); neighbouring cells
    // share walls, so points closer than r/2 to one already placed are dropped.
    let mut pts: Vec<[f64; 2]> = Vec::new();
    let mut seen: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    let q = 0.5 * r;
    let dx = 3f64.sqrt() * side;
    let per_edge = (side / (2.0 * r)).round() as usize;
    for row in 0..rows {
        for col in 0..cols {
            let cx = col as f64 * dx + if row % 2 == 1 { 0.5 * dx } else { 0.0 };
            let cy = row as f64 * 1.5 * side;
            for k in 0..6 {
                let a0 = std::f64::consts::PI / 6.0 + k as f64 * std::f64::consts::PI / 3.0;
                let a1 = a0 + std::f64::consts::PI / 3.0;
                let p0 = [cx + side * a0.cos(), cy + side * a0.sin()];
                let p1 = [cx + side * a1.cos(), cy + side * a1.sin()];
                for s in 0..per_edge {
                    let t = s as f64 / per_edge as f64;
                    let p = [p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1])];
                    let key = ((p[0] / q).floor() as i64, (p[1] / q).floor() as i64);
                    let dup = (-1..=1).any(|a| {
                        (-1..=1).any(|b| {
                            seen.get(&(key.0 + a, key.1 + b)).is_some_and(|v| {
                                v.iter()
                                    .any(|&k| (pts[k][0] - p[0]).hypot(pts[k][1] - p[1]) < q)
                            })
                        })
                    });
                    if !dup {
                        seen.entry(key).or_default().push(pts.len());
                        pts.push(p);
                    }
                }
            }
        }
    }
    let mut ps = ParticleSet::new();
    for l in 0..layers {
        for p in &pts {
            ps.add(
                [p[0], p[1], r + 2.0 * r * l as f64],
                [0.0; 3],
                r,
                2700.0,
                al,
            )?;
        }
    }
    let mut bonds = BondSet::new();
    let bp = BondParams {
        radius_multiplier: 0.5,
        normal_stiffness: 7e13,
        shear_stiffness: 2.6e13,
        tensile_strength: 3e8,
        shear_strength: 2e8,
        plastic_moment: f64::INFINITY,
        damping_time: 0.0,
    };
    bonds.bond_within(&ps, 0.2 * r, &bp, &|_, _| true)?;
    let top = r * 2.0 * layers as f64;
    let mut bodies = BodySet::default();
    bodies.add(plane("floor", al, [0.0; 3], [0.0, 0.0, 1.0]))?;
    let mut platen = plane("platen", al, [0.0, 0.0, top + 1e-6], [0.0, 0.0, -1.0]);
    platen.vel = [0.0, 0.0, -speed];
    bodies.add(platen)?;
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -9.81],
        ledger: false,
        ..Default::default()
    };
    World::new(mats, ps, bonds, bodies, settings)
}
