//! The study's findings on its slope landings (its Figure 23 and the text beside it), each
//! checked against a set of landings' peaks: whether it holds, with the numbers.
//!
//! A finding that needs a landing the set lacks (flat ground, two sloped landings) is
//! neither held nor refuted: `holds` is `None` and the detail says what is missing.

use serde::Serialize;

use super::peaks::Peak;

/// "About twice": the flat peak over a sloped one within this band.
pub const ABOUT_TWICE: (f64, f64) = (1.5, 2.5);
/// "Almost zero": flat ground's largest angular acceleration under this share of the
/// smallest sloped landing's largest.
pub const ABOUT_ZERO_SHARE: f64 = 0.1;

/// One landing's peaks, as the findings read them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SlopePeaks {
    /// Slope, deg.
    pub slope_deg: f64,
    /// The filtered overload's peaks, g, in time order.
    pub overload: Vec<Peak>,
    /// The filtered signed angular acceleration's peaks, rad/s2, in time order.
    pub angular: Vec<Peak>,
    /// Largest filtered overload, g.
    pub overload_max: f64,
    /// Largest magnitude of the filtered angular acceleration, rad/s2.
    pub angular_max: f64,
}

/// A finding and its verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// The finding, as the study states it.
    pub finding: String,
    /// Whether it holds (`None`: the landings cannot tell).
    pub holds: Option<bool>,
    /// The numbers it was judged on.
    pub detail: String,
}

fn finding(text: &str, holds: Option<bool>, detail: String) -> Finding {
    Finding {
        finding: text.into(),
        holds,
        detail,
    }
}

