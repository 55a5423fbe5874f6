//! The fidelity switch on the command line: `touchdown land --fidelity analytic`, the refusal
//! of `fine`, and `touchdown tradeoff` on a tiny case (one speed, one slope).

use std::path::PathBuf;

mod common;

use common::cli::touchdown;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `touchdown land ARGS --json --out <scratch>`: its JSON, its stderr and the output folder.
fn land_json(name: &str, args: &[&str]) -> (serde_json::Value, String, PathBuf) {
    let out = scratch(name);
    let mut all = vec!["land"];
    all.extend_from_slice(args);
    all.extend(["--json", "--out", out.to_str().unwrap()]);
    let (ok, stdout, stderr) = touchdown(&all);
    assert!(ok, "{stderr}");
    (serde_json::from_str(stdout.trim()).unwrap(), stderr, out)
}

#[test]
fn land_runs_at_the_analytic_level() {
    let (v, _, out) = land_json(
        "land-analytic",
        &["--fidelity", "analytic", "--scene", "cobweb-lander-tiny"],
    );
    assert_eq!(v["fidelity"], "analytic");
    assert_eq!(v["particles"], 0);
    // A 3.6 m/s landing on the calibrated laws: it is stopped and thrown back up.
    assert!(v["peak_overload_g"].as_f64().unwrap() > 1.0, "{v}");
    assert!(v["sinkage_m"].as_f64().unwrap() > 1e-3, "{v}");
    assert_eq!(v["ending"], "rebound");
    assert!(out.join("landing.csv").exists() && out.join("landing.png").exists());
}

#[test]
fn land_refuses_fine_without_a_bed_and_unknown_levels() {
    // `fine` refines the bed: a scene without one has no fine level.
    let (ok, _, stderr) = touchdown(&["land", "--fidelity", "fine", "--scene", "hex-block"]);
    assert!(!ok);
    assert!(
        stderr.contains("'hex-block' has no regolith bed") && stderr.contains("'coarse'"),
        "{stderr}"
    );
    let (ok, _, stderr) = touchdown(&["land", "--fidelity", "medium"]);
    assert!(
        !ok && stderr.contains("unknown fidelity 'medium'"),
        "{stderr}"
    );
}

/// `touchdown tradeoff` of the tiny footpad at one speed and slope, 0.05 s, one thread, into a
/// scratch folder `name`, with `extra` arguments: success, stdout, stderr and the folder.
fn tiny_tradeoff(name: &str, extra: &[&str]) -> (bool, String, String, PathBuf) {
    let out = scratch(name);
    let mut args = vec![
        "tradeoff",
        "--scene",
        "footpad-regolith-tiny",
        "--speed",
        "2",
        "--slope",
        "0",
        "--duration",
        "0.05",
        "--threads",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, stdout, stderr) = touchdown(&args);
    (ok, stdout, stderr, out)
}

