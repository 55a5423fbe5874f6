//! Peaks of a landing's curves as crash-test practice reads them: the channel filtered
//! with the SAE J211 channel frequency class (CFC) filter, then every maximum that stands
//! out of its surroundings by a stated prominence.
//!
//! The CFC filter is J211/1's (Appendix C): a second-order Butterworth low-pass, made
//! digital by the bilinear transform with its corner pre-warped, run forward and then
//! backward over the record so that it shifts no peak in time. With
//! `wd = 2 pi CFC 2.0775`, `wa = tan(wd T / 2)` (T the sample interval) and
//! `D = 1 + sqrt(2) wa + wa^2`:
//!
//! ```text
//! a0 = wa^2 / D, a1 = 2 a0, a2 = a0
//! b1 = -2 (wa^2 - 1) / D, b2 = (-1 + sqrt(2) wa - wa^2) / D
//! y[i] = a0 x[i] + a1 x[i-1] + a2 x[i-2] + b1 y[i-1] + b2 y[i-2]
//! ```
//!
//! One pass has the gain `1 / sqrt(1 + r^4)`, r = tan(pi f T) / wa; the two passes square
//! it, `1 / (1 + r^4)`, which is -3 dB at r = (sqrt 2 - 1)^(1/4): f = 1.667 CFC, the
//! standard's F_H (100 Hz for CFC 60).

use serde::Serialize;

/// The J211 constant that puts the two-pass filter's -3 dB point at 1.667 CFC.
const CFC_PREWARP: f64 = 2.0775;

/// Fewest samples per period of the -3 dB frequency: J211 asks for a sampling rate of at
/// least ten times F_H, and `tan` runs off at two.
pub const MIN_SAMPLES_PER_FH: f64 = 10.0;

/// The -3 dB frequency of channel class `cfc`, Hz (J211's F_H).
pub fn cfc_corner_hz(cfc: f64) -> f64 {
    let r = (std::f64::consts::SQRT_2 - 1.0).powf(0.25);
    r * CFC_PREWARP * cfc
}

/// The filter's coefficients `([a0, a1, a2], [b1, b2])` for class `cfc` at sample
/// interval `dt` s.
fn coefficients(cfc: f64, dt: f64) -> ([f64; 3], [f64; 2]) {
    let wd = 2.0 * std::f64::consts::PI * cfc * CFC_PREWARP;
    let wa = (0.5 * wd * dt).tan();
    let s2 = std::f64::consts::SQRT_2;
    let d = 1.0 + s2 * wa + wa * wa;
    let a0 = wa * wa / d;
    (
        [a0, 2.0 * a0, a0],
        [-2.0 * (wa * wa - 1.0) / d, (-1.0 + s2 * wa - wa * wa) / d],
    )
}

/// One pass of the recursion over `x`, its history taken as the first sample held since
/// long before (so a record that starts at rest, or at a constant, starts without a jolt).
fn pass(x: &[f64], a: [f64; 3], b: [f64; 2]) -> Vec<f64> {
    let Some(&x0) = x.first() else {
        return Vec::new();
    };
    let (mut x1, mut x2, mut y1, mut y2) = (x0, x0, x0, x0);
    x.iter()
        .map(|&xi| {
            let y = a[0] * xi + a[1] * x1 + a[2] * x2 + b[0] * y1 + b[1] * y2;
            (x2, x1, y2, y1) = (x1, xi, y1, y);
            y
        })
        .collect()
}

/// `x` sampled every `dt` s, filtered by the J211 CFC filter of class `cfc` forward and
/// backward (phaseless). Refused: a class or interval that is not positive and finite, or
/// a sampling rate below [`MIN_SAMPLES_PER_FH`] times the class's F_H.
pub fn cfc_filter(x: &[f64], dt: f64, cfc: f64) -> Result<Vec<f64>, String> {
    if !(cfc.is_finite() && cfc > 0.0) {
        return Err(format!(
            "--cfc: the channel class must be positive, got {cfc}"
        ));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!(
            "CFC filter: the sample interval must be positive, got {dt} s"
        ));
    }
    let fh = cfc_corner_hz(cfc);
    if 1.0 / dt < MIN_SAMPLES_PER_FH * fh {
        return Err(format!(
            "--cfc {cfc}: its -3 dB frequency {fh:.0} Hz needs sampling at {:.0} Hz or more \
             (SAE J211: ten times F_H), and the landing samples at {:.0} Hz (--h {dt:e} s): \
             take a lower class or a shorter step",
            MIN_SAMPLES_PER_FH * fh,
            1.0 / dt
        ));
    }
    let (a, b) = coefficients(cfc, dt);
    // Each end padded with its edge value for ten periods of F_H, the filter's memory many
    // times over: the backward pass then starts from the record's own last value, not
    // from the forward pass's lagging one (a landing that ends at lift-off ends at zero).
    let pad = ((MIN_SAMPLES_PER_FH / (fh * dt)).ceil() as usize).max(1);
    let (Some(&first), Some(&last)) = (x.first(), x.last()) else {
        return Ok(Vec::new());
    };
    let mut padded = Vec::with_capacity(x.len() + 2 * pad);
    padded.extend(std::iter::repeat_n(first, pad));
    padded.extend_from_slice(x);
    padded.extend(std::iter::repeat_n(last, pad));
    let mut y = pass(&padded, a, b);
    y.reverse();
    let mut z = pass(&y, a, b);
    z.reverse();
    Ok(z[pad..pad + x.len()].to_vec())
}

