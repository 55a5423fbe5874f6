//! The variable table: every variable of the FMU once, and `modelDescription.xml` from it.

use std::fmt::Write;
use std::sync::OnceLock;

use crate::scene::footpad::START_POS;

/// The library's file name without `.so`, which importers derive from `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "touchdown";
/// The model's name.
pub const MODEL_NAME: &str = "Touchdown";
/// The scene a fresh instance loads.
pub const DEFAULT_SCENE: &str = crate::scene::catalog::DEFAULT_SCENE;
/// Scenes this build has built in.
pub const SCENES: &[&str] = crate::scene::catalog::SCENES;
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
/// Category index of `logEvents`.
pub const LOG_EVENTS: usize = 0;
/// Category index of `logStatusWarning`.
pub const LOG_WARNING: usize = 1;
/// Category index of `logStatusError`.
pub const LOG_ERROR: usize = 2;
/// Category index of `logDem`.
pub const LOG_DEM: usize = 3;

/// Units: name, SI base-unit exponents (kg, m, s, rad), factor to the base units.
pub const UNITS: &[(&str, [i32; 4], f64)] = &[
    ("m", [0, 1, 0, 0], 1.0),
    ("m/s", [0, 1, -1, 0], 1.0),
    ("m/s2", [0, 1, -2, 0], 1.0),
    ("rad/s", [0, 0, -1, 1], 1.0),
    ("N", [1, 1, -2, 0], 1.0),
    ("N.m", [1, 2, -2, 0], 1.0),
    ("J", [1, 2, -2, 0], 1.0),
    ("deg", [0, 0, 0, 1], std::f64::consts::PI / 180.0),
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
/// Causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization, fixed afterwards.
    Parameter,
    /// Set by the master every step.
    Input,
    /// Computed by the FMU.
    Output,
}

/// Variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Constant after initialization.
    Fixed,
    /// A Real that changes continuously.
    Continuous,
    /// Changes only at communication points (Integer outputs must be discrete).
    Discrete,
}

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// An Enumeration, read and written through the Integer functions.
    Enumeration,
    /// fmi2String.
    String,
}

impl Kind {
    /// Name as the FMI functions spell it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Real => "Real",
            Kind::Integer => "Integer",
            Kind::Enumeration => "Enumeration",
            Kind::String => "String",
        }
    }
}

/// Start value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// A Real start.
    Real(f64),
    /// An Integer or Enumeration start (for an Enumeration, the item's value).
    Integer(i32),
    /// A String start.
    String(&'static str),
    /// None (calculated outputs).
    None,
}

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
}

/// One variable of the FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Structured name.
    pub name: &'static str,
    /// Value reference, unique.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Type.
    pub kind: Kind,
    /// Unit, one of [`UNITS`].
    pub unit: Option<&'static str>,
    /// Start value.
    pub start: Start,
    /// Smallest allowed value.
    pub min: Option<f64>,
    /// Largest allowed value.
    pub max: Option<f64>,
    /// What it means.
    pub description: &'static str,
    /// Where it lives.
    pub slot: Slot,
}

// One row of the table, its fields in the order the table's columns read.
#[allow(clippy::too_many_arguments)]
const fn v(
    name: &'static str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    kind: Kind,
    unit: Option<&'static str>,
    start: Start,
    description: &'static str,
    slot: Slot,
) -> Variable {
    Variable {
        name,
        vr,
        causality,
        variability,
        kind,
        unit,
        start,
        min: None,
        max: None,
        description,
        slot,
    }
}

const fn input(
    name: &'static str,
    vr: u32,
    unit: Option<&'static str>,
    start: f64,
    d: &'static str,
    i: usize,
) -> Variable {
    v(
        name,
        vr,
        Causality::Input,
        Variability::Continuous,
        Kind::Real,
        unit,
        Start::Real(start),
        d,
        Slot::Input(i),
    )
}

const fn out(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    d: &'static str,
    i: usize,
) -> Variable {
    v(
        name,
        vr,
        Causality::Output,
        Variability::Continuous,
        Kind::Real,
        Some(unit),
        Start::None,
        d,
        Slot::RealOutput(i),
    )
}

