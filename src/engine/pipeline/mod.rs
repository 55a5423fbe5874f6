//! One DEM step as a short list of named stages, each in its own module and timed:
//!
//! 1. kick and drift ([`integrate`]): the first half-kick and the drift, packing the
//!    particles for the pair loop;
//! 2. neighbours ([`rebuild`]): the spatial sort and the list rebuild, when a particle or a
//!    body has moved far enough;
//! 3. the force pass, three stages side by side on the thread pool, each writing its own
//!    scratch: pairs ([`pairs`]), bodies ([`bodies`]) and bonds ([`bonds`]);
//! 4. gather and kick ([`gather`]): each particle's force summed in a fixed order, the
//!    second half-kick, sleeping and waking;
//! 5. ledger ([`energy`]): the step's work and dissipation.
//!
//! The settings a step runs under are in [`settings`], the contact state kept between
//! steps in [`contact_set`], the stage timings in [`counters`].
//!
//! The stages that touch particles (kick-drift, pairs, gather) work chunk by chunk over
//! fixed index ranges of [`CHUNK`] particles, in the two-ended schedule of
//! `engine::schedule`; every chunk's partial results are reduced in chunk order, and forces
//! are computed per pair and then gathered per particle in a fixed order, so the bits do
//! not depend on the number of threads.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use super::accum::Spills;
use super::body::BodySet;
use super::bond::{BondOutput, BondSet};
use super::contact::block::Side;
use super::ledger::EnergyLedger;
use super::material::MaterialTable;
use super::neighbor::NeighborList;
use super::particles::ParticleSet;
use super::vec3::V3;

mod bodies;
mod bonds;
mod contact_set;
mod counters;
mod energy;
mod gather;
mod integrate;
mod pairs;
mod rebuild;
mod settings;
mod two_rate;

pub use contact_set::{BodyContact, ContactSet};
pub use counters::{Counters, Shares};
pub use settings::{Sleep, StepSettings};
pub use two_rate::{TwoRate, MAX_PERIOD};

use bodies::{apply_loads, BodyOut, BodyPass};
use bonds::{bond_pass, release_broken};
use energy::kinetic_potential;
use integrate::{kick_drift, pack};
use pairs::{PairChunk, PairLedger, PairPass, OFFSET, TOUCH};
use two_rate::SlowPass;

/// Particles per parallel work unit. Fixed, so results do not depend on the thread count.
const CHUNK: usize = 512;
/// A chunk accumulates pair forces for its own particles and the next chunk's.
const WINDOW: usize = 2 * CHUNK;

/// What the caller does after a [`Pipeline::step`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Then {
    /// Steps again at once, changing nothing in between: this step's second half-kick and
    /// the next step's first half-kick and drift may be made in one pass over the particles.
    StepAgain,
    /// Steers before the next step: reads forces, positions and velocities and sets bodies'
    /// poses and particles' velocities (the coupling does, between the sub-steps of a
    /// communication step), but reads no stored energy of the ledger, so those (a function
    /// of the state alone) are not made.
    Steer,
    /// Looks at or changes anything (or stops) before any further step.
    Stop,
}

/// Whether a force pass evaluates the contacts between two sleeping grains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SleepingPairs {
    /// They hold what they held (a settled bed does); their grains' forces lack them.
    Held,
    /// Evaluated too, so each sleeping grain's whole force is known.
    Evaluated,
}

/// How far the gather takes each particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Finish {
    /// The second half-kick of this step.
    Kick,
    /// The second half-kick, then the next step's first half-kick and drift.
    KickDrift,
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
    /// Elastic energies (normal, tangential, rolling) of the slow contacts, counted apart
    /// from `u_n`, `u_t` and `u_r` (see [`two_rate`]).
    slow_u: [f64; 3],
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
        for k in 0..3 {
            self.slow_u[k] += o.slow_u[k];
        }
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
    /// Two-rate stepping's state.
    pub rate: &'a mut TwoRate,
}

impl Pipeline {
    /// Evaluates forces at the current state without advancing any history, and starts the
    /// ledger. Called once before the first step so the first kick has the right forces.
    pub fn prime(&mut self, s: &mut Sets, st: &StepSettings) {
        if s.contacts.needs_rebuild(s.particles, s.bodies) {
            self.rebuild(s);
        }
        let sums = self.evaluate(s, st);
        let l = &mut *s.ledger;
        l.u_tangential0 = sums.u_t + sums.slow_u[1];
        l.u_rolling0 = sums.u_r + sums.slow_u[2];
        let (ke, pe) = kinetic_potential(s.particles, s.bodies, st.gravity);
        l.kinetic = ke;
        l.potential = pe;
        l.initial = l.mechanical();
    }

