//! Scene files: a scene as TOML that names only what it holds, read into a [`Scene`] (the
//! plain data of [`super::spec`]) that the builders of [`super::catalog`] turn into a world.
//!
//! A scene holds a ground (`[bed]`, a settled regolith bed, or `[floor]`, a rigid floor),
//! and on it a lander: a rigid footpad of the bed's pad radius, a crushable `[buffer]`
//! glued under the lander's plate (or, on a floor, lying on it with the lander as its
//! platen), or four feet (`[legs]`): rigid pads, or with a `[buffer]` a copy of it under
//! each (a four-legged lander with a crushable pad on each leg). The built-in scenes are such files
//! (`scenes/*.toml`, compiled in); `touchdown land --scene FILE.toml` and the FMU's `scene`
//! parameter take a path to another.
//!
//! ```toml
//! description = "a cobweb buffer of 4 spokes on the tiny bed"
//! [bed]
//! size = "tiny"             # a settled bed: tiny, full, wide, large, fine, fine-tiny, ...
//! # or lay one out (the study's stepwise-graded bed at any scale, [`CustomBed`]):
//! # pad_radius_m = 0.03     # the lander's plate
//! # container_radius_m = 0.075   # default 2.5 pad radii (5 footprints across)
//! # depth_m = 0.12          # default 4 pad radii; or, instead, size it for an impact:
//! # impact_energy_j = 500   # the sinkage that energy takes (the coarse level's bearing
//! #                         # law) plus 4 pad radii of stress bulb below it
//! # zones = [{ grain_radius_m = 0.0025, rho_m = 0.045, depth_m = 0.03 },
//! #          { grain_radius_m = 0.005 }]   # finest first; the last fills the rest
//! # raised = { radius_m = 0.05, height_m = 0.015 }  # optional: a raised middle part,
//! #                         # the study's "middle protrusion" (its rim slumps as it settles)
//! # rolling_friction = 0.2  # the grains' (default the study's 0.2): a coarse-grained bed
//! #                         # recalibrated to a finer one's bearing changes it
//! # settle_s = 3            # longest the pour settles, s simulated (default 3, as every
//! #                         # named bed): a deep bed's pour needs longer (a warning says)
//! # scale = 1.5             # with either: the level's graded bed enlarged 1.5x in radius
//! #                         # and depth about the same pad (BedSize::scaled)
//! [buffer]
//! cell_mm = 9.525           # or core = "3/8-.002" (inches, as datasheets name cores)
//! foil_mm = 0.0508
//! height_m = 0.03
//! material = "al5052-lander" # a built-in foil, or a material file (`touchdown calibrate`)
//! particles_per_side = 1
//! imperfection = 0.05
//! # time_scale = 25         # foil modulus / 25 and density x 25 (as al5052-lander is)
//! [buffer.die]              # a spider web; or outline = "FILE" (x y per line, m);
//! outer_radius_m = 0.03     # or, instead of [buffer.die], block_m = [0.06, 0.06]
//! spokes = 4
//! rings = 1
//! strand_width_m = 0.015
//! # [buffer.housing]        # optional, on a bed: the rigid housing round the buffer,
//! # radius_m = 0.034        # a wall (default: the plan's radius + 1.1 r, half the
//! # height_m = 0.015        # buffer's height, from the plate down), or
//! # mesh = "housing.stl"    # an STL mesh, origin at the plate's lower face, z up,
//! # scale = 0.001           # scaled to m (0.001: a file in mm)
//! # [buffer.footplate]      # optional, on a bed: a free rigid disk under the buffer
//! # thickness_m = 0.004
//! # mass_kg = 0.3
//! # radius_m = 0.03         # default: the lander's plate's
//! # [legs]                  # optional: four feet at (+-a, +-a), each on its own bed,
//! # half_span_m = 0.12      # each with a copy of the [buffer] if there is one
//! # [lander]                # optional: the lander's own figures (else the master sizes
//! # mass_kg = 18.75         # it from the footprint), model scale
//! # inertia_kg_m2 = [0.64, 0.65, 0.73]   # principal, about the centre of mass
//! # com_height_m = 0.282    # centre of mass above the lowest point, on the axis
//! # [similitude]            # optional: the scene is a Froude-scaled model
//! # length_scale = 0.25     # model length over full-scale length (`touchdown study`
//! #                         # takes full-scale inputs and reports at full scale)
//! ```
//!
//! Every key is checked: an unknown one, a missing one, a value out of range or a
//! combination no builder makes is refused with a message naming the key (paths in a file
//! are relative to the file's folder).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::bed::BedSize;
use super::cobweb::{Die, WebDie};
use super::core::Core;
use super::custom_bed::{CustomBed, MAX_ZONES};
use super::honeycomb::FoilMaterial;
use super::spec::{Buffer, Footplate, Ground, Housing, LanderMass, Legs, Plan, Scene, Similitude};
use crate::engine::EngineError;

