//! The landing master in Rust: a 6-DOF rigid lander driven through a [`Model`] (the DEM
//! [`Coupling`] or the analytic level), the code path of the FMU's `fmi2DoStep`.
//!
//! Each communication step [t, t + h] hands the coupling the lander's pose and twist at t;
//! the coupling moves the lander rigidly with that twist, sub-steps the engine and returns
//! the mean contact wrench over the step (impulse / h). The master then advances its rigid
//! body: position and orientation by the twist it handed over (so the next step starts
//! where the engine left the lander, with no jump), velocity and angular momentum by the
//! impulse of contact and gravity. The impulse of the contact force therefore equals the
//! change of momentum less the gravity impulse, to rounding.
//!
//! The lander's centre of mass is the lander frame's origin (the footpad's centre in the
//! footpad scenes), so the coupling's torque about that origin is the torque about the
//! centre of mass.

pub mod findings;
pub mod frames;
pub mod master;
pub mod peaks;
pub mod section;
pub mod study;
pub mod tilt;

use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

use crate::coupling::{Coupling, Outputs, Pose, RateGroup, SlowPeriod, Twist};
use crate::engine::pipeline::Shares;
use crate::engine::vec3::*;
use crate::fidelity::{Level, Model};
use crate::scene::catalog::{self, SceneParams};
use crate::scene::lander::LanderSpec;
use crate::world::World;

/// Standard gravity, m/s2: overload is reported in units of it, as the study does.
pub const G0: f64 = 9.80665;
/// Static bearing pressure of the default lander mass on its pad, Pa: about that of the
/// Apollo lunar module's footpads (roughly 1.75 t of lunar weight on each 0.94 m pad).
pub const DEFAULT_BEARING_PRESSURE: f64 = 4000.0;
/// Gravity the default mass is sized for when a landing runs without gravity, m/s2 (the
/// Moon's): a weightless lander still has the mass it would have there.
pub const SIZING_GRAVITY: f64 = 1.62;
/// Lean of the lander's axis from the surface normal past which a landing has tipped over,
/// deg: the master stops there and says so (as `touchdown_tools.land.fly` does with `stop_tilt_deg`).
pub const TIP_OVER_DEG: f64 = 60.0;
/// Largest vertical touchdown speed, m/s. The scenes choose their time step for impacts up
/// to [`crate::scene::footpad::IMPACT_SPEED`] at a safety factor of 0.2 on the Hertz limit; that limit
/// falls as v^-1/5, so a 10 m/s impact runs at 0.23 of its own: still stable.
pub const MAX_TOUCHDOWN_SPEED: f64 = 10.0;
/// Largest horizontal touchdown speed, m/s.
pub const MAX_HORIZONTAL_SPEED: f64 = 5.0;
/// The scenes a landing can run on.
pub const SCENES: &[&str] = catalog::SCENES;

/// A rigid body: the lander, with its centre of mass at the lander frame's origin; its
/// step is the one LanderBody.fmu takes.
pub use lander_interface::RigidBody;

/// The pose and twist the coupling reads off a body.
pub trait PoseTwist {
    /// What a master hands the FMU each step.
    fn pose_twist(&self) -> (Pose, Twist);
}

impl PoseTwist for RigidBody {
    fn pose_twist(&self) -> (Pose, Twist) {
        (
            Pose {
                pos: self.pos,
                rot: self.rot,
            },
            Twist {
                vel: self.vel,
                omega: self.omega,
            },
        )
    }
}

/// What a landing is run from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LandingConfig {
    /// Scene: a built-in scene's name (one of [`SCENES`]) or a scene file's path
    /// ([`crate::scene::file`]).
    pub scene: String,
    /// Fidelity level.
    pub fidelity: Level,
    /// Terrain slope, deg, in [0, 30].
    pub slope_deg: f64,
    /// Vertical touchdown speed, m/s (downwards), >= 0.
    pub speed: f64,
    /// Horizontal velocity at touchdown, world x and y, m/s (x points down a slope).
    pub vel_h: [f64; 2],
    /// Lander mass, kg; `None`: the scene's own, or [`default_mass`] of its footprint
    /// ([`lander_figures`]).
    pub mass: Option<f64>,
    /// Communication step, s.
    pub h: f64,
    /// Longest simulated time, s.
    pub duration: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
    /// Seed of the bed.
    pub seed: u64,
    /// Worker threads (0: all cores).
    pub threads: usize,
    /// Go on through rebounds until the lander rests (or the duration ends): a gentle
    /// touchdown hops before it settles.
    pub until_rest: bool,
    /// Folder of settled beds to read (and to keep new ones in), if any.
    pub beds: Option<std::path::PathBuf>,
    /// Let the bed's grains sleep where they are still (DEM levels), with these settings;
    /// `None`: off.
    pub sleep: Option<crate::engine::pipeline::Sleep>,
    /// The scene's bed enlarged this many times in radius and depth (DEM levels; 1: as the
    /// scene names it): the bed's convergence check.
    pub bed_scale: f64,
    /// Two-rate stepping (DEM levels): the bed's grain-grain and grain-body contacts step
    /// this much longer than the buffer; `None`: off (one step for everything).
    pub two_rate: Option<SlowPeriod>,
}

