//! The penetration test: a flat rigid footpad pushed into a settled bed at constant speed,
//! giving the pressure-sinkage curve, beside the static bearing capacity of a footing.

use serde::Serialize;

use crate::engine::body::{Body, Shape};
use crate::engine::EngineError;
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
    Ok(PenetrateResult {
        sinkage_m: s,
        pressure_pa: q,
        terzaghi_pa: (
            terzaghi(b, 37.0, gamma, 0.0),
            terzaghi(b, 37.0, gamma, spec.max_sinkage),
        ),
        bulk_density: bulk,
        grains: w.particles().len(),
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
}
