//! `touchdown study`: the study's slope series in one command. The landing of
//! `touchdown land` on each slope, read as the study's Figure 23: overload and signed
//! angular acceleration against time, their peaks after a J211 CFC filter, the energy
//! split, the stroke against the buffer's height, and the study's findings checked.
//!
//! Each slope's rows, tables and plots are written as it finishes, so a study stopped
//! part-way keeps the slopes it finished.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::landing_args::LandingArgs;
use touchdown::fidelity::{analytic_scene, Level};
use touchdown::landing::findings::{findings, Finding};
use touchdown::landing::frames::Frames;
use touchdown::landing::peaks::{cfc_corner_hz, Peak};
use touchdown::landing::section::PeakSection;
use touchdown::landing::study::{self, StudySlope};
use touchdown::landing::{self, LandingConfig};
use touchdown::scene::catalog;

/// Arguments of `touchdown study`.
#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Fidelity level: analytic (seconds), coarse (minutes per slope) or fine (tens of
    /// minutes per slope).
    #[arg(long, default_value = "analytic")]
    fidelity: String,
    /// Slopes, deg, each in [0, 30].
    #[arg(long, num_args = 1.., default_values_t = study::STUDY_SLOPES, allow_negative_numbers = true)]
    slopes: Vec<f64>,
    /// Bed enlarged in depth and radius by this factor (>= 1): the convergence check.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    bed_scale: f64,
    /// Scene: a built-in scene or a scene file (see `touchdown land --scene`).
    #[arg(long, default_value = study::STUDY_SCENE)]
    scene: String,
    /// SAE J211 channel frequency class the peaks are read at (60: -3 dB at 100 Hz).
    #[arg(long, default_value_t = study::STUDY_CFC, allow_negative_numbers = true)]
    cfc: f64,
    #[command(flatten)]
    landing: LandingArgs,
    /// Write VTK frames of every particle every MS ms of simulated time (DEM levels), into
    /// frames-<slope>/ of the output folder.
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    vtk_every: Option<f64>,
    /// Output folder (default: results/study-<scene>-<fidelity>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Refuses a level the scene lacks before any landing runs.
fn check_level(cfg: &LandingConfig) -> Result<(), String> {
    let p = cfg.scene_params();
    let e = |e: touchdown::engine::EngineError| {
        format!("--fidelity {}: scene '{}': {e}", cfg.fidelity, cfg.scene)
    };
    match cfg.fidelity {
        Level::Analytic => analytic_scene(&cfg.scene, &p).map(|_| ()).map_err(e),
        l => catalog::bed_at(&cfg.scene, &p, l.bed())
            .map(|_| ())
            .map_err(e),
    }
}

fn io(p: &Path) -> impl Fn(std::io::Error) -> String + '_ {
    move |e| format!("{}: {e}", p.display())
}

/// The files a study writes.
struct Files {
    dir: PathBuf,
    series: PathBuf,
    peaks: PathBuf,
    energy: PathBuf,
    findings: PathBuf,
    overload_png: PathBuf,
    angular_png: PathBuf,
}

impl Files {
    fn new(dir: &Path) -> Self {
        Self {
            dir: dir.to_path_buf(),
            series: dir.join("series.csv"),
            peaks: dir.join("peaks.csv"),
            energy: dir.join("energy.csv"),
            findings: dir.join("findings.csv"),
            overload_png: dir.join("overload.png"),
            angular_png: dir.join("angular_acceleration.png"),
        }
    }

    fn json(&self) -> serde_json::Value {
        let s = |p: &PathBuf| p.display().to_string();
        json!({
            "dir": s(&self.dir),
            "series_csv": s(&self.series),
            "peaks_csv": s(&self.peaks),
            "energy_csv": s(&self.energy),
            "findings_csv": s(&self.findings),
            "overload_png": s(&self.overload_png),
            "angular_acceleration_png": s(&self.angular_png),
        })
    }
}

/// A CSV field: quoted where it holds a comma or a quote.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn write_lines(p: &Path, lines: &[String]) -> Result<(), String> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(p).map_err(io(p))?);
    for l in lines {
        writeln!(f, "{l}").map_err(io(p))?;
    }
    f.flush().map_err(io(p))
}

