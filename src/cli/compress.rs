//! `touchdown compress`: crush a honeycomb block between platens and write its curve, a
//! plot, VTK frames and a face layer before and after.
//!
//! Files in `--out`: `curve.csv` (time_s, displacement_m, force_n, stress_pa, strain,
//! energy_j, bonds_broken), `curve.png` (force and energy against displacement),
//! `particles_NNNN.vtp` + `bonds_NNNN.vtp` and their series `particles.pvd`, `bonds.pvd`
//! (before, `--frames` during, after), `face_before.csv` / `face_after.csv` (id, x, y, z of
//! the particles of one face layer), `summary.json`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::plot;
use touchdown::output::{csv, vtk};
use touchdown::scene::cobweb::{Die, WebDie};
use touchdown::scene::compress::{CompressSpec, CompressTest, Direction, Outcome};
use touchdown::scene::core::Core;
use touchdown::scene::foils;
use touchdown::scene::honeycomb::{FoilMaterial, HoneycombSpec};
use touchdown::world::World;

/// Arguments of `touchdown compress`.
#[derive(Args, Debug)]
pub struct CompressArgs {
    /// Core as a datasheet names it, CELL-FOIL in inches (1/8-.001) or mm (3.2-0.025mm).
    #[arg(long, conflicts_with_all = ["cell_mm", "foil_mm"])]
    core: Option<String>,
    /// Cell size across flats, mm (with --foil-mm instead of --core).
    #[arg(long, allow_hyphen_values = true)]
    cell_mm: Option<f64>,
    /// Foil thickness, mm (with --cell-mm).
    #[arg(long, allow_hyphen_values = true)]
    foil_mm: Option<f64>,
    /// What to crush: `block` (a rectangular specimen, --footprint-mm) or `cobweb` (the
    /// panel stamped by a spider-web die, --web-radius-mm etc., or by --die-outline).
    #[arg(long, default_value = "block", value_parser = ["block", "cobweb"])]
    buffer: String,
    /// Cobweb: outer radius of the web, mm.
    #[arg(long, default_value_t = 60.0, allow_hyphen_values = true)]
    web_radius_mm: f64,
    /// Cobweb: radial spokes.
    #[arg(long, default_value_t = 8)]
    spokes: usize,
    /// Cobweb: concentric rings.
    #[arg(long, default_value_t = 3)]
    rings: usize,
    /// Cobweb: strand width, mm.
    #[arg(long, default_value_t = 12.0, allow_hyphen_values = true)]
    strand_mm: f64,
    /// Cobweb: a die outline file instead of the web (`x y` in metres per line).
    #[arg(long)]
    die_outline: Option<PathBuf>,
    /// Loading direction: T (out of plane), L (ribbon, x) or W (y).
    #[arg(long, default_value = "T")]
    direction: String,
    /// Particles per cell side (r = s / 2n).
    #[arg(long, default_value_t = 2)]
    resolution: usize,
    /// Core height (T), mm.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    height_mm: f64,
    /// Footprint, mm: one number for a square, or LXxLY (L along x, W along y).
    #[arg(long, default_value = "20")]
    footprint_mm: String,
    /// Platen speed, m/s.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    speed: f64,
    /// Nominal strain at which to stop.
    #[arg(long, default_value_t = 0.75, allow_hyphen_values = true)]
    strain: f64,
    /// T: leave the end layers free (contact only) instead of glued to the platens.
    #[arg(long)]
    free_faces: bool,
    /// Single-thickness ribbon walls (a non-expanded core).
    #[arg(long)]
    single_walls: bool,
    /// Foil material file (TOML, as `touchdown calibrate` writes), or a built-in one:
    /// `al5052-ductile` (the default: 5052 that folds, calibrated at 2, 3 and 4 particles per
    /// side), `al5052-brittle` (uncalibrated 5052 whose bonds shatter), `al5052-study` (the
    /// study lander's: the ductile foil Froude-scaled to a quarter-scale model, at 2 per
    /// side) or `al5052-lander` (the small scenes' time-scaled brittle foil).
    #[arg(long, conflicts_with = "brittle")]
    material: Option<PathBuf>,
    /// The brittle foil (`al5052-brittle`): bonds that break past their strength, so the
    /// block peaks and shatters instead of folding at a plateau.
    #[arg(long, conflicts_with = "ductile")]
    brittle: bool,
    /// Bond tensile strength as a foil stress, MPa (overrides the material).
    #[arg(long)]
    tensile_mpa: Option<f64>,
    /// Bond shear strength as a foil stress, MPa (overrides the material).
    #[arg(long)]
    shear_mpa: Option<f64>,
    /// Bond radius as a multiple of t_e/sqrt(3) (overrides the material; axial stiffness kept).
    #[arg(long)]
    radius_scale: Option<f64>,
    /// Ductile bonds: plastic hinges at the foil's plastic moment, breaking only by tension
    /// or shear (overrides a brittle material file's bonds; the default foil is ductile).
    #[arg(long)]
    ductile: bool,
    /// Random offset of the particles normal to their walls, fraction of r (a perfect
    /// lattice never buckles: it stays elastic to tens of percent strain).
    #[arg(long, default_value_t = 0.05)]
    imperfection: f64,
    /// Background viscous damping, 1/s.
    #[arg(long, default_value_t = 0.0)]
    damping: f64,
    /// Time-step safety factor on the stability limit.
    #[arg(long, default_value_t = 0.2)]
    safety: f64,
    /// Curve samples over the stroke.
    #[arg(long, default_value_t = 400)]
    samples: usize,
    /// VTK frames during the run (besides before and after).
    #[arg(long, default_value_t = 3)]
    frames: usize,
    /// Face layer written before and after: x-, x+, y-, y+, top.
    #[arg(long, default_value = "y-")]
    face: String,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Output folder.
    #[arg(long, default_value = "results/compress")]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn footprint(text: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = text.split(['x', 'X', ',']).collect();
    let num = |s: &str| -> Result<f64, String> {
        s.trim()
            .parse::<f64>()
            .map_err(|_| format!("footprint-mm '{text}': cannot read '{s}'"))
    };
    let v = match parts.as_slice() {
        [a] => {
            let a = num(a)?;
            [a, a]
        }
        [a, b] => [num(a)?, num(b)?],
        _ => return Err(format!("footprint-mm '{text}': expected LX or LXxLY")),
    };
    for (k, name) in ["x (L)", "y (W)"].iter().enumerate() {
        if !(v[k].is_finite() && v[k] > 0.0) {
            return Err(format!(
                "footprint-mm {name} must be positive, got {}",
                v[k]
            ));
        }
    }
    Ok([v[0] * 1e-3, v[1] * 1e-3])
}

