//! Materials and the per-pair contact constants derived from them.

use serde::{Deserialize, Serialize};

use super::EngineError;

/// How rolling resistance is modelled for a material pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RollingModel {
    /// No rolling resistance.
    None,
    /// Constant directional torque, mu_r F_n R* against the relative rolling velocity.
    /// Cheap, but it chatters in a heap at rest because its direction flips every step.
    #[default]
    ConstantTorque,
    /// Elastic-plastic spring-dashpot (Ai et al. 2011): a rolling spring
    /// k_r = 2.25 k_n mu_r^2 R*^2 capped at mu_r R* F_n, with viscous damping while elastic.
    /// It holds a heap still.
    SpringDashpot,
}

/// One material, in SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Name scenes use to refer to it.
    pub name: String,
    /// Young's modulus, Pa.
    pub young: f64,
    /// Poisson ratio, dimensionless.
    pub poisson: f64,
    /// Density, kg/m3.
    pub density: f64,
    /// Coefficient of restitution, 0 < e <= 1.
    pub restitution: f64,
    /// Static (Coulomb) friction coefficient.
    pub friction: f64,
    /// Rolling friction coefficient, dimensionless (a lever arm over R*).
    pub rolling_friction: f64,
    /// Rolling model used when this material meets another with the same model;
    /// for mixed pairs the first material's model wins unless a pair override says otherwise.
    #[serde(default)]
    pub rolling_model: RollingModel,
}

/// Which lever arm the rolling torque uses between two particles: `effective` (R*, as
/// LIGGGHTS) or `radius` (the distance from the particle's centre to the contact, as EDEM's
/// standard model: 2 R* for equal spheres). Against a wall both are R. The same mu_r gives
/// twice the torque between particles under `radius`. Set per pair with [`PairOverride`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RollingArm {
    /// R* = r_i r_j / (r_i + r_j).
    #[default]
    Effective,
    /// 2 R*, the harmonic mean of the radii: each sphere's own radius for equal spheres.
    Radius,
}

impl Material {
    /// Checks that every property is finite and physically possible.
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad = |field: &str, why: &str| {
            Err(EngineError::InvalidParameter(format!(
                "material '{}': {} {}",
                self.name, field, why
            )))
        };
        if !(self.young.is_finite() && self.young > 0.0) {
            return bad("young", "must be a positive finite modulus in Pa");
        }
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return bad("poisson", "must lie in (-1, 0.5)");
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad("density", "must be positive and finite");
        }
        if !(self.restitution.is_finite() && self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("restitution", "must lie in (0, 1]");
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", "must be >= 0");
        }
        if !(self.rolling_friction.is_finite() && self.rolling_friction >= 0.0) {
            return bad("rolling_friction", "must be >= 0");
        }
        Ok(())
    }

    /// Shear modulus G = E / (2 (1 + nu)), Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.young / (2.0 * (1.0 + self.poisson))
    }
}

/// Overrides for one pair of materials; unset fields fall back to the combination rule.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PairOverride {
    /// Restitution of the pair.
    pub restitution: Option<f64>,
    /// Sliding friction of the pair.
    pub friction: Option<f64>,
    /// Rolling friction of the pair.
    pub rolling_friction: Option<f64>,
    /// Rolling model of the pair.
    pub rolling_model: Option<RollingModel>,
    /// Lever arm of the pair's rolling torque (default: effective radius).
    #[serde(default)]
    pub rolling_arm: Option<RollingArm>,
}

/// Constants of the Hertz-Mindlin law for one pair of materials.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Effective Young's modulus E*, Pa.
    pub e_star: f64,
    /// Effective shear modulus G*, Pa.
    pub g_star: f64,
    /// Damping ratio beta = ln e / sqrt(ln^2 e + pi^2) (negative or zero).
    pub beta: f64,
    /// Sliding friction coefficient.
    pub mu: f64,
    /// Rolling friction coefficient.
    pub mu_r: f64,
    /// Rolling model.
    pub rolling: RollingModel,
    /// Viscous damping ratio of the spring-dashpot rolling model, of critical.
    pub rolling_damping: f64,
    /// Lever arm of the rolling torque between particles, in units of R* (1 or 2).
    pub rolling_arm: f64,
}

/// Damping ratio from a restitution coefficient, as EDEM and LIGGGHTS define it.
/// With the Hertzian dashpot 2 sqrt(5/6) beta sqrt(S_n m*) this reproduces e exactly
/// for a free impact at any speed.
pub fn beta_from_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// All materials of a world and the table of their pair constants.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct MaterialTable {
    materials: Vec<Material>,
    overrides: Vec<((u16, u16), PairOverride)>,
    pairs: Vec<PairParams>,
}

