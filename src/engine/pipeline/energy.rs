//! The ledger stage: the work and dissipation of a step booked with the end-of-step
//! velocities, and the kinetic and potential energy.

use rayon::prelude::*;

use super::pairs::TOUCH;
use super::two_rate::{slow_pair, SlowPass};
use super::{Pipeline, Sets, StepSettings, Then, CHUNK};
use crate::engine::body::{BodySet, Motion};
use crate::engine::bond::{BondOutput, BondSet};
use crate::engine::particles::{ParticleSet, ASLEEP, FIXED};
use crate::engine::schedule::run_two_ended;
use crate::engine::vec3::*;

impl Pipeline {
    /// Books the step's work and dissipation with the end-of-step velocities. A slow
    /// contact (two-rate stepping, `slow`) is booked on its slow step only, its loads being
    /// those of the steps it spans: its impulse is applied half before and half after the
    /// end of that step, so the end-of-step velocity is the one its work is made at.
    ///
    /// The stored energies (kinetic and potential) are a function of the state, not a sum
    /// over steps: they are made only when the caller looks ([`Then::Stop`]).
    pub(super) fn ledger(
        &mut self,
        s: &mut Sets,
        st: &StepSettings,
        slow: Option<SlowPass>,
        then: Then,
    ) {
        let dt = st.dt;
        let ps = &*s.particles;
        let list = &s.contacts.list;
        let n = ps.len();
        let led = &self.pair_ledger;
        let touch = &self.touch;
        let c = st.global_damping;
        let g = st.gravity;
        let sleep = st.sleep.is_some();
        // Slow contacts this step left alone: not booked (`led` holds their last loads).
        let skip_slow = slow.filter(|p| p.skip());
        let offset = list.hist.offsets();
        // (damping work, tangential work, rolling work, global damping, boundary work, external work)
        let parts: Vec<[f64; 6]> = run_two_ended(vec![[0.0; 6]; n.div_ceil(CHUNK)], |ci, acc| {
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                if skip_slow.is_some_and(|p| i >= p.slow_from) {
                    // A slow grain between slow steps: every entry of its row is a slow
                    // contact, and it is never fixed; what is left is the work of the
                    // forces that act on it every step (in the order below, so the sums
                    // are the same bits).
                    let vi = ps.vel[i];
                    if c > 0.0 {
                        let (m, f, wi) = (ps.mass[i], ps.force[i], ps.omega[i]);
                        let vh = sub(vi, scale(f, 0.5 * dt / m));
                        let wh = sub(wi, scale(ps.torque[i], 0.5 * dt / ps.inertia[i]));
                        acc[3] += c * (m * dot(vh, vi) + ps.inertia[i] * dot(wh, wi)) * dt;
                    }
                    let e = ps.ext_force[i];
                    if e != [0.0; 3] {
                        acc[5] += dot(e, vi) * dt;
                    }
                    continue;
                }
                let (xi, vi, wi, ri) = (ps.pos[i], ps.vel[i], ps.omega[i], ps.radius[i]);
                let asleep_i = sleep && ps.flags[i] & ASLEEP != 0;
                let row = list.start[i] as usize..list.start[i + 1] as usize;
                for e in row {
                    if touch[e] & TOUCH == 0 {
                        continue;
                    }
                    let j = list.j[e] as usize;
                    if skip_slow.is_some() && slow_pair(ps.flags[i], ps.flags[j], offset[e]) {
                        continue;
                    }
                    if asleep_i && ps.flags[j] & ASLEEP != 0 {
                        // Both at rest: no work (and `led` was not written).
                        continue;
                    }
                    let l = &led[e];
                    let v = point_slip(ps, j, sub(ps.pos[j], xi), (vi, wi, ri));
                    acc[0] += dot(l.damp, v) * dt;
                    acc[1] += dot(l.ts, v) * dt;
                    acc[2] += dot(l.roll, sub(wi, ps.omega[j])) * dt;
                }
                let m = ps.mass[i];
                let f = ps.force[i];
                if ps.flags[i] & FIXED != 0 {
                    // A fixed particle is a boundary: the work of the interaction
                    // forces it feels is done on the rest of the system.
                    let fi = sub(sub(f, scale(g, m)), ps.ext_force[i]);
                    acc[4] -= (dot(fi, vi) + dot(ps.torque[i], wi)) * dt;
                    continue;
                }
                if c > 0.0 {
                    let vh = sub(vi, scale(f, 0.5 * dt / m));
                    let wh = sub(wi, scale(ps.torque[i], 0.5 * dt / ps.inertia[i]));
                    acc[3] += c * (m * dot(vh, vi) + ps.inertia[i] * dot(wh, wi)) * dt;
                }
                acc[5] += dot(ps.ext_force[i], vi) * dt;
            }
        });
        let mut acc = [0.0; 6];
        for p in parts {
            for k in 0..6 {
                acc[k] += p[k];
            }
        }
        // Body contacts: the same books, and the work kinematic bodies do.
        for (bc, o) in s.contacts.body.iter().zip(&self.body_out) {
            let i = bc.p as usize;
            let b = &s.bodies.bodies[bc.body as usize];
            let arm = sub(o.point, ps.pos[i]);
            let vb = b.point_velocity(o.point);
            let vp = add(ps.vel[i], cross(ps.omega[i], arm));
            let v = sub(vb, vp);
            acc[0] += dot(o.damp, v) * dt;
            acc[1] += dot(o.ts, v) * dt;
            acc[2] += dot(o.roll_a, sub(ps.omega[i], b.omega)) * dt;
            if matches!(b.motion, Motion::Kinematic) {
                acc[4] -= (dot(o.f_b, vb) - dot(o.roll_a, b.omega)) * dt;
            }
        }
        for b in &s.bodies.bodies {
            if matches!(b.motion, Motion::Dynamic { .. }) {
                acc[5] += dot(b.ext_force, b.vel) * dt;
            }
        }
        acc[0] += bond_dashpot_work(ps, s.bonds, &self.bond_out, dt);
        let l = &mut *s.ledger;
        l.damping -= acc[0];
        l.work_tangential += acc[1];
        l.work_rolling += acc[2];
        l.global_damping += acc[3];
        l.work_bodies += acc[4];
        l.work_external += acc[5];
        if then == Then::Stop {
            let (ke, pe) = kinetic_potential(ps, s.bodies, g);
            l.kinetic = ke;
            l.potential = pe;
        }
        l.settle_derived();
    }
}