impl Default for LandingConfig {
    fn default() -> Self {
        Self {
            scene: catalog::DEFAULT_SCENE.into(),
            fidelity: Level::Coarse,
            slope_deg: 0.0,
            speed: 3.6,
            vel_h: [0.0; 2],
            mass: None,
            h: 1e-4,
            duration: 0.3,
            gravity: 1.62,
            seed: 1,
            threads: 0,
            until_rest: false,
            beds: None,
            sleep: None,
            bed_scale: 1.0,
            two_rate: None,
        }
    }
}

impl LandingConfig {
    /// Checks every field, naming the command-line flag in the message.
    pub fn validate(&self) -> Result<(), String> {
        catalog::scene(&self.scene).map_err(|e| format!("--scene: {e}"))?;
        if !(self.slope_deg.is_finite() && (0.0..=30.0).contains(&self.slope_deg)) {
            return Err(format!(
                "--slope must lie in [0, 30] deg, got {}",
                self.slope_deg
            ));
        }
        if !(self.speed.is_finite() && self.speed >= 0.0 && self.speed <= MAX_TOUCHDOWN_SPEED) {
            return Err(format!(
                "--speed must lie in [0, {}] m/s (downwards), got {}",
                MAX_TOUCHDOWN_SPEED, self.speed
            ));
        }
        if !(self.bed_scale.is_finite() && (1.0..=4.0).contains(&self.bed_scale)) {
            return Err(format!(
                "--bed-scale must lie in [1, 4] (the bed enlarged in depth and radius), got {}",
                self.bed_scale
            ));
        }
        if self.bed_scale != 1.0 && self.fidelity == Level::Analytic {
            return Err(format!(
                "--bed-scale {}: the analytic level has no bed to enlarge; run the check at \
                 fidelity coarse or fine",
                self.bed_scale
            ));
        }
        if let Some(sl) = &self.sleep {
            if self.fidelity == Level::Analytic {
                return Err("--sleep: the analytic level has no grains to put to sleep".into());
            }
            sl.validate()
                .map_err(|e| format!("--sleep-speed / --sleep-steps: {e}"))?;
        }
        let vh = self.vel_h[0].hypot(self.vel_h[1]);
        if !(vh.is_finite() && vh <= MAX_HORIZONTAL_SPEED) {
            return Err(format!(
                "--vh: the horizontal speed must be finite and at most {MAX_HORIZONTAL_SPEED} m/s, got {:?}",
                self.vel_h
            ));
        }
        if let Some(m) = self.mass {
            if !(m.is_finite() && m > 0.0) {
                return Err(format!("--mass must be positive and finite, got {m}"));
            }
        }
        if !(self.h.is_finite() && self.h > 0.0 && self.h <= 0.01) {
            return Err(format!("--h must lie in (0, 0.01] s, got {}", self.h));
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 60.0) {
            return Err(format!(
                "--duration must lie in (0, 60] s, got {}",
                self.duration
            ));
        }
        if !(self.gravity.is_finite() && self.gravity >= 0.0 && self.gravity <= 30.0) {
            return Err(format!(
                "--gravity must lie in [0, 30] m/s2, got {}",
                self.gravity
            ));
        }
        Ok(())
    }

    /// The scene parameters of this landing.
    pub fn scene_params(&self) -> SceneParams {
        SceneParams {
            seed: self.seed,
            slope_deg: self.slope_deg,
            gravity: self.gravity,
            bed_scale: self.bed_scale,
        }
    }
}

/// Radius of the lander's footprint, m: the farthest probe from the lander axis.
pub fn pad_radius(spec: &LanderSpec) -> f64 {
    spec.probes
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max)
}

/// The default mass for a scene, kg: the mass whose lunar weight bears on the scene's
/// footprint ([`LanderSpec::bearing_area`]) at [`DEFAULT_BEARING_PRESSURE`] (about 78 kg on
/// the 0.1 m pad or cobweb, 7 kg on the tiny 0.03 m ones, 28 kg on the four feet).
/// A quarter of a 1200 kg lander on the 0.1 m pad would bear at 15 kPa and carry 2 kJ into
/// a bed only some eight grains deep: the pad would reach the container's floor.
/// Without gravity the mass is that for lunar gravity ([`SIZING_GRAVITY`]).
pub fn default_mass(spec: &LanderSpec, gravity: f64) -> f64 {
    let g = if gravity > 0.0 {
        gravity
    } else {
        SIZING_GRAVITY
    };
    DEFAULT_BEARING_PRESSURE * spec.bearing_area / g
}

