//! The landing flags `touchdown land` and `touchdown study` share, and the landing
//! configuration they fill.

use std::path::PathBuf;

use clap::Args;

use touchdown::coupling::SlowPeriod;
use touchdown::engine::pipeline::{Sleep, MAX_PERIOD};
use touchdown::landing::LandingConfig;

/// Touchdown speed unless told, m/s: Chang'e-3's (physics.md section 4).
pub const FULL_SCALE_SPEED: f64 = 3.6;
/// Longest landing unless told, s.
pub const FULL_SCALE_DURATION: f64 = 0.3;

/// The lander, the step and the bed of a landing (`land` and `study`).
#[derive(Args, Debug)]
pub struct LandingArgs {
    /// Vertical touchdown speed, m/s (downwards) [default: 3.6 at full scale: a scaled
    /// scene's model lands at its own speed, 1.8 m/s for the quarter-scale study lander].
    #[arg(long, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Gravity, m/s2 (0: none; only scenes without a settled bed run without it).
    #[arg(long, default_value_t = 1.62, allow_negative_numbers = true)]
    pub gravity: f64,
    /// Lander mass, kg (default: the scene's own, else the mass that bears 4 kPa on the pad
    /// under lunar gravity).
    #[arg(long, allow_negative_numbers = true)]
    pub mass: Option<f64>,
    /// Communication step, s.
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    pub h: f64,
    /// Longest simulated time of a landing, s (it stops earlier on a rebound or at rest)
    /// [default: 0.3 at full scale, 0.15 in the quarter-scale study lander's model].
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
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
    /// Two-rate stepping: the bed's grain-grain and grain-body contacts step this many DEM
    /// steps at a time ("auto": as many as the grains' own stability limit allows, at most
    /// 16), the buffer at every step; docs/src/measured.md, "Two-rate stepping", says what
    /// it saves and what it changes.
    #[arg(long, value_name = "auto|N", value_parser = parse_slow_period)]
    pub two_rate: Option<SlowPeriod>,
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
    /// These flags in a landing `touchdown land` runs in the scene's own units: a scaled
    /// scene's model takes the full-scale defaults of speed and duration at its own scale
    /// (flags given are the model's).
    pub fn model_config(
        &self,
        scene: &str,
        fidelity: touchdown::fidelity::Level,
        slope_deg: f64,
    ) -> LandingConfig {
        let mut c = self.config(scene, fidelity, slope_deg);
        let sim = touchdown::scene::catalog::scene(scene)
            .ok()
            .and_then(|s| s.similitude);
        if let Some(m) = sim {
            if self.speed.is_none() {
                c.speed = m.model_speed(c.speed);
            }
            if self.duration.is_none() {
                c.duration = m.model_time(c.duration);
            }
        }
        c
    }

    /// These flags in a landing of `scene` at `fidelity` on `slope_deg`, read as full-scale
    /// figures (the defaults are; `touchdown study` scales them to a scaled scene's model);
    /// the rest as [`LandingConfig::default`].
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
            speed: self.speed.unwrap_or(FULL_SCALE_SPEED),
            gravity: self.gravity,
            mass: self.mass,
            h: self.h,
            duration: self.duration.unwrap_or(FULL_SCALE_DURATION),
            seed: self.seed,
            threads: self.threads,
            beds: super::beds_folder(&self.beds),
            sleep: self
                .sleep
                .then(|| Sleep::at(self.sleep_speed, self.sleep_steps)),
            two_rate: self.two_rate,
            ..LandingConfig::default()
        }
    }
}

/// `--two-rate`: "auto" or a whole number of steps from 1 to [`MAX_PERIOD`].
fn parse_slow_period(s: &str) -> Result<SlowPeriod, String> {
    if s.eq_ignore_ascii_case("auto") {
        return Ok(SlowPeriod::Auto);
    }
    match s.parse::<u32>() {
        Ok(p) if (1..=MAX_PERIOD).contains(&p) => Ok(SlowPeriod::Steps(p)),
        _ => Err(format!(
            "expected \"auto\" or a whole number of steps from 1 to {MAX_PERIOD}, got {s:?}"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_rate_flag_reads_auto_and_steps_and_refuses_the_rest() {
        assert_eq!(parse_slow_period("auto"), Ok(SlowPeriod::Auto));
        assert_eq!(parse_slow_period("4"), Ok(SlowPeriod::Steps(4)));
        for bad in ["0", "17", "-2", "2.5", "fast", ""] {
            let e = parse_slow_period(bad).unwrap_err();
            assert!(e.contains("1 to 16"), "{bad}: {e}");
        }
    }
}
