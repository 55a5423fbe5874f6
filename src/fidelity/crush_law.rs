//! Honeycomb crush law per unit area: elastic rise, collapse peak, plateau, densification;
//! the crush is permanent and the law is strain-rate independent.
//!
//! # The law
//! Stress (Pa, compressive positive) against nominal strain `e` (crush over core height),
//! with the permanent crush strain `c` as the only state (elastic-plastic with a yield
//! envelope `sigma_y(c)`):
//!
//! - elastic: `sigma = E (e - c)`, at most `sigma_y(c)`; no tension (the buffer is not
//!   glued to what it lands on: below `e = c` it carries nothing).
//! - yield envelope, piecewise linear in the crush: `peak` at `c = 0`, falling to `plateau`
//!   at `c = softening` (the first fold's collapse), flat to `densification`, then rising
//!   with `densification_modulus` (the crushed folds lock up).
//! - unloading and reloading run elastically along `E` from the current crush: only the
//!   elastic part `sigma^2 / 2E` comes back; the crush work `integral sigma_y dc` is kept.
//!
//! The envelope must soften more gently than the elastic slope (`(peak - plateau) /
//! softening < E`), so that every strain gives one stress: [`CrushLaw::new`] checks it.

use serde::{Deserialize, Serialize};

use crate::engine::EngineError;
use crate::scene::compress::{analyse, CurvePoint};

/// A calibrated crush law (per unit area and per unit height of core).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CrushLaw {
    /// Elastic modulus of the initial rise and of unloading, Pa.
    pub modulus: f64,
    /// Collapse (peak) stress, Pa: the yield stress of an uncrushed core.
    pub peak: f64,
    /// Plateau (mean crush) stress, Pa.
    pub plateau: f64,
    /// Crush strain over which the yield stress falls from the peak to the plateau.
    pub softening: f64,
    /// Crush strain at which densification starts.
    pub densification: f64,
    /// Slope of the yield stress beyond densification, Pa.
    pub densification_modulus: f64,
}

/// The state of a crush law: the permanent crush strain.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CrushState {
    /// Permanent crush strain (never decreases).
    pub crush: f64,
}

impl CrushLaw {
    /// A law from its parameters, checked (names the bad one).
    pub fn new(
        modulus: f64,
        peak: f64,
        plateau: f64,
        softening: f64,
        densification: f64,
        densification_modulus: f64,
    ) -> Result<Self, EngineError> {
        let law = Self {
            modulus,
            peak,
            plateau,
            softening,
            densification,
            densification_modulus,
        };
        law.validate()?;
        Ok(law)
    }

