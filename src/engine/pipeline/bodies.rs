//! The body stage: contacts between particles and body surfaces (walls, meshes, the
//! lander's parts), through the scalar Hertz-Mindlin law, with the loads they put on each
//! body. Only particles with a body within a skin of them are visited.

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
use std::time::Instant;

use rayon::prelude::*;

use super::contact_set::BodyContact;
use super::settings::Sleep;
use super::two_rate::{slow_particle, SlowPass};
use super::Sums;
use crate::engine::body::{BodySet, MeshHit, SurfacePoint};
use crate::engine::contact::block::Side;
use crate::engine::contact::{hertz_mindlin, ContactKinematics};
use crate::engine::material::MaterialTable;
use crate::engine::particles::{ParticleSet, ASLEEP};
use crate::engine::vec3::*;

/// Particles near bodies per parallel work unit: few enough particles are near a wall that
/// the pair chunk would leave a thread idle.
const BODY_CHUNK: usize = 128;

/// A body contact's results, for the gather (the particle's side) and the ledger.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct BodyOut {
    pub point: V3,
    pub f_b: V3,
    pub t_b: V3,
    pub t_p: V3,
    pub roll_a: V3,
    pub damp: V3,
    pub ts: V3,
}

/// One chunk's body contacts, their outputs and sums, in order.
type BodyPart = (Vec<BodyContact>, Vec<BodyOut>, Sums);

/// Force and torque on each body, N and N m.
pub(super) type Loads = Vec<(V3, V3)>;

/// What the body stage reads.
#[derive(Clone, Copy)]
pub(super) struct BodyPass<'a> {
    pub ps: &'a ParticleSet,
    pub mats: &'a MaterialTable,
    pub xr: &'a [[f64; 4]],
    pub side: &'a [Side],
    pub wake: &'a [AtomicBool],
    pub sleep: Option<Sleep>,
    /// Squared wake speed, m2/s2.
    pub wake2: f64,
    pub dt: f64,
    pub bodies: &'a BodySet,
    /// The contacts of the last step, sorted by particle.
    pub old: &'a [BodyContact],
    /// Particles with candidate bodies, and their rows of body ids.
    pub cand_particles: &'a [u32],
    pub cand: &'a [u16],
    pub cand_start: &'a [u32],
    /// Two-rate stepping: what this step does with the slow contacts (`None`: single rate).
    pub slow: Option<SlowPass>,
}

