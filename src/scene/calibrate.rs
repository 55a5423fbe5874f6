//! Calibration of the bonded honeycomb against measured crush stresses: one strength scale
//! for the bonds (tensile and shear together, their ratio kept) is searched until the
//! simulated T-direction plateaus of the calibration cores match their targets on average
//! (in log terms); the same material then predicts other cores with no further tuning.

use serde::Serialize;

use crate::engine::EngineError;
use crate::scene::compress::{CompressSpec, CompressTest};
use crate::scene::core::Core;
use crate::scene::honeycomb::{FoilMaterial, HoneycombSpec};

/// A measured core: its plateau and peak (critical) stresses, Pa.
#[derive(Clone, Debug)]
pub struct Measured {
    /// The core.
    pub core: Core,
    /// Measured plateau stress, Pa.
    pub plateau_pa: f64,
    /// Measured peak stress, Pa.
    pub peak_pa: f64,
}

/// The cores of physics.md section 1 (Ciepielewski et al. 2022, Table 4, 5052, 10 mm tall,
/// faces bonded): the first two calibrate, the last two check the prediction.
pub fn ciepielewski_2022() -> (Vec<Measured>, Vec<Measured>) {
    let m = |s: &str, plateau: f64, peak: f64| Measured {
        core: s.parse().expect("a valid core"),
        plateau_pa: plateau * 1e6,
        peak_pa: peak * 1e6,
    };
    (
        vec![m("1/8-.001", 2.64, 4.24), m("3/16-.001", 1.47, 2.19)],
        vec![m("1/8-.0007", 1.53, 1.90), m("3/16-.0007", 0.98, 1.51)],
    )
}

/// How the calibration runs its compression tests.
#[derive(Clone, Debug)]
pub struct CalibrateSpec {
    /// Particles per cell side.
    pub per_side: usize,
    /// Core height, m.
    pub height: f64,
    /// Block footprint, in cells across flats (the block is this many cells square).
    pub cells: f64,
    /// Platen speed, m/s.
    pub speed: f64,
    /// Strain to crush to.
    pub max_strain: f64,
    /// Wall imperfection, in particle radii.
    pub imperfection: f64,
    /// The material whose bond strengths are scaled.
    pub base: FoilMaterial,
    /// Secant steps on the log of the strength scale.
    pub iterations: usize,
}

impl CalibrateSpec {
    /// The calibration's standard test, as `touchdown calibrate` runs it by default and as
    /// the calibrated foils in assets/materials were fitted: 10 mm cores (the measured
    /// ones), blocks 3 cells square, crushed at 2 m/s to 50% strain, walls offset by 5% of
    /// a particle radius.
    pub fn standard(per_side: usize, base: FoilMaterial) -> Self {
        Self {
            per_side,
            height: 10e-3,
            cells: 3.0,
            speed: 2.0,
            max_strain: 0.5,
            imperfection: 0.05,
            base,
            iterations: 8,
        }
    }
}

/// One core's simulated against measured figures.
#[derive(Clone, Debug, Serialize)]
pub struct CoreResult {
    /// The core, as datasheets name it.
    pub core: String,
    /// Simulated plateau, Pa.
    pub plateau_pa: f64,
    /// Measured plateau, Pa.
    pub target_plateau_pa: f64,
    /// Simulated peak, Pa.
    pub peak_pa: f64,
    /// Measured peak, Pa.
    pub target_peak_pa: f64,
    /// Plateau error, (sim - measured) / measured.
    pub plateau_error: f64,
    /// Peak error, (sim - measured) / measured.
    pub peak_error: f64,
}

/// The calibrated material and how it does.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// Strength scale found, against the base material.
    pub scale: f64,
    /// Bond tensile strength, as a foil stress, Pa.
    pub tensile_strength_pa: f64,
    /// Bond shear strength, as a foil stress, Pa.
    pub shear_strength_pa: f64,
    /// Calibration cores.
    pub calibration: Vec<CoreResult>,
    /// Prediction cores (no further tuning).
    pub prediction: Vec<CoreResult>,
    /// Compression runs made.
    pub runs: usize,
    /// The calibrated material, to write as TOML.
    #[serde(skip)]
    pub material: FoilMaterial,
}

fn scaled(base: &FoilMaterial, k: f64) -> FoilMaterial {
    let mut m = base.clone();
    m.tensile_strength *= k;
    m.shear_strength *= k;
    m.name = format!("{}-calibrated", base.name);
    m
}

