//! The landing flags `touchdown land` and `touchdown study` share, and the landing
//! configuration they fill.

use std::path::PathBuf;

use clap::Args;

use touchdown::engine::pipeline::Sleep;
use touchdown::landing::LandingConfig;

/// The lander, the step and the bed of a landing (`land` and `study`).
#[derive(Args, Debug)]
pub struct LandingArgs {
    /// Vertical touchdown speed, m/s (downwards).
    #[arg(long, default_value_t = 3.6, allow_negative_numbers = true)]
    pub speed: f64,
    /// Gravity, m/s2 (0: none; only scenes without a settled bed run without it).
    #[arg(long, default_value_t = 1.62, allow_negative_numbers = true)]
    pub gravity: f64,
    /// Lander mass, kg (default: the mass that bears 4 kPa on the pad under lunar gravity).
    #[arg(long, allow_negative_numbers = true)]
    pub mass: Option<f64>,
    /// Communication step, s.
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    pub h: f64,
    /// Longest simulated time of a landing, s (it stops earlier on a rebound or at rest).
    #[arg(long, default_value_t = 0.3, allow_negative_numbers = true)]
    pub duration: f64,
    /// Let still grains of the bed sleep (not computed until something moving reaches
    /// them): faster on large beds; docs/src/measured.md, "Sleeping grains", says what it changes.
    #[arg(long)]
    pub sleep: bool,
    /// With --sleep: the speed below which a grain counts as still, m/s (it wakes when a
    /// touching grain or body moves at twice this).
    #[arg(long, default_value_t = 1e-3)]
    pub sleep_speed: f64,
    /// With --sleep: steps in a row still before a grain sleeps.
    #[arg(long, default_value_t = 20)]
    pub sleep_steps: u16,
    /// Seed of the bed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0: all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Folder of settled beds, read and kept (the bed cache; default: $TOUCHDOWN_BEDS, else
    /// $XDG_CACHE_HOME/touchdown/beds, else ~/.cache/touchdown/beds).
    #[arg(long)]
    pub beds: Option<PathBuf>,
}

impl LandingArgs {
    /// These flags in a landing of `scene` at `fidelity` on `slope_deg`; the rest as
    /// [`LandingConfig::default`].
    pub fn config(
        &self,
        scene: &str,
        fidelity: touchdown::fidelity::Level,
        slope_deg: f64,
    ) -> LandingConfig {
        LandingConfig {
            scene: scene.to_string(),
            fidelity,
            slope_deg,
            speed: self.speed,
            gravity: self.gravity,
            mass: self.mass,
            h: self.h,
            duration: self.duration,
            seed: self.seed,
            threads: self.threads,
            beds: super::beds_folder(&self.beds),
            sleep: self
                .sleep
                .then(|| Sleep::at(self.sleep_speed, self.sleep_steps)),
            ..LandingConfig::default()
        }
    }
}
