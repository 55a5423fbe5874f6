//! `touchdown scaling`: what a landing costs against the size of its bed, and how far its
//! result depends on it. The 0.1 m footpad lands on three beds of one depth and growing
//! width (3,000, 6,400 and 12,000 grains), then on the widest-but-one filled two, three and
//! four times as deep (12,800 to 25,600 grains), on two beds coarsened away from the pad
//! (zoned2, zoned4) and on two with ten times stiffer grains (stiff1, stiff2: is the
//! depth dependence the softened grains'?); each runs in a child process of its own,
//! so that its peak memory is its own, and the table gives wall time and memory per size
//! with their growth rates (the exponent `a` of cost ~ grains^a between neighbouring
//! sizes), beside the peak overload and sinkage each bed gives.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::json;

use touchdown::coupling::Coupling;
use touchdown::landing::{self, LandingConfig};
use touchdown::scene::bed::{BedSize, FootpadParams};
use touchdown::scene::bed_cache::{self, BedFolders};
use touchdown::scene::cobweb_lander;
use touchdown::world::World;

/// Arguments of `touchdown scaling`.
#[derive(Args, Debug)]
pub struct ScalingArgs {
    /// Simulated time of each landing, s (the footpad at 3.6 m/s has rebounded by 0.03 s).
    #[arg(long, default_value_t = 0.03)]
    duration: f64,
    /// Communication step, s.
    #[arg(long, default_value_t = 1e-4)]
    h: f64,
    /// Worker threads of each landing (0: all cores).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Folder of settled beds, read and kept (built on first use: 2-5 minutes each for the
    /// deep, zoned and stiff ones; select with --beds-only; default as `land --beds`: the
    /// bed cache).
    #[arg(long)]
    beds: Option<PathBuf>,
    /// The lander: `footpad` (the 0.1 m rigid pad of footpad-regolith) or `cobweb` (the
    /// cobweb-buffered lander of cobweb-lander, the study's), on every bed.
    #[arg(long, default_value = "footpad", value_parser = ["footpad", "cobweb"])]
    lander: String,
    /// Only these beds (names as the table gives them; default: all but `fine`, the fine
    /// level's 90,176-grain bed, which takes 23 minutes to settle once).
    #[arg(long, num_args = 1..)]
    beds_only: Option<Vec<String>>,
    /// Also land on each bed with sleeping grains (`land --sleep`), and give the time saved
    /// and how far the peak overload and sinkage moved.
    #[arg(long)]
    sleep: bool,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Run one size in this process and print its row (what the parent spawns).
    #[arg(long, hide = true)]
    one: Option<String>,
}

/// One bed size's figures.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Row {
    size: String,
    grains: usize,
    container_radius_m: f64,
    /// Height of the settled bed's top above its floor (its grains only), m.
    depth_m: f64,
    /// Building or loading the settled bed, s.
    setup_s: f64,
    /// The landing, s.
    wall_s: f64,
    /// Wall time per simulated second.
    wall_per_sim_s: f64,
    /// Peak resident memory of the process, MiB (Linux; 0 elsewhere).
    peak_rss_mib: f64,
    peak_overload_g: f64,
    sinkage_m: f64,
    /// Deepest buffer crush (0 for the footpad), m.
    stroke_m: f64,
    /// Landed with sleeping grains.
    sleep: bool,
    /// Grains asleep at the end.
    asleep_end: usize,
}

/// The beds: (name, size, series). The width series keeps the depth of the scenes' bed
/// (about 0.05 m of grains) and widens the container; the depth series keeps the wide
/// container and fills it deeper. Growth rates are given within a series.
const SIZES: [(&str, BedSize, &str); 11] = [
    ("full", BedSize::Full, "width"),
    ("wide", BedSize::Wide, "width"),
    ("large", BedSize::Large, "width"),
    ("deep2", BedSize::Deep(2), "depth"),
    ("deep3", BedSize::Deep(3), "depth"),
    ("deep4", BedSize::Deep(4), "depth"),
    ("zoned2", BedSize::Zoned(2), "zoned"),
    ("zoned4", BedSize::Zoned(4), "zoned"),
    ("stiff1", BedSize::Stiff(1), "stiff"),
    ("stiff2", BedSize::Stiff(2), "stiff"),
    ("fine", BedSize::Fine, "fine"),
];

/// The process's peak resident set, MiB, from /proc (0 where there is none).
fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

