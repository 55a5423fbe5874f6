//! The time step: Rayleigh, Hertz and bond stability limits, and the automatic choice.

use serde::{Deserialize, Serialize};

use super::bond::BondSet;
use super::material::{MaterialTable, PairParams};
use super::particles::ParticleSet;
use super::EngineError;

/// Default safety factor applied to the smallest limit.
pub const DEFAULT_SAFETY: f64 = 0.2;

/// Normal stiffness (N/m) of a Hertz contact of effective mass `m_eff` (kg) and radius
/// `r_eff` (m) at its deepest after an impact at `v` (m/s): 2 E* sqrt(R* delta_max).
pub fn impact_stiffness(p: &PairParams, m_eff: f64, r_eff: f64, v: f64) -> f64 {
    let v = v.max(1e-3);
    let delta = (15.0 * m_eff * v * v / (16.0 * p.e_star * r_eff.sqrt())).powf(0.4);
    2.0 * p.e_star * (r_eff * delta).sqrt()
}

/// The stability limits of a world, s. Infinity where a limit does not apply.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepLimits {
    /// Rayleigh wave time of the smallest particle: pi R sqrt(rho/G) / (0.1631 nu + 0.8766).
    pub rayleigh: f64,
    /// Critical step of the stiffest Hertz contact, 2 sqrt(m*/S_n(delta_max)), at the
    /// largest expected impact speed.
    pub hertz: f64,
    /// Critical step of the bond springs, sqrt(2 m / sum k) over each particle's bonds
    /// (translation and rotation).
    pub bond: f64,
}

impl StepLimits {
    /// The binding limit and its name.
    pub fn min(&self) -> (f64, &'static str) {
        let mut best = (self.rayleigh, "Rayleigh");
        if self.hertz < best.0 {
            best = (self.hertz, "Hertz");
        }
        if self.bond < best.0 {
            best = (self.bond, "bond");
        }
        best
    }

    /// Computes the limits. `v_max` is the largest impact speed expected, m/s.
    pub fn compute(ps: &ParticleSet, mats: &MaterialTable, bonds: &BondSet, v_max: f64) -> Self {
        let mut rayleigh = f64::INFINITY;
        let mut hertz = f64::INFINITY;
        for i in 0..ps.len() {
            let m = mats.get(ps.material[i]);
            let r = ps.radius[i];
            let g = m.shear_modulus();
            let dt_r =
                std::f64::consts::PI * r * (m.density / g).sqrt() / (0.1631 * m.poisson + 0.8766);
            rayleigh = rayleigh.min(dt_r);
            // Head-on impact of two equal spheres at v_max (the stiffest case of this size).
            let p = mats.pair(ps.material[i], ps.material[i]);
            let (m_eff, r_eff) = (0.5 * ps.mass[i], 0.5 * r);
            let s_n = impact_stiffness(p, m_eff, r_eff, v_max);
            hertz = hertz.min(2.0 * (m_eff / s_n).sqrt());
        }
        let mut bond = f64::INFINITY;
        if !bonds.is_empty() {
            let n = ps.len();
            let mut k_t = vec![0.0; n];
            let mut k_r = vec![0.0; n];
            for b in bonds.bonds.iter().filter(|b| b.intact) {
                let a = b.area();
                let j = b.polar_moment();
                for (p, q) in [(b.i as usize, b.j as usize), (b.j as usize, b.i as usize)] {
                    let l = ps.radius[p];
                    let _ = q;
                    k_t[p] += (b.s_n * a).max(b.s_t * a);
                    k_r[p] += b.s_t * a * l * l + (b.s_n * 0.5 * j).max(b.s_t * j);
                }
            }
            for p in 0..n {
                if k_t[p] > 0.0 {
                    bond = bond.min((2.0 * ps.mass[p] / k_t[p]).sqrt());
                    bond = bond.min((2.0 * ps.inertia[p] / k_r[p]).sqrt());
                }
            }
        }
        Self {
            rayleigh,
            hertz,
            bond,
        }
    }

