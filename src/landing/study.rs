//! The study's slope series read off landings: the landing of [`super::land_watching`] on
//! each slope, its overload and signed angular acceleration filtered at a J211 channel
//! class, their peaks ([`super::peaks`]), the energy split and the stroke against the
//! buffer's height; the findings of [`super::findings`] over the set.

use serde::Serialize;

use super::findings::SlopePeaks;
use super::peaks::{cfc_filter, find_peaks, Peak, PeakRule};
use super::tilt::{signed_about, tilt_axis};
use super::{Ending, Landing};
use crate::engine::vec3::*;
use crate::scene::similitude::Similitude;

/// The scene a study lands on unless told: the study lander, a Froude-scaled model read at
/// full scale ([`crate::scene::study_lander`]).
pub const STUDY_SCENE: &str = "study-lander";
/// The study's slopes, deg.
pub const STUDY_SLOPES: [f64; 4] = [0.0, 5.0, 10.0, 15.0];
/// The channel class the peaks are read at: CFC 60, J211's class for whole-body
/// accelerations (F_H = 100 Hz), which keeps a 10-50 ms landing pulse and drops the DEM's
/// contact rattle.
pub const STUDY_CFC: f64 = 60.0;

/// Checks a study's own flags (the landing's are [`super::LandingConfig::validate`]'s):
/// each slope in [0, 30] deg, no slope twice, a bed scale of at least 1 (the landing's
/// checks say which levels and scenes take one).
pub fn validate(slopes: &[f64], bed_scale: f64) -> Result<(), String> {
    if slopes.is_empty() {
        return Err("--slopes: give at least one slope".into());
    }
    for &s in slopes {
        if !(s.is_finite() && (0.0..=30.0).contains(&s)) {
            return Err(format!(
                "--slopes: each slope must lie in [0, 30] deg, got {s}"
            ));
        }
    }
    for (k, s) in slopes.iter().enumerate() {
        if slopes[..k].contains(s) {
            return Err(format!("--slopes: slope {s} deg is given twice"));
        }
    }
    if !(bed_scale.is_finite() && bed_scale >= 1.0) {
        return Err(format!(
            "--bed-scale must be at least 1 (the bed enlarged in depth and radius), got {bed_scale}"
        ));
    }
    Ok(())
}

/// One slope's landing as the study reads it.
#[derive(Clone, Debug, Serialize)]
pub struct StudySlope {
    /// Slope, deg.
    pub slope_deg: f64,
    /// First contact (the first step with a contact force), s.
    pub contact_t_s: Option<f64>,
    /// How the landing ended.
    pub ending: Ending,
    /// The filtered overload's peaks.
    pub overload_peaks: Vec<Peak>,
    /// The filtered signed angular acceleration's peaks (about the tilt axis; positive
    /// pitches the lander down the slope).
    pub angular_acc_peaks: Vec<Peak>,
    /// Interval between the first two overload peaks, s.
    pub overload_interval_s: Option<f64>,
    /// Interval between the first two angular acceleration peaks, s.
    pub angular_acc_interval_s: Option<f64>,
    /// Largest raw overload, g.
    pub peak_overload_g: f64,
    /// Largest filtered overload, g.
    pub peak_overload_cfc_g: f64,
    /// Largest magnitude of the filtered signed angular acceleration, rad/s2.
    pub peak_angular_acc_cfc_radps2: f64,
    /// Kinetic energy at the start, J.
    pub impact_energy_j: f64,
    /// Work of gravity on the lander over the landing, J.
    pub gravity_work_j: f64,
    /// Energy the buffer took, J.
    pub buffer_energy_j: f64,
    /// Energy the soil took, J.
    pub soil_energy_j: f64,
    /// Kinetic energy left at the end (what the lander rebounds with), J.
    pub rebound_energy_j: f64,
    /// Buffer stroke at the end, m.
    pub stroke_m: f64,
    /// Height of the buffer, m (0 without one).
    pub buffer_height_m: f64,
    /// Stroke over buffer height (`None` without a buffer).
    pub stroke_share: Option<f64>,
    /// Sinkage at the end, m.
    pub sinkage_m: f64,
    /// Simulated time, s.
    pub time_s: f64,
    /// The per-step series, in [`StudySlope::HEADER`]'s order after the slope.
    #[serde(skip)]
    pub series: Vec<[f64; 9]>,
}

