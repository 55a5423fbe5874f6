//! modelDescription.xml: the checked-in copy equals the generated one, and the rules the
//! validators miss (FMI-NOTES.md) hold on the XML itself.

use std::collections::{HashMap, HashSet};

use touchdown_fmu::variables::{DESCRIPTION, MODEL_IDENTIFIER};

const CHECKED_IN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../modelDescription/modelDescription.xml"
);

fn xml() -> String {
    DESCRIPTION.model_description()
}

#[test]
fn checked_in_copy_matches_the_variable_table() {
    let on_disk = std::fs::read_to_string(CHECKED_IN).expect("modelDescription.xml is checked in");
    assert!(
        on_disk == xml(),
        "modelDescription/modelDescription.xml differs from the variable table: run \
         `cargo run --release -p fmu_build -- --update-xml` and commit the result"
    );
}

struct Md {
    vars: Vec<HashMap<String, String>>,
    /// Per variable: the type element's name and attributes.
    types: Vec<(String, HashMap<String, String>)>,
    units: HashSet<String>,
    enum_items: HashMap<String, HashSet<i64>>,
    outputs: Vec<(usize, Option<String>)>,
    initial: Vec<usize>,
    cs: HashMap<String, String>,
}

fn attrs(n: roxmltree::Node) -> HashMap<String, String> {
    n.attributes()
        .map(|a| (a.name().to_string(), a.value().to_string()))
        .collect()
}

fn parse(text: &str) -> Md {
    let doc = roxmltree::Document::parse(text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "fmiModelDescription");
    let child = |name: &str| root.children().find(|c| c.tag_name().name() == name);
    let mut md = Md {
        vars: vec![],
        types: vec![],
        units: HashSet::new(),
        enum_items: HashMap::new(),
        outputs: vec![],
        initial: vec![],
        cs: attrs(child("CoSimulation").expect("CoSimulation element")),
    };
    if let Some(u) = child("UnitDefinitions") {
        for unit in u.children().filter(|c| c.is_element()) {
            assert!(
                md.units.insert(unit.attribute("name").unwrap().to_string()),
                "unit defined twice"
            );
        }
    }
    if let Some(t) = child("TypeDefinitions") {
        for st in t.children().filter(|c| c.is_element()) {
            let items: HashSet<i64> = st
                .descendants()
                .filter(|d| d.tag_name().name() == "Item")
                .map(|d| d.attribute("value").unwrap().parse().unwrap())
                .collect();
            md.enum_items
                .insert(st.attribute("name").unwrap().to_string(), items);
        }
    }
    for sv in child("ModelVariables")
        .unwrap()
        .children()
        .filter(|c| c.is_element())
    {
        md.vars.push(attrs(sv));
        let t = sv
            .children()
            .find(|c| c.is_element())
            .expect("a type element");
        md.types.push((t.tag_name().name().to_string(), attrs(t)));
    }
    let ms = child("ModelStructure").unwrap();
    for sec in ms.children().filter(|c| c.is_element()) {
        for u in sec.children().filter(|c| c.is_element()) {
            let index: usize = u.attribute("index").unwrap().parse().unwrap();
            match sec.tag_name().name() {
                "Outputs" => md
                    .outputs
                    .push((index, u.attribute("dependencies").map(str::to_string))),
                "InitialUnknowns" => md.initial.push(index),
                other => panic!("unexpected ModelStructure/{other}"),
            }
        }
    }
    md
}

#[test]
fn model_identifier_is_the_library_name() {
    let md = parse(&xml());
    assert_eq!(md.cs["modelIdentifier"], MODEL_IDENTIFIER);
    // The cdylib is lib<package>.so (no [lib] name), and the packer stores it under the
    // name importers derive from modelIdentifier.
    let manifest = include_str!("../Cargo.toml");
    let package = manifest
        .lines()
        .find(|l| l.trim_start().starts_with("name"))
        .and_then(|l| l.split('"').nth(1))
        .expect("a package name");
    let lib = manifest.split("[lib]").nth(1).expect("a [lib] section");
    let lib = lib.split("\n[").next().unwrap();
    assert!(
        !lib.lines().any(|l| l.trim_start().starts_with("name")),
        "the [lib] section renames the library; the packer reads lib{package}.so"
    );
    // The packer asks platforms.rs for `lib<crate>.so` of the crate it names.
    let packer = include_str!("../../fmu_build/src/main.rs");
    let platforms = include_str!("../../fmu_build/src/platforms.rs");
    assert!(
        packer.contains(&format!("linux64(&root, &target, \"{package}\")"))
            && platforms.contains("format!(\"lib{krate}.so\")"),
        "fmu_build does not pack lib{package}.so"
    );
    assert!(
        packer.contains("format!(\"binaries/linux64/{}.so\", vars::MODEL_IDENTIFIER)"),
        "fmu_build does not name the library after modelIdentifier {MODEL_IDENTIFIER}"
    );
    // The schema spells it this way; the dictionary spelling fails validation.
    assert!(!xml().contains("canRunAsynchronously"));
    for flag in [
        "canHandleVariableCommunicationStepSize",
        "canGetAndSetFMUstate",
        "canSerializeFMUstate",
    ] {
        assert_eq!(md.cs[flag], "true", "{flag}");
    }
}

