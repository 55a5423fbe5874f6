//! One DEM step as a short list of named stages: kick and drift, neighbours, contacts,
//! bonds, bodies, gather and kick, ledger. Each stage is timed.
//!
//! Determinism: every parallel loop runs over fixed-size chunks whose partial results are
//! reduced in chunk order, and forces are computed per pair and then gathered per particle
//! in a fixed order, so the bits do not depend on the number of threads.

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::accum::Spills;
use super::body::{BodySet, MeshHit, Motion, SurfacePoint};
use super::bond::{bond_forces, BondOutput, BondSet};
use super::contact::block::{Block, Side, B as BLOCK};
use super::contact::{hertz_mindlin, ContactHistory, ContactKinematics, HistMut};
use super::ledger::EnergyLedger;
use super::material::MaterialTable;
use super::neighbor::{spatial_order, NeighborList};
use super::particles::{ParticleSet, ASLEEP, FIXED, SLEEPY, WAKE};
use super::schedule::run_two_ended;
use super::vec3::*;

/// Particles per parallel work unit. Fixed, so results do not depend on the thread count.
const CHUNK: usize = 512;
/// A chunk accumulates pair forces for its own particles and the next chunk's.
const WINDOW: usize = 2 * CHUNK;
/// Bonds per parallel work unit.
const BOND_CHUNK: usize = 2048;

/// Step settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepSettings {
    /// Time step, s.
    pub dt: f64,
    /// Gravity, m/s2.
    pub gravity: V3,
    /// Background viscous damping rate, 1/s (0: none). For quasi-static tests only.
    pub global_damping: f64,
    /// Keep the energy ledger (costs one extra pass over the contacts).
    pub ledger: bool,
    /// Sleeping of still grains; `None`: off.
    pub sleep: Option<Sleep>,
}

/// When loose grains ([`SLEEPY`]) sleep and wake.
///
/// A grain whose centre and rim both move slower than `speed` for `steps` steps in a row
/// falls asleep: its velocity and spin are set to zero (that kinetic energy is booked as
/// [`EnergyLedger::sleep`]), it is no longer integrated, and its contacts with other
/// sleeping grains are not evaluated (they hold the forces they had, as a settled bed
/// does). It wakes when a touching grain that is awake, or a body surface touching it,
/// moves faster than `wake_speed`: the request is made while the forces are computed and
/// takes effect at the next step, so waking spreads one contact layer per step, faster than
/// any elastic wave the time step resolves. Pairs of one sleeping and one awake grain are
/// evaluated in full, the sleeping one acting as a fixed support.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sleep {
    /// Speed below which a grain counts as still (its centre's speed, and its spin times
    /// its radius), m/s.
    pub speed: f64,
    /// Steps in a row still before a grain falls asleep.
    pub steps: u16,
    /// Speed of a touching awake grain or body surface that wakes a sleeping grain, m/s.
    pub wake_speed: f64,
}

impl Default for Sleep {
    fn default() -> Self {
        // A grain at 1 cm/s moves 0.25 mm, a twentieth of the beds' 5 mm grain radius, in
        // the 25 ms of a landing's impact; measured on the footpad landings, these settings move the
        // peak overload and sinkage by less than 0.1% (README, "Sleeping grains").
        Self {
            speed: 1e-3,
            steps: 20,
            wake_speed: 2e-3,
        }
    }
}

impl Sleep {
    /// Grains still below `speed` (m/s) for `steps` steps sleep; they wake at twice that.
    pub fn at(speed: f64, steps: u16) -> Self {
        Self {
            speed,
            steps,
            wake_speed: 2.0 * speed,
        }
    }

    /// Ok for positive, finite speeds (the wake speed not below the sleep speed) and at
    /// least one step.
    pub fn validate(&self) -> Result<(), super::EngineError> {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(super::EngineError::InvalidParameter(format!(
                "sleep speed must be positive and finite, got {}",
                self.speed
            )));
        }
        if !(self.wake_speed.is_finite() && self.wake_speed >= self.speed) {
            return Err(super::EngineError::InvalidParameter(format!(
                "sleep wake_speed must be finite and at least the sleep speed {}, got {}",
                self.speed, self.wake_speed
            )));
        }
        if self.steps == 0 {
            return Err(super::EngineError::InvalidParameter(
                "sleep steps must be at least 1".into(),
            ));
        }
        Ok(())
    }
}

/// A contact between a particle and a body, kept from step to step for its history.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyContact {
    /// Particle index.
    pub p: u32,
    /// Body index.
    pub body: u16,
    /// Surface feature (mesh triangle).
    pub feature: u32,
    /// History; side a is the particle, side b the body.
    pub hist: ContactHistory,
}

/// The contact state of a world: the particle pair list and the particle-body contacts.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ContactSet {
    /// Verlet half list with pair histories.
    pub list: NeighborList,
    /// Particle-body contacts, sorted by (particle, body, feature).
    pub body: Vec<BodyContact>,
    /// Forces a rebuild at the next step (a bond broke, particles were added).
    pub stale: bool,
    /// Bodies each particle may touch before the next rebuild, in compressed rows.
    pub cand_start: Vec<u32>,
    /// Body ids of the rows.
    pub cand: Vec<u16>,
    /// Particles whose row is not empty, ascending.
    pub cand_particles: Vec<u32>,
    /// Each body's pose at the last rebuild, and how far its surface may sweep per radian.
    pub body_ref: Vec<(V3, nalgebra::UnitQuaternion<f64>, f64)>,
}

impl ContactSet {
    /// True when the particles or a body moved far enough that the lists may miss a contact.
    pub fn needs_rebuild(&self, ps: &ParticleSet, bodies: &BodySet) -> bool {
        self.rebuild_due(ps, bodies, || self.list.needs_rebuild(ps))
    }

    /// [`ContactSet::needs_rebuild`] with the particles' skin test given (the drift does it
    /// on its way).
    fn rebuild_due(
        &self,
        ps: &ParticleSet,
        bodies: &BodySet,
        moved: impl FnOnce() -> bool,
    ) -> bool {
        if self.stale
            || moved()
            || self.body_ref.len() != bodies.len()
            || self.cand_start.len() != ps.len() + 1
        {
            return true;
        }
        let half = 0.5 * self.list.skin;
        bodies
            .bodies
            .iter()
            .zip(&self.body_ref)
            .any(|(b, (pos, rot, reach))| {
                norm(sub(b.pos, *pos)) + b.rot.angle_to(rot) * reach > half
            })
    }
}

/// Time spent per stage, and event counts.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counters {
    /// Steps taken.
    pub steps: u64,
    /// Neighbour-list rebuilds.
    pub rebuilds: u64,
    /// Kick and drift.
    pub integrate: Duration,
    /// Spatial sort and list rebuild.
    pub neighbours: Duration,
    /// Particle-particle contacts.
    pub contacts: Duration,
    /// Bonds.
    pub bonds: Duration,
    /// Particle-body contacts.
    pub bodies: Duration,
    /// Force gather and second kick.
    pub gather: Duration,
    /// Energy ledger.
    pub ledger: Duration,
}

/// Each stage's part of the time [`Counters`] measured, 0 to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Shares {
    /// Particle-particle contacts.
    pub contacts: f64,
    /// Spatial sort and list rebuild.
    pub neighbours: f64,
    /// Both integration passes: `kick_drift` and `gather`.
    pub integration: f64,
    /// First half-kick and drift.
    pub kick_drift: f64,
    /// Force gather and second kick.
    pub gather: f64,
    /// Particle-body contacts (walls, the lander's bodies).
    pub bodies: f64,
    /// Bonds.
    pub bonds: f64,
    /// Energy ledger.
    pub ledger: f64,
}

