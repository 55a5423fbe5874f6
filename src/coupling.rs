//! One communication step: place the lander at the input pose, sub-step the engine, return the mean wrench and diagnostics.
//!
//! The master's world frame and the engine's terrain frame differ by the rigid map of the
//! scene's [`LanderSpec`] (a slope tilts the terrain, not gravity); inputs are mapped into
//! the engine frame on the way in, and the wrench back into the world frame on the way out.

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::engine::body::Motion;
use crate::engine::particles::{ParticleSet, ASLEEP, FIXED};
use crate::engine::vec3::*;
use crate::engine::EngineError;
use crate::scene::lander::{BufferSpec, LanderSpec, StrokeFrame};
use crate::world::World;

/// Most DEM sub-steps one communication step may take; a longer step is refused rather than
/// left to run for hours.
pub const MAX_SUBSTEPS: u64 = 50_000_000;

/// How long two-rate stepping's slow step is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SlowPeriod {
    /// As long as the loose grains' stability limit allows (at the world's safety factor),
    /// at most [`crate::engine::pipeline::MAX_PERIOD`] steps.
    Auto,
    /// This many steps.
    Steps(u32),
}

/// One group of a world's contacts that steps at one rate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RateGroup {
    /// "all" (single rate), "fast" or "slow".
    pub group: &'static str,
    /// Particles in it (the slow group: the loose grains, whose contacts with each other
    /// and with bodies are slow; they feel the fast forces too).
    pub particles: usize,
    /// Its step, s.
    pub step_s: f64,
    /// The stability limit that binds it.
    pub binds: String,
    /// Steps it took since the world was built (the slow group: its evaluations since
    /// two-rate stepping was turned on).
    pub steps: u64,
}

/// What a slow evaluation costs against a fast step, measured on cobweb-lander (1.05 ms a
/// fast step, 1.7 ms more for the slow forces): the weight [`fit_period`] gives it.
const SLOW_COST: f64 = 1.6;

/// The period, at most `longest`, that makes `n` sub-steps (rounded up to a multiple of it)
/// cheapest: at `n` = 43 and 16 allowed, 15 (45 steps, 3 slow) beats 16 (48 steps, 3 slow)
/// by 6%; at `n` = 1, 1 (single rate: nothing to sub-cycle). Ties go to the longer period.
fn fit_period(n: u64, longest: u32) -> u32 {
    let cost = |p: u32| {
        let slow = n.div_ceil(p as u64) as f64;
        slow * p as f64 + SLOW_COST * slow
    };
    (1..=longest.max(1))
        .rev()
        .min_by(|&a, &b| cost(a).total_cmp(&cost(b)))
        .unwrap_or(1)
}

/// A pose of the lander frame in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position of the lander frame's origin, m.
    pub pos: V3,
    /// Orientation, lander to world.
    pub rot: UnitQuaternion<f64>,
}

/// The lander's velocity in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Velocity of the lander frame's origin, m/s.
    pub vel: V3,
    /// Angular velocity, rad/s.
    pub omega: V3,
}

/// The rate of change of the twist over a step (the first input derivatives), world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistRate {
    /// Acceleration of the lander frame's origin, m/s2.
    pub acc: V3,
    /// Angular acceleration, rad/s2.
    pub alpha: V3,
}

/// What a communication step hands back, world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    /// Mean force of the buffer and ground on the lander over the step (impulse / h), N.
    pub force: V3,
    /// Mean torque about the lander frame's origin over the step, N m.
    pub torque: V3,
    /// Honeycomb crush, the deepest so far, m (0 in a scene without a buffer): a crushed
    /// core does not recover, whatever its torn-off bottom does after a rebound.
    pub stroke: f64,
    /// Energy absorbed by the buffer, J (0 in a scene without a buffer).
    pub buffer_energy: f64,
    /// Energy dissipated in the regolith since the coupling started, J: contact damping,
    /// sliding and rolling friction (in a scene without a buffer, all the dissipation).
    pub soil_energy: f64,
    /// Deepest penetration so far of the lander's underside below the undisturbed surface,
    /// m (0 before it touches).
    pub sinkage: f64,
    /// Bonds broken so far.
    pub bonds_broken: u64,
    /// Particles the engine integrates (not held fixed).
    pub particles_active: u64,
    /// DEM steps taken in the last communication step.
    pub substeps: u64,
    /// Energy-ledger residual since the coupling started, jump work included, J.
    pub residual: f64,
}