#[test]
fn value_references_are_unique() {
    let md = parse(&xml());
    let mut seen = HashMap::new();
    for v in &md.vars {
        if let Some(other) = seen.insert(v["valueReference"].clone(), v["name"].clone()) {
            panic!(
                "{} and {other} share value reference {}",
                v["name"], v["valueReference"]
            );
        }
    }
}

#[test]
fn enumeration_starts_are_items_and_units_are_defined() {
    let md = parse(&xml());
    for (v, (ty, a)) in md.vars.iter().zip(&md.types) {
        if ty == "Enumeration" {
            let items = &md.enum_items[&a["declaredType"]];
            let start: i64 = a["start"]
                .parse()
                .expect("an Enumeration start is an item value, not a name");
            assert!(
                items.contains(&start),
                "{}: start {start} is not an item",
                v["name"]
            );
        }
        if let Some(u) = a.get("unit") {
            assert!(
                md.units.contains(u),
                "{}: unit {u} is not in UnitDefinitions",
                v["name"]
            );
        }
        if ty == "Real" && v["causality"] != "output" {
            assert!(a.contains_key("start"), "{} needs a start", v["name"]);
        }
        if ty == "Integer" && v["causality"] == "output" {
            assert_eq!(
                v["variability"], "discrete",
                "{}: Integer outputs must be discrete",
                v["name"]
            );
        }
    }
}

#[test]
fn outputs_and_initial_unknowns_are_complete_and_in_order() {
    let md = parse(&xml());
    let outputs: Vec<usize> = md
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v["causality"] == "output")
        .map(|(i, _)| i + 1)
        .collect();
    let listed: Vec<usize> = md.outputs.iter().map(|o| o.0).collect();
    assert_eq!(
        listed, outputs,
        "ModelStructure/Outputs: one entry per output, in variable order"
    );
    let calculated: Vec<usize> = outputs
        .iter()
        .copied()
        .filter(|&i| {
            md.vars[i - 1]
                .get("initial")
                .is_none_or(|s| s == "calculated")
        })
        .collect();
    assert_eq!(
        md.initial, calculated,
        "InitialUnknowns must list every calculated output, in order"
    );
    for (i, deps) in &md.outputs {
        for d in deps.iter().flat_map(|d| d.split_whitespace()) {
            let d: usize = d.parse().unwrap();
            assert!(
                d >= 1 && d <= md.vars.len(),
                "output {i}: dependency {d} out of range"
            );
            assert_ne!(
                md.vars[d - 1]["causality"],
                "output",
                "output {i} depends on an output"
            );
        }
    }
}

#[test]
fn every_design_variable_is_there_with_its_unit() {
    let md = parse(&xml());
    let by_name: HashMap<&str, usize> = md
        .vars
        .iter()
        .enumerate()
        .map(|(i, v)| (v["name"].as_str(), i))
        .collect();
    let want = [
        ("lander.pos.x", "input", Some("m")),
        ("lander.rot.w", "input", None),
        ("lander.vel.z", "input", Some("m/s")),
        ("lander.omega.y", "input", Some("rad/s")),
        ("contact.force.z", "output", Some("N")),
        ("contact.torque.x", "output", Some("N.m")),
        ("buffer.stroke", "output", Some("m")),
        ("buffer.energy", "output", Some("J")),
        ("soil.energy", "output", Some("J")),
        ("soil.sinkage", "output", Some("m")),
        ("bonds.broken", "output", None),
        ("particles.active", "output", None),
        ("dem.substeps", "output", None),
        ("energy.residual", "output", Some("J")),
        ("scene", "parameter", None),
        ("fidelity", "parameter", None),
        ("slope", "parameter", Some("deg")),
        ("gravity", "parameter", Some("m/s2")),
        ("seed", "parameter", None),
        ("threads", "parameter", None),
    ];
    for (name, causality, unit) in want {
        let i = *by_name
            .get(name)
            .unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(md.vars[i]["causality"], causality, "{name}");
        assert_eq!(
            md.types[i].1.get("unit").map(String::as_str),
            unit,
            "{name}"
        );
    }
}

/// The tiny footpad's variant starts the lander where the DEM scene does (the default
/// scene's start, the study lander's at full scale, is checked in the crate's unit tests).
#[test]
fn start_pose_is_the_scenes_touchdown_pose() {
    let md = parse(&touchdown_fmu::variables::scene_variant_xml("footpad-regolith-tiny").unwrap());
    let start = |n: &str| -> f64 {
        let i = md.vars.iter().position(|v| v["name"] == n).unwrap();
        md.types[i].1["start"].parse().unwrap()
    };
    let (_, spec) =
        touchdown::scene::bed_cache::cached(&touchdown::scene::bed::FootpadParams::tiny(1), None)
            .unwrap();
    assert_eq!(
        [
            start("lander.pos.x"),
            start("lander.pos.y"),
            start("lander.pos.z")
        ],
        spec.start_pos
    );
    let q = spec.start_rot.into_inner();
    assert_eq!(
        [
            start("lander.rot.w"),
            start("lander.rot.x"),
            start("lander.rot.y"),
            start("lander.rot.z")
        ],
        [q.w, q.i, q.j, q.k]
    );
}
