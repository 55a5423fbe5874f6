//! The buffered-lander builder of the cobweb-lander scenes (and of any scene file with a
//! `[bed]` and a `[buffer]`): a honeycomb buffer glued under the lander's bottom plate,
//! over a settled regolith bed.
//!
//! # What it holds
//! - The bed of the footpad scene of the same size, seed, slope and gravity (settled once
//!   and cached, [`bed_cache::cached`]); its rigid pad becomes the lander's bottom plate.
//! - The scene's buffer ([`Buffer`]). The built-in scenes' (`scenes/cobweb-lander*.toml`):
//!   a cobweb (8 spokes, 3 rings, 15 mm strands, 0.1 m radius; 6 spokes and one ring in the
//!   tiny scene) stamped from a 3/8-.002 core, 30 mm tall, one particle per cell side. 3/8-.002 has the t/D of 3/16-.001, so by Wierzbicki's (t/D)^(5/3) law the
//!   same plateau (1.47 MPa measured, physics.md section 1) with a quarter of the cells.
//! - The buffer's top layer is glued to the plate ([`BufferSpec::clamped`]); a housing wall
//!   round its upper half moves with the lander and keeps the crushed foil in.
//!
//! # The lander frame
//! As in every built-in scene, the origin lies on the lander's axis [`PAD_HALF_HEIGHT`]
//! above its lowest point (here the buffer's bottom face), z up the axis, so that one
//! start pose, [`footpad::START_POS`], puts the lowest point [`footpad::START_CLEARANCE`] above the
//! highest grain under the footprint in every scene. The plate's lower face is
//! `height + 0.1 r - PAD_HALF_HEIGHT` above the origin.
//!
//! # Time scaling of the foil (a documented approximation)
//! Real foil's bonds need a DEM step near 1e-7 s (`0.2 r sqrt(2 rho / E)`), a hundred times
//! the regolith's, and a landing of 30 ms would take hours. The buffer's foil therefore has
//! its Young's modulus divided by [`TIME_SCALE`] and its density multiplied by it, which
//! lengthens the step by that factor while keeping the bond strengths (which set the crush
//! stresses) and the wave speed far above the impact speed (5100 / 25 = 204 m/s against
//! 3.6 m/s). The cost: a 25x softer elastic rise before the peak, and a buffer 25x
//! heavier than its foil (about 0.4 kg against the lander's 78 kg). `touchdown compress
//! --buffer cobweb` with this material measures what the buffer does.

use nalgebra::{UnitQuaternion, Vector3};

use super::bed::FootpadParams;
use super::bed_cache;
use super::core::Core;
use super::footpad::{self, PAD_HALF_HEIGHT};
use super::honeycomb::{self, FoilMaterial};
use super::lander::{BufferSpec, Clamped, LanderBody, LanderSpec, StrokeFrame};
use super::spec::{Buffer, Housing};
use crate::engine::body::{Body, Shape};
use crate::engine::bond::BondSet;
use crate::engine::particles::{ParticleSet, FIXED};
use crate::engine::vec3::*;
use crate::engine::EngineError;
use crate::world::World;

/// Factor by which the buffer foil's modulus is lowered and its density raised.
pub const TIME_SCALE: f64 = 25.0;
/// Buffer height of the built-in scene (`scenes/cobweb-lander.toml`), m: the crush law's.
pub const BUFFER_HEIGHT: f64 = 0.03;
/// Gap between the plate's face and the top of the glued layer, as a fraction of r.
const PLATE_GAP: f64 = 0.1;

/// The buffer's foil: 5052 with the strength scale `touchdown calibrate` found at two
/// particles per side (0.894 of 240 / 138.6 MPa), time-scaled by [`TIME_SCALE`].
pub fn lander_foil() -> FoilMaterial {
    let base = FoilMaterial::al5052();
    let k = 0.894;
    FoilMaterial {
        name: "al5052-lander".into(),
        young: base.young / TIME_SCALE,
        density: base.density * TIME_SCALE,
        tensile_strength: k * base.tensile_strength,
        shear_strength: k * base.shear_strength,
        ..base
    }
}

/// The buffer's core: 3/8 in cells of 0.002 in foil.
pub fn lander_core() -> Core {
    Core::from_mm(9.525, 0.0508).expect("valid core")
}

fn rotate(q: &UnitQuaternion<f64>, v: V3) -> V3 {
    (q * Vector3::from(v)).into()
}

/// Builds the scene: the cached bed, `buffer` placed above it, ready to land.
pub fn build(
    p: &FootpadParams,
    beds: bed_cache::BedFolders,
    buffer: &Buffer,
) -> Result<(World, LanderSpec), EngineError> {
    let (mut world, mut spec) = bed_cache::cached_in(p, beds)?;
    let foot = Foot {
        plate: 0,
        at: [0.0, 0.0],
    };
    mount(&mut world, &mut spec, p.size.pad_radius(), buffer, &[foot])?;
    Ok((world, spec))
}