/// Bookkeeping that survives from step to step; saved with the world.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Books {
    /// The world's own time step, s: sub-steps are never longer.
    dt_nominal: f64,
    /// Work done on the particles by placing the lander at each step's input pose, J.
    jump_work: f64,
    /// Ledger figures when the coupling started (the scene's settling is not ours).
    dissipated0: f64,
    residual0: f64,
    max_sinkage: f64,
    /// One per buffer of the spec, in its order.
    buffers: Vec<BufferBooks>,
    /// Whether a step has been taken (the first one sets a hanging buffer in motion).
    started: bool,
    /// Outputs of the last step.
    last: Outputs,
    /// End of the last step, s.
    time: f64,
    /// Two-rate stepping's period still to be fitted to the first communication step
    /// ([`SlowPeriod::Auto`]); the period set until then is the longest allowed.
    fit_period: bool,
}

/// What one buffer has been through.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct BufferBooks {
    /// Crush work done on the buffer so far, J.
    energy: f64,
    /// Current crush of the buffer, m (what the crush work is booked against).
    stroke: f64,
    /// Deepest crush so far, m: the output. Once the lander rebounds, the torn-off bottom
    /// layer stays on the ground and the current figure falls with it, though the core
    /// crushed is not restored.
    max_stroke: f64,
}

#[derive(Serialize, Deserialize)]
struct Saved {
    spec: LanderSpec,
    books: Books,
    world: Vec<u8>,
}

/// A world with a lander in it, stepped one communication step at a time.
pub struct Coupling {
    world: World,
    spec: LanderSpec,
    books: Books,
}

fn rotate(q: &UnitQuaternion<f64>, v: V3) -> V3 {
    (q * Vector3::from(v)).into()
}

/// Checks one communication step's inputs (every contact model takes the same), naming the
/// one at fault; returns the twist rate, zero where none was given.
pub fn check_step_inputs(
    t: f64,
    h: f64,
    pose: &Pose,
    twist: &Twist,
    rate: Option<&TwistRate>,
) -> Result<TwistRate, EngineError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(EngineError::InvalidParameter(format!(
            "communication step must be positive and finite, got {h} s"
        )));
    }
    if !t.is_finite() {
        return Err(EngineError::NonFinite(format!("communication point {t}")));
    }
    let rate = rate.copied().unwrap_or_default();
    for (name, v) in [
        ("lander position", pose.pos),
        ("lander velocity", twist.vel),
        ("lander angular velocity", twist.omega),
        ("lander acceleration", rate.acc),
        ("lander angular acceleration", rate.alpha),
    ] {
        if !finite(v) {
            return Err(EngineError::NonFinite(format!("{name} {v:?}")));
        }
    }
    if !pose.rot.coords.iter().all(|c| c.is_finite()) {
        return Err(EngineError::NonFinite("lander orientation".into()));
    }
    Ok(rate)
}

/// The force the rest of the world puts on particle `i`: its total less its weight and any
/// external load.
fn interaction(ps: &ParticleSet, i: usize, g: V3) -> V3 {
    sub(sub(ps.force[i], scale(g, ps.mass[i])), ps.ext_force[i])
}

/// Indices of the particles with these stable ids, in the ids' order (missing ones skipped).
fn indices_of(ps: &ParticleSet, ids: impl Iterator<Item = u32>) -> Vec<usize> {
    let at: std::collections::HashMap<u32, usize> =
        ps.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    ids.filter_map(|id| at.get(&id).copied()).collect()
}

/// The lander's orientation in the engine frame now: its first body's, or `fallback` in a
/// scene whose lander has no body.
fn rot_now(w: &World, spec: &LanderSpec, fallback: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    match spec.bodies.first() {
        Some(lb) => w.bodies().bodies[lb.id].rot * lb.offset_rot.inverse(),
        None => *fallback,
    }
}

