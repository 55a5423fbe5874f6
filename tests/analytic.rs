//! The analytic fidelity level: a landing against an independent ODE of the same law, the
//! impulse against the communication step, the energy book, slopes, extremes, states, and
//! the fits from small DEM runs.

use nalgebra::{UnitQuaternion, Vector3};
use touchdown::coupling::{Outputs, Pose, Twist, TwistRate};
use touchdown::engine::vec3::*;
use touchdown::fidelity::{AnalyticModel, AnalyticParams, BearingLaw, Buffer, CrushLaw};
use touchdown::landing::{default_inertia, master, G0};
use touchdown::scene::compress::{analyse, CompressSpec, CompressTest};
use touchdown::scene::footpad::{PAD_HALF_HEIGHT, START_CLEARANCE, START_POS};
use touchdown::scene::honeycomb::HoneycombSpec;
use touchdown::scene::penetrate::{self, PenetrateSpec};
use touchdown::scene::regolith::BedSpec;

const G_MOON: f64 = 1.62;
const MASS: f64 = 77.57;

/// The footpad on a stiff soil: the bearing law fitted to the scenes' 5 cm bed on rigid
/// ground, the coarse level's until it was coarse-grained (2026-12-13: k from the slow
/// penetration test, k2 and k_unload from its landings). The tests of the model's mechanics
/// (the sub-steps, the books, the slope's geometry) drive paths of millimetres to a few
/// centimetres, which this soil resists with kilonewtons; the stored law of the deep
/// coarse-grained bed is 120 times softer at the surface and is checked by the ODE below.
fn stiff_footpad(slope_deg: f64) -> AnalyticParams {
    let mut p = AnalyticParams::footpad(slope_deg).unwrap();
    p.bearing.k = 1.1034772575894915e7;
    p.bearing.k2 = 7.20064597784189e9;
    p.bearing.k_unload = 2.44640410242027e8;
    p.bearing.validate().unwrap();
    p
}

/// The stiff footpad with a bearing law that has an intercept (the stored fit has none),
/// so the landing also meets the jump p0 A at first touch.
fn footpad_p0() -> AnalyticParams {
    let mut p = stiff_footpad(0.0);
    let k = p.bearing.k;
    p.bearing = BearingLaw::new(5e3, k).unwrap();
    p
}

/// A buffer with about the measured 3/16-.001 core's law (physics.md section 1).
fn buffered(peak: f64) -> AnalyticParams {
    let mut p = stiff_footpad(0.0);
    p.pad_offset = [0.0, 0.0, -0.05];
    p.buffer = Some(Buffer {
        height: 0.05,
        area: 0.3 * std::f64::consts::PI * 0.01,
        law: CrushLaw::new(1e9, peak, 1.47e6, 0.01, 0.55, 2e8).unwrap(),
    });
    p
}

/// Reference: a mass on the pad's spring, integrated independently (RK4, 1e-7 s): depth x
/// of the face below the surface, m x'' = F(x) - m g with F = A (p0 + k x + k2 x^2) on
/// virgin soil and the unloading line A (p(x_max) - k_u (x_max - x)) above the footprint,
/// capped by the virgin curve. Returns the peak force (N) and the deepest sinkage (m).
fn ode(law: &BearingLaw, area: f64, v0: f64) -> (f64, f64) {
    let force = |x: f64, xm: f64| -> f64 {
        if x <= 0.0 {
            0.0
        } else if x >= xm {
            area * (law.p0 + law.k * x + law.k2 * x * x)
        } else {
            let virgin = law.p0 + law.k * x + law.k2 * x * x;
            let line = law.p0 + law.k * xm + law.k2 * xm * xm - law.k_unload * (xm - x);
            (area * line.min(virgin)).max(0.0)
        }
    };
    let dt = 1e-7;
    let (mut x, mut v, mut xm, mut fmax) = (-START_CLEARANCE, v0, 0.0f64, 0.0f64);
    // v is the speed into the ground; the footprint is taken from the step's start (a
    // 1e-7 s lag, far below the tolerance).
    for _ in 0..2_000_000 {
        let acc = |x: f64| G_MOON - force(x, xm) / MASS;
        let (k1x, k1v) = (v, acc(x));
        let (k2x, k2v) = (v + 0.5 * dt * k1v, acc(x + 0.5 * dt * k1x));
        let (k3x, k3v) = (v + 0.5 * dt * k2v, acc(x + 0.5 * dt * k2x));
        let (k4x, k4v) = (v + dt * k3v, acc(x + dt * k3x));
        x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        xm = xm.max(x);
        fmax = fmax.max(force(x, xm));
        if x < -START_CLEARANCE && v < 0.0 {
            break;
        }
    }
    (fmax, xm)
}