fn one(a: &ScalingArgs, name: &str) -> Result<Row, String> {
    let beds = super::beds_folder(&a.beds);
    let size = SIZES
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|s| s.1)
        .ok_or_else(|| format!("--one: unknown size '{name}'"))?;
    let p = FootpadParams {
        size,
        ..Default::default()
    };
    let pool = World::make_pool(a.threads).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    // Every size here is under the 0.1 m pad: the cobweb-lander scene's buffer.
    let buffer = if a.lander == "cobweb" {
        touchdown::scene::catalog::scene("cobweb-lander")
            .map_err(|e| e.to_string())?
            .buffer
    } else {
        None
    };
    let (w, spec) = pool
        .install(|| {
            if let Some(b) = &buffer {
                cobweb_lander::build(&p, BedFolders::cache(beds.as_deref()), b)
            } else {
                bed_cache::cached(&p, beds.as_deref())
            }
        })
        .map_err(|e| format!("the {name} bed: {e}"))?;
    let setup_s = t0.elapsed().as_secs_f64();
    let grains = w.particles().len();
    let container_radius_m = size.container_radius();
    let depth_m = landing::BedGeometry::of(&w, &spec).map_or(0.0, |b| b.depth_m);
    // The same lander as the scene's (its mass from the same 0.1 m bearing area) on this
    // bed.
    let cfg = LandingConfig {
        scene: if buffer.is_some() {
            "cobweb-lander"
        } else {
            "footpad-regolith"
        }
        .into(),
        h: a.h,
        duration: a.duration,
        threads: a.threads,
        // Every size runs the whole duration, rebound or not, so wall times compare.
        until_rest: true,
        ..Default::default()
    };
    let mut c = Coupling::new(w, spec).map_err(|e| e.to_string())?;
    c.set_pool(Some(pool));
    if a.sleep {
        c.set_sleep(Some(touchdown::engine::pipeline::Sleep::default()))
            .map_err(|e| e.to_string())?;
    }
    let t1 = Instant::now();
    let mut model = touchdown::fidelity::Model::from(c);
    let l = landing::land_on(&cfg, &mut model, |_| {})?;
    let wall_s = t1.elapsed().as_secs_f64();
    let asleep_end = match &model {
        touchdown::fidelity::Model::Dem(c, _) => c.world().particles().asleep(),
        _ => 0,
    };
    let s = l.summary();
    Ok(Row {
        size: name.into(),
        grains,
        container_radius_m,
        depth_m,
        setup_s,
        wall_s,
        wall_per_sim_s: wall_s / s.time_s.max(1e-12),
        peak_rss_mib: peak_rss_mib(),
        peak_overload_g: s.peak_overload_g,
        sinkage_m: s.sinkage_m,
        stroke_m: s.stroke_m,
        sleep: a.sleep,
        asleep_end,
    })
}

/// The pairs of beds between which growth rates are given.
const GROWTH: [(&str, &str); 5] = [
    ("full", "wide"),
    ("wide", "large"),
    ("wide", "deep2"),
    ("deep2", "deep3"),
    ("deep3", "deep4"),
];

/// Exponent a of y ~ x^a between two points.
fn exponent(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    (y1 / y0).ln() / (x1 / x0).ln()
}