/// Inertia of the lander, kg m2: a uniform solid cylinder of the pad's radius and of height
/// twice that radius, body axes along the pad's.
pub fn default_inertia(mass: f64, radius: f64) -> V3 {
    let h = 2.0 * radius;
    let ixx = mass * (3.0 * radius * radius + h * h) / 12.0;
    [ixx, ixx, 0.5 * mass * radius * radius]
}

/// The lander's mass (kg) and principal inertia (kg m2) in the landing `cfg` on a scene
/// whose lander is `spec`: the scene's own figures where it names them (`[lander]` in its
/// file), else [`default_mass`] and [`default_inertia`]. A mass given in `cfg` scales the
/// scene's inertia with it (the same shape, heavier).
pub fn lander_figures(cfg: &LandingConfig, spec: &LanderSpec) -> (f64, V3) {
    let own = catalog::scene(&cfg.scene).ok().and_then(|s| s.lander);
    match own {
        Some(l) => {
            let mass = cfg.mass.unwrap_or(l.mass);
            (mass, l.inertia.map(|i| i * mass / l.mass))
        }
        None => {
            let mass = cfg.mass.unwrap_or_else(|| default_mass(spec, cfg.gravity));
            (mass, default_inertia(mass, pad_radius(spec)))
        }
    }
}

/// One communication step as the master saw it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sample {
    /// End of the step, s.
    pub t: f64,
    /// The lander at the end of the step.
    pub body: RigidBody,
    /// The coupling's outputs for the step (mean wrench over it, diagnostics at its end).
    pub out: Outputs,
    /// Overload: the contact force's magnitude over the lander's Earth weight, g.
    pub overload_g: f64,
    /// Magnitude of the angular acceleration over the step, rad/s2.
    pub angular_acc: f64,
    /// The angular acceleration over the step, world frame, rad/s2: the change of the
    /// angular velocity over h ([`tilt::signed_about`] reads it about a slope's tilt axis).
    pub alpha: V3,
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Gravitational energy relative to the start, J.
    pub potential: f64,
}

/// How the landing ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Ending {
    /// The lander left the ground moving up.
    Rebound,
    /// The lander came to rest on the ground.
    Rest,
    /// The duration passed first.
    Duration,
    /// The lander's axis leaned more than [`TIP_OVER_DEG`] from the surface normal.
    TippedOver,
}

/// Lean of a lander with orientation `rot` from the surface normal `up`, deg.
pub fn tilt_deg(rot: &UnitQuaternion<f64>, up: V3) -> f64 {
    let axis: V3 = (rot * Vector3::new(0.0, 0.0, 1.0)).into();
    dot(axis, up).clamp(-1.0, 1.0).acos().to_degrees()
}

/// A finished landing.
#[derive(Clone, Debug, Serialize)]
pub struct Landing {
    /// The configuration, mass resolved.
    pub config: LandingConfig,
    /// Lander mass, kg.
    pub mass: f64,
    /// Principal inertia, kg m2.
    pub inertia: V3,
    /// One per communication step.
    pub samples: Vec<Sample>,
    /// How it ended.
    pub ending: Ending,
    /// DEM time step of the world, s (analytic: its longest sub-step).
    pub dem_dt: f64,
    /// Particles in the world.
    pub particles: usize,
    /// The lander at t = 0.
    pub start: RigidBody,
    /// The regolith bed's size against the footprint at the start (DEM scenes with a bed).
    pub bed: Option<BedGeometry>,
    /// Each buffer's deepest crush at the end, m, in the scene's order (one per leg of a
    /// four-legged lander; empty without a buffer).
    pub strokes: Vec<f64>,
    /// Where the DEM engine's time went (DEM levels): each stage's part of `engine_s`.
    pub shares: Option<Shares>,
    /// Time spent in the DEM engine's stages, s (the rest of the wall time is the coupling,
    /// the master and the outputs).
    pub engine_s: f64,
    /// Height of the tallest buffer, m (0 without one): what the stroke is read against.
    pub buffer_height_m: f64,
    /// The DEM's step groups at the end, with the limit binding each and the steps each
    /// took in the landing (empty at the analytic level).
    pub groups: Vec<RateGroup>,
}

/// How big a scene's regolith bed is against its footprint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BedGeometry {
    /// Radius of the footprint (the bearing area's), m.
    pub pad_radius_m: f64,
    /// Radius of the bed's container, m.
    pub radius_m: f64,
    /// Height of the settled grains' top above the floor, m.
    pub depth_m: f64,
    /// Speed of the bed's fastest grain before the landing, m/s.
    pub fastest_grain_mps: f64,
    /// Grains faster than [`crate::scene::footpad::BED_MOVING_SPEED`] before the landing: a
    /// bed whose pour ran out of settling time.
    pub moving_grains: usize,
    /// Grains slower than the default sleep speed ([`crate::engine::pipeline::Sleep`]'s,
    /// at the centre and at the rim) before the landing: those that `--sleep` could put to
    /// sleep at once.
    pub still_grains: usize,
    /// Grains in the bed.
    pub grains: usize,
    /// Solid fraction of the settled bed in its core (see [`BedGeometry::of`]): grain
    /// volume over bulk volume.
    pub solid_fraction: f64,
    /// Bulk density of the bed's core, kg/m3: the solid fraction times the grains' density.
    pub bulk_density_kg_m3: f64,
}

