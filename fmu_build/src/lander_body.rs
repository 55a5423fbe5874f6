//! LanderBody.fmu and the SSP systems: builds the `lander_body` cdylib, writes its
//! modelDescription.xml (from the crate's variable table, through the crate's own
//! `lander_body_xml`, since linking the crate here beside touchdown_fmu would give this binary
//! two sets of fmi2* symbols), zips `target/fmu/LanderBody.fmu`, then
//! `examples/landing/` with both FMUs into `target/fmu/landing.ssp` (the cobweb lander's landing)
//! and `target/fmu/landing-tiny.ssp` (the same on the tiny scene, for tests); the first is
//! copied to `examples/landing.ssp` (ignored by git).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, ZipWriter};

use super::Res;

/// The Touchdown FMU whose `scene` starts as footpad-regolith-tiny: the cross-check
/// layout's, which differs from Touchdown.fmu in that start value only.
fn tiny_touchdown(out_dir: &Path) -> PathBuf {
    out_dir
        .join("crosscheck/fmus/2.0/cs/linux64/Touchdown")
        .join(env!("CARGO_PKG_VERSION"))
        .join("FootpadRegolithTiny/FootpadRegolithTiny.fmu")
}

/// The scene the study's SSP (landing.ssp) lands: the small cobweb lander, unscaled, whose
/// body figures `examples/landing/landing.ssv` holds.
pub const COBWEB_SCENE: &str = "cobweb-lander";
/// Touchdown.fmu with [`COBWEB_SCENE`] as its start value, the one landing.ssp packs.
pub const COBWEB_FMU: &str = "Touchdown-cobweb-lander.fmu";

/// Packs LanderBody.fmu and the two SSPs into `out_dir`; `touchdown` is the Touchdown FMU
/// landing.ssp packs ([`COBWEB_FMU`]).
pub fn write(
    root: &Path,
    target: &Path,
    touchdown: &Path,
    update_xml: bool,
    platforms: &super::platforms::Platforms,
    extras: &[(String, Vec<u8>)],
) -> Res {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .current_dir(root)
        .args(["build", "--release", "-p", "lander_body"])
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("cargo build of lander_body failed ({status})"));
    }
    let release = target.join("release");
    let out = Command::new(release.join("lander_body_xml"))
        .output()
        .map_err(|e| format!("lander_body_xml: {e}"))?;
    if !out.status.success() {
        return Err(format!("lander_body_xml failed ({})", out.status));
    }
    let xml = String::from_utf8(out.stdout).map_err(|e| format!("lander_body_xml: {e}"))?;
    let checked_in = root.join("modelDescription").join("LanderBody.xml");
    super::sync_checked_in(
        &checked_in,
        &xml,
        update_xml,
        "lander_body's variable table",
    )?;
    let out_dir = target.join("fmu");
    let so = stripped(&platforms.linux64(root, target, "lander_body")?, &out_dir)?;
    let fmu = out_dir.join("LanderBody.fmu");
    let mut files = vec![
        ("modelDescription.xml", xml.into_bytes(), true),
        ("binaries/linux64/lander_body.so", so, true),
        ("documentation/index.html", DOC.as_bytes().to_vec(), true),
    ];
    files.extend(extras.iter().map(|(n, b)| (n.as_str(), b.clone(), true)));
    zip(&fmu, &files)?;
    platforms.add_win64(root, target, &fmu, "lander_body", "lander_body")?;
    println!("fmu_build: wrote {}", fmu.display());

    let src = root.join("examples/landing");
    let read = |p: &Path| fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    let ssd = read(&src.join("SystemStructure.ssd"))?;
    let lander = read(&fmu)?;
    for (name, td, ssv) in [
        ("landing.ssp", touchdown.to_path_buf(), "landing.ssv"),
        (
            "landing-tiny.ssp",
            tiny_touchdown(&out_dir),
            "landing-tiny.ssv",
        ),
    ] {
        let ssp = out_dir.join(name);
        // The FMUs are zips already: stored, not compressed again. Every SSP names its
        // parameter set resources/landing.ssv, so the one SSD serves both.
        zip(
            &ssp,
            &[
                ("SystemStructure.ssd", ssd.clone(), true),
                ("resources/landing.ssv", read(&src.join(ssv))?, true),
                ("resources/LanderBody.fmu", lander.clone(), false),
                ("resources/Touchdown.fmu", read(&td)?, false),
            ],
        )?;
        println!("fmu_build: wrote {}", ssp.display());
    }
    // The study's system also where the examples are (a build output, ignored by git: it
    // holds the built FMUs).
    let example = root.join("examples/landing.ssp");
    fs::copy(out_dir.join("landing.ssp"), &example)
        .map_err(|e| format!("{}: {e}", example.display()))?;
    println!("fmu_build: wrote {}", example.display());
    Ok(())
}

