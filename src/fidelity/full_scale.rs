//! A Froude-scaled model driven in full-scale units: a master that flies the full-size
//! lander (the study lander's 1,200 kg at 3.6 m/s) hands its pose, twist and time to the
//! scaled model, and reads the model's wrench and diagnostics back at full scale.
//!
//! The factors are the similitude's ([`Similitude`]): lengths by lambda, times and speeds
//! by lambda^(1/2), angular velocities by lambda^(-1/2), angular accelerations by 1/lambda,
//! accelerations kept; back out, forces by lambda^-3, torques and energies by lambda^-4,
//! lengths by 1/lambda. The orientation, the slope and gravity are the same at both
//! scales. Counts (bonds broken, particles, DEM steps) are the model's.

use super::model::Model;
use crate::coupling::{Outputs, Pose, Twist, TwistRate};
use crate::engine::EngineError;
use crate::scene::similitude::Similitude;

/// The full-scale face of a scaled model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FullScale(pub Similitude);

impl FullScale {
    /// A full-scale time (s) in the model.
    pub fn model_time(&self, t: f64) -> f64 {
        self.0.model_time(t)
    }

    /// A full-scale pose in the model (the world origin is the same point at both scales).
    pub fn model_pose(&self, p: &Pose) -> Pose {
        Pose {
            pos: p.pos.map(|x| self.0.model_length(x)),
            rot: p.rot,
        }
    }

    /// A model pose at full scale (the scene's start pose, for a master to start from).
    pub fn full_pose(&self, p: &Pose) -> Pose {
        Pose {
            pos: p.pos.map(|x| self.0.length(x)),
            rot: p.rot,
        }
    }

    /// A full-scale twist in the model.
    pub fn model_twist(&self, t: &Twist) -> Twist {
        Twist {
            vel: t.vel.map(|v| self.0.model_speed(v)),
            omega: t.omega.map(|w| self.0.model_angular_velocity(w)),
        }
    }

    /// A full-scale rate of the twist in the model.
    pub fn model_rate(&self, r: &TwistRate) -> TwistRate {
        TwistRate {
            acc: r.acc,
            alpha: r.alpha.map(|a| self.0.model_angular_acc(a)),
        }
    }

    /// The model's outputs at full scale.
    pub fn outputs(&self, o: &Outputs) -> Outputs {
        let s = &self.0;
        Outputs {
            force: o.force.map(|f| s.force(f)),
            torque: o.torque.map(|m| s.torque(m)),
            stroke: s.length(o.stroke),
            buffer_energy: s.energy(o.buffer_energy),
            soil_energy: s.energy(o.soil_energy),
            sinkage: s.length(o.sinkage),
            residual: s.energy(o.residual),
            ..*o
        }
    }

    /// [`Model::do_step`] over the full-scale step [t, t + h], in full-scale units.
    pub fn do_step(
        &self,
        model: &mut Model,
        t: f64,
        h: f64,
        pose: &Pose,
        twist: &Twist,
        rate: Option<&TwistRate>,
    ) -> Result<Outputs, EngineError> {
        let rate = rate.map(|r| self.model_rate(r));
        let o = model
            .do_step(
                self.model_time(t),
                self.model_time(h),
                &self.model_pose(pose),
                &self.model_twist(twist),
                rate.as_ref(),
            )
            .map_err(|e| self.explain(e, h))?;
        Ok(self.outputs(&o))
    }

    /// [`Model::hold_at_start`] over the full-scale step [t, t + h].
    pub fn hold_at_start(&self, model: &mut Model, t: f64, h: f64) -> Result<Outputs, EngineError> {
        let o = model
            .hold_at_start(self.model_time(t), self.model_time(h))
            .map_err(|e| self.explain(e, h))?;
        Ok(self.outputs(&o))
    }

