//! The four-leg-lander scenes: a lander on four footpads, each over its own patch of
//! settled regolith, the pads rigid or each with a crushable buffer under it (a scene file
//! with `[legs]` and a `[buffer]`: every leg gets a copy of the buffer, hung under its pad
//! as the cobweb lander's is under its plate, [`super::cobweb_lander::mount`]).
//!
//! The feet sit at the corners of a square, `[legs] half_span_m` from the axis along x and
//! y in the lander frame (0.12 m in the built-in scene), each a pad of the bed's size (the
//! built-in's tiny bed: 0.03 m radius, a few hundred grains in a 0.045 m container) over a
//! copy of that settled bed: a rigid ground between the feet would only cost grains that nothing touches. The beds lie on the
//! one tilted terrain plane, each under its foot when the lander stands level over the
//! origin, so on a slope the downhill feet reach the ground later than the uphill ones.
//! The copies are let settle together for a moment (their contact histories start afresh).
//!
//! As in every scene the lander frame's origin lies [`PAD_HALF_HEIGHT`] above the lowest
//! point (the pads' faces, or the buffers' bottoms), on the axis, and [`START_POS`] leaves
//! [`super::footpad::START_CLEARANCE`] between the first foot to land and the highest grain
//! under it.

use nalgebra::{UnitQuaternion, Vector3};

use super::bed::{BedSize, FootpadParams};
use super::bed_cache;
use super::cobweb_lander::{self, Foot};
use super::footpad::{self, PAD_HALF_HEIGHT, START_POS};
use super::lander::{self, LanderBody, LanderSpec};
use super::spec::Buffer;
use crate::engine::body::{Body, BodySet, Shape};
use crate::engine::bond::BondSet;
use crate::engine::particles::ParticleSet;
use crate::engine::vec3::*;
use crate::engine::EngineError;
use crate::world::{World, WorldSettings};

fn rotate(q: &UnitQuaternion<f64>, v: V3) -> V3 {
    (q * Vector3::from(v)).into()
}

/// The feet's axes in the lander frame (x, y), `half_span` from the axis along x and y.
pub fn feet(half_span: f64) -> [[f64; 2]; 4] {
    let a = half_span;
    [[a, a], [-a, a], [-a, -a], [a, -a]]
}

/// Refuses feet whose copies of bed `size` would overlap (each foot's bed is centred under
/// it, so the span must exceed the container's radius).
pub fn check_span(size: BedSize, half_span: f64) -> Result<(), String> {
    let wall = size.container_radius();
    if half_span.is_finite() && half_span > wall {
        return Ok(());
    }
    Err(format!(
        "legs.half_span_m {half_span} m puts the feet's beds ('{}', {wall} m in radius) into \
         each other: it must exceed {wall} m",
        size.name()
    ))
}

