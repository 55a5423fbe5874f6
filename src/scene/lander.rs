//! The lander spec: plain data saying how a scene's lander is coupled to its world (its
//! bodies, start pose, frames, probes and buffers), which every scene builder fills and the
//! coupling reads.

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use crate::engine::vec3::V3;

/// One rigid body that moves with the lander frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LanderBody {
    /// Body id in the world's body set.
    pub id: usize,
    /// Position of the body's origin in the lander frame, m.
    pub offset_pos: V3,
    /// Orientation of the body in the lander frame (body to lander).
    pub offset_rot: UnitQuaternion<f64>,
}

/// How a scene's lander is coupled to the world: its bodies, its start pose, and where the
/// engine's frame sits in the master's world frame.
///
/// The engine works in the terrain's own frame (floor at z = 0, gravity tilted for a slope);
/// the master's world frame is z up. `frame_rot` and `frame_pos` map engine to world:
/// x_world = frame_rot * x_engine + frame_pos.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LanderSpec {
    /// The lander's bodies (kinematic).
    pub bodies: Vec<LanderBody>,
    /// Start position of the lander frame's origin, world frame, m.
    pub start_pos: V3,
    /// Start orientation of the lander frame, body to world.
    pub start_rot: UnitQuaternion<f64>,
    /// Rotation from the engine frame to the world frame.
    pub frame_rot: UnitQuaternion<f64>,
    /// Position of the engine frame's origin in the world frame, m.
    pub frame_pos: V3,
    /// A point of the undisturbed ground surface, world frame, m (see [`surface_point`]).
    pub surface_point: V3,
    /// Upward unit normal of the undisturbed ground surface, world frame.
    pub surface_normal: V3,
    /// Points of the lander's underside in the lander frame, m: the sinkage is the deepest
    /// of them below the undisturbed surface.
    pub probes: Vec<V3>,
    /// The buffers, one per crushable pad (none in a scene without one; a four-legged
    /// lander has one on each leg).
    pub buffers: Vec<BufferSpec>,
    /// Area the lander's weight bears on, m2 (the footprint: the default mass of a landing
    /// bears on it at a set pressure).
    pub bearing_area: f64,
}

/// What a buffer's stroke is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StrokeFrame {
    /// The tracked layer (the buffer's bottom) rises towards the lander: a buffer under it.
    Lander,
    /// A specimen on a rigid floor crushed by the lander: the stroke is the depth of the
    /// lander's probes below the specimen's top (the spec's surface).
    Ground,
}

/// A particle held rigidly in the lander frame (a buffer's face glued to the lander).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clamped {
    /// Stable particle id.
    pub id: u32,
    /// Position of the particle's centre in the lander frame, m.
    pub offset: V3,
}

/// A bonded-particle buffer under the lander: its top face is glued to the lander (those
/// particles are held [`crate::engine::particles::FIXED`] and moved with the lander frame,
/// and their interaction forces are the lander's), the rest hangs from it by its bonds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BufferSpec {
    /// The glued face.
    pub clamped: Vec<Clamped>,
    /// Stable ids of the particles of the buffer's bottom layer (`Lander`): the stroke is
    /// how far their median has risen along the lander's z axis.
    pub bottom: Vec<u32>,
    /// Median lander-frame z of the bottom layer when uncrushed, m (`Lander`).
    pub bottom_z0: f64,
    /// What the stroke is measured against.
    pub frame: StrokeFrame,
    /// Material id of the buffer's particles: under a lander (`Lander`) they all move with
    /// it until it lands.
    pub material: u16,
    /// Modelled height of the buffer, m (the stroke cannot reach it).
    pub height: f64,
    /// Body id of a footplate under the buffer (a dynamic body): it moves with the lander
    /// until it lands, as the buffer's particles do.
    #[serde(default)]
    pub footplate: Option<usize>,
    /// Which of the lander's probes ([`LanderSpec::probes`]) lie under this buffer: their
    /// depth less this buffer's crush is its bottom's sinkage.
    pub probes: std::ops::Range<usize>,
}

