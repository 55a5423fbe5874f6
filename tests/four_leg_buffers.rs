//! A four-legged lander with a crushable buffer on each leg (`four-leg-cobweb-lander`:
//! cobweb-lander-tiny's buffer under each of four-leg-lander's feet). Landing level, each
//! leg carries a quarter of the lander, so each must land as the one-buffer lander of a
//! quarter of the mass does; on a slope the feet that meet the ground first must crush
//! most; the analytic level must be four of the one-buffer model exactly; and a state
//! saved mid-landing must continue bit for bit.

use nalgebra::UnitQuaternion;
use touchdown::coupling::{Coupling, Pose, Twist};
use touchdown::fidelity::Level;
use touchdown::landing::{self, LandingConfig, Summary};
// The bed cache folder (tests/run.sh points it at target/fmu/beds): each bed settles once
// for the whole suite instead of once per build.
use touchdown::scene::bed_folder::cache_folder;
use touchdown::scene::catalog::{self, SceneParams};
use touchdown::scene::footpad::START_POS;

const FOUR: &str = "four-leg-cobweb-lander";
const ONE: &str = "cobweb-lander-tiny";

fn land(scene: &str, level: Level, speed: f64, slope: f64, duration: f64, seed: u64) -> Summary {
    let cfg = LandingConfig {
        scene: scene.into(),
        fidelity: level,
        speed,
        slope_deg: slope,
        duration,
        seed,
        threads: 2,
        ..Default::default()
    };
    landing::land(&cfg, landing::model(&cfg).unwrap(), |_| {})
        .unwrap()
        .summary()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The default masses bear the same pressure on each foot, so the four-legged lander
/// (27.9 kg) puts on each leg what the one-buffer lander (7.0 kg) puts on its one. The
/// four feet stand on copies of seed 1's bed, settled again together, so they are four
/// more draws of the bed's grains: they are compared with the one-buffer lander on the
/// beds of seeds 1 to 3. Measured spread of those three on the coarse-grained tiny bed
/// (3.6 m/s, 20 ms; 2026-12-20): peak overload 31.7-34.4 g (+-4%), stroke 0.57-0.85 mm
/// (+-20%), energy into the soil 32.5-34.0 J (+-2%), sinkage 44.7-51.9 mm (+-7.5%); the
/// crush work itself swings by 3x between beds (the buffer is barely past its peak) and is
/// not compared. Tolerances: three times those spreads, as the difference of a mean of four
/// beds and a mean of three.
#[test]
fn each_buffered_leg_lands_as_the_one_buffer_lander_of_a_quarter_of_the_mass() {
    let (v, t) = (3.6, 0.02);
    let ones: Vec<Summary> = (1..=3)
        .map(|s| land(ONE, Level::Coarse, v, 0.0, t, s))
        .collect();
    let four = land(FOUR, Level::Coarse, v, 0.0, t, 1);
    let one = |f: fn(&Summary) -> f64| mean(&ones.iter().map(f).collect::<Vec<_>>());
    eprintln!("four legs: {four:?}");
    assert_eq!(four.strokes_m.len(), 4, "a stroke per buffer");
    assert!(
        (four.impact_energy_j - 4.0 * ones[0].impact_energy_j).abs() < 1e-9 * four.impact_energy_j,
        "the default mass is four feet's: {} J vs {} J",
        four.impact_energy_j,
        ones[0].impact_energy_j
    );
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let g1 = one(|s| s.peak_overload_g);
    assert!(
        rel(four.peak_overload_g, g1) < 0.13,
        "peak overload {} g vs {g1} g",
        four.peak_overload_g
    );
    let soil1 = 4.0 * one(|s| s.soil_energy_j);
    assert!(
        rel(four.soil_energy_j, soil1) < 0.07,
        "energy into the soil {} J vs four times {} J",
        four.soil_energy_j,
        soil1 / 4.0
    );
    let sink1 = one(|s| s.sinkage_m);
    assert!(
        rel(four.sinkage_m, sink1) < 0.22,
        "sinkage {} m vs {sink1} m",
        four.sinkage_m
    );
    let stroke1 = one(|s| s.stroke_m);
    for (k, &x) in four.strokes_m.iter().enumerate() {
        assert!(x > 0.0, "leg {k} did not crush: {:?}", four.strokes_m);
    }
    assert!(
        rel(mean(&four.strokes_m), stroke1) < 0.6,
        "mean leg stroke {:?} vs {stroke1} m",
        four.strokes_m
    );
    // The reported stroke is the deepest-crushed leg's.
    let deepest = four.strokes_m.iter().cloned().fold(0.0, f64::max);
    assert_eq!(four.stroke_m, deepest);
    // Four nearly equal legs keep it level, and its books close as the one-buffer lander's.
    assert!(four.max_tilt_deg < 1.0, "tilted {} deg", four.max_tilt_deg);
    assert!(
        four.energy_residual_j.abs() < 0.02 * four.impact_energy_j,
        "residual {} J of {} J",
        four.energy_residual_j,
        four.impact_energy_j
    );
}

/// On a 10 degree slope the lander comes down level, so the up-slope feet (x < 0: the
/// terrain rises towards -x) reach the ground first and take the first blow alone; the
/// down-slope feet land after the lander has been slowed and pitched. Measured (2 m/s,
/// 25 ms): up-slope legs 0.59 mm, down-slope 0.04 mm; asserted: each up-slope leg more
/// than twice each down-slope one.
#[test]
fn on_a_slope_the_feet_that_land_first_crush_most() {
    let s = land(FOUR, Level::Coarse, 2.0, 10.0, 0.025, 1);
    eprintln!("{s:?}");
    let x = &s.strokes_m;
    // Feet in the order of four_leg::feet: (+a, +a), (-a, +a), (-a, -a), (+a, -a).
    let (up, down) = ([x[1], x[2]], [x[0], x[3]]);
    for u in up {
        for d in down {
            assert!(u > 2.0 * d, "up-slope {up:?} vs down-slope {down:?}");
        }
    }
    assert!(
        s.energy_residual_j.abs() < 0.02 * s.impact_energy_j,
        "residual {} J of {} J",
        s.energy_residual_j,
        s.impact_energy_j
    );
}

/// The analytic level puts the one-buffer model under each foot, so landing level its
/// legs are four copies of the one-buffer lander of a quarter of the mass: the same
/// overload, sinkage and crush to the last bits, four times the energies (rounding only).
/// At 10 m/s, so that the buffers carry the most the law gives them: on the coarse-grained
/// bed's soft bearing law the pad sinks 0.27 m and the buffer stays elastic (its crush
/// peak, 6 MPa on the web, wants some 15 kN, which the law reaches only past half a metre),
/// so what is compared of it is its elastic work, not a crush.
#[test]
fn the_analytic_four_buffered_legs_are_four_one_buffer_models() {
    let one = land(ONE, Level::Analytic, 10.0, 0.0, 0.03, 1);
    let four = land(FOUR, Level::Analytic, 10.0, 0.0, 0.03, 1);
    assert!(
        one.buffer_energy_j > 0.1,
        "the buffer took load: {} J",
        one.buffer_energy_j
    );
    assert_eq!(four.peak_overload_g, one.peak_overload_g);
    assert_eq!(four.sinkage_m, one.sinkage_m);
    assert_eq!(four.strokes_m, vec![one.stroke_m; 4]);
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(
        near(four.buffer_energy_j, 4.0 * one.buffer_energy_j),
        "{} vs {}",
        four.buffer_energy_j,
        one.buffer_energy_j
    );
    assert_eq!(four.max_tilt_deg, 0.0);
}

/// A coupling of four buffers, saved mid-landing and restored, continues bit for bit: the
/// books of every buffer travel with the state.
#[test]
fn a_four_buffered_lander_saved_mid_landing_continues_bit_for_bit() {
    let (w, spec) =
        catalog::build(FOUR, &SceneParams::default(), cache_folder(None).as_deref()).unwrap();
    assert_eq!(spec.buffers.len(), 4);
    let mut c = Coupling::new(w, spec).unwrap();
    let (v, h) = (3.0, 1e-4);
    let step = |c: &mut Coupling, k: usize| {
        let t = k as f64 * h;
        let pose = Pose {
            pos: [START_POS[0], START_POS[1], START_POS[2] - v * t],
            rot: UnitQuaternion::identity(),
        };
        let tw = Twist {
            vel: [0.0, 0.0, -v],
            omega: [0.0; 3],
        };
        c.do_step(t, h, &pose, &tw, None).unwrap()
    };
    // 2.5 mm down: every buffer is crushing.
    for k in 0..8 {
        step(&mut c, k);
    }
    let saved = c.save();
    let a: Vec<_> = (8..14).map(|k| step(&mut c, k)).collect();
    let strokes = c.strokes();
    let mut d = Coupling::restore(&saved).unwrap();
    let b: Vec<_> = (8..14).map(|k| step(&mut d, k)).collect();
    assert_eq!(a, b);
    assert_eq!(strokes, d.strokes());
    assert!(
        strokes.iter().all(|&x| x > 0.0),
        "every buffer crushed: {strokes:?}"
    );
}
