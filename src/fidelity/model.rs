//! The switch between levels: one [`Model`] with the coupling's interface, holding either
//! the DEM coupling or the analytic model, built from a scene name and a [`Level`].

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::analytic::AnalyticModel;
use super::level::Level;
use super::scenes::analytic_scene;
use crate::coupling::{Coupling, Outputs, Pose, Twist, TwistRate};
use crate::engine::EngineError;
use crate::scene::bed_folder::BedFolders;
use crate::scene::catalog::{self, SceneParams};
use crate::scene::lander::LanderSpec;

/// A contact model at some level of the ladder.
pub enum Model {
    /// The analytic laws, with the lander they stand for.
    Analytic {
        /// One model per footprint (the four-leg lander has four), their wrenches summed.
        legs: Vec<AnalyticModel>,
        /// The lander of the scene (start pose, surface, footprint).
        spec: Box<LanderSpec>,
    },
    /// The DEM coupling (`coarse`, or `fine` on the study's graded bed), boxed: a world is
    /// far larger than the analytic state.
    Dem(Box<Coupling>, Level),
}

impl From<Coupling> for Model {
    fn from(c: Coupling) -> Self {
        Model::Dem(Box::new(c), Level::Coarse)
    }
}

#[derive(Serialize, Deserialize)]
struct Saved {
    level: Level,
    /// The analytic model's lander (the coupling saves its own).
    spec: Option<LanderSpec>,
    inner: Vec<u8>,
}

const MAGIC: &[u8; 8] = b"TDMODEL\0";

impl Model {
    /// The analytic level: `model` standing for the lander of `spec`.
    pub fn analytic(model: AnalyticModel, spec: LanderSpec) -> Self {
        Self::analytic_legs(vec![model], spec)
    }

    /// The analytic level of a lander on several footprints, one model each (their pads
    /// placed by [`super::AnalyticParams::pad_offset`]; torques are about the lander's
    /// origin, so the wrenches add).
    pub fn analytic_legs(legs: Vec<AnalyticModel>, spec: LanderSpec) -> Self {
        assert!(!legs.is_empty(), "an analytic model has a footprint");
        Model::Analytic {
            legs,
            spec: Box::new(spec),
        }
    }

    /// Scene `name` at `level`: the DEM scene (its bed read from the cache folder `beds` or
    /// settled and kept there, its loops on `pool`) or its analytic counterpart; `fine` is
    /// the DEM scene on the study's graded bed ([`catalog::build_at`]).
    pub fn build(
        level: Level,
        name: &str,
        p: &SceneParams,
        beds: Option<&Path>,
        pool: Option<Arc<rayon::ThreadPool>>,
    ) -> Result<Self, EngineError> {
        Self::build_in(level, name, p, BedFolders::cache(beds), pool)
    }

    /// [`Model::build`] with the bed looked for in the shipped beds, then the cache
    /// ([`crate::scene::bed_cache::lookup`]).
    pub fn build_in(
        level: Level,
        name: &str,
        p: &SceneParams,
        beds: BedFolders,
        pool: Option<Arc<rayon::ThreadPool>>,
    ) -> Result<Self, EngineError> {
        match level {
            Level::Analytic => {
                let (params, spec) = analytic_scene(name, p)?;
                let legs = params
                    .into_iter()
                    .map(AnalyticModel::new)
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(Model::analytic_legs(legs, spec))
            }
            Level::Coarse | Level::Fine => {
                let build = || catalog::build_in(name, p, beds, level.bed());
                let (world, spec) = match &pool {
                    Some(pl) => pl.install(build)?,
                    None => build()?,
                };
                let mut c = Coupling::new(world, spec)?;
                c.set_pool(pool);
                Ok(Model::Dem(Box::new(c), level))
            }
        }
    }

    /// The level this model runs.
    pub fn level(&self) -> Level {
        match self {
            Model::Analytic { .. } => Level::Analytic,
            Model::Dem(_, level) => *level,
        }
    }

    /// The lander the model couples to.
    pub fn spec(&self) -> &LanderSpec {
        match self {
            Model::Analytic { spec, .. } => spec,
            Model::Dem(c, _) => c.spec(),
        }
    }

