//! The variable table: every variable of LanderBody once, and `modelDescription.xml` from it.

use std::fmt::Write;
use std::sync::OnceLock;

/// The library's file name without `.so`, which importers derive from `modelIdentifier`.
pub const MODEL_IDENTIFIER: &str = "lander_body";
/// The model's name.
pub const MODEL_NAME: &str = "LanderBody";
/// Logging categories, in the order of `LogCategories`.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    (
        "logEvents",
        "Lifecycle: instantiation, initialization, reset",
    ),
    ("logStatusWarning", "Calls that return fmi2Warning"),
    (
        "logStatusError",
        "Calls that return fmi2Error or fmi2Fatal (always logged)",
    ),
];
/// Category index of `logEvents`.
pub const LOG_EVENTS: usize = 0;
/// Category index of `logStatusWarning`.
pub const LOG_WARNING: usize = 1;
/// Category index of `logStatusError`.
pub const LOG_ERROR: usize = 2;

/// Units: name and SI base-unit exponents (kg, m, s, rad).
pub const UNITS: &[(&str, [i32; 4])] = &[
    ("kg", [1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("rad/s", [0, 0, -1, 1]),
    ("N", [1, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
];

/// Causality of a variable (all are Reals).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization, fixed afterwards.
    Parameter,
    /// Set by the master every step.
    Input,
    /// Computed by the FMU.
    Output,
}

/// Where a variable's value lives in an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Slot {
    /// Index into the parameters, see the `P_*` constants.
    Param(usize),
    /// Index into the inputs: force x, y, z, torque x, y, z.
    Input(usize),
    /// Index into the outputs: pos 3, rot (w, x, y, z), vel 3, omega 3.
    Output(usize),
}

/// Parameter slots.
pub const P_MASS: usize = 0;
/// First of the three principal moments of inertia.
pub const P_INERTIA: usize = 1;
/// First of the three start position coordinates.
pub const P_POS: usize = 4;
/// First of the four start quaternion components (w, x, y, z).
pub const P_ROT: usize = 7;
/// First of the three start velocity components.
pub const P_VEL: usize = 11;
/// First of the three start angular velocity components.
pub const P_OMEGA: usize = 14;
/// Gravity.
pub const P_GRAVITY: usize = 17;
/// Number of parameters.
pub const N_PARAMS: usize = 18;
/// Number of inputs.
pub const N_INPUTS: usize = 6;
/// Number of outputs.
pub const N_OUTPUTS: usize = 13;

/// One variable of the FMU; all are Reals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Structured name.
    pub name: &'static str,
    /// Value reference, unique.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Unit, one of [`UNITS`].
    pub unit: Option<&'static str>,
    /// Start value (none for outputs, which are calculated).
    pub start: Option<f64>,
    /// Smallest allowed value.
    pub min: Option<f64>,
    /// What it means.
    pub description: &'static str,
    /// Where it lives.
    pub slot: Slot,
}

const fn out(
    name: &'static str,
    vr: u32,
    unit: Option<&'static str>,
    d: &'static str,
    i: usize,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Output,
        unit,
        start: None,
        min: None,
        description: d,
        slot: Slot::Output(i),
    }
}

const fn input(
    name: &'static str,
    vr: u32,
    unit: &'static str,
    d: &'static str,
    i: usize,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Input,
        unit: Some(unit),
        start: Some(0.0),
        min: None,
        description: d,
        slot: Slot::Input(i),
    }
}

const fn par(
    name: &'static str,
    vr: u32,
    unit: Option<&'static str>,
    start: f64,
    min: Option<f64>,
    d: &'static str,
    i: usize,
) -> Variable {
    Variable {
        name,
        vr,
        causality: Causality::Parameter,
        unit,
        start: Some(start),
        min,
        description: d,
        slot: Slot::Param(i),
    }
}

// The start values are the study's lander as examples/land.py chooses it by default (the
// cobweb-lander scene, as footpad-regolith, has a 0.1 m footprint): 4 kPa on the footprint
// under lunar gravity, a solid cylinder of its radius and twice its height, at Touchdown's
// start pose, 3.6 m/s down. They
// make the SSP system land even where a master applies no parameter set.
const MASS: f64 = 77.57018897752576;
const IXX: f64 = 0.45249276903556696;
const IZZ: f64 = 0.3878509448876289;
const START_Z: f64 = 0.0105;