    /// Evaluates forces at the current state without advancing any history or moving
    /// anything, the slow contacts included, and sets the ledger's elastic energies from
    /// them: what [`Pipeline::prime`] does first, and what a change of the two-rate period
    /// needs (the forces at hand were weighted for the old one).
    pub fn refresh(&mut self, s: &mut Sets, st: &StepSettings) {
        if s.contacts.needs_rebuild(s.particles, s.bodies) {
            self.rebuild(s);
        }
        self.evaluate(s, st);
    }

    /// [`Pipeline::refresh`]'s force pass, after any rebuild.
    fn evaluate(&mut self, s: &mut Sets, st: &StepSettings) -> Sums {
        let slow = self.slow_pass(s, true);
        let sums = self.forces(s, st, 0.0, SleepingPairs::Evaluated, slow, true);
        self.gather(s, st, 0.0, SleepingPairs::Evaluated, Finish::Kick);
        s.rate.since = 0;
        self.book_elastic(s, &sums, slow);
        sums
    }

    /// The slow contacts' treatment this step (`None`: single rate), `eval`: whether they
    /// are evaluated.
    fn slow_pass(&self, s: &Sets, eval: bool) -> Option<SlowPass> {
        s.rate.active().then(|| SlowPass {
            slow_from: two_rate::slow_from(&s.particles.flags),
            eval: eval.then_some(s.rate.period as f64),
        })
    }

    /// The ledger's elastic energies after a force pass: the slow contacts' as evaluated,
    /// or as last evaluated.
    fn book_elastic(&self, s: &mut Sets, sums: &Sums, slow: Option<SlowPass>) {
        if slow.is_some_and(|p| !p.skip()) {
            s.rate.held = sums.slow_u;
            s.rate.slow_steps += 1;
        }
        let h = if slow.is_some() {
            s.rate.held
        } else {
            [0.0; 3]
        };
        let l = &mut *s.ledger;
        l.elastic_normal = sums.u_n + h[0];
        l.elastic_tangential = sums.u_t + h[1];
        l.elastic_rolling = sums.u_r + h[2];
        l.elastic_bond = sums.u_b;
    }