/// Container radius, in footprint radii, beyond which the footpad landing's peak overload
/// moves by less than 1.2% (`touchdown scaling`: 1.9 and 2.6 pad radii agree).
pub const BED_RADIUS_CONVERGED: f64 = 1.9;
/// Bed depth, in footprint radii, below which the floor is known to carry the landing:
/// `touchdown scaling` found the footpad's peak overload falling by a fifth for every half
/// pad radius of depth added, up to 1.9 pad radii (the deepest bed measured).
pub const BED_DEPTH_MEASURED: f64 = 1.9;
/// Share of a bed's grains still moving (faster than
/// [`crate::scene::footpad::BED_MOVING_SPEED`]) past which the bed counts as not settled.
/// The named beds move 1-4% (grains at the wall and the surface, of a pour that used its
/// whole settling time); a pour cut short moves most.
pub const BED_MOVING_SHARE: f64 = 0.1;

impl BedGeometry {
    /// The bed of a DEM world: the container cylinder and the grains of the regolith
    /// material (none: no bed). A lander on legs has a container under each foot, and its
    /// footprint is one foot's share of the bearing area.
    ///
    /// The solid fraction is measured in the bed's core, away from what packs it
    /// differently: within 0.8 of the container's radius of the axis, above a tenth of the
    /// depth, and two of the largest grains' radii below the highest grain's top. A grain
    /// counts whole where its centre lies inside, which is unbiased for a region many grains
    /// across (as many straddle the boundary from outside as from inside).
    pub fn of(w: &World, spec: &LanderSpec) -> Option<Self> {
        use crate::engine::body::Shape;
        let containers: Vec<f64> = w
            .bodies()
            .bodies
            .iter()
            .filter(|b| b.name.starts_with("container"))
            .filter_map(|b| match b.shape {
                Shape::Cylinder {
                    radius, wall: true, ..
                } => Some(radius),
                _ => None,
            })
            .collect();
        let radius_m = *containers.first()?;
        let mats = w.materials();
        let ps = w.particles();
        let grains = || (0..ps.len()).filter(|&k| mats.get(ps.material[k]).name == "regolith");
        let depth_m = grains()
            .map(|k| ps.pos[k][2] + ps.radius[k])
            .fold(f64::NEG_INFINITY, f64::max);
        let fastest_grain_mps = grains().map(|k| norm(ps.vel[k])).fold(0.0, f64::max);
        let moving_grains = grains()
            .filter(|&k| crate::scene::footpad::is_moving(ps.vel[k]))
            .count();
        let v_sleep = crate::engine::pipeline::Sleep::default().speed;
        let still_grains = grains()
            .filter(|&k| norm(ps.vel[k]) < v_sleep && norm(ps.omega[k]) * ps.radius[k] < v_sleep)
            .count();
        let largest = grains().map(|k| ps.radius[k]).fold(0.0, f64::max);
        let (rho, z_lo, z_hi) = (0.8 * radius_m, 0.1 * depth_m, depth_m - 2.0 * largest);
        let inside = |k: &usize| {
            let p = ps.pos[*k];
            p[0].hypot(p[1]) < rho && p[2] > z_lo && p[2] < z_hi
        };
        let solid: f64 = grains()
            .filter(inside)
            .map(|k| 4.0 / 3.0 * std::f64::consts::PI * ps.radius[k].powi(3))
            .sum();
        let mass: f64 = grains().filter(inside).map(|k| ps.mass[k]).sum();
        let bulk = std::f64::consts::PI * rho * rho * (z_hi - z_lo).max(0.0);
        let solid_fraction = if bulk > 0.0 { solid / bulk } else { 0.0 };
        depth_m.is_finite().then(|| Self {
            pad_radius_m: (spec.bearing_area / (std::f64::consts::PI * containers.len() as f64))
                .sqrt(),
            radius_m,
            depth_m,
            fastest_grain_mps,
            moving_grains,
            still_grains,
            grains: grains().count(),
            solid_fraction,
            bulk_density_kg_m3: if bulk > 0.0 { mass / bulk } else { 0.0 },
        })
    }

