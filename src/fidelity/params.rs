//! The analytic model's parameters for the scenes, from fits to the DEM calibration tests,
//! stored as constants with the commands that regenerate them.

use nalgebra::{UnitQuaternion, Vector3};

use super::analytic::{AnalyticParams, Buffer};
use super::bearing_law::BearingLaw;
use super::crush_law::CrushLaw;
use crate::engine::vec3::V3;
use crate::engine::EngineError;
use crate::scene::custom_bed::COARSE_FOOTPAD_BEARING;
use crate::scene::footpad::PAD_HALF_HEIGHT;

/// Footpad radius of the footpad-regolith scene, m.
pub const FOOTPAD_RADIUS: f64 = 0.1;

/// Bearing law of the footpad-regolith scene's regolith at the coarse level, (p0 Pa,
/// k Pa/m): the virgin line's terms of the landing fit [`FOOTPAD_LANDING`] describes.
pub const FOOTPAD_BEARING: (f64, f64) = (FIT_P0, FIT_K);
// The virgin curve's numbers live at the scene layer, whose bed-sizing rule reads them:
// regenerate them there.
const FIT_P0: f64 = COARSE_FOOTPAD_BEARING.p0;
const FIT_K: f64 = COARSE_FOOTPAD_BEARING.k;

/// The footpad-regolith scene's bearing law: [`FOOTPAD_BEARING`] and the hardening and
/// unloading of [`FOOTPAD_LANDING`], fitted to the scene's DEM landings on the coarse
/// level's bed; default friction.
pub fn footpad_bearing_law() -> BearingLaw {
    let mut l = BearingLaw::new(FOOTPAD_BEARING.0, FOOTPAD_BEARING.1).expect("stored fit is valid");
    l.k2 = FOOTPAD_LANDING.0;
    l.k_unload = FOOTPAD_LANDING.1;
    l.validate().expect("stored fit is valid");
    l
}

/// The bearing law's hardening and unloading (k2 Pa/m2, k_unload Pa/m), fitted with k (p0
/// = 0) by least squares in the logarithms of the peak overload and the sinkage, and in the
/// rebound speed over the touchdown speed, of the analytic footpad landing against the
/// DEM's (footpad-regolith at the coarse level, on the coarse-grained bed: 77.6 kg, flat,
/// 2 and 3.6 m/s). Regenerate:
///
/// ```text
/// touchdown land --scene footpad-regolith --speed 2 --json --out results/fit-fp2 > fp2.json
/// touchdown land --scene footpad-regolith --speed 3.6 --json --out results/fit-fp36 > fp36.json
/// cargo xtask analytic-fit landfit fp2.json fp36.json
/// ```
///
/// Why the landing and not the slow penetration test: the coarse level's bed is the
/// study's deep graded bed coarse-grained, a loose pour 0.35 m deep that the pad sinks
/// 12-15 cm into, 120 times softer at the surface (k) than the 5 cm layer on rigid ground
/// the earlier scenes stood on (`touchdown penetrate --resolution 5 --pad-radius 0.1
/// --bed-radius 0.17 --bed-depth 0.05`) and hardening with depth (k2) as the grains below
/// are packed. The unloading line comes out very stiff: the deep bed gives back almost
/// nothing, and a softer cap would make the pad rebound where the DEM's does not.
pub const FOOTPAD_LANDING: (f64, f64) = (FIT_K2, FIT_KU);
const FIT_K2: f64 = COARSE_FOOTPAD_BEARING.k2;
const FIT_KU: f64 = 3.935895606058256e10;

/// Crush law of the cobweb-lander scene's own buffer material (the time-scaled foil of
/// [`crate::scene::cobweb_lander::lander_foil`], 3/8-.002 core, one particle per cell side),
/// fitted by [`CrushLaw::fit`] to the DEM compression of the scene's own web (0.1 m radius,
/// 15 mm strands, 30 mm core: a 22 mm gauge; 2 m/s, to 60% strain), stress over the web's
/// stamped area (0.0186 m2). Regenerate (about ten seconds):
///
/// ```text
/// cargo xtask analytic-fit foil > lander_foil.toml
/// touchdown compress --buffer cobweb --core 3/8-.002 --resolution 1 --web-radius-mm 100 \
///     --strand-mm 15 --height-mm 30 --material lander_foil.toml --strain 0.6 --frames 0 \
///     --out comp-cobweb
/// cargo xtask analytic-fit compress comp-cobweb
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

/// Crush law of the study lander's buffer ([`crate::scene::study_lander`]: the
/// Froude-scaled ductile foil `al5052-study`, 3/8-.0007 core, two particles per cell side),
/// fitted by [`CrushLaw::fit`] to the DEM compression of the scene's own web (0.1 m radius,
/// 4 spokes, 1 ring, 15 mm strands, 60 mm core: a 57.7 mm gauge; 1.8 m/s, the model's
/// touchdown speed, to 70% strain), stress over the web's stamped area. Regenerate (about
/// thirty seconds), writing the foil as a file with `touchdown compress`'s built-in name:
///
/// ```text
/// touchdown compress --buffer cobweb --core 3/8-.0007 --resolution 2 --web-radius-mm 100 \
///     --spokes 4 --rings 1 --strand-mm 15 --height-mm 60 --material al5052-study \
///     --strain 0.7 --frames 0 --speed 1.8 --out comp-study
/// cargo xtask analytic-fit compress comp-study
/// ```
///
/// The ductile foil folds at a plateau: 63 kPa at first fold, 60 kPa over the stroke (0.25
/// MPa at full scale), densifying from 49% strain.
pub fn study_crush_law() -> CrushLaw {
    CrushLaw::new(
        STUDY_LAW[0],
        STUDY_LAW[1],
        STUDY_LAW[2],
        STUDY_LAW[3],
        STUDY_LAW[4],
        STUDY_LAW[5],
    )
    .expect("stored fit is valid")
}
/// modulus Pa, peak Pa, plateau Pa, softening, densification, densification modulus Pa.
const STUDY_LAW: [f64; 6] = [
    1.8570646475300875e7,
    6.338601269372442e4,
    6.012923992773727e4,
    3.6784308244836783e-3,
    4.9374736798025814e-1,
    1.0484095792725191e6,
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
            bearing: footpad_bearing_law().on_slope(slope_deg)?,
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
            bearing: footpad_bearing_law().on_slope(slope_deg)?,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Scene files size a bed by the scene layer's copy of the virgin curve; it must be the
    /// footpad law's own, bit for bit, at every depth.
    #[test]
    fn the_bed_sizing_curve_is_the_footpad_laws_virgin_curve() {
        let law = footpad_bearing_law();
        assert_eq!(
            (law.p0, law.k, law.k2),
            (
                COARSE_FOOTPAD_BEARING.p0,
                COARSE_FOOTPAD_BEARING.k,
                COARSE_FOOTPAD_BEARING.k2
            )
        );
        for z in [-0.01, 0.0, 1e-4, 0.0123, 0.15, 0.4, 2.0] {
            assert_eq!(
                law.virgin_work(z).to_bits(),
                COARSE_FOOTPAD_BEARING.work(z).to_bits(),
                "{z} m"
            );
        }
    }
}
