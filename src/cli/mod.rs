//! The command line: every command prints a readable summary, or one JSON object with `--json`.

mod bench;
mod calibrate;
mod compress;
mod land;
mod landing_args;
mod plot;
mod regolith;
mod scaling;
mod scene;
mod study;
mod sweep;
mod tradeoff;

use clap::{Parser, Subcommand};

/// Touchdown: DEM contact model of a lunar lander's honeycomb buffer on regolith.
#[derive(Parser, Debug)]
#[command(name = "touchdown", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Throughput benchmarks.
    Bench(bench::BenchArgs),
    /// Crush a honeycomb block between platens (T, L or W) and write its curve.
    Compress(Box<compress::CompressArgs>),
    /// Fit the honeycomb's bond strengths to measured crush stresses; write a material file.
    Calibrate(calibrate::CalibrateArgs),
    /// Angle of repose of the regolith by the lifting-cylinder test.
    Repose(regolith::ReposeArgs),
    /// Push a flat footpad into a regolith bed: the pressure-sinkage curve.
    Penetrate(regolith::PenetrateArgs),
    /// Land the lander through the FMU's code path with a 6-DOF rigid-body master.
    Land(Box<land::LandArgs>),
    /// What a scene (built-in, or a scene file) holds: particles, bonds, step; or list them.
    Scene(scene::SceneArgs),
    /// Cost against bed size: one landing on three beds, wall time and memory, growth rates.
    Scaling(scaling::ScalingArgs),
    /// The study's slope series: landings on 0-15 deg slopes read as its Figure 23 (peaks,
    /// energy split, findings).
    Study(Box<study::StudyArgs>),
    /// Landing-envelope sweep through the packed FMU on Dask (runs python/touchdown_tools).
    Sweep(sweep::SweepArgs),
    /// The fidelity ladder's trade: the same landings at every level, errors and wall times.
    Tradeoff(Box<tradeoff::TradeoffArgs>),
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    init_logger();
    let result = match cli.command {
        Command::Bench(a) => bench::run(a),
        Command::Compress(a) => compress::run(*a),
        Command::Calibrate(a) => calibrate::run(a),
        Command::Repose(a) => regolith::run_repose(a),
        Command::Penetrate(a) => regolith::run_penetrate(a),
        Command::Land(a) => land::run(*a),
        Command::Scaling(a) => scaling::run(a),
        Command::Scene(a) => scene::run(a),
        Command::Study(a) => study::run(*a),
        Command::Sweep(a) => sweep::run(a),
        Command::Tradeoff(a) => tradeoff::run(*a),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("touchdown: error: {e}");
            1
        }
    }
}

/// Messages of the library on stderr: its warnings (a cached bed ignored, say) and the
/// progress of a bed being settled, which can take minutes. `RUST_LOG` overrides the level
/// (`RUST_LOG=warn` silences the progress).
fn init_logger() {
    use std::io::Write;
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("touchdown=info"))
        .format(|f, r| {
            writeln!(
                f,
                "touchdown: {}: {}",
                r.level().as_str().to_lowercase(),
                r.args()
            )
        })
        .init();
}

/// Prints a JSON value on stdout as one line.
/// The bed cache's folder of a command: `--beds` where given, else the FMU's default
/// ([`touchdown::scene::bed_folder::cache_folder`]: $TOUCHDOWN_BEDS, else the user's cache
/// folder).
pub(crate) fn beds_folder(given: &Option<std::path::PathBuf>) -> Option<std::path::PathBuf> {
    given
        .clone()
        .or_else(|| touchdown::scene::bed_folder::cache_folder(None))
}

pub(crate) fn print_json(v: &serde_json::Value) {
    println!("{}", serde_json::to_string(v).expect("JSON serializes"));
}
