//! `touchdown tradeoff`: the fidelity ladder's measured trade. The same landings (speeds
//! times slopes) at every level this build runs, each quantity's error against the finest
//! level run, and the wall time: one table (CSV, printed or JSON) and a plot of error
//! against wall time per level.
//!
//! `--against` reads the rows of an earlier run's CSV, so that a change to a cheap level is
//! measured against DEM rows that took hours without running them again: the table then
//! holds those rows too (their `source` is the file), and each row's errors are against
//! the finest level at its slope and speed among both.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use serde_json::json;

use touchdown::fidelity::Level;

/// The levels a plain `touchdown tradeoff` runs: `fine` costs tens of minutes per landing.
const DEFAULT_LEVELS: [Level; 2] = [Level::Analytic, Level::Coarse];
use touchdown::landing::{self, LandingConfig};

/// Arguments of `touchdown tradeoff`.
#[derive(Args, Debug)]
pub struct TradeoffArgs {
    /// Scene (as `touchdown land --scene`).
    #[arg(long, default_value = touchdown::scene::catalog::LADDER_SCENE)]
    scene: String,
    /// Vertical touchdown speeds, m/s.
    #[arg(long, num_args = 1.., default_values_t = [2.0, 3.6])]
    speed: Vec<f64>,
    /// Terrain slopes, deg.
    #[arg(long, num_args = 1.., default_values_t = [0.0, 5.0, 10.0, 15.0])]
    slope: Vec<f64>,
    /// Levels to run (default: analytic and coarse; add `fine` for the errors against the
    /// study's bed, at tens of minutes per landing and a bed of its own settled per slope).
    #[arg(long, num_args = 1..)]
    levels: Vec<String>,
    /// Communication step, s.
    #[arg(long, default_value_t = 1e-4)]
    h: f64,
    /// Longest simulated time per landing, s.
    #[arg(long, default_value_t = 0.3)]
    duration: f64,
    /// Worker threads of the DEM (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Folder of settled beds, read and kept (the bed cache; default: $TOUCHDOWN_BEDS, else
    /// $XDG_CACHE_HOME/touchdown/beds, else ~/.cache/touchdown/beds).
    #[arg(long)]
    beds: Option<PathBuf>,
    /// Output folder (default: results/tradeoff-<scene>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Earlier runs' CSVs (`tradeoff.csv`) whose rows, at this run's slopes and speeds and
    /// of levels this run does not run, join the table as references (same scene, step
    /// and duration: checked where the file records them).
    #[arg(long, num_args = 1..)]
    against: Vec<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// One landing of the table (also a line of the CSV, in this order).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// Fidelity level.
    pub level: String,
    /// Slope, deg.
    pub slope_deg: f64,
    /// Vertical touchdown speed, m/s.
    pub speed_mps: f64,
    /// Peak overload, g, and its time, s.
    pub peak_overload_g: f64,
    /// Time of the peak overload, s.
    pub peak_overload_t: f64,
    /// The second distinct overload peak (g) and its time (s), if there is one.
    pub second_peak_g: Option<f64>,
    /// Time of the second peak, s.
    pub second_peak_t: Option<f64>,
    /// Peak angular acceleration, rad/s2.
    pub peak_angular_acc_radps2: f64,
    /// Buffer stroke at the end, m.
    pub stroke_m: f64,
    /// Sinkage at the end, m.
    pub sinkage_m: f64,
    /// Buffer energy at the end, J.
    pub buffer_energy_j: f64,
    /// Soil energy at the end, J.
    pub soil_energy_j: f64,
    /// Wall time of the landing, s (the scene's setup not counted).
    pub wall_s: f64,
    /// Wall time of the scene's setup (bed settling or reading, model building), s.
    pub setup_s: f64,
    /// The level the errors are measured against.
    pub reference: String,
    /// Relative errors against the reference, (this - reference) / |reference|; None where
    /// the reference is too small to divide by (see [`FLOORS`]).
    pub err_peak_overload: Option<f64>,
    /// Of the peak's time.
    pub err_peak_overload_t: Option<f64>,
    /// Of the second peak (None when either has none).
    pub err_second_peak: Option<f64>,
    /// Of the peak angular acceleration.
    pub err_peak_angular_acc: Option<f64>,
    /// Of the stroke.
    pub err_stroke: Option<f64>,
    /// Of the sinkage.
    pub err_sinkage: Option<f64>,
    /// Of the buffer energy.
    pub err_buffer_energy: Option<f64>,
    /// Of the soil energy.
    pub err_soil_energy: Option<f64>,
    /// Scene landed (empty in CSVs that earlier versions wrote).
    #[serde(default)]
    pub scene: String,
    /// Communication step, s (0: not recorded).
    #[serde(default)]
    pub h_s: f64,
    /// Longest simulated time, s (0: not recorded).
    #[serde(default)]
    pub duration_s: f64,
    /// Where the row comes from: empty for a landing of this run, else the CSV it was read
    /// from (`--against`).
    #[serde(default)]
    pub source: String,
}