impl Counters {
    /// Each stage's part of [`Counters::total`].
    pub fn shares(&self) -> Shares {
        let t = self.total().as_secs_f64().max(1e-12);
        let f = |d: Duration| d.as_secs_f64() / t;
        Shares {
            contacts: f(self.contacts),
            neighbours: f(self.neighbours),
            integration: f(self.integrate + self.gather),
            kick_drift: f(self.integrate),
            gather: f(self.gather),
            bodies: f(self.bodies),
            bonds: f(self.bonds),
            ledger: f(self.ledger),
        }
    }

    /// What was counted since `before`, an earlier reading of the same counters.
    pub fn since(&self, before: &Counters) -> Counters {
        Counters {
            steps: self.steps - before.steps,
            rebuilds: self.rebuilds - before.rebuilds,
            integrate: self.integrate.saturating_sub(before.integrate),
            neighbours: self.neighbours.saturating_sub(before.neighbours),
            contacts: self.contacts.saturating_sub(before.contacts),
            bonds: self.bonds.saturating_sub(before.bonds),
            bodies: self.bodies.saturating_sub(before.bodies),
            gather: self.gather.saturating_sub(before.gather),
            ledger: self.ledger.saturating_sub(before.ledger),
        }
    }

    /// Total time in all stages.
    pub fn total(&self) -> Duration {
        self.integrate
            + self.neighbours
            + self.contacts
            + self.bonds
            + self.bodies
            + self.gather
            + self.ledger
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct PairLedger {
    damp: V3,
    ts: V3,
    roll: V3,
}

#[derive(Clone, Copy, Debug, Default)]
struct BodyOut {
    point: V3,
    f_b: V3,
    t_b: V3,
    t_p: V3,
    roll_a: V3,
    damp: V3,
    ts: V3,
}

/// Sums a stage reports, reduced in chunk order.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    u_n: f64,
    u_t: f64,
    u_r: f64,
    u_b: f64,
    released: f64,
    broke: u64,
    /// Time spent computing them, summed over threads: it splits the wall time of passes
    /// that run side by side.
    busy: Duration,
}

impl Sums {
    fn add(mut self, o: Sums) -> Sums {
        self.u_n += o.u_n;
        self.u_t += o.u_t;
        self.u_r += o.u_r;
        self.u_b += o.u_b;
        self.released += o.released;
        self.broke += o.broke;
        self.busy += o.busy;
        self
    }
}

/// Scratch memory of the step and its counters; holds no state that outlives a step.
#[derive(Default)]
pub struct Pipeline {
    /// Per-chunk force and torque accumulators covering the chunk and the next one.
    acc: Vec<[V3; 2]>,
    /// Per chunk, its contributions to particles beyond its window.
    spills: Vec<Spills>,
    /// True when `xr` and `side` hold the particles as they are now (packed by the drift).
    packed: bool,
    /// Set when the last gather also made the next step's first half-kick and drift (see
    /// [`Pipeline::step`]): whether some particle has moved half a skin since the rebuild.
    drifted: Option<bool>,
    pair_ledger: Vec<PairLedger>,
    /// Per list entry: [`TOUCH`] if it touched this step (else its outputs are stale),
    /// [`OFFSET`] if its history may hold a finite offset. Zero: nothing to clear on parting.
    touch: Vec<u8>,
    /// Row particle of each list entry.
    owner: Vec<u32>,
    /// The list rebuild `owner` was made for.
    owner_of: Option<u64>,
    /// Centre and radius of each particle, packed for the pair loop, m.
    xr: Vec<[f64; 4]>,
    /// Motion of each particle, packed for the pair loop.
    side: Vec<Side>,
    bond_out: Vec<BondOutput>,
    body_out: Vec<BodyOut>,
    /// The body contacts being made this step; swapped with the world's list after it.
    body_next: Vec<BodyContact>,
    /// Per particle: a moving neighbour or body asked this sleeping grain to wake. Set from
    /// any thread during the force pass (every writer writes `true`, so the result does not
    /// depend on their order) and folded into [`WAKE`] by the gather.
    wake: Vec<AtomicBool>,
    /// Stage timings.
    pub counters: Counters,
}

/// Splits `v` into consecutive pieces ending at each of `ends`.
fn split_at_ends<'a, T>(mut v: &'a mut [T], ends: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(ends.len());
    let mut at = 0;
    for &e in ends {
        let (a, b) = v.split_at_mut(e - at);
        out.push(a);
        v = b;
        at = e;
    }
    out
}

/// The sets a step works on, borrowed together.
pub struct Sets<'a> {
    /// Particles.
    pub particles: &'a mut ParticleSet,
    /// Bonds.
    pub bonds: &'a mut BondSet,
    /// Bodies.
    pub bodies: &'a mut BodySet,
    /// Contacts.
    pub contacts: &'a mut ContactSet,
    /// Materials.
    pub materials: &'a MaterialTable,
    /// Ledger.
    pub ledger: &'a mut EnergyLedger,
}

impl Pipeline {
    /// Evaluates forces at the current state without advancing any history, and starts the
    /// ledger. Called once before the first step so the first kick has the right forces.
    pub fn prime(&mut self, s: &mut Sets, st: &StepSettings) {
        if s.contacts.needs_rebuild(s.particles, s.bodies) {
            self.rebuild(s);
        }
        let sums = self.forces(s, st, 0.0, true);
        self.gather(s, st, 0.0, true, false);
        let l = &mut *s.ledger;
        l.elastic_normal = sums.u_n;
        l.elastic_tangential = sums.u_t;
        l.elastic_rolling = sums.u_r;
        l.elastic_bond = sums.u_b;
        l.u_tangential0 = sums.u_t;
        l.u_rolling0 = sums.u_r;
        let (ke, pe) = kinetic_potential(s.particles, s.bodies, st.gravity);
        l.kinetic = ke;
        l.potential = pe;
        l.initial = l.mechanical();
    }

    /// Advances the sets by one step of `st.dt`; `index` counts the steps taken before it
    /// (it picks the steps on which sleeping grains are checked, see [`Sleep`]).
    ///
    /// With `next` (the caller steps again at once, changing nothing in between), the
    /// second half-kick of this step and the first half-kick and drift of the next are made
    /// in one pass over the particles, where nothing watches the state between them: no
    /// ledger, no sleeping, no bond broken this step. The arithmetic is the same, so are
    /// the bits; one pass over the particles' arrays is saved.
    pub fn step(&mut self, s: &mut Sets, st: &StepSettings, index: u64, next: bool) {
        let dt = st.dt;
        let t0 = Instant::now();
        let moved = match self.drifted.take() {
            Some(moved) => moved,
            None => kick_drift(
                s.particles,
                dt,
                st.sleep.is_some(),
                &s.contacts.list,
                &mut self.xr,
                &mut self.side,
            ),
        };
        self.packed = true;
        for b in &mut s.bodies.bodies {
            b.kick(st.gravity, 0.5 * dt);
            b.drift(dt);
        }
        let t1 = Instant::now();
        self.counters.integrate += t1 - t0;
        if s.contacts.rebuild_due(s.particles, s.bodies, || moved) {
            self.rebuild(s);
        }
        self.counters.neighbours += t1.elapsed();
        // Every `steps` steps the pairs of sleeping grains are evaluated too, so each
        // sleeping grain's whole force is known and a grain loaded slowly wakes.
        let check = st
            .sleep
            .is_some_and(|sl| index.is_multiple_of(sl.steps as u64));
        let sums = self.forces(s, st, dt, check);
        let fuse = next && !st.ledger && st.sleep.is_none() && sums.broke == 0 && dt > 0.0;
        let slept = self.gather(s, st, dt, check, fuse);
        let t2 = Instant::now();
        let l = &mut *s.ledger;
        l.sleep += slept;
        l.elastic_normal = sums.u_n;
        l.elastic_tangential = sums.u_t;
        l.elastic_rolling = sums.u_r;
        l.elastic_bond = sums.u_b;
        l.bond_breakage += sums.released;
        if sums.broke > 0 {
            s.bonds.broken += sums.broke;
            // The pair now meets by Hertz-Mindlin, from the overlap it has now: a compressed
            // bond that breaks releases its own energy (booked) and no contact energy appears.
            let ps = &*s.particles;
            let list = &mut s.contacts.list;
            for (b, o) in s.bonds.bonds.iter().zip(&self.bond_out) {
                if !o.broke {
                    continue;
                }
                let (i, j) = (b.i.min(b.j) as usize, b.i.max(b.j) as usize);
                let row = list.start[i] as usize..list.start[i + 1] as usize;
                if let Some(e) = row.into_iter().find(|&e| list.j[e] as usize == j) {
                    let overlap = ps.radius[i] + ps.radius[j] - norm(sub(ps.pos[j], ps.pos[i]));
                    list.hist.set_offset(e, overlap.max(0.0));
                    if let Some(t) = self.touch.get_mut(e) {
                        *t |= OFFSET;
                    }
                }
            }
            s.bonds.rebuild_rows(s.particles.len());
        }
        if st.ledger {
            self.ledger(s, st);
        }
        self.counters.ledger += t2.elapsed();
        self.counters.steps += 1;
    }

