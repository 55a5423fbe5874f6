//! The penetration test: a flat rigid footpad pushed into a settled bed at constant speed,
//! giving the pressure-sinkage curve, beside the static bearing capacity of a footing and
//! Bekker's lunar law. On a scene's own bed ([`run_on_bed`]: the landings' bed and pad) or
//! on a layer poured for the test ([`run`]).

use serde::Serialize;

use crate::engine::body::{Body, Shape};
use crate::engine::EngineError;
use crate::scene::bed::FootpadParams;
use crate::scene::bed_cache::{cached_in, BedFolders};
use crate::scene::footpad::PAD_HALF_HEIGHT;
use crate::scene::regolith::{build, BedSpec};

/// A penetration test's set-up.
#[derive(Clone, Debug)]
pub struct PenetrateSpec {
    /// The bed.
    pub bed: BedSpec,
    /// Footpad radius, m.
    pub pad_radius: f64,
    /// Pushing speed, m/s.
    pub speed: f64,
    /// Deepest sinkage, m.
    pub max_sinkage: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
}

/// The curve and what it compares with.
#[derive(Clone, Debug, Serialize)]
pub struct PenetrateResult {
    /// Sinkage of the pad's face below the undisturbed surface, m.
    pub sinkage_m: Vec<f64>,
    /// Mean pressure under the pad (vertical force over its area), Pa.
    pub pressure_pa: Vec<f64>,
    /// Terzaghi's bearing capacity of the same circular footing on cohesionless soil at the
    /// repose angle, at the surface and at the deepest sinkage (surcharge gamma * depth), Pa.
    pub terzaghi_pa: (f64, f64),
    /// Bulk density of the bed near the pad, kg/m3.
    pub bulk_density: f64,
    /// Grains in the bed.
    pub grains: usize,
    /// The DEM step, s.
    pub dt_s: f64,
    /// Bekker's law fitted beyond the first grain diameter of sinkage (None: too few
    /// points).
    pub bekker: Option<BekkerFit>,
}

/// Terzaghi-Vesic bearing capacity of a circular footing of diameter `b` (m) on soil of
/// friction angle `phi_deg`, cohesion 0, unit weight `gamma` (N/m3), embedded `depth` (m):
/// q = gamma D N_q + 0.3 gamma B N_gamma, with N_q = e^(pi tan phi) tan^2(45 + phi/2) and
/// N_gamma = 2 (N_q + 1) tan phi.
pub fn terzaghi(b: f64, phi_deg: f64, gamma: f64, depth: f64) -> f64 {
    let t = phi_deg.to_radians().tan();
    let nq = (std::f64::consts::PI * t).exp()
        * (std::f64::consts::FRAC_PI_4 + 0.5 * phi_deg.to_radians())
            .tan()
            .powi(2);
    let ng = 2.0 * (nq + 1.0) * t;
    gamma * depth * nq + 0.3 * gamma * b * ng
}

/// Bekker's pressure-sinkage law p = (k_c / b + k_phi) z^n fitted to one plate: the
/// exponent and the plate's modulus K = k_c / b + k_phi (two plates of different widths b
/// separate k_c from k_phi: [`bekker_moduli`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BekkerFit {
    /// Exponent n.
    pub n: f64,
    /// Modulus K, Pa / m^n.
    pub k: f64,
    /// Coefficient of determination of the log-log fit.
    pub r2: f64,
    /// Points fitted.
    pub points: usize,
}

/// The Lunar Roving Vehicle soil's Bekker parameters (Lunar Sourcebook, physics.md
/// section 3): n = 1, k_c = 1.4 kN/m^2, k_phi = 820 kN/m^3.
pub const LUNAR_BEKKER: (f64, f64, f64) = (1.0, 1.4e3, 820e3);