fn crush(spec: &CalibrateSpec, core: &Core, mat: &FoilMaterial) -> Result<(f64, f64), EngineError> {
    let side = spec.cells * core.cell;
    let mut hs = HoneycombSpec::new(core.clone(), spec.height, [side, side], spec.per_side);
    hs.material = mat.clone();
    hs.imperfection = spec.imperfection;
    let mut cs = CompressSpec::new(hs, spec.speed, spec.max_strain);
    cs.ledger = false;
    let mut t = CompressTest::new(cs)?;
    let o = t.run(&mut |_, _, _| {});
    // A block that shattered has no plateau: count it as zero, which drives the search up.
    Ok((
        o.summary.plateau_stress_pa.unwrap_or(0.0),
        o.summary.peak_stress_pa,
    ))
}

/// One core crushed as the calibration crushes its cores, against its measured figures: the
/// check of a calibrated foil on a core it was not fitted to.
pub fn predict(
    spec: &CalibrateSpec,
    m: &Measured,
    mat: &FoilMaterial,
) -> Result<CoreResult, EngineError> {
    Ok(result(m, crush(spec, &m.core, mat)?))
}

fn result(m: &Measured, sim: (f64, f64)) -> CoreResult {
    CoreResult {
        core: m.core.to_string(),
        plateau_pa: sim.0,
        target_plateau_pa: m.plateau_pa,
        peak_pa: sim.1,
        target_peak_pa: m.peak_pa,
        plateau_error: sim.0 / m.plateau_pa - 1.0,
        peak_error: sim.1 / m.peak_pa - 1.0,
    }
}

/// Calibrates on `targets`, then predicts `checks`. `progress(run, what)` reports each run.
pub fn calibrate(
    spec: &CalibrateSpec,
    targets: &[Measured],
    checks: &[Measured],
    progress: &mut dyn FnMut(usize, &str),
) -> Result<Calibration, EngineError> {
    if targets.is_empty() {
        return Err(EngineError::InvalidParameter(
            "calibrate: no calibration core".into(),
        ));
    }
    if !(spec.cells.is_finite() && spec.cells >= 1.0) {
        return Err(EngineError::InvalidParameter(
            "calibrate: cells must be >= 1".into(),
        ));
    }
    let mut runs = 0;
    // Mean log misfit of the plateaus at strength scale k; rises with k.
    let mut misfit = |k: f64,
                      progress: &mut dyn FnMut(usize, &str)|
     -> Result<(f64, Vec<(f64, f64)>), EngineError> {
        let mat = scaled(&spec.base, k);
        let mut sum = 0.0;
        let mut sims = Vec::new();
        for m in targets {
            runs += 1;
            progress(runs, &format!("{} at scale {k:.4}", m.core));
            let s = crush(spec, &m.core, &mat)?;
            sum += (s.0.max(1.0) / m.plateau_pa).ln();
            sims.push(s);
        }
        Ok((sum / targets.len() as f64, sims))
    };
    // Secant steps on the mean log misfit against log k, from k = 1 with slope 1 (a crush
    // stress in proportion to the strength, as a ductile lattice's is); a step that leaves
    // [0.01, 4] or a flat secant falls back to halving towards the better end. Stops once
    // the mean misfit is under 1%.
    let (lo, hi) = (0.01f64.ln(), 4f64.ln());
    let mut best = (f64::INFINITY, 1.0, Vec::new());
    let mut prev: Option<(f64, f64)> = None;
    let mut x = 0.0f64;
    for _ in 0..spec.iterations.max(1) {
        let (f, sims) = misfit(x.exp(), progress)?;
        if f.abs() < best.0 {
            best = (f.abs(), x.exp(), sims);
        }
        if f.abs() < 0.01 {
            break;
        }
        let slope = match prev {
            Some((x0, f0)) if (x - x0).abs() > 1e-12 => ((f - f0) / (x - x0)).clamp(0.2, 5.0),
            _ => 1.0,
        };
        prev = Some((x, f));
        let next = x - f / slope;
        x = if next.is_finite() && (lo..=hi).contains(&next) {
            next
        } else {
            0.5 * (x + best.1.ln())
        };
    }
    let (_, k, sims) = best;
    let material = scaled(&spec.base, k);
    let calibration = targets
        .iter()
        .zip(&sims)
        .map(|(m, s)| result(m, *s))
        .collect();
    let mut prediction = Vec::new();
    for m in checks {
        runs += 1;
        progress(runs, &format!("predict {}", m.core));
        prediction.push(result(m, crush(spec, &m.core, &material)?));
    }
    Ok(Calibration {
        scale: k,
        tensile_strength_pa: material.tensile_strength,
        shear_strength_pa: material.shear_strength,
        calibration,
        prediction,
        runs,
        material,
    })
}