impl Coupling {
    /// Couples `world` to the lander of `spec`, whose bodies must be kinematic. The outputs
    /// count from here: the ledger's past (the scene's settling) is the baseline.
    pub fn new(world: World, spec: LanderSpec) -> Result<Self, EngineError> {
        if spec.bodies.is_empty() {
            return Err(EngineError::InvalidParameter(
                "the scene's lander has no body".into(),
            ));
        }
        for lb in &spec.bodies {
            let b = world.bodies().bodies.get(lb.id).ok_or_else(|| {
                EngineError::InvalidParameter(format!(
                    "lander body id {} but the world has {} bodies",
                    lb.id,
                    world.bodies().len()
                ))
            })?;
            if b.motion != Motion::Kinematic {
                return Err(EngineError::InvalidParameter(format!(
                    "lander body '{}' must be kinematic",
                    b.name
                )));
            }
        }
        for (k, b) in spec.buffers.iter().enumerate() {
            if b.probes.start > b.probes.end || b.probes.end > spec.probes.len() {
                return Err(EngineError::InvalidParameter(format!(
                    "buffer {k} names probes {:?} of the lander's {}",
                    b.probes,
                    spec.probes.len()
                )));
            }
        }
        let l = world.ledger();
        let books = Books {
            dt_nominal: world.dt(),
            jump_work: 0.0,
            dissipated0: l.dissipated(),
            residual0: l.residual(),
            max_sinkage: 0.0,
            buffers: vec![BufferBooks::default(); spec.buffers.len()],
            started: false,
            last: Outputs::default(),
            time: 0.0,
            fit_period: false,
        };
        let mut c = Self { world, spec, books };
        c.books.last = c.diagnostics([0.0; 3], [0.0; 3], 0);
        Ok(c)
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The scene's lander.
    pub fn spec(&self) -> &LanderSpec {
        &self.spec
    }

    /// Lets the loose grains sleep (see [`World::sleep_loose_grains`]); `None`: off.
    pub fn set_sleep(
        &mut self,
        sleep: Option<crate::engine::pipeline::Sleep>,
    ) -> Result<(), EngineError> {
        self.world.sleep_loose_grains(sleep)
    }

    /// Two-rate stepping (see `engine::pipeline::TwoRate`): the loose grains' contacts
    /// with each other and with bodies step `period` times longer than the rest; `None`:
    /// off. Every communication step then takes a multiple of `period` sub-steps, so each
    /// ends on a slow step and its mean wrench holds whole slow impulses. Refused as
    /// [`World::set_two_rate`] refuses.
    pub fn set_two_rate(&mut self, period: Option<SlowPeriod>) -> Result<(), EngineError> {
        let p = match period {
            None => 1,
            Some(SlowPeriod::Auto) => self.world.auto_period(self.books.dt_nominal),
            Some(SlowPeriod::Steps(p)) => p,
        };
        self.world.set_two_rate(p)?;
        self.books.fit_period = period == Some(SlowPeriod::Auto) && p > 1 && !self.books.started;
        Ok(())
    }

    /// The step groups and what binds each: the fast one (everything under single-rate
    /// stepping) and, with two-rate stepping on, the slow one.
    pub fn rate_groups(&self) -> Vec<RateGroup> {
        let w = &self.world;
        let rate = w.two_rate();
        let (_, binds) = w.limits().min();
        let slow = if rate.active() { w.slow_particles() } else { 0 };
        let mut g = vec![RateGroup {
            group: if rate.active() { "fast" } else { "all" },
            particles: w.particles().len() - slow,
            step_s: w.dt(),
            binds: binds.to_string(),
            steps: w.steps(),
        }];
        if let Some(l) = w.slow_limits().filter(|_| rate.active()) {
            g.push(RateGroup {
                group: "slow",
                particles: slow,
                step_s: rate.period as f64 * w.dt(),
                binds: format!("loose grains' {}", l.min().1),
                steps: rate.slow_steps,
            });
        }
        g
    }

    /// Runs the world's parallel loops on `pool` (see [`World::set_pool`]).
    pub fn set_pool(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        self.world.set_pool(pool);
    }

    /// Outputs of the last step (at construction: no force, the diagnostics of the start).
    pub fn outputs(&self) -> Outputs {
        self.books.last
    }

    /// End of the last step, s (what the master passed as t + h).
    pub fn time(&self) -> f64 {
        self.books.time
    }

    /// The world's own time step, s; a communication step of h takes ceil(h / dt) sub-steps.
    pub fn nominal_dt(&self) -> f64 {
        self.books.dt_nominal
    }

    /// [`Coupling::do_step`] with the lander held at rest at its start pose, a step that
    /// does not start the landing: a hanging buffer is set in motion by the first step that
    /// moves the lander, not by this one. For a master whose inputs have not arrived yet (an
    /// SSP master's first step): a buffer launched at rest here would be jerked to the
    /// lander's speed by its glued face at the next step, a stress wave of some 14 kN under
    /// the cobweb lander at 3.6 m/s that the master would read as a first peak.
    pub fn hold_at_start(&mut self, t: f64, h: f64) -> Result<Outputs, EngineError> {
        let pose = Pose {
            pos: self.spec.start_pos,
            rot: self.spec.start_rot,
        };
        let still = Twist {
            vel: [0.0; 3],
            omega: [0.0; 3],
        };
        let started = self.books.started;
        let out = self.do_step(t, h, &pose, &still, None)?;
        self.books.started = started;
        Ok(out)
    }

    /// One communication step over [t, t + h] (s): the lander is placed at `pose` (world
    /// frame), moves rigidly with `twist` (changing at `rate`, if given) and the engine takes
    /// n = ceil(h / dt) sub-steps of h / n. Returns the mean wrench and the diagnostics at
    /// t + h. Nothing changes when the inputs are refused.
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        pose: &Pose,
        twist: &Twist,
        rate: Option<&TwistRate>,
    ) -> Result<Outputs, EngineError> {
        // One entry into the pool for the whole communication step, not one per DEM step.
        let pool = self.world.pool();
        World::in_pool(&pool, || self.step_in_pool(t, h, pose, twist, rate))
    }

