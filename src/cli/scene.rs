//! `touchdown scene`: reads a scene (a built-in name or a scene file), builds it as the
//! coarse level does and says what it holds, so a scene file can be checked before a
//! landing is spent on it.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use touchdown::coupling::Coupling;
use touchdown::fidelity::Level;
use touchdown::scene::bed::FootpadParams;
use touchdown::scene::catalog::{self, SceneKind, SceneParams};
use touchdown::scene::spec::{Ground, Housing, Plan};

/// Arguments of `touchdown scene`.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// A built-in scene's name or a scene file's path (.toml); none: list the built-in scenes.
    scene: Option<String>,
    /// Terrain slope the bed is settled at, deg.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    slope: f64,
    /// The level whose bed the scene is built on: coarse (the coarse-grained beds) or fine
    /// (the study's graded bed); the analytic level builds no particles.
    #[arg(long, default_value = "coarse")]
    fidelity: String,
    /// The bed enlarged this many times in radius and depth (1 to 4): the bed of
    /// `touchdown study --bed-scale`.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    bed_scale: f64,
    /// Folder of settled beds, read and kept (the bed cache; default: $TOUCHDOWN_BEDS, else
    /// $XDG_CACHE_HOME/touchdown/beds, else ~/.cache/touchdown/beds).
    #[arg(long)]
    beds: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs `touchdown scene`.
