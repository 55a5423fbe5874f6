//! Scenes by name: what the FMU's `scene` parameter and `touchdown land --scene` accept (a
//! built-in scene's name or a scene file's path), and the builder that makes each.

use std::path::Path;

use super::bed::{BedSize, FootpadParams};
use super::bed_cache::{self, BedFolders};
use super::lander::LanderSpec;
use super::spec::{Ground, Scene};
use super::{cobweb_lander, four_leg, hex_block};
use crate::engine::EngineError;
use crate::world::World;

/// The scene a plain `touchdown land` and `touchdown study` land on: the study lander.
pub const DEFAULT_SCENE: &str = "study-lander";

/// The scene the FMU couples to unless its `scene` parameter says otherwise: the study
/// lander, driven at full scale ([`crate::fidelity::FullScale`]).
pub const FMU_DEFAULT_SCENE: &str = "study-lander";

/// The scene the fidelity ladder (`touchdown tradeoff`) was measured on: the small cobweb
/// lander, whose coarse landing takes minutes where the study lander's takes longer.
pub const LADDER_SCENE: &str = "cobweb-lander";

/// Every built-in scene, the default first.
pub const SCENES: &[&str] = &[
    "study-lander",
    "cobweb-lander",
    "cobweb-lander-tiny",
    "footpad-regolith",
    "footpad-regolith-tiny",
    "hex-block",
    "four-leg-lander",
    "four-leg-cobweb-lander",
];

/// The built-in scenes' files (`scenes/`), compiled in: the same layout a user's scene file
/// has ([`super::file`]).
const BUILT_IN: &[(&str, &str)] = &[
    (
        "study-lander",
        include_str!("../../scenes/study-lander.toml"),
    ),
    (
        "cobweb-lander",
        include_str!("../../scenes/cobweb-lander.toml"),
    ),
    (
        "cobweb-lander-tiny",
        include_str!("../../scenes/cobweb-lander-tiny.toml"),
    ),
    (
        "footpad-regolith",
        include_str!("../../scenes/footpad-regolith.toml"),
    ),
    (
        "footpad-regolith-tiny",
        include_str!("../../scenes/footpad-regolith-tiny.toml"),
    ),
    ("hex-block", include_str!("../../scenes/hex-block.toml")),
    (
        "four-leg-lander",
        include_str!("../../scenes/four-leg-lander.toml"),
    ),
    (
        "four-leg-cobweb-lander",
        include_str!("../../scenes/four-leg-cobweb-lander.toml"),
    ),
];

/// What a scene is made of: which builder makes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// A rigid footpad, no buffer, on a settled bed.
    Footpad(BedSize),
    /// A buffer glued under the lander's plate (a cobweb, an outline or a block) on a
    /// settled bed.
    Cobweb(BedSize),
    /// A honeycomb specimen on a rigid floor, the lander as its platen.
    HexBlock,
    /// Four footpads, each on its own patch of settled bed: rigid, or each with a copy of
    /// the scene's buffer under it.
    FourLeg,
}

impl Scene {
    /// The builder this scene needs.
    pub fn kind(&self) -> SceneKind {
        match (self.ground, &self.buffer, &self.legs) {
            (Ground::Floor, _, _) => SceneKind::HexBlock,
            (Ground::Bed(_), _, Some(_)) => SceneKind::FourLeg,
            (Ground::Bed(s), Some(_), None) => SceneKind::Cobweb(s),
            (Ground::Bed(s), None, None) => SceneKind::Footpad(s),
        }
    }
}

/// The scene file of built-in scene `name` (as `scenes/<name>.toml` holds it).
pub fn built_in_file(name: &str) -> Option<&'static str> {
    BUILT_IN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Whether `name` is a path to a scene file rather than a built-in scene's name.
pub fn is_file(name: &str) -> bool {
    name.ends_with(".toml")
}

/// A short name for scene `name` in file and folder names: a scene file's stem
/// (`my-lander` for `designs/my-lander.toml`), a built-in scene's name.
pub fn label(name: &str) -> String {
    Path::new(name)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.to_string())
}

/// The scene `name`: a built-in scene, or a scene file (a path ending in `.toml`).
pub fn scene(name: &str) -> Result<Scene, EngineError> {
    if let Some((_, text)) = BUILT_IN.iter().find(|(n, _)| *n == name) {
        return Ok(Scene::from_toml(text, Path::new("."))
            .unwrap_or_else(|e| panic!("built-in scene '{name}' is malformed: {e}")));
    }
    if is_file(name) {
        return Scene::from_file(Path::new(name)).map_err(EngineError::InvalidParameter);
    }
    Err(EngineError::InvalidParameter(format!(
        "unknown scene '{name}'; the built-in scenes are {}, or give a scene file's path \
         (ending in .toml)",
        SCENES.join(", ")
    )))
}

/// The kind of scene `name`, or an error naming what is wrong with it.
pub fn kind(name: &str) -> Result<SceneKind, EngineError> {
    Ok(scene(name)?.kind())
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
    /// The scene's bed enlarged this many times in radius and depth ([`BedSize::scaled`]):
    /// 1 for the bed as the scene names it.
    pub bed_scale: f64,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            seed: 1,
            slope_deg: 0.0,
            gravity: 1.62,
            bed_scale: 1.0,
        }
    }
}

