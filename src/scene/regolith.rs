//! The regolith bed: a cylinder of spheres, finest under the impact point and growing
//! stepwise in size with radius and with depth (the study's radial and axial stepwise
//! magnification), poured and settled under lunar gravity, optionally sloped.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::engine::body::{Body, BodySet, Shape};
use crate::engine::bond::BondSet;
use crate::engine::material::{Material, MaterialTable, PairOverride, RollingArm, RollingModel};
use crate::engine::particles::ParticleSet;
use crate::engine::vec3::*;
use crate::engine::EngineError;
use crate::world::{World, WorldSettings};

/// The study's regolith (physics.md section 3): static friction 0.44, rolling friction 0.2,
/// restitution 0.7, grain density 3100 kg/m3. The stiffness is the usual DEM reduction
/// (real grains are ~70 GPa): it sets the time step and the overlap, not the bulk
/// friction; 50 MPa keeps overlaps below 1% of a radius under a lander's footpad.
pub fn regolith_material() -> Material {
    Material {
        name: "regolith".into(),
        young: 5e7,
        poisson: 0.3,
        density: 3100.0,
        restitution: 0.7,
        friction: 0.44,
        rolling_friction: 0.2,
        rolling_model: RollingModel::SpringDashpot,
    }
}

/// A material table holding `mat` with the rolling lever arm of EDEM's standard model
/// between grains (the study ran EDEM: its mu_r = 0.2 is meant with that arm).
pub fn grain_table(mat: &Material, arm: RollingArm) -> Result<(MaterialTable, u16), EngineError> {
    let mut mats = MaterialTable::new();
    let id = mats.add(mat.clone())?;
    mats.set_pair(
        id,
        id,
        PairOverride {
            rolling_arm: Some(arm),
            ..Default::default()
        },
    )?;
    Ok((mats, id))
}

/// What a bed is made of and how big it is. Lengths in m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BedSpec {
    /// Radius of the container, m.
    pub radius: f64,
    /// Settled depth aimed at, m.
    pub depth: f64,
    /// Grain radius in the finest zone, under the impact point, m.
    pub fine_radius: f64,
    /// Size ratio between successive zones (> 1 grows; 1 gives a uniform bed).
    pub growth: f64,
    /// Width (radial) and thickness (depth) of the finest zone, m. Zone k is
    /// `fine_zone * growth^k` wide, so zones thicken as their grains grow.
    pub fine_zone: f64,
    /// Height of an optional raised middle part over the finest zone, m (0: none).
    pub raised: f64,
    /// Free-surface slope about the y axis, degrees (0 to 30). Modelled as gravity tilted
    /// in the bed's own frame, which is the same mechanics and needs no deeper bed.
    pub slope_deg: f64,
    /// Random seed of the pour.
    pub seed: u64,
    /// Refuse beds with more grains than this (a guard against a typo in a size).
    pub max_particles: usize,
}

impl Default for BedSpec {
    fn default() -> Self {
        Self {
            radius: 0.25,
            depth: 0.12,
            fine_radius: 0.005,
            growth: 1.5,
            fine_zone: 0.06,
            raised: 0.0,
            slope_deg: 0.0,
            seed: 1,
            max_particles: 200_000,
        }
    }
}

impl BedSpec {
    /// Checks every field, naming the one that is wrong.
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad = |f: &str, why: &str| Err(EngineError::InvalidParameter(format!("bed.{f} {why}")));
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.radius) {
            return bad("radius", "must be positive");
        }
        if !pos(self.depth) {
            return bad("depth", "must be positive");
        }
        if !pos(self.fine_radius) {
            return bad("fine_radius", "must be positive");
        }
        if !(self.growth.is_finite() && self.growth >= 1.0) {
            return bad("growth", "must be >= 1");
        }
        if !pos(self.fine_zone) {
            return bad("fine_zone", "must be positive");
        }
        if !(self.raised.is_finite() && self.raised >= 0.0) {
            return bad("raised", "must be >= 0");
        }
        if !(0.0..=30.0).contains(&self.slope_deg) {
            return bad("slope_deg", "must lie in [0, 30] degrees");
        }
        if 4.0 * self.fine_radius > self.radius.min(self.depth) {
            return bad("fine_radius", "leaves fewer than two grains across the bed");
        }
        if self.fine_zone < 2.0 * self.fine_radius {
            return bad("fine_zone", "is thinner than one fine grain");
        }
        Ok(())
    }

    /// Zone index of a point at radial distance `rho` and depth `d` below the surface.
    fn zone(&self, rho: f64, d: f64) -> usize {
        let edge = |k: usize| -> f64 {
            // Outer edge of zone k: fine_zone (1 + g + ... + g^k).
            (0..=k)
                .map(|i| self.fine_zone * self.growth.powi(i as i32))
                .sum()
        };
        let mut k = 0;
        while k < 64 && (rho >= edge(k) || d >= edge(k)) {
            k += 1;
        }
        k
    }

    /// Grain radius of zone `k`, m.
    pub fn zone_radius(&self, k: usize) -> f64 {
        self.fine_radius * self.growth.powi(k as i32)
    }
}

