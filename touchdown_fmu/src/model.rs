//! Touchdown's model behind the FMI boundary: its parameters and inputs, the landing model
//! (DEM coupling or analytic level, by the `fidelity` parameter) built from them, and the
//! worker threads it runs on.

use std::ffi::CString;
use std::time::Instant;

use fmi2_export::ctypes::{fmi2Status, fmi2String};
use fmi2_export::envelope::Clock;
use fmi2_export::machine::bits::INITIALIZATION_MODE;
use fmi2_export::{Context, Fail, Res};
use nalgebra::{Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};
use touchdown::coupling::{Outputs, Pose, SlowPeriod, Twist, TwistRate};
use touchdown::engine::EngineError;
use touchdown::fidelity::{FullScale, Level, Model};
use touchdown::scene::bed_folder::{self, BedFolders};
use touchdown::scene::catalog::{self, SceneParams};
use touchdown::scene::similitude::Similitude;

use crate::pool::JoinedPool;
use crate::variables::{self as vars, Slot, Start, Variable};

/// How often a long scene build (a bed settle) says how long it has run.
const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_secs(5);

/// The parameters of an instance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Params {
    /// Scene name.
    pub scene: String,
    /// Fidelity item value.
    pub fidelity: i32,
    /// Terrain slope, deg.
    pub slope: f64,
    /// Gravity, m/s2.
    pub gravity: f64,
    /// Random seed.
    pub seed: i32,
    /// Worker threads (0: all cores; the start value is 2).
    pub threads: i32,
    /// The bed cache's folder (empty: the default, [`touchdown::scene::bed_folder::cache_folder`]).
    pub beds: String,
    /// Two-rate stepping's period (1: off, 0: automatic).
    pub two_rate: i32,
}

impl Default for Params {
    fn default() -> Self {
        let mut p = Self {
            scene: String::new(),
            fidelity: 0,
            slope: 0.0,
            gravity: 0.0,
            seed: 0,
            threads: 0,
            beds: String::new(),
            two_rate: 1,
        };
        // The start values come from the one table, so they cannot drift from the XML.
        for v in vars::VARIABLES {
            match (v.slot, v.start) {
                (Slot::Scene, Start::String(s)) => p.scene = s.into(),
                (Slot::Fidelity, Start::Integer(i)) => p.fidelity = i,
                (Slot::Slope, Start::Real(x)) => p.slope = x,
                (Slot::Gravity, Start::Real(x)) => p.gravity = x,
                (Slot::Seed, Start::Integer(i)) => p.seed = i,
                (Slot::Threads, Start::Integer(i)) => p.threads = i,
                (Slot::Beds, Start::String(s)) => p.beds = s.into(),
                (Slot::TwoRate, Start::Integer(i)) => p.two_rate = i,
                _ => {}
            }
        }
        p
    }
}

/// The inputs' start values for an instance of `scene`: the table's, with the lander where
/// that scene starts it (a variant's XML says the same, [`vars::start_z`]).
fn start_inputs(scene: &str) -> Result<[f64; 13], String> {
    let mut x = [0.0; 13];
    for v in vars::VARIABLES {
        if let (Slot::Input(i), Start::Real(s)) = (v.slot, v.start) {
            x[i] = s;
        }
    }
    x[2] = vars::start_z(scene)?;
    Ok(x)
}

/// What a saved FMU state holds of the model (the framework's envelope adds the instance's
/// state and clock).
#[derive(Serialize, Deserialize)]
struct Saved {
    params: Params,
    built_for: Option<Params>,
    inputs: [f64; 13],
    rates: [f64; 13],
    /// [`Model::save`] (tagged with its level), once the scene is built.
    model: Option<Vec<u8>>,
    /// The built scene's length scale, where it is a scaled model driven at full scale.
    length_scale: Option<f64>,
}

/// Touchdown.fmu's model.
pub struct Touchdown {
    p: Params,
    scene_c: CString,
    beds_c: CString,
    inputs: [f64; 13],
    rates: [f64; 13],
    model: Option<Model>,
    /// A scaled model's full-scale face: the master's inputs and the model's outputs are
    /// full-scale, the model runs at its own scale.
    scale: Option<FullScale>,
    built_for: Option<Params>,
    // Declared last so it drops after the model (see JoinedPool's Drop).
    pool: Option<JoinedPool>,
}