    fn step_in_pool(
        &mut self,
        t: f64,
        h: f64,
        pose: &Pose,
        twist: &Twist,
        rate: Option<&TwistRate>,
    ) -> Result<Outputs, EngineError> {
        let rate = check_step_inputs(t, h, pose, twist, rate)?;
        let ratio = h / self.books.dt_nominal;
        // A hair under 1 so that h = k dt (give or take rounding) takes k steps, not k + 1.
        let n = (ratio * (1.0 - 1e-12)).ceil().max(1.0);
        if n > MAX_SUBSTEPS as f64 {
            return Err(EngineError::StepTooLong(format!(
                "communication step {h} s needs {n:e} DEM steps of {:e} s; the most is {MAX_SUBSTEPS}",
                self.books.dt_nominal
            )));
        }
        if std::mem::take(&mut self.books.fit_period) {
            let p = fit_period(n as u64, self.world.two_rate().period);
            self.world.set_two_rate(p)?;
        }
        // Two-rate stepping: a whole number of slow steps, so the step ends on one.
        let period = self.world.two_rate().period as u64;
        let n = (n as u64).div_ceil(period) * period;
        let dt = h / n as f64;
        self.world.set_step(dt)?;

        // Into the engine frame.
        let inv = self.spec.frame_rot.inverse();
        let o0 = rotate(&inv, sub(pose.pos, self.spec.frame_pos));
        let rot = inv * pose.rot;
        let v0 = rotate(&inv, twist.vel);
        let w0 = rotate(&inv, twist.omega);
        let acc = rotate(&inv, rate.acc);
        let alpha = rotate(&inv, rate.alpha);

        // Place the lander, remembering the jump of each body and the load it carried, to
        // book the work of the jump once the load at the new pose is known.
        let mut jumps = Vec::with_capacity(self.spec.bodies.len());
        for lb in &self.spec.bodies {
            let b = &mut self.world.bodies_mut().bodies[lb.id];
            let pos = add(o0, rotate(&rot, lb.offset_pos));
            let brot = rot * lb.offset_rot;
            let dx = sub(pos, b.pos);
            let dtheta: V3 = (brot * b.rot.inverse()).scaled_axis().into();
            jumps.push((dx, dtheta, b.force, b.torque));
            b.set_pose(pos, brot);
            b.take_impulse();
        }

        if !self.books.started {
            self.books.started = true;
            self.launch_buffer(o0, v0, w0);
        }
        // The buffer's glued face jumps with the lander, as the bodies do.
        let g = self.world.world_settings().gravity;
        let mut clamp = self.clamped_indices();
        let mut clamp_jumps = Vec::with_capacity(clamp.len());
        for (buf, idx) in self.spec.buffers.iter().zip(&clamp) {
            let ps = self.world.particles_mut();
            let mut jumps = Vec::with_capacity(idx.len());
            for (c, &i) in buf.clamped.iter().zip(idx) {
                let x = add(o0, rotate(&rot, c.offset));
                jumps.push((sub(x, ps.pos[i]), interaction(ps, i, g)));
                ps.pos[i] = x;
            }
            clamp_jumps.push(jumps);
        }
        let mut rebuilds = self.world.contacts().list.rebuilds;
        let mut bottom = self.bottom_indices();

        let mut o = o0;
        let mut arm_impulse = [0.0; 3];
        let mut clamp_impulse = [0.0; 3];
        let mut clamp_angular = [0.0; 3];
        let mut deepest = self.books.max_sinkage;
        for k in 0..n {
            // The twist at mid-step, so that a linearly changing one is integrated exactly.
            let tm = (k as f64 + 0.5) * dt;
            let v = add(v0, scale(acc, tm));
            let w = add(w0, scale(alpha, tm));
            for lb in &self.spec.bodies {
                let b = &mut self.world.bodies_mut().bodies[lb.id];
                b.vel = add(v, cross(w, sub(b.pos, o)));
                b.omega = w;
            }
            {
                let ps = self.world.particles_mut();
                for &i in clamp.iter().flatten() {
                    ps.vel[i] = add(v, cross(w, sub(ps.pos[i], o)));
                    ps.omega[i] = w;
                }
            }
            // The books below read forces and positions; the ledger is read after the last.
            if k + 1 < n {
                self.world.step_steered();
            } else {
                self.world.step();
            }
            o = add(o, scale(v, dt));
            let l = self.world.contacts().list.rebuilds;
            if l != rebuilds {
                // A rebuild may have re-sorted the particles.
                rebuilds = l;
                clamp = self.clamped_indices();
                bottom = self.bottom_indices();
            }
            for (nb, buf) in self.spec.buffers.iter().enumerate() {
                let ps = self.world.particles();
                let mut f_sum = [0.0; 3];
                for (n_c, &i) in clamp[nb].iter().enumerate() {
                    let f = interaction(ps, i, g);
                    add_assign(&mut f_sum, f);
                    add_assign(
                        &mut clamp_angular,
                        scale(add(cross(sub(ps.pos[i], o), f), ps.torque[i]), dt),
                    );
                    if k == 0 {
                        let (dx, f0) = clamp_jumps[nb][n_c];
                        self.books.jump_work -= 0.5 * dot(add(f0, f), dx);
                    }
                }
                add_assign(&mut clamp_impulse, scale(f_sum, dt));
                // Crush work: the push of what crushes it along the lander's axis times the
                // crush: its glued face's, or the lander's bodies' on a specimen.
                let lander_rot = rot_now(&self.world, &self.spec, &rot);
                let axis = rotate(&lander_rot, [0.0, 0.0, 1.0]);
                let push = match buf.frame {
                    StrokeFrame::Lander => f_sum,
                    StrokeFrame::Ground => self.spec.bodies.iter().fold([0.0; 3], |a, lb| {
                        add(a, self.world.bodies().bodies[lb.id].force)
                    }),
                };
                let stroke = self.stroke_now(buf, &bottom[nb], o, &lander_rot);
                let bb = &mut self.books.buffers[nb];
                bb.energy += dot(push, axis) * (stroke - bb.stroke);
                bb.stroke = stroke;
                bb.max_stroke = bb.max_stroke.max(stroke);
            }
            let bodies = &self.world.bodies().bodies;
            if k == 0 {
                // Trapezoid rule over the jump; the force acts on the body, so the work
                // done on the particles is minus force times displacement.
                for (lb, (dx, dth, f0, t0)) in self.spec.bodies.iter().zip(&jumps) {
                    let b = &bodies[lb.id];
                    self.books.jump_work -=
                        0.5 * (dot(add(*f0, b.force), *dx) + dot(add(*t0, b.torque), *dth));
                }
            }
            for lb in &self.spec.bodies {
                let b = &bodies[lb.id];
                // The body's angular impulse is about its own origin; the master wants it
                // about the lander's, which differs by the lever arm between the two.
                add_assign(&mut arm_impulse, scale(cross(sub(b.pos, o), b.force), dt));
            }
            let lander_rot =
                bodies[self.spec.bodies[0].id].rot * self.spec.bodies[0].offset_rot.inverse();
            deepest = deepest.max(self.sinkage_now(o, &lander_rot));
        }

        let mut impulse = clamp_impulse;
        let mut angular = add(arm_impulse, clamp_angular);
        for lb in &self.spec.bodies {
            let (j, l) = self.world.bodies_mut().bodies[lb.id].take_impulse();
            add_assign(&mut impulse, j);
            add_assign(&mut angular, l);
        }
        if !finite(impulse) || !finite(angular) {
            return Err(EngineError::NonFinite(format!(
                "contact impulse over [{t}, {}] s; the DEM step {dt:e} s may be too long for the impact",
                t + h
            )));
        }
        self.books.max_sinkage = deepest;
        self.books.time = t + h;
        let force = rotate(&self.spec.frame_rot, scale(impulse, 1.0 / h));
        let torque = rotate(&self.spec.frame_rot, scale(angular, 1.0 / h));
        self.books.last = self.diagnostics(force, torque, n);
        Ok(self.books.last)
    }

