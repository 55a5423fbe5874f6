//! Froude similitude: how a scaled model's figures read at full scale.
//!
//! A model of length scale `lambda` (model length over full-scale length) under the same
//! gravity, with the same densities (the regolith's grains and the lander's mass
//! distribution) and every stress of its materials scaled by `lambda` (the buffer's foil:
//! modulus and strengths, [`crate::scene::study_lander::study_foil`]), keeps the Froude number
//! v^2 / (g L) and every stress ratio: a cohesionless soil's strength is frictional, so its
//! stresses scale as rho g L by themselves, and the buffer's crush stress over the soil's
//! bearing pressure is the full-scale ratio. What is kept and what is not:
//!
//! | quantity | model / full |
//! |---|---|
//! | length, stroke, sinkage | lambda |
//! | time | lambda^(1/2) |
//! | velocity | lambda^(1/2) |
//! | acceleration, overload (g) | 1 |
//! | angular acceleration | 1 / lambda |
//! | mass, force | lambda^3 |
//! | stress | lambda |
//! | energy, torque | lambda^4 |
//! | moment of inertia | lambda^5 |
//!
//! Not kept: the grains are not scaled (a full-scale bed of the same grains is 1/lambda
//! times more grains across the footprint), and the foil's rate effects (none in the model).

/// A scaled model of length scale `length_scale` (model over full scale), Froude-scaled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similitude {
    /// Model length over full-scale length, in (0, 1].
    pub length_scale: f64,
}

impl Similitude {
    /// Checks the scale, naming it.
    pub fn new(length_scale: f64) -> Result<Self, String> {
        if !(length_scale.is_finite() && length_scale > 0.0 && length_scale <= 1.0) {
            return Err(format!(
                "similitude.length_scale must lie in (0, 1] (model length over full-scale \
                 length), got {length_scale}"
            ));
        }
        Ok(Self { length_scale })
    }

    /// A model length (m) at full scale.
    pub fn length(&self, x: f64) -> f64 {
        x / self.length_scale
    }

    /// A full-scale length (m) in the model.
    pub fn model_length(&self, x: f64) -> f64 {
        x * self.length_scale
    }

    /// A model time (s) at full scale.
    pub fn time(&self, t: f64) -> f64 {
        t / self.length_scale.sqrt()
    }

    /// A model speed (m/s) at full scale.
    pub fn speed(&self, v: f64) -> f64 {
        v / self.length_scale.sqrt()
    }

    /// A full-scale speed (m/s) in the model.
    pub fn model_speed(&self, v: f64) -> f64 {
        v * self.length_scale.sqrt()
    }

    /// A full-scale time (s) in the model.
    pub fn model_time(&self, t: f64) -> f64 {
        t * self.length_scale.sqrt()
    }

    /// A model angular acceleration (rad/s2) at full scale.
    pub fn angular_acc(&self, a: f64) -> f64 {
        a * self.length_scale
    }

    /// A full-scale angular acceleration (rad/s2) in the model.
    pub fn model_angular_acc(&self, a: f64) -> f64 {
        a / self.length_scale
    }

    /// A full-scale angular velocity (rad/s) in the model: one over a time.
    pub fn model_angular_velocity(&self, w: f64) -> f64 {
        w / self.length_scale.sqrt()
    }

    /// A model force (N) at full scale.
    pub fn force(&self, f: f64) -> f64 {
        f / self.length_scale.powi(3)
    }

    /// A model torque (N m) at full scale: a force times a length, as an energy.
    pub fn torque(&self, m: f64) -> f64 {
        self.energy(m)
    }

    /// A model mass (kg) at full scale.
    pub fn mass(&self, m: f64) -> f64 {
        m / self.length_scale.powi(3)
    }

    /// A full-scale mass (kg) in the model.
    pub fn model_mass(&self, m: f64) -> f64 {
        m * self.length_scale.powi(3)
    }

    /// A model energy (J) at full scale.
    pub fn energy(&self, e: f64) -> f64 {
        e / self.length_scale.powi(4)
    }

    /// A full-scale moment of inertia (kg m2) in the model.
    pub fn model_inertia(&self, i: f64) -> f64 {
        i * self.length_scale.powi(5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body dropped from height H lands at sqrt(2 g H) after sqrt(2 H / g): the same free
    /// fall in the model (H lambda) reads, scaled up, as the full-scale one, which is what
    /// Froude scaling under the same gravity means. The momentum balance m dv = F dt and the
    /// energy m v^2 / 2 carry over by the mass, force and energy factors.
    #[test]
    fn a_free_fall_in_the_model_reads_as_the_full_scale_one() {
        let (g, h_full) = (1.62, 4.0);
        let s = Similitude::new(0.25).unwrap();
        let h_model = h_full * s.length_scale;
        let (v_m, t_m) = ((2.0 * g * h_model).sqrt(), (2.0 * h_model / g).sqrt());
        let (v_f, t_f) = ((2.0 * g * h_full).sqrt(), (2.0 * h_full / g).sqrt());
        assert!((s.speed(v_m) - v_f).abs() < 1e-12 * v_f);
        assert!((s.time(t_m) - t_f).abs() < 1e-12 * t_f);
        assert!((s.model_speed(v_f) - v_m).abs() < 1e-12 * v_m);
        assert!((s.model_time(t_f) - t_m).abs() < 1e-12 * t_m);
        let (m_full, m_model) = (1200.0, 1200.0 * 0.25f64.powi(3));
        assert!((s.mass(m_model) - m_full).abs() < 1e-9);
        assert!((s.model_mass(m_full) - m_model).abs() < 1e-12);
        // A point mass's inertia m r^2: mass by lambda^3, lever by lambda.
        let (r_full, r_model) = (2.0, 2.0 * s.length_scale);
        let i_full = m_full * r_full * r_full;
        assert!((s.model_inertia(i_full) - m_model * r_model * r_model).abs() < 1e-12);
        let e_model = 0.5 * m_model * v_m * v_m;
        assert!((s.energy(e_model) - 0.5 * m_full * v_f * v_f).abs() < 1e-9);
        // A force at the same overload: F = n g0 m, so the model's over its mass is the
        // full scale's over its mass.
        let n = 4.0;
        let (f_m, f_f) = (n * m_model, n * m_full);
        assert!((f_m / m_model - f_f / m_full).abs() < 1e-12);
        // A rotation through the same angle over the scaled time: alpha ~ 1 / t^2.
        let alpha_m = 1.0 / (t_m * t_m);
        assert!((s.angular_acc(alpha_m) - 1.0 / (t_f * t_f)).abs() < 1e-12);
        assert!(Similitude::new(0.0).is_err() && Similitude::new(1.5).is_err());
        assert!(Similitude::new(f64::NAN)
            .unwrap_err()
            .contains("length_scale"));
    }
}