/// Every variable, in value-reference order (which is also their order in the XML). The
/// outputs share Touchdown's input value references and the inputs its output ones, for
/// readers who compare the two tables; connections go by name.
#[rustfmt::skip]
pub const VARIABLES: &[Variable] = &[
    out("lander.pos.x", 1, Some("m"), "Position of the centre of mass (the lander frame's origin), world frame", 0),
    out("lander.pos.y", 2, Some("m"), "Position of the centre of mass (the lander frame's origin), world frame", 1),
    out("lander.pos.z", 3, Some("m"), "Position of the centre of mass (the lander frame's origin), world frame (z up)", 2),
    out("lander.rot.w", 4, None, "Orientation: unit quaternion, lander to world, scalar part", 3),
    out("lander.rot.x", 5, None, "Orientation: unit quaternion, lander to world, vector part", 4),
    out("lander.rot.y", 6, None, "Orientation: unit quaternion, lander to world, vector part", 5),
    out("lander.rot.z", 7, None, "Orientation: unit quaternion, lander to world, vector part", 6),
    out("lander.vel.x", 8, Some("m/s"), "Velocity of the centre of mass, world frame", 7),
    out("lander.vel.y", 9, Some("m/s"), "Velocity of the centre of mass, world frame", 8),
    out("lander.vel.z", 10, Some("m/s"), "Velocity of the centre of mass, world frame", 9),
    out("lander.omega.x", 11, Some("rad/s"), "Angular velocity, world frame", 10),
    out("lander.omega.y", 12, Some("rad/s"), "Angular velocity, world frame", 11),
    out("lander.omega.z", 13, Some("rad/s"), "Angular velocity, world frame", 12),
    input("contact.force.x", 101, "N", "External force on the lander (besides gravity), mean over the coming step, world frame", 0),
    input("contact.force.y", 102, "N", "External force on the lander (besides gravity), mean over the coming step, world frame", 1),
    input("contact.force.z", 103, "N", "External force on the lander (besides gravity), mean over the coming step, world frame", 2),
    input("contact.torque.x", 104, "N.m", "External torque about the centre of mass, mean over the coming step, world frame", 3),
    input("contact.torque.y", 105, "N.m", "External torque about the centre of mass, mean over the coming step, world frame", 4),
    input("contact.torque.z", 106, "N.m", "External torque about the centre of mass, mean over the coming step, world frame", 5),
    par("mass", 301, Some("kg"), MASS, Some(0.0), "Mass (must be positive)", P_MASS),
    par("inertia.xx", 302, Some("kg.m2"), IXX, Some(0.0), "Principal moment of inertia about the body x axis (positive; the three obey the triangle inequality)", P_INERTIA),
    par("inertia.yy", 303, Some("kg.m2"), IXX, Some(0.0), "Principal moment of inertia about the body y axis", P_INERTIA + 1),
    par("inertia.zz", 304, Some("kg.m2"), IZZ, Some(0.0), "Principal moment of inertia about the body z axis", P_INERTIA + 2),
    par("start.pos.x", 305, Some("m"), 0.0, None, "Initial position of the centre of mass, world frame", P_POS),
    par("start.pos.y", 306, Some("m"), 0.0, None, "Initial position of the centre of mass, world frame", P_POS + 1),
    par("start.pos.z", 307, Some("m"), START_Z, None, "Initial position of the centre of mass, world frame (Touchdown's start: the lander's lowest point 0.5 mm above the bed)", P_POS + 2),
    par("start.rot.w", 308, None, 1.0, None, "Initial orientation, lander to world: quaternion (normalized at initialization; its length must be 1 within 1e-3)", P_ROT),
    par("start.rot.x", 309, None, 0.0, None, "Initial orientation, vector part", P_ROT + 1),
    par("start.rot.y", 310, None, 0.0, None, "Initial orientation, vector part", P_ROT + 2),
    par("start.rot.z", 311, None, 0.0, None, "Initial orientation, vector part", P_ROT + 3),
    par("start.vel.x", 312, Some("m/s"), 0.0, None, "Initial velocity, world frame", P_VEL),
    par("start.vel.y", 313, Some("m/s"), 0.0, None, "Initial velocity, world frame", P_VEL + 1),
    par("start.vel.z", 314, Some("m/s"), -3.6, None, "Initial velocity, world frame (the study's 3.6 m/s touchdown)", P_VEL + 2),
    par("start.omega.x", 315, Some("rad/s"), 0.0, None, "Initial angular velocity, world frame", P_OMEGA),
    par("start.omega.y", 316, Some("rad/s"), 0.0, None, "Initial angular velocity, world frame", P_OMEGA + 1),
    par("start.omega.z", 317, Some("rad/s"), 0.0, None, "Initial angular velocity, world frame", P_OMEGA + 2),
    par("gravity", 318, Some("m/s2"), 1.62, None, "Gravity, pointing down the world z axis (Touchdown's parameter of the same name)", P_GRAVITY),
];