impl BodyPass<'_> {
    /// Evaluates every body contact into `next` (in particle, body, feature order) and
    /// `out`; returns the sums and each body's load.
    pub(super) fn run(&self, next: &mut Vec<BodyContact>, out: &mut Vec<BodyOut>) -> (Sums, Loads) {
        let r: Option<Vec<BodyPart>> = (!self.cand_particles.is_empty()).then(|| {
            self.cand_particles
                .par_chunks(BODY_CHUNK)
                .map(|chunk| self.chunk(chunk))
                .collect()
        });
        let bodies = self.bodies;
        let (body_next, body_out) = (next, out);
        // The contacts in order and their loads, made here so that they overlap the
        // pairs instead of following them on one thread.
        let t = Instant::now();
        body_next.clear();
        body_out.clear();
        let mut sums = Sums::default();
        let mut loads = vec![([0.0; 3], [0.0; 3]); bodies.bodies.len()];
        if let Some(results) = r {
            let total = results.iter().map(|r| r.0.len()).sum();
            body_next.reserve(total);
            body_out.reserve(total);
            for (c, o, su) in results {
                body_next.extend(c);
                body_out.extend(o);
                sums = sums.add(su);
            }
            // Summed in contact order, which is fixed.
            for (c, o) in body_next.iter().zip(body_out.iter()) {
                let l = &mut loads[c.body as usize];
                add_assign(&mut l.0, o.f_b);
                add_assign(&mut l.1, o.t_b);
            }
        }
        sums.busy += t.elapsed();
        (sums, loads)
    }

    /// The contacts of the particles `chunk` (ascending).
    fn chunk(&self, chunk: &[u32]) -> BodyPart {
        let BodyPass {
            ps,
            mats,
            xr,
            side,
            wake,
            sleep,
            wake2,
            dt,
            bodies,
            old,
            cand,
            cand_start,
            slow,
            ..
        } = *self;
        let flags = &ps.flags;
        let t = Instant::now();
        let mut contacts = Vec::new();
        let mut outs = Vec::new();
        let mut sums = Sums::default();
        let mut hits: Vec<MeshHit> = Vec::new();
        let mut pts: Vec<SurfacePoint> = Vec::new();
        contacts.reserve(chunk.len());
        outs.reserve(chunk.len());
        // Old contacts are sorted by particle, as the chunk is: walk them along.
        let mut from = old.partition_point(|o| o.p < chunk[0]);
        for &i in chunk {
            while from < old.len() && old[from].p < i {
                from += 1;
            }
            let mut to = from;
            while to < old.len() && old[to].p == i {
                to += 1;
            }
            let mine = &old[from..to];
            let i = i as usize;
            let is_slow = slow.is_some() && slow_particle(flags[i]);
            if is_slow && slow.is_some_and(|p| p.skip()) {
                // A loose grain's body contacts between slow steps: kept as they are, with
                // no load (the slow step carries the loads of the steps it spans).
                for c in mine {
                    contacts.push(*c);
                    outs.push(BodyOut::default());
                }
                continue;
            }
            let (dt, load) = slow.map_or((dt, 1.0), |p| p.factors(is_slow, dt));
            // The packed copies: two cache lines instead of six arrays.
            let (xr, sd) = (xr[i], side[i]);
            let (x, r) = ([xr[0], xr[1], xr[2]], xr[3]);
            let (v, w, m, inertia) = (sd.v, sd.w, sd.m, sd.inertia);
            for &bi in &cand[cand_start[i] as usize..cand_start[i + 1] as usize] {
                let bi = bi as usize;
                let b = &bodies.bodies[bi];
                pts.clear();
                b.shape
                    .sphere_contacts(&b.frame, b.pos, x, r, &mut hits, &mut pts);
                for sp in &pts {
                    let arm = sub(sp.point, x);
                    let vb = b.point_velocity(sp.point);
                    if sleep.is_some() && flags[i] & ASLEEP != 0 && norm2(vb) > wake2 {
                        wake[i].store(true, Relaxed);
                    }
                    let vp = add(v, cross(w, arm));
                    let mb = b.mass();
                    let m_eff = if mb.is_finite() { m * mb / (m + mb) } else { m };
                    let kin = ContactKinematics {
                        n: sp.n,
                        delta: sp.delta,
                        r_eff: r,
                        m_eff,
                        i_eff: inertia + m * r * r,
                        v_rel: sub(vb, vp),
                        w_rel: sub(w, b.omega),
                    };
                    let key = (bi as u16, sp.feature);
                    let mut h = mine
                        .iter()
                        .find(|o| (o.body, o.feature) == key)
                        .map(|o| o.hist)
                        .unwrap_or_default();
                    let p = mats.pair(ps.material[i], b.material);
                    let mut o = hertz_mindlin(p, &kin, &mut h, dt);
                    if load != 1.0 {
                        o.force_b = scale(o.force_b, load);
                        o.roll_a = scale(o.roll_a, load);
                        o.f_damp = scale(o.f_damp, load);
                        o.f_spring_t = scale(o.f_spring_t, load);
                    }
                    let fp = scale(o.force_b, -1.0);
                    let tp = add(cross(arm, fp), o.roll_a);
                    let tb = sub(cross(sub(sp.point, b.pos), o.force_b), o.roll_a);
                    contacts.push(BodyContact {
                        p: i as u32,
                        body: bi as u16,
                        feature: sp.feature,
                        hist: h,
                    });
                    outs.push(BodyOut {
                        point: sp.point,
                        f_b: o.force_b,
                        t_b: tb,
                        t_p: tp,
                        roll_a: o.roll_a,
                        damp: o.f_damp,
                        ts: o.f_spring_t,
                    });
                    if is_slow {
                        sums.slow_u[0] += o.u_normal;
                        sums.slow_u[1] += o.u_tangential;
                        sums.slow_u[2] += o.u_rolling;
                    } else {
                        sums.u_n += o.u_normal;
                        sums.u_t += o.u_tangential;
                        sums.u_r += o.u_rolling;
                    }
                }
            }
        }
        sums.busy = t.elapsed();
        (contacts, outs, sums)
    }
}

/// Sets each body's force and torque from the stage's loads, and adds their impulses.
pub(super) fn apply_loads(bodies: &mut BodySet, loads: Loads, dt: f64) {
    for (b, (f, t)) in bodies.bodies.iter_mut().zip(loads) {
        b.force = f;
        b.torque = t;
        b.impulse = add(b.impulse, scale(b.force, dt));
        b.angular_impulse = add(b.angular_impulse, scale(b.torque, dt));
    }
}