    /// Checks the parameters, naming the one that is wrong.
    pub fn validate(&self) -> Result<(), EngineError> {
        let bad = |m: String| Err(EngineError::InvalidParameter(format!("crush law: {m}")));
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.modulus) {
            return bad(format!("modulus must be positive, got {} Pa", self.modulus));
        }
        if !pos(self.plateau) {
            return bad(format!("plateau must be positive, got {} Pa", self.plateau));
        }
        if !(self.peak.is_finite() && self.peak >= self.plateau) {
            return bad(format!(
                "peak must be at least the plateau ({} Pa), got {} Pa",
                self.plateau, self.peak
            ));
        }
        if !pos(self.softening) {
            return bad(format!(
                "softening must be positive, got {}",
                self.softening
            ));
        }
        if (self.peak - self.plateau) / self.softening >= self.modulus {
            return bad(format!(
                "softening {} is too abrupt: (peak - plateau) / softening must stay below the modulus {} Pa",
                self.softening, self.modulus
            ));
        }
        if !(self.densification.is_finite()
            && self.densification > self.softening
            && self.densification < 1.0)
        {
            return bad(format!(
                "densification must lie in (softening {}, 1), got {}",
                self.softening, self.densification
            ));
        }
        if !(self.densification_modulus.is_finite() && self.densification_modulus >= 0.0) {
            return bad(format!(
                "densification modulus must be >= 0, got {} Pa",
                self.densification_modulus
            ));
        }
        Ok(())
    }

    /// The yield stress of a core crushed to `c`, Pa.
    pub fn yield_stress(&self, c: f64) -> f64 {
        let c = c.max(0.0);
        if c < self.softening {
            self.peak + (self.plateau - self.peak) * c / self.softening
        } else if c < self.densification {
            self.plateau
        } else {
            self.plateau + self.densification_modulus * (c - self.densification)
        }
    }

    /// Crush work per unit volume of core crushed from 0 to `c`, J/m3: the integral of the
    /// yield stress, in closed form.
    pub fn crush_work(&self, c: f64) -> f64 {
        let c = c.max(0.0);
        let cs = c.min(self.softening);
        // Trapezoid of the linear softening branch, exact.
        let mut w = 0.5 * (self.peak + self.yield_stress(cs)) * cs;
        if c > self.softening {
            w += self.plateau * (c.min(self.densification) - self.softening);
        }
        if c > self.densification {
            let x = c - self.densification;
            w += self.plateau * x + 0.5 * self.densification_modulus * x * x;
        }
        w
    }

    /// Stress at total strain `e` from `state`, Pa, and the state after it (the crush grows
    /// when the envelope is reached, never shrinks). Exact for any strain increment: the
    /// return to the piecewise linear envelope is solved in closed form.
    pub fn stress(&self, e: f64, state: CrushState) -> (f64, CrushState) {
        let c0 = state.crush;
        let trial = self.modulus * (e - c0);
        if trial <= 0.0 {
            return (0.0, state);
        }
        if trial <= self.yield_stress(c0) {
            return (trial, state);
        }
        // Find c >= c0 with E (e - c) = sigma_y(c): h(c) = E (e - c) - sigma_y(c) falls
        // strictly (the softening is gentler than E), so the root is unique; it lies on the
        // first branch whose end has h <= 0.
        let e_mod = self.modulus;
        let branches = [
            (
                0.0,
                self.softening,
                self.peak,
                -(self.peak - self.plateau) / self.softening,
            ),
            (self.softening, self.densification, self.plateau, 0.0),
            (
                self.densification,
                f64::INFINITY,
                self.plateau,
                self.densification_modulus,
            ),
        ];
        for (a, b, ya, m) in branches {
            if b <= c0 {
                continue;
            }
            let h_end = if b.is_finite() {
                e_mod * (e - b) - self.yield_stress(b)
            } else {
                f64::NEG_INFINITY
            };
            if h_end <= 0.0 {
                // E (e - c) = ya + m (c - a)  =>  c = (E e - ya + m a) / (E + m).
                let c = ((e_mod * e - ya + m * a) / (e_mod + m)).clamp(c0.max(a), b);
                let s = self.yield_stress(c);
                return (s, CrushState { crush: c });
            }
        }
        unreachable!("the last branch is unbounded")
    }

    /// Energy per unit volume stored or absorbed at stress `sigma` with crush `state`,
    /// J/m3: crush work plus the elastic energy `sigma^2 / 2E` (what an unloading returns).
    pub fn energy(&self, sigma: f64, state: CrushState) -> f64 {
        self.crush_work(state.crush) + 0.5 * sigma * sigma / self.modulus
    }

    /// Fits a law to a compression curve whose strains are taken against `gauge` (m): the
    /// displacement over the gauge, so a caller states what the strain is of.
    ///
    /// - peak and plateau: [`analyse`]'s (the plateau is its mean stress between the peak
    ///   and the densification onset, the figure the calibration targets).
    /// - densification: [`analyse`]'s onset by the energy-efficiency criterion (largest
    ///   `integral sigma de / sigma` after the peak; if not reached, the last strain), less
    ///   the elastic strain `plateau / E` (the law's onset is a crush).
    /// - modulus: least-squares slope (through the origin's shift: a free intercept) of the
    ///   rise between 20% and 80% of the peak, before it (the start-up wave of a DEM run
    ///   sits below 20%); the secant to the peak where fewer than 3 samples lie there.
    /// - softening: the crush strain from the peak to the first sample after it at or
    ///   below the plateau, `delta e + (peak - plateau) / E`, at least twice the elastic
    ///   limit `(peak - plateau) / E` so the law stays single-valued.
    /// - densification modulus: from the least-squares slope `m` past the onset where the
    ///   stress rises there (3 samples or more), `m E / (E - m)` (the curve shows the
    ///   envelope in series with the elastic slope); else the elastic modulus (a lock-up as
    ///   stiff as the undamaged core).
    pub fn fit(curve: &[CurvePoint], gauge: f64) -> Result<Self, EngineError> {
        if !(gauge.is_finite() && gauge > 0.0) {
            return Err(EngineError::InvalidParameter(format!(
                "crush fit: gauge must be positive, got {gauge} m"
            )));
        }
        if curve.len() < 10 {
            return Err(EngineError::InvalidParameter(format!(
                "crush fit: a curve of {} samples is too short (10 or more)",
                curve.len()
            )));
        }
        let pts: Vec<CurvePoint> = curve
            .iter()
            .map(|p| CurvePoint {
                strain: p.displacement / gauge,
                ..*p
            })
            .collect();
        let s = analyse(&pts);
        let plateau = s.plateau_stress_pa.ok_or_else(|| {
            EngineError::InvalidParameter(
                "crush fit: the curve has no plateau (the densification onset is at the peak)"
                    .into(),
            )
        })?;
        let peak = s.peak_stress_pa;
        let ip = pts
            .iter()
            .position(|p| p.strain >= s.peak_strain)
            .unwrap_or(0);
        let rise: Vec<(f64, f64)> = pts[..=ip]
            .iter()
            .filter(|p| p.stress >= 0.2 * peak && p.stress <= 0.8 * peak)
            .map(|p| (p.strain, p.stress))
            .collect();
        let modulus = if rise.len() >= 3 {
            slope(&rise)
        } else {
            peak / s.peak_strain.max(f64::MIN_POSITIVE)
        };
        let elastic_drop = (peak - plateau) / modulus;
        let e_soft = pts[ip..]
            .iter()
            .find(|p| p.stress <= plateau)
            .map(|p| p.strain - s.peak_strain)
            .unwrap_or(0.0);
        let softening = (e_soft + elastic_drop).max(2.0 * elastic_drop).max(1e-6);
        // The onset is a total strain; the law's is a crush, less the elastic plateau/E.
        let densification = (s.densification_strain - plateau / modulus).max(1.01 * softening);
        let tail: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.strain > densification)
            .map(|p| (p.strain, p.stress))
            .collect();
        // The curve's slope there is the envelope's in series with the elastic one,
        // m = E_D E / (E_D + E): invert it.
        let densification_modulus = match (tail.len() >= 3).then(|| slope(&tail)) {
            Some(m) if m > 0.0 && m < 0.99 * modulus => m * modulus / (modulus - m),
            _ => modulus,
        };
        Self::new(
            modulus,
            peak,
            plateau,
            softening,
            densification,
            densification_modulus,
        )
    }

    /// The law's curve for a monotone compression to `max_strain` in `n` steps, as a
    /// compression test would record it (force over `area` m2, gauge `gauge` m).
    pub fn curve(&self, max_strain: f64, n: usize, area: f64, gauge: f64) -> Vec<CurvePoint> {
        let mut st = CrushState::default();
        let mut out = Vec::with_capacity(n + 1);
        let mut energy = 0.0;
        let mut prev = 0.0;
        for k in 0..=n {
            let e = max_strain * k as f64 / n as f64;
            let (sigma, s2) = self.stress(e, st);
            st = s2;
            if k > 0 {
                energy += 0.5 * (sigma + prev) * area * gauge * max_strain / n as f64;
            }
            prev = sigma;
            out.push(CurvePoint {
                time: 0.0,
                displacement: e * gauge,
                force: sigma * area,
                stress: sigma,
                strain: e,
                energy,
                broken: 0,
            });
        }
        out
    }
}

