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

/// The footpad-regolith scene's bearing law: [`FOOTPAD_BEARING`] from the slow
/// penetration test, with the hardening and unloading of [`FOOTPAD_LANDING`] fitted to the
/// scene's own DEM landings; default friction.
pub fn footpad_bearing_law() -> BearingLaw {
    let mut l = BearingLaw::new(FOOTPAD_BEARING.0, FOOTPAD_BEARING.1).expect("stored fit is valid");
    l.k2 = FOOTPAD_LANDING.0;
    l.k_unload = FOOTPAD_LANDING.1;
    l.validate().expect("stored fit is valid");
    l
}

/// The bearing law's landing terms (k2 Pa/m2, k_unload Pa/m), fitted by least squares in
/// the logarithms of the peak overload, the sinkage and the rebound speed of the analytic
/// footpad landing against the DEM's (footpad-regolith, 77.6 kg, flat, 2 and 3.6 m/s),
/// with p0 and k kept from the penetration test. Regenerate (2026-12-13, a minute):
///
/// ```text
/// touchdown land --scene footpad-regolith --speed 2 --json --out results/fit-fp2 > fp2.json
/// touchdown land --scene footpad-regolith --speed 3.6 --json --out results/fit-fp36 > fp36.json
/// cargo run --release --example analytic_fit -- landfit fp2.json fp36.json
/// ```
///
/// Why these terms and not a rate term: the DEM landings at 0.5, 1, 2 and 3.6 m/s meet the
/// same force at the same depth beyond the first few millimetres (12.3, 12.8 and 9.2 kN at
/// 8 mm at 1, 2 and 3.6 m/s; 34 and 38 kN at 12 mm at 2 and 3.6 m/s), and rebound at 0.8 to
/// 0.85 of their speed. What the slow penetration test misses is not speed but the scene's
/// bed: 50 mm of grains in a container 30 mm wider than the pad (the penetration command
/// refuses such a bed, "the wall carries the load"), a confined layer that hardens as it
/// thins and gives back most of its work.
///
/// The fit leaves: 2 m/s peak 49.2 g against 52.9 (-7%), sinkage 12.1 mm against 12.9
/// (-6%), rebound 1.55 m/s against 1.69 (-9%); 3.6 m/s peak 107.3 g against 106.2 (+1%),
/// sinkage 18.3 mm against 18.3 (-0.5%), rebound 3.37 m/s against 3.03 (+11%). The fitted
/// k_unload is below the virgin tangent at these depths (2.6e8 Pa/m at 18 mm), so the
/// unloading follows the virgin curve down until the line crosses it (the law caps it
/// there): most of the work comes back, as in the DEM.
///
pub const FOOTPAD_LANDING: (f64, f64) = (FIT_K2, FIT_KU);
const FIT_K2: f64 = 7.20064597784189e9;
const FIT_KU: f64 = 2.44640410242027e8;

/// Crush law of the cobweb-lander scene's own buffer material (the time-scaled foil of
/// [`crate::scene::cobweb_lander::lander_foil`], 3/8-.002 core, one particle per cell side),
/// fitted by [`CrushLaw::fit`] to the DEM compression of the scene's own web (0.1 m radius,
/// 15 mm strands, 30 mm core: a 22 mm gauge; 2 m/s, to 60% strain), stress over the web's
/// stamped area (0.0186 m2). Regenerate (2026-12-13, about ten seconds):
///
/// ```text
/// cargo run --release --example analytic_fit -- foil > lander_foil.toml
/// touchdown compress --buffer cobweb --core 3/8-.002 --resolution 1 --web-radius-mm 100 \
///     --strand-mm 15 --height-mm 30 --material lander_foil.toml --strain 0.6 --frames 0 \
///     --out comp-cobweb
/// cargo run --release --example analytic_fit -- compress comp-cobweb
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
/// Read with care. The DEM curve rises elastically (the foil's modulus is 25 times low, so
/// the rise is 25 times soft) to 6.0 MPa at 16.6% strain, collapses to about 0.2 MPa by
/// 25%, and climbs again from 32% as the broken foil packs (5 MPa at 52%). The fit keeps
/// the peak and its strain, takes analyse's plateau (1.24 MPa: the mean stress between the
/// peak and the densification onset, so it carries the collapse's energy, not the 0.2 MPa
/// trough) and, finding no clean densification slope, the elastic modulus for it.
const COBWEB_LAW: [f64; 6] = [
    3.710737285402893e7,
    6.026110886177479e6,
    1.2369443819554555e6,
    2.5812479493287765e-1,
    3.16058590069119e-1,
    3.710737285402893e7,
];

/// Outer radius of the cobweb lander's buffer, m: the web of
/// `scene::cobweb::WebDie::lander` at the scene's 0.1 m.
pub const COBWEB_RADIUS: f64 = 0.1;
/// Height of the cobweb buffer's core, m: the cobweb-lander scene's (the analytic scene
/// uses the DEM lattice's 22 mm gauge, over which the law is fitted).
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
            rigid_ground: false,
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
            rigid_ground: false,
            surface_point: [0.0; 3],
            surface_normal: normal(slope_deg)?,
            dx_max: 2e-5,
            dt_max: 1e-4,
        };
        p.validate()?;
        Ok(p)
    }
}
