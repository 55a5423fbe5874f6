//! `touchdown study` end to end at the analytic level on the tiny cobweb lander (seconds):
//! the files it writes, its JSON's shape, its refusals; and `touchdown land --vtk-every` on
//! the tiny coarse scene: the frames and the section at the peak.

use std::path::PathBuf;

mod common;

use common::cli::touchdown;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("touchdown-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_study_at_the_analytic_level_writes_its_files_and_json() {
    let out = scratch("study-analytic");
    let (ok, stdout, stderr) = touchdown(&[
        "study",
        "--fidelity",
        "analytic",
        "--scene",
        "cobweb-lander-tiny",
        "--slopes",
        "0",
        "10",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let slopes = v["slopes"].as_array().unwrap();
    assert_eq!(slopes.len(), 2);
    for (s, deg) in slopes.iter().zip([0.0, 10.0]) {
        assert_eq!(s["slope_deg"].as_f64(), Some(deg));
        for key in [
            "impact_energy_j",
            "buffer_energy_j",
            "soil_energy_j",
            "stroke_m",
            "buffer_height_m",
            "sinkage_m",
            "peak_overload_g",
        ] {
            assert!(s[key].as_f64().is_some(), "{key}: {s}");
        }
        let op = s["overload_peaks"].as_array().unwrap();
        assert!(!op.is_empty(), "{s}");
        assert!(
            op.iter().all(|p| p["t_s"].is_f64() && p["g"].is_f64()),
            "{s}"
        );
        // The soil takes the 3.6 m/s landing: a real impact, energy accounted for.
        assert!(s["impact_energy_j"].as_f64().unwrap() > 1.0);
        assert!(s["peak_overload_g"].as_f64().unwrap() > 1.0);
        // The split closes: what came in (the impact and gravity's work) is what the buffer
        // and the soil took and the lander kept, within the 2% every landing's books close
        // to (tests/analytic.rs, tests/landing.rs).
        let e = |k: &str| s[k].as_f64().unwrap();
        let came = e("impact_energy_j") + e("gravity_work_j");
        let went = e("buffer_energy_j") + e("soil_energy_j") + e("rebound_energy_j");
        assert!(
            (came - went).abs() < 0.02 * came,
            "{came} J in, {went} J out: {s}"
        );
    }
    // Flat ground does not turn the lander; the 10 deg slope does, with its peaks signed.
    assert!(slopes[0]["angular_acc_peaks"]
        .as_array()
        .unwrap()
        .is_empty());
    let ap = slopes[1]["angular_acc_peaks"].as_array().unwrap();
    assert!(
        !ap.is_empty() && ap.iter().all(|p| p["radps2"].is_f64()),
        "{ap:?}"
    );
    let f = v["findings"].as_array().unwrap();
    assert_eq!(f.len(), 10);
    assert!(f
        .iter()
        .all(|x| x["finding"].is_string() && x["detail"].is_string()));
    // One sloped landing cannot show a trend over slopes.
    assert!(f.iter().any(|x| x["holds"].is_null()));
    assert_eq!(f[0]["holds"], true, "{}", f[0]);
    for key in [
        "series_csv",
        "peaks_csv",
        "energy_csv",
        "findings_csv",
        "overload_png",
        "angular_acceleration_png",
    ] {
        let p = v["files"][key].as_str().unwrap();
        assert!(std::path::Path::new(p).exists(), "{key}: {p}");
    }
    // series.csv: a header and one row per step of each slope, both slopes present.
    let csv = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("slope_deg,t_s,overload_g,overload_cfc_g,angular_acc_radps2"));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.iter().any(|r| r.starts_with("0e0,")));
    assert!(rows.iter().any(|r| r.starts_with("1e1,")));
    assert!(rows.iter().all(|r| r.split(',').count() == 10));
}

