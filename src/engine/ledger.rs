//! The energy ledger: where the energy of a run went, and how much is unaccounted for.

use serde::{Deserialize, Serialize};

/// Energies of a world, J. Dissipated and work terms are cumulative since the start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Translational and rotational kinetic energy of free particles and dynamic bodies.
    pub kinetic: f64,
    /// Gravitational potential energy, relative to the origin.
    pub potential: f64,
    /// Hertz normal spring energy in contacts.
    pub elastic_normal: f64,
    /// Mindlin tangential spring energy in contacts.
    pub elastic_tangential: f64,
    /// Rolling spring energy (spring-dashpot model).
    pub elastic_rolling: f64,
    /// Elastic energy held in bonds.
    pub elastic_bond: f64,
    /// Dissipated by the normal and tangential dashpots (of contacts, and of damped bonds).
    pub damping: f64,
    /// Dissipated by sliding friction (and the other non-conservative parts of the
    /// Mindlin spring, such as its stiffness changing with overlap).
    pub friction: f64,
    /// Dissipated by rolling resistance.
    pub rolling: f64,
    /// Released by breaking bonds.
    pub bond_breakage: f64,
    /// Dissipated by the optional background (global) damping.
    pub global_damping: f64,
    /// Kinetic energy taken from grains as they were put to sleep (their last, residual
    /// motion: zero when sleeping is off).
    pub sleep: f64,
    /// Work done on the particles by kinematic bodies and fixed particles.
    pub work_bodies: f64,
    /// Work done by external loads on particles and dynamic bodies.
    pub work_external: f64,
    /// Total energy when the ledger started.
    pub initial: f64,
    pub(crate) work_tangential: f64,
    pub(crate) work_rolling: f64,
    pub(crate) u_tangential0: f64,
    pub(crate) u_rolling0: f64,
}

impl EnergyLedger {
    /// Stored energy: kinetic, potential and elastic.
    pub fn mechanical(&self) -> f64 {
        self.kinetic + self.potential + self.elastic()
    }

    /// Elastic energy in contacts and bonds.
    pub fn elastic(&self) -> f64 {
        self.elastic_normal + self.elastic_tangential + self.elastic_rolling + self.elastic_bond
    }

    /// Everything dissipated so far.
    pub fn dissipated(&self) -> f64 {
        self.damping
            + self.friction
            + self.rolling
            + self.bond_breakage
            + self.global_damping
            + self.sleep
    }

    /// Energy put in: the initial total plus the work of bodies and external loads.
    pub fn input(&self) -> f64 {
        self.initial + self.work_bodies + self.work_external
    }

    /// What the books do not explain: stored + dissipated - input. Integration error,
    /// ideally small against the energy that flowed.
    pub fn residual(&self) -> f64 {
        self.mechanical() + self.dissipated() - self.input()
    }

    pub(crate) fn settle_derived(&mut self) {
        self.friction = -self.work_tangential - (self.elastic_tangential - self.u_tangential0);
        self.rolling = -self.work_rolling - (self.elastic_rolling - self.u_rolling0);
    }
}