/// Where a buffer hangs: under the lander's rigid pad `spec.bodies[plate]` (a pad of the
/// bed's radius, which becomes the buffer's plate), whose axis is at `at` (lander-frame
/// x, y, m).
#[derive(Clone, Copy, Debug)]
pub struct Foot {
    /// Index of the pad in the spec's bodies.
    pub plate: usize,
    /// The foot's axis, lander frame, m.
    pub at: [f64; 2],
}

/// Hangs a copy of `buffer` under each of `feet` of the lander `spec` in `world` (built
/// at the start pose, [`footpad::START_POS`]): its top layer glued to the pad, which moves
/// up by the buffer's height to become its plate, a housing round it (and a footplate
/// under it) moving with the lander. The lander's probes become each buffer's centre and
/// rim. `pad_radius` (m) is the pads' radius: a footplate is as wide by default.
pub fn mount(
    world: &mut World,
    spec: &mut LanderSpec,
    pad_radius: f64,
    buffer: &Buffer,
    feet: &[Foot],
) -> Result<(), EngineError> {
    let hc = honeycomb::build(&buffer.spec())?;
    let info = &hc.info;
    let r = info.radius;
    let nc = info.columns;
    let n = hc.particles.len();
    let top = info.layers - 1;
    // A footplate is the lowest point: the buffer rests PLATE_GAP r above it.
    let lift = buffer
        .footplate
        .map_or(0.0, |f| f.thickness + PLATE_GAP * r);
    // Lander-frame z of a honeycomb particle (whose block's bottom face is at z = 0).
    let z_shift = -PAD_HALF_HEIGHT + lift;
    let reach = PAD_HALF_HEIGHT;
    let plate_face = info.height + PLATE_GAP * r - PAD_HALF_HEIGHT + lift;
    let start_pos = footpad::START_POS;
    let start_rot = UnitQuaternion::identity();
    let to_engine = |x_l: V3| {
        let xw = add(start_pos, rotate(&start_rot, x_l));
        rotate(&spec.frame_rot.inverse(), sub(xw, spec.frame_pos))
    };
    // Lander-frame centres of one buffer's particles on the axis.
    let centred: Vec<V3> = hc
        .particles
        .pos
        .iter()
        .map(|x| [x[0], x[1], x[2] + z_shift])
        .collect();
    // The housing and the rim probes follow the buffer's plan, whatever its shape.
    let die_r = buffer.plan_radius();
    let pad_mat = spec_material(world, "pad")?;
    // Where the housing's reference point sits in the lander frame, and its shape.
    let (housing_z, shape) = match &buffer.housing {
        Housing::Wall { radius, height } => {
            let housing_r = radius.unwrap_or(die_r + 1.1 * r);
            if housing_r < die_r + r {
                return Err(EngineError::InvalidParameter(format!(
                    "buffer.housing.radius_m {housing_r} m cuts the buffer: its plan reaches \
                     {die_r} m and its particles {r} m beyond"
                )));
            }
            let housing_h = height.map_or(0.25 * info.height, |h| 0.5 * h);
            let shape = Shape::Cylinder {
                radius: housing_r,
                half_height: housing_h,
                wall: true,
            };
            (plate_face - housing_h, shape)
        }
        Housing::Mesh { file, mesh } => {
            check_mesh_housing(mesh, &centred, r, plate_face, &hc.particles.radius).map_err(
                |e| {
                    EngineError::InvalidParameter(format!(
                        "buffer.housing.mesh {}: {e}",
                        file.display()
                    ))
                },
            )?;
            (plate_face, Shape::Mesh(mesh.clone()))
        }
    };
    let footplate_radius = buffer.footplate.map(|f| f.radius.unwrap_or(pad_radius));
    if let Some(f) = buffer.footplate {
        if f.thickness < r {
            return Err(EngineError::InvalidParameter(format!(
                "buffer.footplate.thickness_m {} m is thinner than the buffer's particles' \
                 radius ({r} m): a particle pressed into it could pass through",
                f.thickness
            )));
        }
    }
    let body_rot = spec.frame_rot.inverse() * start_rot;
    // Every foot's copy, its particles after the previous foot's, its bonds renumbered.
    let mut ps = ParticleSet::new();
    let mut bonds = BondSet::new();
    let mut offsets = Vec::with_capacity(n * feet.len());
    let mut bodies = Vec::new();
    for (k, foot) in feet.iter().enumerate() {
        let [fx, fy] = foot.at;
        let src = &hc.particles;
        for (i, c) in centred.iter().enumerate() {
            let x_l = [c[0] + fx, c[1] + fy, c[2]];
            offsets.push(x_l);
            let j = ps.add(
                to_engine(x_l),
                src.vel[i],
                src.radius[i],
                1.0,
                src.material[i],
            )?;
            ps.mass[j] = src.mass[i];
            ps.inertia[j] = src.inertia[i];
            ps.flags[j] = src.flags[i];
            if i / nc == top {
                ps.flags[j] |= FIXED;
            }
        }
        for b in &hc.bonds.bonds {
            let mut b = *b;
            b.i += (k * n) as u32;
            b.j += (k * n) as u32;
            bonds.bonds.push(b);
        }
        let name = |base: &str| {
            if feet.len() == 1 {
                base.to_string()
            } else {
                format!("{base}-{k}")
            }
        };
        bodies.push(
            Body::kinematic(
                &name("housing"),
                shape.clone(),
                pad_mat,
                to_engine([fx, fy, housing_z]),
            )
            .with_rotation(body_rot),
        );
        if let (Some(f), Some(radius)) = (buffer.footplate, footplate_radius) {
            let (m, t) = (f.mass, f.thickness);
            let across = m * (3.0 * radius * radius + t * t) / 12.0;
            let plate = Body::dynamic(
                &name("footplate"),
                Shape::Cylinder {
                    radius,
                    half_height: 0.5 * t,
                    wall: false,
                },
                pad_mat,
                to_engine([fx, fy, -PAD_HALF_HEIGHT + 0.5 * t]),
                m,
                [across, across, 0.5 * m * radius * radius],
            )?
            .with_rotation(body_rot);
            bodies.push(plate);
        }
    }
    let per_foot = if buffer.footplate.is_some() { 2 } else { 1 };
    let (off, ids) = world.extend(std::slice::from_ref(&hc.material), &ps, &bonds, bodies)?;
    if let (Some(f), Some(radius)) = (buffer.footplate, footplate_radius) {
        check_footplate_mass(world, f.mass, radius, off, pad_mat)?;
    }
    let material = world
        .materials()
        .id(&hc.material.name)
        .expect("the buffer's material was just added");
    let mut probes = Vec::new();
    spec.buffers.clear();
    for (k, foot) in feet.iter().enumerate() {
        let [fx, fy] = foot.at;
        let base = k * n;
        let id_of = |i: usize| world.particles().id[off + base + i];
        let clamped = (0..nc)
            .map(|c| {
                let i = top * nc + c;
                Clamped {
                    id: id_of(i),
                    offset: offsets[base + i],
                }
            })
            .collect();
        let bottom: Vec<u32> = (0..nc).map(id_of).collect();
        // The pad becomes the plate: its lower face PLATE_GAP r above the glued layer.
        let plate = &mut spec.bodies[foot.plate];
        plate.offset_pos = [fx, fy, plate_face + PAD_HALF_HEIGHT];
        let plate_pos = to_engine(plate.offset_pos);
        world.bodies_mut().bodies[plate.id].set_pose(plate_pos, body_rot);
        spec.bodies.push(LanderBody {
            id: ids[k * per_foot],
            offset_pos: [fx, fy, housing_z],
            offset_rot: UnitQuaternion::identity(),
        });
        let first = probes.len();
        probes.push([fx, fy, -reach]);
        for j in 0..32 {
            let phi = j as f64 * std::f64::consts::TAU / 32.0;
            probes.push([fx + die_r * phi.cos(), fy + die_r * phi.sin(), -reach]);
        }
        spec.buffers.push(BufferSpec {
            clamped,
            bottom,
            bottom_z0: r + z_shift,
            frame: StrokeFrame::Lander,
            material,
            height: info.height,
            footplate: buffer.footplate.map(|_| ids[k * per_foot + 1]),
            probes: first..probes.len(),
        });
    }
    spec.start_pos = start_pos;
    spec.start_rot = start_rot;
    spec.probes = probes;
    world.prime();
    Ok(())
}

