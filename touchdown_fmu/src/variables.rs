//! The variable table: every variable of the FMU once, and `modelDescription.xml` from it.

use std::sync::OnceLock;

pub use fmi2_export::table::{Causality, Kind, Start, Variability};
use fmi2_export::xml::{Description, Enumeration, Unit};
use lander_interface::names::{POSE_TWIST as IN, WRENCH as OUT};
use touchdown::scene::footpad::START_POS;

/// The library's file name without `.so`, which importers derive from `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "touchdown";
/// The model's name.
pub const MODEL_NAME: &str = "Touchdown";
/// The scene a fresh instance loads.
pub const DEFAULT_SCENE: &str = touchdown::scene::catalog::FMU_DEFAULT_SCENE;
/// Scenes this build has built in.
pub const SCENES: &[&str] = touchdown::scene::catalog::SCENES;
/// Where the default scene's lander frame starts (`lander.pos.z`'s start value), m: the study
/// lander's centre of mass, 0.2826 m up in the quarter-scale model (0.5 mm of clearance under
/// its footplate), at full scale. [`start_z`] computes it from the scene; a test holds them
/// equal. A variant's XML and a fresh instance take their own scene's ([`start_z`]).
pub const DEFAULT_START_Z: f64 = 1.1304;
/// Logging categories, in the order of `LogCategories`.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Lifecycle: instantiation, initialization, scene building, reset",
    ),
    (
        "logStatusWarning",
        "Calls that return fmi2Warning, and the engine's warnings (a bed still moving, a step above its limit)",
    ),
    (
        "logStatusError",
        "Calls that return fmi2Error or fmi2Fatal (always logged)",
    ),
    (
        "logDem",
        "Per communication step: DEM sub-steps, wrench, energy residual",
    ),
];
/// Category index of `logDem`.
pub const LOG_DEM: usize = 3;

/// Units: name, SI base-unit exponents (kg, m, s, rad), factor to the base units.
pub const UNITS: &[Unit] = &[
    Unit::new("m", [0, 1, 0, 0], 1.0),
    Unit::new("m/s", [0, 1, -1, 0], 1.0),
    Unit::new("m/s2", [0, 1, -2, 0], 1.0),
    Unit::new("rad/s", [0, 0, -1, 1], 1.0),
    Unit::new("N", [1, 1, -2, 0], 1.0),
    Unit::new("N.m", [1, 2, -2, 0], 1.0),
    Unit::new("J", [1, 2, -2, 0], 1.0),
    Unit::new("deg", [0, 0, 0, 1], std::f64::consts::PI / 180.0),
];

/// Items of the `Fidelity` enumeration: name, value, description.
pub const FIDELITY_ITEMS: &[(&str, i32, &str)] = &[
    (
        "analytic",
        1,
        "Calibrated crush and bearing laws, fitted to the coarse DEM",
    ),
    (
        "coarse",
        2,
        "DEM: bonded particles on a coarse-grained regolith bed",
    ),
    (
        "fine",
        3,
        "DEM on the study's graded bed of 90,176 grains (tens of minutes per landing)",
    ),
];
/// Where a variable's value lives in an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// Index into the 13 Real inputs (pos 3, rot 4, vel 3, omega 3).
    Input(usize),
    /// Index into the Real outputs, see [`real_outputs`].
    RealOutput(usize),
    /// Index into the Integer outputs, see [`integer_outputs`].
    IntegerOutput(usize),
    /// The `scene` parameter.
    Scene,
    /// The `fidelity` parameter.
    Fidelity,
    /// The `slope` parameter.
    Slope,
    /// The `gravity` parameter.
    Gravity,
    /// The `seed` parameter.
    Seed,
    /// The `threads` parameter.
    Threads,
    /// The `beds` parameter.
    Beds,
    /// The `two_rate` parameter.
    TwoRate,
}

/// One variable of the FMU.
pub type Variable = fmi2_export::table::Variable<Slot>;

