//! Scene files (`src/scene/file.rs`): the built-in scenes are the files in `scenes/`, a
//! copy of one builds the same world bit for bit, scenes of other shapes build and land
//! with closed energy books, and every malformed or impossible file is refused with a
//! message that names the key at fault.

use std::path::{Path, PathBuf};
use std::process::Command;

use touchdown::engine::body::Shape;
use touchdown::engine::vec3::*;
use touchdown::landing::{self, LandingConfig};
use touchdown::scene::bed::BedSize;
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog::{self, BedLevel, SceneParams};
use touchdown::scene::footpad::START_CLEARANCE;
use touchdown::scene::honeycomb::FoilMaterial;
use touchdown::scene::spec::{Ground, Plan, Scene};
use touchdown::world::World;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// A fresh folder for this test's files.
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-scene-files-{test}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(d: &Path, name: &str, text: &str) -> String {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// A scene's own lander figures, for the malformed-file cases to spoil.
const LANDER: &str =
    "\n[lander]\nmass_kg = 18.75\ninertia_kg_m2 = [0.64, 0.65, 0.73]\ncom_height_m = 0.28\n";

/// The tiny cobweb scene's file with `buffer.die` replaced.
fn web(die: &str) -> String {
    format!(
        "[bed]\nsize = \"tiny\"\n[buffer]\ncore = \"3/8-.002\"\nheight_m = 0.03\n\
         material = \"al5052-lander\"\nimperfection = 0.05\n[buffer.die]\n{die}\n"
    )
}

/// A footpad scene on a bed the file lays out, with `zones` (TOML array items).
fn laid_out(zones: &str) -> String {
    format!("[bed]\npad_radius_m = 0.03\nzones = [\n{zones}\n]\n")
}

/// Every particle's position, radius and material, and every bond, as bits.
fn fingerprint(w: &World) -> (Vec<u64>, usize) {
    let ps = w.particles();
    let mut bits = Vec::new();
    for k in 0..ps.len() {
        bits.extend(ps.pos[k].iter().map(|x| x.to_bits()));
        bits.push(ps.radius[k].to_bits());
        bits.push(ps.material[k] as u64);
    }
    for b in &w.bodies().bodies {
        bits.extend(b.pos.iter().map(|x| x.to_bits()));
    }
    (bits, w.bonds().len())
}

/// The error building the scene file `path` gives; panics, naming `what`, if it builds.
fn build_error(path: &str, what: &str) -> String {
    catalog::build(path, &SceneParams::default(), cache_folder(None).as_deref())
        .err()
        .unwrap_or_else(|| panic!("{what}: built"))
        .to_string()
}

/// A short landing on `scene` from `speed` (m/s) for `duration` (s), on one thread.
fn land_briefly(scene: &str, speed: f64, duration: f64) -> landing::Summary {
    let cfg = LandingConfig {
        scene: scene.into(),
        speed,
        duration,
        threads: 1,
        ..Default::default()
    };
    landing::land(&cfg, landing::model(&cfg).unwrap(), |_| {})
        .unwrap()
        .summary()
}

#[test]
fn the_built_in_scenes_are_the_files_in_scenes() {
    let mut on_disk: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    on_disk.sort();
    let mut names: Vec<String> = catalog::SCENES
        .iter()
        .map(|n| format!("{n}.toml"))
        .collect();
    names.sort();
    assert_eq!(on_disk, names, "scenes/ holds exactly the built-in scenes");
    for name in catalog::SCENES {
        let path = scenes_dir().join(format!("{name}.toml"));
        let from_file = Scene::from_file(&path).unwrap();
        assert_eq!(from_file, catalog::scene(name).unwrap(), "{name}");
        assert!(!from_file.description.is_empty(), "{name} says what it is");
    }
}

/// The crush law of the analytic level was fitted to the cobweb-lander scene's buffer: its
/// file and the law's constants must not drift apart.
#[test]
fn the_cobweb_scene_file_is_the_buffer_the_crush_law_was_fitted_to() {
    let b = catalog::scene("cobweb-lander").unwrap().buffer.unwrap();
    assert_eq!(b.height, touchdown::fidelity::COBWEB_HEIGHT);
    assert_eq!(b.plan_radius(), touchdown::fidelity::COBWEB_RADIUS);
    assert_eq!(b.material, touchdown::scene::cobweb_lander::lander_foil());
}

/// A copy of a built-in scene's file, read by its path, builds the same world bit for bit
/// (the cobweb lander on its bed, and the block on its floor).
#[test]
fn a_copied_scene_file_builds_the_built_in_world_bit_for_bit() {
    let d = dir("copy");
    for name in ["cobweb-lander-tiny", "hex-block", "four-leg-lander"] {
        let text = std::fs::read_to_string(scenes_dir().join(format!("{name}.toml"))).unwrap();
        let path = write(&d, &format!("copy-of-{name}.toml"), &text);
        let p = SceneParams {
            slope_deg: 5.0,
            ..Default::default()
        };
        let (a, sa) = catalog::build(name, &p, cache_folder(None).as_deref()).unwrap();
        let (b, sb) = catalog::build(&path, &p, cache_folder(None).as_deref()).unwrap();
        assert_eq!(fingerprint(&a), fingerprint(&b), "{name}");
        assert_eq!(sa, sb, "{name}: the lander spec");
    }
}

/// Other buffers than the built-in ones: a web of four spokes and a square block, both
/// under the lander on the tiny bed. Each holds what its file says (fewer particles than
/// the six-spoke web for four spokes; no die for the block), starts START_CLEARANCE clear
/// of the highest grain under its plan (the rule of every scene), and lands at 3.6 m/s with
/// closed books: the engine's residual within 2% of the impact energy (as tests/extremes.rs
/// holds every built-in scene to) and the buffer crushed, less than its height.
#[test]
fn scene_files_of_other_buffers_build_and_land() {
    let d = dir("other");
    let four = write(
        &d,
        "web4.toml",
        &web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015"),
    );
    let block = write(
        &d,
        "block.toml",
        "[bed]\nsize = \"tiny\"\n[buffer]\ncell_mm = 9.525\nfoil_mm = 0.0508\nheight_m = 0.03\n\
         material = \"al5052-lander\"\nimperfection = 0.05\nblock_m = [0.04, 0.04]\n",
    );
    let six = catalog::build(
        "cobweb-lander-tiny",
        &SceneParams::default(),
        cache_folder(None).as_deref(),
    )
    .unwrap()
    .0;
    let foil_count = |w: &World| {
        let foil = w.materials().id("al5052-lander").unwrap();
        w.particles()
            .material
            .iter()
            .filter(|&&m| m == foil)
            .count()
    };
    for path in [&four, &block] {
        let (w, spec) =
            catalog::build(path, &SceneParams::default(), cache_folder(None).as_deref()).unwrap();
        let n = foil_count(&w);
        if path == &four {
            assert!(
                n > 0 && n < foil_count(&six),
                "4 spokes: {n} foil particles against {} for 6",
                foil_count(&six)
            );
        } else {
            let sc = catalog::scene(path).unwrap();
            assert!(matches!(sc.buffer.unwrap().plan, Plan::Block(_)));
        }
        // Lowest foil point, world frame; the bed puts its highest grain under the pad at 0.
        let to_world = |x: V3| {
            let v = spec.frame_rot * nalgebra::Vector3::from(x);
            add([v[0], v[1], v[2]], spec.frame_pos)
        };
        let foil = w.materials().id("al5052-lander").unwrap();
        let ps = w.particles();
        let lowest = (0..ps.len())
            .filter(|&i| ps.material[i] == foil)
            .map(|i| to_world(ps.pos[i])[2] - ps.radius[i])
            .fold(f64::INFINITY, f64::min);
        assert!(
            (lowest - START_CLEARANCE).abs() < 1e-9,
            "{path}: lowest buffer point {lowest} m"
        );

        let cfg = LandingConfig {
            scene: path.clone(),
            speed: 3.6,
            duration: 0.02,
            threads: 1,
            ..Default::default()
        };
        let l = landing::land(&cfg, landing::model(&cfg).unwrap(), |_| {}).unwrap();
        let s = l.summary();
        eprintln!(
            "{path}: {n} foil particles, peak {:.1} g, stroke {:.2} mm, buffer {:.2} J, residual {:.4} J of {:.2} J",
            s.peak_overload_g,
            s.stroke_m * 1e3,
            s.buffer_energy_j,
            s.energy_residual_j,
            s.impact_energy_j
        );
        assert!(
            s.energy_residual_j.abs() < 0.02 * s.impact_energy_j,
            "{path}: residual {} J of {} J",
            s.energy_residual_j,
            s.impact_energy_j
        );
        assert!(s.buffer_energy_j > 0.0 && s.stroke_m > 0.0 && s.stroke_m < 0.03);
        assert!(s.peak_overload_g.is_finite() && s.peak_overload_g > 0.0);
    }
}

/// A material file beside the scene file, named by a relative path, is the buffer's foil;
/// the analytic level, whose crush law was fitted to another foil, refuses the scene.
#[test]
fn a_scene_names_a_material_file_beside_it() {
    let d = dir("material");
    let mut m = FoilMaterial::al5052();
    m.name = "my-foil".into();
    m.tensile_strength = 200e6;
    write(&d, "my-foil.toml", &m.to_toml());
    let path = write(
        &d,
        "lander.toml",
        &web("outer_radius_m = 0.03\nspokes = 6\nrings = 1\nstrand_width_m = 0.015")
            .replace("al5052-lander", "my-foil.toml"),
    );
    let sc = catalog::scene(&path).unwrap();
    assert_eq!(sc.buffer.as_ref().unwrap().material, m);
    let cfg = LandingConfig {
        scene: path.clone(),
        fidelity: touchdown::fidelity::Level::Analytic,
        ..Default::default()
    };
    let e = landing::model(&cfg)
        .err()
        .expect("analytic refuses another foil");
    assert!(
        e.contains("crush laws are fitted to") && e.contains("my-foil"),
        "{e}"
    );
}

/// Each malformed or impossible file is refused, the message naming the key (or the
/// combination) at fault.
#[test]
fn malformed_and_impossible_scene_files_name_the_key() {
    let d = dir("bad");
    let ok_die = "outer_radius_m = 0.03\nspokes = 6\nrings = 1\nstrand_width_m = 0.015";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown key",
            web(&ok_die.replace("spokes", "spoke")),
            "unknown field `spoke`",
        ),
        ("not TOML", "[bed\nsize = 1".into(), "TOML parse error"),
        ("empty", String::new(), "no ground"),
        (
            "two grounds",
            "[bed]\nsize = \"tiny\"\n[floor]\n".into(),
            "give [bed] or [floor], not both",
        ),
        (
            "unknown bed",
            "[bed]\nsize = \"huge\"\n".into(),
            "bed.size: unknown bed 'huge'",
        ),
        (
            "bed out of range",
            "[bed]\nsize = \"zoned9\"\n".into(),
            "zoned2 to zoned6",
        ),
        (
            "bed size a number",
            "[bed]\nsize = 3\n".into(),
            "invalid type",
        ),
        (
            "negative height",
            web(ok_die).replace("height_m = 0.03", "height_m = -0.03"),
            "buffer.height_m must be a positive length in m, got -0.03",
        ),
        (
            "missing height",
            web(ok_die).replace("height_m = 0.03\n", ""),
            "missing field `height_m`",
        ),
        (
            "NaN radius",
            web(&ok_die.replace("0.03", "nan")),
            "buffer.die.outer_radius_m must be a positive length",
        ),
        (
            "negative spokes",
            web(&ok_die.replace("spokes = 6", "spokes = -6")),
            "spokes",
        ),
        (
            "too few spokes",
            web(&ok_die.replace("spokes = 6", "spokes = 2")),
            "buffer.die: cobweb spokes must lie in [3, 64], got 2",
        ),
        (
            "web key missing",
            web(&ok_die.replace("rings = 1\n", "")),
            "missing rings",
        ),
        (
            "strands too thin",
            web(&ok_die.replace("0.015", "0.005")),
            "buffer.die: cobweb strand width 0.005 m holds no whole cell",
        ),
        (
            "die past the lander's plate",
            web(&ok_die.replace("outer_radius_m = 0.03", "outer_radius_m = 0.04")),
            "past the lander's plate (the 'tiny' bed's pad, 0.03 m in radius)",
        ),
        (
            "zero particles per side",
            web(ok_die).replace("imperfection", "particles_per_side = 0\nimperfection"),
            "buffer.particles_per_side must lie in [1, 64], got 0",
        ),
        (
            "unknown material",
            web(ok_die).replace("al5052-lander", "unobtainium"),
            "buffer.material 'unobtainium' is neither a built-in foil",
        ),
        (
            "core twice",
            web(ok_die).replace("core = \"3/8-.002\"", "core = \"3/8-.002\"\ncell_mm = 9.5"),
            "give core or cell_mm and foil_mm, not both",
        ),
        (
            "bad core",
            web(ok_die).replace("3/8-.002", "3/8-x"),
            "buffer.core '3/8-x'",
        ),
        (
            "die and block",
            web(ok_die).replace("imperfection", "block_m = [0.04, 0.04]\nimperfection"),
            "[buffer.die] or block_m, not both",
        ),
        (
            "no plan",
            web(ok_die)
                .split("[buffer.die]")
                .next()
                .unwrap()
                .to_string(),
            "buffer: no plan shape",
        ),
        (
            "floor alone",
            "[floor]\n".into(),
            "a [floor] scene needs a [buffer]",
        ),
        (
            "buffered feet too close",
            web(ok_die) + "[legs]\nhalf_span_m = 0.04\n",
            "legs.half_span_m 0.04 m puts the feet's beds",
        ),
        (
            "a leg's buffer wider than its pad",
            web(&ok_die.replace("outer_radius_m = 0.03", "outer_radius_m = 0.05"))
                + "[legs]\nhalf_span_m = 0.12\n",
            "buffer: its plan reaches 0.0500 m from the axis, past the lander's plate",
        ),
        (
            "feet too close",
            "[bed]\nsize = \"tiny\"\n[legs]\nhalf_span_m = 0.04\n".into(),
            "legs.half_span_m 0.04 m puts the feet's beds",
        ),
        (
            "time scale below 1",
            web(ok_die).replace("imperfection", "time_scale = 0.5\nimperfection"),
            "buffer.time_scale must lie in [1, 100], got 0.5",
        ),
        (
            "bed by size and layout",
            "[bed]\nsize = \"tiny\"\npad_radius_m = 0.03\n".into(),
            "give size (a settled bed) or its layout",
        ),
        ("empty bed", "[bed]\n".into(), "bed: give size"),
        (
            "layout without zones",
            "[bed]\npad_radius_m = 0.03\n".into(),
            "needs zones",
        ),
        (
            "zones not coarsening",
            laid_out("{ grain_radius_m = 0.005, rho_m = 0.045, depth_m = 0.03 },\n{ grain_radius_m = 0.0025 }"),
            "bed.zones[1].grain_radius_m 0.0025 m is not coarser than zone 0's",
        ),
        (
            "inner zone unbounded",
            laid_out("{ grain_radius_m = 0.0025 },\n{ grain_radius_m = 0.005 }"),
            "bed.zones[0]: a zone before the last needs rho_m and depth_m",
        ),
        (
            "last zone bounded",
            laid_out("{ grain_radius_m = 0.005, rho_m = 0.05, depth_m = 0.05 }"),
            "bed.zones[0]: the last zone fills the rest",
        ),
        (
            "negative grain",
            laid_out("{ grain_radius_m = -0.005 }"),
            "bed.zones[0].grain_radius_m must be a positive length",
        ),
        (
            "too many grains",
            laid_out("{ grain_radius_m = 0.0005 }"),
            "grains, more than 400000",
        ),
        (
            "container too tight",
            laid_out("{ grain_radius_m = 0.005 }")
                .replace("pad_radius_m = 0.03", "pad_radius_m = 0.03\ncontainer_radius_m = 0.035"),
            "bed.container_radius_m 0.035 m leaves less than a coarse grain's width",
        ),
        (
            "depth and impact energy",
            laid_out("{ grain_radius_m = 0.005 }")
                .replace("pad_radius_m = 0.03", "pad_radius_m = 0.03\ndepth_m = 0.1\nimpact_energy_j = 5"),
            "give depth_m or impact_energy_j",
        ),
        (
            "negative impact energy",
            laid_out("{ grain_radius_m = 0.005 }")
                .replace("pad_radius_m = 0.03", "pad_radius_m = 0.03\nimpact_energy_j = -5"),
            "bed.impact_energy_j must be a positive energy in J",
        ),
        (
            "NaN impact energy",
            laid_out("{ grain_radius_m = 0.005 }")
                .replace("pad_radius_m = 0.03", "pad_radius_m = 0.03\nimpact_energy_j = nan"),
            "bed.impact_energy_j must be a positive energy in J",
        ),
        (
            "impact energy beside a size",
            "[bed]\nsize = \"tiny\"\nimpact_energy_j = 5\n".into(),
            "give size (a settled bed) or its layout",
        ),
        (
            "five zones",
            laid_out(&["{ grain_radius_m = 0.002, rho_m = 0.01, depth_m = 0.01 }"; 5].join(",\n")),
            "bed.zones: give 1 to 4 zones, got 5",
        ),
        (
            "unknown zone key",
            laid_out("{ grain_radius = 0.005 }"),
            "unknown field `grain_radius`",
        ),
        (
            "housing wall and mesh",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nradius_m = 0.04\nmesh = \"cup.stl\"\n",
            "buffer.housing: give a wall (radius_m, height_m) or a mesh",
        ),
        (
            "housing scale without a mesh",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nscale = 0.001\n",
            "buffer.housing.scale scales a mesh",
        ),
        (
            "negative housing radius",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nradius_m = -0.04\n",
            "buffer.housing.radius_m must be a positive length",
        ),
        (
            "housing below the buffer",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nheight_m = 0.05\n",
            "buffer.housing.height_m 0.05 m reaches below the buffer",
        ),
        (
            "missing housing mesh",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nmesh = \"no-such.stl\"\n",
            "buffer.housing.mesh: i/o: cannot read STL",
        ),
        (
            "unknown housing key",
            web("outer_radius_m = 0.03\nspokes = 4\nrings = 1\nstrand_width_m = 0.015")
                + "[buffer.housing]\nshape = \"cone\"\n",
            "unknown field `shape`",
        ),
        (
            "housing on a floor",
            "[floor]\n[buffer]\ncore = \"3/8-.002\"\nheight_m = 0.03\nmaterial = \"al5052-lander\"\n\
             block_m = [0.04, 0.04]\n[buffer.housing]\nradius_m = 0.05\n"
                .into(),
            "buffer.housing: a buffer on a [floor]",
        ),
        (
            "raised part on a named bed",
            "[bed]\nsize = \"tiny\"\nraised = { radius_m = 0.05, height_m = 0.01 }\n".into(),
            "bed: give size (a settled bed) or its layout",
        ),
        (
            "raised part narrower than the pad",
            laid_out("{ grain_radius_m = 0.005 }")
                + "raised = { radius_m = 0.02, height_m = 0.01 }\n",
            "bed.raised.radius_m 0.02 m is smaller than the pad",
        ),
        (
            "raised part to the wall",
            laid_out("{ grain_radius_m = 0.005 }")
                + "raised = { radius_m = 0.075, height_m = 0.01 }\n",
            "bed.raised.radius_m 0.075 m leaves less than a coarse grain's width",
        ),
        (
            "raised part of no height",
            laid_out("{ grain_radius_m = 0.005 }")
                + "raised = { radius_m = 0.05, height_m = 0.0 }\n",
            "bed.raised.height_m must be a positive length",
        ),
        (
            "raised part higher than the bed is deep",
            laid_out("{ grain_radius_m = 0.005 }")
                + "raised = { radius_m = 0.05, height_m = 0.5 }\n",
            "bed.raised.height_m 0.5 m is more than the bed's depth",
        ),
        (
            "rolling friction on a named bed",
            "[bed]\nsize = \"tiny\"\nrolling_friction = 0.3\n".into(),
            "bed: give size (a settled bed) or its layout",
        ),
        (
            "rolling friction past 1",
            laid_out("{ grain_radius_m = 0.005 }") + "rolling_friction = 1.5\n",
            "bed.rolling_friction must lie in [0, 1], got 1.5",
        ),
        (
            "negative rolling friction",
            laid_out("{ grain_radius_m = 0.005 }") + "rolling_friction = -0.1\n",
            "bed.rolling_friction must lie in [0, 1], got -0.1",
        ),
        (
            "settling time on a named bed",
            "[bed]\nsize = \"tiny\"\nsettle_s = 10\n".into(),
            "bed: give size (a settled bed) or its layout",
        ),
        (
            "no settling time",
            laid_out("{ grain_radius_m = 0.005 }") + "settle_s = 0\n",
            "bed.settle_s must lie in (0, 60] s of simulated time, got 0",
        ),
        (
            "settling for hours",
            laid_out("{ grain_radius_m = 0.005 }") + "settle_s = 100\n",
            "bed.settle_s must lie in (0, 60] s of simulated time, got 100",
        ),
        (
            "unknown raised key",
            laid_out("{ grain_radius_m = 0.005 }") + "raised = { radius = 0.05, height_m = 0.01 }\n",
            "unknown field `radius`",
        ),
        (
            "missing outline file",
            web("outline = \"no-such-outline.txt\""),
            "buffer.die.outline: die outline",
        ),
        (
            "lander without mass",
            web(ok_die) + "\n[lander]\ninertia_kg_m2 = [1.0, 1.0, 1.0]\ncom_height_m = 0.2\n",
            "missing field `mass_kg`",
        ),
        (
            "lander of negative mass",
            web(ok_die) + &LANDER.replace("mass_kg = 18.75", "mass_kg = -1"),
            "lander.mass_kg must be a positive mass",
        ),
        (
            "lander of impossible inertia",
            web(ok_die) + &LANDER.replace("[0.64, 0.65, 0.73]", "[0.1, 0.1, 0.73]"),
            "no body has these principal moments",
        ),
        (
            "lander inertia of NaN",
            web(ok_die) + &LANDER.replace("0.65", "nan"),
            "lander.inertia_kg_m2 must be three positive moments",
        ),
        (
            "centre of mass below the ground",
            web(ok_die) + &LANDER.replace("com_height_m = 0.28", "com_height_m = 0"),
            "lander.com_height_m must be a positive length",
        ),
        (
            "bed enlarged past 4",
            "[bed]\nsize = \"full\"\nscale = 5\n".into(),
            "bed.scale must lie in [1, 4]",
        ),
        (
            "model larger than full scale",
            web(ok_die) + "\n[similitude]\nlength_scale = 4\n",
            "similitude.length_scale must lie in (0, 1]",
        ),
        (
            "study foil at another resolution",
            web(ok_die).replace("material = \"al5052-lander\"", "material = \"al5052-study\""),
            "calibrated at 2 particles per cell side",
        ),
    ];
    for (what, text, want) in cases {
        let path = write(&d, "bad.toml", &text);
        let e = match catalog::scene(&path) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        eprintln!("{what}: {e}");
        assert!(e.contains(want), "{what}: '{e}' lacks '{want}'");
        assert!(e.contains("bad.toml"), "{what}: '{e}' names no file");
    }
    let e = catalog::scene("no/such/scene.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("scene file no/such/scene.toml"), "{e}");
    let e = catalog::scene("lunar-base").unwrap_err().to_string();
    assert!(
        e.contains("unknown scene 'lunar-base'") && e.contains(".toml"),
        "{e}"
    );
}