#[test]
fn the_study_refuses_bad_flags_by_name() {
    for (args, needle) in [
        (vec!["--slopes", "0", "31"], "--slopes"),
        (vec!["--slopes", "-5"], "--slopes"),
        (vec!["--bed-scale", "0.5"], "--bed-scale must be at least 1"),
        (
            vec!["--bed-scale", "1.5"],
            "the analytic level has no bed to enlarge",
        ),
        (
            vec!["--bed-scale", "5", "--fidelity", "coarse"],
            "--bed-scale must lie in [1, 4]",
        ),
        (
            vec![
                "--bed-scale",
                "1.5",
                "--fidelity",
                "coarse",
                "--scene",
                "hex-block",
            ],
            "no regolith bed to enlarge",
        ),
        (
            vec!["--fidelity", "fine", "--scene", "hex-block"],
            "'hex-block' has no regolith bed",
        ),
        (vec!["--fidelity", "medium"], "unknown fidelity 'medium'"),
        (vec!["--vtk-every", "10"], "--vtk-every"),
        (vec!["--cfc", "1000"], "--cfc 1000"),
        (vec!["--speed", "11"], "--speed"),
    ] {
        let out = scratch("study-refused");
        let mut all = vec!["study"];
        all.extend(args.iter().copied());
        all.extend(["--out", out.to_str().unwrap()]);
        let (ok, _, stderr) = touchdown(&all);
        assert!(!ok, "{args:?} was accepted");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        // Refused before anything is written.
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

#[test]
fn land_writes_vtk_frames_and_the_section_at_the_peak() {
    let out = scratch("land-vtk");
    let (ok, stdout, stderr) = touchdown(&[
        "land",
        "--scene",
        "cobweb-lander-tiny",
        "--duration",
        "0.02",
        "--vtk-every",
        "5",
        "--threads",
        "1",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    // Frames at 0, 5, 10, 15 and 20 ms.
    assert_eq!(v["vtk_frames"], 5, "{v}");
    let pvd = std::fs::read_to_string(out.join("frames/landing.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 5);
    let vtp = std::fs::read_to_string(out.join("frames/particles_00002.vtp")).unwrap();
    for array in ["radius", "velocity", "kind"] {
        assert!(vtp.contains(&format!("Name=\"{array}\"")), "{array}");
    }
    // Every particle is in a frame, grains and the buffer's both.
    let n = v["particles"].as_u64().unwrap();
    assert!(vtp.contains(&format!("NumberOfPoints=\"{n}\"")));
    let kinds = vtp
        .split("Name=\"kind\" format=\"ascii\">\n")
        .nth(1)
        .unwrap()
        .split("</DataArray>")
        .next()
        .unwrap();
    assert!(kinds.lines().any(|l| l == "0") && kinds.lines().any(|l| l == "1"));
    assert!(out.join("section.png").exists());
    assert!(v["section_png"].is_string());
    // The analytic level has no particles.
    let (ok, _, stderr) = touchdown(&[
        "land",
        "--fidelity",
        "analytic",
        "--vtk-every",
        "5",
        "--out",
        out.join("analytic").to_str().unwrap(),
    ]);
    assert!(!ok && stderr.contains("--vtk-every"), "{stderr}");
}

/// The default study lands the study lander, a quarter-scale Froude model, and reports it at
/// full scale: a 1,200 kg lander at 3.6 m/s brings 7,776 J (the model's 30.4 J times
/// lambda^-4, to rounding), and at the analytic level the honeycomb does the work the issue
/// sizes it for on flat ground: at least half the impact energy, a stroke under 80% of its
/// height, an overload under 8 g (our assumed design limit for a robotic lander's
/// structure; no limit is published for this class).
#[test]
fn the_default_study_is_the_study_lander_at_full_scale() {
    let out = scratch("study-lander");
    let (ok, stdout, stderr) = touchdown(&[
        "study",
        "--slopes",
        "0",
        "15",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["scene"], "study-lander");
    assert_eq!(v["fidelity"], "analytic");
    assert_eq!(v["similitude"]["length_scale"].as_f64(), Some(0.25));
    assert_eq!(v["similitude"]["model_speed_mps"].as_f64(), Some(1.8));
    let flat = &v["slopes"][0];
    let e = |k: &str| flat[k].as_f64().unwrap();
    let impact = 0.5 * 1200.0 * 3.6 * 3.6;
    assert!(
        (e("impact_energy_j") - impact).abs() < 1e-9 * impact,
        "{flat}"
    );
    assert!(e("buffer_energy_j") >= 0.5 * impact, "{flat}");
    assert!(e("stroke_m") < 0.8 * e("buffer_height_m"), "{flat}");
    assert!(e("peak_overload_g") < 8.0, "{flat}");
    // Full-scale lengths: the model's 57.7 mm gauge is a 0.23 m buffer.
    assert!((e("buffer_height_m") - 0.231).abs() < 1e-3, "{flat}");
    // The 15 deg landing turns the lander: its angular acceleration has peaks, at full
    // scale (a quarter of the model's).
    let ap = v["slopes"][1]["angular_acc_peaks"].as_array().unwrap();
    assert!(!ap.is_empty(), "{}", v["slopes"][1]);
}