/// Builds the scene for `p`: every foot, `half_span` (m) from the axis along x and y, stands
/// on a copy of the bed `p` names (each foot the bed's pad), with a copy of `buffer` under
/// it if one is given ([`cobweb_lander::mount`]).
pub fn build(
    p: &FootpadParams,
    beds: bed_cache::BedFolders,
    half_span: f64,
    buffer: Option<&Buffer>,
) -> Result<(World, LanderSpec), EngineError> {
    check_span(p.size, half_span).map_err(EngineError::InvalidParameter)?;
    let pad_radius = p.size.pad_radius();
    let (w0, spec0) = bed_cache::cached_in(p, beds)?;
    let frame_rot = spec0.frame_rot;
    let cos = p.slope_deg.to_radians().cos();
    // Where each bed's axis goes in the engine (terrain) frame: the point of the terrain
    // plane under its foot when the lander stands level over the origin.
    let centres: Vec<V3> = feet(half_span)
        .iter()
        .map(|f| [f[0] / cos, f[1], 0.0])
        .collect();
    let src = w0.particles();
    let mut ps = ParticleSet::new();
    for c in &centres {
        for i in 0..src.len() {
            let k = ps.add(
                add(src.pos[i], *c),
                [0.0; 3],
                src.radius[i],
                1.0,
                src.material[i],
            )?;
            ps.mass[k] = src.mass[i];
            ps.inertia[k] = src.inertia[i];
        }
    }
    let b0 = &w0.bodies().bodies;
    let container = b0
        .iter()
        .find(|b| b.name == "container")
        .ok_or_else(|| EngineError::InvalidParameter("the bed has no container".into()))?;
    let pad0 = &b0[spec0.bodies[0].id];
    let mut bodies = BodySet::default();
    bodies.add(Body::kinematic(
        "floor",
        Shape::Plane,
        container.material,
        [0.0; 3],
    ))?;
    for (k, c) in centres.iter().enumerate() {
        let mut b = container.clone();
        b.name = format!("container-{k}");
        b.pos = add(container.pos, *c);
        bodies.add(b)?;
    }
    // Feet parked out of reach while the copies settle.
    let mut pads = Vec::new();
    for k in 0..4 {
        let mut b = pad0.clone();
        b.name = format!("footpad-{k}");
        b.pos = add(centres[k], [0.0, 0.0, 1.0]);
        pads.push(bodies.add(b)?);
    }
    let settings = WorldSettings {
        gravity: w0.world_settings().gravity,
        max_impact_speed: footpad::IMPACT_SPEED,
        ledger: true,
        ..Default::default()
    };
    let mut w = World::new(w0.materials().clone(), ps, BondSet::new(), bodies, settings)?;
    let _ = footpad::settle(&mut w, 0.2, 2e-3);

    // The terrain goes where the highest grain under any foot is at z = 0 (world).
    let mut h = f64::NEG_INFINITY;
    let ps = w.particles();
    for f in feet(half_span) {
        for (x, &r) in ps.pos.iter().zip(&ps.radius) {
            let xw = rotate(&frame_rot, *x);
            let rho = (xw[0] - f[0]).hypot(xw[1] - f[1]);
            let z = if rho <= pad_radius {
                xw[2] + r
            } else if rho < pad_radius + r {
                xw[2] + (r * r - (rho - pad_radius).powi(2)).sqrt()
            } else {
                continue;
            };
            h = h.max(z);
        }
    }
    let frame_pos = [0.0, 0.0, -h];
    let start_rot = UnitQuaternion::identity();
    let to_engine = |xw: V3| rotate(&frame_rot.inverse(), sub(xw, frame_pos));
    let mut lander = Vec::new();
    let mut probes = Vec::new();
    for (k, f) in feet(half_span).iter().enumerate() {
        let offset = [f[0], f[1], 0.0];
        w.bodies_mut().bodies[pads[k]].set_pose(
            to_engine(add(START_POS, offset)),
            frame_rot.inverse() * start_rot,
        );
        lander.push(LanderBody {
            id: pads[k],
            offset_pos: offset,
            offset_rot: UnitQuaternion::identity(),
        });
        probes.push([f[0], f[1], -PAD_HALF_HEIGHT]);
        for j in 0..16 {
            let phi = j as f64 * std::f64::consts::TAU / 16.0;
            probes.push([
                f[0] + pad_radius * phi.cos(),
                f[1] + pad_radius * phi.sin(),
                -PAD_HALF_HEIGHT,
            ]);
        }
    }
    w.prime();
    let mut spec = LanderSpec {
        bodies: lander,
        start_pos: START_POS,
        start_rot,
        frame_rot,
        frame_pos,
        surface_point: lander::surface_point(half_span + pad_radius, p.slope_deg),
        surface_normal: rotate(&frame_rot, [0.0, 0.0, 1.0]),
        probes,
        buffers: Vec::new(),
        bearing_area: 4.0 * std::f64::consts::PI * pad_radius * pad_radius,
    };
    if let Some(b) = buffer {
        let feet: Vec<Foot> = feet(half_span)
            .into_iter()
            .enumerate()
            .map(|(plate, at)| Foot { plate, at })
            .collect();
        cobweb_lander::mount(&mut w, &mut spec, pad_radius, b, &feet)?;
    }
    Ok((w, spec))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HALF_SPAN: f64 = 0.12;

    #[test]
    fn feet_whose_beds_overlap_are_refused() {
        let e = build(&FootpadParams::tiny(1), Default::default(), 0.04, None)
            .err()
            .expect("refused");
        assert!(e.to_string().contains("legs.half_span_m 0.04"), "{e}");
    }

    #[test]
    fn four_feet_start_clear_and_the_first_one_just_so() {
        for slope in [0.0, 10.0] {
            let p = FootpadParams {
                slope_deg: slope,
                ..FootpadParams::tiny(1)
            };
            let (w, spec) = build(&p, Default::default(), HALF_SPAN, None).unwrap();
            let pad_radius = p.size.pad_radius();
            assert_eq!(spec.bodies.len(), 4);
            let to_world = |x: V3| add(rotate(&spec.frame_rot, x), spec.frame_pos);
            let ps = w.particles();
            // The highest grain under each foot, world frame; the highest of them is at 0.
            let mut tops = Vec::new();
            for f in feet(HALF_SPAN) {
                let top = (0..ps.len())
                    .map(|i| (to_world(ps.pos[i]), ps.radius[i]))
                    .filter(|(x, _)| (x[0] - f[0]).hypot(x[1] - f[1]) < pad_radius)
                    .map(|(x, r)| x[2] + r)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(top.is_finite(), "no bed under the foot at {f:?}");
                tops.push(top);
            }
            let highest = tops.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            assert!(highest <= 1e-9 && highest > -2e-3, "{tops:?}");
            if slope > 0.0 {
                // Uphill (+x for a terrain tilted about y? whichever) feet stand higher.
                let dx = (tops[0] - tops[1]).abs();
                let expect = 2.0 * HALF_SPAN * slope.to_radians().tan();
                assert!((dx - expect).abs() < 0.01, "{tops:?} vs {expect}");
            }
            for b in &spec.bodies {
                assert_eq!(
                    w.bodies().bodies[b.id].force,
                    [0.0; 3],
                    "starts out of contact"
                );
            }
        }
    }
}