/// `touchdown land --scene FILE` takes a scene file: a bad one exits non-zero with the
/// key's name on stderr and writes nothing on stdout.
#[test]
fn the_cli_lands_on_a_scene_file_and_refuses_a_bad_one() {
    let d = dir("cli");
    let bad = write(
        &d,
        "bad.toml",
        &web("outer_radius_m = 0.03\nspoke = 6\nrings = 1\nstrand_width_m = 0.015"),
    );
    let good = write(
        &d,
        "web5.toml",
        &web("outer_radius_m = 0.03\nspokes = 5\nrings = 1\nstrand_width_m = 0.015"),
    );
    let exe = env!("CARGO_BIN_EXE_touchdown");
    let out = Command::new(exe)
        .args(["land", "--json", "--duration", "0.002", "--scene", &bad])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("unknown field `spoke`"), "{err}");

    let out = Command::new(exe)
        .args(["land", "--json", "--duration", "0.002", "--scene", &good])
        .args(["--out", d.join("out").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scene"], good.as_str(), "{v}");
    assert!(d.join("out/landing.csv").exists());

    // `touchdown scene FILE` says what the file holds; the counts are the world's at the
    // level it shows by default, coarse (the coarse-grained bed).
    let out = Command::new(exe)
        .args([
            "scene",
            "--json",
            &good,
            "--beds",
            d.join("beds").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (w, _) = catalog::build_at(&good, &SceneParams::default(), None, BedLevel::Coarse).unwrap();
    assert_eq!(v["particles"], w.particles().len(), "{v}");
    assert_eq!(v["bonds"], w.bonds().len(), "{v}");
    assert_eq!(
        v["grains"].as_u64().unwrap() + v["buffer_particles"].as_u64().unwrap(),
        w.particles().len() as u64
    );
    let out = Command::new(exe)
        .args(["scene", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenes"].as_array().unwrap().len(), catalog::SCENES.len());
    let out = Command::new(exe).args(["scene", &bad]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown field `spoke`"));
}

/// A bed laid out by the study's rule under the tiny pad (2.5 mm grains within 1.5 pad
/// radii and one pad radius down, 5 mm beyond; the container and depth left to their
/// defaults, 2.5 and 4 pad radii) is the fine level's tiny bed, poured and settled bit for
/// bit; such a scene has no fine level of its own.
/// `impact_energy_j` sizes a laid-out bed's depth by the rule of
/// `custom_bed::depth_for_impact` (the sinkage the impact takes plus four pad radii), deeper
/// for a harder impact, and the study's four radii when the impact is slight; the
/// container stays the study's 2.5 radii. Parsing only: no bed is settled.
#[test]
fn a_bed_sized_for_its_impact_is_deeper_for_a_harder_one() {
    use touchdown::scene::custom_bed::depth_for_impact;
    let d = dir("impact");
    let depth_of = |e: f64| {
        let text = laid_out("{ grain_radius_m = 0.005 }").replace(
            "pad_radius_m = 0.03",
            &format!("pad_radius_m = 0.1\nimpact_energy_j = {e:?}"),
        );
        match Scene::from_toml(&text, &d).unwrap().ground {
            Ground::Bed(BedSize::Custom(c)) => (c.depth, c.container_radius),
            g => panic!("not a laid-out bed: {g:?}"),
        }
    };
    let (soft, wall) = depth_of(1e-6);
    let (hard, _) = depth_of(518.0);
    assert_eq!(wall, 0.25);
    assert_eq!(hard, depth_for_impact(0.1, 518.0).unwrap());
    assert!((soft - 0.4).abs() < 1e-4, "a slight impact: {soft} m");
    // The cobweb lander's 3.6 m/s landing put 518 J into the coarse level's bed and sank
    // 158.8 mm (docs/src/measured.md, "The fidelity ladder"): the rule's sinkage comes from the bearing law
    // fitted to those landings, whose sinkage it matches within 12.8% at worst; 15% here.
    let sink = hard - 0.4;
    assert!(
        (sink / 0.1588 - 1.0).abs() < 0.15,
        "rule's sinkage {sink} m"
    );
}

#[test]
fn a_bed_laid_out_by_the_studys_rule_is_the_fine_tiny_bed() {
    let d = dir("laid-out");
    let path = write(
        &d,
        "graded.toml",
        &laid_out(
            "{ grain_radius_m = 0.0025, rho_m = 0.045, depth_m = 0.03 },\n\
             { grain_radius_m = 0.005 }",
        ),
    );
    let p = SceneParams::default();
    let (a, sa) = catalog::build_at(&path, &p, None, BedLevel::Named).unwrap();
    let (b, sb) = catalog::build_at("footpad-regolith-tiny", &p, None, BedLevel::Fine).unwrap();
    assert_eq!(fingerprint(&a), fingerprint(&b));
    assert_eq!(sa, sb);
    let e = catalog::build_at(&path, &p, None, BedLevel::Fine)
        .err()
        .expect("no fine level");
    assert!(e.to_string().contains("lays out its own bed"), "{e}");
}

/// The coarse-grained rung is the study's rule with every grain doubled and the rolling
/// friction recalibrated: laid out so in a file, it is the named `coarse-grained-tiny` bed
/// bit for bit, its grains carrying that rolling friction; the same layout of the study's
/// grains (0.2) settles to another bed, so the file's key reaches the grains.
#[test]
fn a_bed_laid_out_coarse_grained_is_the_coarse_grained_tiny_bed() {
    let d = dir("coarse-grained");
    let zones = "{ grain_radius_m = 0.005, rho_m = 0.045, depth_m = 0.03 },\n\
                 { grain_radius_m = 0.01 }";
    let mu = touchdown::scene::bed::COARSE_GRAINED_ROLLING_FRICTION;
    let recalibrated = write(
        &d,
        "cg.toml",
        &(laid_out(zones) + &format!("rolling_friction = {mu:?}\n")),
    );
    let study = write(&d, "cg-study.toml", &laid_out(zones));
    let named = write(&d, "named.toml", "[bed]\nsize = \"coarse-grained-tiny\"\n");
    let p = SceneParams::default();
    let (a, sa) = catalog::build_at(&recalibrated, &p, None, BedLevel::Named).unwrap();
    let (b, sb) = catalog::build_at(&named, &p, None, BedLevel::Named).unwrap();
    assert_eq!(fingerprint(&a), fingerprint(&b));
    assert_eq!(sa, sb);
    let grain = a.particles().material[0];
    assert_eq!(a.materials().get(grain).rolling_friction, mu);
    let (c, _) = catalog::build_at(&study, &p, None, BedLevel::Named).unwrap();
    assert_eq!(
        c.materials()
            .get(c.particles().material[0])
            .rolling_friction,
        0.2
    );
    assert_ne!(fingerprint(&a), fingerprint(&c));
}

/// A pour cut short is a bed still moving, and says so: the tiny laid-out bed given 0.06 s
/// of settling (its grains fall for about a second) starts the landing with most of its
/// grains in the air, and the landing's bed caution names the share; given the default,
/// it settles (fewer than a tenth moving: the measured named beds move 1-4%, at the wall
/// and the surface) and no caution is raised. Refused keys are in the list above.
#[test]
fn a_bed_whose_pour_ran_out_of_time_is_flagged() {
    let d = dir("settle");
    let zones = "{ grain_radius_m = 0.005 }";
    let cut = write(&d, "cut.toml", &(laid_out(zones) + "settle_s = 0.06\n"));
    let full = write(&d, "full.toml", &laid_out(zones));
    let p = SceneParams::default();
    let (w, spec) = catalog::build_at(&cut, &p, None, BedLevel::Named).unwrap();
    let bed = touchdown::landing::BedGeometry::of(&w, &spec).unwrap();
    assert!(2 * bed.moving_grains > bed.grains, "{bed:?}");
    let c = bed.caution().expect("a bed still falling is flagged");
    assert!(c.contains("had not settled"), "{c}");
    let (mut w, spec) = catalog::build_at(&full, &p, None, BedLevel::Named).unwrap();
    let bed = touchdown::landing::BedGeometry::of(&w, &spec).unwrap();
    assert!(10 * bed.moving_grains < bed.grains, "{bed:?}");
    assert!(
        !bed.caution()
            .unwrap_or_default()
            .contains("had not settled"),
        "{bed:?}"
    );
    // The still grains (those sleeping could take at once): every grain once the bed is
    // stopped by hand; then one grain spun so that its rim, not its centre, moves at twice
    // the sleep speed, and one moving at half of it.
    let v_sleep = touchdown::engine::pipeline::Sleep::default().speed;
    let ps = w.particles_mut();
    for k in 0..ps.len() {
        ps.vel[k] = [0.0; 3];
        ps.omega[k] = [0.0; 3];
    }
    ps.omega[0] = [0.0, 2.0 * v_sleep / ps.radius[0], 0.0];
    ps.vel[1] = [0.5 * v_sleep, 0.0, 0.0];
    let still = touchdown::landing::BedGeometry::of(&w, &spec).unwrap();
    assert_eq!(still.grains, bed.grains);
    assert_eq!(still.still_grains, still.grains - 1, "{still:?}");
    assert_eq!(still.moving_grains, 0);
}

/// The example scene on the calibrated ductile foil reads: its material is the calibrated
/// file's, time-scaled by 25 (modulus down, density up, strengths kept), at 2 per side.
#[test]
fn the_ductile_example_scene_reads_the_calibrated_foil_time_scaled() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let sc = Scene::from_file(&root.join("examples/scenes/cobweb-lander-ductile.toml")).unwrap();
    let b = sc.buffer.unwrap();
    let file = FoilMaterial::from_toml(
        &std::fs::read_to_string(root.join("assets/materials/al5052-ductile-r2.toml")).unwrap(),
    )
    .unwrap();
    assert!(b.material.ductile && b.per_side == 2);
    assert_eq!(b.material.young, file.young / 25.0);
    assert_eq!(b.material.density, file.density * 25.0);
    assert_eq!(b.material.tensile_strength, file.tensile_strength);
    assert_eq!(b.material.shear_strength, file.shear_strength);
}

/// Every example scene file reads (they are documentation as much as inputs).
#[test]
fn the_example_scene_files_read() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let sc = Scene::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(!sc.description.is_empty(), "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 2, "{n} example scenes");
}

/// Top of the bed (m, terrain frame) over the grains whose centre lies `lo..hi` from the
/// axis: the mean over 1 cm columns of each column's highest grain top, so one loose grain
/// does not set it.
fn surface(w: &World, lo: f64, hi: f64) -> f64 {
    let ps = w.particles();
    let mut tops: std::collections::HashMap<(i64, i64), f64> = Default::default();
    for k in 0..ps.len() {
        let [x, y, z] = ps.pos[k];
        if (lo..hi).contains(&x.hypot(y)) {
            let key = ((x / 0.01).floor() as i64, (y / 0.01).floor() as i64);
            let t = tops.entry(key).or_insert(f64::NEG_INFINITY);
            *t = t.max(z + ps.radius[k]);
        }
    }
    assert!(tops.len() >= 4, "{} columns in {lo}..{hi} m", tops.len());
    tops.values().sum::<f64>() / tops.len() as f64
}

/// A raised middle part (the study's "middle protrusion"), as the example scene lays it out:
/// a disk 0.06 m in radius raised 15 mm over a graded bed. After settling, the middle
/// (within the pad's radius) stands above the rest of the surface (near the wall) by the
/// height asked, within 35%: the top layer is three 5 mm grains thick, so the surface is
/// known to half a grain (17%), and the lattice's stretch assumes a settled packing of 0.6
/// where beds settle at 0.55-0.6 (9%). Without the raised part the same bed's middle
/// stands less than half as high above its rim (measured: 14.0 mm with, 4.3 mm without:
/// the fine zone settles a little proud of the coarse one), so the rise is the raised
/// part's.
#[test]
fn a_raised_middle_part_stands_above_the_bed_after_settling() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let example = root.join("examples/scenes/footpad-raised.toml");
    let text = std::fs::read_to_string(&example).unwrap();
    let d = dir("raised");
    let raised = write(&d, "raised.toml", &text);
    let flat = write(
        &d,
        "flat.toml",
        &text.replace("raised = { radius_m = 0.06, height_m = 0.015 }", ""),
    );
    let p = SceneParams::default();
    let (w, _) = catalog::build_at(&raised, &p, None, BedLevel::Named).unwrap();
    let (mid, rim) = (surface(&w, 0.0, 0.03), surface(&w, 0.09, 0.11));
    let (f, _) = catalog::build_at(&flat, &p, None, BedLevel::Named).unwrap();
    let (fmid, frim) = (surface(&f, 0.0, 0.03), surface(&f, 0.09, 0.11));
    eprintln!("raised: middle {mid:.4} m, near the wall {rim:.4} m; flat: {fmid:.4}, {frim:.4}");
    let rise = mid - rim;
    assert!(
        (0.65 * 0.015..1.35 * 0.015).contains(&rise),
        "the middle stands {rise} m above the rest, 0.015 m asked"
    );
    assert!(
        (fmid - frim).abs() < 0.5 * rise,
        "the flat bed's middle and rim differ by {} m, the raised one's by {rise} m",
        fmid - frim
    );
    assert!(w.particles().len() > f.particles().len());
}

/// An ASCII STL of an open cup wall: a cylinder of `radius` about z from z = 0 down to
/// `-depth`, in `segments` flat panels (two facets each), coordinates in mm.
fn cup_stl(radius_mm: f64, depth_mm: f64, segments: usize) -> String {
    let mut s = String::from("solid cup\n");
    let at = |k: usize| {
        let a = k as f64 * std::f64::consts::TAU / segments as f64;
        (radius_mm * a.cos(), radius_mm * a.sin())
    };
    for k in 0..segments {
        let ((x0, y0), (x1, y1)) = (at(k), at(k + 1));
        for tri in [
            [(x0, y0, 0.0), (x1, y1, 0.0), (x1, y1, -depth_mm)],
            [(x0, y0, 0.0), (x1, y1, -depth_mm), (x0, y0, -depth_mm)],
        ] {
            s += "facet normal 0 0 0\n outer loop\n";
            for (x, y, z) in tri {
                s += &format!("  vertex {x} {y} {z}\n");
            }
            s += " endloop\nendfacet\n";
        }
    }
    s + "endsolid cup\n"
}

/// The housing as an STL mesh (`[buffer.housing] mesh`, in mm with scale 0.001): a cup of
/// 64 panels, 33.5 mm in radius and 15 mm deep, on the tiny cobweb scene. It builds as a
/// mesh body hung from the plate, lands with the books closed (residual within 2% of the
/// impact energy, as every landing test), and gives the peak overload of a smooth wall of
/// the same radius and height (`radius_m`, `height_m`) within 10%: the panels sit within
/// 0.04 mm of that circle, and moving the smooth wall by 0.05 mm (33.5 / 33.55 / 33.6 mm)
/// moves this short landing's peak by 4-6% each way (68.4 / 65.5 / 64.0 g, measured:
/// crushed foil brushes the wall), so 10% is that spread, twice. A cup too narrow, or one
/// left in mm, is refused naming the key.
#[test]
fn a_mesh_housing_is_the_lander_s_rigid_housing() {
    let d = dir("housing");
    let tiny = std::fs::read_to_string(scenes_dir().join("cobweb-lander-tiny.toml")).unwrap();
    std::fs::write(d.join("cup.stl"), cup_stl(33.5, 15.0, 64)).unwrap();
    std::fs::write(d.join("narrow.stl"), cup_stl(25.0, 15.0, 64)).unwrap();
    let with = |h: &str| format!("{tiny}\n[buffer.housing]\n{h}\n");
    let cup = write(&d, "cup.toml", &with("mesh = \"cup.stl\"\nscale = 0.001"));
    let (w, spec) =
        catalog::build(&cup, &SceneParams::default(), cache_folder(None).as_deref()).unwrap();
    let housing = w
        .bodies()
        .bodies
        .iter()
        .find(|b| b.name == "housing")
        .expect("a housing body");
    assert!(matches!(housing.shape, Shape::Mesh(_)));
    assert!(spec
        .bodies
        .iter()
        .any(|b| w.bodies().bodies[b.id].name == "housing"));

    let land = |scene: &str| land_briefly(scene, 3.6, 0.02);
    let smooth = write(
        &d,
        "wall.toml",
        &with("radius_m = 0.0335\nheight_m = 0.015"),
    );
    let (m, wall) = (land(&cup), land(&smooth));
    eprintln!(
        "mesh housing: peak {:.2} g, stroke {:.2} mm, residual {:.4} J of {:.2} J; \
         wall: peak {:.2} g, stroke {:.2} mm",
        m.peak_overload_g,
        m.stroke_m * 1e3,
        m.energy_residual_j,
        m.impact_energy_j,
        wall.peak_overload_g,
        wall.stroke_m * 1e3
    );
    assert!(m.energy_residual_j.abs() < 0.02 * m.impact_energy_j);
    assert!(m.stroke_m > 0.0 && m.stroke_m < 0.03);
    assert!(
        (m.peak_overload_g / wall.peak_overload_g - 1.0).abs() < 0.10,
        "mesh {} g against the wall's {} g",
        m.peak_overload_g,
        wall.peak_overload_g
    );

    for (what, h, want) in [
        (
            "narrow",
            "mesh = \"narrow.stl\"\nscale = 0.001",
            "buffer.housing.mesh narrow.stl: it cuts through",
        ),
        (
            "in mm",
            "mesh = \"cup.stl\"",
            "buffer.housing.mesh cup.stl: it reaches 15.0000 m below the plate",
        ),
    ] {
        let e = build_error(&write(&d, &format!("{what}.toml"), &with(h)), what);
        assert!(e.contains(want), "{what}: {e}");
    }
}

/// A footplate (`[buffer.footplate]`: a rigid disk of its own mass under the buffer, free,
/// not fixed to the lander) on the tiny cobweb scene. It is built as a dynamic body, the
/// lander's lowest point: its bottom START_CLEARANCE above the highest grain, the buffer
/// resting just above it. Landing at 2 m/s the books close (residual within 2% of the
/// impact energy, as every landing test), and the lander lands as on a rigid pad: the
/// buffer's crush load, 1.47 MPa on its 0.0026 m2 plan (3.8 kN, 56 g on 6.98 kg), is more
/// than a rigid pad's peak, so the buffer stays elastic on the plate and the peak overload
/// is the rigid footpad scene's within 15% (the chaotic spread of these short landings is
/// 4-6%, see the housing test, and the plate adds 4% to the mass the soil stops) where the
/// bare buffer's, digging in grain by grain, is lower by more than that spread. On the
/// coarse-grained tiny bed the soft soil bounds the peak, so the gap is small (measured
/// 2026-12-20: plate 18.4 g, rigid pad 18.9 g, bare buffer 16.9 g, -10.5%; on the scenes'
/// 5 cm bed it was 42.2, 44.5 and 26.2 g).
#[test]
fn a_footplate_under_the_buffer_lands_as_a_rigid_pad() {
    let d = dir("footplate");
    let tiny = std::fs::read_to_string(scenes_dir().join("cobweb-lander-tiny.toml")).unwrap();
    let with = |f: &str| format!("{tiny}\n[buffer.footplate]\n{f}\n");
    let path = write(
        &d,
        "plate.toml",
        &with("thickness_m = 0.004\nmass_kg = 0.3\nradius_m = 0.03"),
    );
    let (w, spec) = catalog::build(
        &path,
        &SceneParams::default(),
        cache_folder(None).as_deref(),
    )
    .unwrap();
    let plate = w
        .bodies()
        .bodies
        .iter()
        .find(|b| b.name == "footplate")
        .expect("a footplate body");
    assert!((plate.mass() - 0.3).abs() < 1e-12);
    assert!(!spec
        .bodies
        .iter()
        .any(|b| w.bodies().bodies[b.id].name == "footplate"));
    // World frame: the bed puts its highest grain under the pad at z = 0.
    let to_world = |x: V3| {
        let v = spec.frame_rot * nalgebra::Vector3::from(x);
        add([v[0], v[1], v[2]], spec.frame_pos)
    };
    let plate_bottom = to_world(plate.pos)[2] - 0.002;
    assert!(
        (plate_bottom - START_CLEARANCE).abs() < 1e-9,
        "plate bottom at {plate_bottom} m"
    );
    let foil = w.materials().id("al5052-lander").unwrap();
    let ps = w.particles();
    let lowest = (0..ps.len())
        .filter(|&i| ps.material[i] == foil)
        .map(|i| to_world(ps.pos[i])[2] - ps.radius[i])
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest > plate_bottom + 0.004 && lowest < plate_bottom + 0.0045,
        "buffer bottom {lowest} m over a plate from {plate_bottom} m"
    );

    let land = |scene: &str| land_briefly(scene, 2.0, 0.03);
    let (s, pad, bare) = (
        land(&path),
        land("footpad-regolith-tiny"),
        land("cobweb-lander-tiny"),
    );
    eprintln!(
        "footplate: peak {:.2} g, stroke {:.2} mm, sinkage {:.2} mm, residual {:.4} J of {:.2} J; \
         rigid pad {:.2} g; bare buffer {:.2} g",
        s.peak_overload_g,
        s.stroke_m * 1e3,
        s.sinkage_m * 1e3,
        s.energy_residual_j,
        s.impact_energy_j,
        pad.peak_overload_g,
        bare.peak_overload_g
    );
    assert!(s.energy_residual_j.abs() < 0.02 * s.impact_energy_j);
    assert!(s.sinkage_m > 0.0 && s.stroke_m < 0.03);
    assert!(
        (s.peak_overload_g / pad.peak_overload_g - 1.0).abs() < 0.15,
        "footplate {} g against the rigid pad's {} g",
        s.peak_overload_g,
        pad.peak_overload_g
    );
    assert!(
        bare.peak_overload_g < 0.95 * pad.peak_overload_g,
        "bare buffer {} g against the rigid pad's {} g",
        bare.peak_overload_g,
        pad.peak_overload_g
    );

    // The analytic level takes the plate as massless: its disk already bears on the whole
    // footprint, so the model is the bare buffer's, number for number.
    let analytic = |scene: &str| {
        touchdown::fidelity::analytic_scene(scene, &SceneParams::default())
            .unwrap()
            .0
    };
    assert_eq!(analytic(&path), analytic("cobweb-lander-tiny"));

    for (what, f, want) in [
        (
            "narrow",
            "thickness_m = 0.004\nmass_kg = 0.3\nradius_m = 0.02",
            "buffer.footplate.radius_m 0.02 m is smaller than the buffer's plan",
        ),
        (
            "wide",
            "thickness_m = 0.004\nmass_kg = 0.3\nradius_m = 0.05",
            "buffer.footplate.radius_m 0.05 m reaches past the lander's plate",
        ),
        (
            "massless",
            "thickness_m = 0.004\nmass_kg = 0.0",
            "buffer.footplate.mass_kg must be a positive mass",
        ),
        (
            "flat",
            "thickness_m = -0.004\nmass_kg = 0.3",
            "buffer.footplate.thickness_m must be a positive length",
        ),
        (
            "unknown key",
            "thickness_m = 0.004\nmass = 0.3",
            "unknown field `mass`",
        ),
    ] {
        let p = write(&d, &format!("{what}.toml"), &with(f));
        let e = catalog::scene(&p)
            .err()
            .unwrap_or_else(|| panic!("{what}: read"))
            .to_string();
        assert!(e.contains(want), "{what}: {e}");
    }
    // Read, but refused when built: a plate the particles would ring (seen before this
    // check: a residual of 1e15 J at 1e-5 kg), and one a particle could pass through.
    for (what, f, want) in [
        (
            "too light",
            "thickness_m = 0.004\nmass_kg = 0.00001",
            "buffer.footplate.mass_kg 0.00001 kg is too light for the DEM step",
        ),
        (
            "too thin",
            "thickness_m = 0.001\nmass_kg = 0.3",
            "buffer.footplate.thickness_m 0.001 m is thinner than the buffer's particles",
        ),
    ] {
        let e = build_error(&write(&d, &format!("{what}.toml"), &with(f)), what);
        assert!(e.contains(want), "{what}: {e}");
    }
}