/// The variable with this value reference.
pub fn find(vr: u32) -> Option<&'static Variable> {
    VARIABLES
        .binary_search_by_key(&vr, |v| v.vr)
        .ok()
        .map(|i| &VARIABLES[i])
}

/// The parameters' start values, by slot.
pub fn start_params() -> [f64; N_PARAMS] {
    let mut p = [0.0; N_PARAMS];
    for v in VARIABLES {
        if let (Slot::Param(i), Some(s)) = (v.slot, v.start) {
            p[i] = s;
        }
    }
    p
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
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
        esc("The lander as a 6-DOF rigid body: give it the contact wrench, it gives back its pose and twist (Touchdown.fmu's inputs, by name)"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#
    );
    let _ = writeln!(w, "  <UnitDefinitions>");
    for (name, e) in UNITS {
        let mut attrs = String::new();
        for (k, label) in ["kg", "m", "s", "rad"].iter().enumerate() {
            if e[k] != 0 {
                let _ = write!(attrs, r#" {label}="{}""#, e[k]);
            }
        }
        let _ = writeln!(w, r#"    <Unit name="{}">"#, esc(name));
        let _ = writeln!(w, "      <BaseUnit{attrs}/>");
        let _ = writeln!(w, "    </Unit>");
    }
    let _ = writeln!(w, "  </UnitDefinitions>");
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
        r#"  <DefaultExperiment startTime="0.0" stopTime="0.1" stepSize="0.0001"/>"#
    );
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, var) in VARIABLES.iter().enumerate() {
        let (causality, variability, initial) = match var.causality {
            Causality::Parameter => ("parameter", "fixed", r#" initial="exact""#),
            Causality::Input => ("input", "continuous", ""),
            Causality::Output => ("output", "continuous", ""),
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
        if let Some(u) = var.unit {
            let _ = write!(attrs, r#" unit="{}""#, esc(u));
        }
        if let Some(m) = var.min {
            let _ = write!(attrs, r#" min="{m:?}""#);
        }
        if let Some(s) = var.start {
            let _ = write!(attrs, r#" start="{s:?}""#);
        }
        let _ = writeln!(w, "      <Real{attrs}/>");
        let _ = writeln!(w, "    </ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let _ = writeln!(w, "    <Outputs>");
    // The pose and twist at a communication point follow from the state alone: an input
    // set at t acts over the step that starts there, so no output depends on an input
    // directly (no algebraic loop with Touchdown, whose outputs do not either).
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
    fn table_is_sound() {
        for w in VARIABLES.windows(2) {
            assert!(
                w[0].vr < w[1].vr,
                "{} and {} out of order",
                w[0].name,
                w[1].name
            );
        }
        let names: HashSet<_> = VARIABLES.iter().map(|v| v.name).collect();
        assert_eq!(names.len(), VARIABLES.len(), "a name is used twice");
        let mut slots = HashSet::new();
        for v in VARIABLES {
            assert!(slots.insert(v.slot), "{}: slot used twice", v.name);
            assert_eq!(find(v.vr), Some(v));
            if let Some(u) = v.unit {
                assert!(UNITS.iter().any(|(n, _)| *n == u), "{}: unit {u}", v.name);
            }
            assert_eq!(
                v.start.is_none(),
                v.causality == Causality::Output,
                "{}",
                v.name
            );
            let (n, i) = match v.slot {
                Slot::Param(i) => (N_PARAMS, i),
                Slot::Input(i) => (N_INPUTS, i),
                Slot::Output(i) => (N_OUTPUTS, i),
            };
            assert!(i < n, "{}: slot out of range", v.name);
        }
        assert_eq!(slots.len(), N_PARAMS + N_INPUTS + N_OUTPUTS);
    }

    #[test]
    fn default_lander_is_the_land_py_one() {
        // examples/land.py: mass = 4 kPa * pi r^2 / g on the 0.1 m pad, a solid cylinder
        // of radius r and height 2 r.
        let r: f64 = 0.1;
        let m = 4000.0 * std::f64::consts::PI * r * r / 1.62;
        assert_eq!(MASS, m);
        let hgt = 2.0 * r;
        assert_eq!(IXX, m * (3.0 * r * r + hgt * hgt) / 12.0);
        assert_eq!(IZZ, 0.5 * m * (r * r));
    }
}