fn land(params: AnalyticParams, speed: f64, h: f64) -> Vec<master::Step> {
    let mut m = AnalyticModel::new(params).unwrap();
    let body = master::lander(MASS, default_inertia(MASS, 0.1), START_POS, speed);
    master::land(&mut m, body, [0.0, 0.0, -G_MOON], h, 0.3).unwrap()
}

/// Flat rigid pad at 3.6 m/s, master step 1e-5 s: peak force and sinkage within 1% of the
/// ODE. The master's explicit one-step delay costs about (omega h) / 2 ~ 0.04% at omega =
/// 72 rad/s, the mean-over-a-step peak less still: 1% is a fair bound.
#[test]
fn flat_landing_matches_the_ode_of_the_same_law() {
    for params in [
        AnalyticParams::footpad(0.0).unwrap(),
        stiff_footpad(0.0),
        footpad_p0(),
    ] {
        let steps = land(params, 3.6, 1e-5);
        let (peak_g, _, sink) = master::summary(&steps);
        let area = std::f64::consts::PI * 0.01;
        let (f_ode, x_ode) = ode(&params.bearing, area, 3.6);
        let f = peak_g * MASS * G0;
        println!("peak {f:.1} N vs ODE {f_ode:.1} N; sinkage {sink:.5} m vs {x_ode:.5} m");
        assert!((f / f_ode - 1.0).abs() < 0.01, "{f} vs {f_ode}");
        assert!((sink / x_ode - 1.0).abs() < 0.01, "{sink} vs {x_ode}");
        // It rebounds, off the stiff unloading line.
        assert!(steps.last().unwrap().body.vel[2] > 0.0);
    }
}

/// Drives the model along a prescribed path: from the start pose at `v0` (m/s, down
/// negative) with a constant acceleration `a` (m/s2, given as the input rate, which the
/// model integrates exactly), for `time` s in steps of `h`. Returns the outputs.
fn drive(m: &mut AnalyticModel, start: V3, v0: V3, a: V3, time: f64, h: f64) -> Vec<Outputs> {
    let n = (time / h).round() as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            let pose = Pose {
                pos: add(add(start, scale(v0, t)), scale(a, 0.5 * t * t)),
                rot: UnitQuaternion::identity(),
            };
            let tw = Twist {
                vel: add(v0, scale(a, t)),
                omega: [0.0; 3],
            };
            let rate = TwistRate {
                acc: a,
                alpha: [0.0; 3],
            };
            m.do_step(t, h, &pose, &tw, Some(&rate)).unwrap()
        })
        .collect()
}

/// In and out again (down at 0.8 m/s, turning at 0.05 s, out by 0.1 s), rigid pad and
/// buffered: the impulse over the same path for h = 1e-5 .. 0.05 s agrees within 1% (the
/// sub-steps are set by dx_max and dt_max, not by h; what is left is where a sub-step
/// boundary falls on the path).
#[test]
fn impulse_does_not_depend_on_the_communication_step() {
    for params in [footpad_p0(), buffered(2.19e6)] {
        let start = add(scale(params.pad_offset, -1.0), [0.0, 0.0, -0.001]);
        let imp = |h: f64| {
            let mut m = AnalyticModel::new(params).unwrap();
            let out = drive(&mut m, start, [0.0, 0.0, -0.8], [0.0, 0.0, 16.0], 0.1, h);
            out.iter().map(|o| o.force[2] * h).sum::<f64>()
        };
        let base = imp(1e-5);
        assert!(base > 10.0, "{base}");
        for h in [1e-4, 1e-3, 1e-2, 0.05] {
            let j = imp(h);
            println!("h {h}: impulse {j:.6} N s (1e-5 s: {base:.6})");
            assert!((j / base - 1.0).abs() < 0.01, "h {h}: {j} vs {base}");
        }
    }
}