fn list(v: &[Peak], unit: &str) -> String {
    if v.is_empty() {
        return "none".into();
    }
    v.iter()
        .map(|p| format!("{:.3}{unit} at {:.4} s", p.value, p.t_s))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Whether `v` rises strictly (`None` with fewer than two values).
fn rising(v: &[f64]) -> Option<bool> {
    (v.len() >= 2).then(|| v.windows(2).all(|w| w[1] > w[0]))
}

/// Whether `v` falls strictly (`None` with fewer than two values).
fn falling(v: &[f64]) -> Option<bool> {
    (v.len() >= 2).then(|| v.windows(2).all(|w| w[1] < w[0]))
}

fn by_slope(v: &[(f64, f64)], unit: &str) -> String {
    v.iter()
        .map(|(s, x)| format!("{s} deg: {x:.4}{unit}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The study's findings judged on `landings` (any order; flat ground is slope 0).
pub fn findings(landings: &[SlopePeaks]) -> Vec<Finding> {
    let mut ls: Vec<&SlopePeaks> = landings.iter().collect();
    ls.sort_by(|a, b| a.slope_deg.total_cmp(&b.slope_deg));
    let flat = ls.iter().find(|l| l.slope_deg == 0.0).copied();
    let sloped: Vec<&SlopePeaks> = ls.iter().filter(|l| l.slope_deg > 0.0).copied().collect();
    let no_flat = || "no landing on flat ground (slope 0) in the set".to_string();
    let no_slope = || "no sloped landing in the set".to_string();
    let mut out = Vec::new();

    out.push(match flat {
        Some(f) => finding(
            "flat ground: one overload peak",
            Some(f.overload.len() == 1),
            format!("{} peak(s): {}", f.overload.len(), list(&f.overload, " g")),
        ),
        None => finding("flat ground: one overload peak", None, no_flat()),
    });

    let text = "flat ground: its overload peak about twice the sloped landings'";
    out.push(match (flat, sloped.is_empty()) {
        (Some(f), false) => {
            let ratios: Vec<(f64, f64)> = sloped
                .iter()
                .map(|s| (s.slope_deg, f.overload_max / s.overload_max))
                .collect();
            let ok = ratios
                .iter()
                .all(|(_, r)| (ABOUT_TWICE.0..=ABOUT_TWICE.1).contains(r));
            finding(
                text,
                Some(ok),
                format!(
                    "flat {:.3} g; flat over sloped (held within {}-{}): {}",
                    f.overload_max,
                    ABOUT_TWICE.0,
                    ABOUT_TWICE.1,
                    by_slope(&ratios, "")
                ),
            )
        }
        (None, _) => finding(text, None, no_flat()),
        (_, true) => finding(text, None, no_slope()),
    });

    let count = |text: &str, pick: fn(&SlopePeaks) -> &Vec<Peak>, unit: &str| {
        if sloped.is_empty() {
            return finding(text, None, no_slope());
        }
        let ok = sloped.iter().all(|s| pick(s).len() == 2);
        let d = sloped
            .iter()
            .map(|s| {
                format!(
                    "{} deg: {} ({})",
                    s.slope_deg,
                    pick(s).len(),
                    list(pick(s), unit)
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        finding(text, Some(ok), d)
    };
    out.push(count("slopes: two overload peaks", |s| &s.overload, " g"));

    let text = "slopes: the second overload peak larger than the first";
    out.push(if sloped.is_empty() {
        finding(text, None, no_slope())
    } else {
        let ok = sloped
            .iter()
            .all(|s| s.overload.len() >= 2 && s.overload[1].value > s.overload[0].value);
        let d = sloped
            .iter()
            .map(|s| match &s.overload[..] {
                [a, b, ..] => format!("{} deg: {:.3} then {:.3} g", s.slope_deg, a.value, b.value),
                _ => format!("{} deg: fewer than two peaks", s.slope_deg),
            })
            .collect::<Vec<_>>()
            .join("; ");
        finding(text, Some(ok), d)
    });

    // Trends over the sloped landings that have two peaks; one lacking them fails the trend.
    let trend = |text: &str, pick: &dyn Fn(&SlopePeaks) -> Option<f64>, up: bool, unit: &str| {
        let v: Vec<(f64, Option<f64>)> = sloped.iter().map(|s| (s.slope_deg, pick(s))).collect();
        if v.len() < 2 {
            return finding(
                text,
                None,
                "fewer than two sloped landings in the set".into(),
            );
        }
        let missing: Vec<String> = v
            .iter()
            .filter(|(_, x)| x.is_none())
            .map(|(s, _)| format!("{s} deg"))
            .collect();
        let have: Vec<(f64, f64)> = v.iter().filter_map(|(s, x)| x.map(|x| (*s, x))).collect();
        let xs: Vec<f64> = have.iter().map(|p| p.1).collect();
        let mono = if up { rising(&xs) } else { falling(&xs) };
        let ok = missing.is_empty() && mono == Some(true);
        let mut parts = Vec::new();
        if !have.is_empty() {
            parts.push(by_slope(&have, unit));
        }
        if !missing.is_empty() {
            parts.push(format!("fewer than two peaks at {}", missing.join(", ")));
        }
        let d = parts.join("; ");
        finding(text, Some(ok), d)
    };
    let second = |v: &Vec<Peak>| v.get(1).map(|p| p.value.abs());
    out.push(trend(
        "slopes: the interval between the two overload peaks grows with the slope",
        &|s| (s.overload.len() >= 2).then(|| s.overload[1].t_s - s.overload[0].t_s),
        true,
        " s",
    ));
    out.push(trend(
        "slopes: the second overload peak grows with the slope",
        &|s| second(&s.overload),
        true,
        " g",
    ));

    let text = "flat ground: angular acceleration about zero";
    out.push(match (flat, sloped.is_empty()) {
        (Some(f), false) => {
            let least = sloped
                .iter()
                .map(|s| s.angular_max)
                .fold(f64::INFINITY, f64::min);
            finding(
                text,
                Some(f.angular_max < ABOUT_ZERO_SHARE * least),
                format!(
                    "flat {:.3} rad/s2 against the sloped landings' smallest largest {:.3} \
                     rad/s2 (held under {:.0}% of it)",
                    f.angular_max,
                    least,
                    100.0 * ABOUT_ZERO_SHARE
                ),
            )
        }
        (None, _) => finding(text, None, no_flat()),
        (_, true) => finding(text, None, no_slope()),
    });
    out.push(count(
        "slopes: two angular acceleration peaks",
        |s| &s.angular,
        " rad/s2",
    ));
    out.push(trend(
        "slopes: the second angular acceleration peak grows with the slope",
        &|s| second(&s.angular),
        true,
        " rad/s2",
    ));
    out.push(trend(
        "slopes: the first angular acceleration peak falls slightly with the slope",
        &|s| (s.angular.len() >= 2).then(|| s.angular[0].value.abs()),
        false,
        " rad/s2",
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peak(t_s: f64, value: f64) -> Peak {
        Peak {
            t_s,
            value,
            prominence: value.abs(),
        }
    }

    fn slope(deg: f64, overload: &[(f64, f64)], angular: &[(f64, f64)]) -> SlopePeaks {
        let overload: Vec<Peak> = overload.iter().map(|&(t, v)| peak(t, v)).collect();
        let angular: Vec<Peak> = angular.iter().map(|&(t, v)| peak(t, v)).collect();
        SlopePeaks {
            slope_deg: deg,
            overload_max: overload.iter().map(|p| p.value).fold(0.0, f64::max),
            angular_max: angular.iter().map(|p| p.value.abs()).fold(0.0, f64::max),
            overload,
            angular,
        }
    }

    /// The study's Figure 23 as a synthetic set: every finding holds.
    fn as_the_study() -> Vec<SlopePeaks> {
        vec![
            slope(0.0, &[(0.07, 20.0)], &[]),
            slope(
                5.0,
                &[(0.06, 6.0), (0.08, 9.0)],
                &[(0.06, 40.0), (0.08, -30.0)],
            ),
            slope(
                10.0,
                &[(0.06, 6.5), (0.09, 10.0)],
                &[(0.06, 38.0), (0.09, -45.0)],
            ),
            slope(
                15.0,
                &[(0.06, 7.0), (0.10, 11.0)],
                &[(0.06, 35.0), (0.10, -60.0)],
            ),
        ]
    }

    fn verdicts(f: &[Finding]) -> Vec<Option<bool>> {
        f.iter().map(|x| x.holds).collect()
    }

    #[test]
    fn every_finding_holds_on_the_studys_figure() {
        let f = findings(&as_the_study());
        assert_eq!(f.len(), 10);
        assert!(f.iter().all(|x| x.holds == Some(true)), "{f:#?}");
        // The numbers are in the detail: 20 / 9 = 2.22 flat over 5 deg.
        assert!(f[1].detail.contains("5 deg: 2.2222"), "{}", f[1].detail);
    }

    #[test]
    fn each_finding_fails_on_its_own_counterexample() {
        // Flat with two peaks and a peak only 1.1 times the sloped ones.
        let mut s = as_the_study();
        s[0] = slope(0.0, &[(0.06, 10.0), (0.09, 11.0)], &[]);
        let v = verdicts(&findings(&s));
        assert_eq!(v[0], Some(false));
        assert_eq!(v[1], Some(false));
        assert!(v[2..].iter().all(|x| *x == Some(true)), "{v:?}");
        // 10 deg: the first overload peak the larger, and the interval shrinking.
        let mut s = as_the_study();
        s[2] = slope(
            10.0,
            &[(0.06, 10.5), (0.07, 8.5)],
            &[(0.06, 38.0), (0.09, -45.0)],
        );
        let v = verdicts(&findings(&s));
        assert_eq!(v[3], Some(false), "second larger");
        assert_eq!(v[4], Some(false), "interval grows");
        assert_eq!(v[5], Some(false), "second grows");
        assert_eq!(v[2], Some(true), "still two peaks");
        // Flat ground turning as fast as a slope; one slope with a single angular peak.
        let mut s = as_the_study();
        s[0] = slope(0.0, &[(0.07, 20.0)], &[(0.07, 20.0)]);
        s[3] = slope(15.0, &[(0.06, 7.0), (0.10, 11.0)], &[(0.06, 35.0)]);
        let v = verdicts(&findings(&s));
        assert_eq!(v[6], Some(false), "about zero");
        assert_eq!(v[7], Some(false), "two angular peaks");
        assert_eq!(v[8], Some(false), "second angular grows: 15 deg lacks it");
    }

    #[test]
    fn a_set_without_flat_ground_or_slopes_cannot_tell() {
        let s = as_the_study();
        let v = verdicts(&findings(&s[1..]));
        assert_eq!(v[0], None);
        assert_eq!(v[1], None);
        assert_eq!(v[6], None);
        assert_eq!(v[2], Some(true));
        let v = verdicts(&findings(&s[..1]));
        assert_eq!(v[0], Some(true));
        assert!(v[1..].iter().all(|x| x.is_none()), "{v:?}");
    }
}
