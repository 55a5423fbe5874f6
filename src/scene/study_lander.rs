//! The study lander (`scenes/study-lander.toml`): a Chang'e-3-class lander on a cobweb
//! honeycomb buffer under its body, built as a Froude-scaled model ([`Similitude`]) at a
//! quarter of full size so that its footprint is the coarse level's 0.1 m pad.
//!
//! # Full scale
//! - Mass 1,200 kg at touchdown, a 120-140 kg rover on top (NASA NSSDC, Chang'e 3;
//!   `../shared/reference/physics.md` section 4), touching down at 3.6-3.9 m/s.
//! - The centre-of-mass height and the inertia are not published. They come from a stated
//!   mass model, [`full_scale_mass_model`]: the descent stage as a uniform 2.0 x 2.0 x 1.2 m
//!   box of 1,060 kg with its centre 1.0 m above the buffer's bottom, and the rover as a
//!   1.5 x 1.0 x 1.0 m box of 140 kg on top of it (centre 2.1 m up). That gives a centre of
//!   mass 1.13 m above the lowest point and principal moments of 654, 668 and 745 kg m2.
//! - The buffer: a cobweb (4 spokes, 1 ring, 60 mm strands) of 0.4 m radius stamped from
//!   a 1.5 in cell core with a 0.0028 in foil (the model's 3/8-.0007 at four times the
//!   size), 0.24 m tall, on a 0.8 m footplate that spreads its crush load over a contact
//!   surface the soil can carry. Its plateau is 0.26 MPa at full scale.
//!
//! # The model
//! Every length a quarter, the same densities and gravity: 18.75 kg, centre of mass 0.282 m
//! up, touching down at 1.8 m/s for 3.6 m/s at full scale. The foil is the calibrated
//! ductile 5052 ([`super::foils::ductile`], two particles per cell side) with its modulus
//! and strengths scaled by the length scale (what Froude similitude asks of a material), and
//! time-scaled by [`TIME_SCALE`] as the other scenes' foil is ([`super::cobweb_lander`]),
//! so that a landing takes minutes.

use super::foils;
use super::similitude::Similitude;
use super::spec::LanderMass;

/// The model's length scale (the study foil is scaled by it: [`foils::STUDY_LENGTH_SCALE`]).
pub const LENGTH_SCALE: f64 = foils::STUDY_LENGTH_SCALE;
/// Factor by which the study foil's modulus is lowered and its density raised, on top of
/// the similitude's stress scale ([`foils::STUDY_TIME_SCALE`]).
pub const TIME_SCALE: f64 = foils::STUDY_TIME_SCALE;
/// The study foil's name, as scene files give it.
pub const FOIL: &str = foils::STUDY;
/// Full-scale touchdown speed, m/s (Chang'e-3's free fall from 4 m: 3.6-3.9 m/s).
pub const FULL_SCALE_SPEED: f64 = 3.6;

pub use foils::study_foil;

/// The similitude of the study lander's model.
pub fn similitude() -> Similitude {
    Similitude::new(LENGTH_SCALE).expect("a valid scale")
}

/// A uniform box of `mass` (kg) and sides `a`, `b`, `c` (m, along x, y, z) with its centre
/// `z` m up the axis.
#[derive(Clone, Copy, Debug)]
struct Block {
    mass: f64,
    sides: [f64; 3],
    z: f64,
}

/// The full-scale lander's figures from its mass model (see the module's docs): mass (kg),
/// principal moments about the centre of mass (kg m2) and the centre of mass's height above
/// the lowest point (m).
pub fn full_scale_mass_model() -> LanderMass {
    let blocks = [
        Block {
            mass: 1060.0,
            sides: [2.0, 2.0, 1.2],
            z: 1.0,
        },
        Block {
            mass: 140.0,
            sides: [1.5, 1.0, 1.0],
            z: 2.1,
        },
    ];
    let mass: f64 = blocks.iter().map(|b| b.mass).sum();
    let com = blocks.iter().map(|b| b.mass * b.z).sum::<f64>() / mass;
    let mut inertia = [0.0; 3];
    for b in &blocks {
        let [a, w, h] = b.sides;
        let own = [
            b.mass * (w * w + h * h) / 12.0,
            b.mass * (a * a + h * h) / 12.0,
            b.mass * (a * a + w * w) / 12.0,
        ];
        // Parallel axes: the blocks stack on the axis, so only x and y move.
        let d2 = b.mass * (b.z - com).powi(2);
        inertia[0] += own[0] + d2;
        inertia[1] += own[1] + d2;
        inertia[2] += own[2];
    }
    LanderMass {
        mass,
        inertia,
        com_height: com,
    }
}

/// The model's figures: the mass model at the model's scale.
pub fn model_mass() -> LanderMass {
    let s = similitude();
    let full = full_scale_mass_model();
    LanderMass {
        mass: s.model_mass(full.mass),
        inertia: full.inertia.map(|i| s.model_inertia(i)),
        com_height: full.com_height * s.length_scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::catalog;

    /// The scene file states the model's figures as numbers a reader can check; they must be
    /// the mass model's, Froude-scaled, to the four digits the file gives.
    #[test]
    fn the_scene_file_holds_the_scaled_mass_model() {
        let sc = catalog::scene("study-lander").unwrap();
        let l = sc.lander.expect("the study lander names its figures");
        let m = model_mass();
        let near = |a: f64, b: f64| (a - b).abs() <= 5e-4 * b.abs();
        assert!(near(l.mass, m.mass), "{} vs {}", l.mass, m.mass);
        assert!(near(l.com_height, m.com_height), "{l:?} vs {m:?}");
        for k in 0..3 {
            assert!(near(l.inertia[k], m.inertia[k]), "{l:?} vs {m:?}");
        }
        assert_eq!(sc.similitude, Some(similitude()));
        let b = sc.buffer.expect("a buffer");
        assert_eq!(b.material, study_foil());
        // Full scale: 1,200 kg, the centre of mass over a metre up.
        let f = full_scale_mass_model();
        assert_eq!(f.mass, 1200.0);
        assert!((1.0..1.3).contains(&f.com_height), "{f:?}");
    }

    /// Froude scaling of the foil: its strengths by the length scale, its modulus by the
    /// length scale over the time scale (the time scale alone keeps the strengths).
    #[test]
    fn the_study_foil_is_the_calibrated_foil_froude_scaled() {
        let base = foils::ductile(2).unwrap();
        let f = study_foil();
        assert!(f.ductile);
        assert_eq!(f.tensile_strength, base.tensile_strength * 0.25);
        assert_eq!(f.shear_strength, base.shear_strength * 0.25);
        assert_eq!(f.young, base.young * 0.25 / TIME_SCALE);
        assert_eq!(f.density, base.density * TIME_SCALE);
    }
}
