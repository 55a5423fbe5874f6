//! Breakable bonds between particles.

mod parallel_bond;

pub use parallel_bond::{bond_energy, bond_forces, BondOutput};

use std::collections::HashSet;

use serde::{Deserialize, Serialize};

use super::neighbor::pairs_within;
use super::particles::ParticleSet;
use super::vec3::V3;
use super::EngineError;

/// Parameters of a Potyondy-Cundall parallel bond.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BondParams {
    /// Bond radius as a multiple of the smaller particle radius.
    pub radius_multiplier: f64,
    /// Normal stiffness per unit area S_n, Pa/m.
    pub normal_stiffness: f64,
    /// Shear stiffness per unit area S_t, Pa/m.
    pub shear_stiffness: f64,
    /// Tensile strength sigma_c, Pa.
    pub tensile_strength: f64,
    /// Shear strength tau_c, Pa.
    pub shear_strength: f64,
    /// Plastic bending moment M_p, N m: a ductile bond bends on as a hinge at M_p and breaks
    /// only by tension or shear; infinite (the default), a brittle bond that breaks when the
    /// bending adds to the tensile stress past sigma_c.
    #[serde(default = "infinite")]
    pub plastic_moment: f64,
    /// Damping time tau, s (0, the default: none): a dashpot beside each spring, its force
    /// tau times the rate of change of the spring's (stiffness-proportional damping;
    /// critical near tau = 2 / omega, omega the bonded pair's own frequency). Foil bonds
    /// need none; a rigid clump of spheres does, or the stiff pair rings undamped.
    #[serde(default)]
    pub damping_time: f64,
}

fn infinite() -> f64 {
    f64::INFINITY
}

impl BondParams {
    /// Checks every field is positive and finite.
    pub fn validate(&self) -> Result<(), EngineError> {
        for (name, v) in [
            ("radius_multiplier", self.radius_multiplier),
            ("normal_stiffness", self.normal_stiffness),
            ("shear_stiffness", self.shear_stiffness),
            ("tensile_strength", self.tensile_strength),
            ("shear_strength", self.shear_strength),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(EngineError::InvalidParameter(format!(
                    "bond {name} must be positive and finite, got {v}"
                )));
            }
        }
        if !(self.damping_time.is_finite() && self.damping_time >= 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "bond damping_time must be >= 0 s and finite, got {}",
                self.damping_time
            )));
        }
        if self.plastic_moment.is_nan() || self.plastic_moment <= 0.0 {
            return Err(EngineError::InvalidParameter(format!(
                "bond plastic_moment must be positive (infinite: brittle), got {}",
                self.plastic_moment
            )));
        }
        Ok(())
    }
}

/// One bond and its force history, all in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bond {
    /// First particle's index.
    pub i: u32,
    /// Second particle's index.
    pub j: u32,
    /// Bond radius R_B, m.
    pub radius: f64,
    /// Normal stiffness per area, Pa/m.
    pub s_n: f64,
    /// Shear stiffness per area, Pa/m.
    pub s_t: f64,
    /// Tensile strength, Pa.
    pub sigma_c: f64,
    /// Shear strength, Pa.
    pub tau_c: f64,
    /// Plastic bending moment, N m (infinite: brittle; see [`BondParams::plastic_moment`]).
    pub m_p: f64,
    /// Plastic stretch and slip so far, m (ductile bonds; they tear at a share of their
    /// length).
    pub u_p: f64,
    /// Damping time, s ([`BondParams::damping_time`]).
    pub damping: f64,
    /// Normal force, N, positive in compression (force on j is `f_n n`, n from i to j).
    pub f_n: f64,
    /// Shear force on j, N.
    pub f_t: V3,
    /// Twisting moment on j about n, N m.
    pub m_n: f64,
    /// Bending moment on j, N m.
    pub m_t: V3,
    /// False once broken.
    pub intact: bool,
}

impl Bond {
    /// Cross-section area pi R_B^2, m2.
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.radius * self.radius
    }
    /// Polar moment pi R_B^4 / 2, m4.
    pub fn polar_moment(&self) -> f64 {
        0.5 * std::f64::consts::PI * self.radius.powi(4)
    }

    /// How near the bond is to breaking: the larger of sigma / sigma_c and tau / tau_c with
    /// the stresses of the breakage rule (0 for a broken bond). Where it is near 1 the
    /// stress concentrates.
    pub fn load_ratio(&self) -> f64 {
        if !self.intact {
            return 0.0;
        }
        let a = self.area();
        let jp = self.polar_moment();
        let bend = crate::engine::vec3::norm(self.m_t);
        let tau = crate::engine::vec3::norm(self.f_t) / a + self.m_n.abs() * self.radius / jp;
        if self.m_p.is_finite() {
            // Ductile: a hinge at M_p is as loaded as it gets without breaking.
            let sigma = -self.f_n / a;
            (sigma / self.sigma_c)
                .max(tau / self.tau_c)
                .max(bend / self.m_p)
                .max(0.0)
        } else {
            let sigma = -self.f_n / a + 2.0 * bend * self.radius / jp;
            (sigma / self.sigma_c).max(tau / self.tau_c).max(0.0)
        }
    }
}