    /// A warning when the bed is too small for its footprint to give a half-space's
    /// answer, saying by how much (`None` when it is not known to be).
    pub fn caution(&self) -> Option<String> {
        let (rr, dr) = (
            self.radius_m / self.pad_radius_m,
            self.depth_m / self.pad_radius_m,
        );
        let mut why = Vec::new();
        let moving = self.moving_grains as f64 / self.grains.max(1) as f64;
        let unsettled = (moving > BED_MOVING_SHARE).then(|| {
            format!(
                "the regolith bed had not settled: {:.0}% of its grains moved faster than {} \
                 m/s when the landing began (the fastest at {:.2} m/s), so the lander meets \
                 grains still falling; a scene file's bed can settle longer ([bed] settle_s, \
                 src/scene/file.rs)",
                100.0 * moving,
                crate::scene::footpad::BED_MOVING_SPEED,
                self.fastest_grain_mps
            )
        });
        if rr < BED_RADIUS_CONVERGED {
            why.push(format!(
                "its wall is {rr:.2} footprint radii out (the peak overload needs {BED_RADIUS_CONVERGED})"
            ));
        }
        if dr < BED_DEPTH_MEASURED {
            why.push(format!(
                "it is {dr:.2} footprint radii deep, and the floor carries the landing (the \
                 footpad's peak overload falls by about a fifth per half radius of depth \
                 added up to {BED_DEPTH_MEASURED}, its sinkage grows)"
            ));
        }
        let small = (!why.is_empty()).then(|| {
            format!(
                "the regolith bed is smaller than the footprint needs: {}; treat the \
                 figures as those of a {:.0} mm layer on rigid ground (docs: Measured, \"Cost against \
                 bed size\")",
                why.join("; "),
                1e3 * self.depth_m
            )
        });
        match (unsettled, small) {
            (Some(a), Some(b)) => Some(format!("{a}. And {b}")),
            (a, b) => a.or(b),
        }
    }
}

/// Summary figures of a landing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Peak overload, g, and its time, s.
    pub peak_overload_g: f64,
    /// Time of the peak overload, s.
    pub peak_overload_t: f64,
    /// Peak angular acceleration, rad/s2.
    pub peak_angular_acc_radps2: f64,
    /// Time of the peak angular acceleration, s.
    pub peak_angular_acc_t: f64,
    /// buffer.stroke at the end (the deepest crush: the deepest-crushed buffer's), m.
    pub stroke_m: f64,
    /// Each buffer's deepest crush at the end, m ([`Landing::strokes`]): one per leg of a
    /// four-legged lander, so that which leg took the landing shows.
    pub strokes_m: Vec<f64>,
    /// soil.sinkage at the end, m.
    pub sinkage_m: f64,
    /// Largest upward speed along the surface normal after first contact, m/s.
    pub rebound_speed_mps: f64,
    /// How far the lander's origin moved along the surface between first contact and the
    /// end, m: it slid (or rolled) where this is more than its sinkage.
    pub slide_m: f64,
    /// Largest lean of the lander's axis from the surface normal, deg.
    pub max_tilt_deg: f64,
    /// Energy the explicit exchange of the master created, J: the engine moves the lander
    /// with the twist at a step's start while the master's body slows over the step, so
    /// the body keeps h (F.dv + T.dw) / 2 more than the engine took from it each step
    /// (about h^2 |F|^2 / 2m). The engine's own books ([`Summary::energy_residual_j`]) do
    /// not see it; where it is more than a few percent of the impact energy, the
    /// communication step is too long for the force's rise.
    pub coupling_energy_j: f64,
    /// buffer.energy at the end, J.
    pub buffer_energy_j: f64,
    /// soil.energy at the end, J.
    pub soil_energy_j: f64,
    /// energy.residual at the end, J.
    pub energy_residual_j: f64,
    /// Kinetic energy at the start, J.
    pub impact_energy_j: f64,
    /// Simulated time, s.
    pub time_s: f64,
    /// The distinct overload peaks in time order, [time s, overload g] (see
    /// [`overload_peaks`]): one on flat ground, two on a slope in the study.
    pub overload_peaks: Vec<[f64; 2]>,
}

/// Residual, as a share of the impact energy, past which a landing's books are said not to
/// close: the landing tests hold every scene within 2%.
pub const BOOKS_CAUTION: f64 = 0.05;

impl Summary {
    /// A warning when the energy books do not close, so that a run the DEM step did not
    /// resolve is not read as a result.
    pub fn books_caution(&self) -> Option<String> {
        let e = self.impact_energy_j;
        let r = self.energy_residual_j;
        (r.is_nan() || r.abs() > BOOKS_CAUTION * e.abs()).then(|| {
            format!(
                "the energy books do not close: a residual of {r:.3e} J against {e:.3e} J of \
                 impact energy (more than {:.0}%): something in the scene is not resolved by \
                 the DEM step (a body too light, a step forced past its limit); do not trust \
                 these figures",
                100.0 * BOOKS_CAUTION
            )
        })
    }
}