impl Drop for Touchdown {
    fn drop(&mut self) {
        self.model = None;
        self.pool = None;
    }
}

impl Touchdown {
    /// The parameters' start values: the variable table's, with the `scene` a packaged FMU
    /// names in resources/default_scene.txt (the packager writes it where the FMU's
    /// modelDescription.xml gives another scene, as the cross-check layout does).
    fn start_params(resources: Option<&std::path::Path>) -> Result<Params, String> {
        let mut p = Params::default();
        if let Some(r) = resources {
            if let Ok(text) = std::fs::read_to_string(r.join("default_scene.txt")) {
                let scene = text.trim();
                if !vars::SCENES.contains(&scene) {
                    return Err(format!(
                        "resources/default_scene.txt names '{scene}', which is not a built-in scene"
                    ));
                }
                p.scene = scene.to_string();
            }
        }
        Ok(p)
    }

    /// The scene's parameters, and its similitude where it is a scaled model.
    fn scene_params(&self) -> Res<(SceneParams, Option<Similitude>)> {
        let sc = catalog::scene(&self.p.scene)
            .map_err(|e| Fail::error(scene_error(&self.p.scene, e)))?;
        check_fidelity(self.p.fidelity).map_err(Fail::error)?;
        let p = SceneParams {
            seed: self.p.seed as u64,
            slope_deg: self.p.slope,
            gravity: self.p.gravity,
            bed_scale: 1.0,
        };
        Ok((p, sc.similitude))
    }

    fn ensure_built(&mut self, ctx: &Context, func: &str) -> Res {
        if self.model.is_some() && self.built_for.as_ref() == Some(&self.p) {
            return Ok(());
        }
        let (params, similitude) = self.scene_params()?;
        let level = level_of(self.p.fidelity).map_err(Fail::error)?;
        self.model = None;
        self.scale = None;
        let threads = self.p.threads as usize;
        if self.pool.as_ref().map(|p| p.threads) != Some(threads) {
            self.pool = None;
            self.pool = Some(JoinedPool::new(threads, ctx.log_id).map_err(Fail::error)?);
        }
        let pool = self.pool.as_ref().unwrap().arc();
        // The beds the FMU ships first (read only), then the bed cache, where a bed settled
        // for want of one is kept for every later instance and process.
        let shipped = ctx.resources().map(|r| r.join("beds"));
        let cache = bed_folder::cache_folder(Some(&self.p.beds));
        if cache.is_none() {
            log::warn!(
                "no folder for the bed cache (the `beds` parameter and {} are empty, and there \
                 is no home folder): a bed the FMU does not ship is settled again by every \
                 instance; set `beds` to a writable folder",
                bed_folder::ENV_VAR
            );
        }
        let t0 = Instant::now();
        if level == Level::Fine {
            ctx.event(&format!(
                "scene '{}' at fidelity 'fine': the study's graded bed is settled once, tens \
                 of minutes for the 0.1 m footprint, and kept in the bed cache ({}), unless \
                 resources/beds or the cache holds it (a bed file `touchdown land --fidelity \
                 fine` writes)",
                self.p.scene,
                folder_text(cache.as_deref())
            ));
        }
        if level != Level::Fine && level != Level::Analytic && catalog::is_file(&self.p.scene) {
            ctx.event(&format!(
                "scene file '{}': the FMU ships the built-in scenes' beds only, so a bed this \
                 file names or lays out is settled once (seconds for the tiny beds, minutes \
                 for large ones) and kept in the bed cache ({})",
                self.p.scene,
                folder_text(cache.as_deref())
            ));
        }
        // Settling runs rayon loops: inside our pool, never rayon's global one, whose threads
        // would outlive the library.
        // On a helper thread, so that the settle's progress reaches the importer's logger
        // from the calling thread while it runs, not all at once when it is over.
        let scene = self.p.scene.clone();
        let what = format!("building scene '{scene}' at fidelity '{level}'");
        let mut m = ctx
            .run_reporting(func, &what, PROGRESS_EVERY, || {
                let beds = BedFolders {
                    shipped: shipped.as_deref(),
                    cache: cache.as_deref(),
                };
                Model::build_in(level, &scene, &params, beds, Some(pool))
            })
            .map_err(|e| Fail::error(format!("scene '{}' ({level}): {e}", self.p.scene)))?;
        let period = match self.p.two_rate {
            1 => None,
            0 => Some(SlowPeriod::Auto),
            p => Some(SlowPeriod::Steps(p as u32)),
        };
        if let (Some(p), Model::Dem(c, _)) = (period, &mut m) {
            c.set_two_rate(Some(p)).map_err(|e| {
                Fail::error(format!(
                    "scene '{}' ({level}): two_rate = {}: {e}",
                    self.p.scene, self.p.two_rate
                ))
            })?;
            for g in c.rate_groups() {
                ctx.event(&format!(
                    "step group '{}': {} particles at {:.3e} s, bound by {}",
                    g.group, g.particles, g.step_s, g.binds
                ));
            }
        }
        ctx.event(&format!(
            "scene '{}' at fidelity '{level}' ready in {:.2} s: {} particles, inner step {:.3e} s, {} worker threads",
            self.p.scene,
            t0.elapsed().as_secs_f64(),
            m.particles(),
            m.nominal_dt(),
            self.pool.as_ref().unwrap().arc().current_num_threads()
        ));
        if let Some(s) = similitude {
            ctx.event(&format!(
                "scene '{}' is a {}-scale Froude model driven at full scale: inputs, time and \
                 outputs are the full-size lander's (lengths x{}, times and speeds x{}, \
                 forces x{}, torques and energies x{}, from the model's)",
                self.p.scene,
                s.length_scale,
                s.length(1.0),
                s.time(1.0),
                s.force(1.0),
                s.energy(1.0)
            ));
        }
        self.model = Some(m);
        self.scale = similitude.map(FullScale);
        self.built_for = Some(self.p.clone());
        Ok(())
    }