/// Least squares of ln p against ln z over the points with sinkage of at least `from` (m)
/// and positive pressure: the first grain's worth of sinkage is the pad finding its seat,
/// not the soil's law. None with fewer than three such points or no spread in z.
pub fn bekker_fit(sinkage: &[f64], pressure: &[f64], from: f64) -> Option<BekkerFit> {
    let pts: Vec<(f64, f64)> = sinkage
        .iter()
        .zip(pressure)
        .filter(|&(&z, &p)| z >= from && z > 0.0 && p > 0.0)
        .map(|(&z, &p)| (z.ln(), p.ln()))
        .collect();
    let m = pts.len() as f64;
    if pts.len() < 3 {
        return None;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / m,
        pts.iter().map(|p| p.1).sum::<f64>() / m,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let n = sxy / sxx;
    let r2 = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some(BekkerFit {
        n,
        k: (my - n * mx).exp(),
        r2,
        points: pts.len(),
    })
}

/// k_c (Pa / m^(n-1)) and k_phi (Pa / m^n) from the moduli K1, K2 of two plates of widths
/// b1, b2 (m; for a circular plate its radius, as Bekker took it) fitted at one exponent:
/// K = k_c / b + k_phi is linear in 1 / b.
pub fn bekker_moduli(b1: f64, k1: f64, b2: f64, k2: f64) -> Option<(f64, f64)> {
    let d = 1.0 / b1 - 1.0 / b2;
    if !(d.abs() > 0.0 && d.is_finite()) {
        return None;
    }
    let kc = (k1 - k2) / d;
    Some((kc, k1 - kc / b1))
}

/// The penetration test on a scene's own settled bed: the scene's rigid pad (the lander's
/// plate, [`FootpadParams::size`]'s pad radius) pushed straight down from its start pose at
/// `speed` (m/s) to `max_sinkage` (m) below the undisturbed surface, on the flat bed the
/// landings stand on (read from, or settled into, the bed cache `folders`). The sinkage is
/// the pad face's depth below the surface plane the landings measure it from (through the
/// highest grain under the footprint).
pub fn run_on_bed(
    bed: &FootpadParams,
    folders: BedFolders,
    speed: f64,
    max_sinkage: f64,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<PenetrateResult, EngineError> {
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(speed) || !positive(max_sinkage) {
        return Err(EngineError::InvalidParameter(
            "penetrate: speed and max sinkage must be positive".into(),
        ));
    }
    if bed.slope_deg != 0.0 {
        return Err(EngineError::InvalidParameter(
            "penetrate: the test pushes into a flat bed".into(),
        ));
    }
    progress("settle", 0.0);
    let (mut w, spec) = cached_in(bed, folders)?;
    let id = spec.bodies[0].id;
    let pad_radius = bed.size.pad_radius();
    // The engine frame of a flat bed is the world's, shifted: the surface plane's height.
    let surface = spec.surface_point[2] - spec.frame_pos[2];
    let (grains, largest, bulk) = {
        let (ps, mats) = (w.particles(), w.materials());
        let regolith: Vec<usize> = (0..ps.len())
            .filter(|&k| mats.get(ps.material[k]).name == "regolith")
            .collect();
        let largest = regolith.iter().map(|&k| ps.radius[k]).fold(0.0, f64::max);
        // Bulk density under the pad, two pad radii down, before it arrives (as [`run`]).
        let z_lo = surface - 2.0 * pad_radius;
        let mass: f64 = regolith
            .iter()
            .filter(|&&k| {
                let p = ps.pos[k];
                p[0].hypot(p[1]) < pad_radius && p[2] > z_lo && p[2] < surface
            })
            .map(|&k| ps.mass[k])
            .sum();
        let volume = std::f64::consts::PI * pad_radius * pad_radius * (surface - z_lo);
        (regolith.len(), largest, mass / volume)
    };
    if grains == 0 {
        return Err(EngineError::InvalidParameter(
            "penetrate: the scene's bed holds no grains".into(),
        ));
    }
    if max_sinkage > 0.5 * surface {
        return Err(EngineError::InvalidParameter(format!(
            "penetrate: {max_sinkage} m is more than half the bed's {surface:.3} m depth: the \
             floor would carry the pad"
        )));
    }
    let face = |w: &crate::world::World| w.bodies().bodies[id].pos[2] - PAD_HALF_HEIGHT;
    w.bodies_mut().bodies[id].vel = [0.0, 0.0, -speed];
    let area = std::f64::consts::PI * pad_radius * pad_radius;
    let (mut s, mut q) = (Vec::new(), Vec::new());
    let steps_per_sample = ((max_sinkage / 400.0 / speed / w.dt()) as u64).max(1);
    let t0 = w.time();
    loop {
        // The mean force over the sample's steps: one step's is a single grain's rattle.
        let mut f = 0.0;
        for _ in 0..steps_per_sample {
            w.step_n(1);
            f += w.bodies().bodies[id].force[2];
        }
        let sink = surface - face(&w);
        if sink > 0.0 {
            s.push(sink);
            q.push(f / steps_per_sample as f64 / area);
        }
        progress("push", w.time() - t0);
        if sink >= max_sinkage {
            break;
        }
    }
    let gamma = bulk * bed.gravity;
    let b = 2.0 * pad_radius;
    let finest = bed
        .size
        .graded()
        .and_then(|(z, _)| z.first().map(|z| z.radius))
        .unwrap_or(largest);
    Ok(PenetrateResult {
        bekker: bekker_fit(&s, &q, 2.0 * finest),
        sinkage_m: s,
        pressure_pa: q,
        terzaghi_pa: (
            terzaghi(b, 37.0, gamma, 0.0),
            terzaghi(b, 37.0, gamma, max_sinkage),
        ),
        bulk_density: bulk,
        grains,
        dt_s: w.dt(),
    })
}

/// Runs the test. `progress(stage, t)` reports the stage ("settle", "push") and time.
pub fn run(
    spec: &PenetrateSpec,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<PenetrateResult, EngineError> {
    if !(spec.pad_radius.is_finite() && spec.pad_radius > 0.0) {
        return Err(EngineError::InvalidParameter(
            "penetrate: pad radius must be positive".into(),
        ));
    }
    if spec.pad_radius > 0.6 * spec.bed.radius {
        return Err(EngineError::InvalidParameter(
            "penetrate: pad radius must be under 0.6 of the bed radius, or the wall carries the load".into(),
        ));
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(spec.speed) || !positive(spec.max_sinkage) {
        return Err(EngineError::InvalidParameter(
            "penetrate: speed and max sinkage must be positive".into(),
        ));
    }
    let bed = build(&spec.bed, spec.gravity, &mut |t, _| progress("settle", t))?;
    let mut w = bed.world;
    let surface = bed.surface_z;
    let half = 0.25 * spec.bed.fine_radius.max(0.002);
    let pad = Body::kinematic(
        "footpad",
        Shape::Cylinder {
            radius: spec.pad_radius,
            half_height: half,
            wall: false,
        },
        0,
        [0.0, 0.0, surface + half + 0.5 * spec.bed.fine_radius],
    );
    let id = w.bodies_mut().add(pad)?;
    w.bodies_mut().bodies[id].vel = [0.0, 0.0, -spec.speed];
    // Bulk density under the pad, before it arrives.
    let bulk = {
        let p = w.particles();
        let (rs, zlo) = (
            spec.pad_radius,
            surface - 2.0 * spec.pad_radius.min(surface * 0.5),
        );
        let m: f64 = (0..p.len())
            .filter(|&i| {
                p.pos[i][0].hypot(p.pos[i][1]) < rs && p.pos[i][2] > zlo && p.pos[i][2] < surface
            })
            .map(|i| p.mass[i])
            .sum();
        m / (std::f64::consts::PI * rs * rs * (surface - zlo))
    };
    let area = std::f64::consts::PI * spec.pad_radius * spec.pad_radius;
    let (mut s, mut q) = (Vec::new(), Vec::new());
    let steps_per_sample = ((spec.max_sinkage / 200.0 / spec.speed / w.dt()) as u64).max(1);
    let t0 = w.time();
    loop {
        w.step_n(steps_per_sample);
        let b = &w.bodies().bodies[id];
        let sink = surface - (b.pos[2] - half);
        if sink > 0.0 {
            s.push(sink);
            q.push(b.force[2] / area);
        }
        progress("push", w.time() - t0);
        if sink >= spec.max_sinkage {
            break;
        }
    }
    let gamma = bulk * spec.gravity;
    let b = 2.0 * spec.pad_radius;
    let bekker = bekker_fit(&s, &q, 2.0 * spec.bed.fine_radius);
    Ok(PenetrateResult {
        sinkage_m: s,
        pressure_pa: q,
        terzaghi_pa: (
            terzaghi(b, 37.0, gamma, 0.0),
            terzaghi(b, 37.0, gamma, spec.max_sinkage),
        ),
        bulk_density: bulk,
        grains: w.particles().len(),
        dt_s: w.dt(),
        bekker,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terzaghi_matches_tabulated_factors() {
        // Vesic's factors at phi = 30 deg: N_q = 18.40, N_gamma = 22.40.
        let t = 30f64.to_radians().tan();
        let nq = (std::f64::consts::PI * t).exp()
            * (std::f64::consts::FRAC_PI_4 + 15f64.to_radians())
                .tan()
                .powi(2);
        assert!((nq - 18.40).abs() < 0.01);
        assert!((2.0 * (nq + 1.0) * t - 22.40).abs() < 0.01);
        assert!((terzaghi(1.0, 30.0, 1.0, 0.0) - 0.3 * 22.40).abs() < 0.01);
    }

    /// A synthetic curve p = K z^n with +-2% multiplicative noise: the fit gives n within
    /// 0.03 and K within 10% (the noise's spread over 50 points in ln p is 0.003 in n per
    /// unit spread of ln z; the bounds are ten times that); the seat points are left out.
    #[test]
    fn bekker_fit_recovers_a_power_law_and_two_plates_separate_the_moduli() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for (n, k) in [(1.0, 8.2e5), (0.7, 2.0e5), (1.3, 5.0e6)] {
            let z: Vec<f64> = (1..=60).map(|i| 0.1 * i as f64 / 60.0).collect();
            let p: Vec<f64> = z
                .iter()
                .enumerate()
                .map(|(i, &z)| {
                    // The first points: the pad seating, far off the law.
                    let seat = if i < 10 { 0.1 } else { 1.0 };
                    seat * k * z.powf(n) * (1.0 + rng.gen_range(-0.02..0.02))
                })
                .collect();
            let f = bekker_fit(&z, &p, z[10]).unwrap();
            assert_eq!(f.points, 50);
            assert!((f.n - n).abs() < 0.03, "n {} for {n}", f.n);
            assert!((f.k / k - 1.0).abs() < 0.1, "K {} for {k}", f.k);
            assert!(f.r2 > 0.99, "r2 {}", f.r2);
        }
        assert_eq!(bekker_fit(&[0.01, 0.02], &[1.0, 2.0], 0.0), None);
        // Two plates on the lunar soil: k_c and k_phi back, to rounding.
        let (_, kc, kphi) = LUNAR_BEKKER;
        let (b1, b2) = (0.05, 0.1);
        let (c, f) = bekker_moduli(b1, kc / b1 + kphi, b2, kc / b2 + kphi).unwrap();
        assert!(
            (c / kc - 1.0).abs() < 1e-9 && (f / kphi - 1.0).abs() < 1e-9,
            "{c} {f}"
        );
        assert_eq!(bekker_moduli(0.1, 1.0, 0.1, 2.0), None);
    }
}