pub fn run(a: SceneArgs) -> Result<(), String> {
    let Some(name) = a.scene else {
        let list: Vec<_> = catalog::SCENES
            .iter()
            .map(|n| {
                let s = catalog::scene(n).expect("built-in scenes read");
                (n.to_string(), s.description)
            })
            .collect();
        if a.json {
            let scenes: Vec<_> = list
                .iter()
                .map(|(n, d)| json!({"name": n, "description": d}))
                .collect();
            println!("{}", json!({ "scenes": scenes }));
        } else {
            for (n, d) in list {
                println!("{n:24} {d}");
            }
        }
        return Ok(());
    };
    let sc = catalog::scene(&name).map_err(|e| e.to_string())?;
    let level = match Level::from_name(&a.fidelity).map_err(|e| format!("--fidelity: {e}"))? {
        Level::Analytic => {
            return Err(
                "--fidelity analytic: the analytic level builds no particles; \
                        `touchdown scene` shows the DEM scene at coarse or fine"
                    .into(),
            )
        }
        l => l,
    };
    let p = SceneParams {
        slope_deg: a.slope,
        bed_scale: a.bed_scale,
        ..Default::default()
    };
    let t0 = Instant::now();
    let (world, spec) = catalog::build_keeping(
        &name,
        &p,
        super::beds_folder(&a.beds).as_deref(),
        level.bed(),
    )
    .map_err(|e| format!("scene '{name}': {e}"))?;
    let setup = t0.elapsed().as_secs_f64();
    let ps = world.particles();
    let grains = world
        .materials()
        .id("regolith")
        .map(|m| ps.material.iter().filter(|&&x| x == m).count())
        .unwrap_or(0);
    let (particles, bonds) = (ps.len(), world.bonds().len());
    let buffer_particles = particles - grains;
    let geometry = touchdown::landing::BedGeometry::of(&world, &spec);
    // What two-rate stepping would make of it: the loose grains' own limit, and the period
    // `--two-rate auto` takes from it.
    let slow = world.slow_limits().map(|l| {
        let (limit, binds) = l.min();
        (limit, binds, world.auto_period(world.dt()))
    });
    let dt = Coupling::new(world, spec.clone())
        .map_err(|e| e.to_string())?
        .nominal_dt();
    let kind = match sc.kind() {
        SceneKind::Footpad(_) => "rigid footpad on a bed",
        SceneKind::Cobweb(_) => "buffer under the lander on a bed",
        SceneKind::HexBlock => "buffer on a rigid floor, the lander its platen",
        SceneKind::FourLeg if sc.buffer.is_some() => "four feet on beds, a buffer under each",
        SceneKind::FourLeg => "four rigid feet on beds",
    };
    let bed = catalog::bed_at(&name, &p, level.bed()).map_err(|e| e.to_string())?;
    let ground = match (sc.ground, bed) {
        (Ground::Bed(_), Some(FootpadParams { size: s, .. })) => format!(
            "bed '{}': pad {} m, container {} m{}",
            s.name(),
            s.pad_radius(),
            s.container_radius(),
            geometry.map_or(String::new(), |g| format!(
                ", settled {:.3} m deep at a solid fraction of {:.3} ({:.2} g/cm3; the \
                 Lunar Sourcebook's regolith 1.50-1.90) ({} grains moving faster than {} m/s, \
                 the fastest at {:.3}; {} of {} slower than the sleep speed, {} m/s)",
                g.depth_m,
                g.solid_fraction,
                g.bulk_density_kg_m3 / 1000.0,
                g.moving_grains,
                touchdown::scene::footpad::BED_MOVING_SPEED,
                g.fastest_grain_mps,
                g.still_grains,
                g.grains,
                touchdown::engine::pipeline::Sleep::default().speed,
            ))
        ),
        _ => "rigid floor".into(),
    };
    let buffer = sc.buffer.as_ref().map(|b| {
        let plan = match &b.plan {
            Plan::Die(d) => format!("die of {:.4} m2", d.area()),
            Plan::Block(f) => format!("block {} x {} m", f[0], f[1]),
        };
        let housing = match &b.housing {
            Housing::Wall {
                radius: None,
                height: None,
            } => String::new(),
            Housing::Wall { radius, height } => format!(
                "; housing wall{}{}",
                radius.map_or(String::new(), |r| format!(", radius {r} m")),
                height.map_or(String::new(), |h| format!(", {h} m deep")),
            ),
            Housing::Mesh { file, mesh } => format!(
                "; housing mesh {} ({} triangles)",
                file.display(),
                mesh.triangle_count()
            ),
        };
        let footplate = b.footplate.map_or(String::new(), |f| {
            format!("; footplate {} kg, {} m thick", f.mass, f.thickness)
        });
        format!(
            "{} core, {} m tall, foil '{}', {} per cell side, {plan}{housing}{footplate}",
            b.core.name(),
            b.height,
            b.material.name,
            b.per_side
        )
    });
    let cfg = touchdown::landing::LandingConfig {
        scene: name.to_string(),
        gravity: p.gravity,
        ..Default::default()
    };
    let (mass, inertia) = touchdown::landing::lander_figures(&cfg, &spec);
    let com = sc.lander.map(|l| l.com_height);
    let sim = sc.similitude.map(|s| {
        json!({
            "length_scale": s.length_scale,
            "full_scale_mass_kg": s.mass(mass),
            "full_scale_com_height_m": com.map(|c| s.length(c)),
        })
    });
    if a.json {
        println!(
            "{}",
            json!({
                "scene": name,
                "fidelity": level.name(),
                "description": sc.description,
                "kind": kind,
                "ground": ground,
                "buffer": buffer,
                "particles": particles,
                "grains": grains,
                "buffer_particles": buffer_particles,
                "buffers": spec.buffers.len(),
                "bonds": bonds,
                "dem_dt_s": dt,
                "two_rate": slow.map(|(limit, binds, period)| json!({
                    "slow_limit_s": limit,
                    "slow_binds": binds,
                    "auto_period": period,
                })),
                "bearing_area_m2": spec.bearing_area,
                "bed_depth_m": geometry.map(|g| g.depth_m),
                "bed_solid_fraction": geometry.map(|g| g.solid_fraction),
                "bed_bulk_density_kg_m3": geometry.map(|g| g.bulk_density_kg_m3),
                "bed_fastest_grain_mps": geometry.map(|g| g.fastest_grain_mps),
                "bed_moving_grains": geometry.map(|g| g.moving_grains),
                "bed_still_grains": geometry.map(|g| g.still_grains),
                "default_mass_kg": mass,
                "inertia_kg_m2": inertia,
                "com_height_m": com,
                "similitude": sim,
                "setup_s": setup,
            })
        );
    } else {
        println!("scene {name}: {}", sc.description);
        println!("  {kind}; {ground} (fidelity {})", level.name());
        if let Some(b) = buffer {
            println!("  buffer: {b}");
        }
        println!(
            "  {} particles ({grains} grains, {buffer_particles} in the {}), {} bonds",
            particles,
            if spec.buffers.len() > 1 {
                "buffers"
            } else {
                "buffer"
            },
            bonds
        );
        println!(
            "  DEM step {:.3e} s; bearing area {:.4} m2, default mass {mass:.2} kg; built in {setup:.2} s",
            dt, spec.bearing_area
        );
        if let Some((limit, binds, period)) = slow {
            println!(
                "  two-rate stepping: the loose grains' limit {limit:.3e} s ({binds}); \
                 --two-rate auto steps their contacts {period} DEM steps at a time"
            );
        }
        println!(
            "  lander: inertia [{:.4}, {:.4}, {:.4}] kg m2{}",
            inertia[0],
            inertia[1],
            inertia[2],
            com.map_or(
                " (a cylinder of the pad's radius, the scene names none)".into(),
                |c| { format!(", centre of mass {c:.4} m above its lowest point") }
            )
        );
        if let Some(s) = sc.similitude {
            println!(
                "  a {}-scale Froude model: {:.0} kg at full scale{} (touchdown study reports at full scale)",
                s.length_scale,
                s.mass(mass),
                com.map_or(String::new(), |c| format!(", centre of mass {:.2} m up", s.length(c)))
            );
        }
    }
    Ok(())
}