    fn rebuild(&mut self, s: &mut Sets) {
        let ps = &mut *s.particles;
        let skin = s.contacts.list.skin;
        let perm = spatial_order(ps, 2.0 * ps.max_radius() + skin);
        ps.permute(&perm);
        let mut new_of_old = vec![0u32; perm.len()];
        for (new, &old) in perm.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        s.bonds.remap(&new_of_old);
        for c in &mut s.contacts.body {
            c.p = new_of_old[c.p as usize];
        }
        s.contacts
            .body
            .sort_unstable_by_key(|c| (c.p, c.body, c.feature));
        // Bonded pairs stay in the list, marked with an infinite offset so their contact is
        // idle while the bond holds; when it breaks the entry is there already (no rebuild).
        let bonded = s.bonds.bonded_ids(ps);
        s.contacts.list.rebuild(ps, &perm, &bonded);
        self.touch.clear();
        self.packed = false;
        self.rebuild_body_candidates(s);
        s.contacts.stale = false;
        self.counters.rebuilds += 1;
    }

    /// Lists, for each particle, the bodies within a skin of it; records the body poses.
    fn rebuild_body_candidates(&mut self, s: &mut Sets) {
        let ps = &*s.particles;
        let bodies = &*s.bodies;
        let skin = s.contacts.list.skin;
        let rows: Vec<Vec<u16>> = (0..ps.len())
            .into_par_iter()
            .map(|i| {
                let mut hits = Vec::new();
                let mut pts = Vec::new();
                let mut row = Vec::new();
                for (bi, b) in bodies.bodies.iter().enumerate() {
                    pts.clear();
                    b.shape.sphere_contacts(
                        &b.frame,
                        b.pos,
                        ps.pos[i],
                        ps.radius[i] + skin,
                        &mut hits,
                        &mut pts,
                    );
                    if !pts.is_empty() {
                        row.push(bi as u16);
                    }
                }
                row
            })
            .collect();
        let c = &mut *s.contacts;
        c.cand_start.clear();
        c.cand_start.push(0);
        c.cand.clear();
        c.cand_particles.clear();
        for (i, r) in rows.into_iter().enumerate() {
            if !r.is_empty() {
                c.cand_particles.push(i as u32);
            }
            c.cand.extend(r);
            c.cand_start.push(c.cand.len() as u32);
        }
        // A rotating body sweeps its surface by angle x distance from its origin; for an
        // unbounded plane the particles farthest from it bound that distance.
        let far = ps
            .pos
            .iter()
            .zip(&ps.radius)
            .fold(0.0f64, |m, (x, r)| m.max(norm(*x) + r));
        c.body_ref = bodies
            .bodies
            .iter()
            .map(|b| {
                let reach = b.shape.bound_radius().unwrap_or(far + norm(b.pos)) + skin;
                (b.pos, b.rot, reach)
            })
            .collect();
    }

