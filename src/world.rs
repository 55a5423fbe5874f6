//! One simulation: the engine's sets, the clock and a thread pool; `step`, save and restore.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::engine::body::BodySet;
use crate::engine::bond::BondSet;
use crate::engine::ledger::EnergyLedger;
use crate::engine::material::MaterialTable;
use crate::engine::neighbor::NeighborList;
use crate::engine::particles::{ParticleSet, FIXED, SLOW};
use crate::engine::pipeline::{
    ContactSet, Counters, Pipeline, Sets, Sleep, StepSettings, Then, TwoRate, MAX_PERIOD,
};
use crate::engine::timestep::{StepLimits, DEFAULT_SAFETY};
use crate::engine::vec3::V3;
use crate::engine::EngineError;

/// Magic and version that open every saved world.
const SNAPSHOT_MAGIC: &[u8; 8] = b"TDWORLD\0";
/// The snapshot layout's version (a settled-bed file's key names it: a bed saved in another
/// layout is settled again, not read).
pub const SNAPSHOT_VERSION: u32 = 5;

/// Settings a world is built with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldSettings {
    /// Gravity, m/s2 (lunar by default).
    pub gravity: V3,
    /// Time step override, s; `None` picks `safety` times the stability limit.
    pub dt: Option<f64>,
    /// Safety factor on the stability limit.
    pub safety: f64,
    /// Largest impact speed the Hertz limit must resolve, m/s.
    pub max_impact_speed: f64,
    /// Verlet skin, m; `None` uses 0.4 of the smallest radius... see [`World::new`].
    pub skin: Option<f64>,
    /// Background viscous damping rate, 1/s (quasi-static tests).
    pub global_damping: f64,
    /// Keep the energy ledger.
    pub ledger: bool,
    /// Put still grains to sleep ([`crate::engine::particles::SLEEPY`] ones); `None`: never.
    pub sleep: Option<Sleep>,
}

impl Default for WorldSettings {
    fn default() -> Self {
        Self {
            gravity: [0.0, 0.0, -1.62],
            dt: None,
            safety: DEFAULT_SAFETY,
            max_impact_speed: 10.0,
            skin: None,
            global_damping: 0.0,
            ledger: true,
            sleep: None,
        }
    }
}

/// A global viscous damping (1/s) must be finite and not negative.
fn check_damping(c: f64) -> Result<(), EngineError> {
    if c.is_finite() && c >= 0.0 {
        Ok(())
    } else {
        Err(EngineError::InvalidParameter(format!(
            "global_damping must be finite and >= 0 (1/s), got {c}"
        )))
    }
}

/// The fraction of the loose grains' stability limit that two-rate stepping's automatic
/// slow step keeps within. Not the world's safety factor (0.2): on cobweb-lander's whole
/// landing a slow step at 0.16 of the limit moved the sinkage by +8% and left a ledger
/// residual of 1.2 J, at 0.08 +5% and 0.22 J, and at 0.043 +1.2% and 0.012 J (single rate:
/// -0.023 J), so the automatic step is the last (docs/src/measured.md, "Two-rate stepping").
pub const SLOW_SAFETY: f64 = 0.05;

/// The saved part of a world: everything that determines its future.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct State {
    settings: WorldSettings,
    materials: MaterialTable,
    particles: ParticleSet,
    bonds: BondSet,
    bodies: BodySet,
    contacts: ContactSet,
    ledger: EnergyLedger,
    dt: f64,
    time: f64,
    steps: u64,
    primed: bool,
    /// Two-rate stepping (period 1: off).
    rate: TwoRate,
}

impl State {
    /// The sets a pipeline pass works on.
    fn sets(&mut self) -> Sets<'_> {
        Sets {
            particles: &mut self.particles,
            bonds: &mut self.bonds,
            bodies: &mut self.bodies,
            contacts: &mut self.contacts,
            materials: &self.materials,
            ledger: &mut self.ledger,
            rate: &mut self.rate,
        }
    }
}

