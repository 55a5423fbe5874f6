//! Random sequential packing: spheres dropped at random into a box, none overlapping.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};

use crate::engine::vec3::{norm2, sub, V3};
use crate::engine::EngineError;

/// Places up to `n` non-overlapping spheres of radius `r` at random inside the box
/// [lo, hi] (whole spheres inside), trying `max_attempts` times per sphere, seeded.
/// Returns the centres; fewer than `n` when the box is too full, which the caller reports.
pub fn random_pack(
    n: usize,
    r: f64,
    lo: V3,
    hi: V3,
    seed: u64,
    max_attempts: usize,
) -> Result<Vec<V3>, EngineError> {
    if !(r.is_finite() && r > 0.0) {
        return Err(EngineError::InvalidParameter(format!(
            "pack radius must be positive, got {r}"
        )));
    }
    for k in 0..3 {
        if hi[k] - lo[k] <= 2.0 * r || !(hi[k] - lo[k]).is_finite() {
            return Err(EngineError::InvalidParameter(format!(
                "pack region is narrower than a particle along axis {k}"
            )));
        }
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let cell = 2.0 * r;
    let key = |p: V3| {
        [
            ((p[0] - lo[0]) / cell).floor() as i64,
            ((p[1] - lo[1]) / cell).floor() as i64,
            ((p[2] - lo[2]) / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut out: Vec<V3> = Vec::with_capacity(n);
    'place: for _ in 0..n {
        for _ in 0..max_attempts {
            let p = [
                rng.gen_range(lo[0] + r..hi[0] - r),
                rng.gen_range(lo[1] + r..hi[1] - r),
                rng.gen_range(lo[2] + r..hi[2] - r),
            ];
            let c = key(p);
            let mut free = true;
            'check: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                            if list.iter().any(|&q| norm2(sub(out[q], p)) < 4.0 * r * r) {
                                free = false;
                                break 'check;
                            }
                        }
                    }
                }
            }
            if free {
                grid.entry(c).or_default().push(out.len());
                out.push(p);
                continue 'place;
            }
        }
        break;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_overlaps_and_reproducible() {
        let a = random_pack(300, 0.01, [0.0; 3], [0.2, 0.2, 0.2], 5, 1000).unwrap();
        let b = random_pack(300, 0.01, [0.0; 3], [0.2, 0.2, 0.2], 5, 1000).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 300);
        for i in 0..a.len() {
            for j in i + 1..a.len() {
                assert!(norm2(sub(a[i], a[j])) >= 4e-4 * 0.999999);
            }
        }
    }

    #[test]
    fn impossible_region_is_refused() {
        assert!(random_pack(1, 0.1, [0.0; 3], [0.1, 1.0, 1.0], 1, 10).is_err());
    }
}