/// The point on the lander's axis of the undisturbed surface, world frame, m, for a lander of
/// horizontal reach `reach` (m: the rim of its footprint, or of its farthest foot) over
/// ground sloped by `slope_deg`. Every scene puts the highest grain a level, descending
/// lander meets first at the world origin; on a slope that grain lies under the up-slope
/// rim, so the surface plane through it passes `reach tan|slope|` below the origin on the
/// axis. (A plane through the origin would stand `reach sin|slope|` above the surface and
/// read that much sinkage at the first touch: 17 mm for the 0.1 m pad on 10 deg.) The
/// analytic scenes use the same plane.
pub fn surface_point(reach: f64, slope_deg: f64) -> V3 {
    [0.0, 0.0, -reach * slope_deg.to_radians().tan().abs()]
}

impl LanderSpec {
    /// Moves the lander frame's origin `h` m up its axis, leaving every body, particle and
    /// probe where it is in the world: the scenes build the origin just above the lowest
    /// point, and a scene whose centre of mass stands higher raises it there, because the
    /// coupling's torque is about the origin and the master's rigid body turns about its
    /// centre of mass.
    pub fn raise_origin(&mut self, h: f64) {
        let down = |v: &mut V3| v[2] -= h;
        for b in &mut self.bodies {
            down(&mut b.offset_pos);
        }
        self.probes.iter_mut().for_each(down);
        for buf in &mut self.buffers {
            buf.clamped.iter_mut().for_each(|c| down(&mut c.offset));
            if buf.frame == StrokeFrame::Lander {
                buf.bottom_z0 -= h;
            }
        }
        let up: V3 = (self.start_rot * nalgebra::Vector3::new(0.0, 0.0, h)).into();
        for (p, u) in self.start_pos.iter_mut().zip(up) {
            *p += u;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::vec3::{add, norm, sub};

    fn world_at(spec: &LanderSpec, v: V3) -> V3 {
        add(
            spec.start_pos,
            (spec.start_rot * nalgebra::Vector3::from(v)).into(),
        )
    }

    /// Raising the origin moves nothing in the world: every body, glued particle and probe
    /// starts where it did, on a tilted start pose too; the origin moves `h` up the axis.
    #[test]
    fn raising_the_origin_leaves_the_lander_where_it_is() {
        let rot = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let spec = LanderSpec {
            bodies: vec![LanderBody {
                id: 0,
                offset_pos: [0.01, 0.02, -0.01],
                offset_rot: UnitQuaternion::identity(),
            }],
            start_pos: [0.1, 0.2, 0.3],
            start_rot: rot,
            frame_rot: UnitQuaternion::identity(),
            frame_pos: [0.0; 3],
            surface_point: [0.0; 3],
            surface_normal: [0.0, 0.0, 1.0],
            probes: vec![[0.0, 0.0, -0.01], [0.1, 0.0, -0.01]],
            buffers: vec![BufferSpec {
                clamped: vec![Clamped {
                    id: 7,
                    offset: [0.03, -0.01, 0.02],
                }],
                bottom: vec![1, 2],
                bottom_z0: -0.009,
                frame: StrokeFrame::Lander,
                material: 1,
                height: 0.06,
                footplate: None,
                probes: 0..2,
            }],
            bearing_area: 0.0314,
        };
        let h = 0.2721;
        let mut up = spec.clone();
        up.raise_origin(h);
        let same = |a: V3, b: V3| norm(sub(world_at(&spec, a), world_at(&up, b))) < 1e-15;
        assert!(same(spec.bodies[0].offset_pos, up.bodies[0].offset_pos));
        for (a, b) in spec.probes.iter().zip(&up.probes) {
            assert!(same(*a, *b));
        }
        let (c0, c1) = (&spec.buffers[0].clamped[0], &up.buffers[0].clamped[0]);
        assert!(same(c0.offset, c1.offset));
        // The bottom layer's rest height is read along the axis from the origin.
        assert!((spec.buffers[0].bottom_z0 - up.buffers[0].bottom_z0 - h).abs() < 1e-15);
        let axis: V3 = (rot * nalgebra::Vector3::z()).into();
        let moved = sub(up.start_pos, spec.start_pos);
        assert!(norm(sub(moved, [axis[0] * h, axis[1] * h, axis[2] * h])) < 1e-15);
    }
}