/// The distinct peaks of a signal `g(t)`, in time order: local maxima above 30% of its
/// largest value, each separated from the previous peak by a dip below 70% of the smaller
/// of the two (a smaller bump on a shoulder is not a peak; a higher one replaces it).
pub fn overload_peaks(t: &[f64], g: &[f64]) -> Vec<[f64; 2]> {
    let top = g.iter().cloned().fold(0.0, f64::max);
    let mut peaks: Vec<[f64; 2]> = Vec::new();
    let mut dip = f64::INFINITY;
    for k in 1..g.len().saturating_sub(1) {
        dip = dip.min(g[k]);
        if !(g[k] >= g[k - 1] && g[k] > g[k + 1] && g[k] >= 0.3 * top && top > 0.0) {
            continue;
        }
        match peaks.last_mut() {
            Some(last) if dip >= 0.7 * last[1].min(g[k]) => {
                if g[k] > last[1] {
                    *last = [t[k], g[k]];
                    dip = f64::INFINITY;
                }
            }
            _ => {
                peaks.push([t[k], g[k]]);
                dip = f64::INFINITY;
            }
        }
    }
    peaks
}

/// Builds the coupling of a configuration: the scene (on the `fine` level's bed at that
/// level) from the bed folder when it holds it, else settled (and kept there).
pub fn coupling(cfg: &LandingConfig) -> Result<Coupling, String> {
    cfg.validate()?;
    let params = cfg.scene_params();
    let pool = World::make_pool(cfg.threads).map_err(|e| e.to_string())?;
    let dir = cfg.beds.as_deref();
    let (world, spec) = pool
        .install(|| catalog::build_keeping(&cfg.scene, &params, dir, cfg.fidelity.bed()))
        .map_err(|e| format!("scene '{}': {e}", cfg.scene))?;
    let mut c = Coupling::new(world, spec).map_err(|e| format!("scene '{}': {e}", cfg.scene))?;
    c.set_pool(Some(pool));
    if cfg.sleep.is_some() {
        c.set_sleep(cfg.sleep).map_err(|e| format!("sleep: {e}"))?;
    }
    if cfg.two_rate.is_some() {
        c.set_two_rate(cfg.two_rate)
            .map_err(|e| format!("two-rate stepping: {e}"))?;
    }
    Ok(c)
}

/// Builds the model of a configuration at its fidelity level: [`coupling`] for the DEM,
/// the scene's analytic counterpart otherwise.
pub fn model(cfg: &LandingConfig) -> Result<Model, String> {
    cfg.validate()?;
    match cfg.fidelity {
        Level::Analytic => {
            Model::build(Level::Analytic, &cfg.scene, &cfg.scene_params(), None, None)
                .map_err(|e| format!("scene '{}' (analytic): {e}", cfg.scene))
        }
        level => coupling(cfg).map(|c| Model::Dem(Box::new(c), level)),
    }
}

/// Runs a landing on `c` (fresh from [`model`] or [`coupling`]); `progress` sees each sample.
pub fn land(
    cfg: &LandingConfig,
    c: impl Into<Model>,
    progress: impl FnMut(&Sample),
) -> Result<Landing, String> {
    land_on(cfg, &mut c.into(), progress)
}

/// [`land`] on a model the caller keeps, to look at its state afterwards (the world's
/// particles, the bodies).
pub fn land_on(
    cfg: &LandingConfig,
    c: &mut Model,
    mut progress: impl FnMut(&Sample),
) -> Result<Landing, String> {
    land_watching(cfg, c, |s, _| {
        progress(s);
        Ok(())
    })
}

/// Height of the tallest buffer of a model's lander, m (0 without one): the DEM scene's
/// buffer specs, the analytic level's crush law.
pub fn buffer_height(c: &Model) -> f64 {
    match c {
        Model::Analytic { legs, .. } => legs
            .iter()
            .filter_map(|l| l.params().buffer.as_ref().map(|b| b.height))
            .fold(0.0, f64::max),
        Model::Dem(d, _) => d
            .spec()
            .buffers
            .iter()
            .map(|b| b.height)
            .fold(0.0, f64::max),
    }
}