/// Which of a scene's beds to build: the one its file names, or a fidelity level's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BedLevel {
    /// The bed the scene names (`full`, `tiny`, ...): what `touchdown scene` shows and the
    /// engine's tests stand on.
    Named,
    /// The `coarse` level's: the scenes' beds coarse-grained from the fine level's
    /// ([`BedSize::coarse`]).
    Coarse,
    /// The `fine` level's: the study's graded bed under the same pad ([`BedSize::fine`]).
    Fine,
}

/// The settled bed a scene names, if it has one ([`BedLevel::Named`]).
pub fn bed(name: &str, p: &SceneParams) -> Result<Option<FootpadParams>, EngineError> {
    bed_at(name, p, BedLevel::Named)
}

/// The settled bed of scene `name` at `level`. A scene without a bed has no fine level:
/// that is refused, as it would be the coarse scene under another name.
pub fn bed_at(
    name: &str,
    p: &SceneParams,
    level: BedLevel,
) -> Result<Option<FootpadParams>, EngineError> {
    let sc = scene(name)?;
    let size = match sc.kind() {
        SceneKind::Footpad(s) | SceneKind::Cobweb(s) => s,
        SceneKind::HexBlock if level == BedLevel::Fine => {
            return Err(EngineError::InvalidParameter(format!(
                "scene '{name}' has no regolith bed, and fidelity 'fine' refines the bed only \
                 (the buffer's lattice is the coarse level's): run it at fidelity 'coarse'"
            )))
        }
        SceneKind::HexBlock if p.bed_scale != 1.0 => {
            return Err(EngineError::InvalidParameter(format!(
                "scene '{name}' has no regolith bed to enlarge (bed scale {})",
                p.bed_scale
            )))
        }
        SceneKind::HexBlock => return Ok(None),
        SceneKind::FourLeg => match sc.ground {
            Ground::Bed(s) => s,
            Ground::Floor => unreachable!("legs stand on a bed"),
        },
    };
    let size = match level {
        BedLevel::Named => size,
        BedLevel::Coarse => size.coarse(),
        BedLevel::Fine => size.fine().ok_or_else(|| {
            EngineError::InvalidParameter(format!(
                "scene '{name}' lays out its own bed ([bed] with zones), and fidelity 'fine' \
                 is the study's graded bed under the built-in pads: run it at fidelity \
                 'coarse' (the file's zones say how fine its bed is)"
            ))
        })?,
    };
    // The scene's own enlargement applies to the graded beds the levels land on; the
    // caller's (`--bed-scale`) to whatever bed it asks for, refused where it cannot apply.
    let own = if size.graded().is_some() {
        sc.bed_scale
    } else {
        1.0
    };
    let size = size
        .scaled(own * p.bed_scale)
        .map_err(|e| EngineError::InvalidParameter(format!("scene '{name}': {e}")))?;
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
    build_at(name, p, beds, BedLevel::Named)
}

/// Builds scene `name` on its bed at `level` ([`bed_at`]), its bed read from the cache
/// folder `beds` or settled and kept there.
pub fn build_at(
    name: &str,
    p: &SceneParams,
    beds: Option<&Path>,
    level: BedLevel,
) -> Result<(World, LanderSpec), EngineError> {
    build_in(name, p, BedFolders::cache(beds), level)
}

/// Builds scene `name` on its bed at `level`, the bed looked for in `beds` (the shipped
/// beds, then the cache: [`bed_cache::lookup`]).
pub fn build_in(
    name: &str,
    p: &SceneParams,
    beds: BedFolders,
    level: BedLevel,
) -> Result<(World, LanderSpec), EngineError> {
    let bed = bed_at(name, p, level)?;
    let sc = scene(name)?;
    let (world, mut spec) = match (sc.kind(), &sc.buffer, &sc.legs) {
        (SceneKind::Footpad(_), _, _) => {
            bed_cache::cached_in(&bed.expect("footpad has a bed"), beds)
        }
        (SceneKind::Cobweb(_), Some(b), _) => {
            cobweb_lander::build(&bed.expect("cobweb has a bed"), beds, b)
        }
        (SceneKind::HexBlock, Some(b), _) => hex_block::build(p.slope_deg, p.gravity, b),
        (SceneKind::FourLeg, b, Some(l)) => four_leg::build(
            &bed.expect("four-leg has beds"),
            beds,
            l.half_span,
            b.as_ref(),
        ),
        _ => unreachable!("Scene::from_toml refuses what no builder makes"),
    }?;
    if let Some(l) = sc.lander {
        spec.raise_origin(l.com_height - super::footpad::PAD_HALF_HEIGHT);
    }
    Ok((world, spec))
}

/// [`build_at`]: a bed it had to settle is kept in `beds` (a folder) for the next process,
/// as every lookup of the bed cache keeps it ([`bed_cache::lookup`]).
pub fn build_keeping(
    name: &str,
    p: &SceneParams,
    beds: Option<&Path>,
    level: BedLevel,
) -> Result<(World, LanderSpec), EngineError> {
    build_at(name, p, beds, level)
}
