//! The fidelity switch on the command line: `touchdown land --fidelity analytic`, the refusal
//! of `fine`, and `touchdown tradeoff` on a tiny case (one speed, one slope).

use std::path::PathBuf;
use std::process::Command;

fn touchdown(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_touchdown"))
        .args(args)
        .output()
        .expect("touchdown runs");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn land_runs_at_the_analytic_level() {
    let out = scratch("land-analytic");
    let (ok, stdout, stderr) = touchdown(&[
        "land",
        "--fidelity",
        "analytic",
        "--scene",
        "cobweb-lander-tiny",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["fidelity"], "analytic");
    assert_eq!(v["particles"], 0);
    // A 3.6 m/s landing on the calibrated laws: it is stopped and thrown back up.
    assert!(v["peak_overload_g"].as_f64().unwrap() > 1.0, "{v}");
    assert!(v["sinkage_m"].as_f64().unwrap() > 1e-3, "{v}");
    assert_eq!(v["ending"], "rebound");
    assert!(out.join("landing.csv").exists() && out.join("landing.png").exists());
}

#[test]
fn land_refuses_fine_naming_what_is_missing() {
    let (ok, _, stderr) = touchdown(&["land", "--fidelity", "fine", "--scene", "hex-block"]);
    assert!(!ok);
    assert!(
        stderr.contains("fidelity 'fine' is not built") && stderr.contains("resolution"),
        "{stderr}"
    );
    let (ok, _, stderr) = touchdown(&["land", "--fidelity", "medium"]);
    assert!(
        !ok && stderr.contains("unknown fidelity 'medium'"),
        "{stderr}"
    );
}

/// One speed, one slope, both levels: two rows with every field; the coarse row is its own
/// reference (errors exactly 0), the analytic row's errors are finite numbers.
#[test]
fn tradeoff_on_a_tiny_case_gives_rows_with_the_fields() {
    let out = scratch("tradeoff");
    let (ok, stdout, stderr) = touchdown(&[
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
    ]);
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
    let csv = std::fs::read_to_string(out.join("tradeoff.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
}
