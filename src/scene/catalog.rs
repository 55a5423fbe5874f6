//! The built-in scenes by name: what the FMU's `scene` parameter and `touchdown land
//! --scene` accept, and how each is built.

use std::path::Path;

use super::footpad::{self, BedSize, FootpadParams, LanderSpec};
use super::{cobweb_lander, four_leg, hex_block};
use crate::engine::EngineError;
use crate::world::World;

/// The scene a plain run lands on.
pub const DEFAULT_SCENE: &str = "cobweb-lander";

/// Every built-in scene, the default first.
pub const SCENES: &[&str] = &[
    "cobweb-lander",
    "cobweb-lander-tiny",
    "footpad-regolith",
    "footpad-regolith-tiny",
    "hex-block",
    "four-leg-lander",
];

/// What a scene is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// A rigid footpad, no buffer, on a settled bed.
    Footpad(BedSize),
    /// The cobweb-buffered lander on a settled bed.
    Cobweb(BedSize),
    /// A honeycomb specimen on a rigid floor, the lander as its platen.
    HexBlock,
    /// Four rigid footpads, each on its own patch of settled bed.
    FourLeg,
}

/// The kind of a scene name, or an error listing the scenes.
pub fn kind(name: &str) -> Result<SceneKind, EngineError> {
    Ok(match name {
        "cobweb-lander" => SceneKind::Cobweb(BedSize::Full),
        "cobweb-lander-tiny" => SceneKind::Cobweb(BedSize::Tiny),
        "footpad-regolith" => SceneKind::Footpad(BedSize::Full),
        "footpad-regolith-tiny" => SceneKind::Footpad(BedSize::Tiny),
        "hex-block" => SceneKind::HexBlock,
        "four-leg-lander" => SceneKind::FourLeg,
        other => {
            return Err(EngineError::InvalidParameter(format!(
                "unknown scene '{other}'; the built-in scenes are {}",
                SCENES.join(", ")
            )))
        }
    })
}

/// The parameters every scene is built from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneParams {
    /// Random seed of the bed.
    pub seed: u64,
    /// Terrain slope, deg.
    pub slope_deg: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            seed: 1,
            slope_deg: 0.0,
            gravity: 1.62,
        }
    }
}

/// The settled bed a scene stands on, if it has one (the FMU ships these; see
/// [`footpad::cached`]).
pub fn bed(name: &str, p: &SceneParams) -> Result<Option<FootpadParams>, EngineError> {
    bed_at(name, p, false)
}

/// The settled bed of scene `name`: its own, or with `fine` the `fine` level's (the study's
/// graded bed under the same footprint, [`BedSize::fine`]). A scene without a bed has no
/// fine level: that is refused, as it would be the coarse scene under another name.
pub fn bed_at(
    name: &str,
    p: &SceneParams,
    fine: bool,
) -> Result<Option<FootpadParams>, EngineError> {
    let size = match kind(name)? {
        SceneKind::Footpad(s) | SceneKind::Cobweb(s) => s,
        SceneKind::HexBlock if fine => {
            return Err(EngineError::InvalidParameter(format!(
                "scene '{name}' has no regolith bed, and fidelity 'fine' refines the bed only \
                 (the buffer's lattice is the coarse level's): run it at fidelity 'coarse'"
            )))
        }
        SceneKind::HexBlock => return Ok(None),
        SceneKind::FourLeg => BedSize::Tiny,
    };
    let size = if fine { size.fine() } else { size };
    Ok(Some(FootpadParams {
        seed: p.seed,
        slope_deg: p.slope_deg,
        gravity: p.gravity,
        size,
    }))
}

/// Builds scene `name`, settling its bed or reading it from `beds` (and keeping it in
/// memory for the process).
pub fn build(
    name: &str,
    p: &SceneParams,
    beds: Option<&Path>,
) -> Result<(World, LanderSpec), EngineError> {
    build_at(name, p, beds, false)
}

/// Builds scene `name` on its own bed or, with `fine`, on the `fine` level's ([`bed_at`]).
pub fn build_at(
    name: &str,
    p: &SceneParams,
    beds: Option<&Path>,
    fine: bool,
) -> Result<(World, LanderSpec), EngineError> {
    let bed = bed_at(name, p, fine)?;
    match kind(name)? {
        SceneKind::Footpad(_) => footpad::cached(&bed.expect("footpad has a bed"), beds),
        SceneKind::Cobweb(_) => cobweb_lander::build(&bed.expect("cobweb has a bed"), beds),
        SceneKind::HexBlock => hex_block::build(p.slope_deg, p.gravity),
        SceneKind::FourLeg => four_leg::build(&bed.expect("four-leg has beds"), beds),
    }
}