/// The energy book: the lander's work on the contact against the buffer's crush energy,
/// the soil's work and friction. Rigid pad and a buffer whose peak is its plateau: the
/// trapezoids' error only, 1e-4 of the work. A buffer with a collapse peak snaps (it
/// softens faster than the soil unloads), and the snap's loss, which the massless
/// interface cannot hold, shows in the residual: 0.4% here, 1% allowed.
#[test]
fn energy_books_close() {
    for (params, tol) in [
        (footpad_p0(), 1e-4),
        (buffered(1.47e6), 1e-4),
        (buffered(2.19e6), 0.01),
    ] {
        let start = add(scale(params.pad_offset, -1.0), [0.0, 0.0, -0.001]);
        let mut m = AnalyticModel::new(params).unwrap();
        let out = drive(&mut m, start, [0.0, 0.0, -1.6], [0.0, 0.0, 16.0], 0.2, 1e-3);
        let last = out.last().unwrap();
        let work = last.buffer_energy + last.soil_energy;
        println!(
            "stroke {:.4} m, buffer {:.2} J, soil {:.2} J, residual {:.3e} J",
            last.stroke, last.buffer_energy, last.soil_energy, last.residual
        );
        assert!(work > 100.0, "{work}");
        assert!(
            last.residual.abs() < tol * work,
            "{} of {work}",
            last.residual
        );
        if params.buffer.is_some() {
            assert!(last.stroke > 0.01 && last.buffer_energy > 0.0);
        }
    }
}

/// On a 10 deg slope an upright pad falling straight down meets the ground with its edge:
/// the force has a normal part along the tilted normal and a friction part against the
/// down-slope slip, within Coulomb's cap, and a torque turns the lander. Tilted to lie flat on the slope and
/// moving along its normal, the force is along the normal with no friction and no torque.
#[test]
fn a_slope_tilts_the_force_and_gives_friction() {
    let slope = 10.0f64;
    let params = stiff_footpad(slope);
    let n = params.surface_normal;
    let mut m = AnalyticModel::new(params).unwrap();
    let out = drive(&mut m, START_POS, [0.0, 0.0, -1.0], [0.0; 3], 0.03, 1e-3);
    let o = out.last().unwrap();
    let f_n = dot(o.force, n);
    let f_t = norm(sub(o.force, scale(n, f_n)));
    println!("force {:?}, torque {:?}", o.force, o.torque);
    assert!(f_n > 100.0);
    // The normal leans down-slope (+x); the pad slips down-slope, so friction points up.
    assert!(n[0] > 0.17);
    let down = [slope.to_radians().cos(), 0.0, -slope.to_radians().sin()];
    assert!(
        dot(o.force, down) < 0.0,
        "friction opposes the down-slope slip"
    );
    assert!(f_t > 0.1 * f_n && f_t <= 0.44 * f_n * (1.0 + 1e-9));
    assert!(o.torque[1].abs() > 1.0, "the edge contact turns the lander");

    let q = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), slope.to_radians());
    let mut m = AnalyticModel::new(params).unwrap();
    let h = 1e-3;
    let mut last = Outputs::default();
    for k in 0..30 {
        let t = k as f64 * h;
        let pose = Pose {
            pos: scale(n, PAD_HALF_HEIGHT + 0.001 - 0.5 * t),
            rot: q,
        };
        let tw = Twist {
            vel: scale(n, -0.5),
            omega: [0.0; 3],
        };
        last = m.do_step(t, h, &pose, &tw, None).unwrap();
    }
    let f_n = dot(last.force, n);
    assert!(f_n > 100.0);
    assert!(norm(sub(last.force, scale(n, f_n))) < 1e-9 * f_n);
    assert!(norm(last.torque) < 1e-9 * f_n);
}

