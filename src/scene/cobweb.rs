//! The cobweb ("spider web") buffer: a die in the shape of a web stamps a hexagonal
//! honeycomb panel, and the stamped layer is stacked to the buffer's height and bonded.
//!
//! This follows the study's recipe (its section 2.2.2): a die of complementary shape removes
//! the part of a square single-layer panel outside the web, the layer's particle positions
//! are kept, stacked up the height and bonded. Here the die is a plan-view shape; the
//! honeycomb builder keeps exactly the wall segments whose two ends lie inside it (so no
//! wall is cut mid-segment) and the largest connected piece, then stacks and bonds the layers
//! as it does for a block ([`super::honeycomb::build`]).
//!
//! # The web
//! `spokes` radial strands from the centre to `outer_radius`, `rings` polygonal rings
//! (chords between neighbouring spokes, as a spider's capture spiral runs) at radii
//! `k R / rings` for k = 1..rings, the outermost inset so that the strand ends at R, and a
//! hub of one strand width around the centre. Every strand is `strand_width` wide. A strand
//! narrower than 1.5 cells would hold no whole cell and is refused.
//!
//! # An outline from a file
//! Any other shape: a closed polygon, one vertex `x y` (metres) per line, `#` comments,
//! at least three vertices; the inside is the even-odd interior.

use std::f64::consts::TAU;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::core::Core;
use crate::engine::EngineError;

/// A spider-web die: spokes, polygonal rings, a hub.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WebDie {
    /// Outer radius of the web, m.
    pub outer_radius: f64,
    /// Radial strands.
    pub spokes: usize,
    /// Concentric rings (the outermost at the outer radius).
    pub rings: usize,
    /// Width of every strand, m.
    pub strand_width: f64,
}

/// The shape that stamps the panel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Die {
    /// A spider web.
    Web(WebDie),
    /// A closed polygon (plan vertices, m).
    Outline(Vec<[f64; 2]>),
}

fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let f = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - f * d[0]).hypot(p[1] - a[1] - f * d[1])
}

impl WebDie {
    /// The web the cobweb-lander scene stamps: 8 spokes, 3 rings.
    pub fn lander(outer_radius: f64, strand_width: f64) -> Self {
        Self {
            outer_radius,
            spokes: 8,
            rings: 3,
            strand_width,
        }
    }

    fn spoke_end(&self, k: usize, radius: f64) -> [f64; 2] {
        let phi = k as f64 * TAU / self.spokes as f64;
        [radius * phi.cos(), radius * phi.sin()]
    }

    /// Radius of ring `k` (1-based) at the spokes, m: the strand's centre line.
    pub fn ring_radius(&self, k: usize) -> f64 {
        if k == self.rings {
            // Inset by half a strand so the outer ring's corners end at R.
            self.outer_radius - 0.5 * self.strand_width
        } else {
            self.outer_radius * k as f64 / self.rings as f64
        }
    }

    /// The strands' centre lines as segments, spokes first, then each ring's chords, in
    /// the order [`WebDie::contains`] tests them.
    fn strands(&self) -> Vec<([f64; 2], [f64; 2])> {
        let o = [0.0, 0.0];
        let spokes = (0..self.spokes).map(|k| (o, self.spoke_end(k, self.outer_radius)));
        let rings = (1..=self.rings).flat_map(|ring| {
            let rr = self.ring_radius(ring);
            (0..self.spokes).map(move |k| (self.spoke_end(k, rr), self.spoke_end(k + 1, rr)))
        });
        spokes.chain(rings).collect()
    }

    fn contains(&self, p: [f64; 2]) -> bool {
        self.contains_with(&self.strands(), p)
    }

    /// [`WebDie::contains`] against strands made once by [`WebDie::strands`]: a test over
    /// many points (the plan's area) would otherwise spend its time in their sines.
    fn contains_with(&self, strands: &[([f64; 2], [f64; 2])], p: [f64; 2]) -> bool {
        let half = 0.5 * self.strand_width;
        let rho = p[0].hypot(p[1]);
        if rho > self.outer_radius {
            return false;
        }
        if rho <= self.strand_width {
            return true;
        }
        strands
            .iter()
            .any(|&(a, b)| dist_to_segment(p, a, b) <= half)
    }

