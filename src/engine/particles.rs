//! The particles: spheres stored as a structure of arrays.

use serde::{Deserialize, Serialize};

use super::vec3::V3;
use super::EngineError;

/// Particle flag: held in place (velocity and spin kept as set, never integrated).
pub const FIXED: u8 = 1;
/// Particle flag: may be put to sleep when it has been still for a while (loose grains of a
/// bed; bonded or fixed particles never are). Sleeping is on only where the world's
/// [`crate::engine::pipeline::Sleep`] settings are set.
pub const SLEEPY: u8 = 2;
/// Particle flag: asleep. At rest (velocity and spin exactly zero), not integrated, and its
/// contacts with other sleeping particles are not evaluated (their forces and energy stay as
/// they were when both fell asleep).
pub const ASLEEP: u8 = 4;
/// Particle flag: asleep, and a moving neighbour or body has asked it to wake at the next
/// step.
pub const WAKE: u8 = 8;
/// Particle flag: a loose grain whose contacts with other such grains and with bodies are
/// slow ones under two-rate stepping (`engine::pipeline::TwoRate`); set only while it is on.
pub const SLOW: u8 = 16;

/// Spheres, one entry per array index. Indices change when the engine re-sorts
/// particles for locality; `id` does not.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ParticleSet {
    /// Stable identity, assigned at insertion.
    pub id: Vec<u32>,
    /// Centre position, m.
    pub pos: Vec<V3>,
    /// Velocity, m/s.
    pub vel: Vec<V3>,
    /// Angular velocity, rad/s.
    pub omega: Vec<V3>,
    /// Force at the last evaluation, N.
    pub force: Vec<V3>,
    /// Torque at the last evaluation, N m.
    pub torque: Vec<V3>,
    /// Constant external force applied by the user (a load), N.
    pub ext_force: Vec<V3>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Moment of inertia of the solid sphere, 2/5 m r^2, kg m2.
    pub inertia: Vec<f64>,
    /// Material id in the world's material table.
    pub material: Vec<u16>,
    /// Bit flags, see [`FIXED`], [`SLEEPY`], [`ASLEEP`], [`WAKE`].
    pub flags: Vec<u8>,
    /// Steps in a row a [`SLEEPY`] particle has been still (below the sleep speed).
    pub quiet: Vec<u16>,
    next_id: u32,
}

impl ParticleSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adds a sphere of radius `r` (m) and density `density` (kg/m3) at `pos`; returns its index.
    pub fn add(
        &mut self,
        pos: V3,
        vel: V3,
        r: f64,
        density: f64,
        material: u16,
    ) -> Result<usize, EngineError> {
        if !(r.is_finite() && r > 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "particle radius must be positive and finite, got {r}"
            )));
        }
        if !super::vec3::finite(pos) || !super::vec3::finite(vel) {
            return Err(EngineError::InvalidParameter(
                "particle position and velocity must be finite".into(),
            ));
        }
        let m = density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        self.id.push(self.next_id);
        self.next_id += 1;
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push([0.0; 3]);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.ext_force.push([0.0; 3]);
        self.radius.push(r);
        self.mass.push(m);
        self.inertia.push(0.4 * m * r * r);
        self.material.push(material);
        self.flags.push(0);
        self.quiet.push(0);
        Ok(self.len() - 1)
    }

    /// Index of the particle with stable id `id`, by linear search (tests and setup only).
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.id.iter().position(|&x| x == id)
    }

    /// Reorders every array by `perm` (new index k holds old particle perm[k]).
    pub(crate) fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let old = std::mem::take(v);
            *v = perm.iter().map(|&p| old[p as usize]).collect();
        }
        apply(&mut self.id, perm);
        apply(&mut self.pos, perm);
        apply(&mut self.vel, perm);
        apply(&mut self.omega, perm);
        apply(&mut self.force, perm);
        apply(&mut self.torque, perm);
        apply(&mut self.ext_force, perm);
        apply(&mut self.radius, perm);
        apply(&mut self.mass, perm);
        apply(&mut self.inertia, perm);
        apply(&mut self.material, perm);
        apply(&mut self.flags, perm);
        apply(&mut self.quiet, perm);
    }

    /// Number of particles asleep.
    pub fn asleep(&self) -> usize {
        self.flags.iter().filter(|&&f| f & ASLEEP != 0).count()
    }

    /// Largest radius, m (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(0.0, f64::max)
    }

    /// Checks that the set's arrays agree in length and hold finite numbers.
    pub fn validate(&self) -> Result<(), EngineError> {
        let n = self.pos.len();
        let lens = [
            self.id.len(),
            self.vel.len(),
            self.omega.len(),
            self.force.len(),
            self.torque.len(),
            self.ext_force.len(),
            self.radius.len(),
            self.mass.len(),
            self.inertia.len(),
            self.material.len(),
            self.flags.len(),
            self.quiet.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(EngineError::Corrupt(
                "particle arrays differ in length".into(),
            ));
        }
        for i in 0..n {
            if !super::vec3::finite(self.pos[i]) || !super::vec3::finite(self.vel[i]) {
                return Err(EngineError::NonFinite(format!(
                    "particle {} has a non-finite position or velocity",
                    self.id[i]
                )));
            }
        }
        Ok(())
    }
}