/// A mesh housing must start clear of the buffer (`offsets`: its particles' lander-frame
/// centres, `radii` theirs) and must not reach below the buffer's lowest point, or it would
/// meet the ground first. `plate_face` is the plate's lower face, the mesh's origin.
fn check_mesh_housing(
    mesh: &crate::engine::body::TriMesh,
    offsets: &[V3],
    r: f64,
    plate_face: f64,
    radii: &[f64],
) -> Result<(), String> {
    let mut hits = Vec::new();
    let cut = offsets
        .iter()
        .zip(radii)
        .filter(|(x, &rk)| {
            mesh.sphere_contacts([x[0], x[1], x[2] - plate_face], rk, &mut hits);
            !hits.is_empty()
        })
        .count();
    if cut > 0 {
        return Err(format!(
            "it cuts through {cut} of the buffer's {} particles at the start: the mesh's origin \
             is the centre of the plate's lower face, z up the axis (is it in mm? give scale = \
             0.001)",
            offsets.len()
        ));
    }
    let lowest = offsets.iter().map(|x| x[2]).fold(f64::INFINITY, f64::min) - r - plate_face;
    let (lo, _) = mesh.aabb();
    if lo[2] < lowest - 1e-9 {
        return Err(format!(
            "it reaches {:.4} m below the plate, past the buffer's bottom ({:.4} m): it would \
             meet the ground first",
            -lo[2], -lowest
        ));
    }
    Ok(())
}