/// The core named by `--core` or `--cell-mm`/`--foil-mm`, or an error naming the field.
pub(crate) fn core_of(
    core: &Option<String>,
    cell_mm: Option<f64>,
    foil_mm: Option<f64>,
) -> Result<Core, String> {
    match (core, cell_mm, foil_mm) {
        (Some(c), _, _) => c
            .parse()
            .map_err(|e: touchdown::scene::core::CoreError| e.to_string()),
        (None, Some(c), Some(f)) => {
            if !(c.is_finite() && c > 0.0) {
                return Err(format!("cell-mm must be positive, got {c}"));
            }
            if !(f.is_finite() && f > 0.0) {
                return Err(format!("foil-mm must be positive, got {f}"));
            }
            Core::from_mm(c, f).map_err(|e| e.to_string())
        }
        (None, Some(_), None) => Err("foil-mm: give it with --cell-mm".into()),
        (None, None, Some(_)) => Err("cell-mm: give it with --foil-mm".into()),
        (None, None, None) => Err("core: give --core CELL-FOIL or --cell-mm and --foil-mm".into()),
    }
}

/// The foil of `--material` (or `--brittle`, or the default ductile foil at the lattice's
/// `per_side`) with the strength overrides.
pub(crate) fn material_of(
    file: &Option<PathBuf>,
    brittle: bool,
    per_side: usize,
    tensile_mpa: Option<f64>,
    shear_mpa: Option<f64>,
) -> Result<FoilMaterial, String> {
    let name = match file {
        Some(p) => p.to_string_lossy().into_owned(),
        None if brittle => "al5052-brittle".into(),
        None => foils::DEFAULT.into(),
    };
    let mut m = match file {
        // A file of a built-in foil's name wins over the built-in one.
        Some(p) if p.exists() => FoilMaterial::from_toml(
            &std::fs::read_to_string(p).map_err(|e| format!("material {}: {e}", p.display()))?,
        )
        .map_err(|e| format!("material {}: {e}", p.display()))?,
        _ => match foils::builtin(&name, per_side) {
            Some(m) => m?,
            None => {
                return Err(format!(
                    "material '{name}' is neither a readable material file nor a built-in \
                     foil ({})",
                    foils::NAMES
                ))
            }
        },
    };
    if let Some(t) = tensile_mpa {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("tensile-mpa must be positive, got {t}"));
        }
        m.tensile_strength = t * 1e6;
    }
    if let Some(s) = shear_mpa {
        if !(s.is_finite() && s > 0.0) {
            return Err(format!("shear-mpa must be positive, got {s}"));
        }
        m.shear_strength = s * 1e6;
    }
    Ok(m)
}

