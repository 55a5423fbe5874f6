//! The analytic level of each built-in scene: the same lander (start pose, footprint,
//! bearing area, probes) as the DEM scene of that name, so a master can switch levels
//! without changing its inputs.
//!
//! - footpad-regolith(-tiny): a rigid pad of the scene's radius on the footpad bearing law.
//! - cobweb-lander(-tiny): the scene's cobweb buffer (the die's outer radius, its stamped
//!   area, the DEM lattice's gauge height) crushing by [`cobweb_crush_law`], on the same
//!   regolith.
//! - hex-block: the same crush law on a rigid floor (no soil), the block's whole-cell area.
//! - four-leg-lander: four rigid pads of the tiny bed's radius at the feet, one model each
//!   (pad offsets at +-0.12 m), on the footpad bearing law; their wrenches add. With a
//!   `[buffer]` (a scene file), each foot is that buffer's model instead.
//!
//! # The ground
//! Each DEM scene puts the highest grain a vertically descending lander meets at the world
//! origin ([`crate::scene::footpad::START_POS`] then leaves 0.5 mm of clearance). The
//! analytic ground is a plane tilted by the slope, so the same rule puts its highest point
//! under the footprint (the up-slope rim, radius R) at z = 0: the plane passes through
//! `(0, 0, -R tan|slope|)`; with four feet, R is the reach of the up-slope feet's rims
//! (0.12 + 0.03 m along the slope), as the DEM scene puts its highest grain under any foot.

use nalgebra::{UnitQuaternion, Vector3};

use super::analytic::AnalyticParams;
use super::crush_law::CrushLaw;
use super::params::{cobweb_crush_law, study_crush_law};
use crate::engine::vec3::V3;
use crate::engine::EngineError;
use crate::scene::catalog::{self, SceneKind, SceneParams};
use crate::scene::core::Core;
use crate::scene::footpad::{PAD_HALF_HEIGHT, START_POS};
use crate::scene::lander::{surface_point, LanderSpec};
use crate::scene::spec::{Buffer, Ground, Plan};
use crate::scene::{cobweb_lander, four_leg, honeycomb, study_lander};

/// Probes of a round footprint of radius `r` at the lander's lowest face: its centre and
/// 32 points of its rim, as the DEM scenes place them.
fn round_probes(r: f64) -> Vec<V3> {
    let mut p = vec![[0.0, 0.0, -PAD_HALF_HEIGHT]];
    for k in 0..32 {
        let phi = k as f64 * std::f64::consts::TAU / 32.0;
        p.push([r * phi.cos(), r * phi.sin(), -PAD_HALF_HEIGHT]);
    }
    p
}

/// Gauge of a honeycomb lattice, m: the distance between its end layers' centres, the
/// height `touchdown compress` measures strain over (the crush law is fitted against it).
fn gauge(info: &honeycomb::HoneycombInfo) -> f64 {
    info.height - 2.0 * info.radius
}

/// The analytic model of scene `name`, one per footprint, and the lander it couples to (a
/// [`LanderSpec`] without bodies: the analytic model has none).
pub fn analytic_scene(
    name: &str,
    p: &SceneParams,
) -> Result<(Vec<AnalyticParams>, LanderSpec), EngineError> {
    let slope = p.slope_deg;
    let scene = catalog::scene(name)?;
    let (mut params, bearing_area, probes) = match (scene.kind(), &scene.buffer, &scene.legs) {
        (SceneKind::FourLeg, _, Some(legs)) => {
            let Ground::Bed(size) = scene.ground else {
                unreachable!("legs stand on a bed")
            };
            return four_leg(p, size.pad_radius(), legs.half_span, scene.buffer.as_ref());
        }
        (SceneKind::Footpad(size), _, _) => {
            let r = size.pad_radius();
            let mut a = AnalyticParams::footpad(slope)?;
            a.pad_radius = r;
            (a, std::f64::consts::PI * r * r, round_probes(r))
        }
        (SceneKind::Cobweb(size), Some(buffer), _) => {
            let a = buffer_law(slope, buffer)?;
            let r = a.pad_radius;
            // The lander's weight bears on the bed's pad area, as in the DEM scene.
            let pad = size.pad_radius();
            (a, std::f64::consts::PI * pad * pad, round_probes(r))
        }
        (SceneKind::HexBlock, Some(buffer), _) => {
            let law = fitted_law(buffer)?;
            let spec = buffer.spec();
            let hc = honeycomb::build(&spec)?;
            let info = &hc.info;
            // Stress over the whole-cell area, as `touchdown compress` reports it.
            let area = info.foil_area / info.nominal_relative_density;
            let side = spec.footprint[0].max(spec.footprint[1]);
            let mut a = AnalyticParams::cobweb(slope, 0.5 * side, gauge(info), 1.0)?;
            let b = a.buffer.as_mut().expect("cobweb params have a buffer");
            b.area = area;
            b.law = law;
            a.rigid_ground = true;
            // The platen's centre and corners (hex_block's platen, PLATEN_MARGIN past it).
            let h = 0.5 * side + crate::scene::hex_block::PLATEN_MARGIN;
            let probes = vec![
                [0.0, 0.0, -PAD_HALF_HEIGHT],
                [h, h, -PAD_HALF_HEIGHT],
                [-h, h, -PAD_HALF_HEIGHT],
                [h, -h, -PAD_HALF_HEIGHT],
                [-h, -h, -PAD_HALF_HEIGHT],
            ];
            (a, area, probes)
        }
        _ => unreachable!("Scene::from_toml refuses what no builder makes"),
    };
    params.surface_point = surface_point(params.pad_radius, slope);
    params.validate()?;
    let mut spec = lander(
        slope,
        params.surface_point,
        params.surface_normal,
        probes,
        bearing_area,
    );
    if let Some(l) = scene.lander {
        // As the DEM scene raises its origin to the centre of mass: the pad hangs lower.
        let h = l.com_height - PAD_HALF_HEIGHT;
        spec.raise_origin(h);
        params.pad_offset[2] -= h;
    }
    Ok((vec![params], spec))
}