/// The velocity of j's side of a contact point over i's: i's velocity, spin and radius
/// `(vi, wi, ri)`, `d` from i's centre to j's. The point divides the centre line in the
/// ratio of the radii, so its arms are `d` scaled (n li and -n lj, li = |d| ri / (ri + rj)),
/// with no root and no normal.
#[inline(always)]
fn point_slip(ps: &ParticleSet, j: usize, d: V3, (vi, wi, ri): (V3, V3, f64)) -> V3 {
    let rj = ps.radius[j];
    let k = 1.0 / (ri + rj);
    let vci = add(vi, cross(wi, scale(d, ri * k)));
    let vcj = add(ps.vel[j], cross(ps.omega[j], scale(d, -rj * k)));
    sub(vcj, vci)
}

/// Bonds per partial sum of [`bond_dashpot_work`]: a fixed grouping, whatever the threads.
const BOND_SUM: usize = 2048;

/// The work of the damped bonds' dashpots over a step of `dt`, J (negative: dissipated),
/// made as the contacts' is (the bond's points move as its ends do), with the end-of-step
/// velocities.
fn bond_dashpot_work(ps: &ParticleSet, bonds: &BondSet, out: &[BondOutput], dt: f64) -> f64 {
    let parts: Vec<f64> = bonds
        .bonds
        .par_chunks(BOND_SUM)
        .zip(out.par_chunks(BOND_SUM))
        .map(|(bonds, outs)| {
            let mut w = 0.0;
            for (b, o) in bonds.iter().zip(outs) {
                if !b.intact || b.damping == 0.0 {
                    continue;
                }
                let (i, j) = (b.i as usize, b.j as usize);
                let d = sub(ps.pos[j], ps.pos[i]);
                let v = point_slip(ps, j, d, (ps.vel[i], ps.omega[i], ps.radius[i]));
                let rot = sub(ps.omega[j], ps.omega[i]);
                w += (dot(o.damp_f, v) + dot(o.damp_m, rot)) * dt;
            }
            w
        })
        .collect();
    parts.into_iter().sum()
}

/// Kinetic and gravitational potential energy of free particles and dynamic bodies.
pub(super) fn kinetic_potential(ps: &ParticleSet, bodies: &BodySet, g: V3) -> (f64, f64) {
    let n = ps.len();
    let parts: Vec<(f64, f64)> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|ci| {
            let (mut ke, mut pe) = (0.0, 0.0);
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                if ps.flags[i] & FIXED != 0 {
                    continue;
                }
                let m = ps.mass[i];
                ke += 0.5 * (m * norm2(ps.vel[i]) + ps.inertia[i] * norm2(ps.omega[i]));
                pe -= m * dot(g, ps.pos[i]);
            }
            (ke, pe)
        })
        .collect();
    let (mut ke, mut pe) = parts
        .into_iter()
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    for b in &bodies.bodies {
        if let Motion::Dynamic { mass, .. } = b.motion {
            ke += b.kinetic_energy();
            pe -= mass * dot(g, b.pos);
        }
    }
    (ke, pe)
}
