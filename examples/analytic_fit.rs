//! Fits of the analytic model's laws to DEM calibration runs, and an analytic landing with
//! its wall time per simulated second.
//!
//!     cargo run --release --example analytic_fit -- penetrate pen.json   (touchdown penetrate --json)
//!     cargo run --release --example analytic_fit -- compress DIR         (touchdown compress --out DIR)
//!     cargo run --release --example analytic_fit -- land [SPEED] [SLOPE] [H]

use std::path::Path;
use std::time::Instant;

use touchdown::fidelity::{master, AnalyticModel, AnalyticParams, BearingLaw, CrushLaw};
use touchdown::landing::{default_inertia, DEFAULT_BEARING_PRESSURE};
use touchdown::output::csv::read_table;
use touchdown::scene::compress::CurvePoint;
use touchdown::scene::footpad::START_POS;

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let num = |i: usize, d: f64| -> f64 { args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d) };
    match args.first().map(String::as_str) {
        Some("penetrate") => {
            let p = args.get(1).ok_or("penetrate: give the JSON file")?;
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).map_err(|e| format!("{p}: {e}"))?)
                    .map_err(|e| format!("{p}: {e}"))?;
            let vec = |k: &str| -> Vec<f64> {
                v[k].as_array()
                    .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                    .unwrap_or_default()
            };
            let f = BearingLaw::fit_line(&vec("sinkage_m"), &vec("pressure_pa"))
                .map_err(|e| e.to_string())?;
            println!(
                "bearing fit: p0 = {:e} Pa, k = {:e} Pa/m, rms {:.0} Pa",
                f.p0, f.k, f.rms
            );
        }
        Some("compress") => {
            let d = Path::new(args.get(1).ok_or("compress: give the output folder")?);
            let (_, rows) = read_table(&d.join("curve.csv")).map_err(|e| e.to_string())?;
            let s: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(d.join("summary.json")).map_err(|e| e.to_string())?,
            )
            .map_err(|e| e.to_string())?;
            let gauge = s["gauge_m"].as_f64().ok_or("summary.json: no gauge_m")?;
            let curve: Vec<CurvePoint> = rows
                .iter()
                .map(|r| CurvePoint {
                    time: r[0],
                    displacement: r[1],
                    force: r[2],
                    stress: r[3],
                    strain: r[4],
                    energy: r[5],
                    broken: r[6] as u64,
                })
                .collect();
            let l = CrushLaw::fit(&curve, gauge).map_err(|e| e.to_string())?;
            println!("crush fit (gauge {gauge} m): {l:?}");
            println!(
                "  [{:e}, {:e}, {:e}, {:e}, {:e}, {:e}]",
                l.modulus, l.peak, l.plateau, l.softening, l.densification, l.densification_modulus
            );
        }
        Some("land") => {
            let (speed, slope, h) = (num(1, 3.6), num(2, 0.0), num(3, 1e-4));
            let params = AnalyticParams::footpad(slope).map_err(|e| e.to_string())?;
            let r = params.pad_radius;
            let g = 1.62;
            let mass = DEFAULT_BEARING_PRESSURE * std::f64::consts::PI * r * r / g;
            let mut m = AnalyticModel::new(params).map_err(|e| e.to_string())?;
            let body = master::lander(mass, default_inertia(mass, r), START_POS, speed);
            let t0 = Instant::now();
            let steps =
                master::land(&mut m, body, [0.0, 0.0, -g], h, 0.5).map_err(|e| e.to_string())?;
            let wall = t0.elapsed().as_secs_f64();
            let (peak, tp, sink) = master::summary(&steps);
            let sim = steps.last().map(|s| s.t).unwrap_or(0.0);
            println!(
                "analytic footpad landing: {mass:.1} kg at {speed} m/s on {slope} deg, h {h} s: peak {peak:.2} g at {:.2} ms, sinkage {:.2} mm, residual {:.3e} J of {:.1} J",
                tp * 1e3,
                sink * 1e3,
                steps.last().map(|s| s.out.residual).unwrap_or(0.0),
                0.5 * mass * speed * speed
            );
            println!(
                "  wall {:.4} s for {sim:.4} s simulated: {:.4} s per simulated second",
                wall,
                wall / sim
            );
        }
        _ => {
            return Err(
                "usage: analytic_fit penetrate FILE | compress DIR | land [SPEED] [SLOPE] [H]"
                    .into(),
            )
        }
    }
    Ok(())
}