    fn validate(&self, core: &Core) -> Result<(), EngineError> {
        let bad = |m: String| Err(EngineError::InvalidParameter(m));
        if !(self.outer_radius.is_finite() && self.outer_radius > 0.0) {
            return bad(format!(
                "cobweb outer radius must be positive and finite, got {} m",
                self.outer_radius
            ));
        }
        if !(3..=64).contains(&self.spokes) {
            return bad(format!(
                "cobweb spokes must lie in [3, 64], got {}",
                self.spokes
            ));
        }
        if !(1..=32).contains(&self.rings) {
            return bad(format!(
                "cobweb rings must lie in [1, 32], got {}",
                self.rings
            ));
        }
        let w = self.strand_width;
        if !(w.is_finite() && w >= 1.5 * core.cell) {
            return bad(format!(
                "cobweb strand width {w} m holds no whole cell of a {} core: it must be at least 1.5 cells ({} m)",
                core.name(),
                1.5 * core.cell
            ));
        }
        if w * self.rings as f64 >= self.outer_radius {
            return bad(format!(
                "cobweb: {} rings of {w} m strands do not fit in a radius of {} m",
                self.rings, self.outer_radius
            ));
        }
        Ok(())
    }
}

impl Die {
    /// Reads an outline file: `x y` per line (m), `#` comments, at least three vertices.
    pub fn outline_from_file(path: &Path) -> Result<Self, EngineError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            EngineError::InvalidParameter(format!("die outline {}: {e}", path.display()))
        })?;
        Self::outline_from_text(&text).map_err(|e| {
            EngineError::InvalidParameter(format!("die outline {}: {e}", path.display()))
        })
    }

    /// Parses an outline (see [`Die::outline_from_file`]).
    pub fn outline_from_text(text: &str) -> Result<Self, String> {
        let mut pts = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let nums: Vec<&str> = line
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|s| !s.is_empty())
                .collect();
            if nums.len() != 2 {
                return Err(format!(
                    "line {}: expected two numbers `x y`, got '{line}'",
                    n + 1
                ));
            }
            let mut v = [0.0; 2];
            for (k, s) in nums.iter().enumerate() {
                v[k] = s
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("line {}: '{s}' is not a finite number", n + 1))?;
            }
            pts.push(v);
        }
        if pts.len() < 3 {
            return Err(format!("needs at least 3 vertices, got {}", pts.len()));
        }
        let area = polygon_area(&pts);
        if area.abs() < 1e-12 {
            return Err("the polygon encloses no area".into());
        }
        Ok(Die::Outline(pts))
    }

    /// Whether a plan point lies inside the die's shape (the part of the panel kept).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match self {
            Die::Web(w) => w.contains(p),
            Die::Outline(poly) => {
                let mut inside = false;
                let n = poly.len();
                for k in 0..n {
                    let (a, b) = (poly[k], poly[(k + 1) % n]);
                    if (a[1] > p[1]) != (b[1] > p[1]) {
                        let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                        if p[0] < x {
                            inside = !inside;
                        }
                    }
                }
                inside
            }
        }
    }

    /// The square panel (side, m) the die stamps: it covers the whole shape, centred.
    pub fn panel(&self) -> f64 {
        match self {
            Die::Web(w) => 2.0 * w.outer_radius,
            Die::Outline(poly) => {
                2.0 * poly
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v[0].abs()).max(v[1].abs()))
            }
        }
    }

    /// Checks the die against the core it stamps.
    pub fn validate(&self, core: &Core) -> Result<(), EngineError> {
        match self {
            Die::Web(w) => w.validate(core),
            Die::Outline(poly) => {
                if poly.len() < 3 || poly.iter().any(|v| !(v[0].is_finite() && v[1].is_finite())) {
                    return Err(EngineError::InvalidParameter(
                        "die outline needs at least 3 finite vertices".into(),
                    ));
                }
                Ok(())
            }
        }
    }

    /// Plan area of the shape, m2, by a fine deterministic grid (for reports and tests).
    pub fn area(&self) -> f64 {
        let w = match self {
            Die::Outline(poly) => return polygon_area(poly).abs(),
            Die::Web(w) => w,
        };
        let side = self.panel();
        let n = 800;
        let h = side / n as f64;
        let strands = w.strands();
        let mut count = 0usize;
        for i in 0..n {
            for j in 0..n {
                let p = [
                    -0.5 * side + (i as f64 + 0.5) * h,
                    -0.5 * side + (j as f64 + 0.5) * h,
                ];
                count += w.contains_with(&strands, p) as usize;
            }
        }
        count as f64 * h * h
    }
}

fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn web() -> Die {
        Die::Web(WebDie::lander(0.1, 0.015))
    }

    #[test]
    fn web_holds_its_strands_and_not_the_gaps() {
        let d = web();
        assert!(d.contains([0.0, 0.0]), "hub");
        assert!(d.contains([0.07, 0.0]), "on a spoke");
        assert!(d.contains([0.0995, 0.0]), "spoke tip inside R");
        assert!(!d.contains([0.1005, 0.0]), "outside R");
        // Between two spokes (22.5 deg) at a radius between rings 1 (0.033) and 2 (0.067):
        let phi = 22.5f64.to_radians();
        assert!(!d.contains([0.05 * phi.cos(), 0.05 * phi.sin()]), "gap");
        // On ring 2's chord midpoint: radius 0.0667 cos(22.5 deg).
        let rho = 0.1 * 2.0 / 3.0 * (std::f64::consts::PI / 8.0).cos();
        assert!(d.contains([rho * phi.cos(), rho * phi.sin()]), "ring chord");
    }

    #[test]
    fn web_area_is_near_the_strand_length_times_width() {
        let w = WebDie::lander(0.1, 0.015);
        let d = Die::Web(w.clone());
        // Strand centre lines: spokes 8 R, rings 2 n r sin(pi/n) each; overlaps at the
        // crossings make the true area smaller by roughly one w^2 per crossing.
        let n = 8.0;
        let rings: f64 = (1..=3)
            .map(|k| 2.0 * n * w.ring_radius(k) * (std::f64::consts::PI / n).sin())
            .sum();
        let length = 8.0 * 0.1 + rings;
        let crossings = 8.0 * 3.0;
        let estimate = length * 0.015 - crossings * 0.015 * 0.015;
        let a = d.area();
        assert!(
            (a - estimate).abs() < 0.12 * estimate,
            "area {a} vs strand estimate {estimate}"
        );
        assert!(a < std::f64::consts::PI * 0.01, "a web is not a disk");
    }

    #[test]
    fn outline_file_parses_and_refuses_garbage() {
        let d = Die::outline_from_text("# square\n-1 -1\n1 -1\n1 1\n-1,1\n").unwrap();
        assert!(d.contains([0.5, 0.5]));
        assert!(!d.contains([1.5, 0.0]));
        assert!((d.area() - 4.0).abs() < 1e-12);
        assert_eq!(d.panel(), 2.0);
        let e = Die::outline_from_text("0 0\n1 x\n1 1\n").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        assert!(Die::outline_from_text("0 0\n1 1\n").is_err());
        assert!(Die::outline_from_text("0 0\n1 1\n2 2\n")
            .unwrap_err()
            .contains("area"));
    }

    #[test]
    fn strands_narrower_than_a_cell_are_refused() {
        let core = Core::from_mm(9.525, 0.0508).unwrap();
        let d = Die::Web(WebDie::lander(0.1, 0.005));
        let e = d.validate(&core).unwrap_err().to_string();
        assert!(e.contains("strand width"), "{e}");
        assert!(Die::Web(WebDie::lander(0.1, 0.015)).validate(&core).is_ok());
    }
}