/// Below these reference values a relative error is not reported: 1 g, 1 ms, 1 rad/s2,
/// 0.1 mm, 0.1 mm, 1 J, 1 J (a footpad has no stroke, a flat landing no turn).
pub const FLOORS: [f64; 7] = [1.0, 1e-3, 1.0, 1e-4, 1e-4, 1.0, 1.0];

fn rel(x: f64, r: f64, floor: f64) -> Option<f64> {
    (r.abs() >= floor).then(|| (x - r) / r.abs())
}

/// The rows landed so far, while a run lasts (`tradeoff.csv` when it ends).
const PARTIAL: &str = "tradeoff.partial.csv";

/// Runs one landing and its figures (errors left empty).
fn run_one(cfg: &LandingConfig) -> Result<Row, String> {
    let t0 = Instant::now();
    let m = landing::model(cfg)?;
    let setup_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let l = landing::land(cfg, m, |_| {})?;
    let wall_s = t1.elapsed().as_secs_f64();
    let s = l.summary();
    // The second distinct peak in time (landing::overload_peaks), whichever is larger.
    let second = s.overload_peaks.get(1).map(|p| (p[0], p[1]));
    Ok(Row {
        level: cfg.fidelity.name().into(),
        slope_deg: cfg.slope_deg,
        speed_mps: cfg.speed,
        peak_overload_g: s.peak_overload_g,
        peak_overload_t: s.peak_overload_t,
        second_peak_g: second.map(|p| p.1),
        second_peak_t: second.map(|p| p.0),
        peak_angular_acc_radps2: s.peak_angular_acc_radps2,
        stroke_m: s.stroke_m,
        sinkage_m: s.sinkage_m,
        buffer_energy_j: s.buffer_energy_j,
        soil_energy_j: s.soil_energy_j,
        wall_s,
        setup_s,
        reference: String::new(),
        err_peak_overload: None,
        err_peak_overload_t: None,
        err_second_peak: None,
        err_peak_angular_acc: None,
        err_stroke: None,
        err_sinkage: None,
        err_buffer_energy: None,
        err_soil_energy: None,
        scene: cfg.scene.clone(),
        h_s: cfg.h,
        duration_s: cfg.duration,
        source: String::new(),
    })
}

/// The rows of an earlier run's CSV that can stand beside this run's: at one of `cases`'
/// slope and speed, of a level none of them runs. Refuses a file that is not a tradeoff
/// CSV, names an unknown level, holds a landing twice, or records another scene, step or
/// duration than `cfg`'s (the first case).
fn read_against(path: &Path, cases: &[LandingConfig]) -> Result<Vec<Row>, String> {
    let name = path.display().to_string();
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("--against {name}: {e}"))?;
    let cfg = &cases[0];
    let mut rows: Vec<Row> = Vec::new();
    let mut unchecked = false;
    for (i, rec) in r.deserialize::<Row>().enumerate() {
        // Line i + 2: the header is line 1.
        let mut row = rec.map_err(|e| format!("--against {name}, line {}: {e}", i + 2))?;
        let level = Level::from_name(&row.level)
            .map_err(|e| format!("--against {name}, line {}: {e}", i + 2))?;
        if row.scene.is_empty() {
            unchecked = true;
        } else if row.scene != cfg.scene || row.h_s != cfg.h || row.duration_s != cfg.duration {
            return Err(format!(
                "--against {name}, line {}: the row is of scene {} at h = {} s for {} s, \
                 this run lands {} at h = {} s for {} s",
                i + 2,
                row.scene,
                row.h_s,
                row.duration_s,
                cfg.scene,
                cfg.h,
                cfg.duration
            ));
        }
        let same = |c: &LandingConfig| c.slope_deg == row.slope_deg && c.speed == row.speed_mps;
        if !cases.iter().any(same) || cases.iter().any(|c| c.fidelity == level) {
            continue;
        }
        if rows.iter().any(|q| {
            q.level == row.level && q.slope_deg == row.slope_deg && q.speed_mps == row.speed_mps
        }) {
            return Err(format!(
                "--against {name}: {} at {} m/s on {} deg is in the file twice",
                row.level, row.speed_mps, row.slope_deg
            ));
        }
        row.source = name.clone();
        rows.push(row);
    }
    if unchecked {
        log::warn!(
            "--against {name}: the file does not record its scene, step and duration (written \
             before they were); it is taken to be of {} at h = {} s for {} s",
            cfg.scene,
            cfg.h,
            cfg.duration
        );
    }
    Ok(rows)
}

