//! `touchdown calibrate`: fit the bonded honeycomb's bond strengths to measured crush
//! stresses and write a material file that `touchdown compress --material` and scenes read.

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use touchdown::scene::calibrate::{calibrate, ciepielewski_2022, CalibrateSpec, CoreResult};
use touchdown::scene::honeycomb::FoilMaterial;

/// Arguments of `touchdown calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Particles per cell side (the resolution).
    #[arg(long, default_value_t = 2)]
    resolution: usize,
    /// Core height, mm (the measured cores were 10 mm).
    #[arg(long, default_value_t = 10.0)]
    height_mm: f64,
    /// Block size in cells across flats.
    #[arg(long, default_value_t = 3.0)]
    cells: f64,
    /// Platen speed, m/s.
    #[arg(long, default_value_t = 2.0)]
    speed: f64,
    /// Strain to crush to.
    #[arg(long, default_value_t = 0.5)]
    strain: f64,
    /// Wall imperfection, in particle radii.
    #[arg(long, default_value_t = 0.05)]
    imperfection: f64,
    /// Secant steps, at most (it stops once the mean misfit is under 1%).
    #[arg(long, default_value_t = 8)]
    iterations: usize,
    /// Brittle bonds (they break past their strength), as `compress --brittle`; the default
    /// fits the ductile foil (plastic hinges at the foil's flow stress), whose crush has a
    /// plateau as a real core's.
    #[arg(long)]
    brittle: bool,
    /// Where to write the calibrated material (TOML).
    #[arg(long, default_value = "results/calibrate/al5052-calibrated.toml")]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn line(r: &CoreResult) -> String {
    format!(
        "  {:<11} plateau {:>6.2} MPa (measured {:.2}, {:+.0}%), peak {:>6.2} MPa (measured {:.2}, {:+.0}%)",
        r.core,
        r.plateau_pa / 1e6,
        r.target_plateau_pa / 1e6,
        100.0 * r.plateau_error,
        r.peak_pa / 1e6,
        r.target_peak_pa / 1e6,
        100.0 * r.peak_error
    )
}

pub(super) fn run(a: CalibrateArgs) -> Result<(), String> {
    if a.resolution == 0 {
        return Err("--resolution must be at least 1 particle per cell side".into());
    }
    for (flag, v) in [
        ("--height-mm", a.height_mm),
        ("--speed", a.speed),
        ("--strain", a.strain),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("{flag} must be positive, got {v}"));
        }
    }
    let spec = CalibrateSpec {
        per_side: a.resolution,
        height: a.height_mm * 1e-3,
        cells: a.cells,
        speed: a.speed,
        max_strain: a.strain,
        imperfection: a.imperfection,
        base: FoilMaterial {
            ductile: !a.brittle,
            ..FoilMaterial::al5052()
        },
        iterations: a.iterations,
    };
    let (targets, checks) = ciepielewski_2022();
    let pb = if a.json {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new_spinner();
        pb.set_style(
            ProgressStyle::with_template("{spinner} run {msg} ({elapsed})").expect("template"),
        );
        pb
    };
    let t0 = std::time::Instant::now();
    let c = calibrate(&spec, &targets, &checks, &mut |n, what| {
        pb.set_message(format!("{n}: {what}"))
    })
    .map_err(|e| e.to_string())?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    if let Some(d) = a.out.parent() {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    std::fs::write(&a.out, c.material.to_toml())
        .map_err(|e| format!("{}: {e}", a.out.display()))?;
    if a.json {
        super::print_json(&json!({
            "scale": c.scale,
            "tensile_strength_pa": c.tensile_strength_pa,
            "shear_strength_pa": c.shear_strength_pa,
            "calibration": c.calibration,
            "prediction": c.prediction,
            "resolution": a.resolution,
            "runs": c.runs,
            "wall_s": wall,
            "material_file": a.out,
        }));
    } else {
        println!(
            "calibrate: {} per cell side, bond strengths x{:.3}: tensile {:.1} MPa, shear {:.1} MPa ({} runs, {wall:.0} s)",
            a.resolution,
            c.scale,
            c.tensile_strength_pa / 1e6,
            c.shear_strength_pa / 1e6,
            c.runs
        );
        println!("calibration cores (physics.md section 1):");
        for r in &c.calibration {
            println!("{}", line(r));
        }
        println!("prediction cores, no further tuning:");
        for r in &c.prediction {
            println!("{}", line(r));
        }
        println!("material: {}", a.out.display());
    }
    Ok(())
}
