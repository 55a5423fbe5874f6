//! `touchdown land`: a landing driven through the FMU's own code path ([`Coupling`], as
//! `fmi2DoStep` drives it) by the Rust 6-DOF master of [`touchdown::landing`].
//!
//! [`Coupling`]: touchdown::coupling::Coupling

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use super::landing_args::LandingArgs;
use touchdown::fidelity::{Level, Model};
use touchdown::landing::frames::Frames;
use touchdown::landing::section::PeakSection;
use touchdown::landing::{self, LandingConfig};

/// Arguments of `touchdown land`.
#[derive(Args, Debug)]
pub struct LandArgs {
    /// Terrain slope, deg, in [0, 30].
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    slope: f64,
    /// Horizontal velocity at touchdown, world x and y, m/s (x points down a slope).
    #[arg(long, num_args = 2, value_names = ["VX", "VY"], allow_negative_numbers = true)]
    vh: Option<Vec<f64>>,
    /// Scene: a built-in scene (study-lander, the default: a quarter-scale model of a
    /// 1,200 kg lander, landed in the model's units and read at full scale too;
    /// cobweb-lander, cobweb-lander-tiny, footpad-regolith, footpad-regolith-tiny,
    /// hex-block, four-leg-lander, four-leg-cobweb-lander) or a scene file (a path ending
    /// in .toml; the built-in scenes' files are in scenes/).
    #[arg(long, default_value = touchdown::scene::catalog::DEFAULT_SCENE)]
    scene: String,
    /// Fidelity level: analytic (calibrated laws), coarse (the DEM scene on the
    /// coarse-grained bed: minutes per landing) or fine (the DEM scene on the study's graded
    /// bed: tens of minutes per landing, and about as long to settle its bed once; kept in
    /// --beds).
    #[arg(long, default_value = "coarse")]
    fidelity: String,
    /// Go on through rebounds until the lander rests (or the duration ends).
    #[arg(long)]
    until_rest: bool,
    #[command(flatten)]
    landing: LandingArgs,
    /// Write VTK frames of every particle (position, velocity, radius, kind) every MS ms of
    /// simulated time into frames/ of the output folder, for ParaView (DEM levels).
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    vtk_every: Option<f64>,
    /// Output folder (default: results/land-<scene>-<slope>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

pub(super) fn run(a: LandArgs) -> Result<(), String> {
    let fidelity = Level::from_name(&a.fidelity).map_err(|e| format!("--fidelity: {e}"))?;
    let cfg = LandingConfig {
        vel_h: a.vh.as_deref().map_or([0.0; 2], |v| [v[0], v[1]]),
        until_rest: a.until_rest,
        ..a.landing.model_config(&a.scene, fidelity, a.slope)
    };
    let sim = touchdown::scene::catalog::scene(&cfg.scene)
        .ok()
        .and_then(|s| s.similitude);
    cfg.validate()?;
    // A scene file is named by its stem: results/land-my-lander-0 for my-lander.toml.
    let label = touchdown::scene::catalog::label(&a.scene);
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(match fidelity {
            Level::Coarse => format!("results/land-{label}-{}", a.slope),
            l => format!("results/land-{label}-{}-{l}", a.slope),
        })
    });
    let t0 = Instant::now();
    let mut c = landing::model(&cfg)?;
    let setup = t0.elapsed().as_secs_f64();
    let n = (cfg.duration / cfg.h).round().max(1.0) as u64;
    let pb = if a.json {
        ProgressBar::hidden()
    } else {
        let pb = ProgressBar::new(n);
        pb.set_style(
            ProgressStyle::with_template(
                "{msg:>12} [{bar:40}] {pos}/{len} steps ({per_sec}, eta {eta})",
            )
            .expect("template")
            .progress_chars("=> "),
        );
        pb.set_message("landing");
        pb
    };
    let mut frames = match a.vtk_every {
        Some(ms) => Some(Frames::new(&out.join("frames"), ms, &c)?),
        None => None,
    };
    let mut peak = PeakSection::default();
    let t1 = Instant::now();
    let l = landing::land_watching(&cfg, &mut c, |s, m| {
        pb.inc(1);
        if let Model::Dem(d, _) = m {
            peak.see(s.overload_g, d.world(), d.spec(), s.t, s.body.pos);
        }
        frames.as_mut().map_or(Ok(()), |f| f.see(s, m))
    })?;
    let wall = t1.elapsed().as_secs_f64();
    pb.finish_and_clear();
    l.write(&out)?;
    plot_landing(&l, &out.join("landing.png"))?;
    let pvd = frames.as_ref().map(|f| f.finish()).transpose()?;
    let section = match &peak.section {
        Some(sec) => {
            let p = out.join("section.png");
            super::plot::section_at_peak(&p, cfg.slope_deg, sec)?;
            Some(p)
        }
        None => None,
    };
    let s = l.summary();
    if a.json {
        let mut v = serde_json::to_value(&s).map_err(|e| e.to_string())?;
        v["wall_s"] = json!(wall);
        v["setup_s"] = json!(setup);
        v["engine_s"] = json!(l.engine_s);
        v["shares"] = json!(l.shares);
        v["groups"] = json!(l.groups);
        v["throughput"] = json!(throughput(&l, wall));
        v["scene"] = json!(cfg.scene);
        v["fidelity"] = json!(cfg.fidelity.name());
        v["slope_deg"] = json!(cfg.slope_deg);
        v["speed_mps"] = json!(cfg.speed);
        v["vel_h_mps"] = json!(cfg.vel_h);
        v["gravity_mps2"] = json!(cfg.gravity);
        v["mass_kg"] = json!(l.mass);
        v["h_s"] = json!(cfg.h);
        v["steps"] = json!(l.samples.len());
        v["ending"] = json!(l.ending);
        v["dem_dt_s"] = json!(l.dem_dt);
        v["particles"] = json!(l.particles);
        v["bed"] = json!(l.bed);
        v["bed_caution"] = json!(l.bed.and_then(|b| b.caution()));
        v["books_caution"] = json!(s.books_caution());
        v["csv"] = json!(out.join("landing.csv").display().to_string());
        v["plot"] = json!(out.join("landing.png").display().to_string());
        v["section_png"] = json!(section.as_ref().map(|p| p.display().to_string()));
        v["vtk_pvd"] = json!(pvd.as_ref().map(|p| p.display().to_string()));
        v["vtk_frames"] = json!(frames.as_ref().map(|f| f.count()));
        v["full_scale"] = json!(sim.map(|m| full_scale(&m, &s, l.mass, cfg.speed)));
        super::print_json(&v);
    } else {
        println!(
            "land: {} ({}) at {} m/s on {} deg, {:.2} kg, h = {:e} s ({} particles, inner step {:.3e} s)",
            cfg.scene, cfg.fidelity, cfg.speed, cfg.slope_deg, l.mass, cfg.h, l.particles, l.dem_dt
        );
        println!(
            "  ended by {:?} at t = {:.4} s after {} steps",
            l.ending,
            s.time_s,
            l.samples.len()
        );
        println!(
            "  peak overload       {:.3} g at t = {:.4} s",
            s.peak_overload_g, s.peak_overload_t
        );
        let peaks: Vec<String> = s
            .overload_peaks
            .iter()
            .map(|p| format!("{:.1} g at {:.4} s", p[1], p[0]))
            .collect();
        println!(
            "  overload peaks      {}: {}",
            peaks.len(),
            peaks.join(", ")
        );
        println!(
            "  peak angular acc.   {:.3} rad/s2 at t = {:.4} s",
            s.peak_angular_acc_radps2, s.peak_angular_acc_t
        );
        println!("  stroke              {:.4} m", s.stroke_m);
        if s.strokes_m.len() > 1 {
            let legs: Vec<String> = s.strokes_m.iter().map(|x| format!("{x:.4}")).collect();
            println!("    per buffer        {} m", legs.join(", "));
        }
        println!("  sinkage             {:.4} m", s.sinkage_m);
        println!("  rebound speed       {:.4} m/s", s.rebound_speed_mps);
        println!(
            "  slide, largest lean {:.4} m along the ground, {:.1} deg from its normal",
            s.slide_m, s.max_tilt_deg
        );
        println!(
            "  energy: impact {:.2} J, buffer {:.2} J, soil {:.2} J, residual {:.3} J",
            s.impact_energy_j, s.buffer_energy_j, s.soil_energy_j, s.energy_residual_j
        );
        println!(
            "  coupling energy     {:.3} J created by the explicit exchange at h = {:e} s",
            s.coupling_energy_j, cfg.h
        );
        println!(
            "  wall {:.2} s (+ {:.2} s scene setup); wrote {}/landing.csv and landing.png",
            wall,
            setup,
            out.display()
        );
        if let Some(p) = &section {
            println!("  section at the peak overload: {}", p.display());
        }
        if let (Some(p), Some(f)) = (&pvd, &frames) {
            println!("  {} VTK frames: {}", f.count(), p.display());
        }
        if let Some(m) = &sim {
            let f = full_scale(m, &s, l.mass, cfg.speed);
            let g = |k: &str| f[k].as_f64().unwrap_or(f64::NAN);
            println!(
                "  at full scale ({}-scale Froude model): {:.0} kg at {:.2} m/s, peak {:.3} g at \
                 {:.4} s, stroke {:.4} m, sinkage {:.4} m, energy: impact {:.0} J, buffer {:.0} J, \
                 soil {:.0} J; peak angular acc. {:.3} rad/s2",
                m.length_scale,
                g("mass_kg"),
                g("speed_mps"),
                g("peak_overload_g"),
                g("peak_overload_t"),
                g("stroke_m"),
                g("sinkage_m"),
                g("impact_energy_j"),
                g("buffer_energy_j"),
                g("soil_energy_j"),
                g("peak_angular_acc_radps2")
            );
        }
        for g in &l.groups {
            println!(
                "  step group {:<5} {} particles at {:.3e} s ({} steps), bound by {}",
                g.group, g.particles, g.step_s, g.steps, g.binds
            );
        }
        if let Some(t) = throughput(&l, wall) {
            println!(
                "  throughput          {:.2} M particle-steps/s, {:.3} simulated particle-s per wall s",
                t.particle_steps_per_s / 1e6,
                t.particle_s_per_wall_s
            );
        }
        if let Some(sh) = l.shares {
            println!(
                "  engine {:.2} s of it: contacts {:.0}%, bonds {:.0}%, bodies {:.0}%, \
                 integration {:.0}%, ledger {:.0}%, neighbours {:.0}%",
                l.engine_s,
                100.0 * sh.contacts,
                100.0 * sh.bonds,
                100.0 * sh.bodies,
                100.0 * sh.integration,
                100.0 * sh.ledger,
                100.0 * sh.neighbours
            );
        }
    }
    if let Some(c) = l.bed.and_then(|b| b.caution()) {
        eprintln!("warning: {c}");
    }
    if let Some(c) = s.books_caution() {
        eprintln!("warning: {c}");
    }
    Ok(())
}