    /// One step held at rest at the start pose that does not start the landing, as
    /// [`Coupling::hold_at_start`]; the analytic models have no buffer to launch, so theirs
    /// is a step at rest there.
    pub fn hold_at_start(&mut self, t: f64, h: f64) -> Result<Outputs, EngineError> {
        match self {
            Model::Dem(c, _) => c.hold_at_start(t, h),
            _ => {
                let spec = self.spec();
                let pose = Pose {
                    pos: spec.start_pos,
                    rot: spec.start_rot,
                };
                let still = Twist {
                    vel: [0.0; 3],
                    omega: [0.0; 3],
                };
                self.do_step(t, h, &pose, &still, None)
            }
        }
    }

    /// One communication step, as [`Coupling::do_step`] and [`AnalyticModel::do_step`].
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        pose: &Pose,
        twist: &Twist,
        rate: Option<&TwistRate>,
    ) -> Result<Outputs, EngineError> {
        match self {
            Model::Analytic { legs, .. } => {
                // All legs or none: a refusal leaves every leg as it was.
                let before = legs.clone();
                let mut outs = Vec::with_capacity(legs.len());
                for leg in legs.iter_mut() {
                    match leg.do_step(t, h, pose, twist, rate) {
                        Ok(o) => outs.push(o),
                        Err(e) => {
                            *legs = before;
                            return Err(e);
                        }
                    }
                }
                Ok(sum_legs(&outs))
            }
            Model::Dem(c, _) => c.do_step(t, h, pose, twist, rate),
        }
    }

    /// Outputs of the last step.
    pub fn outputs(&self) -> Outputs {
        match self {
            Model::Analytic { legs, .. } => {
                sum_legs(&legs.iter().map(|l| l.outputs()).collect::<Vec<_>>())
            }
            Model::Dem(c, _) => c.outputs(),
        }
    }

    /// Each buffer's deepest crush so far, m (one per leg with a buffer; empty without one).
    pub fn strokes(&self) -> Vec<f64> {
        match self {
            Model::Analytic { legs, .. } => legs
                .iter()
                .filter(|l| l.params().buffer.is_some())
                .map(|l| l.outputs().stroke)
                .collect(),
            Model::Dem(c, _) => c.strokes(),
        }
    }

    /// End of the last step, s.
    pub fn time(&self) -> f64 {
        match self {
            Model::Analytic { legs, .. } => legs[0].time(),
            Model::Dem(c, _) => c.time(),
        }
    }

    /// The longest inner step, s: the DEM step, or the analytic sub-step limit.
    pub fn nominal_dt(&self) -> f64 {
        match self {
            Model::Analytic { legs, .. } => legs[0].params().dt_max,
            Model::Dem(c, _) => c.nominal_dt(),
        }
    }

    /// Particles in the DEM world (0 at the analytic level).
    pub fn particles(&self) -> usize {
        match self {
            Model::Analytic { .. } => 0,
            Model::Dem(c, _) => c.world().particles().len(),
        }
    }

    /// Runs the DEM's parallel loops on `pool` (nothing to do at the analytic level).
    pub fn set_pool(&mut self, pool: Option<Arc<rayon::ThreadPool>>) {
        if let Model::Dem(c, _) = self {
            c.set_pool(pool);
        }
    }

    /// The complete state, tagged with its level.
    pub fn save(&self) -> Vec<u8> {
        let saved = match self {
            Model::Analytic { legs, spec } => Saved {
                level: Level::Analytic,
                spec: Some((**spec).clone()),
                inner: postcard::to_allocvec(&legs.iter().map(|l| l.save()).collect::<Vec<_>>())
                    .expect("leg states serialize"),
            },
            Model::Dem(c, level) => Saved {
                level: *level,
                spec: None,
                inner: c.save(),
            },
        };
        let mut out = MAGIC.to_vec();
        out.extend(postcard::to_allocvec(&saved).expect("model state serializes"));
        out
    }

    /// The level a state written by [`Model::save`] holds.
    pub fn saved_level(bytes: &[u8]) -> Result<Level, EngineError> {
        Ok(Self::read(bytes)?.level)
    }

    fn read(bytes: &[u8]) -> Result<Saved, EngineError> {
        if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
            return Err(EngineError::Corrupt("not a Touchdown model state".into()));
        }
        postcard::from_bytes(&bytes[MAGIC.len()..])
            .map_err(|e| EngineError::Corrupt(format!("model state: {e}")))
    }

    /// Restores a state of [`Model::save`] into a model of `level`; a state of another level
    /// is refused with a message naming both (its bytes are another model's).
    pub fn restore(bytes: &[u8], level: Level) -> Result<Self, EngineError> {
        let s = Self::read(bytes)?;
        if s.level != level {
            return Err(EngineError::InvalidParameter(format!(
                "the state was saved at fidelity '{}', it cannot be restored at fidelity '{level}'",
                s.level
            )));
        }
        match s.level {
            Level::Analytic => {
                let legs: Vec<Vec<u8>> = postcard::from_bytes(&s.inner)
                    .map_err(|e| EngineError::Corrupt(format!("analytic legs: {e}")))?;
                if legs.is_empty() {
                    return Err(EngineError::Corrupt(
                        "analytic state has no footprint".into(),
                    ));
                }
                Ok(Model::analytic_legs(
                    legs.iter()
                        .map(|b| AnalyticModel::restore(b))
                        .collect::<Result<Vec<_>, _>>()?,
                    s.spec.ok_or_else(|| {
                        EngineError::Corrupt("analytic state has no lander".into())
                    })?,
                ))
            }
            Level::Coarse | Level::Fine => {
                Ok(Model::Dem(Box::new(Coupling::restore(&s.inner)?), s.level))
            }
        }
    }
}