/// Least-squares slope of y on x (free intercept).
fn slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

#[cfg(test)]
mod tests {
    use super::*;

    /// About the measured 3/16-.001 core (physics.md section 1), with a foil-like modulus.
    fn law() -> CrushLaw {
        CrushLaw::new(1.0e9, 2.19e6, 1.47e6, 0.01, 0.55, 2.0e8).unwrap()
    }

    /// Integral of the law's stress over a strain path (fine trapezoid), J/m3.
    fn path_work(l: &CrushLaw, path: &[f64]) -> (f64, CrushState, f64) {
        let mut st = CrushState::default();
        let (mut w, mut s_prev) = (0.0, 0.0);
        let mut e_prev = path[0];
        for &e in path {
            let (s, st2) = l.stress(e, st);
            st = st2;
            w += 0.5 * (s + s_prev) * (e - e_prev);
            s_prev = s;
            e_prev = e;
        }
        (w, st, s_prev)
    }

    fn ramp(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
    }

    /// Closed form: a monotone crush to e = 0.4 absorbs the softening trapezoid
    /// (peak + plateau)/2 * softening plus plateau * (0.4 - softening), plus the elastic
    /// energy plateau^2 / 2E still stored. Against the law's own stress integrated along
    /// the path in 4e5 steps: the trapezoid's error is O(de) at the kinks, 1e-6 relative.
    #[test]
    fn energy_of_a_monotone_crush_is_the_closed_form() {
        let l = law();
        let e = 0.4;
        let (w, st, s) = path_work(&l, &ramp(0.0, e, 400_000));
        let c = e - l.plateau / l.modulus;
        let want = 0.5 * (l.peak + l.plateau) * l.softening
            + l.plateau * (c - l.softening)
            + 0.5 * l.plateau * l.plateau / l.modulus;
        assert!((st.crush - c).abs() < 1e-12, "crush {} vs {c}", st.crush);
        assert!((s - l.plateau).abs() < 1e-6 * l.plateau);
        assert!((w - want).abs() < 1e-6 * want, "{w} vs {want}");
        assert!((l.energy(s, st) - want).abs() < 1e-9 * want);
    }