/// Rewrites the tables and plots of the slopes done so far.
fn write_tables(f: &Files, done: &[StudySlope], cfc: f64, found: &[Finding]) -> Result<(), String> {
    let mut peaks = vec!["slope_deg,curve,index,t_s,value,prominence,interval_to_next_s".into()];
    for s in done {
        for (curve, list) in [
            ("overload_g", &s.overload_peaks),
            ("angular_acc_radps2", &s.angular_acc_peaks),
        ] {
            for (k, p) in list.iter().enumerate() {
                let next = list
                    .get(k + 1)
                    .map_or(String::new(), |q| format!("{}", q.t_s - p.t_s));
                peaks.push(format!(
                    "{},{curve},{},{},{},{},{next}",
                    s.slope_deg,
                    k + 1,
                    p.t_s,
                    p.value,
                    p.prominence
                ));
            }
        }
    }
    write_lines(&f.peaks, &peaks)?;
    let mut energy = vec![
        "slope_deg,impact_energy_j,gravity_work_j,buffer_energy_j,soil_energy_j,rebound_energy_j,\
         stroke_m,buffer_height_m,stroke_share,sinkage_m,peak_overload_g,peak_overload_cfc_g,\
         contact_t_s,ending"
            .into(),
    ];
    for s in done {
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        energy.push(format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:?}",
            s.slope_deg,
            s.impact_energy_j,
            s.gravity_work_j,
            s.buffer_energy_j,
            s.soil_energy_j,
            s.rebound_energy_j,
            s.stroke_m,
            s.buffer_height_m,
            opt(s.stroke_share),
            s.sinkage_m,
            s.peak_overload_g,
            s.peak_overload_cfc_g,
            opt(s.contact_t_s),
            s.ending
        ));
    }
    write_lines(&f.energy, &energy)?;
    let mut fl = vec!["finding,holds,detail".into()];
    for x in found {
        let holds = x.holds.map_or("untested".into(), |h| h.to_string());
        fl.push(format!(
            "{},{holds},{}",
            field(&x.finding),
            field(&x.detail)
        ));
    }
    write_lines(&f.findings, &fl)?;
    let curves = |col: &str| -> Vec<(String, Vec<(f64, f64)>)> {
        done.iter()
            .map(|s| {
                let t = s.column("t_s");
                let v = s.column(col);
                (
                    format!("{} deg", s.slope_deg),
                    t.into_iter().zip(v).collect(),
                )
            })
            .collect()
    };
    let cls = format!("CFC {cfc} (-3 dB at {:.0} Hz)", cfc_corner_hz(cfc));
    super::plot::overlaid(
        &f.overload_png,
        &format!("Overload against time, {cls}"),
        &curves("overload_cfc_g"),
        "time (s)",
        "overload (g)",
    )?;
    super::plot::overlaid(
        &f.angular_png,
        &format!("Angular acceleration about the tilt axis (+: down the slope), {cls}"),
        &curves("angular_acc_cfc_radps2"),
        "time (s)",
        "angular acceleration (rad/s2)",
    )
}

fn peaks_json(p: &[Peak], unit: &str) -> serde_json::Value {
    p.iter()
        .map(|p| json!({"t_s": p.t_s, unit: p.value, "prominence": p.prominence}))
        .collect()
}