    /// Computes pair, bond and body forces into scratch; advances histories by `dt`. With
    /// `all`, pairs of sleeping grains too.
    fn forces(&mut self, s: &mut Sets, st: &StepSettings, dt: f64, all: bool) -> Sums {
        let t0 = Instant::now();
        let keep_ledger = st.ledger;
        let n = s.particles.len();
        let nchunks = n.div_ceil(CHUNK);
        let list = &mut s.contacts.list;
        let ne = list.j.len();
        self.acc.resize(nchunks * WINDOW, [[0.0; 3]; 2]);
        self.pair_ledger.resize(ne, PairLedger::default());
        let fresh = self.touch.len() != ne;
        if fresh {
            // Unknown: assume touching so a separated pair's history is cleared.
            self.touch.clear();
            self.touch.resize(ne, TOUCH | OFFSET);
        }
        // The rows are a function of the list alone: made again with it (a rebuild clears
        // `touch`), never trusted across lists.
        if fresh || self.owner.len() != ne || self.owner_of != Some(list.rebuilds) {
            self.owner.clear();
            for i in 0..n {
                let row = list.start[i + 1] - list.start[i];
                self.owner
                    .extend(std::iter::repeat_n(i as u32, row as usize));
            }
            self.owner_of = Some(list.rebuilds);
        }
        let ends: Vec<usize> = (0..nchunks)
            .map(|c| list.start[((c + 1) * CHUNK).min(n)] as usize)
            .collect();
        let ps = &*s.particles;
        let mats = s.materials;
        let start = &list.start;
        let jlist = &list.j;
        let hist_chunks = list.hist.split_at_ends(&ends);
        let acc_chunks = self.acc.chunks_mut(WINDOW);
        let led_chunks = split_at_ends(&mut self.pair_ledger, &ends);
        let touch_chunks = split_at_ends(&mut self.touch, &ends);
        let acc_chunks: Vec<&mut [[V3; 2]]> = acc_chunks.collect();
        self.spills.truncate(nchunks);
        self.spills.resize_with(nchunks, Spills::default);
        if !std::mem::take(&mut self.packed) {
            pack(ps, &mut self.xr, &mut self.side);
        }
        let sleep = st.sleep;
        if sleep.is_some() && self.wake.len() != n {
            self.wake.clear();
            self.wake.resize_with(n, || AtomicBool::new(false));
        }
        let wake = &self.wake;
        let flags = &ps.flags;
        let wake2 = sleep.map_or(f64::INFINITY, |sl| sl.wake_speed * sl.wake_speed);
        let xr = &self.xr;
        let side = &self.side;
        let owner = &self.owner;
        // Particle-body contacts, only for particles that have a body within a skin. They
        // run beside the pairs, so a thread that finishes its pair chunks takes them up
        // (alone, as a stage of their own, they were too short to wake the other thread).
        let bodies = &*s.bodies;
        let old = &s.contacts.body;
        let (cand_particles, cand, cand_start) = (
            &s.contacts.cand_particles,
            &s.contacts.cand,
            &s.contacts.cand_start,
        );
        let (body_next, body_out) = (&mut self.body_next, &mut self.body_out);
        let body_pass = || {
            let r: Option<Vec<BodyPart>> = (!cand_particles.is_empty()).then(|| {
                cand_particles
                    .par_chunks(BODY_CHUNK)
                    .map(|chunk| {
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
                                    if sleep.is_some()
                                        && flags[i] & ASLEEP != 0
                                        && norm2(vb) > wake2
                                    {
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
                                    let o = hertz_mindlin(p, &kin, &mut h, dt);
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
                                    sums.u_n += o.u_normal;
                                    sums.u_t += o.u_tangential;
                                    sums.u_r += o.u_rolling;
                                }
                            }
                        }
                        sums.busy = t.elapsed();
                        (contacts, outs, sums)
                    })
                    .collect()
            });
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
        };
        // Taken from both ends (see `schedule`), as the gather's are: each thread finds its
        // particles in its own cache.
        let pair_items: Vec<_> = hist_chunks
            .into_iter()
            .zip(acc_chunks)
            .zip(led_chunks)
            .zip(touch_chunks)
            .zip(self.spills.iter_mut())
            .map(|((((hist, acc), led), touch), spill)| {
                (hist, acc, led, touch, spill, Sums::default())
            })
            .collect();
        let pair_pass = || {
            run_two_ended(pair_items, |c, (hist, acc, led, touch, spill, out_sums)| {
                let t = Instant::now();
                let mut sums = Sums::default();
                // Pairs of sleeping grains, summed apart so the order of the block
                // flushes does not mix with theirs.
                let mut frozen = Sums::default();
                acc.fill([[0.0; 3]; 2]);
                spill.clear();
                let mut out = Accum {
                    lo: c * CHUNK,
                    acc,
                    spill,
                };
                let lo = c * CHUNK;
                let hi = ((c + 1) * CHUNK).min(n);
                let base = start[lo] as usize;
                SCRATCH.with_borrow_mut(|sc| {
                    let Scratch { blk, cand } = sc;
                    let blk: &mut Block = blk;
                    // Pass 1, branch-free on the distance test (about half the entries touch,
                    // which no predictor guesses): the touching entries, in entry order.
                    let end = start[hi] as usize;
                    // Written before it is read: only its length matters.
                    if cand.len() < end - base {
                        cand.resize(end - base, 0);
                    }
                    let cnt = touching(
                        xr,
                        &jlist[base..end],
                        &owner[base..end],
                        touch,
                        hist,
                        &mut cand[..end - base],
                    );
                    // Pass 2: blocks of touching pairs.
                    let mut lanes = [(0usize, 0usize, 0usize); BLOCK];
                    let mut used = 0;
                    let mut key = (u16::MAX, u16::MAX);
                    // Computes the gathered lanes and writes their results back.
                    macro_rules! flush {
                        () => {
                            blk.gather(used, xr, side, hist);
                            flush_block(
                                blk,
                                &lanes[..used],
                                hist,
                                &mut out,
                                led,
                                keep_ledger,
                                dt,
                                &mut sums,
                            )
                        };
                    }
                    for (q, &ki) in cand[..cnt].iter().enumerate() {
                        let (k, i) = ((ki & 0xffff_ffff) as usize, (ki >> 32) as usize);
                        let j = jlist[base + k] as usize;
                        if let Some(&ahead) = cand[..cnt].get(q + PREFETCH) {
                            let ka = (ahead & 0xffff_ffff) as usize;
                            prefetch(&hist.xi[ka]);
                            prefetch(&hist.offset[ka]);
                            prefetch(&side[jlist[base + ka] as usize]);
                        }
                        let off = hist.offset[k];
                        if sleep.is_some() {
                            let (si, sj) = (flags[i] & ASLEEP != 0, flags[j] & ASLEEP != 0);
                            if si && sj && off == 0.0 && !all {
                                // Both at rest: the contact holds what it held.
                                if keep_ledger {
                                    let p = mats.pair(ps.material[i], ps.material[j]);
                                    let (un, ut, ur) =
                                        frozen_energy(p, &xr[i], &xr[j], &hist.get(k));
                                    frozen.u_n += un;
                                    frozen.u_t += ut;
                                    frozen.u_r += ur;
                                }
                                touch[k] = TOUCH;
                                continue;
                            }
                            if si != sj {
                                let (asleep, awake) = if si { (i, j) } else { (j, i) };
                                if faster(&side[awake], xr[awake][3], wake2) {
                                    wake[asleep].store(true, Relaxed);
                                }
                            }
                        }
                        if off > 0.0 {
                            let (a, b) = (xr[i], xr[j]);
                            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                            if a[3] + b[3] - norm2(d).sqrt() <= off {
                                // Bonded (infinite offset), or a broken pair still inside the
                                // overlap it had when its bond broke: no contact force.
                                touch[k] = OFFSET;
                                continue;
                            }
                            touch[k] = TOUCH | OFFSET;
                        } else {
                            touch[k] = TOUCH;
                        }
                        let pair_key = (ps.material[i], ps.material[j]);
                        if pair_key != key {
                            if used > 0 {
                                flush!();
                                used = 0;
                            }
                            blk.set_params(mats.pair(pair_key.0, pair_key.1));
                            key = pair_key;
                        }
                        blk.lane(used, i, j, k);
                        lanes[used] = (k, i, j);
                        used += 1;
                        if used == BLOCK {
                            // The history of a lane is read before its block computes, and
                            // each entry belongs to one lane, so deferring the write is safe.
                            flush!();
                            used = 0;
                        }
                    }
                    if used > 0 {
                        flush!();
                    }
                    out.spill.seal();
                    sums.busy = t.elapsed();
                    *out_sums = sums.add(frozen);
                })
            })
            .into_iter()
            .map(|item| item.5)
            .collect::<Vec<Sums>>()
        };
        // Bonds, beside the pairs and bodies: they read the same state and write their own.
        let nb = s.bonds.bonds.len();
        self.bond_out.resize(nb, BondOutput::default());
        let (bonds, bond_out) = (&mut s.bonds.bonds, &mut self.bond_out);
        let bond_pass = || {
            bonds
                .par_chunks_mut(BOND_CHUNK)
                .zip(bond_out.par_chunks_mut(BOND_CHUNK))
                .map(|(bonds, outs)| {
                    let t = Instant::now();
                    let mut sums = Sums::default();
                    for (b, o) in bonds.iter_mut().zip(outs.iter_mut()) {
                        if !b.intact {
                            *o = BondOutput::default();
                            continue;
                        }
                        let (i, j) = (b.i as usize, b.j as usize);
                        *o = bond_forces(
                            b,
                            ps.pos[i],
                            ps.pos[j],
                            ps.vel[i],
                            ps.vel[j],
                            ps.omega[i],
                            ps.omega[j],
                            ps.radius[i],
                            ps.radius[j],
                            dt,
                        );
                        sums.u_b += o.energy;
                        sums.released += o.released;
                        sums.broke += o.broke as u64;
                    }
                    sums.busy = t.elapsed();
                    sums
                })
                .collect::<Vec<_>>()
                .into_iter()
                .fold(Sums::default(), Sums::add)
        };
        let tj = Instant::now();
        // No bonds, no bond pass: a task costs a thread wake-up even over nothing.
        let (parts, ((body_sums, loads), bond_sums)) = if nb == 0 {
            let (parts, body) = rayon::join(pair_pass, body_pass);
            (parts, (body, Sums::default()))
        } else {
            rayon::join(pair_pass, || rayon::join(body_pass, bond_pass))
        };
        let contact_sums = parts.into_iter().fold(Sums::default(), Sums::add);
        let t1 = Instant::now();
        // The passes ran side by side: their wall time is booked in proportion to the time
        // each took (on one thread, the time each took).
        let busy = (contact_sums.busy + body_sums.busy + bond_sums.busy).as_secs_f64();
        let part = |b: Duration| {
            if busy > 0.0 {
                (t1 - tj).mul_f64(b.as_secs_f64() / busy)
            } else {
                Duration::ZERO
            }
        };
        self.counters.contacts += (tj - t0) + part(contact_sums.busy);
        self.counters.bonds += part(bond_sums.busy);
        let body_time = part(body_sums.busy);

        std::mem::swap(&mut s.contacts.body, &mut self.body_next);
        for (b, (f, t)) in s.bodies.bodies.iter_mut().zip(loads) {
            b.force = f;
            b.torque = t;
            b.impulse = add(b.impulse, scale(b.force, dt));
            b.angular_impulse = add(b.angular_impulse, scale(b.torque, dt));
        }
        self.counters.bodies += body_time + t1.elapsed();
        contact_sums.add(bond_sums).add(body_sums)
    }

    /// Sums every particle's force in a fixed order and applies the second half-kick; puts
    /// still grains to sleep and passes wake requests on. Returns the kinetic energy the
    /// grains put to sleep had, J.
    /// With `whole` (the forces included the pairs of sleeping grains), a sleeping grain
    /// whose force would bring it to the sleep speed within the sleep steps is woken.
    /// With `fuse`, each particle goes on to the next step's first half-kick and drift.
    fn gather(&mut self, s: &mut Sets, st: &StepSettings, dt: f64, whole: bool, fuse: bool) -> f64 {
        let t0 = Instant::now();
        let bonds = &*s.bonds;
        let acc = &self.acc;
        let spills = &self.spills;
        let bout = &self.bond_out;
        let body = &s.contacts.body;
        let body_out = &self.body_out;
        let g = st.gravity;
        let c = st.global_damping;
        let ps = &mut *s.particles;
        let has_bonds = !bonds.bonds.is_empty() && bonds.rows_valid(ps.len());
        let half = 0.5 * dt;
        // Priming (dt = 0) evaluates forces only: nobody falls asleep.
        let sleep = st.sleep.filter(|_| dt > 0.0);
        let wake = &self.wake;
        let n = ps.len();
        // Only the fused pass drifts: the others leave positions and the packed copies be.
        let dn = if fuse { n } else { 0 };
        let drift = Drift::new(&s.contacts.list, (&ps.mass, &ps.inertia, &ps.radius), dt, n);
        let (pos, xr, side) = (&mut ps.pos[..dn], &mut self.xr[..dn], &mut self.side[..dn]);
        let (mass, inertia) = (&ps.mass, &ps.inertia);
        let items: Vec<_> = ps
            .force
            .chunks_mut(CHUNK)
            .zip(ps.torque.chunks_mut(CHUNK))
            .zip(ps.vel.chunks_mut(CHUNK))
            .zip(ps.omega.chunks_mut(CHUNK))
            .zip(ps.flags.chunks_mut(CHUNK))
            .zip(ps.quiet.chunks_mut(CHUNK))
            .zip(chunks_or_empty(pos, CHUNK, n))
            .zip(chunks_or_empty(xr, CHUNK, n))
            .zip(chunks_or_empty(side, CHUNK, n))
            .map(|((((((((fs, ts), vs), ws), fl), qs), xs), xrs), ss)| {
                (fs, ts, vs, ws, fl, qs, xs, xrs, ss, (0.0, false))
            })
            .collect();
        let parts: Vec<(f64, bool)> =
            run_two_ended(items, |ci, (fs, ts, vs, ws, fl, qs, xs, xrs, ss, out)| {
                let mut slept = 0.0;
                let mut moved = false;
                let lo = ci * CHUNK;
                let mut bc = body.partition_point(|c| (c.p as usize) < lo);
                // Each particle's force in a fixed order: body loads in contact order,
                // this chunk's window, the previous chunk's, then spills by chunk of
                // origin and in order of arrival. Summed into the force arrays in two
                // passes, so the spills need no sorting by particle.
                for k in 0..fs.len() {
                    let i = lo + k;
                    let mut f = [0.0; 3];
                    let mut t = [0.0; 3];
                    while bc < body.len() && body[bc].p as usize == i {
                        sub_assign(&mut f, body_out[bc].f_b);
                        add_assign(&mut t, body_out[bc].t_p);
                        bc += 1;
                    }
                    let own = acc[ci * WINDOW + k];
                    add_assign(&mut f, own[0]);
                    add_assign(&mut t, own[1]);
                    if ci > 0 {
                        let prev = acc[(ci - 1) * WINDOW + CHUNK + k];
                        add_assign(&mut f, prev[0]);
                        add_assign(&mut t, prev[1]);
                    }
                    fs[k] = f;
                    ts[k] = t;
                }
                for origin in spills {
                    for x in origin.to_chunk(ci) {
                        let k = x.0 as usize - lo;
                        add_assign(&mut fs[k], x.1);
                        add_assign(&mut ts[k], x.2);
                    }
                }
                for k in 0..fs.len() {
                    let i = lo + k;
                    let (mut f, mut t) = (fs[k], ts[k]);
                    if has_bonds {
                        for &(b, is_j) in
                            &bonds.row[bonds.row_start[i] as usize..bonds.row_start[i + 1] as usize]
                        {
                            let o = &bout[b as usize];
                            if is_j {
                                add_assign(&mut f, o.f_j);
                                add_assign(&mut t, o.t_j);
                            } else {
                                sub_assign(&mut f, o.f_j);
                                add_assign(&mut t, o.t_i);
                            }
                        }
                    }
                    let m = mass[i];
                    f = add(f, add(scale(g, m), ps.ext_force[i]));
                    if fl[k] & FIXED != 0 {
                        fs[k] = f;
                        ts[k] = t;
                        if fuse {
                            moved |= drift.one(
                                i,
                                None,
                                f,
                                t,
                                &mut vs[k],
                                &mut ws[k],
                                &mut xs[k],
                                &mut xrs[k],
                                &mut ss[k],
                            );
                        }
                        continue;
                    }
                    if sleep.is_some() && fl[k] & ASLEEP != 0 {
                        // At rest; its force lacks its sleeping neighbours' contacts.
                        fs[k] = f;
                        ts[k] = t;
                        let mut up = wake[i].swap(false, Relaxed);
                        if let Some(sl) = sleep.filter(|_| whole) {
                            // Unbalanced: it would reach the sleep speed within its steps.
                            let a = sl.speed / (sl.steps as f64 * dt);
                            let (fm, tm) = (m * a, ps.inertia[i] * a / ps.radius[i]);
                            up |= norm2(f) > fm * fm || norm2(t) > tm * tm;
                        }
                        if up {
                            fl[k] |= WAKE;
                        }
                        continue;
                    }
                    if c > 0.0 {
                        f = sub(f, scale(vs[k], c * m));
                        t = sub(t, scale(ws[k], c * ps.inertia[i]));
                    }
                    fs[k] = f;
                    ts[k] = t;
                    // The next step's first half-kick uses the same factors: one
                    // division each instead of two.
                    let kick = (half / m, half / inertia[i]);
                    vs[k] = add(vs[k], scale(f, kick.0));
                    ws[k] = add(ws[k], scale(t, kick.1));
                    if fuse {
                        moved |= drift.one(
                            i,
                            Some(kick),
                            f,
                            t,
                            &mut vs[k],
                            &mut ws[k],
                            &mut xs[k],
                            &mut xrs[k],
                            &mut ss[k],
                        );
                    }
                    if let Some(sl) = sleep.filter(|_| fl[k] & SLEEPY != 0) {
                        let v2 = sl.speed * sl.speed;
                        let r = ps.radius[i];
                        // Still, and balanced by the test that would wake it.
                        let a = sl.speed / (sl.steps as f64 * dt);
                        let (fm, tm) = (m * a, ps.inertia[i] * a / r);
                        if norm2(vs[k]) < v2
                            && norm2(ws[k]) * r * r < v2
                            && norm2(f) <= fm * fm
                            && norm2(t) <= tm * tm
                        {
                            qs[k] = qs[k].saturating_add(1);
                            if qs[k] >= sl.steps {
                                slept += 0.5 * (m * norm2(vs[k]) + ps.inertia[i] * norm2(ws[k]));
                                vs[k] = [0.0; 3];
                                ws[k] = [0.0; 3];
                                fl[k] |= ASLEEP;
                                qs[k] = 0;
                            }
                        } else {
                            qs[k] = 0;
                        }
                    }
                }
                *out = (slept, moved);
            })
            .into_iter()
            .map(|item| item.9)
            .collect();
        for b in &mut s.bodies.bodies {
            b.kick(st.gravity, half);
        }
        if fuse {
            // The list's rebuild rule reads this at the next step, as it reads the drift's.
            self.drifted = Some(parts.iter().any(|p| p.1) || !drift.listed);
            self.packed = true;
        }
        self.counters.gather += t0.elapsed();
        parts.into_iter().map(|p| p.0).sum()
    }

    /// Books the step's work and dissipation with the end-of-step velocities.
    fn ledger(&mut self, s: &mut Sets, st: &StepSettings) {
        let dt = st.dt;
        let ps = &*s.particles;
        let list = &s.contacts.list;
        let n = ps.len();
        let led = &self.pair_ledger;
        let touch = &self.touch;
        let c = st.global_damping;
        let g = st.gravity;
        let sleep = st.sleep.is_some();
        // (damping work, tangential work, rolling work, global damping, boundary work, external work)
        let parts: Vec<[f64; 6]> = run_two_ended(vec![[0.0; 6]; n.div_ceil(CHUNK)], |ci, acc| {
            for i in ci * CHUNK..((ci + 1) * CHUNK).min(n) {
                let (xi, vi, wi, ri) = (ps.pos[i], ps.vel[i], ps.omega[i], ps.radius[i]);
                let asleep_i = sleep && ps.flags[i] & ASLEEP != 0;
                for e in list.start[i] as usize..list.start[i + 1] as usize {
                    if touch[e] & TOUCH == 0 {
                        continue;
                    }
                    let j = list.j[e] as usize;
                    if asleep_i && ps.flags[j] & ASLEEP != 0 {
                        // Both at rest: no work (and `led` was not written).
                        continue;
                    }
                    let l = &led[e];
                    let d = sub(ps.pos[j], xi);
                    let dist = norm(d);
                    let nrm = scale(d, 1.0 / dist);
                    let rj = ps.radius[j];
                    let li = dist * ri / (ri + rj);
                    let lj = dist - li;
                    let vci = add(vi, cross(wi, scale(nrm, li)));
                    let vcj = add(ps.vel[j], cross(ps.omega[j], scale(nrm, -lj)));
                    let v = sub(vcj, vci);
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
        // Damped bonds' dashpots, as the contacts' (the bond's points move as its ends do).
        for (b, o) in s.bonds.bonds.iter().zip(&self.bond_out) {
            if !b.intact || b.damping == 0.0 {
                continue;
            }
            let (i, j) = (b.i as usize, b.j as usize);
            let d = sub(ps.pos[j], ps.pos[i]);
            let dist = norm(d);
            if dist == 0.0 {
                continue;
            }
            let nrm = scale(d, 1.0 / dist);
            let li = dist * ps.radius[i] / (ps.radius[i] + ps.radius[j]);
            let lj = dist - li;
            let vci = add(ps.vel[i], cross(ps.omega[i], scale(nrm, li)));
            let vcj = add(ps.vel[j], cross(ps.omega[j], scale(nrm, -lj)));
            let w = sub(ps.omega[j], ps.omega[i]);
            acc[0] += (dot(o.damp_f, sub(vcj, vci)) + dot(o.damp_m, w)) * dt;
        }
        let l = &mut *s.ledger;
        l.damping -= acc[0];
        l.work_tangential += acc[1];
        l.work_rolling += acc[2];
        l.global_damping += acc[3];
        l.work_bodies += acc[4];
        l.work_external += acc[5];
        let (ke, pe) = kinetic_potential(ps, s.bodies, g);
        l.kinetic = ke;
        l.potential = pe;
        l.settle_derived();
    }
}

/// One chunk's body contacts, their outputs and sums, in order.
type BodyPart = (Vec<BodyContact>, Vec<BodyOut>, Sums);

/// A pair-loop scratch per worker thread: the block is 30 kB, too big to build on every call.
struct Scratch {
    blk: Box<Block>,
    /// Touching entries of a chunk: entry within the chunk | row particle << 32.
    cand: Vec<u64>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch {
        blk: Block::new(),
        cand: Vec::new(),
    });
}

/// Particles near bodies per parallel work unit: few enough particles are near a wall that
/// the pair chunk would leave a thread idle.
const BODY_CHUNK: usize = 128;

/// Entry state bit: the pair touched at the last evaluation.
const TOUCH: u8 = 1;
/// Entry state bit: the pair's history may hold a finite, non-zero offset.
const OFFSET: u8 = 2;

/// Ends a pair's history when it parts (state `st`); a broken pair meets afresh next time,
/// and a bonded pair (infinite offset) keeps its mark.
#[inline]
fn separate(h: &mut HistMut, k: usize, st: u8) {
    let off = h.offset[k];
    if st & TOUCH != 0 || (off != 0.0 && off.is_finite()) {
        let offset = if off.is_infinite() { off } else { 0.0 };
        h.set(
            k,
            ContactHistory {
                offset,
                ..Default::default()
            },
        );
    }
}

/// How many touching pairs ahead the pair loop asks for a partner's motion and a pair's
/// history: the partner of a Morton-ordered row is often beyond the L2 cache, and perf shows
/// the loop stalling on it. Measured alone, the prefetch's gain was within this machine's
/// noise (a few percent); it changes no value.
const PREFETCH: usize = 8;

/// Asks the CPU to bring `x`'s cache line in; changes no value.
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that reads nothing and cannot fault.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
            (x as *const T).cast(),
        )
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// Pass 1 of the pair loop over one chunk's entries (partners `jl`, rows `own`): writes the
/// touching ones to `cand` (entry | row << 32) in entry order and returns their count;
/// ends the history of entries that parted.
fn touching(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
) -> usize {
    let len = jl.len();
    assert!(own.len() == len && touch.len() == len && hist.len() == len && cand.len() == len);
    #[allow(unused_mut)]
    let (mut cnt, mut done) = (0, 0);
    #[cfg(target_arch = "x86_64")]
    {
        // Four-wide row loads, not AVX-512 gathers where the CPU has them: on an AMD EPYC
        // with AVX-512 (2026-12-21) the bed benchmark ran 20-25% faster on these.
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2; every index read is a list entry's particle (the
            // list holds only particles of `xr`, checked per group), and `cand`, `touch`
            // and `hist` hold `len` entries, as asserted.
            (cnt, done) = unsafe { touching_avx2(xr, jl, own, touch, hist, cand) };
        }
    }
    touching_from(xr, jl, own, touch, hist, cand, done, cnt)
}