/// All bonds, and for each particle the bonds it belongs to.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct BondSet {
    /// The bonds, intact or broken, in creation order.
    pub bonds: Vec<Bond>,
    /// Bonds broken so far.
    pub broken: u64,
    /// Per-particle bond rows (derived; rebuilt on change).
    #[serde(skip)]
    pub(crate) row_start: Vec<u32>,
    /// (bond index, particle is the bond's j).
    #[serde(skip)]
    pub(crate) row: Vec<(u32, bool)>,
}

impl BondSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of bonds ever made.
    pub fn len(&self) -> usize {
        self.bonds.len()
    }

    /// True when no bond was made.
    pub fn is_empty(&self) -> bool {
        self.bonds.is_empty()
    }

    /// Number of intact bonds.
    pub fn intact(&self) -> usize {
        self.bonds.iter().filter(|b| b.intact).count()
    }

    /// Bonds particles `i` and `j` (indices) with `p`.
    pub fn add(
        &mut self,
        ps: &ParticleSet,
        i: usize,
        j: usize,
        p: &BondParams,
    ) -> Result<(), EngineError> {
        p.validate()?;
        if i == j || i >= ps.len() || j >= ps.len() {
            return Err(EngineError::InvalidParameter(format!(
                "bond between particles {i} and {j} of {}",
                ps.len()
            )));
        }
        let radius = p.radius_multiplier * ps.radius[i].min(ps.radius[j]);
        self.bonds.push(Bond {
            i: i as u32,
            j: j as u32,
            radius,
            s_n: p.normal_stiffness,
            s_t: p.shear_stiffness,
            sigma_c: p.tensile_strength,
            tau_c: p.shear_strength,
            m_p: p.plastic_moment,
            u_p: 0.0,
            damping: p.damping_time,
            f_n: 0.0,
            f_t: [0.0; 3],
            m_n: 0.0,
            m_t: [0.0; 3],
            intact: true,
        });
        self.rebuild_rows(ps.len());
        Ok(())
    }

    /// Bonds every not-yet-bonded pair whose surfaces are closer than `gap` (m), optionally
    /// only pairs accepted by `filter(i, j)`. Returns the number of bonds made.
    pub fn bond_within(
        &mut self,
        ps: &ParticleSet,
        gap: f64,
        p: &BondParams,
        filter: &(dyn Fn(usize, usize) -> bool + Sync),
    ) -> Result<usize, EngineError> {
        p.validate()?;
        if !(gap.is_finite() && gap >= 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "bond gap must be >= 0, got {gap}"
            )));
        }
        let have = self.bonded_ids(ps);
        let rows = pairs_within(ps, gap, &|a, b| have.contains(&(a.min(b), a.max(b))));
        let before = self.bonds.len();
        for (i, row) in rows.iter().enumerate() {
            for &j in row {
                let j = j as usize;
                if filter(i, j) {
                    let radius = p.radius_multiplier * ps.radius[i].min(ps.radius[j]);
                    self.bonds.push(Bond {
                        i: i as u32,
                        j: j as u32,
                        radius,
                        s_n: p.normal_stiffness,
                        s_t: p.shear_stiffness,
                        sigma_c: p.tensile_strength,
                        tau_c: p.shear_strength,
                        m_p: p.plastic_moment,
                        u_p: 0.0,
                        damping: p.damping_time,
                        f_n: 0.0,
                        f_t: [0.0; 3],
                        m_n: 0.0,
                        m_t: [0.0; 3],
                        intact: true,
                    });
                }
            }
        }
        self.rebuild_rows(ps.len());
        Ok(self.bonds.len() - before)
    }

    /// Intact bonded pairs as (lower id, higher id).
    pub fn bonded_ids(&self, ps: &ParticleSet) -> HashSet<(u32, u32)> {
        self.bonds
            .iter()
            .filter(|b| b.intact)
            .map(|b| {
                let (a, c) = (ps.id[b.i as usize], ps.id[b.j as usize]);
                (a.min(c), a.max(c))
            })
            .collect()
    }

    /// Renumbers particle indices after a re-sort (`new_of_old[old] = new`).
    pub(crate) fn remap(&mut self, new_of_old: &[u32]) {
        for b in &mut self.bonds {
            b.i = new_of_old[b.i as usize];
            b.j = new_of_old[b.j as usize];
        }
        self.rebuild_rows(new_of_old.len());
    }

    /// Rebuilds the per-particle rows from the bond list; bonds stay in creation order
    /// within a row so the force sum has a fixed order.
    pub(crate) fn rebuild_rows(&mut self, n: usize) {
        let mut count = vec![0u32; n + 1];
        for b in self.bonds.iter().filter(|b| b.intact) {
            count[b.i as usize + 1] += 1;
            count[b.j as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        self.row_start = count.clone();
        self.row = vec![(0, false); count[n] as usize];
        for (k, b) in self.bonds.iter().enumerate().filter(|(_, b)| b.intact) {
            for (p, is_j) in [(b.i, false), (b.j, true)] {
                let slot = &mut count[p as usize];
                self.row[*slot as usize] = (k as u32, is_j);
                *slot += 1;
            }
        }
    }

    /// True when the derived rows match `n` particles.
    pub(crate) fn rows_valid(&self, n: usize) -> bool {
        self.row_start.len() == n + 1
    }
}
