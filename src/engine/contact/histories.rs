//! The contact histories of a neighbour list, one array per part: the pair loop streams
//! the tangential displacement and the offset of every touching pair each step, and the
//! rolling spring only where the spring-dashpot model is used, so the parts it does not
//! read stay out of the cache. Saved as a list of [`ContactHistory`].

use serde::{Deserialize, Serialize};

use super::hertz_mindlin::ContactHistory;
use crate::engine::vec3::V3;

/// Histories of the entries of a list, by entry.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(from = "Vec<ContactHistory>", into = "Vec<ContactHistory>")]
pub struct Histories {
    xi: Vec<V3>,
    roll: Vec<V3>,
    offset: Vec<f64>,
}

impl From<Vec<ContactHistory>> for Histories {
    fn from(v: Vec<ContactHistory>) -> Self {
        Self {
            xi: v.iter().map(|h| h.xi).collect(),
            roll: v.iter().map(|h| h.roll).collect(),
            offset: v.iter().map(|h| h.offset).collect(),
        }
    }
}

impl From<Histories> for Vec<ContactHistory> {
    fn from(h: Histories) -> Self {
        (0..h.len()).map(|e| h.get(e)).collect()
    }
}

impl Histories {
    /// `n` empty histories.
    pub fn new(n: usize) -> Self {
        Self {
            xi: vec![[0.0; 3]; n],
            roll: vec![[0.0; 3]; n],
            offset: vec![0.0; n],
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.offset.len()
    }

    /// True when there is no entry.
    pub fn is_empty(&self) -> bool {
        self.offset.is_empty()
    }

    /// Entry `e`'s history.
    pub fn get(&self, e: usize) -> ContactHistory {
        ContactHistory {
            xi: self.xi[e],
            roll: self.roll[e],
            offset: self.offset[e],
        }
    }

    /// Sets entry `e`'s history.
    pub fn set(&mut self, e: usize, h: ContactHistory) {
        self.xi[e] = h.xi;
        self.roll[e] = h.roll;
        self.offset[e] = h.offset;
    }

    /// Every entry's offset, m (infinite: bonded).
    pub fn offsets(&self) -> &[f64] {
        &self.offset
    }

    /// Sets entry `e`'s offset, m.
    pub fn set_offset(&mut self, e: usize, offset: f64) {
        self.offset[e] = offset;
    }

    /// The entries split into consecutive pieces ending at each of `ends`.
    pub(crate) fn split_at_ends(&mut self, ends: &[usize]) -> Vec<HistMut<'_>> {
        let mut out = Vec::with_capacity(ends.len());
        let (mut xi, mut roll, mut offset) = (
            self.xi.as_mut_slice(),
            self.roll.as_mut_slice(),
            self.offset.as_mut_slice(),
        );
        let mut at = 0;
        for &end in ends {
            let k = end - at;
            let (a, b) = std::mem::take(&mut xi).split_at_mut(k);
            let (c, d) = std::mem::take(&mut roll).split_at_mut(k);
            let (e, f) = std::mem::take(&mut offset).split_at_mut(k);
            out.push(HistMut {
                xi: a,
                roll: c,
                offset: e,
            });
            (xi, roll, offset) = (b, d, f);
            at = end;
        }
        out
    }
}

/// A run of consecutive entries' histories, borrowed for writing.
pub(crate) struct HistMut<'a> {
    pub xi: &'a mut [V3],
    pub roll: &'a mut [V3],
    pub offset: &'a mut [f64],
}

impl HistMut<'_> {
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.offset.len()
    }

    /// Entry `k`'s history.
    #[inline(always)]
    pub fn get(&self, k: usize) -> ContactHistory {
        ContactHistory {
            xi: self.xi[k],
            roll: self.roll[k],
            offset: self.offset[k],
        }
    }

    /// Sets entry `k`'s history.
    #[inline(always)]
    pub fn set(&mut self, k: usize, h: ContactHistory) {
        self.xi[k] = h.xi;
        self.roll[k] = h.roll;
        self.offset[k] = h.offset;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saved_as_a_list_of_histories_and_read_back() {
        let mut h = Histories::new(3);
        h.set(
            1,
            ContactHistory {
                xi: [1.0, 2.0, 3.0],
                roll: [4.0, 5.0, 6.0],
                offset: f64::INFINITY,
            },
        );
        let v: Vec<ContactHistory> = h.clone().into();
        assert_eq!(v[1].roll, [4.0, 5.0, 6.0]);
        assert_eq!(Histories::from(v), h);
        let mut parts = h.split_at_ends(&[1, 3]);
        assert_eq!(parts[1].len(), 2);
        assert_eq!(parts[1].get(0).offset, f64::INFINITY);
        parts[1].offset[1] = 0.5;
        assert_eq!(h.get(2).offset, 0.5);
    }
}
