//! `touchdown repose` and `touchdown penetrate`: the regolith's calibration tests.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use touchdown::engine::material::{RollingArm, RollingModel};
use touchdown::scene::penetrate::{self, PenetrateSpec, LUNAR_BEKKER};
use touchdown::scene::regolith::{regolith_material, BedSpec};
use touchdown::scene::repose::{self, ReposeSpec};

/// Lift speed, as a share of a grain's speed sqrt(g d), past which `touchdown repose` warns
/// that its heap is not quasi-static.
const QUASI_STATIC: f64 = 0.2;

/// Arguments of `touchdown repose`.
#[derive(Args, Debug)]
pub struct ReposeArgs {
    /// Grain radius, mm (the resolution).
    #[arg(long, default_value_t = 2.5)]
    resolution: f64,
    /// Number of grains.
    #[arg(long, default_value_t = 3000)]
    grains: usize,
    /// Tube radius, in grain radii.
    #[arg(long, default_value_t = 12.0)]
    tube_radii: f64,
    /// Lifting speed, m/s: slow against a grain's own speed sqrt(g d) (0.09 m/s for 2.5 mm
    /// grains under lunar gravity), so the heap forms grain by grain instead of the column
    /// slumping out of the tube (at 0.05 m/s the study's regolith read 30.5 deg, at 0.01
    /// m/s 36.5 on average over three pours).
    #[arg(long, default_value_t = 0.01)]
    lift_speed: f64,
    /// Gravity, m/s2.
    #[arg(long, default_value_t = 1.62)]
    gravity: f64,
    /// Seed of the pour.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Rolling friction coefficient (the study's 0.2; change it only to study sensitivity).
    #[arg(long, default_value_t = 0.2)]
    rolling_friction: f64,
    /// Sliding (static) friction coefficient between grains (the study's 0.44; change it
    /// only to study sensitivity).
    #[arg(long, default_value_t = 0.44)]
    friction: f64,
    /// Rolling model between grains: sd (elastic-plastic spring-dashpot) or cdt (constant torque).
    #[arg(long, default_value = "sd")]
    rolling_model: String,
    /// Lever arm of the rolling torque: radius (EDEM's standard model, as the study) or effective (R*, LIGGGHTS).
    #[arg(long, default_value = "radius")]
    rolling_arm: String,
    /// Grains as rigid two-sphere clumps of this length over width, in (1, 2] (default:
    /// spheres): the shape the study's spheres lack, to see what it adds to the angle.
    #[arg(long)]
    aspect: Option<f64>,
    /// Folder for the profile CSV.
    #[arg(long, default_value = "results/repose")]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `touchdown penetrate`.
#[derive(Args, Debug)]
pub struct PenetrateArgs {
    /// The scene whose pad is pushed into its own settled bed (the coarse level's, flat):
    /// the default, with the study lander's. Give --resolution, --pad-radius, --bed-radius
    /// or --bed-depth instead to pour a uniform layer for the test.
    #[arg(long)]
    scene: Option<String>,
    /// A poured layer's grain radius, mm [default: 2.5].
    #[arg(long)]
    resolution: Option<f64>,
    /// A poured layer's footpad radius, m [default: 0.03].
    #[arg(long)]
    pad_radius: Option<f64>,
    /// A poured layer's radius, m [default: 0.08].
    #[arg(long)]
    bed_radius: Option<f64>,
    /// A poured layer's depth, m [default: 0.05].
    #[arg(long)]
    bed_depth: Option<f64>,
    /// Pushing speed, m/s [default: 0.05; the contacts' dashpots make the bed's resistance
    /// rate-dependent: at 0.25 m/s the study bed bears 17% more at 10 cm].
    #[arg(long)]
    speed: Option<f64>,
    /// Deepest sinkage, m [default: 0.1 into a scene's bed, 0.015 into a poured layer].
    #[arg(long)]
    max_sinkage: Option<f64>,
    /// Folder of settled beds, read and kept (the bed cache; as `touchdown land --beds`).
    #[arg(long)]
    beds: Option<PathBuf>,
    /// Gravity, m/s2.
    #[arg(long, default_value_t = 1.62)]
    gravity: f64,
    /// Seed of the pour.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Folder for the curve CSV.
    #[arg(long, default_value = "results/penetrate")]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn spinner(quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new_spinner();
    pb.set_style(ProgressStyle::with_template("{spinner} {msg} ({elapsed})").expect("template"));
    pb
}

fn write_csv(
    path: &std::path::Path,
    header: &str,
    rows: impl Iterator<Item = String>,
) -> Result<(), String> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    let mut f = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    writeln!(f, "{header}").map_err(|e| e.to_string())?;
    for r in rows {
        writeln!(f, "{r}").map_err(|e| e.to_string())?;
    }
    Ok(())
}

