//! The analytic model's parameters for the scenes, from fits to the DEM calibration tests,
//! stored as constants with the commands that regenerate them.

use nalgebra::{UnitQuaternion, Vector3};

use super::analytic::{AnalyticParams, Buffer};
use super::bearing_law::BearingLaw;
use super::crush_law::CrushLaw;
use crate::engine::vec3::V3;
use crate::engine::EngineError;
use crate::scene::footpad::PAD_HALF_HEIGHT;

/// Footpad radius of the footpad-regolith scene, m.
pub const FOOTPAD_RADIUS: f64 = 0.1;

/// Bearing law of the footpad-regolith scene's regolith, (p0 Pa, k Pa/m): the least-squares
/// line through the DEM penetration test of a pad of the scene's radius into a bed of its
/// grains (5 mm, uniform) and depth (0.05 m, as the scene's 3000 grains settle), fitted by
/// [`BearingLaw::fit_line`] over the whole curve (0 to 25 mm). Regenerate (2026-12-13,
/// about a minute):
///
/// ```text
/// touchdown penetrate --resolution 5 --pad-radius 0.1 --bed-radius 0.17 --bed-depth 0.05 \
///     --max-sinkage 0.025 --out results/penetrate-footpad --json > pen.json
/// cargo run --release --example analytic_fit -- penetrate pen.json
/// ```
pub const FOOTPAD_BEARING: (f64, f64) = (FIT_P0, FIT_K);
// The free line's intercept came out negative (the curve is convex: it turns up as the
// pad nears the bed's floor), so the fit went through the origin; rms 49 kPa against
// pressures up to 430 kPa.
const FIT_P0: f64 = 0.0;
const FIT_K: f64 = 1.1034772575894915e7;

/// The footpad-regolith scene's bearing law ([`FOOTPAD_BEARING`], default friction and
/// unloading).
pub fn footpad_bearing_law() -> BearingLaw {
    BearingLaw::new(FOOTPAD_BEARING.0, FOOTPAD_BEARING.1).expect("stored fit is valid")
}

/// Crush law of the calibrated 3/16-.001 core (bond strengths of `touchdown calibrate` at
/// resolution 2: tensile 214.66 MPa, shear 123.94 MPa), fitted by [`CrushLaw::fit`] to the
/// DEM compression of the calibration's own block (3 cells square, 10 mm tall, 2 m/s, to
/// 50% strain, against the bonded-face gauge). Regenerate (2026-12-13, ten seconds):
///
/// ```text
/// touchdown compress --core 3/16-.001 --resolution 2 --tensile-mpa 214.6625 \
///     --shear-mpa 123.9355 --footprint-mm 14.2875 --strain 0.5 --frames 0 --out comp3
/// cargo run --release --example analytic_fit -- compress comp3
/// ```
pub fn cobweb_crush_law() -> CrushLaw {
    CrushLaw::new(
        COBWEB_LAW[0],
        COBWEB_LAW[1],
        COBWEB_LAW[2],
        COBWEB_LAW[3],
        COBWEB_LAW[4],
        COBWEB_LAW[5],
    )
    .expect("stored fit is valid")
}
/// modulus Pa, peak Pa, plateau Pa, softening, densification, densification modulus Pa.
///
/// Read with care: that DEM block shatters. Its stress rises to the 4.45 MPa peak at 0.6%
/// strain, falls to nothing by 1.4% and stays there to 50%; analyse's efficiency criterion
/// then puts the densification onset at 1.25% (a crush of 1.0%) and its "plateau" (the mean between peak and
/// onset, the calibration's 1.77 MPa against the measured 1.47) is the fall from the peak.
/// A law of these numbers locks up after 0.6 mm of a 50 mm buffer: the DEM material, not
/// the measured core (1.47 MPa to about 55% strain, physics.md section 1).
const COBWEB_LAW: [f64; 6] = [
    7.121491517831374e8,
    4.447748393780303e6,
    1.773193913002227e6,
    7.511220013620201e-3,
    1.00091773115473e-2,
    7.121491517831374e8,
];

/// Outer radius of the cobweb lander's buffer, m: the web of
/// `scene::cobweb::WebDie::lander` at the scene's 0.1 m.
pub const COBWEB_RADIUS: f64 = 0.1;
/// Height of the cobweb buffer, m: the cobweb-lander scene's.
pub const COBWEB_HEIGHT: f64 = crate::scene::cobweb_lander::BUFFER_HEIGHT;

fn normal(slope_deg: f64) -> Result<V3, EngineError> {
    if !(slope_deg.is_finite() && slope_deg.abs() <= 30.0) {
        return Err(EngineError::InvalidParameter(format!(
            "slope must lie in [-30, 30] deg, got {slope_deg}"
        )));
    }
    // As the footpad scene tilts its terrain: about the world y axis.
    let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), slope_deg.to_radians());
    Ok((q * Vector3::z()).into())
}

impl AnalyticParams {
    /// The footpad-regolith scene: a rigid pad of 0.1 m radius (no buffer), the lander
    /// frame's origin at the pad's centre (its face [`PAD_HALF_HEIGHT`] below), the
    /// regolith of [`FOOTPAD_BEARING`], the undisturbed surface through the world origin
    /// tilted by `slope_deg` about y.
    pub fn footpad(slope_deg: f64) -> Result<Self, EngineError> {
        let p = Self {
            pad_radius: FOOTPAD_RADIUS,
            pad_offset: [0.0, 0.0, -PAD_HALF_HEIGHT],
            buffer: None,
            bearing: footpad_bearing_law(),
            surface_point: [0.0; 3],
            surface_normal: normal(slope_deg)?,
            dx_max: 2e-5,
            dt_max: 1e-4,
        };
        p.validate()?;
        Ok(p)
    }

    /// A cobweb-buffered lander on the same regolith: a buffer of `radius` and `height`
    /// (m) whose web covers `area_fraction` of its disk (the stamped strands carry the crush
    /// stress), crushing by [`cobweb_crush_law`], its bottom face meeting the ground; as
    /// in the cobweb-lander scene (and every built-in scene) the lander frame's origin lies
    /// on the axis [`PAD_HALF_HEIGHT`] above that face.
    pub fn cobweb(
        slope_deg: f64,
        radius: f64,
        height: f64,
        area_fraction: f64,
    ) -> Result<Self, EngineError> {
        if !(area_fraction.is_finite() && area_fraction > 0.0 && area_fraction <= 1.0) {
            return Err(EngineError::InvalidParameter(format!(
                "analytic: cobweb area fraction must lie in (0, 1], got {area_fraction}"
            )));
        }
        let p = Self {
            pad_radius: radius,
            pad_offset: [0.0, 0.0, -PAD_HALF_HEIGHT],
            buffer: Some(Buffer {
                height,
                area: area_fraction * std::f64::consts::PI * radius * radius,
                law: cobweb_crush_law(),
            }),
            bearing: footpad_bearing_law(),
            surface_point: [0.0; 3],
            surface_normal: normal(slope_deg)?,
            dx_max: 2e-5,
            dt_max: 1e-4,
        };
        p.validate()?;
        Ok(p)
    }
}
