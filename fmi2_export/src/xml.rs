//! `modelDescription.xml` from a model's description and variable table, and the GUID hashed from it.

use std::fmt::Write;
use std::sync::OnceLock;

use crate::table::{Causality, Kind, Start, Variability, Variable};

/// A unit: name, SI base-unit exponents (kg, m, s, rad), factor to the base units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Name, as variables give it.
    pub name: &'static str,
    /// Exponents of kg, m, s and rad.
    pub exponents: [i32; 4],
    /// Factor to the base units.
    pub factor: f64,
}

impl Unit {
    /// A unit `factor` times the base units of these exponents.
    pub const fn new(name: &'static str, exponents: [i32; 4], factor: f64) -> Self {
        Self {
            name,
            exponents,
            factor,
        }
    }

    /// A unit that is a product of base units (factor 1).
    pub const fn base(name: &'static str, exponents: [i32; 4]) -> Self {
        Self::new(name, exponents, 1.0)
    }
}

/// An enumeration type: its name and items (name, value, description).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Enumeration {
    /// Type name, as [`Kind::Enumeration`] names it.
    pub name: &'static str,
    /// Items: name, value, description.
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// Everything `modelDescription.xml` says of an FMU; a `static` of each FMU crate.
#[derive(Debug)]
pub struct Description<S: 'static> {
    /// modelName.
    pub model_name: &'static str,
    /// modelIdentifier: the library's file name without `.so`.
    pub model_identifier: &'static str,
    /// The model's description attribute.
    pub description: &'static str,
    /// The model's version attribute.
    pub version: &'static str,
    /// canInterpolateInputs: whether fmi2SetRealInputDerivatives takes first derivatives.
    pub can_interpolate_inputs: bool,
    /// DefaultExperiment: start time, stop time, step size (s).
    pub default_experiment: (f64, f64, f64),
    /// UnitDefinitions.
    pub units: &'static [Unit],
    /// TypeDefinitions (enumerations only).
    pub enumerations: &'static [Enumeration],
    /// LogCategories: name and description; the first three must be logEvents,
    /// logStatusWarning and logStatusError (see [`crate::LOG_EVENTS`]).
    pub log_categories: &'static [(&'static str, &'static str)],
    /// Every variable, in value-reference order (which is also their order in the XML).
    pub variables: &'static [Variable<S>],
    /// Whether `'` is written `&apos;` in attributes. Either is valid XML; the choice stays
    /// with each FMU because its GUID hashes the text.
    pub escape_apostrophe: bool,
    /// The GUID, computed once; give `OnceLock::new()`.
    pub guid_cell: OnceLock<String>,
}