    /// Before the first step a buffer under the lander moves with it, as it did on the way
    /// down: its particles take the lander's rigid velocity (origin `o`, velocity `v`,
    /// angular velocity `w`, engine frame). Left at rest, the buffer would be jerked into
    /// motion by its glued face, a stress wave the lander would feel as a false first
    /// peak. The kinetic energy given is booked as work of the master's placing.
    fn launch_buffer(&mut self, o: V3, v: V3, w: V3) {
        // Buffers under the lander, by material: the legs of a four-legged lander share one.
        let mut mats: Vec<u16> = Vec::new();
        let mut plates = Vec::new();
        for buf in &self.spec.buffers {
            if buf.frame != StrokeFrame::Lander {
                continue;
            }
            if !mats.contains(&buf.material) {
                mats.push(buf.material);
            }
            plates.extend(buf.footplate);
        }
        if mats.is_empty() {
            return;
        }
        let ps = self.world.particles_mut();
        let mut added = 0.0;
        for i in 0..ps.len() {
            if !mats.contains(&ps.material[i]) || ps.flags[i] & FIXED != 0 {
                continue;
            }
            let before = 0.5 * (ps.mass[i] * norm2(ps.vel[i]) + ps.inertia[i] * norm2(ps.omega[i]));
            ps.vel[i] = add(v, cross(w, sub(ps.pos[i], o)));
            ps.omega[i] = w;
            added +=
                0.5 * (ps.mass[i] * norm2(ps.vel[i]) + ps.inertia[i] * norm2(ps.omega[i])) - before;
        }
        for id in plates {
            // The footplate under the buffer comes down with it.
            let b = &mut self.world.bodies_mut().bodies[id];
            let before = b.kinetic_energy();
            b.vel = add(v, cross(w, sub(b.pos, o)));
            b.omega = w;
            added += b.kinetic_energy() - before;
        }
        self.books.jump_work += added;
    }

