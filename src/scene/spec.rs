//! The scene spec: plain data saying what a scene holds (its ground, its buffer, its legs),
//! which a scene file ([`super::file`]) fills and the builders ([`super::catalog`]) read.

use std::path::PathBuf;

use super::bed::BedSize;
use super::cobweb::Die;
use super::core::Core;
use super::honeycomb::{FoilMaterial, HoneycombSpec};
use crate::engine::body::TriMesh;

/// What the lander lands on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ground {
    /// A settled regolith bed of this size ([`BedSize`]).
    Bed(BedSize),
    /// A rigid floor, no grains.
    Floor,
}

/// A buffer's shape in plan.
#[derive(Clone, Debug, PartialEq)]
pub enum Plan {
    /// A panel stamped by a die (a cobweb, or an outline).
    Die(Die),
    /// A rectangular block, its sides along L and W, m.
    Block([f64; 2]),
}

/// A crushable honeycomb buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct Buffer {
    /// Cell size and foil.
    pub core: Core,
    /// Height (T direction), m.
    pub height: f64,
    /// Foil material and bond strengths.
    pub material: FoilMaterial,
    /// Particles per cell side.
    pub per_side: usize,
    /// Offset of the particles normal to their walls, fraction of r.
    pub imperfection: f64,
    /// Shape in plan.
    pub plan: Plan,
    /// The rigid housing fixed to the lander round the buffer (scenes on a bed).
    pub housing: Housing,
    /// A footplate under the buffer (scenes on a bed), if it has one.
    pub footplate: Option<Footplate>,
}

/// A rigid plate with its own mass between the buffer and the ground: a solid disk the
/// buffer's bottom rests on, free (a dynamic body), not fixed to the lander.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footplate {
    /// Thickness, m.
    pub thickness: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Radius, m; `None`: the lander's plate's (the bed's pad radius).
    pub radius: Option<f64>,
}

/// The housing: a rigid body fixed to the lander, round the buffer, that keeps the crushed
/// foil in. It hangs from the plate's lower face.
#[derive(Clone, Debug)]
pub enum Housing {
    /// A thin cylinder wall about the axis, `radius` m from it, from the plate down
    /// `height` m; by default the buffer's plan radius plus 1.1 particle radii, and half
    /// the buffer's height.
    Wall {
        /// Radius, m; `None`: the default.
        radius: Option<f64>,
        /// Height below the plate, m; `None`: the default.
        height: Option<f64>,
    },
    /// A triangle mesh from an STL file, in the lander frame with its origin at the centre
    /// of the plate's lower face (z up the axis, so the housing lies at z < 0), scaled to m.
    Mesh {
        /// The STL file, as the scene names it.
        file: PathBuf,
        /// The mesh, scaled.
        mesh: TriMesh,
    },
}

impl Housing {
    /// The housing of a buffer that names none.
    pub const DEFAULT: Housing = Housing::Wall {
        radius: None,
        height: None,
    };
}

impl PartialEq for Housing {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (
                Housing::Wall { radius, height },
                Housing::Wall {
                    radius: r2,
                    height: h2,
                },
            ) => radius == r2 && height == h2,
            (Housing::Mesh { file, mesh }, Housing::Mesh { file: f2, mesh: m2 }) => {
                file == f2 && mesh.vertices() == m2.vertices() && mesh.triangles() == m2.triangles()
            }
            _ => false,
        }
    }
}

impl Buffer {
    /// The honeycomb the builder lays out.
    pub fn spec(&self) -> HoneycombSpec {
        let mut hs = match &self.plan {
            Plan::Die(d) => {
                HoneycombSpec::cobweb(self.core.clone(), self.height, d.clone(), self.per_side)
            }
            Plan::Block(f) => HoneycombSpec::new(self.core.clone(), self.height, *f, self.per_side),
        };
        hs.material = self.material.clone();
        hs.imperfection = self.imperfection;
        hs
    }

    /// Distance from the axis to the buffer's farthest point in plan, m.
    pub fn plan_radius(&self) -> f64 {
        match &self.plan {
            Plan::Die(Die::Web(w)) => w.outer_radius,
            Plan::Die(Die::Outline(poly)) => poly.iter().fold(0.0, |m, v| m.max(v[0].hypot(v[1]))),
            Plan::Block(f) => (0.5 * f[0]).hypot(0.5 * f[1]),
        }
    }
}

/// Four rigid feet at the corners of a square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Legs {
    /// Offset of each foot from the axis along x and y, m.
    pub half_span: f64,
}

/// A scene as read from its file.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// What the file says it is.
    pub description: String,
    /// What the lander lands on.
    pub ground: Ground,
    /// The level's graded bed enlarged this many times in radius and depth (`[bed] scale`;
    /// 1: as laid out). A bed that is not graded (the named `full` and `tiny` beds the
    /// engine's own tests stand on) is built as named.
    pub bed_scale: f64,
    /// The crushable buffer, if the scene has one.
    pub buffer: Option<Buffer>,
    /// The feet, if the lander stands on legs.
    pub legs: Option<Legs>,
    /// The lander's own rigid-body figures, if the scene names them (else the master sizes
    /// the lander from the footprint: [`crate::landing::default_mass`]).
    pub lander: Option<LanderMass>,
    /// The similitude of a scaled model, if the scene is one.
    pub similitude: Option<Similitude>,
}

/// A lander's rigid-body figures at the scene's (model) scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanderMass {
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia about the centre of mass, body axes (x, y across, z up
    /// the axis), kg m2.
    pub inertia: [f64; 3],
    /// Height of the centre of mass above the lander's lowest point (the buffer's bottom, or
    /// its footplate's), on the axis, m.
    pub com_height: f64,
}

pub use super::similitude::Similitude;
