//! Where a chunk of the pair loop puts its forces: a dense window over its own particles
//! and the next chunk's, and spills for partners beyond, bucketed by the chunk they fall in
//! so the gather finds its share without sorting.

use super::vec3::{add_assign, V3};

/// A pair force and torque for a particle outside the computing chunk's window.
pub(super) type Spill = (u32, V3, V3);

/// One chunk's spills, a bucket per chunk of the particles they go to, each bucket in
/// order of arrival (the entry order). Holds as many buckets as the chunk reaches, so its
/// size follows the spills, not the number of chunks.
#[derive(Default)]
pub(super) struct Spills {
    /// (chunk, its spills), sorted by chunk once the pass is sealed.
    buckets: Vec<(u32, Vec<Spill>)>,
    /// Bucket of the last push: neighbours arrive in runs.
    last: usize,
}

impl Spills {
    /// Empties the buckets for a new pass, keeping the allocations of those used last time.
    pub(super) fn clear(&mut self) {
        self.buckets.retain(|b| !b.1.is_empty());
        for b in &mut self.buckets {
            b.1.clear();
        }
        self.last = 0;
    }

    #[inline]
    fn push(&mut self, chunk: u32, s: Spill) {
        if self.buckets.get(self.last).is_none_or(|b| b.0 != chunk) {
            self.last = match self.buckets.iter().position(|b| b.0 == chunk) {
                Some(k) => k,
                None => {
                    self.buckets.push((chunk, Vec::new()));
                    self.buckets.len() - 1
                }
            };
        }
        self.buckets[self.last].1.push(s);
    }

    /// Orders the buckets by chunk, for [`Spills::to_chunk`]; ends a pass.
    pub(super) fn seal(&mut self) {
        self.buckets.sort_unstable_by_key(|b| b.0);
        self.last = 0;
    }

    /// The spills into `chunk`, in order of arrival.
    pub(super) fn to_chunk(&self, chunk: usize) -> &[Spill] {
        self.buckets
            .binary_search_by_key(&(chunk as u32), |b| b.0)
            .map_or(&[], |k| &self.buckets[k].1)
    }

    /// Number of spills held.
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.buckets.iter().map(|b| b.1.len()).sum()
    }
}

/// A chunk's destination for pair forces: `window` particles from `lo` densely, the rest
/// spilled to the bucket of their chunk of `chunk` particles.
pub(super) struct Accum<'a, const CHUNK: usize, const WINDOW: usize> {
    pub lo: usize,
    pub acc: &'a mut [[V3; 2]],
    pub spill: &'a mut Spills,
}

impl<const CHUNK: usize, const WINDOW: usize> Accum<'_, CHUNK, WINDOW> {
    #[inline(always)]
    pub(super) fn add(&mut self, p: usize, f: V3, t: V3) {
        let k = p - self.lo;
        if k < WINDOW {
            add_assign(&mut self.acc[k][0], f);
            add_assign(&mut self.acc[k][1], t);
        } else {
            self.spill.push((p / CHUNK) as u32, (p as u32, f, t));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spills_land_in_their_chunk_in_arrival_order() {
        let mut s = Spills::default();
        let mut acc = vec![[[0.0; 3]; 2]; 4];
        let mut a = Accum::<2, 4> {
            lo: 0,
            acc: &mut acc,
            spill: &mut s,
        };
        // Particles 9, 4, 9, 5, 8 fall in chunks 4, 2, 4, 2, 4; 1 stays in the window.
        for (n, p) in [9usize, 4, 1, 9, 5, 8].into_iter().enumerate() {
            a.add(p, [n as f64; 3], [0.0; 3]);
        }
        s.seal();
        let ids = |c| {
            s.to_chunk(c)
                .iter()
                .map(|x| (x.0, x.1[0]))
                .collect::<Vec<_>>()
        };
        assert_eq!(ids(2), vec![(4, 1.0), (5, 4.0)]);
        assert_eq!(ids(4), vec![(9, 0.0), (9, 3.0), (8, 5.0)]);
        assert!(ids(3).is_empty());
        assert_eq!(acc[1][0], [2.0; 3]);
        // A new pass keeps only the buckets that were used.
        s.clear();
        assert_eq!(s.len(), 0);
        assert_eq!(s.buckets.len(), 2);
    }
}
