//! The signed angular acceleration about a slope's tilt axis: the study's Figure 23 (b)
//! plots the lander's pitch down the slope, which a magnitude cannot show (a swing back
//! reads as a second positive peak).
//!
//! The scenes tilt their ground about the world y axis, the x axis pointing down the slope
//! (`surface_normal` = (sin s, 0, cos s)). A positive rotation about +y turns the lander's
//! axis from +z towards +x: positive values pitch the lander down the slope.

use crate::engine::vec3::*;

/// The tilt axis of ground with upward normal `up`: the horizontal axis the ground was
/// turned about, z x up normalised; flat ground keeps the sloped scenes' axis (+y) so that
/// every slope of a study is read about the same axis.
pub fn tilt_axis(up: V3) -> V3 {
    let a = cross([0.0, 0.0, 1.0], up);
    let n = norm(a);
    if n > 1e-12 {
        scale(a, 1.0 / n)
    } else {
        [0.0, 1.0, 0.0]
    }
}

/// Component of the angular acceleration `alpha` (world frame, rad/s2) about `axis` (a
/// unit vector), rad/s2.
pub fn signed_about(alpha: V3, axis: V3) -> f64 {
    dot(alpha, axis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::landing::RigidBody;
    use nalgebra::{UnitQuaternion, Vector3};

    fn slope_normal(deg: f64) -> V3 {
        let s = deg.to_radians();
        [s.sin(), 0.0, s.cos()]
    }

    #[test]
    fn the_tilt_axis_is_y_on_every_slope() {
        for deg in [0.0, 5.0, 15.0, 30.0] {
            let a = tilt_axis(slope_normal(deg));
            assert!(norm(sub(a, [0.0, 1.0, 0.0])) < 1e-12, "{deg}: {a:?}");
        }
    }

    /// An analytic rotating body: a rigid body at rest under a constant torque T about the
    /// tilt axis turns with alpha = T / I exactly (angular momentum takes the torque
    /// impulse each step, and a body spun about a principal axis stays on it). The
    /// per-step difference of omega over h, read about the axis, must give T / I to
    /// rounding, with its sign; a torque about the cross axis must read zero; and a
    /// positive value must lean the body's axis down the slope (+x).
    #[test]
    fn signed_angular_acceleration_of_an_analytic_rotating_body() {
        let axis = tilt_axis(slope_normal(10.0));
        let inertia = [40.0, 25.0, 30.0];
        let h = 1e-4;
        for (torque, expect) in [
            ([0.0, 50.0, 0.0], 2.0),
            ([0.0, -75.0, 0.0], -3.0),
            ([60.0, 0.0, 0.0], 0.0),
        ] {
            let mut b = RigidBody {
                mass: 100.0,
                inertia,
                pos: [0.0; 3],
                rot: UnitQuaternion::identity(),
                vel: [0.0; 3],
                omega: [0.0; 3],
            };
            for _ in 0..200 {
                let w0 = b.omega;
                b.step(h, [0.0; 3], torque, [0.0; 3]);
                let alpha = scale(sub(b.omega, w0), 1.0 / h);
                let got = signed_about(alpha, axis);
                assert!((got - expect).abs() < 1e-9, "{torque:?}: {got} vs {expect}");
            }
            let lean: V3 = (b.rot * Vector3::new(0.0, 0.0, 1.0)).into();
            // After 0.02 s, theta = alpha t (t - h) / 2 (first-order pose update).
            let t = 200.0 * h;
            let theta = 0.5 * expect * t * (t - h);
            assert!((lean[0] - theta.sin()).abs() < 1e-9, "{lean:?} vs {theta}");
        }
    }
}