pub(super) fn run(a: ScalingArgs) -> Result<(), String> {
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 1.0) {
        return Err(format!(
            "--duration must lie in (0, 1] s, got {}",
            a.duration
        ));
    }
    if let Some(name) = &a.one {
        let row = one(&a, name)?;
        super::print_json(&serde_json::to_value(row).map_err(|e| e.to_string())?);
        return Ok(());
    }
    let exe = std::env::current_exe().map_err(|e| format!("own executable: {e}"))?;
    let mut rows: Vec<Row> = Vec::new();
    let mut slept: Vec<Row> = Vec::new();
    // The fine bed (23 minutes to settle, minutes per landing) only when asked for.
    let wanted = |n: &str| match &a.beds_only {
        Some(v) => v.iter().any(|x| x == n),
        None => n != "fine",
    };
    if let Some(v) = &a.beds_only {
        if let Some(bad) = v.iter().find(|x| !SIZES.iter().any(|s| s.0 == x.as_str())) {
            return Err(format!(
                "--beds-only: unknown bed '{bad}'; the beds are {}",
                SIZES.map(|s| s.0).join(", ")
            ));
        }
    }
    for (name, _, _) in SIZES.into_iter().filter(|s| wanted(s.0)) {
        for sleep in [false, true].into_iter().filter(|&z| z <= a.sleep) {
            if !a.json {
                eprintln!(
                    "scaling: landing on the {name} bed{} (a new bed settles first)...",
                    if sleep { ", sleeping grains" } else { "" }
                );
            }
            let mut cmd = Command::new(&exe);
            cmd.args([
                "scaling",
                "--one",
                name,
                "--lander",
                &a.lander,
                "--duration",
            ])
            .arg(a.duration.to_string())
            .arg("--h")
            .arg(a.h.to_string())
            .arg("--threads")
            .arg(a.threads.to_string());
            if let Some(b) = super::beds_folder(&a.beds) {
                cmd.arg("--beds").arg(b);
            }
            if sleep {
                cmd.arg("--sleep");
            }
            let out = cmd
                .output()
                .map_err(|e| format!("running {}: {e}", exe.display()))?;
            if !out.status.success() {
                return Err(format!(
                    "the {name} bed's landing failed: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ));
            }
            let line = String::from_utf8_lossy(&out.stdout);
            let row: Row = serde_json::from_str(line.trim())
                .map_err(|e| format!("the {name} bed's row: {e}: {line}"))?;
            if sleep {
                slept.push(row);
            } else {
                rows.push(row);
            }
        }
    }
    // Neighbours within each series; the depth series starts from the wide bed.
    let growth: Vec<_> = GROWTH
        .iter()
        .filter_map(|(from, to)| {
            let f = rows.iter().find(|r| r.size == *from)?;
            let t = rows.iter().find(|r| r.size == *to)?;
            let (x0, x1) = (f.grains as f64, t.grains as f64);
            Some(json!({
                "from": f.size,
                "to": t.size,
                "time_exponent": exponent(x0, f.wall_per_sim_s, x1, t.wall_per_sim_s),
                "memory_exponent": exponent(x0, f.peak_rss_mib, x1, t.peak_rss_mib),
            }))
        })
        .collect();
    if a.json {
        super::print_json(&json!({
            "rows": rows,
            "sleeping": slept,
            "growth": growth,
            "duration_s": a.duration,
            "h_s": a.h,
            "threads": a.threads,
        }));
        return Ok(());
    }
    println!(
        "scaling: the {} at 3.6 m/s for {} s, h = {:e} s, {} thread(s)",
        if a.lander == "cobweb" {
            "cobweb-buffered lander"
        } else {
            "0.1 m footpad"
        },
        a.duration,
        a.h,
        a.threads
    );
    println!(
        "{:>6} {:>7} {:>8} {:>8} {:>9} {:>8} {:>12} {:>9} {:>8} {:>8} {:>9}",
        "bed",
        "grains",
        "radius m",
        "depth m",
        "setup s",
        "wall s",
        "wall/sim s",
        "peak MiB",
        "peak g",
        "sink mm",
        "stroke mm"
    );
    for r in &rows {
        println!(
            "{:>6} {:>7} {:>8.3} {:>8.3} {:>9.2} {:>8.2} {:>12.1} {:>9.1} {:>8.2} {:>8.2} {:>9.2}",
            r.size,
            r.grains,
            r.container_radius_m,
            r.depth_m,
            r.setup_s,
            r.wall_s,
            r.wall_per_sim_s,
            r.peak_rss_mib,
            r.peak_overload_g,
            r.sinkage_m * 1e3,
            r.stroke_m * 1e3
        );
    }
    if !slept.is_empty() {
        println!("with sleeping grains (--sleep), against the same landing awake:");
        println!(
            "{:>6} {:>8} {:>8} {:>10} {:>10} {:>12}",
            "bed", "wall s", "speedup", "peak g %", "sink %", "asleep end"
        );
        for (r, z) in rows.iter().zip(&slept) {
            println!(
                "{:>6} {:>8.2} {:>8.2} {:>+10.3} {:>+10.3} {:>12}",
                z.size,
                z.wall_s,
                r.wall_s / z.wall_s,
                100.0 * (z.peak_overload_g / r.peak_overload_g - 1.0),
                100.0 * (z.sinkage_m / r.sinkage_m - 1.0),
                z.asleep_end
            );
        }
    }
    for g in &growth {
        println!(
            "  {} -> {}: time ~ grains^{:.2}, memory ~ grains^{:.2}",
            g["from"].as_str().unwrap_or(""),
            g["to"].as_str().unwrap_or(""),
            g["time_exponent"].as_f64().unwrap_or(f64::NAN),
            g["memory_exponent"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