/// The scalar loop of [`touching`] from entry `from` on, `cnt` touching entries found
/// before it; returns the count.
#[allow(clippy::too_many_arguments)]
fn touching_from(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
    from: usize,
    mut cnt: usize,
) -> usize {
    for k in from..jl.len() {
        let (a, b) = (xr[own[k] as usize], xr[jl[k] as usize]);
        let reach = a[3] + b[3];
        let d2 = norm2([b[0] - a[0], b[1] - a[1], b[2] - a[2]]);
        // Coincident centres have no normal: treat as apart (bonded lattices can hold such
        // pairs; their bond carries them).
        let hit = (d2 < reach * reach) & (d2 != 0.0);
        cand[cnt] = k as u64 | ((own[k] as u64) << 32);
        cnt += hit as usize;
        if !hit & (touch[k] != 0) {
            separate(hist, k, touch[k]);
            touch[k] = 0;
        }
    }
    cnt
}

/// [`touching`] four entries at a time, for the whole groups of four, where the CPU has
/// AVX2: each side's packed
/// row (centre and radius) is one 256-bit load, four rows are transposed into columns, and
/// the touching entries are written with a branch-free count as the scalar loop does.
/// Returns the count and how many entries it did; the same comparisons on the same values
/// as the scalar loop (a subtraction, three products and two sums in its order).
///
/// # Safety
/// The CPU must have AVX2, and `own`, `touch`, `hist` and `cand` must hold `jl.len()`
/// entries.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn touching_avx2(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
) -> (usize, usize) {
    use super::contact::block::transpose4;
    use std::arch::x86_64::*;
    let len = jl.len() / 4 * 4;
    let n = xr.len();
    let mut cnt = 0;
    for g in (0..len).step_by(4) {
        let jj = [0, 1, 2, 3].map(|l| *jl.get_unchecked(g + l) as usize);
        let ii = [0, 1, 2, 3].map(|l| *own.get_unchecked(g + l) as usize);
        // A list names only its own particles; a stale one must not read past them.
        assert!(
            jj.iter().chain(&ii).all(|&p| p < n),
            "a list entry beyond the particles"
        );
        let a = transpose4(ii.map(|i| _mm256_loadu_pd(xr.as_ptr().add(i).cast())));
        let b = transpose4(jj.map(|j| _mm256_loadu_pd(xr.as_ptr().add(j).cast())));
        let dx = _mm256_sub_pd(b[0], a[0]);
        let dy = _mm256_sub_pd(b[1], a[1]);
        let dz = _mm256_sub_pd(b[2], a[2]);
        let reach = _mm256_add_pd(a[3], b[3]);
        let d2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        let hit = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_mul_pd(reach, reach)),
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(d2, _mm256_setzero_pd()),
        );
        let bits = _mm256_movemask_pd(hit) as u32;
        for (l, &i) in ii.iter().enumerate() {
            *cand.get_unchecked_mut(cnt) = (g + l) as u64 | ((i as u64) << 32);
            cnt += ((bits >> l) & 1) as usize;
        }
        // Entries that touched and touch no more: rare, so one branch for the four (a
        // branch per entry on the touch test is a coin toss for the predictor).
        let was = (0..4).fold(0u32, |m, l| {
            m | ((*touch.get_unchecked(g + l) != 0) as u32) << l
        });
        end_parted(hist, touch, g, was & !bits);
    }
    (cnt, len)
}

