//! Neighbour search: a sparse cell grid keyed by Morton code, and a Verlet half list with a
//! skin that carries each contact's history across rebuilds.

use std::collections::{HashMap, HashSet};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::contact::{ContactHistory, Histories};
use super::particles::ParticleSet;
use super::vec3::*;

/// Spreads the low 21 bits of `v` to every third bit.
#[inline]
fn spread(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f00000000ffff;
    x = (x | (x << 16)) & 0x1f0000ff0000ff;
    x = (x | (x << 8)) & 0x100f00f00f00f00f;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3;
    x = (x | (x << 2)) & 0x1249249249249249;
    x
}

/// Morton (Z-order) code of a cell.
#[inline]
pub fn morton(c: [u64; 3]) -> u64 {
    spread(c[0]) | (spread(c[1]) << 1) | (spread(c[2]) << 2)
}

/// The cell coordinates of every particle for cells of side `cell` anchored at the
/// bounding box's low corner. Cells are counted, not allocated, so empty space costs nothing.
fn cell_coords(pos: &[V3], cell: f64) -> Vec<[u64; 3]> {
    let mut lo = [f64::INFINITY; 3];
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
        }
    }
    pos.iter()
        .map(|p| {
            let mut c = [0u64; 3];
            for k in 0..3 {
                // +1 keeps the -1 neighbour of the lowest cell representable.
                c[k] = (((p[k] - lo[k]) / cell) as u64 + 1).min((1 << 21) - 2);
            }
            c
        })
        .collect()
}

/// The permutation that puts particles in Morton order of cells of side `cell`
/// (ties broken by stable id, so the order is a function of the state alone).
pub fn spatial_order(ps: &ParticleSet, cell: f64) -> Vec<u32> {
    let cells = cell_coords(&ps.pos, cell);
    let mut keys: Vec<(u64, u32, u32)> = cells
        .iter()
        .enumerate()
        .map(|(i, c)| (morton(*c), ps.id[i], i as u32))
        .collect();
    keys.par_sort_unstable();
    keys.into_iter().map(|k| k.2).collect()
}

/// Finds every pair (i, j), i < j, whose surfaces are closer than `gap`; `i` lists come
/// back sorted by j. Used by the list builder and by the bond builder.
pub fn pairs_within(
    ps: &ParticleSet,
    gap: f64,
    exclude: &(dyn Fn(u32, u32) -> bool + Sync),
) -> Vec<Vec<u32>> {
    let n = ps.len();
    if n == 0 {
        return Vec::new();
    }
    let cell = 2.0 * ps.max_radius() + gap;
    let coords = cell_coords(&ps.pos, cell);
    let mut order: Vec<(u64, u32)> = coords
        .iter()
        .enumerate()
        .map(|(i, c)| (morton(*c), i as u32))
        .collect();
    order.par_sort_unstable();
    // Occupied cells: (key, start, end) into `order`.
    let mut cells: Vec<(u64, u32, u32)> = Vec::new();
    for (k, &(key, _)) in order.iter().enumerate() {
        match cells.last_mut() {
            Some(c) if c.0 == key => c.2 = k as u32 + 1,
            _ => cells.push((key, k as u32, k as u32 + 1)),
        }
    }
    (0..n)
        .into_par_iter()
        .map(|i| {
            let c = coords[i];
            let (xi, ri) = (ps.pos[i], ps.radius[i]);
            let mut out = Vec::new();
            for dz in 0..3u64 {
                for dy in 0..3u64 {
                    for dx in 0..3u64 {
                        let key = morton([c[0] + dx - 1, c[1] + dy - 1, c[2] + dz - 1]);
                        let Ok(ci) = cells.binary_search_by_key(&key, |c| c.0) else {
                            continue;
                        };
                        let (_, s, e) = cells[ci];
                        for &(_, j) in &order[s as usize..e as usize] {
                            let ju = j as usize;
                            if ju <= i {
                                continue;
                            }
                            let reach = ri + ps.radius[ju] + gap;
                            if norm2(sub(ps.pos[ju], xi)) < reach * reach
                                && !exclude(ps.id[i], ps.id[ju])
                            {
                                out.push(j);
                            }
                        }
                    }
                }
            }
            out.sort_unstable();
            out
        })
        .collect()
}

/// A Verlet half list in compressed rows: the partners of particle i are
/// `j[start[i]..start[i + 1]]`, all with a larger index, each with its contact history.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighborList {
    /// Row starts, one per particle plus one.
    pub start: Vec<u32>,
    /// Partner index of each entry.
    pub j: Vec<u32>,
    /// History of each entry, side a = the row's particle, side b = the partner.
    pub hist: Histories,
    /// Positions at the last rebuild, m.
    pub x_ref: Vec<V3>,
    /// Verlet skin, m.
    pub skin: f64,
    /// Rebuilds so far.
    pub rebuilds: u64,
}

