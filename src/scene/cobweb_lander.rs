//! The buffered-lander builder of the cobweb-lander scenes (and of any scene file with a
//! `[bed]` and a `[buffer]`): a honeycomb buffer glued under the lander's bottom plate,
//! over a settled regolith bed.
//!
//! # What it holds
//! - The bed of the footpad scene of the same size, seed, slope and gravity (settled once
//!   and cached, [`footpad::cached`]); its rigid pad becomes the lander's bottom plate.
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

use super::core::Core;
use super::file::{Buffer, Housing};
use super::footpad::{
    self, BufferSpec, Clamped, FootpadParams, LanderSpec, StrokeFrame, PAD_HALF_HEIGHT,
};
use super::honeycomb::{self, FoilMaterial};
use crate::engine::body::{Body, Shape};
use crate::engine::particles::FIXED;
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
    beds: Option<&std::path::Path>,
    buffer: &Buffer,
) -> Result<(World, LanderSpec), EngineError> {
    let (mut world, mut spec) = footpad::cached(p, beds)?;
    let hc = honeycomb::build(&buffer.spec())?;
    let info = &hc.info;
    let r = info.radius;
    let nc = info.columns;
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
    let mut ps = hc.particles.clone();
    let mut offsets = Vec::with_capacity(ps.len());
    for k in 0..ps.len() {
        let x_l = [ps.pos[k][0], ps.pos[k][1], ps.pos[k][2] + z_shift];
        offsets.push(x_l);
        ps.pos[k] = to_engine(x_l);
        if k / nc == top {
            ps.flags[k] |= FIXED;
        }
    }
    // The housing and the rim probes follow the buffer's plan, whatever its shape.
    let die_r = buffer.plan_radius();
    let pad_mat = spec_material(&world, "pad")?;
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
            check_mesh_housing(mesh, &offsets, r, plate_face, &ps.radius).map_err(|e| {
                EngineError::InvalidParameter(format!(
                    "buffer.housing.mesh {}: {e}",
                    file.display()
                ))
            })?;
            (plate_face, Shape::Mesh(mesh.clone()))
        }
    };
    let body_rot = spec.frame_rot.inverse() * start_rot;
    let housing = Body::kinematic("housing", shape, pad_mat, to_engine([0.0, 0.0, housing_z]))
        .with_rotation(body_rot);
    let mut bodies = vec![housing];
    let mut footplate_radius = 0.0;
    if let Some(f) = buffer.footplate {
        // As wide as the lander's plate unless the file says: the bed is placed by its
        // grains under the plate, so nothing lower may reach past it.
        let radius = f.radius.unwrap_or(p.size.pad_radius());
        footplate_radius = radius;
        if f.thickness < r {
            return Err(EngineError::InvalidParameter(format!(
                "buffer.footplate.thickness_m {} m is thinner than the buffer's particles' \
                 radius ({r} m): a particle pressed into it could pass through",
                f.thickness
            )));
        }
        let (m, t) = (f.mass, f.thickness);
        let across = m * (3.0 * radius * radius + t * t) / 12.0;
        let plate = Body::dynamic(
            "footplate",
            Shape::Cylinder {
                radius,
                half_height: 0.5 * t,
                wall: false,
            },
            pad_mat,
            to_engine([0.0, 0.0, -PAD_HALF_HEIGHT + 0.5 * t]),
            m,
            [across, across, 0.5 * m * radius * radius],
        )?
        .with_rotation(body_rot);
        bodies.push(plate);
    }
    let (off, ids) = world.extend(std::slice::from_ref(&hc.material), &ps, &hc.bonds, bodies)?;
    if let Some(f) = buffer.footplate {
        check_footplate_mass(&world, f.mass, footplate_radius, off, pad_mat)?;
    }
    let id_of = |k: usize| world.particles().id[off + k];
    let clamped = (0..nc)
        .map(|c| {
            let k = top * nc + c;
            Clamped {
                id: id_of(k),
                offset: offsets[k],
            }
        })
        .collect();
    let bottom: Vec<u32> = (0..nc).map(id_of).collect();
    // The plate: the footpad, its lower face PLATE_GAP r above the glued layer.
    let plate = &mut spec.bodies[0];
    plate.offset_pos = [0.0, 0.0, plate_face + PAD_HALF_HEIGHT];
    let plate_id = plate.id;
    world.bodies_mut().bodies[plate_id].set_pose(
        to_engine(plate.offset_pos),
        spec.frame_rot.inverse() * start_rot,
    );
    spec.bodies.push(footpad::LanderBody {
        id: ids[0],
        offset_pos: [0.0, 0.0, housing_z],
        offset_rot: UnitQuaternion::identity(),
    });
    spec.start_pos = start_pos;
    spec.start_rot = start_rot;
    let mut probes = vec![[0.0, 0.0, -reach]];
    for k in 0..32 {
        let phi = k as f64 * std::f64::consts::TAU / 32.0;
        probes.push([die_r * phi.cos(), die_r * phi.sin(), -reach]);
    }
    spec.probes = probes;
    spec.buffer = Some(BufferSpec {
        clamped,
        bottom,
        bottom_z0: r + z_shift,
        frame: StrokeFrame::Lander,
        material: world
            .materials()
            .id(&hc.material.name)
            .expect("the buffer's material was just added"),
        height: info.height,
        footplate: buffer.footplate.map(|_| ids[1]),
    });
    world.prime();
    Ok((world, spec))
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
            None,
            crate::scene::catalog::scene("cobweb-lander-tiny")
                .unwrap()
                .buffer
                .as_ref()
                .unwrap(),
        )
        .unwrap();
        let buf = spec.buffer.as_ref().unwrap();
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