    /// Indices of each buffer's glued particles, in the order of the spec's lists.
    fn clamped_indices(&self) -> Vec<Vec<usize>> {
        let ps = self.world.particles();
        self.spec
            .buffers
            .iter()
            .map(|b| indices_of(ps, b.clamped.iter().map(|c| c.id)))
            .collect()
    }

    fn bottom_indices(&self) -> Vec<Vec<usize>> {
        let ps = self.world.particles();
        self.spec
            .buffers
            .iter()
            .map(|b| indices_of(ps, b.bottom.iter().copied()))
            .collect()
    }

    /// The crush of buffer `buf`, m, with the lander origin at `o` and orientation `rot`
    /// (engine frame): under a lander, how far the median of its bottom layer (`bottom`,
    /// its indices) has risen along the lander's axis from where it started; a specimen on
    /// the ground, how far the lander's face has gone below the specimen's top (the mean of
    /// its probes below the spec's surface: the face's centre, so that the push times the
    /// crush is the push's work; the deepest probe would add the tilt's sweep of the face's
    /// edge, booking tens of joules of crush that no force did in a hard, slightly tilted
    /// crush).
    fn stroke_now(
        &self,
        buf: &BufferSpec,
        bottom: &[usize],
        o: V3,
        rot: &UnitQuaternion<f64>,
    ) -> f64 {
        let moved = match buf.frame {
            StrokeFrame::Lander => {
                if bottom.is_empty() {
                    return 0.0;
                }
                let ps = self.world.particles();
                let axis = rotate(rot, [0.0, 0.0, 1.0]);
                let mut z: Vec<f64> = bottom
                    .iter()
                    .map(|&i| dot(sub(ps.pos[i], o), axis))
                    .collect();
                let mid = z.len() / 2;
                let (_, m, _) = z.select_nth_unstable_by(mid, f64::total_cmp);
                *m - buf.bottom_z0
            }
            StrokeFrame::Ground => self.mean_depth(self.probes_of(buf), o, rot),
        };
        moved.clamp(0.0, buf.height)
    }