const fn iout(name: &'static str, vr: u32, d: &'static str, i: usize) -> Variable {
    v(
        name,
        vr,
        Causality::Output,
        Variability::Discrete,
        Kind::Integer,
        None,
        Start::None,
        d,
        Slot::IntegerOutput(i),
    )
}

#[allow(clippy::too_many_arguments)]
const fn par(
    name: &'static str,
    vr: u32,
    kind: Kind,
    unit: Option<&'static str>,
    start: Start,
    min: Option<f64>,
    max: Option<f64>,
    d: &'static str,
    slot: Slot,
) -> Variable {
    let mut x = v(
        name,
        vr,
        Causality::Parameter,
        Variability::Fixed,
        kind,
        unit,
        start,
        d,
        slot,
    );
    x.min = min;
    x.max = max;
    x
}

/// Every variable, in value-reference order (which is also their order in the XML).
pub const VARIABLES: &[Variable] = &[
    input("lander.pos.x", 1, Some("m"), START_POS[0], "Position of the lander frame's origin, world frame", 0),
    input("lander.pos.y", 2, Some("m"), START_POS[1], "Position of the lander frame's origin, world frame", 1),
    input("lander.pos.z", 3, Some("m"), START_POS[2], "Position of the lander frame's origin, world frame (z up)", 2),
    input("lander.rot.w", 4, None, 1.0, "Orientation: unit quaternion, lander to world, scalar part", 3),
    input("lander.rot.x", 5, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", 4),
    input("lander.rot.y", 6, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", 5),
    input("lander.rot.z", 7, None, 0.0, "Orientation: unit quaternion, lander to world, vector part", 6),
    input("lander.vel.x", 8, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", 7),
    input("lander.vel.y", 9, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", 8),
    input("lander.vel.z", 10, Some("m/s"), 0.0, "Velocity of the lander frame's origin, world frame", 9),
    input("lander.omega.x", 11, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", 10),
    input("lander.omega.y", 12, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", 11),
    input("lander.omega.z", 13, Some("rad/s"), 0.0, "Angular velocity of the lander, world frame", 12),
    out("contact.force.x", 101, "N", "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", 0),
    out("contact.force.y", 102, "N", "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", 1),
    out("contact.force.z", 103, "N", "Force of buffer and ground on the lander, mean over the last step (impulse / h), world frame", 2),
    out("contact.torque.x", 104, "N.m", "Torque about the lander frame's origin, mean over the last step, world frame", 3),
    out("contact.torque.y", 105, "N.m", "Torque about the lander frame's origin, mean over the last step, world frame", 4),
    out("contact.torque.z", 106, "N.m", "Torque about the lander frame's origin, mean over the last step, world frame", 5),
    out("buffer.stroke", 107, "m", "Honeycomb crush, the deepest so far (0 in a scene without a buffer)", 6),
    out("buffer.energy", 108, "J", "Energy absorbed by the buffer (0 in a scene without a buffer)", 7),
    out("soil.energy", 109, "J", "Energy dissipated in the regolith since initialization", 8),
    out("soil.sinkage", 110, "m", "Deepest penetration so far of the lander below the undisturbed surface", 9),
    out("energy.residual", 111, "J", "Energy-ledger residual since initialization (stored + dissipated - work put in)", 10),
    iout("bonds.broken", 201, "Bonds broken so far", 0),
    iout("particles.active", 202, "Particles the engine integrates (neither fixed nor asleep)", 1),
    iout("dem.substeps", 203, "DEM steps taken in the last communication step", 2),
    par("scene", 301, Kind::String, None, Start::String(DEFAULT_SCENE), None, None, "Scene: a scene file's path (.toml, see scenes/ in the source) or a built-in scene: cobweb-lander (the study's cobweb-buffered lander over a regolith bed; default), cobweb-lander-tiny (the same, small), footpad-regolith (a rigid footpad, no buffer), footpad-regolith-tiny, hex-block (a honeycomb specimen on a rigid floor, the lander as platen), four-leg-lander (four rigid feet on regolith), four-leg-cobweb-lander (the same feet, each with cobweb-lander-tiny's buffer)", Slot::Scene),
    par("fidelity", 302, Kind::Enumeration, None, Start::Integer(2), None, None, "Model level of every scene: analytic (calibrated laws), coarse (DEM) or fine (DEM on the study's graded bed)", Slot::Fidelity),
    par("slope", 303, Kind::Real, Some("deg"), Start::Real(0.0), Some(-30.0), Some(30.0), "Terrain slope, tilting the terrain about the world y axis", Slot::Slope),
    par("gravity", 304, Kind::Real, Some("m/s2"), Start::Real(1.62), Some(0.0), Some(30.0), "Gravity, pointing down the world z axis (0 only for a scene without a bed: hex-block)", Slot::Gravity),
    par("seed", 305, Kind::Integer, None, Start::Integer(1), Some(0.0), None, "Random seed of the regolith bed", Slot::Seed),
    par("threads", 306, Kind::Integer, None, Start::Integer(0), Some(0.0), Some(256.0), "Worker threads of this instance (0: all cores); results do not depend on it", Slot::Threads),
];

/// Names of the Real outputs, in [`Slot::RealOutput`] order.
pub fn real_outputs(o: &crate::coupling::Outputs) -> [f64; 11] {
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
pub fn integer_outputs(o: &crate::coupling::Outputs) -> [i32; 3] {
    let c = |x: u64| x.min(i32::MAX as u64) as i32;
    [c(o.bonds_broken), c(o.particles_active), c(o.substeps)]
}

/// The variable with this value reference.
pub fn find(vr: u32) -> Option<&'static Variable> {
    VARIABLES
        .binary_search_by_key(&vr, |v| v.vr)
        .ok()
        .map(|i| &VARIABLES[i])
}

/// The variable with this name.
pub fn by_name(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// A Real as XML writes it: the shortest text that reads back to the same f64.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// `modelDescription.xml` for this GUID; deterministic (no date), so it can be checked in.
pub fn model_description_xml(guid: &str) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_NAME}" guid="{}" description="{}" author="Touchdown contributors" version="{}" license="MIT OR Apache-2.0" generationTool="Touchdown fmu_build" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        esc(guid),
        esc("DEM contact model of a lunar lander's crushable honeycomb buffer and footpads on regolith: give it the lander's pose and twist, it gives back the contact wrench"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
    );
    let _ = writeln!(w, "  <UnitDefinitions>");
    for (name, e, factor) in UNITS {
        let mut attrs = String::new();
        for (k, label) in ["kg", "m", "s", "rad"].iter().enumerate() {
            if e[k] != 0 {
                let _ = write!(attrs, r#" {label}="{}""#, e[k]);
            }
        }
        if *factor != 1.0 {
            let _ = write!(attrs, r#" factor="{}""#, real(*factor));
        }
        let _ = writeln!(w, r#"    <Unit name="{}">"#, esc(name));
        let _ = writeln!(w, "      <BaseUnit{attrs}/>");
        let _ = writeln!(w, "    </Unit>");
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
    let _ = writeln!(w, "  <TypeDefinitions>");
    let _ = writeln!(w, r#"    <SimpleType name="Fidelity">"#);
    let _ = writeln!(w, "      <Enumeration>");
    for (name, value, d) in FIDELITY_ITEMS {
        let _ = writeln!(
            w,
            r#"        <Item name="{name}" value="{value}" description="{}"/>"#,
            esc(d)
        );
    }
    let _ = writeln!(w, "      </Enumeration>");
    let _ = writeln!(w, "    </SimpleType>");
    let _ = writeln!(w, "  </TypeDefinitions>");
    let _ = writeln!(w, "  <LogCategories>");
    for (name, d) in LOG_CATEGORIES {
        let _ = writeln!(
            w,
            r#"    <Category name="{name}" description="{}"/>"#,
            esc(d)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="0.0" stopTime="0.1" stepSize="0.001"/>"#
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, var) in VARIABLES.iter().enumerate() {
        let causality = match var.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        let variability = match var.variability {
            Variability::Fixed => "fixed",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        };
        let initial = if var.causality == Causality::Parameter {
            r#" initial="exact""#
        } else {
            ""
        };
        let _ = writeln!(w, "    <!-- index {} -->", i + 1);
        let _ = writeln!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{causality}" variability="{variability}"{initial}>"#,
            esc(var.name),
            var.vr,
            esc(var.description)
        );
        let mut attrs = String::new();
        if var.kind == Kind::Enumeration {
            attrs.push_str(r#" declaredType="Fidelity""#);
        }
        if let Some(u) = var.unit {
            let _ = write!(attrs, r#" unit="{}""#, esc(u));
        }
        let fmt_bound = |x: f64| match var.kind {
            Kind::Real => real(x),
            _ => format!("{}", x as i64),
        };
        if let Some(m) = var.min {
            let _ = write!(attrs, r#" min="{}""#, fmt_bound(m));
        }
        if let Some(m) = var.max {
            let _ = write!(attrs, r#" max="{}""#, fmt_bound(m));
        }
        match var.start {
            Start::Real(s) => {
                let _ = write!(attrs, r#" start="{}""#, real(s));
            }
            Start::Integer(s) => {
                let _ = write!(attrs, r#" start="{s}""#);
            }
            Start::String(s) => {
                let _ = write!(attrs, r#" start="{}""#, esc(s));
            }
            Start::None => {}
        }
        let _ = writeln!(w, "      <{}{attrs}/>", var.kind.name());
        let _ = writeln!(w, "    </ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let _ = writeln!(w, "    <Outputs>");
    // No output depends on an input at the same communication point: the outputs are the
    // means over the step just taken (a one-step delay), hence the empty dependency lists.
    for (i, var) in VARIABLES.iter().enumerate() {
        if var.causality == Causality::Output {
            let _ = writeln!(w, r#"      <Unknown index="{}" dependencies=""/>"#, i + 1);
        }
    }
    let _ = writeln!(w, "    </Outputs>");
    let _ = writeln!(w, "    <InitialUnknowns>");
    for (i, var) in VARIABLES.iter().enumerate() {
        if var.causality == Causality::Output {
            let _ = writeln!(w, r#"      <Unknown index="{}"/>"#, i + 1);
        }
    }
    let _ = writeln!(w, "    </InitialUnknowns>");
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// 64-bit FNV-1a from a given offset basis.
fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

/// The model's GUID: a hash of the model description (GUID left out), so that any change
/// to the interface gives a new one and an old binary refuses a new XML.
pub fn guid() -> &'static str {
    static GUID: OnceLock<String> = OnceLock::new();
    GUID.get_or_init(|| {
        let body = model_description_xml("");
        let a = fnv1a(body.as_bytes(), 0xcbf2_9ce4_8422_2325);
        let b = fnv1a(body.as_bytes(), 0x6c62_272e_07bb_0142);
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            a >> 32,
            (a >> 16) & 0xffff,
            a & 0xffff,
            b >> 48,
            b & 0xffff_ffff_ffff
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn value_references_unique_and_sorted() {
        let mut seen = HashSet::new();
        for w in VARIABLES.windows(2) {
            assert!(
                w[0].vr < w[1].vr,
                "{} and {} out of order",
                w[0].name,
                w[1].name
            );
        }
        for v in VARIABLES {
            assert!(seen.insert(v.vr), "value reference {} used twice", v.vr);
            assert_eq!(find(v.vr), Some(v));
        }
        let names: HashSet<_> = VARIABLES.iter().map(|v| v.name).collect();
        assert_eq!(names.len(), VARIABLES.len(), "a name is used twice");
    }

    #[test]
    fn units_defined_and_types_legal() {
        for v in VARIABLES {
            if let Some(u) = v.unit {
                assert!(
                    UNITS.iter().any(|(n, _, _)| *n == u),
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
        for v in VARIABLES.iter().filter(|v| v.kind == Kind::Enumeration) {
            let Start::Integer(s) = v.start else {
                panic!("{}: enumeration start must be an item value", v.name)
            };
            assert!(FIDELITY_ITEMS.iter().any(|(_, val, _)| *val == s));
        }
    }

    #[test]
    fn guid_is_stable_and_braced() {
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert!(model_description_xml(g).contains(g));
    }
}
