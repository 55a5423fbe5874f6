//! The footpad-regolith scene: a rigid circular footpad, no buffer, over a settled regolith bed.

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::bed::regolith;
use super::lander::{surface_point, LanderBody, LanderSpec};
use crate::engine::body::{Body, BodySet, Shape};
use crate::engine::bond::BondSet;
use crate::engine::material::{Material, MaterialTable};
use crate::engine::particles::ParticleSet;
use crate::engine::vec3::*;
use crate::engine::EngineError;
use crate::world::{World, WorldSettings};

use super::graded;
// The scene's parameters, named here too: the FMU's builder (fmu_build) reads them under
// this module. (The settled-bed file is `bed_file`'s, which reads this module's recipe.)
pub use super::bed::{BedSize, FootpadParams, GRAIN_RADIUS};

/// Half height of the footpad, m. The lander frame's origin is the pad's centre, so its
/// lowest face lies this far below the origin.
pub const PAD_HALF_HEIGHT: f64 = 0.01;
/// Gap between the pad's lowest face and the highest grain under it at the start pose, m.
pub const START_CLEARANCE: f64 = 0.0005;
/// Start position of the lander frame's origin, world frame, m: the same for every bed size
/// and slope, because the scene places the terrain under it.
pub const START_POS: V3 = [0.0, 0.0, PAD_HALF_HEIGHT + START_CLEARANCE];
/// Largest impact speed the time step must resolve, m/s.
pub const IMPACT_SPEED: f64 = 5.0;

/// The default scene with this seed: full bed, flat, lunar gravity.
pub fn footpad_regolith(seed: u64) -> Result<(World, LanderSpec), EngineError> {
    build(&FootpadParams {
        seed,
        ..Default::default()
    })
}

/// The tiny scene with this seed.
pub fn footpad_regolith_tiny(seed: u64) -> Result<(World, LanderSpec), EngineError> {
    build(&FootpadParams::tiny(seed))
}

fn rot_y(deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), deg.to_radians())
}

fn rotate(q: &UnitQuaternion<f64>, v: V3) -> V3 {
    (q * Vector3::from(v)).into()
}

/// Builds and settles the scene (seconds to minutes: use [`cached`] where it repeats).
///
/// The grains start on a jittered lattice, fall and settle under damping, then the damping
/// is removed and the bed settles a little longer with its contact histories in place.
/// The terrain is placed in the world so that the highest grain under the pad at the start
/// pose is [`START_CLEARANCE`] below the pad's face.
pub fn build(p: &FootpadParams) -> Result<(World, LanderSpec), EngineError> {
    let (w, spec, warning) = build_noting(p)?;
    if let Some(m) = warning {
        log::warn!("{m}");
    }
    Ok((w, spec))
}

