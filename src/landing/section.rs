//! A vertical section through the footprint: the particles of a thin slab through the
//! lander's axis, in the plane of the slope's fall line (world x and z), with their
//! velocities: the splash of the study's Figure 20, kept at the step of peak overload.

use serde::Serialize;

use crate::engine::vec3::*;
use crate::output::vtk::{particle_kind, ParticleKind};
use crate::scene::lander::LanderSpec;
use crate::world::World;

/// Half-thickness of the slab, in footprint radii: thin enough to read as a plane, thick
/// enough to hold a layer of the coarse bed's grains.
pub const SLAB_HALF_WIDTH: f64 = 0.1;
/// Half-width of the section along x, in footprint radii: the splash reaches about two.
pub const SECTION_HALF_LENGTH: f64 = 3.0;

/// One particle of a section.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SectionParticle {
    /// Position in the section's plane: world x and z, m.
    pub xz: [f64; 2],
    /// Velocity in the plane: world x and z components, m/s.
    pub vel_xz: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// Grain or buffer.
    pub kind: ParticleKind,
}

/// The section at one instant.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Section {
    /// Time, s.
    pub t_s: f64,
    /// The lander's origin at that time, world x and z, m.
    pub lander_xz: [f64; 2],
    /// Footprint radius, m.
    pub pad_radius_m: f64,
    /// The particles of the slab.
    pub particles: Vec<SectionParticle>,
}

impl Section {
    /// The slab of `world` (the engine frame of `spec`) through `lander` (the lander's
    /// origin, world frame) at time `t`, in the world frame: z up, x down the slope.
    pub fn of(world: &World, spec: &LanderSpec, t: f64, lander: V3) -> Self {
        let pad_radius = super::pad_radius(spec);
        let ps = world.particles();
        let half = SLAB_HALF_WIDTH * pad_radius;
        let reach = SECTION_HALF_LENGTH * pad_radius;
        let to_world = |p: V3| -> V3 {
            add(
                (spec.frame_rot * nalgebra::Vector3::from(p)).into(),
                spec.frame_pos,
            )
        };
        let particles = (0..ps.len())
            .filter_map(|k| {
                let x = to_world(ps.pos[k]);
                ((x[1] - lander[1]).abs() < half && (x[0] - lander[0]).abs() < reach).then(|| {
                    let v: V3 = (spec.frame_rot * nalgebra::Vector3::from(ps.vel[k])).into();
                    SectionParticle {
                        xz: [x[0], x[2]],
                        vel_xz: [v[0], v[2]],
                        radius: ps.radius[k],
                        kind: particle_kind(world, k),
                    }
                })
            })
            .collect();
        Self {
            t_s: t,
            lander_xz: [lander[0], lander[2]],
            pad_radius_m: pad_radius,
            particles,
        }
    }

    /// The fastest grain's speed in the plane, m/s (0 without grains).
    pub fn fastest_grain_mps(&self) -> f64 {
        self.particles
            .iter()
            .filter(|p| p.kind == ParticleKind::Grain)
            .map(|p| p.vel_xz[0].hypot(p.vel_xz[1]))
            .fold(0.0, f64::max)
    }
}

/// Keeps the section at the step of the largest overload seen so far: call [`Self::see`]
/// after every step.
#[derive(Clone, Debug, Default)]
pub struct PeakSection {
    best_g: f64,
    /// The section at the peak so far (`None` before any contact).
    pub section: Option<Section>,
}

impl PeakSection {
    /// Takes the section when `overload_g` beats the peak so far.
    pub fn see(&mut self, overload_g: f64, world: &World, spec: &LanderSpec, t: f64, lander: V3) {
        if overload_g > self.best_g {
            self.best_g = overload_g;
            self.section = Some(Section::of(world, spec, t, lander));
        }
    }
}