impl StudySlope {
    /// Columns of `series.csv`: the slope, then [`StudySlope::series`]' columns.
    pub const HEADER: &'static [&'static str] = &[
        "slope_deg",
        "t_s",
        "overload_g",
        "overload_cfc_g",
        "angular_acc_radps2",
        "angular_acc_cfc_radps2",
        "stroke_m",
        "sinkage_m",
        "buffer_energy_j",
        "soil_energy_j",
    ];

    /// The study's reading of `l`, its curves filtered at channel class `cfc`.
    pub fn of(l: &Landing, cfc: f64) -> Result<Self, String> {
        let ss = &l.samples;
        let axis = tilt_axis(surface_normal(l.config.slope_deg));
        let g: Vec<f64> = ss.iter().map(|s| s.overload_g).collect();
        let a: Vec<f64> = ss.iter().map(|s| signed_about(s.alpha, axis)).collect();
        let gf = cfc_filter(&g, l.config.h, cfc)?;
        let af = cfc_filter(&a, l.config.h, cfc)?;
        let series = ss
            .iter()
            .enumerate()
            .map(|(k, s)| {
                [
                    s.t,
                    g[k],
                    gf[k],
                    a[k],
                    af[k],
                    s.out.stroke,
                    s.out.sinkage,
                    s.out.buffer_energy,
                    s.out.soil_energy,
                ]
            })
            .collect();
        let last = ss.last();
        let stroke_m = last.map_or(0.0, |s| s.out.stroke);
        let end = last.map_or(l.start, |s| s.body);
        let mut read = Self {
            slope_deg: l.config.slope_deg,
            contact_t_s: ss
                .iter()
                .find(|s| s.overload_g > 0.0)
                .map(|s| s.t - l.config.h),
            ending: l.ending,
            overload_interval_s: None,
            angular_acc_interval_s: None,
            overload_peaks: Vec::new(),
            angular_acc_peaks: Vec::new(),
            peak_overload_g: g.iter().cloned().fold(0.0, f64::max),
            peak_overload_cfc_g: gf.iter().cloned().fold(0.0, f64::max),
            peak_angular_acc_cfc_radps2: af.iter().map(|v| v.abs()).fold(0.0, f64::max),
            impact_energy_j: l.start.kinetic_energy(),
            gravity_work_j: l.mass * l.config.gravity * (l.start.pos[2] - end.pos[2]),
            buffer_energy_j: last.map_or(0.0, |s| s.out.buffer_energy),
            soil_energy_j: last.map_or(0.0, |s| s.out.soil_energy),
            rebound_energy_j: end.kinetic_energy(),
            stroke_m,
            buffer_height_m: l.buffer_height_m,
            stroke_share: (l.buffer_height_m > 0.0).then(|| stroke_m / l.buffer_height_m),
            sinkage_m: last.map_or(0.0, |s| s.out.sinkage),
            time_s: last.map_or(0.0, |s| s.t),
            series,
        };
        read.read_peaks();
        Ok(read)
    }

    /// The peaks of the filtered curves in [`StudySlope::series`] and the intervals
    /// between the first two of each.
    fn read_peaks(&mut self) {
        let t = self.column("t_s");
        self.overload_peaks = find_peaks(&t, &self.column("overload_cfc_g"), PeakRule::OVERLOAD);
        self.angular_acc_peaks = find_peaks(
            &t,
            &self.column("angular_acc_cfc_radps2"),
            PeakRule::ANGULAR,
        );
        let interval = |p: &[Peak]| (p.len() >= 2).then(|| p[1].t_s - p[0].t_s);
        self.overload_interval_s = interval(&self.overload_peaks);
        self.angular_acc_interval_s = interval(&self.angular_acc_peaks);
    }

    /// This reading of a scaled model's landing at full scale ([`Similitude`]): times,
    /// lengths, energies and angular accelerations scaled up, overloads as they are, the
    /// peaks found again on the scaled curves. Read the model at the full-scale channel
    /// class over the time scale ([`model_cfc`]) so that the filtered curves scale as the
    /// raw ones.
    pub fn to_full_scale(mut self, sim: &Similitude) -> Self {
        let t = |v: &mut f64| *v = sim.time(*v);
        let len = |v: &mut f64| *v = sim.length(*v);
        let e = |v: &mut f64| *v = sim.energy(*v);
        let alpha = |v: &mut f64| *v = sim.angular_acc(*v);
        if let Some(c) = self.contact_t_s.as_mut() {
            t(c)
        }
        alpha(&mut self.peak_angular_acc_cfc_radps2);
        for v in [
            &mut self.impact_energy_j,
            &mut self.gravity_work_j,
            &mut self.buffer_energy_j,
            &mut self.soil_energy_j,
            &mut self.rebound_energy_j,
        ] {
            e(v);
        }
        for v in [
            &mut self.stroke_m,
            &mut self.buffer_height_m,
            &mut self.sinkage_m,
        ] {
            len(v);
        }
        t(&mut self.time_s);
        for r in &mut self.series {
            t(&mut r[0]);
            alpha(&mut r[3]);
            alpha(&mut r[4]);
            len(&mut r[5]);
            len(&mut r[6]);
            e(&mut r[7]);
            e(&mut r[8]);
        }
        // The peaks read again off the scaled curves: the rules' floors are in full-scale
        // units.
        self.read_peaks();
        self
    }

    /// `series.csv`'s rows of this slope.
    pub fn rows(&self) -> impl Iterator<Item = Vec<f64>> + '_ {
        self.series.iter().map(|r| {
            let mut v = Vec::with_capacity(10);
            v.push(self.slope_deg);
            v.extend_from_slice(r);
            v
        })
    }

    /// What the findings read.
    pub fn peaks(&self) -> SlopePeaks {
        SlopePeaks {
            slope_deg: self.slope_deg,
            overload: self.overload_peaks.clone(),
            angular: self.angular_acc_peaks.clone(),
            overload_max: self.peak_overload_cfc_g,
            angular_max: self.peak_angular_acc_cfc_radps2,
        }
    }

    /// One column of the series by [`StudySlope::HEADER`] name (after the slope).
    pub fn column(&self, name: &str) -> Vec<f64> {
        let k = Self::HEADER[1..]
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no series column '{name}'"));
        self.series.iter().map(|r| r[k]).collect()
    }
}

/// The channel class a scaled model's curves are filtered at for a full-scale class `cfc`:
/// its times are shorter by the time scale, so its frequencies higher.
pub fn model_cfc(cfc: f64, sim: &Similitude) -> f64 {
    cfc / sim.length_scale.sqrt()
}

/// The scenes' ground normal on a slope: x points down it.
fn surface_normal(slope_deg: f64) -> V3 {
    let s = slope_deg.to_radians();
    [s.sin(), 0.0, s.cos()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_study_flags_are_refused_by_name() {
        assert!(validate(&STUDY_SLOPES, 1.0).is_ok());
        let e = validate(&[0.0, 31.0], 1.0).unwrap_err();
        assert!(e.contains("--slopes") && e.contains("31"), "{e}");
        assert!(validate(&[-5.0], 1.0).unwrap_err().contains("--slopes"));
        assert!(validate(&[5.0, 5.0], 1.0).unwrap_err().contains("twice"));
        assert!(validate(&[], 1.0).unwrap_err().contains("--slopes"));
        let e = validate(&[0.0], 0.5).unwrap_err();
        assert!(e.contains("--bed-scale must be at least 1"), "{e}");
        assert!(validate(&[0.0], 1.5).is_ok());
    }
}