/// A peak of a curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Peak {
    /// Time, s.
    pub t_s: f64,
    /// Value (signed, in the curve's unit).
    pub value: f64,
    /// How far it stands above the higher of the two lowest points that separate it from
    /// any higher part of the curve on either side (topographic prominence), in the
    /// curve's unit, measured on the magnitude.
    pub prominence: f64,
}

/// The rule a maximum must meet to count as a peak.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PeakRule {
    /// Least prominence, as a share of the curve's largest magnitude.
    pub min_prominence_share: f64,
    /// Least prominence in the curve's unit: a flat curve's ripple is no peak.
    pub min_prominence_abs: f64,
}

impl PeakRule {
    /// The study's rule for overload, g: a peak stands out by 15% of the largest overload
    /// and by at least 0.5 g.
    pub const OVERLOAD: Self = Self {
        min_prominence_share: 0.15,
        min_prominence_abs: 0.5,
    };
    /// The study's rule for angular acceleration, rad/s2: 15% of the largest, and at least
    /// 1 rad/s2.
    pub const ANGULAR: Self = Self {
        min_prominence_share: 0.15,
        min_prominence_abs: 1.0,
    };
}

/// The peaks of `|y(t)|` (signed values kept) that meet `rule`, in time order. A plateau
/// counts once, at its first sample.
pub fn find_peaks(t: &[f64], y: &[f64], rule: PeakRule) -> Vec<Peak> {
    let m: Vec<f64> = y.iter().map(|v| v.abs()).collect();
    let n = m.len().min(t.len());
    let top = m[..n].iter().cloned().fold(0.0, f64::max);
    let need = (rule.min_prominence_share * top).max(rule.min_prominence_abs);
    let mut peaks = Vec::new();
    let mut k = 0;
    while k < n {
        // The run of equal samples starting at k, and whether it is a local maximum.
        let mut e = k;
        while e + 1 < n && m[e + 1] == m[k] {
            e += 1;
        }
        let rises = k == 0 || m[k - 1] < m[k];
        let falls = e + 1 == n || m[e + 1] < m[k];
        if rises && falls && m[k] > 0.0 {
            let base = |range: &mut dyn Iterator<Item = usize>| {
                let mut low = m[k];
                for j in range {
                    if m[j] > m[k] {
                        return low;
                    }
                    low = low.min(m[j]);
                }
                // An edge reached without a higher point: the curve's floor there.
                low
            };
            let left = base(&mut (0..k).rev());
            let right = base(&mut (e + 1..n));
            let prominence = m[k] - left.max(right);
            if prominence >= need {
                peaks.push(Peak {
                    t_s: t[k],
                    value: y[k],
                    prominence,
                });
            }
        }
        k = e + 1;
    }
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Amplitude of a unit sine at `f` Hz after the filter, read off the middle of a long
    /// record (the ends carry the start-up transient of each pass).
    fn gain(cfc: f64, f: f64, dt: f64) -> f64 {
        let n = (2.0 / dt) as usize;
        let x: Vec<f64> = (0..n)
            .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
            .collect();
        let y = cfc_filter(&x, dt, cfc).unwrap();
        y[n / 4..3 * n / 4]
            .iter()
            .cloned()
            .fold(0.0, |a, v| a.max(v.abs()))
    }

    /// The filter against its analytic response. The two passes' gain is exactly
    /// 1 / (1 + r^4) with r = tan(pi f T) / tan(wd T / 2) (the bilinear Butterworth's): at
    /// F_H it is 1/sqrt 2 (-3 dB), at F_H / 4 almost 1, at 4 F_H almost nothing. The
    /// middle half of a 2 s record is past the transient (the filter's time constant at
    /// CFC 60 is about 2 ms), and the largest sample of a 10 kHz sine at 100 Hz lies within
    /// 1 - cos(pi f T) = 5e-4 of its crest: a tolerance of 1e-3 is that sampling, not slack.
    #[test]
    fn the_cfc_filter_has_the_j211_response() {
        let (cfc, dt) = (60.0, 1e-4);
        let fh = cfc_corner_hz(cfc);
        assert!((fh - 100.0).abs() < 0.1, "CFC 60's F_H is 100 Hz, got {fh}");
        let wa = (0.5 * 2.0 * PI * cfc * CFC_PREWARP * dt).tan();
        for f in [fh / 4.0, fh, 4.0 * fh] {
            let r = (PI * f * dt).tan() / wa;
            let exact = 1.0 / (1.0 + r.powi(4));
            let got = gain(cfc, f, dt);
            assert!(
                (got - exact).abs() < 1e-3,
                "{f} Hz: gain {got}, exact {exact}"
            );
        }
        // -3 dB at F_H, to the sampling's discretisation of the frequency warp.
        assert!((gain(cfc, fh, dt) - 0.5f64.sqrt()).abs() < 2e-3);
        // DC gain 1: a step settles on its new level, and a constant passes untouched.
        let step: Vec<f64> = (0..4000)
            .map(|k| if k < 1000 { 0.0 } else { 3.0 })
            .collect();
        let y = cfc_filter(&step, dt, cfc).unwrap();
        assert!((y[3999] - 3.0).abs() < 1e-9 && y[0].abs() < 1e-9);
        // Phaseless: the step's midpoint stays at the step.
        assert!((y[1000] - 1.5).abs() < 0.05, "{}", y[1000]);
        // A record cut where its pulse has just ended ends near zero, as it should: the
        // backward pass starts from the record's last value.
        let cut: Vec<f64> = (0..700)
            .map(|k| {
                let t = k as f64 * dt;
                if t < 0.066 {
                    12.0 * (PI * t / 0.066).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let y = cfc_filter(&cut, dt, cfc).unwrap();
        assert!(y[699].abs() < 0.05, "{}", y[699]);
        let flat = cfc_filter(&[2.5; 100], dt, cfc).unwrap();
        assert!(flat.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn the_cfc_filter_refuses_what_it_cannot_resolve() {
        let e = cfc_filter(&[0.0; 10], 1e-3, 600.0).unwrap_err();
        assert!(e.contains("--cfc 600") && e.contains("J211"), "{e}");
        assert!(cfc_filter(&[0.0; 10], 1e-4, -1.0)
            .unwrap_err()
            .contains("--cfc"));
        assert!(cfc_filter(&[], 1e-4, 60.0).unwrap().is_empty());
    }

    fn bump(t: f64, c: f64, w: f64) -> f64 {
        (-((t - c) / w).powi(2)).exp()
    }

    fn times() -> Vec<f64> {
        (0..3000).map(|k| k as f64 * 1e-4).collect()
    }

    #[test]
    fn one_peak() {
        let t = times();
        let y: Vec<f64> = t.iter().map(|&x| 40.0 * bump(x, 0.1, 0.02)).collect();
        let p = find_peaks(&t, &y, PeakRule::OVERLOAD);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0].t_s - 0.1).abs() < 1e-9 && (p[0].value - 40.0).abs() < 1e-9);
        assert!((p[0].prominence - 40.0).abs() < 1e-6);
    }

    #[test]
    fn two_peaks_the_second_larger_and_signed() {
        let t = times();
        // The first stands some 9 out of the dip between, over 15% of the largest, 25.
        let y: Vec<f64> = t
            .iter()
            .map(|&x| 10.0 * bump(x, 0.08, 0.02) + 25.0 * bump(x, 0.16, 0.02))
            .collect();
        let p = find_peaks(&t, &y, PeakRule::OVERLOAD);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].t_s < p[1].t_s && p[1].value > p[0].value);
        assert!((p[1].t_s - 0.16).abs() < 1e-3);
        // Signed: a swing back counts by its magnitude and keeps its sign.
        let s: Vec<f64> = t
            .iter()
            .map(|&x| 30.0 * bump(x, 0.08, 0.01) - 50.0 * bump(x, 0.2, 0.01))
            .collect();
        let p = find_peaks(&t, &s, PeakRule::ANGULAR);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].value > 29.9 && p[1].value < -49.9);
    }

    #[test]
    fn noise_is_no_peak_once_filtered() {
        let t = times();
        // One landing pulse under a 2 kHz-ish rattle of 20% and a deterministic hash noise.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut noise = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let y: Vec<f64> = t
            .iter()
            .map(|&x| {
                30.0 * bump(x, 0.12, 0.02) + 6.0 * (2.0 * PI * 2000.0 * x).sin() + 4.0 * noise()
            })
            .collect();
        // Raw, the rattle makes many maxima; a bare local-maximum count would see dozens.
        let maxima = (1..y.len() - 1)
            .filter(|&k| y[k] > y[k - 1] && y[k] > y[k + 1])
            .count();
        assert!(maxima > 50, "{maxima}");
        let f = cfc_filter(&y, 1e-4, 60.0).unwrap();
        let p = find_peaks(&t, &f, PeakRule::OVERLOAD);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!((p[0].t_s - 0.12).abs() < 2e-3 && (p[0].value - 30.0).abs() < 1.5);
        // A curve that is all ripple below the absolute floor has no peak.
        let small: Vec<f64> = t
            .iter()
            .map(|&x| 0.2 * (2.0 * PI * 50.0 * x).sin())
            .collect();
        assert!(find_peaks(&t, &small, PeakRule::ANGULAR).is_empty());
        assert!(find_peaks(&t, &vec![0.0; t.len()], PeakRule::OVERLOAD).is_empty());
    }
}