/// No NaN, no error, at a crawl and at 10 m/s, rigid and buffered, flat and sloped, at a
/// fine and at a coarse communication step. The coarse one is 5 ms: the explicit master
/// (not the model) is stable only for h < 2 / omega, and the stored law's unloading line
/// makes the resting pad a spring of A k_u = 1.2e9 N/m, omega = sqrt(K / m) = 3,900 rad/s
/// (h = 1e-4 s: omega h = 0.4); at 5 ms the master rings on it, and finite is what is
/// asked.
#[test]
fn extremes_stay_finite() {
    for params in [
        AnalyticParams::footpad(0.0).unwrap(),
        AnalyticParams::footpad(15.0).unwrap(),
        buffered(2.19e6),
    ] {
        for speed in [0.1, 10.0] {
            for h in [1e-4, 0.005] {
                let steps = land(params, speed, h);
                for s in &steps {
                    let o = &s.out;
                    assert!(
                        finite(o.force) && finite(o.torque) && o.residual.is_finite(),
                        "{speed} m/s, h {h}: {o:?}"
                    );
                    assert!(o.sinkage.is_finite() && o.stroke.is_finite());
                }
                assert!(steps.iter().any(|s| s.out.force[2] > 0.0));
            }
        }
    }
}

#[test]
fn save_restore_continues_identically_and_refuses_damage() {
    let params = buffered(2.19e6);
    let start = add(scale(params.pad_offset, -1.0), [0.0, 0.0, -0.001]);
    let mut m = AnalyticModel::new(params).unwrap();
    drive(&mut m, start, [0.0, 0.0, -1.0], [0.0; 3], 0.03, 1e-3);
    let saved = m.save();
    let s2 = add(start, [0.0, 0.0, -0.03]);
    let a = drive(&mut m, s2, [0.0, 0.0, -1.0], [0.0; 3], 0.01, 1e-3);
    let mut r = AnalyticModel::restore(&saved).unwrap();
    let b = drive(&mut r, s2, [0.0, 0.0, -1.0], [0.0; 3], 0.01, 1e-3);
    assert_eq!(a, b);
    let mut bad = saved.clone();
    let k = bad.len() - 2;
    bad[k] ^= 0x40;
    let e = AnalyticModel::restore(&bad).err().unwrap().to_string();
    assert!(e.contains("corrupt"), "{e}");
    assert!(AnalyticModel::restore(b"junk").is_err());
    assert!(AnalyticModel::restore(&saved[..saved.len() - 1]).is_err());
}

#[test]
fn bad_inputs_are_named_and_change_nothing() {
    let mut m = AnalyticModel::new(AnalyticParams::footpad(0.0).unwrap()).unwrap();
    let before = m.save();
    let ok = Pose {
        pos: START_POS,
        rot: UnitQuaternion::identity(),
    };
    let tw = Twist::default();
    let nan = Pose {
        pos: [0.0, f64::NAN, 0.0],
        ..ok
    };
    let e = m
        .do_step(0.0, 1e-3, &nan, &tw, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("lander position"), "{e}");
    let skew = Pose {
        rot: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.5, 0.0, 0.0)),
        ..ok
    };
    let e = m
        .do_step(0.0, 1e-3, &skew, &tw, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unit quaternion"), "{e}");
    for h in [0.0, -1e-3, f64::NAN] {
        let e = m.do_step(0.0, h, &ok, &tw, None).unwrap_err().to_string();
        assert!(e.contains("communication step"), "{e}");
    }
    let fast = Twist {
        vel: [f64::INFINITY, 0.0, 0.0],
        ..tw
    };
    assert!(m
        .do_step(0.0, 1e-3, &ok, &fast, None)
        .unwrap_err()
        .to_string()
        .contains("lander velocity"));
    assert_eq!(before, m.save());
    let mut p = AnalyticParams::footpad(0.0).unwrap();
    p.pad_radius = -1.0;
    assert!(AnalyticModel::new(p)
        .err()
        .unwrap()
        .to_string()
        .contains("pad radius"));
}