    /// The probes under buffer `buf` (checked in range by [`Coupling::new`]).
    fn probes_of(&self, buf: &BufferSpec) -> &[V3] {
        self.spec.probes.get(buf.probes.clone()).unwrap_or(&[])
    }

    /// How deep the lander's underside is below the undisturbed surface now, m: each
    /// buffer's bottom as deep as the probes under it less its crush (a specimen's crush is
    /// its platen's mean depth: measured the same way), a rigid part as deep as its probes.
    fn sinkage_now(&self, o: V3, rot: &UnitQuaternion<f64>) -> f64 {
        let s = &self.spec;
        let mut deepest = f64::NEG_INFINITY;
        for (buf, bb) in s.buffers.iter().zip(&self.books.buffers) {
            let probes = self.probes_of(buf);
            let d = match buf.frame {
                StrokeFrame::Ground => self.mean_depth(probes, o, rot),
                StrokeFrame::Lander => self.depth(probes.iter(), o, rot),
            };
            deepest = deepest.max(d - bb.stroke);
        }
        let bare = s
            .probes
            .iter()
            .enumerate()
            .filter(|(i, _)| !s.buffers.iter().any(|b| b.probes.contains(i)))
            .map(|(_, p)| p);
        deepest.max(self.depth(bare, o, rot))
    }

    /// Depth of probe `p` (lander frame) below the undisturbed surface, m (negative: above),
    /// with the lander origin at `o` and orientation `rot`, both in the engine frame.
    fn probe_depth(&self, p: &V3, o: V3, rot: &UnitQuaternion<f64>) -> f64 {
        let s = &self.spec;
        let xw = add(rotate(&s.frame_rot, add(o, rotate(rot, *p))), s.frame_pos);
        -dot(sub(xw, s.surface_point), s.surface_normal)
    }

    /// Mean depth of `probes` below the undisturbed surface, m.
    fn mean_depth(&self, probes: &[V3], o: V3, rot: &UnitQuaternion<f64>) -> f64 {
        let sum: f64 = probes.iter().map(|p| self.probe_depth(p, o, rot)).sum();
        sum / probes.len().max(1) as f64
    }

