//! Neighbour search: a sparse cell grid keyed by Morton code, and a Verlet half list with a
//! skin that carries each contact's history across rebuilds.

use std::collections::HashSet;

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

/// The low corner of the particles' bounding box, where every grid is anchored.
fn low_corner(pos: &[V3]) -> V3 {
    let mut lo = [f64::INFINITY; 3];
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
        }
    }
    lo
}

/// The cell of `p` in cells of side `cell` anchored at `lo` (at or below every particle).
/// Cells are counted, not allocated, so empty space costs nothing.
#[inline]
fn cell_of_point(p: V3, lo: V3, cell: f64) -> [u64; 3] {
    let mut c = [0u64; 3];
    for k in 0..3 {
        // +1 keeps the -1 neighbour of the lowest cell representable.
        c[k] = (((p[k] - lo[k]) / cell) as u64 + 1).min((1 << 21) - 2);
    }
    c
}

/// The cell coordinates of every particle for cells of side `cell` anchored at the
/// bounding box's low corner.
fn cell_coords(pos: &[V3], cell: f64) -> Vec<[u64; 3]> {
    let lo = low_corner(pos);
    pos.iter().map(|&p| cell_of_point(p, lo, cell)).collect()
}

/// The permutation that puts particles in Morton order of cells of side `cell`
/// (ties broken by stable id, so the order is a function of the state alone).
///
/// With `last` set, the particles whose flags hold it come after the rest, each part in
/// Morton order (two-rate stepping puts its slow grains last).
pub fn spatial_order(ps: &ParticleSet, cell: f64, last: u8) -> Vec<u32> {
    let cells = cell_coords(&ps.pos, cell);
    let mut keys: Vec<(bool, u64, u32, u32)> = cells
        .iter()
        .enumerate()
        .map(|(i, c)| (ps.flags[i] & last != 0, morton(*c), ps.id[i], i as u32))
        .collect();
    keys.par_sort_unstable();
    keys.into_iter().map(|k| k.3).collect()
}

/// Neighbourhoods of 27 cells, as ranges of a grid's order; unused slots are empty.
type Near = [(u32, u32); 27];

/// A sparse cell grid over some of the particles: their indices in Morton order of cells
/// of side `cell` anchored at `lo`, and the occupied cells as ranges of that order.
struct Grid {
    cell: f64,
    lo: V3,
    /// (cell key, particle), sorted.
    order: Vec<(u64, u32)>,
    /// Occupied cells: (key, start, end) into `order`.
    cells: Vec<(u64, u32, u32)>,
}

impl Grid {
    fn new(pos: &[V3], members: impl Iterator<Item = u32>, cell: f64, lo: V3) -> Self {
        let mut order: Vec<(u64, u32)> = members
            .map(|i| (morton(cell_of_point(pos[i as usize], lo, cell)), i))
            .collect();
        order.par_sort_unstable();
        let mut cells: Vec<(u64, u32, u32)> = Vec::new();
        for (k, &(key, _)) in order.iter().enumerate() {
            match cells.last_mut() {
                Some(c) if c.0 == key => c.2 = k as u32 + 1,
                _ => cells.push((key, k as u32, k as u32 + 1)),
            }
        }
        Self {
            cell,
            lo,
            order,
            cells,
        }
    }

    /// The occupied cells among the 27 around cell `c` (its own included).
    fn near(&self, c: [u64; 3]) -> Near {
        let mut out = [(0, 0); 27];
        let mut k = 0;
        for dz in 0..3u64 {
            for dy in 0..3u64 {
                for dx in 0..3u64 {
                    let key = morton([c[0] + dx - 1, c[1] + dy - 1, c[2] + dz - 1]);
                    if let Ok(ci) = self.cells.binary_search_by_key(&key, |c| c.0) {
                        out[k] = (self.cells[ci].1, self.cells[ci].2);
                        k += 1;
                    }
                }
            }
        }
        out
    }