/// Ends the contacts of the entries from `g` whose bit is set in `parted` (they touched
/// and touch no more): their histories cleared, their touch flags reset.
#[inline(always)]
fn end_parted(hist: &mut HistMut, touch: &mut [u8], g: usize, mut parted: u32) {
    while parted != 0 {
        let k = g + parted.trailing_zeros() as usize;
        separate(hist, k, touch[k]);
        touch[k] = 0;
        parted &= parted - 1;
    }
}

/// Packs centres, radii and motion for the pair loop.
fn pack(ps: &ParticleSet, xr: &mut Vec<[f64; 4]>, side: &mut Vec<Side>) {
    let n = ps.len();
    xr.resize(n, [0.0; 4]);
    side.resize(n, Side::default());
    xr.par_chunks_mut(CHUNK)
        .zip(side.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(ci, (xs, ss))| {
            let lo = ci * CHUNK;
            for (k, (x, s)) in xs.iter_mut().zip(ss.iter_mut()).enumerate() {
                let i = lo + k;
                let p = ps.pos[i];
                *x = [p[0], p[1], p[2], ps.radius[i]];
                *s = Side {
                    v: ps.vel[i],
                    m: ps.mass[i],
                    w: ps.omega[i],
                    inertia: ps.inertia[i],
                };
            }
        });
}