    /// Depth of the deepest of `probes` below the undisturbed surface, m (minus infinity
    /// for none).
    fn depth<'a>(
        &self,
        probes: impl Iterator<Item = &'a V3>,
        o: V3,
        rot: &UnitQuaternion<f64>,
    ) -> f64 {
        probes
            .map(|p| self.probe_depth(p, o, rot))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Each buffer's deepest crush so far, m, in the spec's order (empty without one).
    pub fn strokes(&self) -> Vec<f64> {
        self.books.buffers.iter().map(|b| b.max_stroke).collect()
    }

    fn diagnostics(&self, force: V3, torque: V3, substeps: u64) -> Outputs {
        let l = self.world.ledger();
        let buffers = &self.books.buffers;
        let buffer_energy = buffers.iter().fold(0.0, |a, b| a + b.energy);
        Outputs {
            force,
            torque,
            // The deepest-crushed buffer's, as the analytic level's legs report theirs.
            stroke: buffers.iter().map(|b| b.max_stroke).fold(0.0, f64::max),
            buffer_energy,
            // What the engine dissipated that the buffers' crush work does not account for.
            soil_energy: (l.dissipated() - self.books.dissipated0 - buffer_energy).max(0.0),
            sinkage: self.books.max_sinkage.max(0.0),
            bonds_broken: self.world.bonds().broken,
            particles_active: self
                .world
                .particles()
                .flags
                .iter()
                .filter(|&&f| f & (FIXED | ASLEEP) == 0)
                .count() as u64,
            substeps,
            residual: l.residual() - self.books.residual0 - self.books.jump_work,
        }
    }

    /// The complete state, world included: a restored coupling continues bit-identically.
    pub fn save(&self) -> Vec<u8> {
        postcard::to_allocvec(&Saved {
            spec: self.spec.clone(),
            books: self.books.clone(),
            world: self.world.save(),
        })
        .expect("coupling state serializes")
    }

    /// Restores a coupling saved by [`Coupling::save`] (without a thread pool: set one).
    pub fn restore(bytes: &[u8]) -> Result<Self, EngineError> {
        let s: Saved = postcard::from_bytes(bytes)
            .map_err(|e| EngineError::Corrupt(format!("coupling state: {e}")))?;
        Ok(Self {
            world: World::restore(&s.world)?,
            spec: s.spec,
            books: s.books,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::bed::FootpadParams;
    use crate::scene::bed_cache::cached;
    use crate::scene::footpad::{PAD_HALF_HEIGHT, START_POS};

    fn tiny() -> Coupling {
        let (w, spec) = cached(&FootpadParams::tiny(1), None).unwrap();
        Coupling::new(w, spec).unwrap()
    }

    /// Descends at `speed` (m/s) from the start pose for `time` s in steps of `h`.
    fn descend(c: &mut Coupling, speed: f64, time: f64, h: f64) -> Vec<Outputs> {
        let n = (time / h).round() as usize;
        let mut out = Vec::new();
        for k in 0..n {
            let t = k as f64 * h;
            let pose = Pose {
                pos: [0.0, 0.0, START_POS[2] - speed * t],
                rot: UnitQuaternion::identity(),
            };
            let tw = Twist {
                vel: [0.0, 0.0, -speed],
                omega: [0.0; 3],
            };
            out.push(c.do_step(t, h, &pose, &tw, None).unwrap());
        }
        out
    }

    #[test]
    fn descent_pushes_up_after_contact_and_books_balance() {
        let mut c = tiny();
        let out = descend(&mut c, 0.4, 0.03, 1e-3);
        // 0.5 mm clearance at 0.4 m/s: contact after 1.25 ms.
        assert!(
            norm(out[0].force) < 1e-9,
            "force before contact: {:?}",
            out[0].force
        );
        let last = out.last().unwrap();
        assert!(last.force[2] > 1.0, "no upward force: {:?}", last.force);
        assert!(last.force[0].abs() < 0.2 * last.force[2]);
        assert!(
            last.sinkage > 0.005 && last.sinkage < 0.012,
            "{}",
            last.sinkage
        );
        assert!(last.soil_energy > 0.0);
        assert!(last.substeps >= 1);
        // Work put in by the pad: about the mean force times the penetration.
        let work: f64 = out.iter().map(|o| o.force[2] * 0.4 * 1e-3).sum();
        assert!(
            last.residual.abs() < 0.05 * work,
            "residual {} J against {work} J of work",
            last.residual
        );
    }

    #[test]
    fn impulse_does_not_depend_on_the_communication_step() {
        let total = |h: f64| {
            let mut c = tiny();
            let out = descend(&mut c, 0.5, 0.02, h);
            out.iter().map(|o| o.force[2] * h).sum::<f64>()
        };
        let a = total(1e-3);
        let b = total(2.5e-4);
        assert!((a - b).abs() < 0.02 * a.abs(), "{a} vs {b}");
    }

    #[test]
    fn the_period_is_fitted_to_the_sub_steps() {
        // 43 sub-steps: 45 at 15 beats 48 at 16; 48 sub-steps divide by 16; a short
        // communication step of 5 sub-steps takes period 5, not 16 steps for 5.
        assert_eq!(fit_period(43, 16), 15);
        assert_eq!(fit_period(48, 16), 16);
        assert_eq!(fit_period(5, 16), 5);
        assert_eq!(fit_period(43, 4), 4);
        assert_eq!(fit_period(1, 16), 1);
    }

    #[test]
    fn save_restore_continues_identically() {
        let mut c = tiny();
        descend(&mut c, 0.5, 0.005, 1e-3);
        let saved = c.save();
        let a = descend(&mut c, 0.5, 0.003, 1e-3);
        let mut d = Coupling::restore(&saved).unwrap();
        let b = descend(&mut d, 0.5, 0.003, 1e-3);
        assert_eq!(a, b);
    }

    #[test]
    fn refuses_bad_steps_without_changing_anything() {
        let mut c = tiny();
        let before = c.save();
        let pose = Pose {
            pos: [0.0, 0.0, f64::NAN],
            rot: UnitQuaternion::identity(),
        };
        let err = c
            .do_step(0.0, 1e-3, &pose, &Twist::default(), None)
            .unwrap_err();
        assert!(err.to_string().contains("lander position"), "{err}");
        let pose = Pose {
            pos: START_POS,
            rot: UnitQuaternion::identity(),
        };
        assert!(c.do_step(0.0, 0.0, &pose, &Twist::default(), None).is_err());
        assert_eq!(before, c.save());
        let _ = PAD_HALF_HEIGHT;
    }
}
