//! The loose lattice of a stepwise-graded bed, before it is poured: the study's "axial and
//! radial stepwise magnification", grains finest under the impact point and growing zone by
//! zone with distance from the axis and depth below the surface.
//!
//! Zone `k` is the region `rho < rho_k` and `depth < depth_k` (nested: each zone's region
//! holds the finer zones' ones) less the finer zones' regions; the last zone has no bound.
//! Each zone's grains sit on their own jittered lattice (spacing 2.3 radii, packing 0.344),
//! placed coarsest first, a grain dropped where it would overlap a coarser one. The zones
//! are laid out in the poured column, stretched from the settled bed's depths by
//! [`pour_height`]`(depth) / depth`, so that after settling they lie where the spec says.

use rand::Rng;

use crate::engine::vec3::*;

/// One zone of a graded bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zone {
    /// Grain radius, m.
    pub radius: f64,
    /// Outer radial bound of the zone's region from the axis, m (infinite: none).
    pub rho: f64,
    /// Lower bound of the zone's region, as depth below the settled surface, m (infinite:
    /// none).
    pub depth: f64,
}

/// A raised middle part on top of the bed: the study's bed has one, "the middle protrusion
/// simulates the highland plain of the lunar surface". A disk of grains above the
/// surface, as graded as the surface under it; its rim slumps as the bed settles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Raised {
    /// Radius of the raised part, m.
    pub radius: f64,
    /// Settled height above the rest of the surface aimed at, m.
    pub height: f64,
}

/// Height of the loose lattice at the axis: [`pour_height`] and the raised part's height,
/// stretched by the same ratio.
pub fn poured_top(depth: f64, raised: Option<Raised>) -> f64 {
    let h = pour_height(depth);
    h + raised.map_or(0.0, |r| r.height * h / depth)
}

/// Lattice spacing over grain radius: loose enough to fall freely, dense enough to settle
/// in a fraction of a second.
const SPACING: f64 = 2.3;

/// Height of the loose lattice for a settled `depth` (m): the lattice packs 0.344 of its
/// volume, a settled bed about 0.6.
pub fn pour_height(depth: f64) -> f64 {
    depth * 0.6 / 0.344
}

/// Centres and radii of a graded bed's loose lattice in a container of radius `cont_r`
/// (m) settling to `depth` (m), with an optional raised middle part. `zones` runs finest
/// first; the last one's bounds are ignored (it fills the rest).
pub fn grains(
    zones: &[Zone],
    cont_r: f64,
    depth: f64,
    raised: Option<Raised>,
    rng: &mut impl Rng,
) -> Vec<(V3, f64)> {
    let h = pour_height(depth);
    let top = poured_top(depth, raised);
    let raised_r = raised.map_or(0.0, |r| r.radius);
    let stretch = h / depth;
    // Region k in the poured column, grown by `margin`: rho < rho_k + margin and
    // z > top_k - margin, where top_k is the poured height of the zone's lower bound.
    let inside = |k: usize, margin: f64, x: f64, y: f64, z: f64| {
        let zone = &zones[k];
        x.hypot(y) < zone.rho + margin && z > h - zone.depth * stretch - margin
    };
    let last = zones.len() - 1;
    let rmax = zones.iter().map(|z| z.radius).fold(0.0, f64::max);
    let cell = 2.0 * rmax;
    let key = |p: V3| {
        [
            (p[0] / cell).floor() as i64,
            (p[1] / cell).floor() as i64,
            (p[2] / cell).floor() as i64,
        ]
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    let mut all: Vec<(V3, f64)> = Vec::new();
    for k in (0..zones.len()).rev() {
        let r = zones[k].radius;
        let a = SPACING * r;
        let m = (cont_r / a).ceil() as i64;
        let mut mine = Vec::new();
        let mut layer = 0;
        loop {
            let z = r * 1.2 + layer as f64 * a;
            if z > top - r {
                break;
            }
            // Above the surface, only the raised part.
            let reach = if z > h - r {
                raised_r - 1.05 * r
            } else {
                f64::INFINITY
            };
            let off = if layer % 2 == 1 { 0.5 * a } else { 0.0 };
            for i in -m..=m {
                for j in -m..=m {
                    // The jitter is drawn for every lattice point, kept or not, so that a
                    // zone's grains do not depend on which points the others take.
                    let x = i as f64 * a + off + rng.gen_range(-0.1..0.1) * r;
                    let y = j as f64 * a + off + rng.gen_range(-0.1..0.1) * r;
                    if x.hypot(y) > cont_r - 1.05 * r || x.hypot(y) > reach {
                        continue;
                    }
                    // In this zone's region, and clear of the finer zones' grown by this
                    // grain's radius (a grain there would overlap them).
                    if k < last && !inside(k, 0.0, x, y, z) {
                        continue;
                    }
                    if k > 0 && inside(k - 1, r, x, y, z) {
                        continue;
                    }
                    let p = [x, y, z];
                    let c = key(p);
                    let clear = (-1..=1).all(|da| {
                        (-1..=1).all(|db| {
                            (-1..=1).all(|dc| {
                                grid.get(&[c[0] + da, c[1] + db, c[2] + dc])
                                    .is_none_or(|list| {
                                        list.iter().all(|&q| {
                                            let (b, rb) = all[q];
                                            norm2(sub(p, b)) >= (r + rb) * (r + rb)
                                        })
                                    })
                            })
                        })
                    });
                    if clear {
                        mine.push((p, r));
                    }
                }
            }
            layer += 1;
        }
        // Coarser grains are checked against; a zone's own lattice never overlaps itself.
        for g in mine {
            grid.entry(key(g.0)).or_default().push(all.len());
            all.push(g);
        }
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn zones_hold_their_grains_and_none_overlap() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let inf = f64::INFINITY;
        let zones = [
            Zone {
                radius: 0.0025,
                rho: 0.04,
                depth: 0.02,
            },
            Zone {
                radius: 0.005,
                rho: 0.07,
                depth: 0.05,
            },
            Zone {
                radius: 0.01,
                rho: inf,
                depth: inf,
            },
        ];
        let (cont_r, depth) = (0.1, 0.12);
        let g = grains(&zones, cont_r, depth, None, &mut rng);
        let h = pour_height(depth);
        let s = h / depth;
        let mut count = [0usize; 3];
        for (x, r) in &g {
            let k = zones.iter().position(|z| z.radius == *r).unwrap();
            count[k] += 1;
            let (rho, d) = (x[0].hypot(x[1]), (h - x[2]) / s);
            if k < 2 {
                assert!(rho < zones[k].rho && d < zones[k].depth, "{k} {x:?}");
            }
            if k > 0 {
                let f = &zones[k - 1];
                assert!(rho >= f.rho || d >= f.depth, "{k} inside finer zone: {x:?}");
            }
            assert!(x[0].hypot(x[1]) + r <= cont_r && x[2] - r > 0.0);
        }
        assert!(count.iter().all(|&c| c > 20), "{count:?}");
        // Each bounded zone holds about its region's share at the lattice's packing.
        let vol = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let bulk = std::f64::consts::PI * zones[0].rho.powi(2) * zones[0].depth * s;
        let packing = count[0] as f64 * vol(zones[0].radius) / bulk;
        assert!((0.25..0.4).contains(&packing), "finest packing {packing}");
        for (i, (a, ra)) in g.iter().enumerate() {
            for (b, rb) in &g[i + 1..] {
                assert!(norm(sub(*a, *b)) >= ra + rb, "{a:?} {b:?}");
            }
        }
    }
}