/// Fills each row's errors against the row of the finest level at its slope and speed.
pub fn fill_errors(rows: &mut [Row]) {
    let refs: Vec<Row> = rows.to_vec();
    for r in rows.iter_mut() {
        let Some(f) = refs
            .iter()
            .filter(|q| q.slope_deg == r.slope_deg && q.speed_mps == r.speed_mps)
            .max_by_key(|q| Level::from_name(&q.level).ok())
        else {
            continue;
        };
        r.reference = f.level.clone();
        r.err_peak_overload = rel(r.peak_overload_g, f.peak_overload_g, FLOORS[0]);
        r.err_peak_overload_t = rel(r.peak_overload_t, f.peak_overload_t, FLOORS[1]);
        r.err_second_peak = match (r.second_peak_g, f.second_peak_g) {
            (Some(a), Some(b)) => rel(a, b, FLOORS[0]),
            _ => None,
        };
        r.err_peak_angular_acc = rel(
            r.peak_angular_acc_radps2,
            f.peak_angular_acc_radps2,
            FLOORS[2],
        );
        r.err_stroke = rel(r.stroke_m, f.stroke_m, FLOORS[3]);
        r.err_sinkage = rel(r.sinkage_m, f.sinkage_m, FLOORS[4]);
        r.err_buffer_energy = rel(r.buffer_energy_j, f.buffer_energy_j, FLOORS[5]);
        r.err_soil_energy = rel(r.soil_energy_j, f.soil_energy_j, FLOORS[6]);
    }
}