/// The lander spec of an analytic scene: the DEM scenes' start pose, the ground through
/// `surface_point`.
fn lander(
    slope: f64,
    surface_point: V3,
    surface_normal: V3,
    probes: Vec<V3>,
    bearing_area: f64,
) -> LanderSpec {
    let frame_rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), slope.to_radians());
    LanderSpec {
        bodies: Vec::new(),
        start_pos: START_POS,
        start_rot: UnitQuaternion::identity(),
        frame_rot,
        frame_pos: surface_point,
        surface_point,
        surface_normal,
        probes,
        buffers: Vec::new(),
        bearing_area,
    }
}

/// The model of `buffer` on the regolith: a disk of the plan's reach carrying the plan's
/// area (exact for a web, the footprint's circumscribed disk for an outline or a block),
/// crushing by the fitted law over the DEM lattice's gauge, on the lander's axis.
fn buffer_law(slope: f64, buffer: &Buffer) -> Result<AnalyticParams, EngineError> {
    let law = fitted_law(buffer)?;
    let hc = honeycomb::build(&buffer.spec())?;
    let r = buffer.plan_radius();
    let area = match &buffer.plan {
        Plan::Die(die) => die.area(),
        Plan::Block(f) => f[0] * f[1],
    };
    let fraction = area / (std::f64::consts::PI * r * r);
    let mut a = AnalyticParams::cobweb(slope, r, gauge(&hc.info), fraction)?;
    a.buffer.as_mut().expect("cobweb params have a buffer").law = law;
    Ok(a)
}

/// The analytic crush law of `b`: each law is a fit to one buffer's core, foil and lattice
/// (the cobweb lander's, [`cobweb_crush_law`]; the study lander's, [`study_crush_law`]); a
/// buffer of another core, foil or resolution would read wrong stresses from it, so it is
/// refused rather than answered.
///
/// A footplate is taken as massless: the model's disk already bears on the whole
/// footprint, which is what the plate spreads the crush load over.
fn fitted_law(b: &Buffer) -> Result<CrushLaw, EngineError> {
    // A core named in inches ("3/8-.002") and in mm (9.525, 0.0508) differ in the last bit.
    let near = |a: f64, c: f64| (a - c).abs() <= 1e-9 * c.abs();
    let fits = [
        (
            cobweb_lander::lander_core(),
            cobweb_lander::lander_foil(),
            1,
            cobweb_crush_law as fn() -> CrushLaw,
        ),
        (
            "3/8-.0007".parse::<Core>().expect("a valid core"),
            study_lander::study_foil(),
            2,
            study_crush_law,
        ),
    ];
    for (core, foil, per_side, law) in &fits {
        let same_core = near(b.core.cell, core.cell) && near(b.core.foil, core.foil);
        if same_core && b.material == *foil && b.per_side == *per_side {
            return Ok(law());
        }
    }
    let known: Vec<String> = fits
        .iter()
        .map(|(c, f, n, _)| format!("{} of '{}' at {n} per side", c.name(), f.name))
        .collect();
    Err(EngineError::InvalidParameter(format!(
        "the analytic level's crush laws are fitted to the buffers {}; this buffer is {} of \
         '{}' at {} per side: run it at fidelity 'coarse', or fit a law to it (cargo xtask \
         analytic-fit)",
        known.join(" and "),
        b.core.name(),
        b.material.name,
        b.per_side
    )))
}