impl NeighborList {
    /// An empty list with the given skin (m).
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            start: vec![0],
            ..Default::default()
        }
    }

    /// True when some particle has moved more than half the skin since the last rebuild,
    /// or the particle count changed.
    pub fn needs_rebuild(&self, ps: &ParticleSet) -> bool {
        if self.x_ref.len() != ps.len() || self.start.len() != ps.len() + 1 {
            return true;
        }
        let lim = 0.25 * self.skin * self.skin;
        ps.pos
            .par_iter()
            .zip(self.x_ref.par_iter())
            .any(|(x, r)| norm2(sub(*x, *r)) > lim)
    }

    /// Histories of touching pairs keyed by (lower id, higher id), oriented from the lower id.
    pub fn histories_by_id(&self, ids: &[u32]) -> HashMap<(u32, u32), ContactHistory> {
        let mut map = HashMap::new();
        for i in 0..self.start.len().saturating_sub(1) {
            for e in self.start[i] as usize..self.start[i + 1] as usize {
                let h = self.hist.get(e);
                if h == ContactHistory::default() {
                    continue;
                }
                let (a, b) = (ids[i], ids[self.j[e] as usize]);
                if a < b {
                    map.insert((a, b), h);
                } else {
                    map.insert((b, a), h.flipped());
                }
            }
        }
        map
    }

    /// Rebuilds the list for the particles' current order and positions, keeping the
    /// history of every pair that was touching (looked up by stable id). Pairs in `bonded`
    /// (lower id, higher id, intact bonds) that bring no history get an infinite offset:
    /// their contact is idle until the bond breaks.
    pub fn rebuild(
        &mut self,
        ps: &ParticleSet,
        old: &HashMap<(u32, u32), ContactHistory>,
        bonded: &HashSet<(u32, u32)>,
    ) {
        let n = ps.len();
        let rows = pairs_within(ps, self.skin, &|_, _| false);
        self.start.clear();
        self.start.reserve(n + 1);
        self.start.push(0);
        self.j.clear();
        for r in &rows {
            self.j.extend_from_slice(r);
            self.start.push(self.j.len() as u32);
        }
        if rows.is_empty() {
            self.start.resize(n + 1, 0);
        }
        self.hist = Histories::new(self.j.len());
        if !old.is_empty() || !bonded.is_empty() {
            for i in 0..n {
                for e in self.start[i] as usize..self.start[i + 1] as usize {
                    let (a, b) = (ps.id[i], ps.id[self.j[e] as usize]);
                    let h = if a < b {
                        old.get(&(a, b)).copied()
                    } else {
                        old.get(&(b, a)).map(|h| h.flipped())
                    };
                    if let Some(h) = h {
                        self.hist.set(e, h);
                    } else if bonded.contains(&(a.min(b), a.max(b))) {
                        // The bond carries the pair; its contact waits for the bond to break.
                        self.hist.set_offset(e, f64::INFINITY);
                    }
                }
            }
        }
        self.x_ref = ps.pos.clone();
        self.rebuilds += 1;
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.j.len()
    }

    /// True when the list holds no pair.
    pub fn is_empty(&self) -> bool {
        self.j.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves() {
        assert_eq!(morton([1, 0, 0]), 1);
        assert_eq!(morton([0, 1, 0]), 2);
        assert_eq!(morton([0, 0, 1]), 4);
        assert_eq!(morton([3, 3, 3]), 63);
    }

    #[test]
    fn finds_the_same_pairs_as_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut ps = ParticleSet::new();
        for _ in 0..400 {
            let p = [rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>() * 0.3];
            ps.add(p, [0.0; 3], 0.01 + 0.02 * rng.gen::<f64>(), 1000.0, 0)
                .unwrap();
        }
        let gap = 0.005;
        let rows = pairs_within(&ps, gap, &|_, _| false);
        let mut brute = 0;
        for i in 0..ps.len() {
            for j in i + 1..ps.len() {
                let reach = ps.radius[i] + ps.radius[j] + gap;
                if norm2(sub(ps.pos[i], ps.pos[j])) < reach * reach {
                    brute += 1;
                    assert!(rows[i].contains(&(j as u32)), "missing pair {i} {j}");
                }
            }
        }
        assert_eq!(rows.iter().map(|r| r.len()).sum::<usize>(), brute);
        assert!(brute > 100, "the test scene should hold pairs");
    }
}