fn write_csv(path: &Path, rows: &[Row]) -> Result<(), String> {
    let e = |e: csv::Error| format!("{}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(e)?;
    for r in rows {
        w.serialize(r).map_err(e)?;
    }
    w.flush().map_err(|e| format!("{}: {e}", path.display()))
}

/// Error of the peak overload (%) against the wall time, per level, as a PNG.
fn write_plot(path: &Path, scene: &str, rows: &[Row], levels: &[Level]) -> Result<(), String> {
    let series: Vec<(String, Vec<(f64, f64)>)> = levels
        .iter()
        .map(|l| {
            let pts = rows
                .iter()
                .filter(|r| r.level == l.name())
                .filter_map(|r| r.err_peak_overload.map(|e| (r.wall_s, 100.0 * e.abs())))
                .collect();
            (l.name().to_string(), pts)
        })
        .collect();
    crate::cli::plot::scatter_log_x(
        path,
        &format!("{scene}: peak-overload error against wall time per landing"),
        &series,
        "wall time per landing (s)",
        "|error of peak overload| against the finest level (%)",
    )
}

fn pct(x: Option<f64>) -> String {
    x.map(|v| format!("{:+.0}%", 100.0 * v))
        .unwrap_or_else(|| "-".into())
}

pub(super) fn run(a: TradeoffArgs) -> Result<(), String> {
    let levels: Vec<Level> = if a.levels.is_empty() {
        DEFAULT_LEVELS.to_vec()
    } else {
        let mut v = Vec::new();
        for n in &a.levels {
            let l = Level::from_name(n).map_err(|e| format!("--levels: {e}"))?;
            v.push(l);
        }
        v.sort();
        v.dedup();
        v
    };
    let mut cases = Vec::new();
    for &slope in &a.slope {
        for &speed in &a.speed {
            for &level in &levels {
                let cfg = LandingConfig {
                    scene: a.scene.clone(),
                    fidelity: level,
                    slope_deg: slope,
                    speed,
                    h: a.h,
                    duration: a.duration,
                    threads: a.threads,
                    beds: super::beds_folder(&a.beds),
                    ..Default::default()
                };
                cfg.validate()?;
                cases.push(cfg);
            }
        }
    }
    let mut earlier = Vec::new();
    for f in &a.against {
        for r in read_against(f, &cases)? {
            if earlier.iter().any(|q: &Row| {
                q.level == r.level && q.slope_deg == r.slope_deg && q.speed_mps == r.speed_mps
            }) {
                return Err(format!(
                    "--against: {} at {} m/s on {} deg is in two files (the second {})",
                    r.level,
                    r.speed_mps,
                    r.slope_deg,
                    f.display()
                ));
            }
            earlier.push(r);
        }
    }
    if !a.against.is_empty() && earlier.is_empty() {
        log::warn!("--against: no row of another level at this run's slopes and speeds");
    }
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "results/tradeoff-{}",
            touchdown::scene::catalog::label(&a.scene)
        ))
    });
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let pb = ProgressBar::new(cases.len() as u64);
    pb.set_style(
        ProgressStyle::with_template("{msg:>34} [{bar:30}] {pos}/{len} landings ({elapsed})")
            .expect("template")
            .progress_chars("=> "),
    );
    let mut rows = Vec::with_capacity(cases.len());
    for cfg in &cases {
        pb.set_message(format!(
            "{} {} m/s {} deg",
            cfg.fidelity, cfg.speed, cfg.slope_deg
        ));
        let row = run_one(cfg).map_err(|e| {
            format!(
                "{} at {} m/s on {} deg: {e}",
                cfg.fidelity, cfg.speed, cfg.slope_deg
            )
        })?;
        // A fine run lasts hours: say what each landing gave (the bar is hidden when
        // stderr is not a terminal) and keep the rows so far, so a stopped run loses only
        // the landing it was in.
        log::info!(
            "tradeoff: {} at {} m/s on {} deg: peak {:.2} g, sinkage {:.1} mm, {:.0} s",
            row.level,
            row.speed_mps,
            row.slope_deg,
            row.peak_overload_g,
            row.sinkage_m * 1e3,
            row.wall_s
        );
        rows.push(row);
        let mut so_far = rows.clone();
        fill_errors(&mut so_far);
        write_csv(&out.join(PARTIAL), &so_far)?;
        pb.inc(1);
    }
    pb.finish_and_clear();
    // The whole table follows; a partial one left would be mistaken for a result.
    let _ = std::fs::remove_file(out.join(PARTIAL));
    // Each landing beside the earlier rows of its slope and speed, coarsest level first.
    rows.extend(earlier);
    rows.sort_by(|p, q| {
        let key = |r: &Row| {
            let slope = a.slope.iter().position(|&x| x == r.slope_deg);
            let speed = a.speed.iter().position(|&x| x == r.speed_mps);
            (slope, speed, Level::from_name(&r.level).ok())
        };
        key(p).cmp(&key(q))
    });
    let mut levels = levels;
    for r in &rows {
        if let Ok(l) = Level::from_name(&r.level) {
            levels.push(l);
        }
    }
    levels.sort();
    levels.dedup();
    fill_errors(&mut rows);
    let csv = out.join("tradeoff.csv");
    let png = out.join("tradeoff.png");
    write_csv(&csv, &rows)?;
    write_plot(&png, &a.scene, &rows, &levels)?;
    if a.json {
        super::print_json(&json!({
            "command": "tradeoff",
            "scene": a.scene,
            "levels": levels.iter().map(|l| l.name()).collect::<Vec<_>>(),
            "rows": rows,
            "csv": csv.display().to_string(),
            "plot": png.display().to_string(),
        }));
        return Ok(());
    }
    println!(
        "tradeoff: {} at {} levels; errors against the finest level run or read",
        a.scene,
        levels.len()
    );
    println!(
        "{:>8} {:>5} {:>4} | {:>8} {:>7} {:>13} {:>9} {:>7} {:>7} {:>7} {:>7} {:>8} | {:>6} {:>6} {:>6} {:>6}",
        "level", "slope", "v", "peak g", "t ms", "2nd peak g@ms", "ang r/s2", "stroke", "sink", "E buf", "E soil", "wall s",
        "e peak", "e ang", "e strk", "e sink"
    );
    for r in &rows {
        let second = match (r.second_peak_g, r.second_peak_t) {
            (Some(g), Some(t)) => format!("{g:.1}@{:.1}", t * 1e3),
            _ => "-".into(),
        };
        println!(
            "{:>8} {:>5} {:>4} | {:>8.1} {:>7.2} {:>13} {:>9.0} {:>6.1}mm {:>5.1}mm {:>6.1}J {:>6.1}J {:>8.3} | {:>6} {:>6} {:>6} {:>6}",
            if r.source.is_empty() { r.level.clone() } else { format!("{}*", r.level) },
            r.slope_deg,
            r.speed_mps,
            r.peak_overload_g,
            r.peak_overload_t * 1e3,
            second,
            r.peak_angular_acc_radps2,
            r.stroke_m * 1e3,
            r.sinkage_m * 1e3,
            r.buffer_energy_j,
            r.soil_energy_j,
            r.wall_s,
            pct(r.err_peak_overload),
            pct(r.err_peak_angular_acc),
            pct(r.err_stroke),
            pct(r.err_sinkage),
        );
    }
    if rows.iter().any(|r| !r.source.is_empty()) {
        println!("* read from --against (its wall time that run's)");
    }
    println!("wrote {} and {}", csv.display(), png.display());
    Ok(())
}