/// Where a chunk's pair forces go: its window over itself and the next chunk, and spills.
type Accum<'a> = super::accum::Accum<'a, CHUNK, WINDOW>;

/// Computes a block of touching pairs and writes back their histories and forces.
#[allow(clippy::too_many_arguments)]
#[inline]
fn flush_block(
    blk: &mut Block,
    lanes: &[(usize, usize, usize)],
    hist: &mut HistMut,
    out: &mut Accum,
    led: &mut [PairLedger],
    keep_ledger: bool,
    dt: f64,
    sums: &mut Sums,
) {
    blk.compute(dt);
    // Bounded by the block, so the lane reads need no checks.
    let lanes = &lanes[..lanes.len().min(BLOCK)];
    for (l, &(k, i, j)) in lanes.iter().enumerate() {
        // The offset stays, and a constant-torque pair keeps no rolling history.
        hist.xi[k] = [blk.xi[0][l], blk.xi[1][l], blk.xi[2][l]];
        if blk.sd {
            hist.roll[k] = [blk.roll[0][l], blk.roll[1][l], blk.roll[2][l]];
        }
        let g = |a: &[[f64; BLOCK]; 3]| [a[0][l], a[1][l], a[2][l]];
        let f = g(&blk.f);
        out.add(i, scale(f, -1.0), g(&blk.ti));
        out.add(j, f, g(&blk.tj));
        if keep_ledger {
            led[k] = PairLedger {
                damp: g(&blk.damp),
                ts: g(&blk.ts),
                roll: g(&blk.ra),
            };
        }
        sums.u_n += blk.u_n[l];
        sums.u_t += blk.u_t[l];
        sums.u_r += blk.u_r[l];
    }
}

/// First half-kick and drift of every particle (fixed ones drift with their set velocity;
/// sleeping ones, at rest, stay). On the way, to save passes over the particles: wakes the
/// grains asked to wake (they move from the next force evaluation on), packs the new state
/// for the pair loop, and answers the list's skin test (has a particle moved half a skin
/// since the rebuild).
fn kick_drift(
    ps: &mut ParticleSet,
    dt: f64,
    sleep: bool,
    list: &NeighborList,
    xr: &mut Vec<[f64; 4]>,
    side: &mut Vec<Side>,
) -> bool {
    let n = ps.len();
    xr.resize(n, [0.0; 4]);
    side.resize(n, Side::default());
    // Sleeping off: the sleep bits mean nothing.
    let still = if sleep { FIXED | ASLEEP } else { FIXED };
    let ParticleSet {
        pos,
        vel,
        omega,
        force,
        torque,
        flags,
        quiet,
        mass,
        inertia,
        radius,
        ..
    } = ps;
    let (force, torque) = (&*force, &*torque);
    let drift = Drift::new(list, (mass, inertia, radius), dt, n);
    let items: Vec<_> = pos
        .chunks_mut(CHUNK)
        .zip(vel.chunks_mut(CHUNK))
        .zip(omega.chunks_mut(CHUNK))
        .zip(flags.chunks_mut(CHUNK))
        .zip(quiet.chunks_mut(CHUNK))
        .zip(xr.chunks_mut(CHUNK))
        .zip(side.chunks_mut(CHUNK))
        .map(|((((((xs, vs), ws), fl), qs), xrs), ss)| (xs, vs, ws, fl, qs, xrs, ss, false))
        .collect();
    let moved = run_two_ended(items, |ci, (xs, vs, ws, fl, qs, xrs, ss, out)| {
        let lo = ci * CHUNK;
        let mut moved = false;
        for k in 0..xs.len() {
            let i = lo + k;
            let kick = fl[k] & still == 0;
            if sleep && fl[k] & WAKE != 0 {
                // Its force was gathered without its sleeping neighbours: no half-kick
                // from it; the gather gives the first one from complete forces.
                fl[k] &= !(ASLEEP | WAKE);
                qs[k] = 0;
            }
            moved |= drift.one(
                i,
                kick.then(|| drift.factors(i)),
                force[i],
                torque[i],
                &mut vs[k],
                &mut ws[k],
                &mut xs[k],
                &mut xrs[k],
                &mut ss[k],
            );
        }
        *out = moved;
    })
    .into_iter()
    .any(|item| item.7);
    moved || !drift.listed
}