fn face_ids(world: &World, face: &str, band: f64) -> Result<Vec<u32>, String> {
    let ps = world.particles();
    let (axis, low) = match face {
        "x-" => (0, true),
        "x+" => (0, false),
        "y-" => (1, true),
        "y+" => (1, false),
        "top" => (2, false),
        _ => return Err(format!("face '{face}': expected x-, x+, y-, y+ or top")),
    };
    let vals: Vec<f64> = ps.pos.iter().map(|p| p[axis]).collect();
    let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let band = if axis == 2 { 0.5 * ps.radius[0] } else { band };
    let mut ids: Vec<u32> = (0..ps.len())
        .filter(|&i| {
            if low {
                vals[i] <= lo + band
            } else {
                vals[i] >= hi - band
            }
        })
        .map(|i| ps.id[i])
        .collect();
    ids.sort_unstable();
    Ok(ids)
}

fn write_face(path: &Path, world: &World, ids: &[u32]) -> Result<(), String> {
    let ps = world.particles();
    let mut index = vec![usize::MAX; ps.len()];
    for i in 0..ps.len() {
        if (ps.id[i] as usize) < index.len() {
            index[ps.id[i] as usize] = i;
        }
    }
    let rows = ids.iter().filter_map(|&id| {
        let i = *index.get(id as usize)?;
        (i != usize::MAX).then(|| {
            let p = ps.pos[i];
            vec![id as f64, p[0], p[1], p[2]]
        })
    });
    csv::write_table(path, &["id", "x_m", "y_m", "z_m"], rows)
        .map_err(|e| format!("{}: {e}", path.display()))
}

struct Frames {
    dir: PathBuf,
    particles: Vec<(f64, String)>,
    bonds: Vec<(f64, String)>,
}

impl Frames {
    fn write(&mut self, world: &World) -> Result<(), String> {
        let k = self.particles.len();
        let p = format!("particles_{k:04}.vtp");
        let b = format!("bonds_{k:04}.vtp");
        let e = |e: std::io::Error| format!("{}: {e}", self.dir.display());
        vtk::write_particles(&self.dir.join(&p), world).map_err(e)?;
        vtk::write_bonds(&self.dir.join(&b), world).map_err(e)?;
        self.particles.push((world.time(), p));
        self.bonds.push((world.time(), b));
        vtk::write_pvd(&self.dir.join("particles.pvd"), &self.particles).map_err(e)?;
        vtk::write_pvd(&self.dir.join("bonds.pvd"), &self.bonds).map_err(e)?;
        Ok(())
    }
}

