//! Two-rate stepping: the loose grains' contacts step `period` times longer than the rest.
//!
//! A landing's step is set by its stiffest part, the buffer's bonds (and the foil's contacts),
//! while the bed's grains could step ten times longer. The scheme is the impulse form of
//! r-RESPA (Tuckerman, Berne and Martyna, J. Chem. Phys. 97, 1992), applied to contacts:
//!
//! - *slow* forces are the contacts between two loose grains
//!   ([`SLOW`](crate::engine::particles::SLOW): neither fixed nor bonded when two-rate
//!   stepping was turned on) and between a loose grain and a body;
//!   *fast* forces are everything else: bonds, and every contact with a particle of the
//!   buffer (or any particle that is not a loose grain), and gravity;
//! - every particle drifts and feels the fast forces at every step `dt`;
//! - the slow forces are evaluated once every `period` steps, at the end of that step, and
//!   enter its force `period` times over: the two half-kicks round that instant together
//!   give the slow impulse of the outer step `K = period dt` (velocity Verlet at `K` for the
//!   slow forces, sub-cycled at `dt` for the fast ones, as r-RESPA does);
//! - a slow contact's history (its tangential and rolling springs) advances by `K` when it
//!   is evaluated; in between it is left as it is.
//!
//! Why this scheme and not per-particle (asynchronous) steps: every force is applied to both
//! of its particles at the same instant, so linear and angular momentum are conserved to
//! rounding at every step, and it is symplectic, so the energy ledger closes to the same
//! order as single-rate stepping. Asynchronous schemes with per-particle steps (as in
//! adaptive-step N-body and DEM codes) lose the first and need bookkeeping for the second.
//! Its known weakness, resonance when `K` nears half the period of a fast oscillation, does
//! not bite here: the slow step is bounded by the slow contacts' own stability limit, and
//! the fast forces a grain feels (contacts with the buffer) are resolved at `dt`.
//!
//! The grains are sorted after the rest at each list rebuild, so that on a step without the
//! slow forces whole chunks of grain rows are skipped without reading their list entries.

use serde::{Deserialize, Serialize};

use crate::engine::particles::SLOW;

/// The most steps a slow step spans: beyond it the outer kicks grow coarse against the
/// landing's 0.1 ms communication step, for little more saving (the grains' drift and
/// gather are paid at every step).
pub const MAX_PERIOD: u32 = 16;

/// The two-rate state a world keeps between steps (saved with it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwoRate {
    /// Steps per slow step; 1: single rate (no contact is slow).
    pub period: u32,
    /// Steps taken since the slow forces were last evaluated.
    pub since: u32,
    /// Elastic energies (normal, tangential, rolling) the slow contacts held when last
    /// evaluated, J: the ledger's reading of them between evaluations.
    pub held: [f64; 3],
    /// Slow evaluations made.
    pub slow_steps: u64,
}

impl Default for TwoRate {
    fn default() -> Self {
        Self {
            period: 1,
            since: 0,
            held: [0.0; 3],
            slow_steps: 0,
        }
    }
}

impl TwoRate {
    /// True when some contacts are slow.
    pub fn active(&self) -> bool {
        self.period > 1
    }

    /// Counts a step; true when its force pass evaluates the slow contacts.
    pub(super) fn advance(&mut self) -> bool {
        self.since += 1;
        if self.since >= self.period {
            self.since = 0;
            true
        } else {
            false
        }
    }
}

/// A particle whose contacts with others like it (and with bodies) are slow.
#[inline(always)]
pub(super) fn slow_particle(flags: u8) -> bool {
    flags & SLOW != 0
}

/// A pair whose contact is slow: two loose grains with no bond history between them.
#[inline(always)]
pub(super) fn slow_pair(fi: u8, fj: u8, offset: f64) -> bool {
    slow_particle(fi) && slow_particle(fj) && offset == 0.0
}

/// What a force pass does with the slow contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct SlowPass {
    /// Rows from this particle on are all slow particles, and so are their partners (the
    /// list is a half list, partners after rows): their chunks can be skipped whole.
    pub slow_from: usize,
    /// `Some(period)`: the slow contacts are evaluated this step, over `period` steps,
    /// their loads `period` times over; `None`: they are skipped.
    pub eval: Option<f64>,
}

impl SlowPass {
    /// The step and load factor of a contact: `(dt, 1)` for a fast one, `(period dt,
    /// period)` for a slow one on a slow step.
    #[inline(always)]
    pub fn factors(&self, slow: bool, dt: f64) -> (f64, f64) {
        match (slow, self.eval) {
            (true, Some(p)) => (dt * p, p),
            _ => (dt, 1.0),
        }
    }

    /// True when the slow contacts are left alone this step.
    #[inline(always)]
    pub fn skip(&self) -> bool {
        self.eval.is_none()
    }
}

/// The first index from which every particle is slow (`flags.len()` if the last is not).
pub(super) fn slow_from(flags: &[u8]) -> usize {
    flags
        .iter()
        .rposition(|&f| !slow_particle(f))
        .map_or(0, |i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slow_step_comes_every_period() {
        let mut r = TwoRate {
            period: 4,
            ..Default::default()
        };
        let slow: Vec<bool> = (0..8).map(|_| r.advance()).collect();
        assert_eq!(slow, [false, false, false, true, false, false, false, true]);
        let mut one = TwoRate::default();
        assert!((0..5).all(|_| one.advance()), "single rate: every step");
    }

    #[test]
    fn slow_rows_start_after_the_last_fast_particle() {
        assert_eq!(slow_from(&[0, SLOW, 0, SLOW, SLOW]), 3);
        assert_eq!(slow_from(&[SLOW, SLOW]), 0);
        assert_eq!(slow_from(&[SLOW, 0]), 2);
        assert!(slow_pair(SLOW, SLOW, 0.0));
        assert!(!slow_pair(SLOW, SLOW, f64::INFINITY));
        assert!(!slow_pair(SLOW, 0, 0.0));
    }
}