    fn outputs(&mut self, ctx: &Context, func: &str) -> Res<Outputs> {
        if ctx.state() == INITIALIZATION_MODE {
            self.ensure_built(ctx, func)?;
        }
        let o = self.model.as_ref().map(|c| c.outputs()).unwrap_or_default();
        Ok(match &self.scale {
            Some(s) => s.outputs(&o),
            None => o,
        })
    }

    /// Panics on a worker thread of the instance's pool (for the panic test).
    #[doc(hidden)]
    pub fn panic_in_pool(&self) {
        if let Some(p) = &self.pool {
            p.arc().install(|| {
                use rayon::prelude::*;
                (0..64).into_par_iter().for_each(|k| {
                    if k == 63 {
                        panic!("deliberate test panic on a worker");
                    }
                })
            });
        }
    }
}

impl fmi2_export::Model for Touchdown {
    type Slot = Slot;

    fn description() -> &'static fmi2_export::xml::Description<Slot> {
        &vars::DESCRIPTION
    }

    const STATE_MAGIC: &'static [u8; 8] = b"TDFMUST\0";
    /// 2: the model's bytes carry its fidelity level. 4: a coupling books each of its
    /// buffers. 5: the framework's envelope (state and clock in the header). 6: the
    /// parameters hold `beds`. 7: and `two_rate` (and the world snapshot its two-rate state).
    /// 8: the length scale of a scaled model driven at full scale.
    const STATE_VERSION: u32 = 8;
    const USES_RESOURCES: bool = true;

    fn accepts_guid(guid: &str) -> bool {
        vars::known_guid(guid)
    }

    fn instantiate(ctx: &Context) -> Result<Self, String> {
        let p = Self::start_params(ctx.resources())?;
        let inputs = start_inputs(&p.scene)?;
        Ok(Self {
            scene_c: CString::new(p.scene.clone()).unwrap(),
            beds_c: CString::new(p.beds.clone()).unwrap(),
            p,
            inputs,
            rates: [0.0; 13],
            model: None,
            scale: None,
            built_for: None,
            pool: None,
        })
    }

    /// Builds the scene (if a read during initialization has not already).
    fn exit_initialization_mode(&mut self, ctx: &Context) -> Res {
        self.ensure_built(ctx, "fmi2ExitInitializationMode")
    }

    /// Back to the start values (the thread pool is kept; the scene is built again at
    /// initialization).
    fn reset(&mut self, ctx: &Context) -> Res {
        let p = Self::start_params(ctx.resources()).map_err(Fail::error)?;
        let inputs = start_inputs(&p.scene).map_err(Fail::error)?;
        self.model = None;
        self.scale = None;
        self.built_for = None;
        self.scene_c = CString::new(p.scene.clone()).unwrap();
        self.beds_c = CString::new(p.beds.clone()).unwrap();
        self.p = p;
        self.inputs = inputs;
        self.rates = [0.0; 13];
        ctx.event("fmi2Reset: back to the instantiated state");
        Ok(())
    }

    fn get_real(&mut self, ctx: &Context, vars: &[&Variable], out: &mut [f64]) -> Res {
        let mut outs = None;
        for (k, v) in vars.iter().enumerate() {
            out[k] = match v.slot {
                Slot::Input(i) => self.inputs[i],
                Slot::RealOutput(i) => {
                    if outs.is_none() {
                        outs = Some(self.outputs(ctx, "fmi2GetReal")?);
                    }
                    vars::real_outputs(outs.as_ref().unwrap())[i]
                }
                Slot::Slope => self.p.slope,
                Slot::Gravity => self.p.gravity,
                _ => unreachable!("the table gives Real slots only to Reals"),
            };
        }
        Ok(())
    }

    fn get_integer(&mut self, ctx: &Context, vars: &[&Variable], out: &mut [i32]) -> Res {
        let mut outs = None;
        for (k, v) in vars.iter().enumerate() {
            out[k] = match v.slot {
                Slot::IntegerOutput(i) => {
                    if outs.is_none() {
                        outs = Some(self.outputs(ctx, "fmi2GetInteger")?);
                    }
                    vars::integer_outputs(outs.as_ref().unwrap())[i]
                }
                Slot::Fidelity => self.p.fidelity,
                Slot::Seed => self.p.seed,
                Slot::Threads => self.p.threads,
                Slot::TwoRate => self.p.two_rate,
                _ => unreachable!("the table gives Integer slots only to Integers"),
            };
        }
        Ok(())
    }

    /// Pointers into strings the model keeps until the value changes.
    fn get_string(&mut self, _ctx: &Context, vars: &[&Variable], out: &mut [fmi2String]) -> Res {
        for (k, v) in vars.iter().enumerate() {
            out[k] = match v.slot {
                Slot::Scene => self.scene_c.as_ptr(),
                Slot::Beds => self.beds_c.as_ptr(),
                _ => unreachable!("the table gives String slots only to Strings"),
            };
        }
        Ok(())
    }

    fn set_real(&mut self, _ctx: &Context, vars: &[&Variable], values: &[f64]) -> Res {
        for (v, &x) in vars.iter().zip(values) {
            match v.slot {
                Slot::Input(i) => self.inputs[i] = x,
                Slot::Slope => self.p.slope = x,
                Slot::Gravity => self.p.gravity = x,
                _ => unreachable!("the table gives Real slots only to Reals"),
            }
        }
        Ok(())
    }

    fn set_integer(&mut self, _ctx: &Context, vars: &[&Variable], values: &[i32]) -> Res {
        for (v, &x) in vars.iter().zip(values) {
            match v.slot {
                Slot::Fidelity => self.p.fidelity = x,
                Slot::Seed => self.p.seed = x,
                Slot::Threads => self.p.threads = x,
                Slot::TwoRate => self.p.two_rate = x,
                _ => unreachable!("the table gives Integer slots only to Integers"),
            }
        }
        Ok(())
    }

    fn set_string(&mut self, _ctx: &Context, vars: &[&Variable], values: &[String]) -> Res {
        let mut todo = Vec::with_capacity(vars.len());
        for (v, x) in vars.iter().zip(values) {
            if v.slot == Slot::Scene {
                // A scene file is read (and checked) now, so a bad one fails at the call
                // that names it; it is read again when the scene is built.
                catalog::scene(x).map_err(|e| Fail::error(scene_error(x, e)))?;
            }
            let c = CString::new(x.clone())
                .map_err(|_| Fail::error(format!("{} contains NUL", v.name)))?;
            todo.push((v.slot, c, x.clone()));
        }
        // All or nothing: a refused value leaves every variable of the call as it was.
        for (slot, c, x) in todo {
            match slot {
                Slot::Scene => {
                    self.scene_c = c;
                    self.p.scene = x;
                }
                Slot::Beds => {
                    self.beds_c = c;
                    self.p.beds = x;
                }
                _ => unreachable!("the table gives String slots only to Strings"),
            }
        }
        Ok(())
    }

    /// First derivatives of the velocity inputs make the twist change linearly over the
    /// next step; those of the pose inputs are accepted and unused, since within a step the
    /// pose follows the velocity inputs.
    fn set_input_derivatives(&mut self, _ctx: &Context, vars: &[&Variable], values: &[f64]) -> Res {
        for (v, &x) in vars.iter().zip(values) {
            if let Slot::Input(i) = v.slot {
                self.rates[i] = x;
            }
        }
        Ok(())
    }

    /// Moves the lander over [t, t + h] and sub-cycles the engine.
    fn do_step(&mut self, ctx: &Context, t: f64, h: f64) -> Res {
        let tol = fmi2_export::exports::step_tolerance(t);
        let start_time = ctx.clock().start_time;
        let x = &self.inputs;
        // An SSP master (fmpy 0.3.32's) sets every input from its connector, all 0.0, before
        // the first step and exchanges values only after it: thirteen exact zeros at the
        // first communication point are no pose but "nothing arrived yet". That step holds
        // the lander at rest at its start pose and answers fmi2Warning; any other
        // non-unit quaternion stays an error.
        let unset = x.iter().all(|&v| v == 0.0) && (t - start_time).abs() <= tol;
        let q = Quaternion::new(x[3], x[4], x[5], x[6]);
        let len = q.norm();
        if !unset && (len.is_nan() || (len - 1.0).abs() > 1e-3) {
            return Err(Fail::error(format!(
                "lander.rot = ({}, {}, {}, {}) has length {len}, not 1: the orientation must be a unit quaternion (w = 1 for none)",
                x[3], x[4], x[5], x[6]
            )));
        }
        let pose = Pose {
            pos: [x[0], x[1], x[2]],
            rot: UnitQuaternion::from_quaternion(q),
        };
        let twist = Twist {
            vel: [x[7], x[8], x[9]],
            omega: [x[10], x[11], x[12]],
        };
        let r = &self.rates;
        let rate = TwistRate {
            acc: [r[7], r[8], r[9]],
            alpha: [r[10], r[11], r[12]],
        };
        let c = self
            .model
            .as_mut()
            .ok_or_else(|| Fail::error("the scene is not built (internal error)"))?;
        let t0 = Instant::now();
        let res = match (&self.scale, unset) {
            (None, true) => c.hold_at_start(t, h),
            (None, false) => c.do_step(t, h, &pose, &twist, Some(&rate)),
            (Some(s), true) => s.hold_at_start(c, t, h),
            (Some(s), false) => s.do_step(c, t, h, &pose, &twist, Some(&rate)),
        };
        let o = res.map_err(|e| match e {
            // Refused before anything changed, and a shorter step is taken: the master can
            // retry from t (fmi2LastSuccessfulTime) with a smaller step.
            EngineError::StepTooLong(m) => Fail::discard(format!(
                "step at t = {t} s not taken: {m}; the instance stays at t = {t} s, retry with a shorter step"
            )),
            // Anything else failed inside the engine's sub-steps, with the world already
            // moved: the instance cannot go on (restore an FMU state or reset).
            e => Fail::error(format!("step at t = {t} s: {e}")),
        })?;
        self.rates = [0.0; 13];
        if ctx.logging(vars::LOG_DEM) {
            ctx.log(
                fmi2Status::fmi2OK,
                vars::LOG_DEM,
                &format!(
                    "t = {:.6} s: {} DEM steps in {:.3} ms, force ({:.4e}, {:.4e}, {:.4e}) N, sinkage {:.3e} m, energy residual {:.3e} J",
                    t + h,
                    o.substeps,
                    t0.elapsed().as_secs_f64() * 1e3,
                    o.force[0],
                    o.force[1],
                    o.force[2],
                    o.sinkage,
                    o.residual
                ),
            );
        }
        if unset {
            return Err(Fail::warning(format!("all inputs are 0 at the first communication point t = {t} s (lander.rot = 0 is no orientation: inputs not exchanged yet?); the lander was held at rest at its start pose for this step")));
        }
        Ok(())
    }

    fn save(&self, _ctx: &Context) -> Vec<u8> {
        postcard::to_allocvec(&Saved {
            params: self.p.clone(),
            built_for: self.built_for.clone(),
            inputs: self.inputs,
            rates: self.rates,
            model: self.model.as_ref().map(|c| c.save()),
            length_scale: self.scale.map(|s| s.0.length_scale),
        })
        .expect("FMU state serializes")
    }

    /// The whole saved model, parameters and level included, or nothing changes.
    fn restore(&mut self, ctx: &Context, _clock: &Clock, bytes: &[u8]) -> Res {
        let s: Saved = postcard::from_bytes(bytes)
            .map_err(|e| Fail::error(format!("FMU state payload unreadable: {e}")))?;
        // A state carries its level's model and every parameter: the instance takes them
        // all (its fidelity too), as the master saved them.
        let level = level_of(s.params.fidelity).map_err(Fail::error)?;
        let mut model = match &s.model {
            Some(b) => {
                Some(Model::restore(b, level).map_err(|e| Fail::error(format!("FMU state: {e}")))?)
            }
            None => None,
        };
        let scale = match s.length_scale {
            Some(l) => Some(FullScale(
                Similitude::new(l).map_err(|e| Fail::error(format!("FMU state: {e}")))?,
            )),
            None => None,
        };
        if let Some(c) = model.as_mut() {
            if self.pool.is_none() {
                self.pool = Some(
                    JoinedPool::new(s.params.threads as usize, ctx.log_id).map_err(Fail::error)?,
                );
            }
            c.set_pool(Some(self.pool.as_ref().unwrap().arc()));
        }
        self.scene_c =
            CString::new(s.params.scene.clone()).map_err(|_| Fail::error("scene contains NUL"))?;
        self.beds_c =
            CString::new(s.params.beds.clone()).map_err(|_| Fail::error("beds contains NUL"))?;
        self.model = model;
        self.scale = scale;
        self.p = s.params;
        self.built_for = s.built_for;
        self.inputs = s.inputs;
        self.rates = s.rates;
        Ok(())
    }
}