/// A small DEM compression (the calibrated 3/16-.001 core at 2 per side, 3 cells square,
/// 5 mm tall, to 30%: a few seconds): the fitted law's plateau and peak are analyse's own,
/// bit for bit (the fit takes them from it), and the law's curve crosses the DEM's energy
/// at the densification onset within 20% (the law is a line where the DEM curve is not).
#[test]
fn crush_fit_of_a_small_dem_run_keeps_the_analysed_plateau() {
    let core: touchdown::scene::core::Core = "3/16-.001".parse().unwrap();
    let side = 3.0 * core.cell;
    let mut hs = HoneycombSpec::new(core, 5e-3, [side, side], 2);
    hs.material.tensile_strength = 214.6625e6;
    hs.material.shear_strength = 123.9355e6;
    hs.imperfection = 0.05;
    let mut spec = CompressSpec::new(hs, 2.0, 0.3);
    spec.ledger = false;
    spec.samples = 200;
    let mut t = CompressTest::new(spec).unwrap();
    let o = t.run(&mut |_, _, _| {});
    let s = analyse(&o.curve);
    let law = CrushLaw::fit(&o.curve, o.gauge).unwrap();
    println!("{s:?}\n{law:?}, {} steps in {:.1} s", o.steps, o.wall_s);
    assert_eq!(Some(law.plateau), s.plateau_stress_pa);
    assert_eq!(law.peak, s.peak_stress_pa);
    let e_d = law.densification;
    let dem = o
        .curve
        .iter()
        .find(|p| p.strain >= e_d)
        .map(|p| p.energy)
        .unwrap();
    let (sigma, st) = law.stress(e_d, Default::default());
    let mine = law.energy(sigma, st) * o.area * o.gauge;
    assert!((mine / dem - 1.0).abs() < 0.2, "{mine} J vs DEM {dem} J");
}

/// A small DEM penetration (a 0.05 m pad into a 0.09 m bed of 5 mm grains, 5 cm deep, to
/// 25 mm: about ten seconds) fitted by the same line as the stored footpad constants.
/// Pinned: p0 = 0 (the free line's intercept is negative), k = 1.1406e7 Pa/m from
/// `touchdown penetrate --resolution 5 --pad-radius 0.05 --bed-radius 0.09 --bed-depth 0.05
/// --max-sinkage 0.025 --json` and `analytic_fit penetrate` (2026-12-13). The engine is
/// deterministic, so a drift means the bed or the contact law changed. A pour is chaotic,
/// though: a last-bit change in the wall law (a vectorised wall kernel, tried and reverted)
/// moved this k by 25%, so the pin flags any change to the arithmetic of the pour, not only
/// a change of the regolith; re-pin it (with the command above) when such a change is meant,
/// and look at the stored constants in src/fidelity/params.rs then. The line must also
/// describe the curve: rms under 25% of the largest pressure.
#[test]
fn bearing_fit_of_a_small_dem_run() {
    let spec = PenetrateSpec {
        bed: BedSpec {
            radius: 0.09,
            depth: 0.05,
            fine_radius: 0.005,
            growth: 1.0,
            fine_zone: 0.09,
            seed: 1,
            ..Default::default()
        },
        pad_radius: 0.05,
        speed: 0.05,
        max_sinkage: 0.025,
        gravity: G_MOON,
    };
    let r = penetrate::run(&spec, &mut |_, _| {}).unwrap();
    let f = BearingLaw::fit_line(&r.sinkage_m, &r.pressure_pa).unwrap();
    let pmax = r.pressure_pa.iter().cloned().fold(0.0, f64::max);
    println!("{f:?}, max {pmax} Pa");
    let k = 1.1406e7;
    assert!((f.k / k - 1.0).abs() < 0.02, "{f:?}");
    assert!(f.p0 <= 0.02 * k * 0.025, "{f:?}");
    assert!(f.rms < 0.25 * pmax);
}

