//! The built-in foils by name: the calibrated ductile 5052 (the default for the material
//! tests), the uncalibrated brittle 5052, the study lander's Froude-scaled ductile foil and
//! the small scenes' time-scaled brittle foil.

use super::honeycomb::FoilMaterial;

/// The default foil of `touchdown compress` and `calibrate`.
pub const DEFAULT: &str = "al5052-ductile";
/// Every built-in foil's name, for messages.
pub const NAMES: &str = "al5052-ductile, al5052-brittle, al5052-study, al5052-lander";

/// The study lander's foil ([`super::study_lander`]).
pub const STUDY: &str = "al5052-study";
/// Length scale of the study lander's model, by which its foil's stresses are scaled
/// (Froude similitude asks a material's stresses to scale as its lengths).
pub const STUDY_LENGTH_SCALE: f64 = 0.25;
/// Factor by which the study foil's modulus is lowered and its density raised on top of the
/// stress scale: its compression test then steps at 2.9e-6 s and the landing at 3.1e-6 s,
/// where the real foil's bonds would need about 2e-7 s.
pub const STUDY_TIME_SCALE: f64 = 50.0;

/// The buffer foil of the study lander's model: the calibrated ductile 5052 at two particles
/// per side, its stresses Froude-scaled by [`STUDY_LENGTH_SCALE`], time-scaled by
/// [`STUDY_TIME_SCALE`].
pub fn study_foil() -> FoilMaterial {
    let base = ductile(2).expect("the r2 ductile foil is calibrated");
    FoilMaterial {
        name: STUDY.into(),
        young: base.young * STUDY_LENGTH_SCALE / STUDY_TIME_SCALE,
        density: base.density * STUDY_TIME_SCALE,
        tensile_strength: base.tensile_strength * STUDY_LENGTH_SCALE,
        shear_strength: base.shear_strength * STUDY_LENGTH_SCALE,
        ..base
    }
}

/// The calibrated ductile foils, one per resolution the calibration ran at (particles per
/// cell side): `touchdown calibrate --resolution N` wrote them, fitted on 1/8-.001 and
/// 3/16-.001 only.
const DUCTILE: [(usize, &str); 3] = [
    (
        2,
        include_str!("../../assets/materials/al5052-ductile-r2.toml"),
    ),
    (
        3,
        include_str!("../../assets/materials/al5052-ductile-r3.toml"),
    ),
    (
        4,
        include_str!("../../assets/materials/al5052-ductile-r4.toml"),
    ),
];

/// The resolutions a calibrated ductile foil exists for.
pub fn ductile_resolutions() -> impl Iterator<Item = usize> {
    DUCTILE.iter().map(|&(n, _)| n)
}

/// The calibrated ductile foil for a lattice of `per_side` particles per cell side. The fitted
/// flow stress depends on the resolution (coarser walls fold in fewer, longer hinges), so a
/// resolution without its own calibration is refused rather than given another's.
pub fn ductile(per_side: usize) -> Result<FoilMaterial, String> {
    let (_, text) = DUCTILE
        .iter()
        .find(|&&(n, _)| n == per_side)
        .ok_or_else(|| {
            format!(
                "the ductile foil {DEFAULT} is calibrated at 2, 3 and 4 particles per cell side, \
                 not {per_side}: choose one of those resolutions, calibrate one \
                 (touchdown calibrate --resolution {per_side}) and pass it as --material, or \
                 take the brittle foil (--brittle)"
            )
        })?;
    FoilMaterial::from_toml(text)
}

/// The built-in foil `name` for a lattice of `per_side` particles per cell side, or None when
/// `name` names none (a material file, then). The brittle 5052 was called `al5052`; that name
/// is refused with the new ones, since it now reads as the default.
pub fn builtin(name: &str, per_side: usize) -> Option<Result<FoilMaterial, String>> {
    Some(match name {
        "al5052-ductile" => ductile(per_side),
        "al5052-brittle" => Ok(FoilMaterial::al5052()),
        "al5052-lander" => Ok(super::cobweb_lander::lander_foil()),
        // Its own lattice: two particles per side, as the foil it scales is calibrated at.
        "al5052-study" if per_side == 2 => Ok(study_foil()),
        "al5052-study" => Err(format!(
            "foil 'al5052-study' is the ductile foil calibrated at 2 particles per cell side \
             (Froude-scaled), not {per_side}"
        )),
        "al5052" => Err(format!(
            "foil 'al5052' is now named 'al5052-brittle' (bonds that shatter past their \
             strength); the default is the calibrated '{DEFAULT}'. The built-in foils: {NAMES}"
        )),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_calibrated_resolution_has_a_ductile_foil_and_others_are_refused() {
        for n in ductile_resolutions() {
            let m = ductile(n).unwrap();
            assert!(m.ductile, "r{n} is not ductile");
            assert!(m.name.ends_with(&format!("r{n}")), "{}", m.name);
        }
        // The fitted flow stress rises with the resolution (docs/src/physics/honeycomb.md).
        let s: Vec<f64> = ductile_resolutions()
            .map(|n| ductile(n).unwrap().tensile_strength)
            .collect();
        assert!(s.windows(2).all(|w| w[0] < w[1]), "{s:?}");
        for n in [0, 1, 5] {
            let e = ductile(n).unwrap_err();
            assert!(e.contains(&format!("not {n}")), "{e}");
        }
    }

    #[test]
    fn names_resolve_and_the_old_name_says_what_it_became() {
        assert!(builtin("al5052-ductile", 2).unwrap().unwrap().ductile);
        assert!(!builtin("al5052-brittle", 1).unwrap().unwrap().ductile);
        assert_eq!(
            builtin("al5052-lander", 1).unwrap().unwrap().name,
            "al5052-lander"
        );
        let e = builtin("al5052", 2).unwrap().unwrap_err();
        assert!(e.contains("al5052-brittle"), "{e}");
        assert!(builtin("foil.toml", 2).is_none());
    }
}