/// [`build`], returning the warning of a pour that ran out of settling time instead of
/// logging it, so that the bed cache keeps it with the bed and notes it whenever the bed is
/// read.
pub fn build_noting(p: &FootpadParams) -> Result<(World, LanderSpec, Option<String>), EngineError> {
    p.validate()?;
    let (pad_r, cont_r, n) = p.size.dims();
    let r = GRAIN_RADIUS;
    let frame_rot = rot_y(p.slope_deg);
    // Gravity points down the world z axis; the engine works in the terrain frame.
    let g = rotate(&frame_rot.inverse(), [0.0, 0.0, -p.gravity]);

    let mut mats = MaterialTable::new();
    let grain_mat = p.size.grain_material();
    let grain = mats.add(grain_mat.clone())?;
    let pad_mat = mats.add(pad_material(grain_mat))?;

    let mut ps = ParticleSet::new();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(p.seed);
    // A loose lattice with jitter: dense enough to settle in a fraction of a second, random
    // enough that the bed does not stay crystalline.
    let a = 2.3 * r;
    let poured = if let Some((zones, depth)) = p.size.graded() {
        let raised = p.size.raised();
        for (x, rg) in graded::grains(&zones, cont_r, depth, raised, &mut rng) {
            ps.add(x, [0.0; 3], rg, regolith().density, grain)?;
        }
        graded::poured_top(depth, raised)
    } else {
        let m = (cont_r / a).ceil() as i64;
        let mut layer = 0;
        while ps.len() < n {
            let off = if layer % 2 == 1 { 0.5 * a } else { 0.0 };
            let z = r * 1.2 + layer as f64 * a;
            for i in -m..=m {
                for j in -m..=m {
                    if ps.len() >= n {
                        break;
                    }
                    let x = i as f64 * a + off + rng.gen_range(-0.1..0.1) * r;
                    let y = j as f64 * a + off + rng.gen_range(-0.1..0.1) * r;
                    if (x * x + y * y).sqrt() <= cont_r - 1.05 * r {
                        ps.add([x, y, z], [0.0; 3], r, regolith().density, grain)?;
                    }
                }
            }
            layer += 1;
        }
        layer as f64 * a
    };
    let wall_h = 0.5 * (poured + 0.2);
    let mut bodies = BodySet::default();
    bodies.add(Body::kinematic("floor", Shape::Plane, pad_mat, [0.0; 3]))?;
    bodies.add(Body::kinematic(
        "container",
        Shape::Cylinder {
            radius: cont_r,
            half_height: wall_h,
            wall: true,
        },
        pad_mat,
        [0.0, 0.0, wall_h],
    ))?;
    let settings = WorldSettings {
        gravity: g,
        max_impact_speed: IMPACT_SPEED,
        global_damping: POUR_DAMPING,
        ledger: false,
        ..Default::default()
    };
    let mut w = World::new(mats, ps, BondSet::new(), bodies, settings)?;
    let pour = settle(&mut w, p.size.settle_s(), 2e-3);
    let mut warning = None;
    if !pour.converged {
        // The top of the pour falls at the damping's terminal speed g / c: a deep bed's
        // grains may still be in the air when the time runs out.
        let fall = poured / (norm(g) / POUR_DAMPING);
        warning = Some(format!(
            "bed {}: the pour had not settled after {:.1} s simulated ({} of {} grains still \
             faster than {BED_MOVING_SPEED} m/s, the fastest at {:.3} m/s); the landing meets a \
             bed still moving. A scene file's bed can settle longer: [bed] settle_s = {:.0} \
             (twice the time tried, and at least twice the {fall:.1} s in which the \
             settling's terminal speed covers the pour's {poured:.2} m)",
            p.size.name(),
            pour.t,
            w.particles().vel.iter().filter(|v| is_moving(**v)).count(),
            w.particles().len(),
            pour.fastest,
            longer_settle_s(pour.t, fall),
        ));
    }

    // Go on without damping, from rest, in the same world: a new world would drop the
    // contacts' tangential springs, and the grains they held would slip and stir the bed
    // again. The pad joins out of reach of the grains.
    {
        let ps = w.particles_mut();
        ps.vel.iter_mut().for_each(|v| *v = [0.0; 3]);
        ps.omega.iter_mut().for_each(|o| *o = [0.0; 3]);
    }
    w.set_damping(0.0, true)?;
    let frame_pos = place_terrain(w.particles(), &frame_rot, pad_r);
    let start_rot = UnitQuaternion::identity();
    let to_engine = |x: V3| rotate(&frame_rot.inverse(), sub(x, frame_pos));
    let pad = Body::kinematic(
        "footpad",
        Shape::Cylinder {
            radius: pad_r,
            half_height: PAD_HALF_HEIGHT,
            wall: false,
        },
        pad_mat,
        to_engine(START_POS),
    )
    .with_rotation(frame_rot.inverse() * start_rot);
    let (_, ids) = w.extend(&[], &ParticleSet::new(), &BondSet::new(), vec![pad])?;
    let pad_id = ids[0];
    let _ = settle(&mut w, 0.3, 2e-3);
    // The last settling may have lifted a grain: place the terrain again from the final bed
    // and move the pad there, still out of contact.
    let frame_pos = place_terrain(w.particles(), &frame_rot, pad_r);
    let to_engine = |x: V3| rotate(&frame_rot.inverse(), sub(x, frame_pos));
    w.bodies_mut().bodies[pad_id].set_pose(to_engine(START_POS), frame_rot.inverse() * start_rot);

    let bottom = -PAD_HALF_HEIGHT;
    let mut probes = vec![[0.0, 0.0, bottom]];
    for k in 0..32 {
        let phi = k as f64 * std::f64::consts::TAU / 32.0;
        probes.push([pad_r * phi.cos(), pad_r * phi.sin(), bottom]);
    }
    let spec = LanderSpec {
        bodies: vec![LanderBody {
            id: pad_id,
            offset_pos: [0.0; 3],
            offset_rot: UnitQuaternion::identity(),
        }],
        start_pos: START_POS,
        start_rot,
        frame_rot,
        frame_pos,
        surface_point: surface_point(pad_r, p.slope_deg),
        surface_normal: rotate(&frame_rot, [0.0, 0.0, 1.0]),
        probes,
        buffers: Vec::new(),
        bearing_area: std::f64::consts::PI * pad_r * pad_r,
    };
    Ok((w, spec, warning))
}