/// One speed, one slope, both levels: two rows with every field; the coarse row is its own
/// reference (errors exactly 0), the analytic row's errors are finite numbers.
#[test]
fn tradeoff_on_a_tiny_case_gives_rows_with_the_fields() {
    let (ok, stdout, stderr, out) = tiny_tradeoff("tradeoff", &[]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    let levels: Vec<&str> = rows.iter().map(|r| r["level"].as_str().unwrap()).collect();
    assert_eq!(levels, ["analytic", "coarse"]);
    for r in rows {
        for k in [
            "slope_deg",
            "speed_mps",
            "peak_overload_g",
            "peak_overload_t",
            "peak_angular_acc_radps2",
            "stroke_m",
            "sinkage_m",
            "buffer_energy_j",
            "soil_energy_j",
            "wall_s",
        ] {
            assert!(r[k].as_f64().is_some_and(f64::is_finite), "{k} in {r}");
        }
        for k in ["second_peak_g", "err_stroke", "err_buffer_energy"] {
            assert!(r.get(k).is_some(), "{k} missing in {r}");
        }
        assert_eq!(r["reference"], "coarse");
        assert_eq!(r["speed_mps"], 2.0);
        assert!(r["peak_overload_g"].as_f64().unwrap() > 1.0, "{r}");
    }
    assert_eq!(rows[1]["err_peak_overload"], 0.0);
    assert_eq!(rows[1]["err_sinkage"], 0.0);
    assert!(rows[0]["err_peak_overload"]
        .as_f64()
        .is_some_and(f64::is_finite));
    assert!(rows[0]["err_sinkage"].as_f64().is_some_and(f64::is_finite));
    assert!(out.join("tradeoff.csv").exists() && out.join("tradeoff.png").exists());
    // The rows kept while it ran are gone once the table is whole; each landing was said.
    assert!(!out.join("tradeoff.partial.csv").exists());
    assert!(
        stderr.contains("tradeoff: coarse at 2 m/s on 0 deg: peak"),
        "{stderr}"
    );
    let csv = std::fs::read_to_string(out.join("tradeoff.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}

/// `--against`: the analytic level alone, measured against the coarse row of an earlier
/// run's CSV, gives the same errors to the bit as the run that landed both (the landings
/// are deterministic), and the read row says where it came from; a file of another scene,
/// of an unknown level or holding a landing twice is refused, naming the file and line.
#[test]
fn tradeoff_against_an_earlier_csv_gives_the_same_errors() {
    let run = tiny_tradeoff;
    let (ok, stdout, stderr, first) = run("against-first", &[]);
    assert!(ok, "{stderr}");
    let both: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let csv = first.join("tradeoff.csv");
    let csv_s = csv.to_str().unwrap();
    let (ok, stdout, stderr, _) = run(
        "against-second",
        &["--levels", "analytic", "--against", csv_s],
    );
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    assert_eq!(rows[0]["level"], "analytic");
    assert_eq!(rows[0]["source"], "");
    assert_eq!(rows[1]["level"], "coarse");
    assert_eq!(rows[1]["source"], csv_s);
    assert_eq!(rows[0]["reference"], "coarse");
    for k in [
        "err_peak_overload",
        "err_sinkage",
        "err_soil_energy",
        "peak_overload_g",
    ] {
        assert_eq!(rows[0][k], both["rows"][0][k], "{k}");
    }
    assert_eq!(
        rows[1]["peak_overload_g"],
        both["rows"][1]["peak_overload_g"]
    );

    let text = std::fs::read_to_string(&csv).unwrap();
    let bad = |name: &str, body: String, want: &[&str]| {
        let f = std::env::temp_dir().join(format!("touchdown-{name}-{}.csv", std::process::id()));
        std::fs::write(&f, body).unwrap();
        let (ok, _, stderr, _) = run(
            name,
            &["--levels", "analytic", "--against", f.to_str().unwrap()],
        );
        assert!(!ok, "{name} accepted");
        for w in want {
            assert!(stderr.contains(w), "{name}: {stderr}");
        }
    };
    bad(
        "against-scene",
        text.replace(",footpad-regolith-tiny,", ",cobweb-lander,"),
        &[
            "line 2",
            "scene cobweb-lander",
            "this run lands footpad-regolith-tiny",
        ],
    );
    bad(
        "against-level",
        text.replacen("\ncoarse,", "\nmedium,", 1),
        &["line 3", "unknown fidelity 'medium'"],
    );
    let last = text.lines().last().unwrap();
    bad(
        "against-twice",
        format!("{text}{last}\n"),
        &["coarse at 2 m/s on 0 deg is in the file twice"],
    );
    bad(
        "against-garbage",
        "not,a\ntradeoff,file\n".into(),
        &["line 2"],
    );
}

#[test]
fn scaling_and_sleep_flags_refuse_what_cannot_run() {
    let (ok, _, stderr) = touchdown(&["scaling", "--beds-only", "full", "huge"]);
    assert!(!ok);
    assert!(
        stderr.contains("unknown bed 'huge'") && stderr.contains("zoned4"),
        "{stderr}"
    );
    let (ok, _, stderr) = touchdown(&[
        "land",
        "--fidelity",
        "analytic",
        "--sleep",
        "--scene",
        "footpad-regolith-tiny",
    ]);
    assert!(!ok);
    assert!(stderr.contains("analytic level has no grains"), "{stderr}");
    let (ok, _, stderr) = touchdown(&[
        "land",
        "--sleep",
        "--sleep-speed",
        "0",
        "--scene",
        "footpad-regolith-tiny",
    ]);
    assert!(!ok);
    assert!(stderr.contains("--sleep-speed"), "{stderr}");
}

/// At the coarse level the tiny scene stands on the coarse-grained tiny bed, 2.5 pad radii
/// out and three deep: reported, with no caution. A bed a file lays out 1.5 pad radii out
/// and 1.7 deep (the 5 cm layer the coarse level stood on before) is reported with the
/// caution, in the JSON and as a warning.
#[test]
fn a_dem_landing_reports_its_bed_and_warns_when_it_is_small() {
    let (v, stderr, out) = land_json(
        "land-bed",
        &[
            "--scene",
            "footpad-regolith-tiny",
            "--sleep",
            "--threads",
            "1",
        ],
    );
    assert_eq!(v["bed"]["radius_m"], 0.075);
    assert!(v["bed_caution"].is_null(), "{v}");
    assert!(!stderr.contains("warning: the regolith bed"), "{stderr}");
    let _ = std::fs::remove_dir_all(out);

    let dir = scratch("small-bed");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("small.toml");
    std::fs::write(
        &file,
        "[bed]\npad_radius_m = 0.03\ncontainer_radius_m = 0.045\ndepth_m = 0.05\n\
         zones = [{ grain_radius_m = 0.005 }]\n",
    )
    .unwrap();
    let (v, stderr, out) = land_json(
        "land-small-bed",
        &[
            "--scene",
            file.to_str().unwrap(),
            "--duration",
            "0.02",
            "--threads",
            "1",
        ],
    );
    assert_eq!(v["bed"]["radius_m"], 0.045);
    let caution = v["bed_caution"].as_str().expect("a caution");
    assert!(caution.contains("footprint radii deep"), "{caution}");
    assert!(
        stderr.contains("warning: the regolith bed is smaller"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(out);
    let _ = std::fs::remove_dir_all(dir);
}

/// A plain `touchdown land` lands the study lander, a quarter-scale Froude model: at the
/// model's own speed and duration (1.8 m/s and 0.15 s for 3.6 m/s and 0.3 s at full scale),
/// its own mass, and with the full-scale reading beside the model's: the same overload,
/// four times the stroke, 256 times the energy (Froude factors, to rounding).
#[test]
fn land_defaults_to_the_study_lander_in_its_model_units() {
    let (v, _, _) = land_json("land-study", &["--fidelity", "analytic"]);
    assert_eq!(v["scene"], "study-lander");
    assert_eq!(v["speed_mps"].as_f64(), Some(1.8));
    assert_eq!(v["mass_kg"].as_f64(), Some(18.75));
    let f = &v["full_scale"];
    let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-12);
    let g = |o: &serde_json::Value, k: &str| o[k].as_f64().unwrap();
    assert!(
        near(g(f, "mass_kg"), 1200.0) && near(g(f, "speed_mps"), 3.6),
        "{f}"
    );
    assert_eq!(g(f, "peak_overload_g"), g(&v, "peak_overload_g"));
    assert!(near(g(f, "stroke_m"), 4.0 * g(&v, "stroke_m")), "{f}");
    assert!(
        near(g(f, "impact_energy_j"), 256.0 * g(&v, "impact_energy_j")),
        "{f}"
    );
    assert!(
        near(g(f, "impact_energy_j"), 0.5 * 1200.0 * 3.6 * 3.6),
        "{f}"
    );
    // A scene without a similitude has no full-scale reading.
    let (v, _, _) = land_json(
        "land-tiny-full",
        &["--fidelity", "analytic", "--scene", "cobweb-lander-tiny"],
    );
    assert!(v["full_scale"].is_null() && v["speed_mps"].as_f64() == Some(3.6));
}