    /// The model's refusal names the model's step; a full-scale master gave another.
    fn explain(&self, e: EngineError, h: f64) -> EngineError {
        match e {
            EngineError::StepTooLong(m) => EngineError::StepTooLong(format!(
                "{m} (in the model's time: a full-scale step of {h} s is {} s in the \
                 {}-scale model)",
                self.model_time(h),
                self.0.length_scale
            )),
            e => e,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fidelity::Level;
    use crate::scene::bed_folder::BedFolders;
    use crate::scene::catalog::SceneParams;
    use crate::scene::study_lander;

    const G0: f64 = 9.80665;

    /// The study lander's analytic level on a slope (deg): cheap, and scaled as the DEM is.
    fn analytic_study(slope_deg: f64) -> Model {
        let p = SceneParams {
            slope_deg,
            ..Default::default()
        };
        Model::build_in(
            Level::Analytic,
            "study-lander",
            &p,
            BedFolders::default(),
            None,
        )
        .unwrap()
    }

    /// A master's vertical landing: a rigid lander of `mass` dropped at `speed` from the
    /// scene's start pose, stepped by `h` (semi-implicit Euler on the model's force), for
    /// `steps` steps. Returns (time, overload in g, stroke) after each step.
    fn land(
        step: &mut dyn FnMut(f64, &Pose, &Twist) -> Outputs,
        start: Pose,
        mass: f64,
        speed: f64,
        h: f64,
        steps: usize,
    ) -> Vec<(f64, f64, f64)> {
        let g = 1.62;
        let (mut z, mut v) = (start.pos[2], -speed);
        let mut rows = Vec::with_capacity(steps);
        for k in 0..steps {
            let t = k as f64 * h;
            let pose = Pose {
                pos: [start.pos[0], start.pos[1], z],
                rot: start.rot,
            };
            let twist = Twist {
                vel: [0.0, 0.0, v],
                omega: [0.0; 3],
            };
            let o = step(t, &pose, &twist);
            v += (o.force[2] / mass - g) * h;
            z += v * h;
            rows.push((t + h, o.force[2].abs() / (mass * G0), o.stroke));
        }
        rows
    }

    /// The study lander's analytic level landed twice: by a model-scale master (18.75 kg at
    /// 1.8 m/s, steps of 50 us) and by a full-scale master through [`FullScale`] (1,200 kg
    /// at 3.6 m/s, steps of 100 us). Froude similitude says the two are one landing: the same
    /// overload at every step, the full-scale times twice the model's and the strokes four
    /// times. Every factor of the quarter scale is a power of two, so the two agree to
    /// rounding (1e-12 is a few ulps over 40 ms of steps); a wrong factor for a force, a
    /// length, a speed or a time breaks the overload by a factor of at least two.
    #[test]
    fn a_full_scale_master_lands_the_model_as_the_model_scale_master_does() {
        let build = || analytic_study(0.0);
        let sim = study_lander::similitude();
        let fs = FullScale(sim);
        let (full, model) = (
            study_lander::full_scale_mass_model(),
            study_lander::model_mass(),
        );
        let (mut a, mut b) = (build(), build());
        let start = Pose {
            pos: a.spec().start_pos,
            rot: a.spec().start_rot,
        };
        let h_model = 5e-5;
        let steps = 800;
        let in_model = land(
            &mut |t, pose, tw| a.do_step(t, h_model, pose, tw, None).unwrap(),
            start,
            model.mass,
            sim.model_speed(study_lander::FULL_SCALE_SPEED),
            h_model,
            steps,
        );
        let h_full = h_model / sim.length_scale.sqrt();
        let at_full = land(
            &mut |t, pose, tw| fs.do_step(&mut b, t, h_full, pose, tw, None).unwrap(),
            fs.full_pose(&start),
            full.mass,
            study_lander::FULL_SCALE_SPEED,
            h_full,
            steps,
        );
        let peak = in_model.iter().map(|r| r.1).fold(0.0, f64::max);
        assert!(
            peak > 1.0,
            "the lander must land within 40 ms: peak {peak} g"
        );
        for (m, f) in in_model.iter().zip(&at_full) {
            assert!((f.0 - 2.0 * m.0).abs() < 1e-12, "time {} vs {}", f.0, m.0);
            assert!(
                (f.1 - m.1).abs() <= 1e-12 * peak,
                "overload {} vs {}",
                f.1,
                m.1
            );
            assert!(
                (f.2 - 4.0 * m.2).abs() <= 1e-12 + 1e-12 * f.2,
                "stroke {f:?} {m:?}"
            );
        }
    }

    /// One sliding, turning step on a 10 deg slope, through the adapter and by hand: the
    /// torque, the energies and the sinkage come back by their own factors, and the counts
    /// are the model's.
    #[test]
    fn outputs_come_back_by_their_own_factors() {
        use nalgebra::UnitQuaternion;
        let build = || analytic_study(10.0);
        let fs = FullScale(study_lander::similitude());
        let (mut a, mut b) = (build(), build());
        let pose = Pose {
            pos: [0.002, 0.0, a.spec().start_pos[2] - 0.02],
            rot: UnitQuaternion::from_euler_angles(0.02, -0.06, 0.0),
        };
        let twist = Twist {
            vel: [0.2, 0.0, -1.8],
            omega: [0.0, 0.5, 0.0],
        };
        let rate = TwistRate {
            acc: [0.0, 0.0, 3.0],
            alpha: [0.0, 4.0, 0.0],
        };
        let h = 1e-4;
        let mut m = Outputs::default();
        for k in 0..3 {
            m = a
                .do_step(k as f64 * h, h, &pose, &twist, Some(&rate))
                .unwrap();
        }
        let l = fs.0.length_scale;
        let full_twist = Twist {
            vel: twist.vel.map(|v| v / l.sqrt()),
            omega: twist.omega.map(|w| w * l.sqrt()),
        };
        let full_rate = TwistRate {
            acc: rate.acc,
            alpha: rate.alpha.map(|x| x * l),
        };
        let hf = h / l.sqrt();
        let mut f = Outputs::default();
        for k in 0..3 {
            f = fs
                .do_step(
                    &mut b,
                    k as f64 * hf,
                    hf,
                    &fs.full_pose(&pose),
                    &full_twist,
                    Some(&full_rate),
                )
                .unwrap();
        }
        assert!(
            m.force[2] > 0.0 && m.torque.iter().any(|&x| x != 0.0),
            "{m:?}"
        );
        assert!(m.soil_energy > 0.0 && m.sinkage > 0.0, "{m:?}");
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1e-300);
        for k in 0..3 {
            assert!(near(f.force[k], m.force[k] / l.powi(3)), "{f:?} {m:?}");
            assert!(near(f.torque[k], m.torque[k] / l.powi(4)), "{f:?} {m:?}");
        }
        assert!(near(f.soil_energy, m.soil_energy / l.powi(4)));
        assert!(near(f.buffer_energy, m.buffer_energy / l.powi(4)));
        assert!(near(f.sinkage, m.sinkage / l) && near(f.stroke, m.stroke / l));
        assert_eq!(f.substeps, m.substeps);
    }

    /// A step too long for the model says what it was in the model's time.
    #[test]
    fn a_refused_step_names_both_times() {
        let mut m = analytic_study(0.0);
        let fs = FullScale(study_lander::similitude());
        let start = fs.full_pose(&Pose {
            pos: m.spec().start_pos,
            rot: m.spec().start_rot,
        });
        let e = fs
            .do_step(&mut m, 0.0, 1e9, &start, &Twist::default(), None)
            .unwrap_err();
        match e {
            EngineError::StepTooLong(msg) => {
                assert!(msg.contains("full-scale step of 1000000000 s"), "{msg}")
            }
            e => panic!("{e}"),
        }
    }
}