fn folder_text(f: Option<&std::path::Path>) -> String {
    f.map_or_else(|| "none".into(), |d| d.display().to_string())
}

fn scene_error(name: &str, e: touchdown::engine::EngineError) -> String {
    match e {
        touchdown::engine::EngineError::InvalidParameter(m) if catalog::is_file(name) => m,
        _ => format!(
            "unknown scene '{name}': the built-in scenes are {}, or give a scene file's path \
             (ending in .toml; relative paths start from the importer's working directory)",
            vars::SCENES.join(", ")
        ),
    }
}

fn check_fidelity(x: i32) -> Result<(), String> {
    if !vars::FIDELITY_ITEMS.iter().any(|(_, v, _)| *v == x) {
        let items: Vec<_> = vars::FIDELITY_ITEMS
            .iter()
            .map(|(n, v, _)| format!("{v} {n}"))
            .collect();
        return Err(format!(
            "fidelity = {x} is not an item of Fidelity ({})",
            items.join(", ")
        ));
    }
    Ok(())
}

/// The level of a `fidelity` value that this build runs.
fn level_of(x: i32) -> Result<Level, String> {
    check_fidelity(x)?;
    Level::from_value(x).ok_or_else(|| format!("fidelity = {x} has no level (internal error)"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fidelity_messages_name_the_level() {
        assert!(check_fidelity(9).unwrap_err().contains("not an item"));
        assert!(
            check_fidelity(1).is_ok() && check_fidelity(2).is_ok() && check_fidelity(3).is_ok()
        );
        // The FMU's items are the ladder's levels, value for value.
        for (name, v, _) in vars::FIDELITY_ITEMS {
            assert_eq!(Level::from_value(*v).map(|l| l.name()), Some(*name));
        }
    }
}