/// A bed and where its surface lies.
pub struct Bed {
    /// The world: grains, the container wall and the floor.
    pub world: World,
    /// Height of the settled free surface at the axis, m (the surface through the axis
    /// for a sloped bed).
    pub surface_z: f64,
    /// Grains per zone, finest first.
    pub per_zone: Vec<usize>,
}

/// Poured column height over settled depth: random insertion reaches about half the
/// packing a settled bed has.
const POUR_EXPANSION: f64 = 2.0;
/// Packing fraction aimed at by the random insertion.
const POUR_FRACTION: f64 = 0.28;

/// Builds the bed's grains at random in a column twice the settled depth (zones scaled to
/// match), with the container and floor, ready to settle. Nothing is settled yet.
pub fn pour(spec: &BedSpec, gravity: f64) -> Result<(World, Vec<usize>), EngineError> {
    spec.validate()?;
    let mat = regolith_material();
    let (mats, id) = grain_table(&mat, RollingArm::Radius)?;
    let column = POUR_EXPANSION * (spec.depth + spec.raised);
    // Count grains per zone from the zone's share of the column volume.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
    let cells = 48usize;
    let mut zone_volume = vec![0.0f64; 65];
    let dr = spec.radius / cells as f64;
    let dz = column / cells as f64;
    for a in 0..cells {
        let rho = (a as f64 + 0.5) * dr;
        let ring = 2.0 * std::f64::consts::PI * rho * dr * dz;
        for b in 0..cells {
            let d = (b as f64 + 0.5) * dz / POUR_EXPANSION;
            zone_volume[spec.zone(rho, d)] += ring;
        }
    }
    let mut per_zone = Vec::new();
    let mut total = 0usize;
    for (k, v) in zone_volume.iter().enumerate() {
        if *v == 0.0 {
            per_zone.push(0);
            continue;
        }
        let r = spec.zone_radius(k);
        let n =
            (POUR_FRACTION * v / (4.0 / 3.0 * std::f64::consts::PI * r * r * r)).round() as usize;
        per_zone.push(n);
        total += n;
    }
    while per_zone.last() == Some(&0) {
        per_zone.pop();
    }
    if total == 0 {
        return Err(EngineError::InvalidParameter(
            "the bed holds no grain".into(),
        ));
    }
    if total > spec.max_particles {
        return Err(EngineError::InvalidParameter(format!(
            "the bed would hold {total} grains, more than bed.max_particles = {}",
            spec.max_particles
        )));
    }
    // Insert coarsest first (they are few and hard to fit late), each grain in its own zone.
    let rmax = spec.zone_radius(per_zone.len().saturating_sub(1));
    let cell = 2.0 * rmax;
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    let key = |p: V3| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let mut placed: Vec<(V3, f64)> = Vec::with_capacity(total);
    let mut ps = ParticleSet::new();
    for k in (0..per_zone.len()).rev() {
        let r = spec.zone_radius(k);
        let mut made = 0;
        let mut tries = 0usize;
        while made < per_zone[k] && tries < 200 * per_zone[k] + 1000 {
            tries += 1;
            let rho = (spec.radius - r) * rng.gen::<f64>().sqrt();
            let phi = rng.gen::<f64>() * std::f64::consts::TAU;
            let z = r + (column - 2.0 * r) * rng.gen::<f64>();
            let p = [rho * phi.cos(), rho * phi.sin(), z];
            let d = (column - z) / POUR_EXPANSION;
            if spec.zone(rho, d) != k {
                continue;
            }
            let c = key(p);
            let reach = (r + rmax) / cell;
            let span = reach.ceil() as i64;
            let mut free = true;
            'check: for a in -span..=span {
                for b in -span..=span {
                    for e in -span..=span {
                        if let Some(list) = grid.get(&[c[0] + a, c[1] + b, c[2] + e]) {
                            for &q in list {
                                let (x, rq) = placed[q];
                                if norm2(sub(x, p)) < (r + rq) * (r + rq) {
                                    free = false;
                                    break 'check;
                                }
                            }
                        }
                    }
                }
            }
            if free {
                grid.entry(c).or_default().push(placed.len());
                placed.push((p, r));
                ps.add(p, [0.0; 3], r, mat.density, id)?;
                made += 1;
            }
        }
        per_zone[k] = made;
    }
    let mut bodies = BodySet::default();
    bodies.add(Body::kinematic("floor", Shape::Plane, id, [0.0; 3]))?;
    let wall_h = column + 4.0 * rmax;
    bodies.add(Body::kinematic(
        "container",
        Shape::Cylinder {
            radius: spec.radius,
            half_height: 0.5 * wall_h,
            wall: true,
        },
        id,
        [0.0, 0.0, 0.5 * wall_h],
    ))?;
    let settings = WorldSettings {
        gravity: [0.0, 0.0, -gravity],
        max_impact_speed: 5.0,
        ..Default::default()
    };
    Ok((
        World::new(mats, ps, BondSet::new(), bodies, settings)?,
        per_zone,
    ))
}