/// The footpad's (and floor's and container's) material over a bed of `grain` grains.
fn pad_material(grain: Material) -> Material {
    Material {
        name: "pad".into(),
        density: 2700.0,
        restitution: 0.7,
        friction: 0.44,
        rolling_friction: 0.2,
        ..grain
    }
}

/// Everything [`build`] makes a bed of `size` from besides the parameters a bed file names
/// (seed, slope, gravity, size): the grains' and the pad's materials, the grain radius,
/// container and zones, the settling's time, damping and speeds, the world's default
/// settings and snapshot layout. A settled-bed file carries these bytes and its name their
/// checksum, so a build whose recipe differs (a material retuned, a zone moved) settles its
/// own bed instead of reading another build's. Changes to the engine's code, which no
/// number here shows, still need the file version bumped by hand.
pub fn recipe(size: BedSize) -> Vec<u8> {
    #[derive(Serialize)]
    struct Recipe {
        grain: Material,
        pad: Material,
        regolith: Material,
        grain_radius: f64,
        dims: (f64, f64, usize),
        zones: Option<(Vec<[f64; 3]>, f64)>,
        raised: Option<[f64; 2]>,
        settle_s: f64,
        pour_damping: f64,
        impact_speed: f64,
        pad_half_height: f64,
        start_clearance: f64,
        settings: WorldSettings,
        snapshot: u32,
    }
    let grain = size.grain_material();
    let r = Recipe {
        pad: pad_material(grain.clone()),
        grain,
        regolith: regolith(),
        grain_radius: GRAIN_RADIUS,
        dims: size.dims(),
        zones: size.graded().map(|(z, depth)| {
            (
                z.iter().map(|z| [z.radius, z.rho, z.depth]).collect(),
                depth,
            )
        }),
        raised: size.raised().map(|r| [r.radius, r.height]),
        settle_s: size.settle_s(),
        pour_damping: POUR_DAMPING,
        impact_speed: IMPACT_SPEED,
        pad_half_height: PAD_HALF_HEIGHT,
        start_clearance: START_CLEARANCE,
        settings: WorldSettings::default(),
        snapshot: crate::world::SNAPSHOT_VERSION,
    };
    postcard::to_allocvec(&r).expect("recipe serializes")
}

/// Viscous damping of the pour's settling, 1/s (grains fall through it at g / c at most).
const POUR_DAMPING: f64 = 8.0;

/// Speed above which a grain of a bed counts as still moving, m/s.
pub const BED_MOVING_SPEED: f64 = 0.01;

/// Whether a grain moving with `v` (m/s) counts as still moving.
pub fn is_moving(v: V3) -> bool {
    norm2(v) > BED_MOVING_SPEED * BED_MOVING_SPEED
}

/// How a settling ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Settled {
    /// Simulated time it ran, s.
    pub t: f64,
    /// Speed of the fastest grain at the end, m/s.
    pub fastest: f64,
    /// Whether the fastest grain fell below the tolerance (else `t_max` ran out).
    pub converged: bool,
}

/// Speed of the fastest particle of `w`, m/s.
fn fastest_grain(w: &World) -> f64 {
    w.particles()
        .vel
        .iter()
        .fold(0.0f64, |m, v| m.max(norm2(*v)))
        .sqrt()
}

/// Steps until the fastest grain is slower than `v_tol` (m/s), or `t_max` (s) has passed.
pub(crate) fn settle(w: &mut World, t_max: f64, v_tol: f64) -> Settled {
    let chunk = ((0.01 / w.dt()).ceil() as u64).max(1);
    let mut t = 0.0;
    let start = std::time::Instant::now();
    let mut said = 0.0;
    while t < t_max {
        w.step_n(chunk);
        t += chunk as f64 * w.dt();
        let vmax = fastest_grain(w);
        if vmax < v_tol && t > 0.05 {
            return Settled {
                t,
                fastest: vmax,
                converged: true,
            };
        }
        // Large beds settle for minutes: say how far it has got, every 5 s of wall time
        // (an FMU hands these lines to the importer's logger as they come).
        let wall = start.elapsed().as_secs_f64();
        if wall > said + 5.0 {
            said = wall;
            log::info!(
                "settling a bed of {} grains: {:.0}% of the longest settle ({t:.2} of at most \
                 {t_max} s simulated), fastest grain {vmax:.3} m/s (settled below {v_tol}), \
                 {wall:.0} s so far",
                w.particles().len(),
                100.0 * t / t_max,
            );
        }
    }
    Settled {
        t,
        fastest: fastest_grain(w),
        converged: false,
    }
}