impl MaterialTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a material and returns its id.
    pub fn add(&mut self, m: Material) -> Result<u16, EngineError> {
        m.validate()?;
        if self.materials.iter().any(|o| o.name == m.name) {
            return Err(EngineError::InvalidParameter(format!(
                "material '{}' defined twice",
                m.name
            )));
        }
        if self.materials.len() >= u16::MAX as usize {
            return Err(EngineError::InvalidParameter("too many materials".into()));
        }
        self.materials.push(m);
        self.rebuild();
        Ok((self.materials.len() - 1) as u16)
    }

    /// Sets overrides for the pair (a, b), in either order.
    pub fn set_pair(&mut self, a: u16, b: u16, o: PairOverride) -> Result<(), EngineError> {
        let n = self.materials.len() as u16;
        if a >= n || b >= n {
            return Err(EngineError::InvalidParameter(format!(
                "pair override names material {} but only {} exist",
                a.max(b),
                n
            )));
        }
        if let Some(e) = o.restitution {
            if !(e > 0.0 && e <= 1.0) {
                return Err(EngineError::InvalidParameter(
                    "pair restitution must lie in (0, 1]".into(),
                ));
            }
        }
        for (name, v) in [
            ("friction", o.friction),
            ("rolling_friction", o.rolling_friction),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(EngineError::InvalidParameter(format!(
                        "pair {name} must be >= 0"
                    )));
                }
            }
        }
        let key = (a.min(b), a.max(b));
        self.overrides.retain(|(k, _)| *k != key);
        self.overrides.push((key, o));
        self.rebuild();
        Ok(())
    }

    /// Looks a material up by name.
    pub fn id(&self, name: &str) -> Option<u16> {
        self.materials
            .iter()
            .position(|m| m.name == name)
            .map(|i| i as u16)
    }

    /// The material with this id.
    pub fn get(&self, id: u16) -> &Material {
        &self.materials[id as usize]
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when no material is defined.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// Pair constants for materials a and b.
    #[inline(always)]
    pub fn pair(&self, a: u16, b: u16) -> &PairParams {
        &self.pairs[a as usize * self.materials.len() + b as usize]
    }

    fn rebuild(&mut self) {
        let n = self.materials.len();
        self.pairs.clear();
        for a in 0..n {
            for b in 0..n {
                let (ma, mb) = (&self.materials[a], &self.materials[b]);
                let e_star = 1.0
                    / ((1.0 - ma.poisson.powi(2)) / ma.young
                        + (1.0 - mb.poisson.powi(2)) / mb.young);
                let g_star = 1.0
                    / (2.0 * (2.0 - ma.poisson) * (1.0 + ma.poisson) / ma.young
                        + 2.0 * (2.0 - mb.poisson) * (1.0 + mb.poisson) / mb.young);
                let key = (a.min(b) as u16, a.max(b) as u16);
                let o = self
                    .overrides
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, o)| o.clone())
                    .unwrap_or_default();
                // Combination rule: the smaller value, so that a soft, lossy material
                // is never made livelier by meeting a lively one.
                let e = o.restitution.unwrap_or(ma.restitution.min(mb.restitution));
                let mu = o.friction.unwrap_or(ma.friction.min(mb.friction));
                let mu_r = o
                    .rolling_friction
                    .unwrap_or(ma.rolling_friction.min(mb.rolling_friction));
                let lo = &self.materials[a.min(b)];
                let rolling = o.rolling_model.unwrap_or(lo.rolling_model);
                self.pairs.push(PairParams {
                    e_star,
                    g_star,
                    beta: beta_from_restitution(e),
                    mu,
                    mu_r,
                    rolling,
                    rolling_damping: 0.3,
                    rolling_arm: match o.rolling_arm.unwrap_or_default() {
                        RollingArm::Effective => 1.0,
                        RollingArm::Radius => 2.0,
                    },
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Material {
        Material {
            name: "steel".into(),
            young: 210e9,
            poisson: 0.3,
            density: 7800.0,
            restitution: 0.9,
            friction: 0.3,
            rolling_friction: 0.01,
            rolling_model: RollingModel::ConstantTorque,
        }
    }

    #[test]
    fn effective_moduli_of_identical_materials() {
        let mut t = MaterialTable::new();
        let s = t.add(steel()).unwrap();
        let p = t.pair(s, s);
        // E* = E / (2 (1 - nu^2)) for identical materials.
        assert!((p.e_star - 210e9 / (2.0 * 0.91)).abs() < 1.0);
        // G* = G / (2 (2 - nu)) with G = E / (2 (1 + nu)).
        let g = 210e9 / 2.6;
        assert!((p.g_star - g / (2.0 * 1.7)).abs() < 1.0);
    }

    #[test]
    fn beta_limits() {
        assert_eq!(beta_from_restitution(1.0), 0.0);
        assert!(beta_from_restitution(0.5) < 0.0);
    }

    #[test]
    fn rejects_bad_material() {
        let mut m = steel();
        m.poisson = 0.6;
        let err = MaterialTable::new().add(m).unwrap_err().to_string();
        assert!(err.contains("poisson"), "{err}");
        let mut m = steel();
        m.young = f64::NAN;
        assert!(MaterialTable::new().add(m).is_err());
    }
}
