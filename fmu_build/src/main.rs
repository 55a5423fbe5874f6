//! The packager: builds the cdylib, writes modelDescription.xml from the variable table,
//! settles the shipped beds and zips `target/fmu/Touchdown.fmu`.
//!
//! `cargo run --release -p fmu_build` packs; `-- --update-xml` also refreshes the checked-in
//! `modelDescription/modelDescription.xml` (a test fails while the two differ).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use touchdown::scene::bed_cache;
use touchdown::scene::footpad::{BedSize, FootpadParams};
use touchdown_fmu::variables::{self as vars, Causality, Kind, Start, DESCRIPTION, VARIABLES};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

mod lander_body;
mod package;
mod platforms;

type Res<T = ()> = Result<T, String>;

fn main() -> ExitCode {
    let update_xml = std::env::args().any(|a| a == "--update-xml");
    match run(update_xml) {
        Ok(path) => {
            println!("fmu_build: wrote {}", path.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("fmu_build: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("fmu_build lives in the workspace")
        .to_path_buf()
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map(|p| if p.is_absolute() { p } else { root.join(p) })
        .unwrap_or_else(|| root.join("target"))
}

fn run(update_xml: bool) -> Res<PathBuf> {
    let root = root();
    let target = target_dir(&root);
    let platforms = platforms::Platforms::from_args_and_env()?;
    build_library(&root)?;
    let so = platforms.linux64(&root, &target, "touchdown_fmu")?;
    let so_bytes = stripped(&so, &target.join("fmu"))?;

    let xml = DESCRIPTION.model_description();
    let checked_in = root.join("modelDescription").join("modelDescription.xml");
    sync_checked_in(&checked_in, &xml, update_xml, "the variable table")?;

    let out_dir = target.join("fmu");
    let beds = settled_beds(&out_dir.join("beds"))?;
    let extras = extras(&root, &target, &beds, "touchdown_fmu/Cargo.toml")?;
    let fmu = out_dir.join("Touchdown.fmu");
    pack(&fmu, &xml, &so_bytes, &beds, None, &extras)?;
    platforms.add_win64(
        &root,
        &target,
        &fmu,
        "touchdown_fmu",
        vars::MODEL_IDENTIFIER,
    )?;
    crosscheck::write(&out_dir, &fmu, &so_bytes, &beds, &extras)?;
    // The SSP example lands the small cobweb lander, whose master figures are unscaled:
    // Touchdown.fmu with that scene as its start value.
    let cobweb = out_dir.join(lander_body::COBWEB_FMU);
    let cobweb_xml = vars::scene_variant_xml(lander_body::COBWEB_SCENE)?;
    pack(
        &cobweb,
        &cobweb_xml,
        &so_bytes,
        &beds,
        Some(lander_body::COBWEB_SCENE),
        &extras,
    )?;
    let body_extras = extras_for_body(&root, &target, &extras)?;
    lander_body::write(
        &root,
        &target,
        &cobweb,
        update_xml,
        &platforms,
        &body_extras,
    )?;
    Ok(fmu)
}

/// The files every Touchdown FMU carries besides the model: `model.png` and the licence
/// notices of the crate at `manifest` (see [`package`]).
fn extras(
    root: &Path,
    target: &Path,
    beds: &[(String, Vec<u8>)],
    manifest: &str,
) -> Res<Vec<(String, Vec<u8>)>> {
    let mut out = vec![(
        "model.png".to_string(),
        package::model_png(beds, &target.join("fmu"))?,
    )];
    out.extend(package::licenses(root, target, manifest)?);
    Ok(out)
}

/// LanderBody.fmu's: the same picture (the lander it integrates), its own crate's notices.
fn extras_for_body(
    root: &Path,
    target: &Path,
    touchdown: &[(String, Vec<u8>)],
) -> Res<Vec<(String, Vec<u8>)>> {
    let mut out: Vec<_> = touchdown
        .iter()
        .filter(|(n, _)| n == "model.png")
        .cloned()
        .collect();
    out.extend(package::licenses(root, target, "lander_body/Cargo.toml")?);
    Ok(out)
}

/// Writes `xml` to the checked-in copy at `path` with `--update-xml`; otherwise warns when
/// the copy differs from what `source` generates (a test fails on it too).
fn sync_checked_in(path: &Path, xml: &str, update: bool, source: &str) -> Res {
    if update {
        fs::create_dir_all(path.parent().unwrap()).map_err(|e| e.to_string())?;
        fs::write(path, xml).map_err(|e| format!("{}: {e}", path.display()))?;
        println!("fmu_build: updated {}", path.display());
    } else if fs::read_to_string(path).ok().as_deref() != Some(xml) {
        eprintln!(
            "fmu_build: warning: {} differs from {source}; run with --update-xml and commit it",
            path.display()
        );
    }
    Ok(())
}

/// Zips an FMU: the model description, the library, the beds, the resources README, the
/// documentation and `extras` (model.png, the licence notices: see [`extras`]).
fn pack(
    fmu: &Path,
    xml: &str,
    so_bytes: &[u8],
    beds: &[(String, Vec<u8>)],
    default_scene: Option<&str>,
    extras: &[(String, Vec<u8>)],
) -> Res {
    let file = fs::File::create(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut z = ZipWriter::new(file);
    let opts = SimpleFileOptions::default().compression_method(CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8], mode: u32| -> Res {
        z.start_file(name, opts.unix_permissions(mode))
            .map_err(|e| format!("zip {name}: {e}"))?;
        z.write_all(bytes).map_err(|e| format!("zip {name}: {e}"))
    };
    add("modelDescription.xml", xml.as_bytes(), 0o644)?;
    add(
        &format!("binaries/linux64/{}.so", vars::MODEL_IDENTIFIER),
        so_bytes,
        0o755,
    )?;
    for (name, bytes) in beds {
        add(&format!("resources/beds/{name}"), bytes, 0o644)?;
    }
    // The foils the built-in scenes are made of, as `touchdown compress --material` reads
    // them: users can crush the same material outside the FMU.
    for m in [
        touchdown::scene::honeycomb::FoilMaterial::al5052(),
        touchdown::scene::cobweb_lander::lander_foil(),
        touchdown::scene::study_lander::study_foil(),
    ] {
        add(
            &format!("resources/materials/{}.toml", m.name),
            m.to_toml().as_bytes(),
            0o644,
        )?;
    }
    // The built-in scenes as files: a user copies one, changes it and names its path in
    // the `scene` parameter.
    for name in vars::SCENES {
        let text = touchdown::scene::catalog::built_in_file(name).expect("built-in scene");
        add(
            &format!("resources/scenes/{name}.toml"),
            text.as_bytes(),
            0o644,
        )?;
    }
    if let Some(scene) = default_scene {
        // The library reads it at instantiate, so its start value matches this XML's.
        add("resources/default_scene.txt", scene.as_bytes(), 0o644)?;
    }
    add(
        "resources/README.txt",
        resources_readme(beds).as_bytes(),
        0o644,
    )?;
    add(
        "documentation/index.html",
        documentation().as_bytes(),
        0o644,
    )?;
    for (name, bytes) in extras {
        add(name, bytes, 0o644)?;
    }
    z.finish().map_err(|e| format!("zip: {e}"))?;
    Ok(())
}

/// Builds the cdylib with the same cargo, profile and target directory as this run.
fn build_library(root: &Path) -> Res {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args(["build", "--release", "--lib", "-p", "touchdown_fmu"])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo build of the library failed ({status})"))
    }
}

/// The library without its debug sections (the release profile keeps line tables for
/// profiling, which would triple the download); unstripped where `strip` is missing.
fn stripped(so: &Path, dir: &Path) -> Res<Vec<u8>> {
    fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let out = dir.join(format!("{}.so", vars::MODEL_IDENTIFIER));
    let ok = Command::new("strip")
        .arg("--strip-debug")
        .arg("-o")
        .arg(&out)
        .arg(so)
        .status()
        .is_ok_and(|s| s.success());
    let from = if ok { &out } else { so };
    fs::read(from).map_err(|e| format!("reading {}: {e}", from.display()))
}

/// The beds the FMU ships: the coarse level's (the default fidelity) under each built-in
/// scene at its default parameters, so the default instantiation loads instead of
/// settling. Kept in `cache` between runs.
fn settled_beds(cache: &Path) -> Res<Vec<(String, Vec<u8>)>> {
    fs::create_dir_all(cache).map_err(|e| format!("{}: {e}", cache.display()))?;
    let mut out = Vec::new();
    // Each built-in scene's coarse bed once (most share the coarse-grained ones).
    let mut sizes: Vec<BedSize> = Vec::new();
    let defaults = touchdown::scene::catalog::SceneParams::default();
    for scene in vars::SCENES {
        let bed = touchdown::scene::catalog::bed_at(
            scene,
            &defaults,
            touchdown::scene::catalog::BedLevel::Coarse,
        )
        .map_err(|e| format!("{scene}: {e}"))?;
        if let Some(b) = bed {
            if !sizes.contains(&b.size) {
                sizes.push(b.size);
            }
        }
    }
    for size in sizes {
        let p = FootpadParams {
            size,
            ..Default::default()
        };
        let name = p.file_name();
        if !cache.join(&name).exists() {
            println!("fmu_build: settling {name} ...");
        }
        // Read, or settled and written whole (a temporary file renamed), or settled again
        // where the file there does not load as this bed.
        let bytes = bed_cache::kept_bytes(&p, cache).map_err(|e| format!("{name}: {e}"))?;
        out.push((name, bytes));
    }
    Ok(out)
}

fn resources_readme(beds: &[(String, Vec<u8>)]) -> String {
    let mut s = String::from(
        "Touchdown FMU resources\n\n\
         beds/  settled regolith beds (Touchdown world snapshots with a CRC-32): the\n\
         coarse level's (fidelity 2, the default) coarse-grained beds under the built-in\n\
         scenes' pads at their default parameters (seed 1, slope 0, gravity 1.62 m/s2).\n\
         Other parameters settle a new bed at initialization (seconds to minutes); the\n\
         fine level's bed is settled at its first initialization (tens of minutes).\n\n\
         materials/  the honeycomb foils of the built-in scenes as TOML (al5052: 5052-H39;\n\
         al5052-lander: the cobweb buffer's calibrated, time-scaled foil), the files\n\
         `touchdown compress --material` reads.\n\n\
         The scenes are built in (the `scene` parameter): study-lander (default),\n\
         cobweb-lander, cobweb-lander-tiny, footpad-regolith, footpad-regolith-tiny, hex-block,\n\
         four-leg-lander, four-leg-cobweb-lander; documentation/index.html describes them.\n\n\
         scenes/  the built-in scenes as TOML files. Copy one, change it (a web of other\n\
         spokes, another core or foil, a bed laid out by graded zones) and give its path\n\
         as the `scene` parameter; a file's bed is settled at initialization.\n\n",
    );
    for (n, b) in beds {
        s.push_str(&format!("  beds/{n}  {} bytes\n", b.len()));
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// documentation/index.html: what the FMU computes, its variables (from the table), the
/// coupling semantics and the system it needs.
fn documentation() -> String {
    let mut rows = String::new();
    for v in VARIABLES {
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        let start = match v.start {
            Start::Real(x) => format!("{x:?}"),
            Start::Integer(i) => i.to_string(),
            Start::Boolean(b) => b.to_string(),
            Start::String(s) => s.to_string(),
            Start::None => "(calculated)".into(),
        };
        let kind = match v.kind {
            Kind::Enumeration(t) => format!("Enumeration ({t})"),
            k => k.name().to_string(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{causality}</td><td>{kind}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(v.name),
            v.vr,
            v.unit.unwrap_or(""),
            esc(&start),
            esc(v.description)
        ));
    }
    let scenes: Vec<String> = vars::SCENES
        .iter()
        .map(|s| format!("<code>{s}</code>"))
        .collect();
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Touchdown FMU</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:.2em .5em;vertical-align:top}}</style></head>
<body>
<h1>Touchdown {version}</h1>
<p>A discrete element (DEM) model of a lunar lander's contact with the ground, as an FMI 2.0
co-simulation FMU. The master owns the lander's rigid-body dynamics; at every communication
step it gives Touchdown the lander's pose and twist, and Touchdown answers with the contact
wrench that the ground (and, in scenes with one, the crushable honeycomb buffer) puts on the
lander. Inside, the regolith is a bed of Hertz-Mindlin spheres with rolling friction.</p>

<h2>Scenes</h2>
<p>The <code>scene</code> parameter takes a built-in scene's name or the path of a scene file
(TOML; absolute, or relative to the importer's working directory). The built-in scenes are
such files, shipped under <code>resources/scenes</code>: copy one and change what it holds (the
web's spokes and rings, the core, the foil material, the bed's size or its graded zones).
A malformed or impossible file is refused at <code>fmi2SetString</code>, the log naming the key.</p>
<p>This version has the built-in scenes {scenes}. <code>cobweb-lander</code> (the default) is
a lander on the study's cobweb ("spider web") honeycomb buffer, stamped by a web-shaped die
(8 spokes, 3 rings, 15 mm strands, 0.1 m radius) out of a 3/8-.002 aluminium honeycomb panel
and stacked 30 mm high as bonded spheres, glued under the lander's rigid bottom plate inside
a housing, over a settled bed of lunar regolith grains (density 3100 kg/m3, static
friction 0.44, rolling friction 0.2, restitution 0.7; the Young's modulus is lowered to 50
MPa to keep the DEM step affordable) in a cylindrical container 2.5 footprint radii out and
0.35 m deep, the grains growing stepwise away from the impact point (at the default
fidelity 5, 10 and 20 mm in radius, their rolling friction 0.3: see <code>fidelity</code>). The buffer's foil is
time-scaled (modulus / 25, density x 25, strengths kept) for the same reason.
<code>study-lander</code> is the study's 1,200 kg lander as a quarter-scale Froude model
(every length a quarter, the same gravity and densities, the foil's stresses a quarter): an
18.75 kg lander with its centre of mass 0.282 m above its lowest point on a cobweb buffer
of the calibrated ductile foil over a free footplate, on the same bed. It is driven at
full scale: the master flies the 1,200 kg lander at 3.6 m/s in full-scale metres and
seconds, the FMU hands the model its inputs scaled down and reads its outputs back scaled
up (forces x 64, torques and energies x 256, stroke and sinkage x 4).
<code>footpad-regolith</code> is a rigid circular footpad (radius 0.1 m), no buffer, on the
same bed; the <code>-tiny</code> variants have a 0.03 m footprint over the same rule's bed of
a few hundred grains, for tests. <code>four-leg-lander</code> stands on four rigid 0.03 m feet at (&plusmn;0.12,
&plusmn;0.12) m, each over its own tiny bed; <code>four-leg-cobweb-lander</code> has
<code>cobweb-lander-tiny</code>'s buffer under each of those feet (four crushable pads:
<code>buffer.stroke</code> is then the deepest-crushed one's, <code>buffer.energy</code> their
sum). The beds for the default parameters ship under <code>resources/beds</code>; other
seeds, slopes, gravities or scene files settle a new bed at their first initialization and
keep it in the bed cache, which every later instance and process reads: the folder the
<code>beds</code> parameter names, else the environment variable <code>TOUCHDOWN_BEDS</code>,
else <code>$XDG_CACHE_HOME/touchdown/beds</code>, else <code>~/.cache/touchdown/beds</code>
(Windows: the local application data folder). Files there are written whole (a temporary
file renamed) and named by all the bed is made of; a damaged or foreign one is ignored with
a warning and replaced. In <code>study-lander</code> the lander frame's origin is the
lander's centre of mass (1.13 m above its lowest point at full scale); in every other scene
it lies on the lander's axis 10 mm above its lowest point. The input start values place the
default scene's lander at rest with its lowest point 0.5 mm (at full scale 2 mm) above the
highest grain under the footprint; a master that picks another scene starts it where that
scene says (10.5 mm up for the other built-in scenes), for every slope. <code>buffer.stroke</code> is the deepest crush so far: how far the median of
the buffer's bottom layer has risen towards the plate at its highest (on a specimen, how far
the platen's face centre went below its top); <code>buffer.energy</code> the crush work (the face's push along
the lander axis times the crush, as a compression test measures it); <code>soil.energy</code>
the rest of what the engine dissipated; <code>soil.sinkage</code> the depth of the
footprint below the undisturbed surface, less the crush.
The <code>fidelity</code> parameter picks the model for any scene through the same variables:
<code>coarse</code> (2, the default) is the DEM scene on the coarse-grained bed (the study's
graded bed with grains twice the size, its rolling friction refitted to the fine level's
landings: 11,027 grains under the 0.1 m pad, shipped in <code>resources/beds</code>);
<code>analytic</code> (1) is a calibrated crush law in series with a pressure-sinkage bearing
law under the same footprint, with the same start pose, fitted to the coarse level's own
DEM runs (the project's docs, page "Measured", section "The fidelity ladder", give its speed and
its errors);
<code>fine</code> (3) is the DEM scene on the study's graded bed (90,176 grains, 2.5 mm
under the footprint, five footprint radii across and 3.5 deep; the buffer's lattice is the
coarse level's), tens of minutes per landing; the FMU ships no fine bed, so the first
initialisation settles it into the bed cache (tens of minutes, once: a bed file written by
<code>touchdown land --fidelity fine</code> in the bed cache skips that); a scene
without a bed (<code>hex-block</code>) has no fine level and is refused. An FMU state carries its
level: one of another level than the instance's <code>fidelity</code> is refused.</p>

<h2>Coupling semantics</h2>
<ul>
<li>All vectors are in the world frame, SI units, z up. The slope tilts the terrain about the
world y axis; gravity always points down z.</li>
<li>In <code>fmi2DoStep(t, h)</code> the lander is first placed at the input pose, then moves
rigidly with the input twist (velocity and angular velocity, constant over the step, or
changing linearly where first input derivatives of the velocity inputs are set with
<code>fmi2SetRealInputDerivatives</code>). The engine takes n = ceil(h / dt) DEM steps of
exactly h / n.</li>
<li>The force and torque outputs are means over [t, t + h] (impulse / h), so the impulse
handed back is exact whatever h is; the torque is about the lander frame's origin.</li>
<li><b>One-step output delay.</b> The outputs read after the step to t + h describe the
interval [t, t + h] that the inputs set at t produced. A master that applies them over the
next interval [t + h, t + 2h] lags the contact by one step; keep h small against the contact
time (0.1 ms to 1 ms for a landing), or iterate the step with
<code>fmi2GetFMUstate</code>/<code>fmi2SetFMUstate</code>.</li>
<li>The work done by placing the lander at a pose that differs from where the last step left
it (a master integrating its own lander never lands exactly on the FMU's extrapolation) is
booked into the energy ledger, so <code>energy.residual</code> stays small.</li>
<li><code>soil.sinkage</code> is the deepest point so far of the pad's underside below the
undisturbed surface (the plane parallel to the terrain through the highest grain under the
start footprint); <code>soil.energy</code> is the energy dissipated in the bed since
initialization; <code>buffer.*</code> are 0 in scenes without a buffer.</li>
<li>Communication points are checked against the end of the last step with a tolerance
of 1e-9 s (1e-9 relative beyond 1 s); a step past the stop time, h &le; 0, non-finite inputs or a quaternion
whose length differs from 1 by more than 1e-3 are refused with fmi2Error and a log line;
except that all thirteen inputs exactly 0 at the first communication point (what an SSP master
sends before its first exchange) hold the lander at rest at its start pose for that step,
answered with fmi2Warning.</li>
<li>The FMU supports variable communication steps, FMU state get/set and serialization
(with a version and a CRC-32: a damaged state is refused), many instances per process
(each with its own worker pool, the <code>threads</code> parameter; results do not depend
on it), and <code>fmi2Reset</code>.</li>
<li>Log categories: <code>logEvents</code>, <code>logStatusWarning</code>,
<code>logStatusError</code> (errors are always logged), <code>logDem</code> (one line per
step). The engine's own warnings (a bed whose pour ran out of settling time, an inner step
forced above its stability limit, a bed file ignored) arrive as fmi2Warning messages under
<code>logStatusWarning</code> when the call they happened in returns; the call itself
returns fmi2OK.</li>
</ul>

<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>
{rows}</table>

<h2>System requirements</h2>
<p>Linux x86-64 with glibc 2.35 or newer (the binary is built on Debian 12 and needs
GLIBC_2.35; older systems fail to load it).</p>
</body></html>
"#,
        version = env!("CARGO_PKG_VERSION"),
        scenes = scenes.join(", "),
    )
}

/// The FMI cross-check layout (github.com/modelica/fmi-cross-check, FMI-CROSS-CHECK-RULES):
/// `crosscheck/fmus/2.0/cs/linux64/Touchdown/<version>/<Model>/` with `<Model>.fmu`,
/// `<Model>_in.csv`, `<Model>_ref.csv`, `<Model>_ref.opt` and `ReadMe.txt`, one model per
/// built-in scene, so users can check their importer against this build's own results.
mod crosscheck {
    use std::fmt::Write as _;
    use std::fs;
    use std::path::Path;

    use lander_interface::names::POSE_TWIST;
    use touchdown::scene::footpad::START_POS;
    use touchdown_fmu::ctypes::{fmi2CallbackFunctions, fmi2CoSimulation};
    use touchdown_fmu::variables::{self as vars, Causality, Kind, VARIABLES};

    use super::{pack, Res};

    /// Model directory name and the scene it runs.
    pub const MODELS: &[(&str, &str)] = &[
        ("FootpadRegolith", "footpad-regolith"),
        ("FootpadRegolithTiny", "footpad-regolith-tiny"),
        ("CobwebLanderTiny", "cobweb-lander-tiny"),
    ];
    /// The outputs `_ref.csv` holds besides the contact wrench: the cross-check rules allow
    /// at most 10 variables, so `energy.residual` (the energy ledger's bookkeeping check, no
    /// physical output) is left out.
    const REF_BOOKS: [&str; 4] = [
        "buffer.stroke",
        "buffer.energy",
        "soil.energy",
        "soil.sinkage",
    ];
    /// The experiment: a constant-speed descent onto the bed from the start pose.
    const SPEED: f64 = 0.4;
    const STOP: f64 = 0.03;
    const STEP: f64 = 1e-3;
    const INPUTS: [&str; 13] = POSE_TWIST;

    /// The inputs at time t; linear in t, so importers that interpolate the two rows of
    /// `_in.csv` linearly (fmpy, fmuCheck) set exactly these.
    fn inputs(t: f64) -> [f64; 13] {
        let mut u = [0.0; 13];
        u[0] = START_POS[0];
        u[1] = START_POS[1];
        u[2] = START_POS[2] - SPEED * t;
        u[3] = 1.0;
        u[9] = -SPEED;
        u
    }

    fn vr(name: &str) -> u32 {
        VARIABLES
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name} is not in the variable table"))
            .vr
    }

    pub fn write(
        out_dir: &Path,
        fmu: &Path,
        so_bytes: &[u8],
        beds: &[(String, Vec<u8>)],
        extras: &[(String, Vec<u8>)],
    ) -> Res {
        let base = out_dir
            .join("crosscheck")
            .join("fmus/2.0/cs/linux64/Touchdown")
            .join(env!("CARGO_PKG_VERSION"));
        let _ = fs::remove_dir_all(out_dir.join("crosscheck"));
        let outputs: Vec<_> = lander_interface::names::WRENCH
            .iter()
            .chain(&REF_BOOKS)
            .map(|n| {
                VARIABLES
                    .iter()
                    .find(|v| v.name == *n)
                    .filter(|v| v.causality == Causality::Output && v.kind == Kind::Real)
                    .ok_or_else(|| format!("{n} is no Real output of the variable table"))
            })
            .collect::<Res<_>>()?;
        for &(model, scene) in MODELS {
            let dir = base.join(model);
            fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let put = |name: String, bytes: &[u8]| -> Res {
                let p = dir.join(name);
                fs::write(&p, bytes).map_err(|e| format!("{}: {e}", p.display()))
            };
            let target = dir.join(format!("{model}.fmu"));
            if scene == vars::DEFAULT_SCENE {
                fs::copy(fmu, &target).map_err(|e| format!("{}: {e}", target.display()))?;
            } else {
                // Its own model description: the scene's start value, and so its own GUID.
                let xml = vars::scene_variant_xml(scene)?;
                pack(&target, &xml, so_bytes, beds, Some(scene), extras)?;
            }
            put(
                format!("{model}_ref.opt"),
                format!("StartTime, 0.0\nStopTime, {STOP:?}\nStepSize, {STEP:?}\nRelTol, 0.0001\n")
                    .as_bytes(),
            )?;
            let mut inp = String::from("\"time\"");
            for n in INPUTS {
                write!(inp, ",\"{n}\"").unwrap();
            }
            inp.push('\n');
            for t in [0.0, STOP] {
                write!(inp, "{t:?}").unwrap();
                for u in inputs(t) {
                    write!(inp, ",{u:?}").unwrap();
                }
                inp.push('\n');
            }
            put(format!("{model}_in.csv"), inp.as_bytes())?;
            let rows = simulate(
                out_dir,
                scene,
                &outputs.iter().map(|v| v.vr).collect::<Vec<_>>(),
            )
            .map_err(|e| format!("{model}: reference run: {e}"))?;
            let mut csv = String::from("\"time\"");
            for v in &outputs {
                write!(csv, ",\"{}\"", v.name).unwrap();
            }
            csv.push('\n');
            for (t, y) in rows {
                write!(csv, "{t:?}").unwrap();
                for x in y {
                    write!(csv, ",{x:e}").unwrap();
                }
                csv.push('\n');
            }
            put(format!("{model}_ref.csv"), csv.as_bytes())?;
            put("ReadMe.txt".into(), readme(model, scene).as_bytes())?;
        }
        println!(
            "fmu_build: wrote the cross-check layout under {}",
            base.display()
        );
        Ok(())
    }

    /// The reference run through the FMU's own code path, the exported fmi2 functions of
    /// the library crate (the same code the packed .so runs): initialization with `scene`,
    /// then the descent with communication step STEP, outputs at 0 and after each step.
    fn simulate(out_dir: &Path, scene: &str, outs: &[u32]) -> Result<Vec<(f64, Vec<f64>)>, String> {
        use std::ffi::CString;
        use touchdown_fmu::ctypes::fmi2Status;
        use touchdown_fmu::fmi2_exports as x;

        // SAFETY: the FMU calls its logger as the C variadic (env, name, status, category,
        // "%s", msg); on x86-64 a non-variadic function with those arguments reads them.
        let l: touchdown_fmu::ctypes::fmi2CallbackLogger =
            unsafe { std::mem::transmute(logger as extern "C" fn(_, _, _, _, _, _)) };
        let callbacks = fmi2CallbackFunctions {
            logger: Some(l),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        // The resources folder must hold beds/: out_dir does (the packed beds' cache).
        let uri = CString::new(format!("file://{}/", out_dir.display())).unwrap();
        let name = CString::new("reference").unwrap();
        let g = CString::new(vars::variant_guid(scene)?).unwrap();
        let sc = CString::new(scene).unwrap();
        let ok = |what: &str, s: fmi2Status| -> Res {
            if s == fmi2Status::fmi2OK {
                Ok(())
            } else {
                Err(format!("{what} returned {s:?}"))
            }
        };
        let ins: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
        let n = (STOP / STEP).round() as usize;
        let mut rows = Vec::with_capacity(n + 1);
        let mut y = vec![0.0; outs.len()];
        // SAFETY: the pointers passed live across each call; the component is freed once.
        unsafe {
            let c = x::fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                g.as_ptr(),
                uri.as_ptr(),
                &callbacks,
                0,
                0,
            );
            if c.is_null() {
                return Err("fmi2Instantiate returned null".into());
            }
            let mut run = || -> Res {
                ok(
                    "fmi2SetupExperiment",
                    x::fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, STOP),
                )?;
                let vr_scene = vr("scene");
                ok(
                    "fmi2SetString",
                    x::fmi2SetString(c, &vr_scene, 1, &sc.as_ptr()),
                )?;
                ok(
                    "fmi2EnterInitializationMode",
                    x::fmi2EnterInitializationMode(c),
                )?;
                ok(
                    "fmi2ExitInitializationMode",
                    x::fmi2ExitInitializationMode(c),
                )?;
                ok(
                    "fmi2GetReal",
                    x::fmi2GetReal(c, outs.as_ptr(), outs.len(), y.as_mut_ptr()),
                )?;
                rows.push((0.0, y.clone()));
                for k in 0..n {
                    let t = k as f64 * STEP;
                    let u = inputs(t);
                    ok(
                        "fmi2SetReal",
                        x::fmi2SetReal(c, ins.as_ptr(), ins.len(), u.as_ptr()),
                    )?;
                    ok("fmi2DoStep", x::fmi2DoStep(c, t, STEP, 1))?;
                    ok(
                        "fmi2GetReal",
                        x::fmi2GetReal(c, outs.as_ptr(), outs.len(), y.as_mut_ptr()),
                    )?;
                    rows.push(((k + 1) as f64 * STEP, y.clone()));
                }
                ok("fmi2Terminate", x::fmi2Terminate(c))
            };
            let r = run();
            x::fmi2FreeInstance(c);
            r?;
        }
        Ok(rows)
    }

    /// Prints errors and warnings of the reference runs.
    extern "C" fn logger(
        _env: *mut std::ffi::c_void,
        _name: *const std::ffi::c_char,
        status: std::ffi::c_int,
        _category: *const std::ffi::c_char,
        _fmt: *const std::ffi::c_char,
        msg: *const std::ffi::c_char,
    ) {
        if status >= 1 && !msg.is_null() {
            // SAFETY: the FMU passes a NUL-terminated message.
            let m = unsafe { std::ffi::CStr::from_ptr(msg) };
            eprintln!("fmu_build: reference run: {}", m.to_string_lossy());
        }
    }

    fn readme(model: &str, scene: &str) -> String {
        format!(
            "{model}: Touchdown {version}, FMI 2.0 co-simulation, linux64\n\n\
             A DEM contact model of a lunar lander (buffer or footpad) on regolith. The master gives the\n\
             lander's pose and twist each step; the FMU answers with the contact wrench (means\n\
             over the step) and energy and soil diagnostics.\n\n\
             Scene: {scene} (the start value of the `scene` parameter in this FMU's\n\
             modelDescription.xml).\n\n\
             Experiment ({model}_in.csv, {model}_ref.opt): a constant-speed descent at\n\
             {SPEED} m/s from the start pose (lowest point 0.5 mm above the bed), 0 to {STOP} s with a\n\
             fixed communication step of {STEP} s. The two input rows are meant to be\n\
             interpolated linearly. The outputs at t are means over [t - {STEP}, t].\n\n\
             {model}_ref.csv was produced by Touchdown's packager (fmu_build) running the FMU's\n\
             own code path with these inputs; fmpy reproduces it (tests/fmpy/test_crosscheck.py).\n\n\
             {caveat}\
             System: Linux x86-64 with glibc 2.35 or newer.\n",
            version = env!("CARGO_PKG_VERSION"),
            caveat = if scene == vars::DEFAULT_SCENE {
                String::new()
            } else {
                format!(
                    "Note: this FMU differs from Touchdown.fmu (whose default scene is {}) only in\n\
                     the start value of `scene` in modelDescription.xml and in\n\
                     resources/default_scene.txt, from which the library takes the same start\n\
                     value, so importers that set no start values also run {scene}.\n\n",
                    vars::DEFAULT_SCENE
                )
            },
        )
    }
}
