//! Small `[f64; 3]` helpers for the hot loops, where nalgebra's generality costs more than it gives.

/// A 3-vector as plain data, the layout the particle arrays use.
pub type V3 = [f64; 3];

/// a + b
#[inline(always)]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// a - b
#[inline(always)]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// a s
#[inline(always)]
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// a . b
#[inline(always)]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// a x b
#[inline(always)]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// |a|^2
#[inline(always)]
pub fn norm2(a: V3) -> f64 {
    dot(a, a)
}
/// |a|
#[inline(always)]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
/// a += b
#[inline(always)]
pub fn add_assign(a: &mut V3, b: V3) {
    a[0] += b[0];
    a[1] += b[1];
    a[2] += b[2];
}
/// a -= b
#[inline(always)]
pub fn sub_assign(a: &mut V3, b: V3) {
    a[0] -= b[0];
    a[1] -= b[1];
    a[2] -= b[2];
}
/// Removes the component along the unit vector `n` and restores the original length,
/// the usual way to carry a tangential history into a rotated contact plane.
#[inline(always)]
pub fn project_keep_length(a: V3, n: V3) -> V3 {
    let old = norm2(a);
    if old == 0.0 {
        return a;
    }
    let p = sub(a, scale(n, dot(a, n)));
    let new = norm2(p);
    if new > 0.0 {
        scale(p, (old / new).sqrt())
    } else {
        [0.0; 3]
    }
}
/// Rotates `a` about the unit axis `n` by `angle` radians (Rodrigues).
#[inline(always)]
pub fn rotate_about(a: V3, n: V3, angle: f64) -> V3 {
    if angle == 0.0 {
        return a;
    }
    rotate_about_sin_cos(a, n, sin_cos(angle))
}
/// Sine and cosine of `x`. The angles a DEM step turns by are tiny (a micro-radian), where
/// libm's `sin_cos` is a tenth of a bond's cost: below 1e-2 rad their Taylor series, cut
/// where the next term is under 1e-20 of the first, are within 2 ulp of libm's values.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < 1e-2 {
        let x2 = x * x;
        let s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0)));
        let c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
        (s, c)
    } else {
        x.sin_cos()
    }
}
/// [`rotate_about`] by the angle whose sine and cosine are given (nonzero angle), for
/// several vectors turned by one angle: the sine and cosine are the costly part.
#[inline(always)]
pub fn rotate_about_sin_cos(a: V3, n: V3, (s, c): (f64, f64)) -> V3 {
    let k = cross(n, a);
    let d = dot(n, a) * (1.0 - c);
    [
        a[0] * c + k[0] * s + n[0] * d,
        a[1] * c + k[1] * s + n[1] * d,
        a[2] * c + k[2] * s + n[2] * d,
    ]
}
/// True when every component is finite.
#[inline(always)]
pub fn finite(a: V3) -> bool {
    a[0].is_finite() && a[1].is_finite() && a[2].is_finite()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series against libm over the range it is used in, from 1e-12 rad (a grain at
    /// rest) to its edge at 1e-2: within 2 ulp, the rounding of the series' few operations
    /// (the truncation is 1e-20 of the value, far below an ulp).
    #[test]
    fn small_angle_sin_cos_matches_libm() {
        let mut x: f64 = 1e-12;
        while x < 1e-2 {
            for x in [x, -x] {
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                assert!(
                    (s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs(),
                    "sin({x}): {s} vs {s0}"
                );
                assert!(
                    (c - c0).abs() <= 2.0 * f64::EPSILON,
                    "cos({x}): {c} vs {c0}"
                );
            }
            x *= 1.013;
        }
        assert_eq!(sin_cos(0.5), 0.5f64.sin_cos());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