/// The slow contacts' limits of a world's sets, for the particles marked in `slow`.
fn slow_limits_of(
    ps: &ParticleSet,
    slow: &[bool],
    mats: &MaterialTable,
    bodies: &BodySet,
    v_max: f64,
) -> Option<StepLimits> {
    let mut body_mats: Vec<u16> = bodies.bodies.iter().map(|b| b.material).collect();
    body_mats.sort_unstable();
    body_mats.dedup();
    StepLimits::compute_slow(ps, slow, mats, &body_mats, v_max)
}

/// The particles marked [`SLOW`].
fn marked_slow(ps: &ParticleSet) -> Vec<bool> {
    ps.flags.iter().map(|&f| f & SLOW != 0).collect()
}

/// A simulation. Build it from sets, then call [`World::step`].
pub struct World {
    st: State,
    pipeline: Pipeline,
    pool: Option<Arc<rayon::ThreadPool>>,
    warning: Option<String>,
    limits: StepLimits,
    /// The slow contacts' limits (two-rate stepping), if the world has loose grains.
    slow_limits: Option<StepLimits>,
}

impl World {
    /// Builds a world and chooses its time step. The skin defaults to 0.5 of the smallest
    /// particle radius.
    pub fn new(
        materials: MaterialTable,
        particles: ParticleSet,
        bonds: BondSet,
        bodies: BodySet,
        settings: WorldSettings,
    ) -> Result<Self, EngineError> {
        particles.validate()?;
        if particles
            .material
            .iter()
            .any(|&m| m as usize >= materials.len())
            || bodies
                .bodies
                .iter()
                .any(|b| b.material as usize >= materials.len())
        {
            return Err(EngineError::InvalidParameter(
                "a particle or body names an unknown material".into(),
            ));
        }
        if !crate::engine::vec3::finite(settings.gravity) {
            return Err(EngineError::NonFinite("gravity".into()));
        }
        check_damping(settings.global_damping)?;
        if let Some(sl) = &settings.sleep {
            sl.validate()?;
        }
        let limits = StepLimits::compute(&particles, &materials, &bonds, settings.max_impact_speed);
        let (dt, warning) = limits.choose(settings.safety, settings.dt)?;
        if let Some(w) = &warning {
            log::warn!("{w}");
        }
        let rmin = particles
            .radius
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let skin = settings
            .skin
            .unwrap_or(if rmin.is_finite() { 0.5 * rmin } else { 1e-3 });
        if !(skin.is_finite() && skin > 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "skin must be positive, got {skin}"
            )));
        }
        let mut particles = particles;
        if settings.sleep.is_none() {
            // Sleeping off: no grain is held at rest by a mark from an earlier world.
            use crate::engine::particles::{ASLEEP, WAKE};
            for f in &mut particles.flags {
                *f &= !(ASLEEP | WAKE);
            }
        }
        let mut bonds = bonds;
        bonds.rebuild_rows(particles.len());
        let mut bodies = bodies;
        for b in &mut bodies.bodies {
            b.refresh_frame();
        }
        let contacts = ContactSet {
            list: NeighborList::new(skin),
            stale: true,
            ..Default::default()
        };
        // Two-rate stepping starts off: no grain is slow by a mark from an earlier world.
        for f in &mut particles.flags {
            *f &= !SLOW;
        }
        let slow_limits = None;
        Ok(Self {
            st: State {
                settings,
                materials,
                particles,
                bonds,
                bodies,
                contacts,
                ledger: EnergyLedger::default(),
                dt,
                time: 0.0,
                steps: 0,
                primed: false,
                rate: TwoRate::default(),
            },
            slow_limits,
            pipeline: Pipeline::default(),
            pool: None,
            warning,
            limits,
        })
    }

    /// Runs the world's parallel loops on `pool` (the caller owns it; one per FMU instance).
    pub fn set_pool(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.pool = pool;
    }

    /// A pool of `threads` workers (0: all cores).
    pub fn make_pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, EngineError> {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("touchdown-{i}"))
            .build()
            .map(Arc::new)
            .map_err(|e| EngineError::InvalidParameter(format!("thread pool: {e}")))
    }

    fn settings(&self) -> StepSettings {
        StepSettings {
            dt: self.st.dt,
            gravity: self.st.settings.gravity,
            global_damping: self.st.settings.global_damping,
            ledger: self.st.settings.ledger,
            sleep: self.st.settings.sleep,
        }
    }

    /// The world's thread pool, to run a caller's loop of steps in it with [`World::in_pool`].
    pub fn pool(&self) -> Option<Arc<rayon::ThreadPool>> {
        self.pool.clone()
    }

    /// Runs `f` on `pool` (or here, without one). A loop of single steps made inside it
    /// enters the pool once instead of at every step: each entry from outside hands the
    /// work to a worker thread and waits for it to come back.
    pub fn in_pool<R: Send>(
        pool: &Option<Arc<rayon::ThreadPool>>,
        f: impl FnOnce() -> R + Send,
    ) -> R {
        Self::with_pool(pool, f)
    }

    fn with_pool<R: Send>(
        pool: &Option<Arc<rayon::ThreadPool>>,
        f: impl FnOnce() -> R + Send,
    ) -> R {
        match pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// Advances `n` steps.
    pub fn step_n(&mut self, n: u64) {
        self.advance(n, Then::Stop);
    }

    /// Advances one step.
    pub fn step(&mut self) {
        self.step_n(1);
    }

    /// Advances one step after which the caller reads forces and the state and may set
    /// bodies and velocities, but reads no stored energy of the ledger (kinetic, potential,
    /// elastic) before the next step: those are not made. Every other figure, and the next
    /// step, are what [`World::step`] gives, to the bit.
    pub fn step_steered(&mut self) {
        self.advance(1, Then::Steer);
    }

    /// Advances `n` steps, the last followed by `last`.
    fn advance(&mut self, n: u64, last: Then) {
        let settings = self.settings();
        let pool = self.pool.clone();
        let st = &mut self.st;
        let pipeline = &mut self.pipeline;
        Self::with_pool(&pool, move || {
            if !st.primed {
                pipeline.prime(&mut st.sets(), &settings);
                st.primed = true;
            }
            let first = st.steps;
            let mut sets = st.sets();
            for k in 0..n {
                let then = if k + 1 < n { Then::StepAgain } else { last };
                pipeline.step(&mut sets, &settings, first + k, then);
            }
            st.steps += n;
            // Added step by step, as the clock always was: the same bits.
            for _ in 0..n {
                st.time += settings.dt;
            }
        });
    }

    /// Evaluates the forces and starts the ledger without stepping (the first step does it
    /// otherwise). Only the first call does anything: later changes made from outside are
    /// seen by the next step's force evaluation.
    pub fn prime(&mut self) {
        self.step_n(0);
    }

    /// Keeps the particles whose `keep` flag is set and drops the rest, with their bonds.
    /// Contact history and the ledger start afresh: this is a setup operation (trimming a
    /// bed), not something to do mid-run.
    pub fn retain_particles(&mut self, keep: &[bool]) -> Result<(), EngineError> {
        let st = &mut self.st;
        if keep.len() != st.particles.len() {
            return Err(EngineError::InvalidParameter(format!(
                "retain_particles: {} flags for {} particles",
                keep.len(),
                st.particles.len()
            )));
        }
        let mut new_of_old = vec![u32::MAX; keep.len()];
        let perm: Vec<u32> = (0..keep.len() as u32)
            .filter(|&i| keep[i as usize])
            .collect();
        for (new, &old) in perm.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        st.particles.permute(&perm);
        st.bonds
            .bonds
            .retain(|b| keep[b.i as usize] && keep[b.j as usize]);
        st.bonds.remap(&new_of_old);
        let skin = st.contacts.list.skin;
        st.contacts = ContactSet {
            list: NeighborList::new(skin),
            stale: true,
            ..Default::default()
        };
        st.ledger = EnergyLedger::default();
        st.primed = false;
        Ok(())
    }

    /// Adds materials, particles (their material ids counted from the first added
    /// material), the bonds among them (indices into `particles`) and bodies to a world,
    /// keeping what it holds as it is, contact histories included: a settled bed stays
    /// settled when a buffer is put above it. The time step is chosen again for what the
    /// world now holds and the ledger restarts. Returns the index of the first added
    /// particle and the ids of the added bodies.
    pub fn extend(
        &mut self,
        materials: &[crate::engine::material::Material],
        particles: &ParticleSet,
        bonds: &BondSet,
        bodies: Vec<crate::engine::body::Body>,
    ) -> Result<(usize, Vec<usize>), EngineError> {
        particles.validate()?;
        let st = &mut self.st;
        let mat0 = st.materials.len();
        if particles
            .material
            .iter()
            .any(|&m| m as usize >= materials.len())
            || bodies
                .iter()
                .any(|b| b.material as usize >= mat0 + materials.len())
        {
            return Err(EngineError::InvalidParameter(
                "extend: a particle or body names an unknown material".into(),
            ));
        }
        let mut mats = st.materials.clone();
        for m in materials {
            mats.add(m.clone())?;
        }
        let off = st.particles.len();
        let mut ps = st.particles.clone();
        for k in 0..particles.len() {
            let i = ps.add(
                particles.pos[k],
                particles.vel[k],
                particles.radius[k],
                1.0,
                particles.material[k] + mat0 as u16,
            )?;
            ps.mass[i] = particles.mass[k];
            ps.inertia[i] = particles.inertia[k];
            ps.omega[i] = particles.omega[k];
            ps.flags[i] = particles.flags[k];
            ps.quiet[i] = particles.quiet[k];
            ps.ext_force[i] = particles.ext_force[k];
        }
        let mut bs = st.bonds.clone();
        for b in &bonds.bonds {
            if b.i as usize >= particles.len() || b.j as usize >= particles.len() {
                return Err(EngineError::InvalidParameter(format!(
                    "extend: bond between particles {} and {} of {}",
                    b.i,
                    b.j,
                    particles.len()
                )));
            }
            let mut b = *b;
            b.i += off as u32;
            b.j += off as u32;
            bs.bonds.push(b);
        }
        let limits = StepLimits::compute(&ps, &mats, &bs, st.settings.max_impact_speed);
        let (dt, warning) = limits.choose(st.settings.safety, st.settings.dt)?;
        if let Some(w) = &warning {
            log::warn!("{w}");
        }
        bs.rebuild_rows(ps.len());
        let mut ids = Vec::with_capacity(bodies.len());
        for mut b in bodies {
            b.refresh_frame();
            ids.push(st.bodies.add(b)?);
        }
        st.materials = mats;
        st.particles = ps;
        st.bonds = bs;
        st.dt = dt;
        st.contacts.stale = true;
        st.ledger = EnergyLedger::default();
        st.primed = false;
        self.limits = limits;
        self.warning = warning;
        Ok((off, ids))
    }

    /// Changes gravity (m/s2), e.g. to tilt it for a sloped terrain; the ledger restarts
    /// because potential energy is measured against gravity.
    pub fn set_gravity(&mut self, g: V3) -> Result<(), EngineError> {
        if !crate::engine::vec3::finite(g) {
            return Err(EngineError::NonFinite("gravity".into()));
        }
        self.st.settings.gravity = g;
        self.st.ledger = EnergyLedger::default();
        self.st.primed = false;
        Ok(())
    }

    /// Changes the global viscous damping (1/s) and whether the ledger is kept, e.g. to end
    /// a damped settling in place, contact histories kept; the ledger restarts.
    pub fn set_damping(&mut self, global_damping: f64, ledger: bool) -> Result<(), EngineError> {
        check_damping(global_damping)?;
        self.st.settings.global_damping = global_damping;
        self.st.settings.ledger = ledger;
        self.st.ledger = EnergyLedger::default();
        self.st.primed = false;
        Ok(())
    }

    /// Turns sleeping on (with these settings) or off. Off wakes every sleeping grain, which
    /// then moves again from rest.
    pub fn set_sleep(&mut self, sleep: Option<Sleep>) -> Result<(), EngineError> {
        if let Some(sl) = &sleep {
            sl.validate()?;
            if self.st.rate.active() {
                return Err(EngineError::InvalidParameter(
                    "sleeping grains and two-rate stepping cannot run together: turn two-rate stepping off"
                        .into(),
                ));
            }
        }
        if sleep.is_none() {
            let ps = &mut self.st.particles;
            for (f, q) in ps.flags.iter_mut().zip(ps.quiet.iter_mut()) {
                *f &= !(crate::engine::particles::ASLEEP | crate::engine::particles::WAKE);
                *q = 0;
            }
        }
        self.st.settings.sleep = sleep;
        Ok(())
    }

    /// Sleeping on for the loose grains (particles neither fixed nor held by an intact
    /// bond now: a bed, and any debris a buffer has shed so far; grains freed later stay
    /// awake), with these settings; `None` turns it off and wakes every grain.
    pub fn sleep_loose_grains(&mut self, sleep: Option<Sleep>) -> Result<(), EngineError> {
        use crate::engine::particles::{ASLEEP, FIXED, SLEEPY, WAKE};
        self.set_sleep(sleep)?;
        let ps = &mut self.st.particles;
        let mut bonded = vec![false; ps.len()];
        for b in self.st.bonds.bonds.iter().filter(|b| b.intact) {
            bonded[b.i as usize] = true;
            bonded[b.j as usize] = true;
        }
        for (i, &held) in bonded.iter().enumerate() {
            if sleep.is_some() && !held && ps.flags[i] & FIXED == 0 {
                ps.flags[i] |= SLEEPY;
            } else {
                ps.flags[i] &= !(SLEEPY | ASLEEP | WAKE);
                ps.quiet[i] = 0;
            }
        }
        Ok(())
    }

    /// The stability limits two-rate stepping's slow contacts have (the loose grains' with
    /// each other and with bodies; those of the grains marked slow while it is on), `None`
    /// without loose grains.
    pub fn slow_limits(&self) -> Option<StepLimits> {
        if self.st.rate.active() {
            return self.slow_limits;
        }
        let st = &self.st;
        slow_limits_of(
            &st.particles,
            &self.loose_grains(),
            &st.materials,
            &st.bodies,
            st.settings.max_impact_speed,
        )
    }

    /// The particles neither fixed nor held by an intact bond: a bed's grains.
    fn loose_grains(&self) -> Vec<bool> {
        let ps = &self.st.particles;
        let mut loose: Vec<bool> = ps.flags.iter().map(|&f| f & FIXED == 0).collect();
        for b in self.st.bonds.bonds.iter().filter(|b| b.intact) {
            loose[b.i as usize] = false;
            loose[b.j as usize] = false;
        }
        loose
    }

    /// Loose grains counted (those slow under two-rate stepping).
    pub fn slow_particles(&self) -> usize {
        if self.st.rate.active() {
            marked_slow(&self.st.particles)
                .iter()
                .filter(|&&s| s)
                .count()
        } else {
            self.loose_grains().iter().filter(|&&s| s).count()
        }
    }

    /// Two-rate stepping's state.
    pub fn two_rate(&self) -> TwoRate {
        self.st.rate
    }

    /// The longest two-rate period whose slow step stays within [`SLOW_SAFETY`] of the slow
    /// contacts' binding limit at step `dt` (s), at most [`MAX_PERIOD`]; 1 without loose
    /// grains.
    pub fn auto_period(&self, dt: f64) -> u32 {
        let Some(l) = self.slow_limits() else {
            return 1;
        };
        let k = (SLOW_SAFETY * l.min().0 / dt).floor();
        if k.is_finite() {
            (k as u32).clamp(1, MAX_PERIOD)
        } else {
            MAX_PERIOD
        }
    }

    /// Steps the loose grains' contacts with each other and with bodies every `period`
    /// steps (two-rate stepping, see `engine::pipeline::TwoRate`); 1 turns it off. Refused:
    /// a period outside 1..=[`MAX_PERIOD`], one whose slow step lies above the slow
    /// contacts' stability limit, a world without loose grains, or sleeping grains (the two
    /// leave the same contacts alone in different ways). The forces at hand are evaluated
    /// again for the new period, and the next rebuild sorts the grains after the rest.
    pub fn set_two_rate(&mut self, period: u32) -> Result<(), EngineError> {
        if period == self.st.rate.period {
            return Ok(());
        }
        if !(1..=MAX_PERIOD).contains(&period) {
            return Err(EngineError::InvalidParameter(format!(
                "two-rate period must lie in 1..={MAX_PERIOD} steps, got {period}"
            )));
        }
        let loose = self.loose_grains();
        let mut limits = None;
        if period > 1 {
            let st = &self.st;
            limits = slow_limits_of(
                &st.particles,
                &loose,
                &st.materials,
                &st.bodies,
                st.settings.max_impact_speed,
            );
            let Some(l) = &limits else {
                return Err(EngineError::InvalidParameter(
                    "two-rate stepping needs loose grains, and this world has none".into(),
                ));
            };
            if self.st.settings.sleep.is_some() {
                return Err(EngineError::InvalidParameter(
                    "two-rate stepping and sleeping grains cannot run together: turn sleeping off"
                        .into(),
                ));
            }
            let (limit, which) = l.min();
            let slow = period as f64 * self.st.dt;
            if slow > limit {
                return Err(EngineError::Unstable {
                    dt: slow,
                    limit,
                    which: format!("loose grains' {which}"),
                });
            }
        }
        self.slow_limits = limits;
        let on = period > 1;
        for (f, &l) in self.st.particles.flags.iter_mut().zip(&loose) {
            if on && l {
                *f |= SLOW;
            } else {
                *f &= !SLOW;
            }
        }
        self.st.rate = TwoRate {
            period,
            ..TwoRate::default()
        };
        // Sorted again with the grains after the rest, so whole chunks of slow rows are
        // skipped between slow steps.
        self.st.contacts.stale = true;
        if self.st.primed {
            let settings = self.settings();
            let pool = self.pool.clone();
            let st = &mut self.st;
            let pipeline = &mut self.pipeline;
            Self::with_pool(&pool, move || {
                pipeline.refresh(&mut st.sets(), &settings);
            });
        }
        Ok(())
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.st.dt
    }
    /// Changes the time step, s, refusing one that is not positive or lies above the
    /// stability limit (the FMU takes h/n so that its sub-steps land on the communication point).
    pub fn set_step(&mut self, dt: f64) -> Result<(), EngineError> {
        let (limit, which) = self.limits.min();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "time step must be positive and finite, got {dt}"
            )));
        }
        if dt > limit {
            return Err(EngineError::Unstable {
                dt,
                limit,
                which: which.into(),
            });
        }
        if let Some(l) = self.slow_limits.filter(|_| self.st.rate.active()) {
            let (limit, which) = l.min();
            let slow = self.st.rate.period as f64 * dt;
            if slow > limit {
                return Err(EngineError::Unstable {
                    dt: slow,
                    limit,
                    which: format!("loose grains' {which} (two-rate slow step)"),
                });
            }
        }
        self.st.dt = dt;
        Ok(())
    }
    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.st.time
    }
    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.st.steps
    }
    /// The stability limits this world's step was chosen from.
    pub fn limits(&self) -> StepLimits {
        self.limits
    }
    /// The warning raised when the step was chosen, if any.
    pub fn warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }
    /// Particles.
    pub fn particles(&self) -> &ParticleSet {
        &self.st.particles
    }
    /// Particles, for changes from outside (loads, prescribed motion).
    pub fn particles_mut(&mut self) -> &mut ParticleSet {
        &mut self.st.particles
    }
    /// Bonds.
    pub fn bonds(&self) -> &BondSet {
        &self.st.bonds
    }
    /// Bodies.
    pub fn bodies(&self) -> &BodySet {
        &self.st.bodies
    }
    /// Bodies, for setting kinematic poses and twists.
    pub fn bodies_mut(&mut self) -> &mut BodySet {
        &mut self.st.bodies
    }
    /// Materials.
    pub fn materials(&self) -> &MaterialTable {
        &self.st.materials
    }
    /// Energy ledger.
    pub fn ledger(&self) -> &EnergyLedger {
        &self.st.ledger
    }
    /// Contacts (pair list and body contacts).
    pub fn contacts(&self) -> &ContactSet {
        &self.st.contacts
    }
    /// Stage timings since the world was made.
    pub fn counters(&self) -> Counters {
        self.pipeline.counters
    }
    /// Settings.
    pub fn world_settings(&self) -> &WorldSettings {
        &self.st.settings
    }

    /// Number of touching particle pairs now.
    pub fn touching_pairs(&self) -> usize {
        let ps = &self.st.particles;
        let l = &self.st.contacts.list;
        let mut n = 0;
        for i in 0..ps.len().min(l.start.len().saturating_sub(1)) {
            for e in l.start[i] as usize..l.start[i + 1] as usize {
                let j = l.j[e] as usize;
                let d = crate::engine::vec3::sub(ps.pos[j], ps.pos[i]);
                let r = ps.radius[i] + ps.radius[j];
                if crate::engine::vec3::norm2(d) < r * r {
                    n += 1;
                }
            }
        }
        n
    }

    /// Saves the complete state: a restored world continues bit-identically.
    /// Layout: magic, version (u32 LE), CRC-32 of the payload (u32 LE), postcard payload.
    pub fn save(&self) -> Vec<u8> {
        let payload = postcard::to_allocvec(&self.st).expect("world state serializes");
        let mut out = Vec::with_capacity(payload.len() + 16);
        out.extend_from_slice(SNAPSHOT_MAGIC);
        out.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }

    /// Restores a world saved by [`World::save`], refusing a damaged or foreign one.
    pub fn restore(bytes: &[u8]) -> Result<Self, EngineError> {
        if bytes.len() < 16 || &bytes[..8] != SNAPSHOT_MAGIC {
            return Err(EngineError::Corrupt(
                "not a Touchdown world snapshot".into(),
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().unwrap());
        if version != SNAPSHOT_VERSION {
            return Err(EngineError::Corrupt(format!(
                "snapshot version {version}, this build reads {SNAPSHOT_VERSION}"
            )));
        }
        let crc = u32::from_le_bytes(bytes[12..16].try_into().unwrap());
        let payload = &bytes[16..];
        if crc32fast::hash(payload) != crc {
            return Err(EngineError::Corrupt("snapshot checksum mismatch".into()));
        }
        let mut st: State = postcard::from_bytes(payload)
            .map_err(|e| EngineError::Corrupt(format!("snapshot payload: {e}")))?;
        st.particles.validate()?;
        st.bonds.rebuild_rows(st.particles.len());
        for b in &mut st.bodies.bodies {
            b.refresh_frame();
        }
        let limits = StepLimits::compute(
            &st.particles,
            &st.materials,
            &st.bonds,
            st.settings.max_impact_speed,
        );
        let slow_limits = slow_limits_of(
            &st.particles,
            &marked_slow(&st.particles),
            &st.materials,
            &st.bodies,
            st.settings.max_impact_speed,
        );
        Ok(Self {
            st,
            pipeline: Pipeline::default(),
            pool: None,
            warning: None,
            limits,
            slow_limits,
        })
    }
}