/// [`land_on`] with a watcher that sees the model after each step as well as the sample
/// (to write frames of its particles, or keep a section of the bed); an error it returns
/// stops the landing with that error.
pub fn land_watching(
    cfg: &LandingConfig,
    c: &mut Model,
    mut watch: impl FnMut(&Sample, &Model) -> Result<(), String>,
) -> Result<Landing, String> {
    cfg.validate()?;
    let spec = c.spec().clone();
    // Measured before the landing throws grains up.
    let bed = match &*c {
        Model::Dem(d, _) => BedGeometry::of(d.world(), d.spec()),
        _ => None,
    };
    let counters = |c: &Model| match c {
        Model::Dem(d, _) => Some(d.world().counters()),
        _ => None,
    };
    // A model that stepped before (its scene's settling) has counted already.
    let before = counters(c);
    let before_groups = match &*c {
        Model::Dem(d, _) => Some(d.rate_groups()),
        _ => None,
    };
    let (mass, inertia) = lander_figures(cfg, &spec);
    let g = [0.0, 0.0, -cfg.gravity];
    let up = spec.surface_normal;
    let mut body = RigidBody {
        mass,
        inertia,
        pos: spec.start_pos,
        rot: spec.start_rot,
        vel: [cfg.vel_h[0], cfg.vel_h[1], -cfg.speed],
        omega: [0.0; 3],
    };
    let start = body;
    let z0 = body.pos[2];
    let weight = mass * G0;
    let n = (cfg.duration / cfg.h).round().max(1.0) as usize;
    let mut samples = Vec::with_capacity(n);
    let mut touched = false;
    let mut still = 0.0;
    let mut ending = Ending::Duration;
    for k in 0..n {
        let t = k as f64 * cfg.h;
        let (pose, twist) = body.pose_twist();
        let out = c
            .do_step(t, cfg.h, &pose, &twist, None)
            .map_err(|e| format!("step at t = {t} s: {e}"))?;
        let w0 = body.omega;
        body.step(cfg.h, out.force, out.torque, g);
        let alpha = scale(sub(body.omega, w0), 1.0 / cfg.h);
        let s = Sample {
            t: (k + 1) as f64 * cfg.h,
            body,
            out,
            overload_g: norm(out.force) / weight,
            angular_acc: norm(alpha),
            alpha,
            kinetic: body.kinetic_energy(),
            potential: mass * cfg.gravity * (body.pos[2] - z0),
        };
        watch(&s, c)?;
        samples.push(s);
        let free = norm(out.force) <= 1e-9 * weight;
        touched |= !free;
        if touched && free && dot(body.vel, up) > 0.0 && !cfg.until_rest {
            ending = Ending::Rebound;
            break;
        }
        if tilt_deg(&body.rot, up) > TIP_OVER_DEG {
            ending = Ending::TippedOver;
            break;
        }
        // At rest: slower than 2 mm/s (and 0.01 rad/s) for 20 ms on end.
        if touched && norm(body.vel) < 2e-3 && norm(body.omega) < 1e-2 {
            still += cfg.h;
            if still >= 0.02 {
                ending = Ending::Rest;
                break;
            }
        } else {
            still = 0.0;
        }
    }
    let counters = counters(c).zip(before).map(|(now, b)| now.since(&b));
    Ok(Landing {
        config: LandingConfig {
            mass: Some(mass),
            ..cfg.clone()
        },
        mass,
        inertia,
        samples,
        ending,
        dem_dt: c.nominal_dt(),
        particles: c.particles(),
        start,
        bed,
        strokes: c.strokes(),
        shares: counters.map(|k| k.shares()),
        engine_s: counters.map_or(0.0, |k| k.total().as_secs_f64()),
        buffer_height_m: buffer_height(c),
        groups: match &*c {
            Model::Dem(d, _) => {
                let mut g = d.rate_groups();
                // Steps taken in the landing, not since the world was built.
                if let Some(b) = before_groups {
                    for (x, y) in g.iter_mut().zip(b) {
                        x.steps = x.steps.saturating_sub(y.steps);
                    }
                }
                g
            }
            _ => Vec::new(),
        },
    })
}

impl Landing {
    /// The summary figures.
    pub fn summary(&self) -> Summary {
        let up = [
            self.config.slope_deg.to_radians().sin(),
            0.0,
            self.config.slope_deg.to_radians().cos(),
        ];
        let mut s = Summary {
            peak_overload_g: 0.0,
            peak_overload_t: 0.0,
            peak_angular_acc_radps2: 0.0,
            peak_angular_acc_t: 0.0,
            stroke_m: 0.0,
            strokes_m: self.strokes.clone(),
            sinkage_m: 0.0,
            rebound_speed_mps: 0.0,
            slide_m: 0.0,
            max_tilt_deg: 0.0,
            coupling_energy_j: 0.0,
            buffer_energy_j: 0.0,
            soil_energy_j: 0.0,
            energy_residual_j: 0.0,
            impact_energy_j: 0.5 * self.mass * norm2(self.start.vel),
            time_s: 0.0,
            overload_peaks: Vec::new(),
        };
        let ts: Vec<f64> = self.samples.iter().map(|x| x.t).collect();
        let gs: Vec<f64> = self.samples.iter().map(|x| x.overload_g).collect();
        s.overload_peaks = overload_peaks(&ts, &gs);
        let mut touched = false;
        let mut contact_at = None;
        let mut before = self.start;
        for x in &self.samples {
            let (dv, dw) = (sub(x.body.vel, before.vel), sub(x.body.omega, before.omega));
            s.coupling_energy_j +=
                0.5 * self.config.h * (dot(x.out.force, dv) + dot(x.out.torque, dw));
            before = x.body;
            s.max_tilt_deg = s.max_tilt_deg.max(tilt_deg(&x.body.rot, up));
            if x.overload_g > s.peak_overload_g {
                s.peak_overload_g = x.overload_g;
                s.peak_overload_t = x.t;
            }
            if x.angular_acc > s.peak_angular_acc_radps2 {
                s.peak_angular_acc_radps2 = x.angular_acc;
                s.peak_angular_acc_t = x.t;
            }
            touched |= x.overload_g > 0.0;
            if touched && contact_at.is_none() {
                contact_at = Some(x.body.pos);
            }
            if touched {
                s.rebound_speed_mps = s.rebound_speed_mps.max(dot(x.body.vel, up));
            }
        }
        if let (Some(l), Some(p0)) = (self.samples.last(), contact_at) {
            let d = sub(l.body.pos, p0);
            s.slide_m = norm(sub(d, scale(up, dot(d, up))));
        }
        if let Some(l) = self.samples.last() {
            s.stroke_m = l.out.stroke;
            s.sinkage_m = l.out.sinkage;
            s.buffer_energy_j = l.out.buffer_energy;
            s.soil_energy_j = l.out.soil_energy;
            s.energy_residual_j = l.out.residual;
            s.time_s = l.t;
        }
        s
    }

