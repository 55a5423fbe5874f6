//! The contact patch of a tilted disk pressed into a plane: a circular segment, in closed
//! form.
//!
//! The disk (radius R) makes the angle theta with the plane; its lowest point is at depth
//! z. Along `u`, the disk's in-plane coordinate from its centre towards the lowest point,
//! the depth is `delta(u) = z - sin(theta) (R - u)`: the patch is the segment `u > u0 =
//! R - z / sin(theta)` (the whole disk once `u0 <= -R`). With `u = R cos(phi)` the segment
//! is `phi < phi0 = acos(u0 / R)` and its area and moments are
//! `A = R^2 (phi0 - sin phi0 cos phi0)`, `int u dA = (2/3) R^3 sin^3 phi0`,
//! `int u^2 dA = R^4 (phi0 / 4 - sin(4 phi0) / 16)`.

/// Area and moments of the part of a tilted disk below the plane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Patch {
    /// Area, m2.
    pub area: f64,
    /// First moment along u, m3.
    pub mu: f64,
    /// Second moment along u, m4.
    pub muu: f64,
    /// Integral of the depth over the patch, m3.
    pub depth: f64,
    /// Integral of u times the depth, m4.
    pub u_depth: f64,
    /// Integral of the depth squared, m4.
    pub depth2: f64,
    /// Integral of u times the depth squared, m5 (the quadratic law's centre of pressure).
    pub u_depth2: f64,
}

impl Patch {
    /// The patch of a disk of radius `r` tilted by the angle whose sine is `sin_tilt`, its
    /// lowest point at depth `z` (m); empty for `z <= 0`.
    pub fn new(r: f64, sin_tilt: f64, z: f64) -> Self {
        if z <= 0.0 {
            return Self::default();
        }
        let s = sin_tilt.clamp(0.0, 1.0);
        let phi0 = if s * 2.0 * r <= z {
            std::f64::consts::PI
        } else {
            ((r - z / s) / r).clamp(-1.0, 1.0).acos()
        };
        let (sn, cs) = phi0.sin_cos();
        let area = r * r * (phi0 - sn * cs);
        let mu = 2.0 / 3.0 * r.powi(3) * sn.powi(3);
        let muu = r.powi(4) * (phi0 / 4.0 - (4.0 * phi0).sin() / 16.0);
        // int u^3 dA = 2 R^5 int_0^phi0 cos^3 sin^2 dphi = 2 R^5 (sin^3/3 - sin^5/5).
        let muuu = 2.0 * r.powi(5) * (sn.powi(3) / 3.0 - sn.powi(5) / 5.0);
        // delta = a + s u with a = z - s R.
        let a = z - s * r;
        Self {
            area,
            mu,
            muu,
            depth: a * area + s * mu,
            u_depth: a * mu + s * muu,
            depth2: a * a * area + 2.0 * a * s * mu + s * s * muu,
            u_depth2: a * a * mu + 2.0 * a * s * muu + s * s * muuu,
        }
    }

    /// Depth of the centroid, m (0 for an empty patch).
    pub fn centroid_depth(&self) -> f64 {
        if self.area > 0.0 {
            self.depth / self.area
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a fine midpoint quadrature over the disk (2000 x 2000 cells: 1e-3 relative
    /// from the staircase edge), tilted and flat, shallow and deep.
    #[test]
    fn segment_moments_match_a_quadrature() {
        let r = 0.1;
        for (s, z) in [
            (0.2, 0.005),
            (0.2, 0.03),
            (0.05, 0.02),
            (0.0, 0.01),
            (0.5, 0.099),
        ] {
            let p = Patch::new(r, s, z);
            let n = 2000;
            let h = 2.0 * r / n as f64;
            let (mut a, mut m, mut d, mut d2, mut ud2) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let u = -r + (i as f64 + 0.5) * h;
                    let v = -r + (j as f64 + 0.5) * h;
                    let delta = z - s * (r - u);
                    if u * u + v * v <= r * r && delta > 0.0 {
                        a += h * h;
                        m += u * h * h;
                        d += delta * h * h;
                        d2 += delta * delta * h * h;
                        ud2 += u * delta * delta * h * h;
                    }
                }
            }
            let close = |x: f64, y: f64, scale: f64| (x - y).abs() < 2e-3 * scale;
            assert!(close(p.area, a, r * r), "{s} {z}: area {} vs {a}", p.area);
            assert!(close(p.mu, m, r.powi(3)), "{s} {z}: mu {} vs {m}", p.mu);
            assert!(close(p.depth, d, r * r * z), "{s} {z}: {} vs {d}", p.depth);
            assert!(close(p.depth2, d2, r * r * z * z), "{s} {z}");
            let ud2_scale = r.powi(3) * z * z;
            assert!(
                close(p.u_depth2, ud2, ud2_scale),
                "{s} {z}: {} vs {ud2}",
                p.u_depth2
            );
        }
        let full = Patch::new(r, 0.0, 0.01);
        assert!((full.area - std::f64::consts::PI * r * r).abs() < 1e-15);
        assert!((full.centroid_depth() - 0.01).abs() < 1e-15);
        assert_eq!(Patch::new(r, 0.3, -1e-3).area, 0.0);
    }
}