pub(super) fn run_repose(a: ReposeArgs) -> Result<(), String> {
    if !(a.resolution.is_finite() && a.resolution > 0.0) {
        return Err("--resolution must be a positive grain radius in mm".into());
    }
    let mut material = regolith_material();
    material.rolling_friction = a.rolling_friction;
    if !(a.friction.is_finite() && a.friction > 0.0) {
        return Err(format!("--friction must be positive, got {}", a.friction));
    }
    material.friction = a.friction;
    material.rolling_model = match a.rolling_model.as_str() {
        "sd" => RollingModel::SpringDashpot,
        "cdt" => RollingModel::ConstantTorque,
        other => return Err(format!("--rolling-model must be sd or cdt, got '{other}'")),
    };
    let arm = match a.rolling_arm.as_str() {
        "radius" => RollingArm::Radius,
        "effective" => RollingArm::Effective,
        other => {
            return Err(format!(
                "--rolling-arm must be radius or effective, got '{other}'"
            ))
        }
    };
    let spec = ReposeSpec {
        material,
        arm,
        radius: a.resolution * 1e-3,
        grains: a.grains,
        tube_radii: a.tube_radii,
        lift_speed: a.lift_speed,
        gravity: a.gravity,
        seed: a.seed,
        aspect: a.aspect,
    };
    // How fast the tube rises against a grain's own speed: the heap is quasi-static only
    // well below 1 (measured: 0.11 gives the study's angle, 0.23 reads 3-4 deg low and
    // 0.56 six).
    let lift_ratio = a.lift_speed / (a.gravity * 2.0 * spec.radius).sqrt();
    if lift_ratio > QUASI_STATIC {
        log::warn!(
            "--lift-speed {} m/s is {lift_ratio:.2} of a grain's speed sqrt(g d): above \
             {QUASI_STATIC} the column slumps out of the tube and the angle reads low",
            a.lift_speed
        );
    }
    let pb = spinner(a.json);
    let t0 = std::time::Instant::now();
    let (res, _) = repose::run(&spec, &mut |stage, t| {
        pb.set_message(format!("{stage}: {t:.3} s simulated"))
    })
    .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    if !res.angle_deg.is_finite() {
        return Err(format!(
            "repose: the heap of {} grains is too small to fit its flank (fewer than two rings); use more --grains",
            res.grains
        ));
    }
    let wall = t0.elapsed().as_secs_f64();
    let per_grain = if a.aspect.is_some() { 2 } else { 1 };
    let csv = a.out.join("profile.csv");
    write_csv(
        &csv,
        "radius_m,surface_m",
        res.profile.iter().map(|(r, h)| format!("{r},{h}")),
    )?;
    if a.json {
        super::print_json(&json!({
            "angle_deg": res.angle_deg,
            "height_m": res.height_m,
            "base_radius_m": res.base_radius_m,
            "grains": res.grains / per_grain,
            "spheres": res.grains,
            "aspect": a.aspect.unwrap_or(1.0),
            "grain_radius_m": spec.radius,
            "rolling_model": a.rolling_model,
            "rolling_friction": a.rolling_friction,
            "friction": a.friction,
            "rolling_arm": a.rolling_arm,
            "lift_speed_mps": a.lift_speed,
            "lift_ratio": lift_ratio,
            "sim_time_s": res.sim_time_s,
            "wall_s": wall,
            "profile_csv": csv,
        }));
    } else {
        let shape = match a.aspect {
            Some(x) => format!(" (two-sphere clumps, aspect {x})"),
            None => String::new(),
        };
        println!(
            "repose (lifting cylinder): {} grains of {} mm{shape}",
            res.grains / per_grain,
            a.resolution
        );
        println!(
            "  angle of repose {:.1} deg (the study's regolith: 37 deg)",
            res.angle_deg
        );
        println!(
            "  heap height {:.4} m, base radius {:.4} m",
            res.height_m, res.base_radius_m
        );
        println!("  profile: {}; {wall:.1} s wall time", csv.display());
    }
    Ok(())
}