    /// Unloading from a crush returns only sigma^2 / 2E; the crush stays, and reloading
    /// runs elastically to the yield stress of that crush (the plateau), not the peak.
    #[test]
    fn unloading_returns_only_the_elastic_energy() {
        let l = law();
        let (w_in, st, s1) = path_work(&l, &ramp(0.0, 0.3, 300_000));
        let mut path = ramp(0.3, 0.0, 300_000);
        path.insert(0, 0.3);
        let mut st2 = st;
        let mut w_out = 0.0;
        let mut s_prev = s1;
        for win in path.windows(2) {
            let (s, n) = l.stress(win[1], st2);
            st2 = n;
            w_out += 0.5 * (s + s_prev) * (win[1] - win[0]);
            s_prev = s;
        }
        let elastic = 0.5 * s1 * s1 / l.modulus;
        assert_eq!(st2.crush, st.crush, "crush must be permanent");
        assert!(
            (-w_out - elastic).abs() < 1e-6 * elastic,
            "{w_out} vs {elastic}"
        );
        assert!(((w_in + w_out) - l.crush_work(st.crush)).abs() < 1e-6 * w_in);
        // Reload: elastic up to the plateau at e = crush + plateau / E.
        let e_re = st.crush + 0.5 * l.plateau / l.modulus;
        assert!((l.stress(e_re, st).0 - 0.5 * l.plateau).abs() < 1e-6 * l.plateau);
        let (s_re, _) = l.stress(st.crush + 2.0 * l.plateau / l.modulus, st);
        assert!((s_re - l.plateau).abs() < 1e-9 * l.plateau, "{s_re}");
        // No tension once the crushed core is left.
        assert_eq!(l.stress(st.crush - 0.01, st).0, 0.0);
    }

    /// Rate independence: the stress depends on the strain path, not how fast it is run;
    /// one big step lands on the same state as many small ones (the return is exact).
    #[test]
    fn one_big_step_equals_many_small_ones() {
        let l = law();
        for e in [0.001, 0.005, 0.2, 0.6] {
            let (s1, st1) = l.stress(e, CrushState::default());
            let (_, st2, s2) = path_work(&l, &ramp(0.0, e, 1000));
            assert!((s1 - s2).abs() < 1e-9 * l.peak, "{e}: {s1} vs {s2}");
            assert!((st1.crush - st2.crush).abs() < 1e-12);
        }
    }

    /// The fit of the law's own curve recovers its parameters: the modulus and the
    /// densification modulus to 1e-3 (least squares on exact lines), the peak within the
    /// stress change of one sample (E de: the peak falls between samples), densification
    /// within 5 sample spacings (analyse smooths over 5); the plateau within the bias of
    /// analyse's mean over the softening branch, (peak - plateau) softening / (2 (e_D -
    /// e_peak)) (0.5% here), which also ends the softening early by bias / slope (1% of
    /// it): softening within 2%.
    #[test]
    fn fit_recovers_the_parameters_of_a_synthetic_curve() {
        let l = law();
        let (area, gauge) = (4e-4, 0.01);
        let n = 40_000;
        let curve = l.curve(0.7, n, area, gauge);
        let f = CrushLaw::fit(&curve, gauge).unwrap();
        println!("{f:?}");
        let de = 0.7 / n as f64;
        assert!((f.modulus / l.modulus - 1.0).abs() < 1e-6, "{}", f.modulus);
        assert!((f.peak - l.peak).abs() <= l.modulus * de, "{}", f.peak);
        let bias = (l.peak - l.plateau) * l.softening / (2.0 * (l.densification - 0.0022));
        assert!(
            (f.plateau - l.plateau).abs() < bias + 1e-3 * l.plateau,
            "{}",
            f.plateau
        );
        assert!((f.densification - l.densification).abs() < 5.0 * de);
        assert!(
            (f.softening / l.softening - 1.0).abs() < 0.02,
            "{}",
            f.softening
        );
        assert!((f.densification_modulus / l.densification_modulus - 1.0).abs() < 1e-3);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = |r: Result<CrushLaw, EngineError>| r.unwrap_err().to_string();
        assert!(e(CrushLaw::new(-1.0, 2e6, 1e6, 0.01, 0.5, 1e8)).contains("modulus"));
        assert!(e(CrushLaw::new(1e9, 0.5e6, 1e6, 0.01, 0.5, 1e8)).contains("peak"));
        assert!(e(CrushLaw::new(1e9, 2e6, 1e6, 1e-5, 0.5, 1e8)).contains("abrupt"));
        assert!(e(CrushLaw::new(1e9, 2e6, 1e6, 0.01, 1.5, 1e8)).contains("densification"));
        assert!(CrushLaw::fit(&[], 0.01)
            .unwrap_err()
            .to_string()
            .contains("short"));
    }
}