/// The JSON object `compress --json` prints.
pub(crate) fn outcome_json(o: &Outcome, spec: &CompressSpec, core: &Core) -> serde_json::Value {
    let s = &o.summary;
    json!({
        "command": "compress",
        "core": core.name(),
        "cell_m": core.cell,
        "foil_m": core.foil,
        "direction": spec.direction.to_string(),
        "resolution": spec.honeycomb.per_side,
        "material": spec.honeycomb.material.name,
        "ductile": spec.honeycomb.material.ductile,
        "bonded_faces": spec.bonded_faces && spec.direction == Direction::T,
        "speed_m_s": spec.speed,
        "particles": o.info.particles,
        "bonds": o.info.bonds,
        "layers": o.info.layers,
        "radius_m": o.info.radius,
        "relative_density": o.info.relative_density,
        "nominal_relative_density": o.info.nominal_relative_density,
        "mass_kg": o.info.mass,
        "area_m2": o.area,
        "gauge_m": o.gauge,
        "peak_stress_pa": s.peak_stress_pa,
        "peak_strain": s.peak_strain,
        "plateau_stress_pa": s.plateau_stress_pa,
        "densification_strain": s.densification_strain,
        "densification_reached": s.densification_reached,
        "densification_strain_peak_rise": s.densification_strain_peak_rise,
        "absorbed_energy_j": s.absorbed_energy_j,
        "ledger_work_j": o.ledger_work_j,
        "ledger_residual_j": o.ledger_residual_j,
        "final_strain": s.final_strain,
        "bonds_broken": o.bonds_broken,
        "dt_s": o.dt,
        "steps": o.steps,
        "wall_s": o.wall_s,
    })
}

/// Builds the test from the arguments (shared with `calibrate`).
fn spec_of(a: &CompressArgs) -> Result<(CompressSpec, Core), String> {
    let core = core_of(&a.core, a.cell_mm, a.foil_mm)?;
    let direction: Direction = a.direction.parse()?;
    if !(a.height_mm.is_finite() && a.height_mm > 0.0) {
        return Err(format!("height-mm must be positive, got {}", a.height_mm));
    }
    if a.resolution == 0 {
        return Err("resolution must be at least 1 particle per cell side: zero particles".into());
    }
    let mut hs = if a.buffer == "cobweb" {
        if direction != Direction::T {
            return Err(format!(
                "--buffer cobweb is crushed through its height (T), not {direction}"
            ));
        }
        let die = match &a.die_outline {
            Some(p) => Die::outline_from_file(p).map_err(|e| e.to_string())?,
            None => Die::Web(WebDie {
                outer_radius: a.web_radius_mm * 1e-3,
                spokes: a.spokes,
                rings: a.rings,
                strand_width: a.strand_mm * 1e-3,
            }),
        };
        HoneycombSpec::cobweb(core.clone(), a.height_mm * 1e-3, die, a.resolution)
    } else {
        let fp = footprint(&a.footprint_mm)?;
        HoneycombSpec::new(core.clone(), a.height_mm * 1e-3, fp, a.resolution)
    };
    hs.double_walls = !a.single_walls;
    hs.material = material_of(
        &a.material,
        a.brittle,
        a.resolution,
        a.tensile_mpa,
        a.shear_mpa,
    )?;
    if let Some(k) = a.radius_scale {
        if !(k.is_finite() && k > 0.0) {
            return Err(format!("radius-scale must be positive, got {k}"));
        }
        hs.material.radius_scale = k;
    }
    if a.ductile {
        hs.material.ductile = true;
    }
    hs.imperfection = a.imperfection;
    let mut spec = CompressSpec::new(hs, a.speed, a.strain);
    spec.direction = direction;
    spec.bonded_faces = !a.free_faces;
    spec.damping = a.damping;
    spec.safety = a.safety;
    spec.samples = a.samples;
    spec.threads = a.threads;
    Ok((spec, core))
}