impl<S> Description<S> {
    /// The variable with this value reference.
    pub fn find(&self, vr: u32) -> Option<&'static Variable<S>> {
        crate::table::find(self.variables, vr)
    }

    /// The variable with this name.
    pub fn by_name(&self, name: &str) -> Option<&'static Variable<S>> {
        crate::table::by_name(self.variables, name)
    }

    /// The model's GUID: a hash of the model description (GUID left out), so that any
    /// change to the interface gives a new one and an old binary refuses a new XML.
    pub fn guid(&self) -> &str {
        self.guid_cell.get_or_init(|| guid_of(&self.xml("")))
    }

    fn esc(&self, s: &str) -> String {
        let mut o = String::with_capacity(s.len());
        for c in s.chars() {
            match c {
                '&' => o.push_str("&amp;"),
                '<' => o.push_str("&lt;"),
                '>' => o.push_str("&gt;"),
                '"' => o.push_str("&quot;"),
                '\'' if self.escape_apostrophe => o.push_str("&apos;"),
                c => o.push(c),
            }
        }
        o
    }

    /// `modelDescription.xml` with the model's GUID.
    pub fn model_description(&self) -> String {
        self.xml(self.guid())
    }

    /// `modelDescription.xml` with this GUID; deterministic (no date), so it can be
    /// checked in.
    pub fn xml(&self, guid: &str) -> String {
        let mut x = String::new();
        let w = &mut x;
        let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
        let _ = writeln!(
            w,
            r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="Touchdown contributors" version="{}" license="MIT OR Apache-2.0" generationTool="Touchdown fmu_build" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
            self.model_name,
            self.esc(guid),
            self.esc(self.description),
            self.version,
        );
        let _ = writeln!(
            w,
            r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="{}" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
            self.model_identifier, self.can_interpolate_inputs
        );
        let _ = writeln!(w, "  <UnitDefinitions>");
        for u in self.units {
            let mut attrs = String::new();
            for (k, label) in ["kg", "m", "s", "rad"].iter().enumerate() {
                if u.exponents[k] != 0 {
                    let _ = write!(attrs, r#" {label}="{}""#, u.exponents[k]);
                }
            }
            if u.factor != 1.0 {
                let _ = write!(attrs, r#" factor="{}""#, real(u.factor));
            }
            let _ = writeln!(w, r#"    <Unit name="{}">"#, self.esc(u.name));
            let _ = writeln!(w, "      <BaseUnit{attrs}/>");
            let _ = writeln!(w, "    </Unit>");
        }
        let _ = writeln!(w, "  </UnitDefinitions>");
        if !self.enumerations.is_empty() {
            let _ = writeln!(w, "  <TypeDefinitions>");
            for e in self.enumerations {
                let _ = writeln!(w, r#"    <SimpleType name="{}">"#, self.esc(e.name));
                let _ = writeln!(w, "      <Enumeration>");
                for (name, value, d) in e.items {
                    let _ = writeln!(
                        w,
                        r#"        <Item name="{name}" value="{value}" description="{}"/>"#,
                        self.esc(d)
                    );
                }
                let _ = writeln!(w, "      </Enumeration>");
                let _ = writeln!(w, "    </SimpleType>");
            }
            let _ = writeln!(w, "  </TypeDefinitions>");
        }
        let _ = writeln!(w, "  <LogCategories>");
        for (name, d) in self.log_categories {
            let _ = writeln!(
                w,
                r#"    <Category name="{name}" description="{}"/>"#,
                self.esc(d)
            );
        }
        let _ = writeln!(w, "  </LogCategories>");
        let (start, stop, step) = self.default_experiment;
        let _ = writeln!(
            w,
            r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
            real(start),
            real(stop),
            real(step)
        );
        let _ = writeln!(w, "  <ModelVariables>");
        for (i, var) in self.variables.iter().enumerate() {
            self.variable(w, i, var);
        }
        let _ = writeln!(w, "  </ModelVariables>");
        let _ = writeln!(w, "  <ModelStructure>");
        let _ = writeln!(w, "    <Outputs>");
        // No output depends on an input at the same communication point: the outputs
        // follow from the state the last step left (a one-step delay), hence the empty
        // dependency lists and no algebraic loop between two such FMUs.
        for (i, var) in self.variables.iter().enumerate() {
            if var.causality == Causality::Output {
                let _ = writeln!(w, r#"      <Unknown index="{}" dependencies=""/>"#, i + 1);
            }
        }
        let _ = writeln!(w, "    </Outputs>");
        let _ = writeln!(w, "    <InitialUnknowns>");
        for (i, var) in self.variables.iter().enumerate() {
            if var.causality == Causality::Output {
                let _ = writeln!(w, r#"      <Unknown index="{}"/>"#, i + 1);
            }
        }
        let _ = writeln!(w, "    </InitialUnknowns>");
        let _ = writeln!(w, "  </ModelStructure>");
        let _ = writeln!(w, "</fmiModelDescription>");
        x
    }

    fn variable(&self, w: &mut String, i: usize, var: &Variable<S>) {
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
            self.esc(var.name),
            var.vr,
            self.esc(var.description)
        );
        let mut attrs = String::new();
        if let Kind::Enumeration(t) = var.kind {
            let _ = write!(attrs, r#" declaredType="{}""#, self.esc(t));
        }
        if let Some(u) = var.unit {
            let _ = write!(attrs, r#" unit="{}""#, self.esc(u));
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
            Start::Boolean(s) => {
                let _ = write!(attrs, r#" start="{s}""#);
            }
            Start::String(s) => {
                let _ = write!(attrs, r#" start="{}""#, self.esc(s));
            }
            Start::None => {}
        }
        let _ = writeln!(w, "      <{}{attrs}/>", var.kind.name());
        let _ = writeln!(w, "    </ScalarVariable>");
    }
}

/// A Real as XML writes it: the shortest text that reads back to the same f64.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// 64-bit FNV-1a from a given offset basis.
/// A GUID hashed from a model description's text written with an empty GUID: what
/// [`Description::guid`] gives for the model's own XML, and what a variant of that XML (other
/// start values, packed with the same binary) gets as its own GUID.
pub fn guid_of(body: &str) -> String {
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
}

fn fnv1a(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}
