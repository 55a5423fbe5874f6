//! Honeycomb compression: the elastic slope against the lattice's analytic stiffness, the
//! absorbed energy against the engine's own work books, and the CLI's files and errors.

mod common;

use common::cli::touchdown;

use touchdown::scene::compress::{CompressSpec, CompressTest, CurvePoint, Direction};
use touchdown::scene::core::Core;
use touchdown::scene::honeycomb::HoneycombSpec;

/// Least-squares slope of stress against strain past 0.2% strain (past the start-up wave).
fn elastic_slope(curve: &[CurvePoint]) -> f64 {
    let pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|p| p.strain > 0.002)
        .map(|p| (p.strain, p.stress))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

fn core_18() -> Core {
    "1/8-.001".parse().unwrap()
}

/// Reference: out of plane, every wall is a column of bonds in series, so the block's
/// stress-strain slope is E t (wall length per unit area, doubled walls twice) = E rho*/rho_s
/// = 70 GPa x 1.5396 t/s = 1.49 GPa for 1/8-.001 (Gibson & Ashby's linear-elastic E3*). A
/// perfect lattice (no imperfection: no wall buckles) crushed to 1% at 0.5 m/s, slope fitted
/// by least squares past 20% of the stroke (to skip the start-up wave). Tolerance 2%: the
/// force oscillates about the static one by about rho c v / (E eps) ~ 1%.
#[test]
fn elastic_slope_matches_analytic_stiffness() {
    let c = core_18();
    let want = 70e9 * c.relative_density();
    let hs = HoneycombSpec::new(c, 3.7e-3, [8e-3, 8e-3], 2);
    let mut spec = CompressSpec::new(hs, 0.5, 0.01);
    spec.samples = 50;
    let mut test = CompressTest::new(spec).unwrap();
    let o = test.run(&mut |_, _, _| {});
    let slope = elastic_slope(&o.curve);
    // The same in force per displacement against the lattice's own count of bonds.
    let k = slope * o.area / o.gauge;
    println!(
        "slope {:.4e} Pa (analytic {want:.4e}), stiffness {k:.4e} N/m (lattice {:.4e}), {} particles, {} steps in {:.2} s",
        slope, o.analytic_stiffness, o.info.particles, o.steps, o.wall_s
    );
    assert_eq!(o.bonds_broken, 0);
    assert!((slope / want - 1.0).abs() < 0.02, "slope {slope} vs {want}");
    assert!((k / o.analytic_stiffness - 1.0).abs() < 0.02);
}

/// Reference: with a constant platen speed the work of an interval is its mean force times
/// its displacement, so the curve's absorbed energy must equal the engine ledger's work of
/// the platen and the moving face layer (booked independently, per step, from the particle
/// forces and the boundary velocities): tolerance 1e-9 relative. The trapezoid integral of
/// the sampled (x, F) curve agrees within 2% (sampling only). A crushing run that breaks bonds.
#[test]
fn absorbed_energy_is_the_integral_of_force() {
    let mut hs = HoneycombSpec::new(core_18(), 5e-3, [8e-3, 8e-3], 2);
    hs.imperfection = 0.05;
    let mut spec = CompressSpec::new(hs, 2.0, 0.2);
    spec.samples = 200;
    let mut test = CompressTest::new(spec).unwrap();
    let o = test.run(&mut |_, _, _| {});
    let e = o.summary.absorbed_energy_j;
    let mut trap = 0.0;
    for w in o.curve.windows(2) {
        trap += 0.5 * (w[0].force + w[1].force) * (w[1].displacement - w[0].displacement);
    }
    println!(
        "energy {e:.6e} J, ledger {:.6e} J, trapezoid {trap:.6e} J, {} bonds broken, {} steps in {:.2} s",
        o.ledger_work_j, o.bonds_broken, o.steps, o.wall_s
    );
    assert!(o.bonds_broken > 0);
    assert!(e > 0.0);
    assert!((e - o.ledger_work_j).abs() < 1e-9 * e);
    assert!((trap / e - 1.0).abs() < 0.02);
}

/// In-plane set-up: the platen pushes along x (L) and the loaded area is W x H.
#[test]
fn in_plane_runs_along_its_axis() {
    let hs = HoneycombSpec::new(core_18(), 2.0e-3, [8e-3, 8e-3], 2);
    let mut spec = CompressSpec::new(hs, 1.0, 0.01);
    spec.direction = Direction::L;
    spec.samples = 20;
    let mut test = CompressTest::new(spec).unwrap();
    let o = test.run(&mut |_, _, _| {});
    assert!((o.area - 8e-3 * o.info.height).abs() < 1e-12);
    assert!(o.gauge > 7e-3 && o.gauge < 9e-3);
    assert!(o.summary.absorbed_energy_j >= 0.0);
}