    /// The limits of the slow contacts of two-rate stepping (`engine::pipeline::TwoRate`):
    /// those of the particles marked in `slow` with each other and with the bodies'
    /// materials, a grain meeting a body head-on as it would meet a wall (its own mass and
    /// radius). `None` when none is marked.
    pub fn compute_slow(
        ps: &ParticleSet,
        slow: &[bool],
        mats: &MaterialTable,
        body_materials: &[u16],
        v_max: f64,
    ) -> Option<Self> {
        let mut rayleigh = f64::INFINITY;
        let mut hertz = f64::INFINITY;
        let mut any = false;
        for i in 0..ps.len() {
            if !slow[i] {
                continue;
            }
            any = true;
            let m = mats.get(ps.material[i]);
            let r = ps.radius[i];
            let dt_r = std::f64::consts::PI * r * (m.density / m.shear_modulus()).sqrt()
                / (0.1631 * m.poisson + 0.8766);
            rayleigh = rayleigh.min(dt_r);
            let p = mats.pair(ps.material[i], ps.material[i]);
            let (m_eff, r_eff) = (0.5 * ps.mass[i], 0.5 * r);
            hertz = hertz.min(2.0 * (m_eff / impact_stiffness(p, m_eff, r_eff, v_max)).sqrt());
            for &bm in body_materials {
                let p = mats.pair(ps.material[i], bm);
                let (m_eff, r_eff) = (ps.mass[i], r);
                hertz = hertz.min(2.0 * (m_eff / impact_stiffness(p, m_eff, r_eff, v_max)).sqrt());
            }
        }
        any.then_some(Self {
            rayleigh,
            hertz,
            bond: f64::INFINITY,
        })
    }

    /// The step to use: `safety` times the binding limit, or the override. An override above
    /// the limit itself is refused; one above the recommended step is allowed with a warning,
    /// returned as the second value.
    pub fn choose(
        &self,
        safety: f64,
        dt_override: Option<f64>,
    ) -> Result<(f64, Option<String>), EngineError> {
        let (limit, which) = self.min();
        if !(safety > 0.0 && safety <= 1.0) {
            return Err(EngineError::InvalidParameter(format!(
                "time-step safety factor must lie in (0, 1], got {safety}"
            )));
        }
        let auto = safety * limit;
        match dt_override {
            None => {
                if !auto.is_finite() {
                    return Err(EngineError::InvalidParameter(
                        "no particle to derive a time step from: set one".into(),
                    ));
                }
                Ok((auto, None))
            }
            Some(dt) if !(dt.is_finite() && dt > 0.0) => Err(EngineError::InvalidParameter(format!(
                "time step must be positive and finite, got {dt}"
            ))),
            Some(dt) if dt > limit => Err(EngineError::Unstable {
                dt,
                limit,
                which: which.into(),
            }),
            Some(dt) if dt > auto => Ok((
                dt,
                Some(format!(
                    "time step {dt:e} s is above the recommended {auto:e} s ({safety} x the {which} limit {limit:e} s)"
                )),
            )),
            Some(dt) => Ok((dt, None)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::material::{Material, RollingModel};

    #[test]
    fn rayleigh_matches_formula_and_override_rules() {
        let mut mats = MaterialTable::new();
        let id = mats
            .add(Material {
                name: "glass".into(),
                young: 5e6,
                poisson: 0.3,
                density: 2500.0,
                restitution: 0.7,
                friction: 0.44,
                rolling_friction: 0.2,
                rolling_model: RollingModel::ConstantTorque,
            })
            .unwrap();
        let mut ps = ParticleSet::new();
        ps.add([0.0; 3], [0.0; 3], 1.5e-3, 2500.0, id).unwrap();
        let l = StepLimits::compute(&ps, &mats, &BondSet::new(), 10.0);
        let g = 5e6 / 2.6;
        let want = std::f64::consts::PI * 1.5e-3 * (2500.0f64 / g).sqrt() / (0.1631 * 0.3 + 0.8766);
        assert!((l.rayleigh - want).abs() < 1e-12 * want);
        let (limit, _) = l.min();
        assert!(matches!(
            l.choose(0.2, Some(limit * 1.01)),
            Err(EngineError::Unstable { .. })
        ));
        assert!(l.choose(0.2, Some(limit * 0.5)).unwrap().1.is_some());
        assert!(l.choose(0.2, Some(limit * 0.1)).unwrap().1.is_none());
        assert!(l.choose(0.2, Some(f64::NAN)).is_err());
    }
}