/// How much simulation a DEM landing bought per wall second.
#[derive(serde::Serialize)]
struct Throughput {
    /// Particles times DEM steps (at the fast step), per wall second.
    particle_steps_per_s: f64,
    /// Particles times simulated seconds, per wall second: what two-rate stepping raises
    /// without changing the step count.
    particle_s_per_wall_s: f64,
}

fn throughput(l: &landing::Landing, wall: f64) -> Option<Throughput> {
    let steps = l.groups.first()?.steps as f64;
    let n = l.particles as f64;
    // Samples are taken at the end of each communication step from t = 0.
    let t = l.samples.last().map_or(0.0, |s| s.t);
    (wall > 0.0).then(|| Throughput {
        particle_steps_per_s: n * steps / wall,
        particle_s_per_wall_s: n * t / wall,
    })
}

/// A scaled model's landing read at full scale ([`Similitude`]).
///
/// [`Similitude`]: touchdown::scene::similitude::Similitude
fn full_scale(
    m: &touchdown::scene::similitude::Similitude,
    s: &landing::Summary,
    mass: f64,
    speed: f64,
) -> serde_json::Value {
    json!({
        "length_scale": m.length_scale,
        "mass_kg": m.mass(mass),
        "speed_mps": m.speed(speed),
        "peak_overload_g": s.peak_overload_g,
        "peak_overload_t": m.time(s.peak_overload_t),
        "peak_angular_acc_radps2": m.angular_acc(s.peak_angular_acc_radps2),
        "stroke_m": m.length(s.stroke_m),
        "sinkage_m": m.length(s.sinkage_m),
        "rebound_speed_mps": m.speed(s.rebound_speed_mps),
        "impact_energy_j": m.energy(s.impact_energy_j),
        "buffer_energy_j": m.energy(s.buffer_energy_j),
        "soil_energy_j": m.energy(s.soil_energy_j),
        "time_s": m.time(s.time_s),
    })
}

/// Plots the landing's overload and angular acceleration against time into `path`.
fn plot_landing(l: &landing::Landing, path: &Path) -> Result<(), String> {
    let t: Vec<f64> = l.samples.iter().map(|s| s.t).collect();
    let g: Vec<f64> = l.samples.iter().map(|s| s.overload_g).collect();
    let acc: Vec<f64> = l.samples.iter().map(|s| s.angular_acc).collect();
    super::plot::two_axes(
        path,
        &format!(
            "{} landing at {} m/s on a {} deg slope",
            touchdown::scene::catalog::label(&l.config.scene),
            l.config.speed,
            l.config.slope_deg
        ),
        &t,
        "time (s)",
        &g,
        "overload (g)",
        &acc,
        "angular acceleration (rad/s2)",
    )
}