/// The footplate is integrated with the world's step like a particle, but every particle
/// that can rest on it or under it pushes on it at once: its own stability limit is
/// 2 sqrt(M / K), K the summed impact stiffness of a face-full of the lightest of each kind
/// (the buffer's particles above, numbered from `buffer_from`, the finest grains below),
/// and the step must keep the same safety factor to it as the particles' limits do. A
/// lighter plate would ring and feed energy into the books unbounded (seen: 1e15 J).
fn check_footplate_mass(
    w: &World,
    mass: f64,
    radius: f64,
    buffer_from: usize,
    plate_mat: u16,
) -> Result<(), EngineError> {
    use crate::engine::timestep::{impact_stiffness, DEFAULT_SAFETY};
    let ps = w.particles();
    let mats = w.materials();
    let v = w.world_settings().max_impact_speed;
    let area = std::f64::consts::PI * radius * radius;
    // The lightest particle of each side: the buffer's, and the bed's.
    let lightest = |range: std::ops::Range<usize>| {
        range.fold(None::<usize>, |best, i| match best {
            Some(b) if ps.mass[b] <= ps.mass[i] => Some(b),
            _ => Some(i),
        })
    };
    // Summed stiffness for a plate of mass `mp` (the contacts stiffen with the pair's
    // effective mass, which grows with the plate's up to the particle's own).
    let stiffness = |mp: f64| {
        let mut k = 0.0;
        for i in [lightest(buffer_from..ps.len()), lightest(0..buffer_from)]
            .into_iter()
            .flatten()
        {
            let (m, r) = (ps.mass[i], ps.radius[i]);
            let pair = mats.pair(ps.material[i], plate_mat);
            let n = area / (std::f64::consts::PI * r * r);
            let m_eff = if mp.is_finite() { m * mp / (m + mp) } else { m };
            k += n * impact_stiffness(pair, m_eff, r, v);
        }
        k
    };
    let limit = 2.0 * (mass / stiffness(mass)).sqrt();
    let dt = w.dt();
    if dt > DEFAULT_SAFETY * limit {
        // Enough whatever the plate's mass does to the contacts' stiffness.
        let need = stiffness(f64::INFINITY) * (dt / (2.0 * DEFAULT_SAFETY)).powi(2);
        return Err(EngineError::InvalidParameter(format!(
            "buffer.footplate.mass_kg {mass} kg is too light for the DEM step {dt:.3e} s: the \
             particles that can touch it make its stability limit {limit:.3e} s, and the step \
             must be at most {DEFAULT_SAFETY} of that; give at least {need:.3e} kg"
        )));
    }
    Ok(())
}

fn spec_material(w: &World, name: &str) -> Result<u16, EngineError> {
    w.materials()
        .id(name)
        .ok_or_else(|| EngineError::InvalidParameter(format!("scene has no material '{name}'")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiny_buffer_hangs_clear_of_the_bed() {
        let (w, spec) = build(
            &FootpadParams::tiny(2),
            Default::default(),
            crate::scene::catalog::scene("cobweb-lander-tiny")
                .unwrap()
                .buffer
                .as_ref()
                .unwrap(),
        )
        .unwrap();
        let buf = &spec.buffers[0];
        assert!(!buf.clamped.is_empty() && !buf.bottom.is_empty());
        // Lowest buffer point at the start pose, world frame: START_CLEARANCE above the
        // highest grain under the web (which the bed placement puts at z = 0).
        let to_world = |x: V3| add(rotate(&spec.frame_rot, x), spec.frame_pos);
        let ps = w.particles();
        let foil = w.materials().id("al5052-lander").unwrap();
        let lowest = (0..ps.len())
            .filter(|&i| ps.material[i] == foil)
            .map(|i| to_world(ps.pos[i])[2] - ps.radius[i])
            .fold(f64::INFINITY, f64::min);
        assert!(
            (lowest - footpad::START_CLEARANCE).abs() < 1e-9,
            "lowest buffer point at {lowest} m"
        );
        assert!(lowest > 0.0 && lowest < 1e-3);
        for b in &spec.bodies {
            assert_eq!(
                w.bodies().bodies[b.id].force,
                [0.0; 3],
                "starts out of contact"
            );
        }
    }
}
