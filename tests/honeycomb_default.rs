//! The default foil (`al5052-ductile`, calibrated at 2 particles per cell side on 1/8-.001
//! and 3/16-.001 only) as a honeycomb: cores it was not fitted to against their measured
//! plateaus, and the crush curve's three regimes.

use touchdown::scene::calibrate::{ciepielewski_2022, predict, CalibrateSpec};
use touchdown::scene::compress::{CompressSpec, CompressTest, Direction, Outcome};
use touchdown::scene::core::Core;
use touchdown::scene::foils;
use touchdown::scene::honeycomb::HoneycombSpec;

/// Reference: Ciepielewski et al. 2022 (physics.md section 1), the two cores the calibration
/// did not see, 1/8-.0007 (1.53 MPa) and 3/16-.0007 (0.98 MPa), crushed as the calibration
/// crushed its own cores. Tolerance 15%, the bar for a prediction: the lattice's
/// plateau follows (t/D)^1 where measured cores follow about (t/D)^1.3-1.5, so a one-scale
/// foil cannot do better than about 10% across this range (measured +3.1% and +7.8%).
#[test]
fn cores_outside_the_calibration_are_predicted_within_15_percent() {
    let foil = foils::ductile(2).unwrap();
    let spec = CalibrateSpec::standard(2, foil.clone());
    let (_, checks) = ciepielewski_2022();
    for m in &checks {
        let r = predict(&spec, m, &foil).unwrap();
        println!(
            "{}: plateau {:.3} MPa, measured {:.3} MPa ({:+.1}%)",
            r.core,
            r.plateau_pa / 1e6,
            r.target_plateau_pa / 1e6,
            100.0 * r.plateau_error
        );
        assert!(
            r.plateau_error.abs() < 0.15,
            "{}: plateau {} Pa against {} Pa",
            r.core,
            r.plateau_pa,
            r.target_plateau_pa
        );
    }
}

fn crush(direction: Direction, strain: f64) -> Outcome {
    let core: Core = "1/8-.001".parse().unwrap();
    let mut hs = HoneycombSpec::new(core, 10e-3, [12e-3, 12e-3], 2);
    hs.material = foils::ductile(2).unwrap();
    hs.imperfection = 0.05;
    let mut spec = CompressSpec::new(hs, 2.0, strain);
    spec.direction = direction;
    spec.samples = 200;
    let mut t = CompressTest::new(spec).unwrap();
    t.run(&mut |_, _, _| {})
}

/// The study's three regimes out of plane: a linear rise to a peak at a few percent strain,
/// a stable plateau, then densification, where the stress climbs back above the peak.
/// Reference: the measured curves (physics.md section 1): the peak at about 1.6x the
/// plateau (4.24 / 2.64 MPa for this core), densification from 0.41 (impact) to 0.55
/// (quasi-static) volumetric strain. The bands: the peak within the first 10% of strain and
/// above the plateau (the mean stress between 20% and 40% strain); the plateau flat, each
/// sample within 25% of its mean (a folding lattice's serrations, one fold per particle
/// row); the stress back above the peak (the onset of densification) between 0.35 and 0.65,
/// the measured range widened by 0.06 on each side for a lattice two particles across a
/// wall; and the stress at 75% strain above the plateau.
///
/// The summary's efficiency criterion is not used for the onset: the folded walls stack
/// into a second, higher plateau (about 10 MPa from 50% to 70% strain) that it reads as
/// still crushing, and it puts the onset at 0.69.
#[test]
fn the_default_foil_rises_crushes_at_a_plateau_and_densifies() {
    let o = crush(Direction::T, 0.75);
    let s = &o.summary;
    let mid: Vec<f64> = o
        .curve
        .iter()
        .filter(|p| p.strain > 0.2 && p.strain < 0.4)
        .map(|p| p.stress)
        .collect();
    let plateau = mid.iter().sum::<f64>() / mid.len() as f64;
    let onset = s.densification_strain_peak_rise.expect("densification");
    println!(
        "peak {:.3} MPa at {:.3}, plateau {:.3} MPa, stress back over the peak at {onset:.3}, \
         {} bonds broken",
        s.peak_stress_pa / 1e6,
        s.peak_strain,
        plateau / 1e6,
        o.bonds_broken
    );
    assert!(s.peak_strain < 0.10, "peak at strain {}", s.peak_strain);
    assert!(
        s.peak_stress_pa > plateau,
        "peak {} plateau {plateau}",
        s.peak_stress_pa
    );
    for x in &mid {
        assert!(
            (x / plateau - 1.0).abs() < 0.25,
            "plateau not flat: {x} Pa against a mean of {plateau} Pa"
        );
    }
    assert!((0.35..0.65).contains(&onset), "densification at {onset}");
    let last = o.curve.last().unwrap().stress;
    assert!(
        last > plateau,
        "stress at 75% {last} Pa under the plateau {plateau} Pa"
    );
}