/// Every variable, in value-reference order (which is also their order in the XML).
#[rustfmt::skip]
pub const VARIABLES: &[Variable] = &[
    Variable::input(IN[0], 1, Some("m"), START_POS[0], "Position of the lander frame's origin, world frame", Slot::Input(0)),
    Variable::input(IN[1], 2, Some("m"), START_POS[1], "Position of the lander frame's origin, world frame", Slot::Input(1)),
    Variable::input(IN[2], 3, Some("m"), DEFAULT_START_Z, "Position of the lander frame's origin, world frame (z up)", Slot::Input(2)),
    Variable::input(IN[3], 4, None, 1.0, "Orientation: unit quaternion, lander to world, scalar part", Slot::Input(3)),
    Variable::input(IN[4], 5, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", Slot::Input(4)),
    Variable::input(IN[5], 6, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", Slot::Input(5)),
    Variable::input(IN[6], 7, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", Slot::Input(6)),
    Variable::input(IN[7], 8, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", Slot::Input(7)),
    Variable::input(IN[8], 9, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", Slot::Input(8)),
    Variable::input(IN[9], 10, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", Slot::Input(9)),
    Variable::input(IN[10], 11, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", Slot::Input(10)),
    Variable::input(IN[11], 12, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", Slot::Input(11)),
    Variable::input(IN[12], 13, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", Slot::Input(12)),
    Variable::output(OUT[0], 101, Some("N"), "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", Slot::RealOutput(0)),
    Variable::output(OUT[1], 102, Some("N"), "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", Slot::RealOutput(1)),
    Variable::output(OUT[2], 103, Some("N"), "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", Slot::RealOutput(2)),
    Variable::output(OUT[3], 104, Some("N.m"), "Torque about the lander frame's origin, mean over the last step, world frame", Slot::RealOutput(3)),
    Variable::output(OUT[4], 105, Some("N.m"), "Torque about the lander frame's origin, mean over the last step, world frame", Slot::RealOutput(4)),
    Variable::output(OUT[5], 106, Some("N.m"), "Torque about the lander frame's origin, mean over the last step, world frame", Slot::RealOutput(5)),
    Variable::output("buffer.stroke", 107, Some("m"), "Honeycomb crush, the deepest so far (0 in a scene without a buffer)", Slot::RealOutput(6)),
    Variable::output("buffer.energy", 108, Some("J"), "Energy absorbed by the buffer (0 in a scene without a buffer)", Slot::RealOutput(7)),
    Variable::output("soil.energy", 109, Some("J"), "Energy dissipated in the regolith since initialization", Slot::RealOutput(8)),
    Variable::output("soil.sinkage", 110, Some("m"), "Deepest penetration so far of the lander below the undisturbed surface", Slot::RealOutput(9)),
    Variable::output("energy.residual", 111, Some("J"), "Energy-ledger residual since initialization (stored + dissipated - work put in)", Slot::RealOutput(10)),
    Variable::discrete_output("bonds.broken", 201, Kind::Integer, "Bonds broken so far", Slot::IntegerOutput(0)),
    Variable::discrete_output("particles.active", 202, Kind::Integer, "Particles the engine integrates (neither fixed nor asleep)", Slot::IntegerOutput(1)),
    Variable::discrete_output("dem.substeps", 203, Kind::Integer, "DEM steps taken in the last communication step", Slot::IntegerOutput(2)),
    Variable::parameter("scene", 301, Kind::String, None, Start::String(DEFAULT_SCENE), "Scene: a scene file's path (.toml, see scenes/ in the source) or a built-in scene: study-lander (the study's 1,200 kg lander on a cobweb buffer over a regolith bed, a quarter-scale Froude model driven at full scale: the inputs, the time and the outputs are the full-size lander's; default), cobweb-lander (a small cobweb-buffered lander over the same bed, unscaled), cobweb-lander-tiny (the same, small), footpad-regolith (a rigid footpad, no buffer), footpad-regolith-tiny, hex-block (a honeycomb specimen on a rigid floor, the lander as platen), four-leg-lander (four rigid feet on regolith), four-leg-cobweb-lander (the same feet, each with cobweb-lander-tiny's buffer)", Slot::Scene),
    Variable::parameter("fidelity", 302, Kind::Enumeration("Fidelity"), None, Start::Integer(2), "Model level of every scene: analytic (calibrated laws), coarse (DEM) or fine (DEM on the study's graded bed)", Slot::Fidelity),
    Variable::parameter("slope", 303, Kind::Real, Some("deg"), Start::Real(0.0), "Terrain slope, tilting the terrain about the world y axis", Slot::Slope).range(Some(-30.0), Some(30.0)),
    Variable::parameter("gravity", 304, Kind::Real, Some("m/s2"), Start::Real(1.62), "Gravity, pointing down the world z axis (0 only for a scene without a bed: hex-block)", Slot::Gravity).range(Some(0.0), Some(30.0)),
    Variable::parameter("seed", 305, Kind::Integer, None, Start::Integer(1), "Random seed of the regolith bed", Slot::Seed).range(Some(0.0), None),
    Variable::parameter("threads", 306, Kind::Integer, None, Start::Integer(2), "Worker threads of this instance (start 2, so that instances side by side share the cores; 0: all cores); results do not depend on it", Slot::Threads).range(Some(0.0), Some(256.0)),
    Variable::parameter("beds", 307, Kind::String, None, Start::String(""), "Folder of the bed cache: settled regolith beds the FMU does not ship (another slope, seed, gravity or scene file) are settled once and kept there for every later instance and process. Empty: the environment variable TOUCHDOWN_BEDS, else $XDG_CACHE_HOME/touchdown/beds, else ~/.cache/touchdown/beds (Windows: the local application data folder's touchdown/beds)", Slot::Beds),
    Variable::parameter("two_rate", 308, Kind::Integer, None, Start::Integer(1), "Two-rate stepping at the DEM levels: the regolith's grain-grain and grain-body contacts step this many DEM steps at a time, the buffer at every step (1: off, one step for everything; 0: as long as the grains' own stability limit allows, at most 16; docs: Two-rate stepping). Refused for a scene without loose grains", Slot::TwoRate).range(Some(0.0), Some(16.0)),
];

/// The height (m) at which `scene`'s lander frame starts, in the units the FMU drives it in
/// (a scaled model's at full scale): where a master starts the lander.
pub fn start_z(scene: &str) -> Result<f64, String> {
    use touchdown::scene::catalog::{self, SceneParams};
    let e = |e: touchdown::engine::EngineError| format!("scene '{scene}': {e}");
    let (_, spec) =
        touchdown::fidelity::analytic_scene(scene, &SceneParams::default()).map_err(e)?;
    let z = spec.start_pos[2];
    Ok(match catalog::scene(scene).map_err(e)?.similitude {
        Some(s) => s.length(z),
        None => z,
    })
}

/// Names of the Real outputs, in [`Slot::RealOutput`] order.
pub fn real_outputs(o: &touchdown::coupling::Outputs) -> [f64; 11] {
    [
        o.force[0],
        o.force[1],
        o.force[2],
        o.torque[0],
        o.torque[1],
        o.torque[2],
        o.stroke,
        o.buffer_energy,
        o.soil_energy,
        o.sinkage,
        o.residual,
    ]
}

/// The Integer outputs, in [`Slot::IntegerOutput`] order (saturated at i32::MAX).
pub fn integer_outputs(o: &touchdown::coupling::Outputs) -> [i32; 3] {
    let c = |x: u64| x.min(i32::MAX as u64) as i32;
    [c(o.bonds_broken), c(o.particles_active), c(o.substeps)]
}

/// The variable with this value reference.
pub fn find(vr: u32) -> Option<&'static Variable> {
    DESCRIPTION.find(vr)
}

/// The variable with this name.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    DESCRIPTION.by_name(name)
}

/// What `modelDescription.xml` says of the FMU.
pub static DESCRIPTION: Description<Slot> = Description {
    model_name: MODEL_NAME,
    model_identifier: MODEL_IDENTIFIER,
    description: "DEM contact model of a lunar lander's crushable honeycomb buffer and footpads on regolith: give it the lander's pose and twist, it gives back the contact wrench",
    version: env!("CARGO_PKG_VERSION"),
    can_interpolate_inputs: true,
    default_experiment: (0.0, 0.1, 0.001),
    units: UNITS,
    enumerations: &[Enumeration {
        name: "Fidelity",
        items: FIDELITY_ITEMS,
    }],
    log_categories: LOG_CATEGORIES,
    variables: VARIABLES,
    escape_apostrophe: true,
    guid_cell: OnceLock::new(),
};

/// The model description with the `scene` parameter's start value set to `scene` (a
/// built-in scene), under that variant's own GUID ([`variant_guid`]): what the packager
/// writes into the cross-check FMUs, which share this binary. The default scene's variant
/// is the model description itself.
pub fn scene_variant_xml(scene: &str) -> Result<String, String> {
    if scene == DEFAULT_SCENE {
        return Ok(DESCRIPTION.model_description());
    }
    let body = variant_body(scene)?;
    let guid = fmi2_export::xml::guid_of(&body);
    Ok(body.replacen(" guid=\"\"", &format!(" guid=\"{guid}\""), 1))
}

/// The GUID of [`scene_variant_xml`]`(scene)`: the hash of that text written without a GUID,
/// as the model's own GUID is of its own.
pub fn variant_guid(scene: &str) -> Result<String, String> {
    if scene == DEFAULT_SCENE {
        return Ok(DESCRIPTION.guid().to_string());
    }
    Ok(fmi2_export::xml::guid_of(&variant_body(scene)?))
}

fn variant_body(scene: &str) -> Result<String, String> {
    if !SCENES.contains(&scene) {
        return Err(format!("'{scene}' is not a built-in scene"));
    }
    let xml = DESCRIPTION.xml("");
    let at = xml
        .find("<ScalarVariable name=\"scene\"")
        .ok_or("no scene variable in modelDescription.xml")?;
    let old = format!("<String start=\"{DEFAULT_SCENE}\"/>");
    let rel = xml[at..]
        .find(&old)
        .ok_or("the scene variable has no String start")?;
    let mut out = xml;
    out.replace_range(
        at + rel..at + rel + old.len(),
        &format!("<String start=\"{scene}\"/>"),
    );
    // The lander starts where the scene starts it.
    let at = out
        .find(&format!("<ScalarVariable name=\"{}\"", IN[2]))
        .ok_or("no lander.pos.z in modelDescription.xml")?;
    let old = format!(" start=\"{DEFAULT_START_Z:?}\"");
    let rel = out[at..]
        .find(&old)
        .ok_or("lander.pos.z has no Real start")?;
    let z = start_z(scene)?;
    out.replace_range(at + rel..at + rel + old.len(), &format!(" start=\"{z:?}\""));
    Ok(out)
}

/// Whether `guid` is the model description's or one of its scene variants'.
pub fn known_guid(guid: &str) -> bool {
    static GUIDS: OnceLock<Vec<String>> = OnceLock::new();
    GUIDS
        .get_or_init(|| SCENES.iter().filter_map(|s| variant_guid(s).ok()).collect())
        .iter()
        .any(|g| g == guid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_variants_have_their_own_guids() {
        let mut seen = std::collections::HashSet::new();
        for s in SCENES {
            let xml = scene_variant_xml(s).unwrap();
            let g = variant_guid(s).unwrap();
            assert!(xml.contains(&format!(" guid=\"{g}\"")), "{s}");
            assert!(xml.contains(&format!("<String start=\"{s}\"/>")), "{s}");
            assert!(known_guid(&g), "{s}");
            assert!(seen.insert(g), "{s}: GUID shared with another variant");
        }
        assert_eq!(variant_guid(DEFAULT_SCENE).unwrap(), DESCRIPTION.guid());
        assert!(!known_guid("{00000000-0000-0000-0000-000000000000}"));
        assert!(scene_variant_xml("no-such-scene").is_err());
    }

    /// Each variant starts its lander where its scene does: the study lander (the default)
    /// a metre up at full scale, the small scenes 10.5 mm up (their origin 10 mm above the
    /// lowest point, 0.5 mm clear of the highest grain).
    #[test]
    fn each_variant_starts_where_its_scene_does() {
        let z = start_z(DEFAULT_SCENE).unwrap();
        assert!(
            (z - DEFAULT_START_Z).abs() < 1e-12,
            "{z} vs {DEFAULT_START_Z}"
        );
        assert_eq!(start_z("footpad-regolith-tiny").unwrap(), START_POS[2]);
        for s in SCENES {
            let xml = scene_variant_xml(s).unwrap();
            let at = xml.find("<ScalarVariable name=\"lander.pos.z\"").unwrap();
            let start = format!(" start=\"{:?}\"", start_z(s).unwrap());
            let end = at + xml[at..].find("</ScalarVariable>").unwrap();
            assert!(xml[at..end].contains(&start), "{s}: {}", &xml[at..end]);
        }
        assert!(start_z("no-such-scene").is_err());
    }

    #[test]
    fn value_references_unique_and_sorted() {
        // Sorted strictly by value reference (so unique), names unique, units defined.
        fmi2_export::table::check_table(VARIABLES, UNITS).unwrap();
        for v in VARIABLES {
            assert_eq!(find(v.vr), Some(v));
        }
    }

    #[test]
    fn units_defined_and_types_legal() {
        for v in VARIABLES {
            if let Some(u) = v.unit {
                assert!(
                    UNITS.iter().any(|x| x.name == u),
                    "{}: unit {u} undefined",
                    v.name
                );
            }
            if v.kind == Kind::Integer && v.causality == Causality::Output {
                assert_eq!(v.variability, Variability::Discrete, "{}", v.name);
            }
            if v.kind != Kind::Real {
                assert_ne!(v.variability, Variability::Continuous, "{}", v.name);
            }
            if v.causality == Causality::Output {
                assert_eq!(
                    v.start,
                    Start::None,
                    "{}: calculated outputs have no start",
                    v.name
                );
            } else {
                assert_ne!(v.start, Start::None, "{}: needs a start", v.name);
            }
        }
    }

    #[test]
    fn enumeration_start_is_an_item_that_runs() {
        for v in VARIABLES
            .iter()
            .filter(|v| matches!(v.kind, Kind::Enumeration(_)))
        {
            let Start::Integer(s) = v.start else {
                panic!("{}: enumeration start must be an item value", v.name)
            };
            assert!(FIDELITY_ITEMS.iter().any(|(_, val, _)| *val == s));
        }
    }

    #[test]
    fn guid_is_stable_and_braced() {
        let g = DESCRIPTION.guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert!(DESCRIPTION.model_description().contains(g));
    }
}