/// Where the engine frame goes in the world: returns `frame_pos` such that the highest point
/// a vertically descending pad of radius `pad_r` would meet first lies at the world origin,
/// with the pad's axis over the container's axis.
pub(crate) fn place_terrain(ps: &ParticleSet, frame_rot: &UnitQuaternion<f64>, pad_r: f64) -> V3 {
    let top_e = ps
        .pos
        .iter()
        .zip(&ps.radius)
        .fold(0.0f64, |m, (x, r)| m.max(x[2] + r));
    let axis = rotate(frame_rot, [0.0, 0.0, top_e]);
    let mut h = f64::NEG_INFINITY;
    for (x, &r) in ps.pos.iter().zip(&ps.radius) {
        let xw = rotate(frame_rot, *x);
        let rho = ((xw[0] - axis[0]).powi(2) + (xw[1] - axis[1]).powi(2)).sqrt();
        let z = if rho <= pad_r {
            xw[2] + r
        } else if rho < pad_r + r {
            xw[2] + (r * r - (rho - pad_r).powi(2)).sqrt()
        } else {
            continue;
        };
        h = h.max(z);
    }
    [-axis[0], -axis[1], -h]
}

/// The settling time to suggest after a pour that ran out of `tried` s: twice that, and at
/// least twice the `fall` s the top of the pour takes to come down, within the most a scene
/// file may ask for. (Suggesting the fall alone told a sloped bed that ran out of the default
/// 10 s to settle for 7.)
fn longer_settle_s(tried: f64, fall: f64) -> f64 {
    (2.0 * tried)
        .max(2.0 * fall)
        .ceil()
        .min(super::custom_bed::MAX_SETTLE_S)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pour that ran out of time is told to settle longer than it did.
    #[test]
    fn the_settle_suggested_is_longer_than_the_one_tried() {
        assert_eq!(longer_settle_s(10.0, 3.4), 20.0);
        assert_eq!(longer_settle_s(0.06, 3.4), 7.0);
        assert_eq!(
            longer_settle_s(40.0, 3.4),
            crate::scene::custom_bed::MAX_SETTLE_S
        );
    }

    #[test]
    fn tiny_bed_settles_under_the_pad_with_clearance() {
        let (w, spec) = build(&FootpadParams::tiny(3)).unwrap();
        let pad = &w.bodies().bodies[spec.bodies[0].id];
        assert_eq!(pad.force, [0.0; 3], "pad must start out of contact");
        // Lowest face of the pad in the world, then the highest grain under it.
        let face = START_POS[2] - PAD_HALF_HEIGHT;
        assert!((face - START_CLEARANCE).abs() < 1e-12);
        let vmax = fastest_grain(&w);
        assert!(vmax < 0.01, "bed not settled: {vmax} m/s");
        let to_world = |x: V3| add(rotate(&spec.frame_rot, x), spec.frame_pos);
        let highest = w
            .particles()
            .pos
            .iter()
            .zip(&w.particles().radius)
            .filter(|(x, _)| {
                let xw = to_world(**x);
                xw[0].hypot(xw[1]) < 0.03
            })
            .map(|(x, r)| to_world(*x)[2] + r)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(highest.abs() < 1e-9, "highest grain at {highest} m, not 0");
    }

    /// The pour ends damped and at rest; its undamped end must leave it at rest. A new world
    /// for that end (contact histories dropped) left the coarse level's bed with 445 of its
    /// 11,027 grains faster than 1 cm/s: the grains the tangential springs held slipped.
    #[test]
    fn the_undamped_end_keeps_a_settled_bed_at_rest() {
        let p = FootpadParams {
            size: BedSize::CoarseGrainedTiny,
            ..FootpadParams::tiny(1)
        };
        let (w, _) = build(&p).unwrap();
        let vmax = fastest_grain(&w);
        // 2 mm/s is the settling's own tolerance: below it the undamped end stopped early.
        assert!(
            vmax < 2e-3,
            "the bed moves again after its pour: {vmax} m/s"
        );
    }

    #[test]
    fn out_of_range_parameters_are_named() {
        let p = FootpadParams {
            slope_deg: 45.0,
            ..FootpadParams::tiny(1)
        };
        assert!(build(&p).err().unwrap().to_string().contains("slope"));
    }
}
