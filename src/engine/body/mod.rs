//! Rigid bodies: primitive shapes and triangle meshes, moved from outside or integrated.

mod mesh;
mod shape;

pub use mesh::{MeshHit, TriMesh};
pub use shape::{Shape, SurfacePoint};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::vec3::*;
use super::EngineError;

/// How a body moves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Motion {
    /// Pose and twist set from outside; the engine advances it with its twist each step.
    Kinematic,
    /// Integrated by the engine from the contact forces, gravity and an external load.
    Dynamic {
        /// Mass, kg.
        mass: f64,
        /// Principal moments of inertia in the body frame, kg m2.
        inertia: V3,
    },
}

/// A rigid body. Force and torque are those the particles put on it, torque about `pos`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Body {
    /// Name, for messages and outputs.
    pub name: String,
    /// Geometry in the body frame.
    pub shape: Shape,
    /// Material id.
    pub material: u16,
    /// Motion model.
    pub motion: Motion,
    /// Position of the body frame's origin (its reference point), m.
    pub pos: V3,
    /// Orientation, body to world.
    pub rot: UnitQuaternion<f64>,
    /// Velocity of the origin, m/s.
    pub vel: V3,
    /// Angular velocity, world frame, rad/s.
    pub omega: V3,
    /// External force on a dynamic body (besides gravity), N.
    pub ext_force: V3,
    /// Force from the particles at the last evaluation, N.
    pub force: V3,
    /// Torque from the particles about `pos` at the last evaluation, N m.
    pub torque: V3,
    /// Impulse of the particle force since the last [`Body::take_impulse`], N s.
    pub impulse: V3,
    /// Angular impulse about the origin since the last [`Body::take_impulse`], N m s.
    /// Accumulated as torque about the moving origin times dt.
    pub angular_impulse: V3,
    #[serde(skip)]
    pub(crate) frame: Frame,
}

/// The body's rotation matrix, refreshed once a step so the hot loop avoids quaternions.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Frame {
    pub r: [[f64; 3]; 3],
}

impl Frame {
    pub(crate) fn of(rot: &UnitQuaternion<f64>) -> Self {
        let m: Matrix3<f64> = rot.to_rotation_matrix().into_inner();
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = m[(i, j)];
            }
        }
        Self { r }
    }
    /// World vector to body frame (R^T v).
    #[inline(always)]
    pub(crate) fn inv_rotate(&self, v: V3) -> V3 {
        let r = &self.r;
        [
            r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
            r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
            r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
        ]
    }
    /// Body-frame vector to world (R v).
    #[inline(always)]
    pub(crate) fn rotate(&self, v: V3) -> V3 {
        let r = &self.r;
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ]
    }
}

impl Body {
    /// A kinematic body at rest at `pos` with the identity orientation.
    pub fn kinematic(name: &str, shape: Shape, material: u16, pos: V3) -> Self {
        let rot = UnitQuaternion::identity();
        Self {
            name: name.into(),
            shape,
            material,
            motion: Motion::Kinematic,
            pos,
            rot,
            vel: [0.0; 3],
            omega: [0.0; 3],
            ext_force: [0.0; 3],
            force: [0.0; 3],
            torque: [0.0; 3],
            impulse: [0.0; 3],
            angular_impulse: [0.0; 3],
            frame: Frame::of(&rot),
        }
    }

    /// A dynamic body with mass (kg) and principal inertia (kg m2).
    pub fn dynamic(
        name: &str,
        shape: Shape,
        material: u16,
        pos: V3,
        mass: f64,
        inertia: V3,
    ) -> Result<Self, EngineError> {
        if !(mass.is_finite() && mass > 0.0) || inertia.iter().any(|&i| !(i.is_finite() && i > 0.0))
        {
            return Err(EngineError::InvalidParameter(format!(
                "body '{name}': mass and inertia must be positive and finite"
            )));
        }
        let mut b = Self::kinematic(name, shape, material, pos);
        b.motion = Motion::Dynamic { mass, inertia };
        Ok(b)
    }