    /// The 27-cell neighbourhood of every occupied cell, and the cell of each member
    /// (indexed by particle; 0 for the particles that are not members).
    fn neighbourhoods(&self, n: usize, pos: &[V3]) -> (Vec<Near>, Vec<u32>) {
        let near = self
            .cells
            .par_iter()
            .map(|&(_, s, _)| {
                let i = self.order[s as usize].1 as usize;
                self.near(cell_of_point(pos[i], self.lo, self.cell))
            })
            .collect();
        let mut cell_of = vec![0u32; n];
        for (ci, &(_, s, e)) in self.cells.iter().enumerate() {
            for &(_, i) in &self.order[s as usize..e as usize] {
                cell_of[i as usize] = ci as u32;
            }
        }
        (near, cell_of)
    }

    /// The members in a neighbourhood.
    fn members<'a>(&'a self, near: &'a Near) -> impl Iterator<Item = usize> + 'a {
        near.iter()
            .take_while(|r| r.1 > r.0)
            .flat_map(|&(s, e)| self.order[s as usize..e as usize].iter())
            .map(|&(_, j)| j as usize)
    }
}

/// Finds every pair (i, j), i < j, whose surfaces are closer than `gap`; `i` lists come
/// back sorted by j. Used by the list builder and by the bond builder.
///
/// Cells are sized by the largest particles. Where the radii span more than a factor of
/// two (a foil's particles beside the bed's grains, a graded bed), the small particles
/// would crowd those cells by the hundred, so they get a grid of their own: small pairs
/// are found in it, large pairs in the large particles' grid, and a pair of one of each
/// from the small particle, in the large grid (whose cells reach far enough). The pairs
/// are the same either way, and so is the list.
pub fn pairs_within(
    ps: &ParticleSet,
    gap: f64,
    exclude: &(dyn Fn(u32, u32) -> bool + Sync),
) -> Vec<Vec<u32>> {
    let n = ps.len();
    if n == 0 {
        return Vec::new();
    }
    let (r_min, r_max) = ps
        .radius
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    let split = if r_max > 2.0 * r_min {
        (r_min * r_max).sqrt()
    } else {
        f64::INFINITY
    };
    let small = |i: usize| ps.radius[i] <= split;
    let r_small = ps
        .radius
        .iter()
        .filter(|&&r| r <= split)
        .fold(0.0f64, |a, &r| a.max(r));
    let lo = low_corner(&ps.pos);
    let all = 0..n as u32;
    let grid_s = Grid::new(
        &ps.pos,
        all.clone().filter(|&i| small(i as usize)),
        2.0 * r_small + gap,
        lo,
    );
    let grid_l = Grid::new(
        &ps.pos,
        all.filter(|&i| !small(i as usize)),
        2.0 * r_max + gap,
        lo,
    );
    let (near_s, cell_s) = grid_s.neighbourhoods(n, &ps.pos);
    let (near_l, cell_l) = grid_l.neighbourhoods(n, &ps.pos);
    let close = |i: usize, j: usize| {
        let reach = ps.radius[i] + ps.radius[j] + gap;
        norm2(sub(ps.pos[j], ps.pos[i])) < reach * reach && !exclude(ps.id[i], ps.id[j])
    };
    // Per particle: its row, and (for a small one) the large partners of lower index,
    // whose rows it belongs in. Neighbouring small particles mostly share a large cell, so
    // the last one's neighbourhood in the large grid is kept.
    let found: Vec<(Vec<u32>, Vec<u32>)> = (0..n)
        .into_par_iter()
        .map_init(
            || None::<([u64; 3], Near)>,
            |last, i| {
                let mut row = Vec::new();
                let mut below = Vec::new();
                if small(i) {
                    for j in grid_s.members(&near_s[cell_s[i] as usize]) {
                        if j > i && close(i, j) {
                            row.push(j as u32);
                        }
                    }
                    if !grid_l.cells.is_empty() {
                        let c = cell_of_point(ps.pos[i], lo, grid_l.cell);
                        let near = match *last {
                            Some((k, near)) if k == c => near,
                            _ => grid_l.near(c),
                        };
                        *last = Some((c, near));
                        for j in grid_l.members(&near) {
                            if close(i, j) {
                                if j > i {
                                    row.push(j as u32);
                                } else {
                                    below.push(j as u32);
                                }
                            }
                        }
                    }
                } else {
                    for j in grid_l.members(&near_l[cell_l[i] as usize]) {
                        if j > i && close(i, j) {
                            row.push(j as u32);
                        }
                    }
                }
                (row, below)
            },
        )
        .collect();
    let mut rows = Vec::with_capacity(n);
    let mut moved = Vec::new();
    for (i, (row, below)) in found.into_iter().enumerate() {
        rows.push(row);
        moved.extend(below.into_iter().map(|j| (j, i as u32)));
    }
    for (j, i) in moved {
        rows[j as usize].push(i);
    }
    rows.par_iter_mut().for_each(|r| r.sort_unstable());
    rows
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

    /// The history this list holds for the pair of particles `i` and `partner` (its own
    /// indices), seen from `i`; `None` where it holds none.
    fn held(&self, i: usize, partner: usize) -> Option<ContactHistory> {
        let (lo, hi) = (i.min(partner), i.max(partner));
        let (a, b) = (
            *self.start.get(lo)? as usize,
            *self.start.get(lo + 1)? as usize,
        );
        // Rows are sorted by partner.
        let k = self.j[a..b].binary_search(&(hi as u32)).ok()?;
        let h = self.hist.get(a + k);
        if h == ContactHistory::default() {
            None
        } else if i == lo {
            Some(h)
        } else {
            Some(h.flipped())
        }
    }

    /// Rebuilds the list for the particles' current order and positions, keeping the
    /// history of every pair that was touching. `perm` is the reordering made since the
    /// last build (new index k held index perm[k]; particles added since come last and
    /// bring no history). Pairs in `bonded` (lower id, higher id, intact bonds) that bring
    /// no history get an infinite offset: their contact is idle until the bond breaks.
    pub fn rebuild(&mut self, ps: &ParticleSet, perm: &[u32], bonded: &HashSet<(u32, u32)>) {
        let n = ps.len();
        let rows = pairs_within(ps, self.skin, &|_, _| false);
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut j = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in &rows {
            j.extend_from_slice(r);
            start.push(j.len() as u32);
        }
        if rows.is_empty() {
            start.resize(n + 1, 0);
        }
        let hist = if self.hist.is_empty() && bonded.is_empty() {
            Histories::new(j.len())
        } else {
            // Each entry's history is found in the old list's rows by the pair's old
            // indices: a function of the entry alone, so the entries run in parallel.
            let (new_start, new_j, old) = (&start, &j, &*self);
            let h: Vec<ContactHistory> = (0..n)
                .into_par_iter()
                .flat_map_iter(|i| {
                    (new_start[i] as usize..new_start[i + 1] as usize).map(move |e| {
                        let jn = new_j[e] as usize;
                        if let Some(h) = old.held(perm[i] as usize, perm[jn] as usize) {
                            return h;
                        }
                        let (a, b) = (ps.id[i], ps.id[jn]);
                        let mut h = ContactHistory::default();
                        if bonded.contains(&(a.min(b), a.max(b))) {
                            // The bond carries the pair; its contact waits for the bond to break.
                            h.offset = f64::INFINITY;
                        }
                        h
                    })
                })
                .collect();
            Histories::from(h)
        };
        (self.start, self.j, self.hist) = (start, j, hist);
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

    /// Every pair within `gap`, by brute force, against [`pairs_within`]: the same pairs,
    /// each row sorted.
    fn check_against_brute_force(ps: &ParticleSet, gap: f64) -> usize {
        let rows = pairs_within(ps, gap, &|_, _| false);
        let mut brute = 0;
        for i in 0..ps.len() {
            assert!(rows[i].windows(2).all(|w| w[0] < w[1]), "row {i} unsorted");
            for j in i + 1..ps.len() {
                let reach = ps.radius[i] + ps.radius[j] + gap;
                if norm2(sub(ps.pos[i], ps.pos[j])) < reach * reach {
                    brute += 1;
                    assert!(rows[i].contains(&(j as u32)), "missing pair {i} {j}");
                }
            }
        }
        assert_eq!(rows.iter().map(|r| r.len()).sum::<usize>(), brute);
        brute
    }

    /// Two sizes far apart (a foil's particles packed in a slab beside a bed's grains, in
    /// an order that mixes them): the small ones get their own grid, and the pairs of one
    /// of each are found from the small side whichever index is lower.
    #[test]
    fn finds_the_same_pairs_across_two_sizes() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let mut ps = ParticleSet::new();
        for k in 0..1200 {
            if k % 3 == 0 {
                let p = [rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>() * 0.4];
                ps.add(p, [0.0; 3], 0.02 + 0.02 * rng.gen::<f64>(), 1000.0, 0)
                    .unwrap();
            } else {
                let p = [
                    0.3 + 0.2 * rng.gen::<f64>(),
                    0.3 + 0.2 * rng.gen::<f64>(),
                    0.35 + 0.03 * rng.gen::<f64>(),
                ];
                ps.add(p, [0.0; 3], 0.003 + 0.001 * rng.gen::<f64>(), 2700.0, 0)
                    .unwrap();
            }
        }
        let pairs = check_against_brute_force(&ps, 0.002);
        assert!(pairs > 1000, "the test scene should hold pairs ({pairs})");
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
        assert!(check_against_brute_force(&ps, gap) > 100);
    }

    /// Radii within a factor of two: one grid.
    #[test]
    fn finds_the_same_pairs_in_one_grid() {
        let mut u = crate::engine::test_rng::uniform(5);
        let mut ps = ParticleSet::new();
        for _ in 0..400 {
            ps.add(
                [u(), u(), 0.1 * u()],
                [0.0; 3],
                0.012 + 0.01 * u(),
                1000.0,
                0,
            )
            .unwrap();
        }
        assert!(check_against_brute_force(&ps, 0.005) > 100);
    }

    /// The history each entry holds, keyed by the pair's ids and seen from the lower id.
    fn by_ids(list: &NeighborList, ps: &ParticleSet) -> Vec<((u32, u32), ContactHistory)> {
        let mut v = Vec::new();
        for i in 0..ps.len() {
            for e in list.start[i] as usize..list.start[i + 1] as usize {
                let (a, b) = (ps.id[i], ps.id[list.j[e] as usize]);
                let h = list.hist.get(e);
                v.push(if a < b {
                    ((a, b), h)
                } else {
                    ((b, a), h.flipped())
                });
            }
        }
        v.sort_by_key(|x| x.0);
        v
    }

    #[test]
    fn a_rebuild_after_a_reorder_keeps_every_pair_s_history() {
        let mut u = crate::engine::test_rng::uniform(99);
        let mut ps = ParticleSet::new();
        for _ in 0..300 {
            let p = [u(), u(), 0.3 * u()];
            ps.add(p, [0.0; 3], 0.02 + 0.02 * u(), 1000.0, 0).unwrap();
        }
        let mut list = NeighborList::new(0.004);
        list.rebuild(&ps, &(0..300).collect::<Vec<u32>>(), &HashSet::new());
        // A distinct history on every other entry; the rest hold none.
        for e in (0..list.len()).step_by(2) {
            let x = e as f64;
            list.hist.set(
                e,
                ContactHistory {
                    xi: [x, -x, 0.5 * x],
                    roll: [0.0, x, 1.0],
                    offset: if e % 4 == 0 { 1e-6 * x } else { 0.0 },
                },
            );
        }
        let before = by_ids(&list, &ps);
        // Reverse the order (every pair changes which of its two rows holds it), then add
        // a particle touching the first one and bond it to it.
        let perm: Vec<u32> = (0..300).rev().collect();
        ps.permute(&perm);
        let mut perm = perm;
        let p0 = ps.pos[299];
        let added = ps.add(p0, [0.0; 3], 0.02, 1000.0, 0).unwrap();
        perm.push(added as u32);
        let bonded = HashSet::from([(ps.id[299], ps.id[added])]);
        list.rebuild(&ps, &perm, &bonded);
        let after = by_ids(&list, &ps);
        let bond = after
            .iter()
            .find(|x| x.0 == bonded.iter().next().copied().unwrap());
        assert_eq!(bond.map(|x| x.1.offset), Some(f64::INFINITY));
        let kept: Vec<_> = after
            .into_iter()
            .filter(|x| x.0 .1 != ps.id[added])
            .collect();
        assert_eq!(
            kept.len(),
            before.len(),
            "the same pairs, the added one's apart"
        );
        for (b, a) in before.iter().zip(&kept) {
            assert_eq!(b, a, "pair {:?}", b.0);
        }
        assert!(
            before
                .iter()
                .filter(|x| x.1 != ContactHistory::default())
                .count()
                > 50
        );
    }
}