/// Mean kinetic energy per grain, J.
fn mean_ke(w: &World) -> f64 {
    let p = w.particles();
    let ke: f64 = (0..p.len())
        .map(|i| 0.5 * p.mass[i] * norm2(p.vel[i]))
        .sum();
    ke / p.len().max(1) as f64
}

/// Settles a world under its gravity until the grains are still (mean kinetic energy below
/// 1e-6 of m g r per grain) or `max_time` (s) passes. `progress(t, ke)` is called now and
/// then. Returns the simulated time taken.
pub fn settle(w: &mut World, max_time: f64, progress: &mut dyn FnMut(f64, f64)) -> f64 {
    let p = w.particles();
    let n = p.len().max(1);
    let g = norm(w.world_settings().gravity).max(1e-3);
    let scale_e: f64 = (0..p.len())
        .map(|i| p.mass[i] * g * p.radius[i])
        .sum::<f64>()
        / n as f64;
    let t0 = w.time();
    let chunk = ((0.01 / w.dt()) as u64).max(1);
    // Let the pour start before judging stillness.
    let min_time = (2.0 * w.particles().pos.iter().map(|x| x[2]).fold(0.0, f64::max) / g).sqrt();
    loop {
        w.step_n(chunk);
        let t = w.time() - t0;
        let ke = mean_ke(w);
        progress(t, ke);
        if (t > min_time && ke < 1e-6 * scale_e) || t >= max_time {
            return t;
        }
    }
}

/// Height of the free surface near the axis: the mean top of the grains within
/// `probe` (m) of the axis that lie in the top layer.
pub fn surface_height(w: &World, probe: f64) -> f64 {
    let p = w.particles();
    let mut tops: Vec<f64> = (0..p.len())
        .filter(|&i| p.pos[i][0].hypot(p.pos[i][1]) < probe)
        .map(|i| p.pos[i][2] + p.radius[i])
        .collect();
    if tops.is_empty() {
        return 0.0;
    }
    tops.sort_by(|a, b| b.partial_cmp(a).unwrap());
    let k = (tops.len() / 10).max(1);
    tops[..k].iter().sum::<f64>() / k as f64
}

/// Pours and settles a bed, trims it to its slope and lets it settle again.
pub fn build(
    spec: &BedSpec,
    gravity: f64,
    progress: &mut dyn FnMut(f64, f64),
) -> Result<Bed, EngineError> {
    if !(gravity.is_finite() && gravity > 0.0) {
        return Err(EngineError::InvalidParameter(
            "a bed needs gravity > 0 to settle: load a settled bed for zero gravity".into(),
        ));
    }
    let (mut world, per_zone) = pour(spec, gravity)?;
    let fall = (2.0 * POUR_EXPANSION * spec.depth / gravity).sqrt();
    settle(&mut world, 20.0 * fall, progress);
    let mut surface_z = surface_height(&world, spec.fine_zone.max(4.0 * spec.fine_radius));
    if spec.raised > 0.0 {
        // Cut the outer part down by the raised height and let the middle slump to a mound.
        let keep: Vec<bool> = {
            let p = world.particles();
            (0..p.len())
                .map(|i| {
                    let rho = p.pos[i][0].hypot(p.pos[i][1]);
                    let top = if rho < spec.fine_zone {
                        surface_z
                    } else {
                        surface_z - spec.raised
                    };
                    p.pos[i][2] + p.radius[i] <= top
                })
                .collect()
        };
        world.retain_particles(&keep)?;
        settle(&mut world, 5.0 * fall, progress);
        surface_z = surface_height(&world, spec.fine_zone.max(4.0 * spec.fine_radius));
    }
    if spec.slope_deg > 0.0 {
        // A slope is the flat bed under gravity tilted about y: the terrain frame keeps its
        // floor at z = 0 and the master's frame is rotated by the slope (see `slope_frame`).
        let th = spec.slope_deg.to_radians();
        world.set_gravity([gravity * th.sin(), 0.0, -gravity * th.cos()])?;
        settle(&mut world, 5.0 * fall, progress);
    }
    Ok(Bed {
        world,
        surface_z,
        per_zone,
    })
}

/// Rotation that takes the terrain frame (floor at z = 0) to a world frame in which the
/// terrain slopes down along +x by `slope_deg` and gravity points down -z.
pub fn slope_frame(slope_deg: f64) -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), slope_deg.to_radians())
}