/// Mass, inertia and radius of every particle.
type Fields<'a> = (&'a [f64], &'a [f64], &'a [f64]);

/// `v` in chunks of `chunk`, or as many empty pieces as `n` items make chunks when `v` is
/// empty (a pass that leaves these arrays alone).
fn chunks_or_empty<T: Send>(v: &mut [T], chunk: usize, n: usize) -> Vec<&mut [T]> {
    if v.is_empty() {
        (0..n.div_ceil(chunk))
            .map(|_| <&mut [T]>::default())
            .collect()
    } else {
        v.chunks_mut(chunk).collect()
    }
}

/// The first half-kick and drift of one particle, and its packing for the pair loop.
struct Drift<'a> {
    /// Positions at the list's rebuild (empty when the list is not for these particles).
    x_ref: &'a [V3],
    /// The list is for these particles.
    listed: bool,
    /// (half a skin)^2, m2.
    lim: f64,
    half: f64,
    dt: f64,
    mass: &'a [f64],
    inertia: &'a [f64],
    radius: &'a [f64],
}

impl<'a> Drift<'a> {
    fn new(list: &'a NeighborList, (mass, inertia, radius): Fields<'a>, dt: f64, n: usize) -> Self {
        let listed = list.x_ref.len() == n && list.start.len() == n + 1;
        Self {
            x_ref: if listed { &list.x_ref } else { &[] },
            listed,
            lim: 0.25 * list.skin * list.skin,
            half: 0.5 * dt,
            dt,
            mass,
            inertia,
            radius,
        }
    }

    /// The half-kick's factors of particle `i`: half a step over its mass and its inertia.
    #[inline(always)]
    fn factors(&self, i: usize) -> (f64, f64) {
        (self.half / self.mass[i], self.half / self.inertia[i])
    }

    /// Kicks (given the [`Drift::factors`]: not fixed, not asleep) with force `f` and
    /// torque `t`, drifts, packs, and says whether the particle has moved half a skin since
    /// the rebuild.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn one(
        &self,
        i: usize,
        kick: Option<(f64, f64)>,
        f: V3,
        t: V3,
        v: &mut V3,
        w: &mut V3,
        x: &mut V3,
        xr: &mut [f64; 4],
        side: &mut Side,
    ) -> bool {
        if let Some((fm, fi)) = kick {
            *v = add(*v, scale(f, fm));
            *w = add(*w, scale(t, fi));
        }
        *x = add(*x, scale(*v, self.dt));
        let moved = self
            .x_ref
            .get(i)
            .is_some_and(|r| norm2(sub(*x, *r)) > self.lim);
        *xr = [x[0], x[1], x[2], self.radius[i]];
        *side = Side {
            v: *v,
            m: self.mass[i],
            w: *w,
            inertia: self.inertia[i],
        };
        moved
    }
}

/// True when a particle of radius `r` moving as `s` goes faster than `sqrt(v2)` at its
/// centre or at its rim.
#[inline]
fn faster(s: &Side, r: f64, v2: f64) -> bool {
    norm2(s.v) > v2 || norm2(s.w) * r * r > v2
}

/// The elastic energies (normal, tangential, rolling) a touching pair at rest holds, J:
/// the same springs the block kernel evaluates, read from the pair's history without
/// advancing it. Used for pairs of sleeping grains, whose contacts are not evaluated; a
/// pure function of state that does not change while both sleep.
fn frozen_energy(
    p: &super::material::PairParams,
    a: &[f64; 4],
    b: &[f64; 4],
    h: &ContactHistory,
) -> (f64, f64, f64) {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let delta = a[3] + b[3] - norm2(d).sqrt();
    if delta <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let r_eff = a[3] * b[3] / (a[3] + b[3]);
    let sqrt_rd = (r_eff * delta).sqrt();
    let u_n = 8.0 / 15.0 * p.e_star * sqrt_rd * delta * delta;
    let s_t = 8.0 * p.g_star * sqrt_rd;
    let u_t = 0.5 * s_t * norm2(h.xi);
    let u_r = if p.rolling == super::material::RollingModel::SpringDashpot {
        let mu_r = p.mu_r * p.rolling_arm;
        let f_el = 4.0 / 3.0 * p.e_star * sqrt_rd * delta;
        let k_r = 2.25 * (f_el / delta) * mu_r * mu_r * r_eff * r_eff;
        if k_r > 0.0 {
            0.5 * norm2(h.roll) / k_r
        } else {
            0.0
        }
    } else {
        0.0
    };
    (u_n, u_t, u_r)
}

/// Kinetic and gravitational potential energy of free particles and dynamic bodies.
fn kinetic_potential(ps: &ParticleSet, bodies: &BodySet, g: V3) -> (f64, f64) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::contact::Histories;

    /// The vectorised distance test (AVX2, where the CPU has it) finds the
    /// same touching entries in the same order, and ends the same parted histories, as the
    /// scalar loop does, on entries that touch, part, coincide and stand apart, with a
    /// partial last group.
    #[test]
    fn vectorised_touching_equals_the_scalar_loop() {
        let mut next = crate::engine::test_rng::uniform(0x2545_f491_4f6c_dd1d);
        let n = 61;
        let mut xr: Vec<[f64; 4]> = (0..n)
            .map(|_| {
                [
                    next() * 0.01,
                    next() * 0.01,
                    next() * 0.01,
                    0.001 + 0.002 * next(),
                ]
            })
            .collect();
        // Two coincident centres: apart by the rule, however large the radii.
        xr[7] = xr[3];
        let ne = 4 * 53 + 3;
        let own: Vec<u32> = (0..ne).map(|k| (k * n / ne) as u32).collect();
        let jl: Vec<u32> = (0..ne)
            .map(|k| {
                if k == 40 {
                    7
                } else {
                    ((k * 29 + 11) % n) as u32
                }
            })
            .collect();
        let own = {
            let mut o = own;
            o[40] = 3;
            o
        };
        let touch0: Vec<u8> = (0..ne)
            .map(|k| [0, TOUCH, OFFSET, TOUCH | OFFSET][k % 4])
            .collect();
        let mut runs = Vec::new();
        for fast in [true, false] {
            let mut hs = Histories::new(ne);
            for e in 0..ne {
                let off = [0.0, 1e-6, f64::INFINITY][e % 3];
                hs.set(
                    e,
                    ContactHistory {
                        xi: [1.0, 2.0, e as f64],
                        roll: [3.0, 4.0, 5.0],
                        offset: off,
                    },
                );
            }
            let mut touch = touch0.clone();
            let mut cand = vec![0u64; ne];
            let cnt = {
                let mut hist = hs.split_at_ends(&[ne]).pop().unwrap();
                if fast {
                    touching(&xr, &jl, &own, &mut touch, &mut hist, &mut cand)
                } else {
                    touching_from(&xr, &jl, &own, &mut touch, &mut hist, &mut cand, 0, 0)
                }
            };
            let hist: Vec<String> = (0..ne).map(|e| format!("{:?}", hs.get(e))).collect();
            runs.push((cand[..cnt].to_vec(), touch, hist));
        }
        let (fast, slow) = (&runs[0], &runs[1]);
        assert!(
            slow.0.len() > ne / 10 && slow.0.len() < ne * 9 / 10,
            "the scene mixes touching and apart entries: {} of {ne} touch",
            slow.0.len()
        );
        assert!(
            !slow.0.iter().any(|&c| c & 0xffff_ffff == 40),
            "coincident centres touch"
        );
        assert_eq!(fast.0, slow.0, "touching entries");
        assert_eq!(fast.1, slow.1, "touch states");
        assert_eq!(fast.2, slow.2, "histories");
    }
}