/// The wrench and diagnostics of several footprints as one lander's: forces, torques
/// (all about the lander's origin) and energies add; the crush and the sinkage are the
/// deepest leg's; the sub-steps the most any leg took.
fn sum_legs(outs: &[Outputs]) -> Outputs {
    let mut s = Outputs::default();
    for o in outs {
        for c in 0..3 {
            s.force[c] += o.force[c];
            s.torque[c] += o.torque[c];
        }
        s.stroke = s.stroke.max(o.stroke);
        s.buffer_energy += o.buffer_energy;
        s.soil_energy += o.soil_energy;
        s.sinkage = s.sinkage.max(o.sinkage);
        s.residual += o.residual;
        s.substeps = s.substeps.max(o.substeps);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::footpad::START_POS;
    use nalgebra::UnitQuaternion;

    fn analytic() -> Model {
        Model::build(
            Level::Analytic,
            "footpad-regolith-tiny",
            &SceneParams::default(),
            None,
            None,
        )
        .unwrap()
    }

    fn descend(m: &mut Model, t0: f64, n: usize) -> Vec<Outputs> {
        let h = 1e-3;
        (0..n)
            .map(|k| {
                let t = t0 + k as f64 * h;
                let pose = Pose {
                    pos: [0.0, 0.0, START_POS[2] - 0.5 * t],
                    rot: UnitQuaternion::identity(),
                };
                let tw = Twist {
                    vel: [0.0, 0.0, -0.5],
                    omega: [0.0; 3],
                };
                m.do_step(t, h, &pose, &tw, None).unwrap()
            })
            .collect()
    }

    /// The analytic model's state (lander included) round-trips through the tagged bytes
    /// and continues bit for bit; the same bytes are refused at another level, by name.
    #[test]
    fn states_carry_their_level() {
        let mut m = analytic();
        assert_eq!(m.level(), Level::Analytic);
        assert_eq!(m.spec().start_pos, START_POS);
        descend(&mut m, 0.0, 8);
        let bytes = m.save();
        assert_eq!(Model::saved_level(&bytes).unwrap(), Level::Analytic);
        let a = descend(&mut m, 0.008, 4);
        let mut r = Model::restore(&bytes, Level::Analytic).unwrap();
        assert_eq!(r.spec(), m.spec());
        assert_eq!(descend(&mut r, 0.008, 4), a);
        assert!(a.last().unwrap().force[2] > 0.0);
        let e = Model::restore(&bytes, Level::Coarse)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("saved at fidelity 'analytic'") && e.contains("'coarse'"),
            "{e}"
        );
        assert!(Model::restore(b"garbage!", Level::Analytic).is_err());
    }

    #[test]
    fn fine_without_a_bed_is_refused_by_name() {
        let e = Model::build(
            Level::Fine,
            "hex-block",
            &SceneParams::default(),
            None,
            None,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("'hex-block' has no regolith bed"), "{e}");
    }
}