pub(super) fn run(a: CompressArgs) -> Result<(), String> {
    let (spec, core) = spec_of(&a)?;
    let t_build = Instant::now();
    let mut test = CompressTest::new(spec.clone()).map_err(|e| e.to_string())?;
    let build_s = t_build.elapsed().as_secs_f64();
    let info = test.block.info.clone();
    if !a.json {
        println!(
            "compress: {} core, {} direction, {} particles per side (r = {:.4} mm)",
            core,
            spec.direction,
            spec.honeycomb.per_side,
            info.radius * 1e3
        );
        println!(
            "  block {:.1} x {:.1} x {:.2} mm: {} particles ({} columns x {} layers), {} bonds; built in {:.2} s",
            info.footprint[0] * 1e3,
            info.footprint[1] * 1e3,
            info.height * 1e3,
            info.particles,
            info.columns,
            info.layers,
            info.bonds,
            build_s
        );
        println!(
            "  relative density {:.4} (whole cells: {:.4}), mass {:.3} g, dt {:.3e} s, {} steps",
            info.relative_density,
            info.nominal_relative_density,
            info.mass * 1e3,
            test.world().dt(),
            test.total_steps()
        );
    }
    std::fs::create_dir_all(&a.out).map_err(|e| format!("out {}: {e}", a.out.display()))?;
    let band = 0.5 * core.cell;
    let ids = face_ids(test.world(), &a.face, band)?;
    write_face(&a.out.join("face_before.csv"), test.world(), &ids)?;
    let mut frames = Frames {
        dir: a.out.clone(),
        particles: Vec::new(),
        bonds: Vec::new(),
    };
    frames.write(test.world())?;
    let pb = if a.json {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(spec.samples as u64);
        pb.set_style(
            ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} samples (eta {eta})")
                .expect("template")
                .progress_chars("=> "),
        );
        pb.set_message("crushing");
        pb
    };
    let every = (spec.samples / (a.frames + 1)).max(1);
    let mut frame_err = None;
    let samples = spec.samples;
    let outcome = test.run(&mut |w, k, _strain| {
        pb.set_position(k as u64);
        if a.frames > 0 && k % every == 0 && k < samples && k / every <= a.frames {
            if let Err(e) = frames.write(w) {
                frame_err.get_or_insert(e);
            }
        }
    });
    pb.finish_and_clear();
    if let Some(e) = frame_err {
        return Err(e);
    }
    frames.write(test.world())?;
    write_face(&a.out.join("face_after.csv"), test.world(), &ids)?;
    let rows = outcome.curve.iter().map(|p| {
        vec![
            p.time,
            p.displacement,
            p.force,
            p.stress,
            p.strain,
            p.energy,
            p.broken as f64,
        ]
    });
    let curve_csv = a.out.join("curve.csv");
    csv::write_table(
        &curve_csv,
        &[
            "time_s",
            "displacement_m",
            "force_n",
            "stress_pa",
            "strain",
            "energy_j",
            "bonds_broken",
        ],
        rows,
    )
    .map_err(|e| format!("{}: {e}", curve_csv.display()))?;
    let x: Vec<f64> = outcome.curve.iter().map(|p| p.displacement * 1e3).collect();
    let f: Vec<f64> = outcome.curve.iter().map(|p| p.force).collect();
    let en: Vec<f64> = outcome.curve.iter().map(|p| p.energy).collect();
    plot::two_axes(
        &a.out.join("curve.png"),
        &format!(
            "{} core, {}, {} compression at {} m/s ({} per side)",
            core.name(),
            spec.honeycomb.material.name,
            spec.direction,
            spec.speed,
            spec.honeycomb.per_side
        ),
        &x,
        "platen displacement (mm)",
        &f,
        "force (N)",
        &en,
        "absorbed energy (J)",
    )?;
    let v = outcome_json(&outcome, &spec, &core);
    std::fs::write(
        a.out.join("summary.json"),
        serde_json::to_string_pretty(&v).expect("JSON"),
    )
    .map_err(|e| format!("{}: {e}", a.out.display()))?;
    if a.json {
        super::print_json(&v);
    } else {
        let s = &outcome.summary;
        let mpa = |p: f64| p * 1e-6;
        // Both onsets: a ductile core's folds stack into a second, stiffer stage that the
        // efficiency criterion still counts as crushing.
        println!(
            "  peak {:.3} MPa at strain {:.3}; plateau {}; densification at strain {:.3} by the \
             efficiency criterion{}; the stress back above the peak {}",
            mpa(s.peak_stress_pa),
            s.peak_strain,
            s.plateau_stress_pa
                .map(|p| format!("{:.3} MPa", mpa(p)))
                .unwrap_or_else(|| "none".into()),
            s.densification_strain,
            if s.densification_reached {
                ""
            } else {
                " (not reached)"
            },
            s.densification_strain_peak_rise
                .map(|e| format!("at strain {e:.3}"))
                .unwrap_or_else(|| "nowhere".into()),
        );
        println!(
            "  absorbed {:.4} J (ledger work {:.4} J, residual {:.2e} J); {} bonds broken; {} steps in {:.1} s",
            s.absorbed_energy_j,
            outcome.ledger_work_j,
            outcome.ledger_residual_j,
            outcome.bonds_broken,
            outcome.steps,
            outcome.wall_s
        );
        println!("  wrote {}", a.out.display());
    }
    Ok(())
}