pub(super) fn run(a: StudyArgs) -> Result<(), String> {
    let fidelity = Level::from_name(&a.fidelity).map_err(|e| format!("--fidelity: {e}"))?;
    study::validate(&a.slopes, a.bed_scale)?;
    // A scaled model lands at the model's speed, time and mass for the full-scale flags.
    let sc = catalog::scene(&a.scene).map_err(|e| format!("--scene: {e}"))?;
    let sim = sc.similitude;
    let mut cfgs: Vec<LandingConfig> = a
        .slopes
        .iter()
        .map(|&s| LandingConfig {
            bed_scale: a.bed_scale,
            ..a.landing.config(&a.scene, fidelity, s)
        })
        .collect();
    // The flags are checked as given (at full scale for a scaled model), then scaled.
    for c in &cfgs {
        c.validate()?;
    }
    if let Some(m) = &sim {
        for c in &mut cfgs {
            c.speed = m.model_speed(c.speed);
            c.duration = m.model_time(c.duration);
            c.h = m.model_time(c.h);
            c.mass = c.mass.map(|x| m.model_mass(x));
        }
    }
    // As given: at full scale for a scaled model.
    let speed = a
        .landing
        .speed
        .unwrap_or(super::landing_args::FULL_SCALE_SPEED);
    let cfc_model = sim.map_or(a.cfc, |m| study::model_cfc(a.cfc, &m));
    check_level(&cfgs[0])?;
    if let Some(ms) = a.vtk_every {
        if fidelity == Level::Analytic {
            return Err(
                "--vtk-every: the analytic level has no particles to write; run the \
                        study at fidelity coarse or fine"
                    .into(),
            );
        }
        if !(ms.is_finite() && ms > 0.0) {
            return Err(format!(
                "--vtk-every must be a positive number of ms, got {ms}"
            ));
        }
    }
    // A CFC the step cannot resolve is refused now, not after the first landing.
    // (A scaled model's class and step both scale by the time scale: the same verdict.)
    touchdown::landing::peaks::cfc_filter(&[0.0], a.landing.h, a.cfc)?;
    let label = catalog::label(&a.scene);
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("results/study-{label}-{fidelity}")));
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let files = Files::new(&dir);
    let mut series =
        std::io::BufWriter::new(std::fs::File::create(&files.series).map_err(io(&files.series))?);
    writeln!(series, "{}", StudySlope::HEADER.join(",")).map_err(io(&files.series))?;
    series.flush().map_err(io(&files.series))?;

    let steps = (cfgs[0].duration / cfgs[0].h).round().max(1.0) as u64;
    let pb = if a.json {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(steps * cfgs.len() as u64);
        pb.set_style(
            ProgressStyle::with_template(
                "{msg:>14} [{bar:40}] {pos}/{len} steps ({per_sec}, eta {eta})",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        pb
    };
    let t_all = Instant::now();
    let mut done: Vec<StudySlope> = Vec::new();
    let mut walls = Vec::new();
    let mut sections = Vec::new();
    let mut frame_sets = Vec::new();
    for (k, cfg) in cfgs.iter().enumerate() {
        pb.set_message(format!("slope {} deg", cfg.slope_deg));
        pb.set_position(k as u64 * steps);
        let t0 = Instant::now();
        let mut model = landing::model(cfg)?;
        let mut frames = match a.vtk_every {
            Some(ms) => Some(Frames::new(
                &dir.join(format!("frames-{}", cfg.slope_deg)),
                ms,
                &model,
            )?),
            None => None,
        };
        let mut peak = PeakSection::default();
        let l = landing::land_watching(cfg, &mut model, |s, m| {
            pb.inc(1);
            if let touchdown::fidelity::Model::Dem(c, _) = m {
                peak.see(s.overload_g, c.world(), c.spec(), s.t, s.body.pos);
            }
            frames.as_mut().map_or(Ok(()), |f| f.see(s, m))
        })?;
        if let Some(f) = &frames {
            frame_sets.push(json!({"slope_deg": cfg.slope_deg, "pvd": f.finish()?.display().to_string(), "frames": f.count()}));
        }
        if let Some(sec) = &peak.section {
            let p = dir.join(format!("section-{}.png", cfg.slope_deg));
            super::plot::section_at_peak(&p, cfg.slope_deg, sec)?;
            sections.push(json!({"slope_deg": cfg.slope_deg, "png": p.display().to_string(), "t_s": sec.t_s, "particles": sec.particles.len()}));
        }
        let s = StudySlope::of(&l, cfc_model)?;
        let s = match &sim {
            Some(m) => s.to_full_scale(m),
            None => s,
        };
        for r in s.rows() {
            // Shortest exact form: a denormal tail of a decaying force stays short.
            let cells: Vec<String> = r.iter().map(|v| format!("{v:e}")).collect();
            writeln!(series, "{}", cells.join(",")).map_err(io(&files.series))?;
        }
        series.flush().map_err(io(&files.series))?;
        walls.push(t0.elapsed().as_secs_f64());
        done.push(s);
        let peaks: Vec<_> = done.iter().map(|s| s.peaks()).collect();
        write_tables(&files, &done, a.cfc, &findings(&peaks))?;
    }
    pb.finish_and_clear();
    let peaks: Vec<_> = done.iter().map(|s| s.peaks()).collect();
    let found = findings(&peaks);
    let wall = t_all.elapsed().as_secs_f64();
    if a.json {
        let slopes: Vec<serde_json::Value> = done
            .iter()
            .zip(&walls)
            .map(|(s, w)| {
                json!({
                    "slope_deg": s.slope_deg,
                    "overload_peaks": peaks_json(&s.overload_peaks, "g"),
                    "angular_acc_peaks": peaks_json(&s.angular_acc_peaks, "radps2"),
                    "overload_interval_s": s.overload_interval_s,
                    "angular_acc_interval_s": s.angular_acc_interval_s,
                    "impact_energy_j": s.impact_energy_j,
                    "gravity_work_j": s.gravity_work_j,
                    "buffer_energy_j": s.buffer_energy_j,
                    "soil_energy_j": s.soil_energy_j,
                    "rebound_energy_j": s.rebound_energy_j,
                    "stroke_m": s.stroke_m,
                    "buffer_height_m": s.buffer_height_m,
                    "stroke_share": s.stroke_share,
                    "sinkage_m": s.sinkage_m,
                    "peak_overload_g": s.peak_overload_g,
                    "peak_overload_cfc_g": s.peak_overload_cfc_g,
                    "peak_angular_acc_cfc_radps2": s.peak_angular_acc_cfc_radps2,
                    "contact_t_s": s.contact_t_s,
                    "ending": s.ending,
                    "wall_s": w,
                })
            })
            .collect();
        let mut files_json = files.json();
        files_json["sections"] = json!(sections);
        files_json["frames"] = json!(frame_sets);
        super::print_json(&json!({
            "scene": a.scene,
            "fidelity": fidelity.name(),
            "speed_mps": speed,
            "similitude": sim.map(|m| json!({
                "length_scale": m.length_scale,
                "reported_at": "full scale",
                "model_speed_mps": cfgs[0].speed,
                "model_mass_kg": cfgs[0].mass.or(sc.lander.map(|l| l.mass)),
            })),
            "bed_scale": a.bed_scale,
            "cfc": a.cfc,
            "cfc_corner_hz": cfc_corner_hz(a.cfc),
            "wall_s": wall,
            "slopes": slopes,
            "findings": found,
            "files": files_json,
        }));
        return Ok(());
    }
    println!(
        "study: {} ({fidelity}) at {} m/s on {} slope(s), peaks after CFC {} (-3 dB at {:.0} Hz); wall {wall:.1} s",
        a.scene,
        speed,
        done.len(),
        a.cfc,
        cfc_corner_hz(a.cfc)
    );
    if let Some(m) = &sim {
        println!(
            "  at full scale: a {}-scale Froude model landed at {:.3} m/s{} (times x{:.3}, lengths x{:.1}, energies x{:.0}, angular accelerations x{:.2})",
            m.length_scale,
            cfgs[0].speed,
            cfgs[0]
                .mass
                .or(sc.lander.map(|l| l.mass))
                .map_or(String::new(), |x| format!(", {x:.2} kg")),
            m.time(1.0),
            m.length(1.0),
            m.energy(1.0),
            m.angular_acc(1.0)
        );
    }
    let list = |p: &[Peak], unit: &str| {
        p.iter()
            .map(|p| format!("{:.2} {unit} at {:.4} s", p.value, p.t_s))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (s, w) in done.iter().zip(&walls) {
        println!("  {} deg ({w:.1} s, ended by {:?})", s.slope_deg, s.ending);
        println!("    overload peaks   {}", list(&s.overload_peaks, "g"));
        println!(
            "    ang. acc. peaks  {}",
            list(&s.angular_acc_peaks, "rad/s2")
        );
        println!(
            "    energy: impact {:.1} J + gravity {:.1} J; buffer {:.1} J, soil {:.1} J, rebound {:.1} J",
            s.impact_energy_j, s.gravity_work_j, s.buffer_energy_j, s.soil_energy_j, s.rebound_energy_j
        );
        println!(
            "    stroke {:.4} m of {:.4} m{}, sinkage {:.4} m",
            s.stroke_m,
            s.buffer_height_m,
            s.stroke_share
                .map_or(String::new(), |x| format!(" ({:.0}%)", 100.0 * x)),
            s.sinkage_m
        );
    }
    println!("  findings:");
    for x in &found {
        let v = match x.holds {
            Some(true) => "holds",
            Some(false) => "FAILS",
            None => "untested",
        };
        println!("    [{v:>8}] {}: {}", x.finding, x.detail);
    }
    println!("  wrote {}/: series.csv, peaks.csv, energy.csv, findings.csv, overload.png, angular_acceleration.png", dir.display());
    Ok(())
}