/// The library without debug sections (as Touchdown's), unstripped where `strip` is missing.
fn stripped(so: &Path, dir: &Path) -> Res<Vec<u8>> {
    let out = dir.join("lander_body.so");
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

fn zip(path: &Path, files: &[(&str, Vec<u8>, bool)]) -> Res {
    let file = fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut z = ZipWriter::new(file);
    for (name, bytes, deflate) in files {
        let method = if *deflate {
            CompressionMethod::Deflated
        } else {
            CompressionMethod::Stored
        };
        let mode = if name.ends_with(".so") { 0o755 } else { 0o644 };
        z.start_file(
            *name,
            SimpleFileOptions::default()
                .compression_method(method)
                .unix_permissions(mode),
        )
        .map_err(|e| format!("zip {name}: {e}"))?;
        z.write_all(bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    z.finish().map_err(|e| format!("zip: {e}"))?;
    Ok(())
}

const DOC: &str = r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>LanderBody FMU</title></head>
<body style="font-family:sans-serif;max-width:60em;margin:2em auto;line-height:1.4">
<h1>LanderBody</h1>
<p>The lander as a 6-DOF rigid body, an FMI 2.0 co-simulation FMU made to close the loop with
Touchdown.fmu: its outputs <code>lander.pos.{x,y,z}</code>, <code>lander.rot.{w,x,y,z}</code>,
<code>lander.vel.{x,y,z}</code>, <code>lander.omega.{x,y,z}</code> are Touchdown's inputs and its
inputs <code>contact.force.{x,y,z}</code>, <code>contact.torque.{x,y,z}</code> Touchdown's
outputs, by name. World frame, SI units, z up; the centre of mass is the body frame's origin
and the torque is about it.</p>
<h2>Integration</h2>
<p>In <code>fmi2DoStep(t, h)</code> the position moves with the velocity at t and the
orientation turns by exp(h omega(t)); then the velocity takes h (F / m + g) and the angular
momentum h tau, with F and tau the inputs set before the step (read as means over it, which is
what Touchdown's outputs are). This is the scheme of Touchdown's own masters
(<code>touchdown land</code>, <code>python/touchdown_tools/land.py</code>): first order, and it hands the
contact impulse over exactly.</p>
<p>Parameters: <code>mass</code>, principal inertia <code>inertia.{xx,yy,zz}</code> about the
body axes, the initial state <code>start.*</code> and <code>gravity</code> (down the world z
axis). Their start values are the study's footpad lander (77.6 kg, 3.6 m/s down from
Touchdown's start pose). Outputs hold the initial state from initialization mode on.</p>
<p>Supported: variable communication steps, FMU state get/set and serialization (with a
version and a CRC-32), many instances per process, <code>fmi2Reset</code>. Illegal call
sequences and bad arguments are answered with fmi2Error and a log line. Linux x86-64 with
glibc 2.35 or newer.</p>
</body></html>
"#;