/// The four-leg lander: a model per foot, `half_span` (m) from the axis along x and y,
/// each a rigid footpad of the bed's pad radius `r` (m) or, with `buffer`, that buffer's
/// model ([`buffer_law`]).
fn four_leg(
    p: &SceneParams,
    r: f64,
    half_span: f64,
    buffer: Option<&Buffer>,
) -> Result<(Vec<AnalyticParams>, LanderSpec), EngineError> {
    let slope = p.slope_deg;
    let foot = match buffer {
        Some(b) => buffer_law(slope, b)?,
        None => {
            let mut a = AnalyticParams::footpad(slope)?;
            a.pad_radius = r;
            a
        }
    };
    let surface_point = surface_point(half_span + foot.pad_radius, slope);
    let mut legs = Vec::new();
    let mut probes = Vec::new();
    for f in four_leg::feet(half_span) {
        let mut a = foot;
        a.pad_offset = [f[0], f[1], -PAD_HALF_HEIGHT];
        a.surface_point = surface_point;
        a.validate()?;
        probes.extend(
            round_probes(a.pad_radius)
                .into_iter()
                .map(|q| [q[0] + f[0], q[1] + f[1], q[2]]),
        );
        legs.push(a);
    }
    let normal = legs[0].surface_normal;
    // The lander's weight bears on the pads' area, as in the DEM scene.
    let area = 4.0 * std::f64::consts::PI * r * r;
    Ok((legs, lander(slope, surface_point, normal, probes, area)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::footpad::START_CLEARANCE;

    /// Every scene starts 0.5 mm clear of its analytic ground along the normal (cos of the
    /// slope of it vertically), flat and sloped: the lowest point of the footprint.
    #[test]
    fn every_scene_starts_just_clear_of_the_ground() {
        for name in catalog::SCENES {
            for slope in [0.0, 10.0] {
                let p = SceneParams {
                    slope_deg: slope,
                    ..Default::default()
                };
                let (legs, spec) = analytic_scene(name, &p).unwrap();
                // The origin is the centre of mass: raised from the default by as much as
                // the pads hang lower.
                let raise = spec.start_pos[2] - START_POS[2];
                assert_eq!(spec.start_pos[..2], START_POS[..2]);
                // The nearest footprint's rim to the tilted ground.
                let gap = legs
                    .iter()
                    .map(|a| {
                        let n = a.surface_normal;
                        assert!((a.pad_offset[2] + PAD_HALF_HEIGHT + raise).abs() < 1e-12);
                        let c = [
                            a.pad_offset[0],
                            a.pad_offset[1],
                            spec.start_pos[2] + a.pad_offset[2],
                        ];
                        let sin_t = (1.0 - n[2] * n[2]).sqrt();
                        let d =
                            (c[0] - a.surface_point[0]) * n[0] + (c[2] - a.surface_point[2]) * n[2];
                        d - a.pad_radius * sin_t
                    })
                    .fold(f64::INFINITY, f64::min);
                let want = START_CLEARANCE * slope.to_radians().cos();
                assert!(
                    (gap - want).abs() < 1e-12,
                    "{name} {slope}: {gap} vs {want}"
                );
            }
        }
    }

    /// The study lander's origin is its centre of mass, 0.272 m above where the other
    /// scenes put it: the same landing with the pad hung that much lower from a pose that
    /// much higher gives the same force, and a torque smaller by the lever of the raise,
    /// (h n) x F with n the lander's axis. On 10 deg, tilted, pressed 30 mm in and sliding,
    /// so that force, friction and torque are all there.
    #[test]
    fn the_raised_origin_turns_the_torque_about_the_centre_of_mass() {
        use crate::coupling::{Pose, Twist};
        use crate::engine::vec3::{add, cross, norm, scale, sub};
        use crate::fidelity::AnalyticModel;
        let p = SceneParams {
            slope_deg: 10.0,
            ..Default::default()
        };
        let (legs, spec) = analytic_scene("study-lander", &p).unwrap();
        let raised = legs[0];
        let h = spec.start_pos[2] - START_POS[2];
        assert!(h > 0.25, "{h}");
        let mut low = raised;
        low.pad_offset[2] += h;
        let rot = UnitQuaternion::from_euler_angles(0.03, -0.05, 0.0);
        let n: V3 = (rot * Vector3::z()).into();
        let at = add(START_POS, [0.0, 0.0, -0.03]);
        // Not turning: within a step the model moves the origin on a straight line and
        // turns about it, so two origins agree on a turning path only to first order.
        let twist = Twist {
            vel: [0.1, 0.0, -1.5],
            omega: [0.0; 3],
        };
        let step = |params, pos, tw: &Twist| {
            let mut m = AnalyticModel::new(params).unwrap();
            m.do_step(0.0, 1e-4, &Pose { pos, rot }, tw, None).unwrap()
        };
        let a = step(low, at, &twist);
        let b = step(raised, add(at, scale(n, h)), &twist);
        assert!(norm(a.force) > 10.0, "{:?}", a.force);
        assert!(norm(sub(a.force, b.force)) < 1e-9 * norm(a.force));
        let want = sub(a.torque, cross(scale(n, h), a.force));
        assert!(
            norm(sub(b.torque, want)) < 1e-9 * norm(want),
            "{:?} vs {want:?}",
            b.torque
        );
    }
}