    /// Advances the sets by one step of `st.dt`; `index` counts the steps taken before it
    /// (it picks the steps on which sleeping grains are checked, see [`Sleep`]).
    ///
    /// With [`Then::StepAgain`], the second half-kick of this step and the first half-kick
    /// and drift of the next are made in one pass over the particles, where nothing watches
    /// the state between them: no ledger, no sleeping, no bond broken this step. The
    /// arithmetic is the same, so are the bits; one pass over the particles' arrays is
    /// saved.
    pub fn step(&mut self, s: &mut Sets, st: &StepSettings, index: u64, then: Then) {
        let dt = st.dt;
        let t0 = Instant::now();
        let moved = match self.drifted.take() {
            Some(moved) => moved,
            None => kick_drift(
                s.particles,
                dt,
                st.sleep,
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
        let sleeping = if st
            .sleep
            .is_some_and(|sl| index.is_multiple_of(sl.steps as u64))
        {
            SleepingPairs::Evaluated
        } else {
            SleepingPairs::Held
        };
        let slow_now = s.rate.advance();
        let slow = self.slow_pass(s, slow_now);
        let sums = self.forces(s, st, dt, sleeping, slow, then == Then::Stop);
        let fuse = then == Then::StepAgain
            && !st.ledger
            && st.sleep.is_none()
            && sums.broke == 0
            && dt > 0.0;
        let finish = if fuse {
            Finish::KickDrift
        } else {
            Finish::Kick
        };
        let slept = self.gather(s, st, dt, sleeping, finish);
        let t2 = Instant::now();
        self.book_elastic(s, &sums, slow);
        let l = &mut *s.ledger;
        l.sleep += slept;
        l.bond_breakage += sums.released;
        if sums.broke > 0 {
            s.bonds.broken += sums.broke;
            release_broken(
                s.particles,
                s.bonds,
                &self.bond_out,
                &mut s.contacts.list,
                &mut self.touch,
            );
        }
        if st.ledger {
            self.ledger(s, st, slow, then);
        }
        self.counters.ledger += t2.elapsed();
        self.counters.steps += 1;
    }

    /// Sizes the force pass's scratch for the list and the bonds, makes the list's row
    /// owners again if the list changed, and packs the particles if the drift did not;
    /// returns where each chunk's list entries end.
    fn prepare_forces(
        &mut self,
        ps: &ParticleSet,
        list: &NeighborList,
        sleep: Option<Sleep>,
        nb: usize,
    ) -> Vec<usize> {
        let n = ps.len();
        let nchunks = n.div_ceil(CHUNK);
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
        self.spills.truncate(nchunks);
        self.spills.resize_with(nchunks, Spills::default);
        if !std::mem::take(&mut self.packed) {
            pack(ps, &mut self.xr, &mut self.side);
        }
        if sleep.is_some() && self.wake.len() != n {
            self.wake.clear();
            self.wake.resize_with(n, || AtomicBool::new(false));
        }
        self.bond_out.resize(nb, BondOutput::default());
        (0..nchunks)
            .map(|c| list.start[((c + 1) * CHUNK).min(n)] as usize)
            .collect()
    }

    /// The force pass: the pair, body and bond stages side by side, each writing its own
    /// scratch; advances histories by `dt`. With [`SleepingPairs::Evaluated`], pairs of
    /// sleeping grains too. `energies`: whether the bonds' elastic energy is wanted (the
    /// ledger's `elastic_bond` holds it after a step made with it).
    fn forces(
        &mut self,
        s: &mut Sets,
        st: &StepSettings,
        dt: f64,
        sleeping: SleepingPairs,
        slow: Option<SlowPass>,
        energies: bool,
    ) -> Sums {
        let t0 = Instant::now();
        let nb = s.bonds.bonds.len();
        let ends = self.prepare_forces(s.particles, &s.contacts.list, st.sleep, nb);
        let ps = &*s.particles;
        let list = &mut s.contacts.list;
        let sleep = st.sleep;
        let wake2 = sleep.map_or(f64::INFINITY, |sl| sl.wake_speed * sl.wake_speed);
        let pairs = PairPass {
            ps,
            mats: s.materials,
            start: &list.start,
            jlist: &list.j,
            owner: &self.owner,
            xr: &self.xr,
            side: &self.side,
            wake: &self.wake,
            sleep,
            wake2,
            keep_ledger: st.ledger,
            dt,
            sleeping,
            slow,
            n: ps.len(),
        };
        let pair_chunks: Vec<PairChunk> = list
            .hist
            .split_at_ends(&ends)
            .into_iter()
            .zip(self.acc.chunks_mut(WINDOW))
            .zip(split_at_ends(&mut self.pair_ledger, &ends))
            .zip(split_at_ends(&mut self.touch, &ends))
            .zip(self.spills.iter_mut())
            .map(|((((hist, acc), led), touch), spill)| PairChunk {
                hist,
                acc,
                led,
                touch,
                spill,
                sums: Sums::default(),
            })
            .collect();
        // Particle-body contacts, only for particles that have a body within a skin. They
        // run beside the pairs, so a thread that finishes its pair chunks takes them up
        // (alone, as a stage of their own, they were too short to wake the other thread).
        let bodies = BodyPass {
            ps,
            mats: s.materials,
            xr: &self.xr,
            side: &self.side,
            wake: &self.wake,
            sleep,
            wake2,
            dt,
            bodies: s.bodies,
            old: &s.contacts.body,
            cand_particles: &s.contacts.cand_particles,
            cand: &s.contacts.cand,
            cand_start: &s.contacts.cand_start,
            slow,
        };
        let (body_next, body_out) = (&mut self.body_next, &mut self.body_out);
        let (bonds, bond_out) = (&mut s.bonds.bonds, &mut self.bond_out);
        let pair_pass = || pairs.run(pair_chunks);
        let body_pass = || bodies.run(body_next, body_out);
        let bond_pass = || bond_pass(ps, bonds, bond_out, dt, energies);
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
        apply_loads(s.bodies, loads, dt);
        self.counters.bodies += body_time + t1.elapsed();
        contact_sums.add(bond_sums).add(body_sums)
    }
}