/// The scene file's layout; every table refuses keys it does not know.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    description: Option<String>,
    bed: Option<RawBed>,
    floor: Option<RawFloor>,
    buffer: Option<RawBuffer>,
    legs: Option<RawLegs>,
    lander: Option<RawLander>,
    similitude: Option<RawSimilitude>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLander {
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
    com_height_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimilitude {
    length_scale: f64,
}

fn lander(l: RawLander) -> Result<LanderMass, String> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(l.mass_kg) {
        return bad(format!(
            "lander.mass_kg must be a positive mass in kg, got {}",
            l.mass_kg
        ));
    }
    if !l.inertia_kg_m2.iter().all(|&i| pos(i)) {
        return bad(format!(
            "lander.inertia_kg_m2 must be three positive moments in kg m2, got {:?}",
            l.inertia_kg_m2
        ));
    }
    let [a, b, c] = l.inertia_kg_m2;
    // Principal moments of a real body obey the triangle inequality.
    if a + b < c || b + c < a || a + c < b {
        return bad(format!(
            "lander.inertia_kg_m2 {:?}: no body has these principal moments (each must be at \
             most the sum of the other two)",
            l.inertia_kg_m2
        ));
    }
    Ok(LanderMass {
        mass: l.mass_kg,
        inertia: l.inertia_kg_m2,
        com_height: length("lander.com_height_m", l.com_height_m)?,
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBed {
    size: Option<String>,
    scale: Option<f64>,
    pad_radius_m: Option<f64>,
    container_radius_m: Option<f64>,
    depth_m: Option<f64>,
    zones: Option<Vec<RawZone>>,
    raised: Option<RawRaised>,
    rolling_friction: Option<f64>,
    impact_energy_j: Option<f64>,
    settle_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRaised {
    radius_m: f64,
    height_m: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawZone {
    grain_radius_m: f64,
    rho_m: Option<f64>,
    depth_m: Option<f64>,
}

/// The study's container: five times the footprint across.
const CONTAINER_PER_PAD: f64 = 2.5;
/// Settled depth aimed at when a file gives none, in pad radii (the fine bed's).
const DEPTH_PER_PAD: f64 = 4.0;

/// A bed by name (`size`) or laid out by the file (`pad_radius_m` and `zones`; the
/// container and depth default to the study's rule).
fn bed(b: &RawBed) -> Result<BedSize, String> {
    let laid_out = b.pad_radius_m.is_some()
        || b.container_radius_m.is_some()
        || b.depth_m.is_some()
        || b.zones.is_some()
        || b.raised.is_some()
        || b.rolling_friction.is_some()
        || b.impact_energy_j.is_some()
        || b.settle_s.is_some();
    match (&b.size, laid_out) {
        (Some(_), true) => {
            return bad(
                "bed: give size (a settled bed) or its layout (pad_radius_m, \
                 container_radius_m, depth_m or impact_energy_j, zones, raised, \
                 rolling_friction, settle_s), not both"
                    .into(),
            )
        }
        (Some(size), false) => return size.parse().map_err(|e| format!("bed.size: {e}")),
        (None, false) => {
            return bad(
                "bed: give size = \"full\" (or tiny, ...) or lay it out with \
                 pad_radius_m and zones"
                    .into(),
            )
        }
        (None, true) => {}
    }
    let pad = b
        .pad_radius_m
        .ok_or("bed: a laid-out bed needs pad_radius_m (the lander's plate)")?;
    length("bed.pad_radius_m", pad)?;
    let zones = b
        .zones
        .as_ref()
        .ok_or("bed: a laid-out bed needs zones = [{ grain_radius_m = ... }, ...]")?;
    if zones.is_empty() || zones.len() > MAX_ZONES {
        return bad(format!(
            "bed.zones: give 1 to {MAX_ZONES} zones, got {}",
            zones.len()
        ));
    }
    // The depth is given, or sized for the impact the footprint takes, or the study's.
    let depth = match (b.depth_m, b.impact_energy_j) {
        (Some(_), Some(_)) => {
            return bad(
                "bed: give depth_m or impact_energy_j (the depth sized for that impact), \
                 not both"
                    .into(),
            )
        }
        (Some(d), None) => d,
        (None, Some(e)) => {
            if !(e.is_finite() && e > 0.0) {
                return bad(format!(
                    "bed.impact_energy_j must be a positive energy in J (the impact one \
                     footprint takes), got {e}"
                ));
            }
            super::custom_bed::depth_for_impact(pad, e)
                .ok_or_else(|| format!("bed.impact_energy_j {e} J: no finite depth takes it"))?
        }
        (None, None) => DEPTH_PER_PAD * pad,
    };
    let mut c = CustomBed {
        pad_radius: pad,
        container_radius: b.container_radius_m.unwrap_or(CONTAINER_PER_PAD * pad),
        depth,
        zones: [[0.0; 3]; MAX_ZONES],
        zone_count: zones.len() as u8,
        raised: [0.0; 2],
        rolling_friction: b
            .rolling_friction
            .unwrap_or(super::custom_bed::DEFAULT_ROLLING_FRICTION),
        settle_s: b.settle_s.unwrap_or(super::custom_bed::DEFAULT_SETTLE_S),
    };
    if let Some(r) = &b.raised {
        // Zero would read as "none": a raised part must be there to be named.
        if r.height_m.is_nan() || r.height_m <= 0.0 {
            return bad(format!(
                "bed.raised.height_m must be a positive length in m, got {}",
                r.height_m
            ));
        }
        c.raised = [r.radius_m, r.height_m];
    }
    for (k, z) in zones.iter().enumerate() {
        let last = k + 1 == zones.len();
        let bounds = match (last, z.rho_m, z.depth_m) {
            (true, None, None) => [f64::INFINITY, f64::INFINITY],
            (true, _, _) => {
                return bad(format!(
                    "bed.zones[{k}]: the last zone fills the rest of the container: it takes \
                     no rho_m or depth_m"
                ))
            }
            (false, Some(r), Some(d)) => [r, d],
            (false, _, _) => {
                return bad(format!(
                    "bed.zones[{k}]: a zone before the last needs rho_m and depth_m (how far it \
                     reaches from the axis and down from the surface)"
                ))
            }
        };
        c.zones[k] = [z.grain_radius_m, bounds[0], bounds[1]];
    }
    c.validate()?;
    Ok(BedSize::Custom(c))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFloor {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBuffer {
    core: Option<String>,
    cell_mm: Option<f64>,
    foil_mm: Option<f64>,
    height_m: f64,
    material: String,
    #[serde(default = "one")]
    particles_per_side: usize,
    #[serde(default)]
    imperfection: f64,
    time_scale: Option<f64>,
    block_m: Option<[f64; 2]>,
    die: Option<RawDie>,
    housing: Option<RawHousing>,
    footplate: Option<RawFootplate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFootplate {
    thickness_m: f64,
    mass_kg: f64,
    radius_m: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHousing {
    radius_m: Option<f64>,
    height_m: Option<f64>,
    mesh: Option<String>,
    scale: Option<f64>,
}

fn housing(h: Option<RawHousing>, dir: &Path) -> Result<Housing, String> {
    let Some(h) = h else {
        return Ok(Housing::DEFAULT);
    };
    match (&h.mesh, h.radius_m.is_some() || h.height_m.is_some()) {
        (Some(_), true) => bad(
            "buffer.housing: give a wall (radius_m, height_m) or a mesh (an STL file), not both"
                .into(),
        ),
        (Some(file), false) => {
            let path = dir.join(file);
            let mut mesh = crate::io::stl::mesh_from_file(&path)
                .map_err(|e| format!("buffer.housing.mesh: {}", message(e)))?;
            if let Some(s) = h.scale {
                if !(s.is_finite() && s > 0.0) {
                    return bad(format!(
                        "buffer.housing.scale must be a positive factor (0.001 for a file in \
                         mm), got {s}"
                    ));
                }
                mesh = mesh.scaled(s);
            }
            Ok(Housing::Mesh {
                file: PathBuf::from(file),
                mesh,
            })
        }
        (None, _) => {
            if h.scale.is_some() {
                return bad("buffer.housing.scale scales a mesh: give mesh = \"FILE.stl\"".into());
            }
            Ok(Housing::Wall {
                radius: h
                    .radius_m
                    .map(|r| length("buffer.housing.radius_m", r))
                    .transpose()?,
                height: h
                    .height_m
                    .map(|v| length("buffer.housing.height_m", v))
                    .transpose()?,
            })
        }
    }
}

fn one() -> usize {
    1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDie {
    outer_radius_m: Option<f64>,
    spokes: Option<usize>,
    rings: Option<usize>,
    strand_width_m: Option<f64>,
    outline: Option<PathBuf>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLegs {
    half_span_m: f64,
}

fn bad<T>(m: String) -> Result<T, String> {
    Err(m)
}

/// A length key: positive and finite.
fn length(key: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        bad(format!("{key} must be a positive length in m, got {v}"))
    }
}

impl Scene {
    /// Reads a scene file's text; `dir` is the folder its relative paths start from.
    pub fn from_toml(text: &str, dir: &Path) -> Result<Self, String> {
        let raw: RawScene = toml::from_str(text).map_err(|e| e.to_string())?;
        let mut bed_scale = 1.0;
        let ground = match (&raw.bed, &raw.floor) {
            (Some(b), None) => {
                bed_scale = match b.scale {
                    None => 1.0,
                    Some(k) if k.is_finite() && (1.0..=4.0).contains(&k) => k,
                    Some(k) => {
                        return bad(format!(
                            "bed.scale must lie in [1, 4] (the graded bed enlarged in radius \
                             and depth about the same pad), got {k}"
                        ))
                    }
                };
                Ground::Bed(bed(b)?)
            }
            (None, Some(_)) => Ground::Floor,
            (Some(_), Some(_)) => {
                return bad("a scene stands on one ground: give [bed] or [floor], not both".into())
            }
            (None, None) => {
                return bad(
                    "no ground: give [bed] (size = \"full\", ...) or [floor] (a rigid floor)"
                        .into(),
                )
            }
        };
        let buffer = raw.buffer.map(|b| buffer(b, dir)).transpose()?;
        let legs = match raw.legs {
            Some(l) => Some(Legs {
                half_span: length("legs.half_span_m", l.half_span_m)?,
            }),
            None => None,
        };
        let scene = Scene {
            description: raw.description.unwrap_or_default(),
            ground,
            buffer,
            legs,
            bed_scale,
            lander: raw.lander.map(lander).transpose()?,
            similitude: raw
                .similitude
                .map(|s| Similitude::new(s.length_scale))
                .transpose()?,
        };
        scene.check()?;
        Ok(scene)
    }

    /// Reads a scene file.
    pub fn from_file(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("scene file {}: {e}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml(&text, dir).map_err(|e| format!("scene file {}: {e}", path.display()))
    }

    /// Refuses what no builder makes, and what would not fit the ground.
    fn check(&self) -> Result<(), String> {
        match (&self.ground, &self.buffer, &self.legs) {
            (Ground::Floor, Some(b), _) if b.footplate.is_some() => bad(
                "buffer.footplate: a buffer on a [floor] is a block between platens, with no \
                 footplate"
                    .into(),
            ),
            (Ground::Floor, Some(b), _) if b.housing != Housing::DEFAULT => bad(
                "buffer.housing: a buffer on a [floor] is a block between platens, with no \
                 housing"
                    .into(),
            ),
            (Ground::Floor, None, _) => bad(
                "a [floor] scene needs a [buffer] on the floor for the lander to land on (a \
                 rigid lander on a rigid floor has no physics here)"
                    .into(),
            ),
            (Ground::Bed(size), Some(b), legs) => {
                if let Some(l) = legs {
                    super::four_leg::check_span(*size, l.half_span)?;
                }
                // The buffer hangs from the lander's plate (each leg's, on legs), the bed's
                // pad: the bed is placed
                // by its highest grain under that pad, so a buffer reaching past it could
                // start inside the grains.
                let reach = b.plan_radius();
                let plate = size.pad_radius();
                if reach > plate * (1.0 + 1e-9) {
                    return bad(format!(
                        "buffer: its plan reaches {reach:.4} m from the axis, past the \
                         lander's plate (the '{}' bed's pad, {plate} m in radius): choose a \
                         bed.size with a larger pad (full: 0.1 m) or a smaller buffer",
                        size.name()
                    ));
                }
                if let Some(r) = b.footplate.and_then(|f| f.radius) {
                    if r < reach {
                        return bad(format!(
                            "buffer.footplate.radius_m {r} m is smaller than the buffer's plan \
                             ({reach:.4} m): the buffer would hang over its edge"
                        ));
                    }
                    if r > plate * (1.0 + 1e-9) {
                        return bad(format!(
                            "buffer.footplate.radius_m {r} m reaches past the lander's plate \
                             ({plate} m): the bed is placed by its grains under the plate"
                        ));
                    }
                }
                Ok(())
            }
            (Ground::Bed(size), None, Some(l)) => super::four_leg::check_span(*size, l.half_span),
            _ => Ok(()),
        }
    }
}

fn buffer(b: RawBuffer, dir: &Path) -> Result<Buffer, String> {
    let core = match (&b.core, b.cell_mm, b.foil_mm) {
        (Some(c), None, None) => c
            .parse::<Core>()
            .map_err(|e| format!("buffer.core '{c}': {e}"))?,
        (None, Some(c), Some(f)) => {
            Core::from_mm(length("buffer.cell_mm", c)?, length("buffer.foil_mm", f)?)
                .map_err(|e| format!("buffer.cell_mm / foil_mm: {e}"))?
        }
        (Some(_), _, _) => return bad("buffer: give core or cell_mm and foil_mm, not both".into()),
        (None, None, _) | (None, _, None) => {
            return bad(
                "buffer: no core: give core = \"CELL-FOIL\" (inches, 3/8-.002) or cell_mm and \
                 foil_mm"
                    .into(),
            )
        }
    };
    let height = length("buffer.height_m", b.height_m)?;
    let mut material = material(&b.material, b.particles_per_side, dir)?;
    if let Some(k) = b.time_scale {
        // As the built-in foil is scaled (src/scene/cobweb_lander.rs): the bonds' step
        // grows by k, the strengths that set the crush stresses are kept.
        if !(k.is_finite() && (1.0..=100.0).contains(&k)) {
            return bad(format!("buffer.time_scale must lie in [1, 100], got {k}"));
        }
        material.young /= k;
        material.density *= k;
    }
    if b.particles_per_side == 0 || b.particles_per_side > 64 {
        return bad(format!(
            "buffer.particles_per_side must lie in [1, 64], got {}",
            b.particles_per_side
        ));
    }
    if !(b.imperfection.is_finite() && (0.0..=0.3).contains(&b.imperfection)) {
        return bad(format!(
            "buffer.imperfection must lie in [0, 0.3] (a fraction of the particle radius), got {}",
            b.imperfection
        ));
    }
    let plan = match (b.die, b.block_m) {
        (Some(d), None) => Plan::Die(die(d, dir)?),
        (None, Some(f)) => Plan::Block([
            length("buffer.block_m[0]", f[0])?,
            length("buffer.block_m[1]", f[1])?,
        ]),
        (Some(_), Some(_)) => {
            return bad("buffer: give its plan as [buffer.die] or block_m, not both".into())
        }
        (None, None) => {
            return bad(
                "buffer: no plan shape: give [buffer.die] (a cobweb, or an outline file) or \
                 block_m = [L, W] (a block)"
                    .into(),
            )
        }
    };
    let buffer = Buffer {
        core,
        height,
        material,
        per_side: b.particles_per_side,
        imperfection: b.imperfection,
        plan,
        housing: housing(b.housing, dir)?,
        footplate: match b.footplate {
            Some(f) => Some(Footplate {
                thickness: length("buffer.footplate.thickness_m", f.thickness_m)?,
                mass: if f.mass_kg.is_finite() && f.mass_kg > 0.0 {
                    f.mass_kg
                } else {
                    return bad(format!(
                        "buffer.footplate.mass_kg must be a positive mass in kg, got {}",
                        f.mass_kg
                    ));
                },
                radius: f
                    .radius_m
                    .map(|r| length("buffer.footplate.radius_m", r))
                    .transpose()?,
            }),
            None => None,
        },
    };
    if let Housing::Wall {
        height: Some(h), ..
    } = buffer.housing
    {
        if h > buffer.height {
            return bad(format!(
                "buffer.housing.height_m {h} m reaches below the buffer ({} m tall): the \
                 housing would meet the ground before the buffer",
                buffer.height
            ));
        }
    }
    if let Plan::Die(d) = &buffer.plan {
        d.validate(&buffer.core)
            .map_err(|e| format!("buffer.die: {}", message(e)))?;
    }
    buffer
        .spec()
        .validate()
        .map_err(|e| format!("buffer: {}", message(e)))?;
    Ok(buffer)
}

fn die(d: RawDie, dir: &Path) -> Result<Die, String> {
    let web = [
        d.outer_radius_m.is_some(),
        d.spokes.is_some(),
        d.rings.is_some(),
        d.strand_width_m.is_some(),
    ];
    match d.outline {
        Some(p) if web.iter().any(|&x| x) => bad(format!(
            "buffer.die: outline = {} with web keys (outer_radius_m, spokes, rings, \
             strand_width_m): give one or the other",
            p.display()
        )),
        Some(p) => Die::outline_from_file(&dir.join(&p))
            .map_err(|e| format!("buffer.die.outline: {}", message(e))),
        None => {
            let missing: Vec<&str> = ["outer_radius_m", "spokes", "rings", "strand_width_m"]
                .iter()
                .zip(web)
                .filter(|(_, given)| !given)
                .map(|(k, _)| *k)
                .collect();
            if !missing.is_empty() {
                return bad(format!(
                    "buffer.die: a web needs outer_radius_m, spokes, rings and strand_width_m \
                     (or an outline file); missing {}",
                    missing.join(", ")
                ));
            }
            Ok(Die::Web(WebDie {
                outer_radius: length("buffer.die.outer_radius_m", d.outer_radius_m.unwrap())?,
                spokes: d.spokes.unwrap(),
                rings: d.rings.unwrap(),
                strand_width: length("buffer.die.strand_width_m", d.strand_width_m.unwrap())?,
            }))
        }
    }
}

/// Built-in foils by name, else a material file relative to the scene's folder.
fn material(name: &str, per_side: usize, dir: &Path) -> Result<FoilMaterial, String> {
    if let Some(m) = super::foils::builtin(name, per_side) {
        return m.map_err(|e| format!("buffer.material: {e}"));
    }
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "buffer.material '{name}' is neither a built-in foil ({}) nor a readable \
             material file ({}: {e})",
            super::foils::NAMES,
            path.display()
        )
    })?;
    FoilMaterial::from_toml(&text).map_err(|e| format!("buffer.material {}: {e}", path.display()))
}

fn message(e: EngineError) -> String {
    match e {
        EngineError::InvalidParameter(m) => m,
        other => other.to_string(),
    }
}