    /// Column names of [`Landing::rows`].
    pub const HEADER: &'static [&'static str] = &[
        "t",
        "pos_x",
        "pos_y",
        "pos_z",
        "rot_w",
        "rot_x",
        "rot_y",
        "rot_z",
        "vel_x",
        "vel_y",
        "vel_z",
        "omega_x",
        "omega_y",
        "omega_z",
        "force_x",
        "force_y",
        "force_z",
        "torque_x",
        "torque_y",
        "torque_z",
        "overload_g",
        "angular_acc",
        "stroke",
        "sinkage",
        "kinetic_energy",
        "potential_energy",
        "buffer_energy",
        "soil_energy",
        "energy_residual",
    ];

    /// One row per sample, in the order of [`Landing::HEADER`]; a first row at t = 0 holds
    /// the start state.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        let mut rows = Vec::with_capacity(self.samples.len() + 1);
        let b0 = self.start;
        let mut r = vec![0.0; Self::HEADER.len()];
        r[1..4].copy_from_slice(&b0.pos);
        let q = b0.rot.coords;
        r[4..8].copy_from_slice(&[q[3], q[0], q[1], q[2]]);
        r[8..11].copy_from_slice(&b0.vel);
        r[11..14].copy_from_slice(&b0.omega);
        r[24] = b0.kinetic_energy();
        rows.push(r);
        for s in &self.samples {
            let b = &s.body;
            let q = b.rot.coords; // (x, y, z, w)
            rows.push(vec![
                s.t,
                b.pos[0],
                b.pos[1],
                b.pos[2],
                q[3],
                q[0],
                q[1],
                q[2],
                b.vel[0],
                b.vel[1],
                b.vel[2],
                b.omega[0],
                b.omega[1],
                b.omega[2],
                s.out.force[0],
                s.out.force[1],
                s.out.force[2],
                s.out.torque[0],
                s.out.torque[1],
                s.out.torque[2],
                s.overload_g,
                s.angular_acc,
                s.out.stroke,
                s.out.sinkage,
                s.kinetic,
                s.potential,
                s.out.buffer_energy,
                s.out.soil_energy,
                s.out.residual,
            ]);
        }
        rows
    }

    /// Writes `landing.csv` into `dir` (the command line draws `landing.png` beside it).
    pub fn write(&self, dir: &Path) -> Result<(), String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let csv = dir.join("landing.csv");
        crate::output::csv::write_table(&csv, Self::HEADER, self.rows())
            .map_err(|e| format!("{}: {e}", csv.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overload_peaks_reads_one_or_two() {
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 1e-3).collect();
        let bump = |t: f64, c: f64, w: f64| (-((t - c) / w).powi(2)).exp();
        let one: Vec<f64> = t.iter().map(|&x| 50.0 * bump(x, 0.05, 0.01)).collect();
        let p = overload_peaks(&t, &one);
        assert_eq!(p.len(), 1);
        assert!((p[0][0] - 0.05).abs() < 1e-9 && (p[0][1] - 50.0).abs() < 1e-9);
        // Two peaks, the second larger, a deep dip between, ripple on the first.
        let two: Vec<f64> = t
            .iter()
            .map(|&x| {
                20.0 * bump(x, 0.04, 0.01)
                    + 30.0 * bump(x, 0.12, 0.01)
                    + 0.5 * (x * 2000.0).sin().max(0.0) * bump(x, 0.04, 0.01)
            })
            .collect();
        let p = overload_peaks(&t, &two);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0][0] < p[1][0] && p[1][1] > p[0][1]);
        assert!((p[1][0] - 0.12).abs() < 2e-3);
        assert!(overload_peaks(&t, &vec![0.0; t.len()]).is_empty());
    }
}