/// `touchdown compress --json` prints the four fields and writes every file; bad input
/// fails with a message naming the field.
#[test]
fn cli_writes_files_and_names_bad_fields() {
    let dir = std::env::temp_dir().join(format!("td-compress-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let (ok, out, err) = touchdown(&[
        "compress",
        "--core",
        "1/8-.001",
        // One particle per side keeps this cheap; the default ductile foil has no
        // calibration there, so the brittle one.
        "--brittle",
        "--resolution",
        "1",
        "--footprint-mm",
        "8",
        "--height-mm",
        "6",
        "--strain",
        "0.05",
        "--speed",
        "2",
        "--samples",
        "20",
        "--frames",
        "1",
        "--threads",
        "1",
        "--out",
        d,
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    for k in [
        "peak_stress_pa",
        "plateau_stress_pa",
        "densification_strain",
        "absorbed_energy_j",
    ] {
        assert!(v.get(k).is_some(), "{k} missing in {v}");
    }
    for f in [
        "curve.csv",
        "curve.png",
        "particles.pvd",
        "bonds.pvd",
        "particles_0000.vtp",
        "bonds_0000.vtp",
        "particles_0002.vtp",
        "face_before.csv",
        "face_after.csv",
        "summary.json",
    ] {
        assert!(dir.join(f).exists(), "{f} not written");
    }
    let png = std::fs::read(dir.join("curve.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(&dir);
    for (args, field) in [
        (vec!["--core", "1/8"], "CELL-FOIL"),
        (vec!["--core", "1/8-x"], "foil"),
        (vec!["--cell-mm", "-3", "--foil-mm", "0.02"], "cell-mm"),
        (vec!["--core", "1/8-.001", "--height-mm", "-1"], "height-mm"),
        (
            vec!["--core", "1/8-.001", "--resolution", "0"],
            "resolution",
        ),
        (
            vec!["--core", "1/8-.001", "--footprint-mm", "0"],
            "footprint",
        ),
        (vec!["--core", "1/8-.001", "--speed", "-1"], "speed"),
        (vec!["--core", "1/8-.001", "--direction", "Q"], "direction"),
        // The default foil at a resolution it was not calibrated at.
        (
            vec!["--core", "1/8-.001", "--resolution", "1"],
            "calibrated at 2, 3 and 4",
        ),
        (
            vec!["--core", "1/8-.001", "--material", "al5052"],
            "al5052-brittle",
        ),
    ] {
        let mut a = vec!["compress", "--out", d, "--json"];
        a.extend(args);
        let (ok, _, err) = touchdown(&a);
        assert!(!ok);
        assert!(err.contains(field), "'{err}' does not name {field}");
    }
}

/// Reference: a synthetic curve with a known shape: linear rise to 4 MPa at 1% strain, a
/// plateau of 2.5 MPa, then densification 2.5 + 400 (eps - 0.6)^2 MPa. The peak is found
/// within 2%, the plateau within 5% (it includes the drop from the peak), and the
/// densification onset at the efficiency maximum, found here by brute force on the exact
/// curve (0.605): within 0.01.
#[test]
fn analyse_finds_peak_plateau_and_densification() {
    use touchdown::scene::compress::{analyse, CurvePoint};
    let sigma = |e: f64| -> f64 {
        if e < 0.01 {
            400e6 * e
        } else if e < 0.012 {
            4e6 - (e - 0.01) / 0.002 * 1.5e6
        } else if e < 0.6 {
            2.5e6
        } else {
            2.5e6 + 400e6 * (e - 0.6) * (e - 0.6)
        }
    };
    let n = 2000;
    let mut curve = Vec::new();
    let mut w = 0.0;
    let mut best = (0.0, f64::NEG_INFINITY);
    for k in 0..=n {
        let e = 0.8 * k as f64 / n as f64;
        if k > 0 {
            let e0 = 0.8 * (k - 1) as f64 / n as f64;
            w += 0.5 * (sigma(e) + sigma(e0)) * (e - e0);
        }
        if e > 0.012 && w / sigma(e) > best.1 {
            best = (e, w / sigma(e));
        }
        curve.push(CurvePoint {
            time: e,
            displacement: e * 0.01,
            force: sigma(e),
            stress: sigma(e),
            strain: e,
            energy: w,
            broken: 0,
        });
    }
    let s = analyse(&curve);
    println!("{s:?}, efficiency maximum at {}", best.0);
    assert!((s.peak_stress_pa / 4e6 - 1.0).abs() < 0.02);
    assert!((s.plateau_stress_pa.unwrap() / 2.5e6 - 1.0).abs() < 0.05);
    assert!((s.densification_strain - best.0).abs() < 0.01);
    assert!(s.densification_reached);
}

/// The resolution's extremes: the coarsest lattice (one particle per cell side) and the
/// finest allowed (64) carry the same elastic slope, E rho*/rho_s as in
/// `elastic_slope_matches_analytic_stiffness`, within the same 2% (a perfect lattice, a
/// slice of six layers so the finest stays small: 4,128 particles at a step of 4e-10 s);
/// outside the range the spec is refused, naming the limit.
#[test]
fn the_elastic_slope_holds_at_both_resolution_extremes() {
    let c = core_18();
    let want = 70e9 * c.relative_density();
    for n in [1usize, 64] {
        let height = 6.0 * c.side() / n as f64;
        let hs = HoneycombSpec::new(c.clone(), height, [6e-3, 6e-3], n);
        let mut spec = CompressSpec::new(hs, 0.5, 0.01);
        spec.samples = 50;
        let o = CompressTest::new(spec).unwrap().run(&mut |_, _, _| {});
        let slope = elastic_slope(&o.curve);
        println!(
            "{n} per side: {} particles, slope {slope:.4e} Pa vs {want:.4e}",
            o.info.particles
        );
        assert!(o.curve.iter().all(|p| p.stress.is_finite()));
        assert_eq!(o.bonds_broken, 0);
        assert!(
            (slope / want - 1.0).abs() < 0.02,
            "{n} per side: slope {slope} vs {want}"
        );
    }
    for n in [0usize, 65] {
        let hs = HoneycombSpec::new(c.clone(), 1e-3, [6e-3, 6e-3], n);
        let e = CompressTest::new(CompressSpec::new(hs, 0.5, 0.01))
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains("resolution") || e.contains("per cell side"),
            "{n}: {e}"
        );
    }
}