/// The penetration test on a scene's own bed (the tiny cobweb lander's coarse-grained bed,
/// 340 grains): the scene's pad is pushed to the depth asked, the sinkage it reports rises
/// with each sample, the pressure grows with depth (its last tenth above its first tenth: a
/// bed carries more deeper, by its surcharge), and a fit is made; a push past half the bed's
/// depth, or on a slope, is refused by name.
#[test]
fn the_penetration_test_pushes_a_scenes_pad_into_its_own_bed() {
    use touchdown::scene::bed_cache::BedFolders;
    use touchdown::scene::bed_folder::cache_folder;
    use touchdown::scene::catalog::{self, BedLevel, SceneParams};
    let p = SceneParams::default();
    let bed = catalog::bed_at("cobweb-lander-tiny", &p, BedLevel::Coarse)
        .unwrap()
        .unwrap();
    let folder = cache_folder(None);
    let folders = || BedFolders::cache(folder.as_deref());
    let r = penetrate::run_on_bed(&bed, folders(), 0.25, 0.02, &mut |_, _| {}).unwrap();
    let s = &r.sinkage_m;
    assert!(*s.last().unwrap() >= 0.02 && s.windows(2).all(|w| w[1] > w[0]));
    let tenth = s.len() / 10;
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let q = &r.pressure_pa;
    assert!(mean(&q[q.len() - tenth..]) > mean(&q[..tenth]), "{:?}", q);
    assert!(r.bekker.is_some() && r.bulk_density > 1000.0);
    let e = penetrate::run_on_bed(&bed, folders(), 0.25, 0.5, &mut |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("half the bed's"), "{e}");
    let sloped = touchdown::scene::bed::FootpadParams {
        slope_deg: 5.0,
        ..bed
    };
    let e = penetrate::run_on_bed(&sloped, folders(), 0.25, 0.02, &mut |_, _| {}).unwrap_err();
    assert!(e.to_string().contains("flat bed"), "{e}");
}

/// The four-leg lander at the analytic level: on flat ground its four identical feet, each
/// its own footprint model, carry a quarter of the lander each, so its overload, sinkage
/// and rebound are those of one tiny footpad carrying a quarter of the mass (by symmetry,
/// to rounding: 1e-9), and it does not turn. On a 10 deg slope the up-slope feet touch
/// first: the lander turns, and the landing still ends with it pushed up and out.
#[test]
fn four_legs_carry_a_quarter_each_and_turn_on_a_slope() {
    use touchdown::landing::{self, LandingConfig};
    let run = |scene: &str, mass: f64, slope: f64| {
        let cfg = LandingConfig {
            scene: scene.into(),
            fidelity: touchdown::fidelity::Level::Analytic,
            mass: Some(mass),
            slope_deg: slope,
            duration: 0.1,
            ..Default::default()
        };
        landing::land(&cfg, landing::model(&cfg).unwrap(), |_| {}).unwrap()
    };
    let m = 28.0;
    let four = run("four-leg-lander", m, 0.0);
    let one = run("footpad-regolith-tiny", m / 4.0, 0.0);
    let (a, b) = (four.summary(), one.summary());
    for (what, x, y) in [
        ("peak overload", a.peak_overload_g, b.peak_overload_g),
        ("sinkage", a.sinkage_m, b.sinkage_m),
        ("rebound", a.rebound_speed_mps, b.rebound_speed_mps),
    ] {
        assert!(
            (x / y - 1.0).abs() < 1e-9,
            "{what}: four legs {x}, one foot {y}"
        );
    }
    assert!(
        a.peak_angular_acc_radps2 < 1e-6,
        "{}",
        a.peak_angular_acc_radps2
    );
    let sloped = run("four-leg-lander", m, 10.0).summary();
    assert!(
        sloped.peak_angular_acc_radps2 > 10.0,
        "{}",
        sloped.peak_angular_acc_radps2
    );
    assert!(sloped.peak_overload_g > 1.0 && sloped.rebound_speed_mps > 0.0);
}