    /// Sets the orientation (body to world).
    pub fn with_rotation(mut self, rot: UnitQuaternion<f64>) -> Self {
        self.set_pose(self.pos, rot);
        self
    }

    /// Places the body; refreshes its cached frame.
    pub fn set_pose(&mut self, pos: V3, rot: UnitQuaternion<f64>) {
        self.pos = pos;
        self.rot = rot;
        self.frame = Frame::of(&rot);
    }

    /// Velocity of the body's material point at world position `x`, m/s.
    #[inline(always)]
    pub fn point_velocity(&self, x: V3) -> V3 {
        add(self.vel, cross(self.omega, sub(x, self.pos)))
    }

    /// Returns and clears the accumulated impulse and angular impulse.
    pub fn take_impulse(&mut self) -> (V3, V3) {
        let out = (self.impulse, self.angular_impulse);
        self.impulse = [0.0; 3];
        self.angular_impulse = [0.0; 3];
        out
    }

    /// Mass, or infinity for a kinematic body.
    pub fn mass(&self) -> f64 {
        match self.motion {
            Motion::Kinematic => f64::INFINITY,
            Motion::Dynamic { mass, .. } => mass,
        }
    }

    /// Advances the pose by the current twist over `dt` (the drift of the integrator).
    pub(crate) fn drift(&mut self, dt: f64) {
        self.pos = add(self.pos, scale(self.vel, dt));
        let w = Vector3::from(self.omega);
        let rot = UnitQuaternion::from_scaled_axis(w * dt) * self.rot;
        self.rot = UnitQuaternion::new_normalize(rot.into_inner());
        self.frame = Frame::of(&self.rot);
    }

    /// Half a velocity kick for a dynamic body from its force and torque (world frame).
    pub(crate) fn kick(&mut self, gravity: V3, half_dt: f64) {
        let Motion::Dynamic { mass, inertia } = self.motion else {
            return;
        };
        let f = add(add(self.force, self.ext_force), scale(gravity, mass));
        self.vel = add(self.vel, scale(f, half_dt / mass));
        // Angular momentum in the body frame: L = I w_b; dL/dt = T_b - w_b x L.
        let wb = self.frame.inv_rotate(self.omega);
        let tb = self.frame.inv_rotate(self.torque);
        let l = [inertia[0] * wb[0], inertia[1] * wb[1], inertia[2] * wb[2]];
        let dl = sub(tb, cross(wb, l));
        let l = add(l, scale(dl, half_dt));
        let wb = [l[0] / inertia[0], l[1] / inertia[1], l[2] / inertia[2]];
        self.omega = self.frame.rotate(wb);
    }

    /// Kinetic energy of a dynamic body, J (0 for kinematic ones).
    pub fn kinetic_energy(&self) -> f64 {
        let Motion::Dynamic { mass, inertia } = self.motion else {
            return 0.0;
        };
        let wb = self.frame.inv_rotate(self.omega);
        0.5 * mass * norm2(self.vel)
            + 0.5
                * (inertia[0] * wb[0] * wb[0]
                    + inertia[1] * wb[1] * wb[1]
                    + inertia[2] * wb[2] * wb[2])
    }

    pub(crate) fn refresh_frame(&mut self) {
        self.frame = Frame::of(&self.rot);
    }
}

/// All bodies of a world.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct BodySet {
    /// The bodies, in insertion order; a body's index is its id.
    pub bodies: Vec<Body>,
}

impl BodySet {
    /// Adds a body and returns its id.
    pub fn add(&mut self, b: Body) -> Result<usize, EngineError> {
        b.shape.validate(&b.name)?;
        if !finite(b.pos) || !finite(b.vel) || !finite(b.omega) {
            return Err(EngineError::NonFinite(format!(
                "body '{}' has a non-finite pose or twist",
                b.name
            )));
        }
        if self.bodies.len() >= u16::MAX as usize {
            return Err(EngineError::InvalidParameter("too many bodies".into()));
        }
        self.bodies.push(b);
        Ok(self.bodies.len() - 1)
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// True when there is no body.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Looks a body up by name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
}