pub(super) fn run_penetrate(a: PenetrateArgs) -> Result<(), String> {
    let layer = a.resolution.is_some()
        || a.pad_radius.is_some()
        || a.bed_radius.is_some()
        || a.bed_depth.is_some();
    if layer && a.scene.is_some() {
        return Err(
            "--scene pushes the scene's own pad into its own bed: give it, or a poured \
             layer's --resolution, --pad-radius, --bed-radius and --bed-depth, not both"
                .into(),
        );
    }
    let pb = spinner(a.json);
    let t0 = std::time::Instant::now();
    let mut progress = |stage: &str, t: f64| pb.set_message(format!("{stage}: {t:.3} s simulated"));
    let (res, pad_radius, speed, max_sinkage, what) = if layer {
        let (pad, speed, max) = (
            a.pad_radius.unwrap_or(0.03),
            a.speed.unwrap_or(0.05),
            a.max_sinkage.unwrap_or(0.015),
        );
        let spec = PenetrateSpec {
            bed: BedSpec {
                radius: a.bed_radius.unwrap_or(0.08),
                depth: a.bed_depth.unwrap_or(0.05),
                fine_radius: a.resolution.unwrap_or(2.5) * 1e-3,
                growth: 1.0,
                fine_zone: a.bed_radius.unwrap_or(0.08),
                seed: a.seed,
                ..Default::default()
            },
            pad_radius: pad,
            speed,
            max_sinkage: max,
            gravity: a.gravity,
        };
        let r = penetrate::run(&spec, &mut progress).map_err(|e| e.to_string())?;
        (r, pad, speed, max, "a poured layer".to_string())
    } else {
        let scene = a
            .scene
            .clone()
            .unwrap_or_else(|| touchdown::scene::catalog::DEFAULT_SCENE.into());
        let p = touchdown::scene::catalog::SceneParams {
            seed: a.seed,
            gravity: a.gravity,
            ..Default::default()
        };
        let bed = touchdown::scene::catalog::bed_at(
            &scene,
            &p,
            touchdown::scene::catalog::BedLevel::Coarse,
        )
        .map_err(|e| format!("--scene: {e}"))?
        .ok_or_else(|| format!("--scene {scene}: the scene has no regolith bed"))?;
        let (speed, max) = (a.speed.unwrap_or(0.05), a.max_sinkage.unwrap_or(0.1));
        let beds = super::beds_folder(&a.beds);
        let folders = touchdown::scene::bed_cache::BedFolders::cache(beds.as_deref());
        let r = penetrate::run_on_bed(&bed, folders, speed, max, &mut progress)
            .map_err(|e| e.to_string())?;
        let what = format!("{scene}'s bed '{}'", bed.size.name());
        (r, bed.size.pad_radius(), speed, max, what)
    };
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let csv = a.out.join("pressure_sinkage.csv");
    write_csv(
        &csv,
        "sinkage_m,pressure_pa",
        res.sinkage_m
            .iter()
            .zip(&res.pressure_pa)
            .map(|(s, p)| format!("{s},{p}")),
    )?;
    let last = res.pressure_pa.last().copied().unwrap_or(0.0);
    let lunar_k = LUNAR_BEKKER.1 / pad_radius + LUNAR_BEKKER.2;
    if a.json {
        super::print_json(&json!({
            "sinkage_m": res.sinkage_m,
            "pressure_pa": res.pressure_pa,
            "terzaghi_surface_pa": res.terzaghi_pa.0,
            "terzaghi_at_max_sinkage_pa": res.terzaghi_pa.1,
            "bulk_density_kg_m3": res.bulk_density,
            "bekker": res.bekker,
            "lunar_bekker": {"n": LUNAR_BEKKER.0, "k_c": LUNAR_BEKKER.1, "k_phi": LUNAR_BEKKER.2,
                             "k_for_this_pad": lunar_k},
            "grains": res.grains,
            "dt_s": res.dt_s,
            "wall_s": wall,
            "curve_csv": csv,
        }));
    } else {
        println!(
            "penetrate: pad {pad_radius:.3} m radius into {what}, {} grains, at {speed} m/s",
            res.grains
        );
        println!(
            "  pressure at {max_sinkage:.4} m sinkage: {:.2} kPa",
            last / 1e3
        );
        println!(
            "  Terzaghi (c = 0, phi = 37 deg, bulk {:.0} kg/m3): {:.2} kPa at the surface, {:.2} kPa at that depth",
            res.bulk_density,
            res.terzaghi_pa.0 / 1e3,
            res.terzaghi_pa.1 / 1e3
        );
        match res.bekker {
            Some(b) => println!(
                "  Bekker fit p = K z^n: n {:.2}, K {:.3e} Pa/m^n (r2 {:.3}, {} points); lunar \
                 soil (n 1, k_c 1.4 kN/m2, k_phi 820 kN/m3): K {:.3e} Pa/m for this pad",
                b.n, b.k, b.r2, b.points, lunar_k
            ),
            None => println!("  Bekker fit: too few points past the first grain's sinkage"),
        }
        println!("  curve: {}; {wall:.1} s wall time", csv.display());
    }
    Ok(())
}
