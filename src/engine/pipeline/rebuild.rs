//! The neighbour stage: the spatial sort, the pair list rebuild and each particle's
//! candidate bodies.

use rayon::prelude::*;

use super::{Pipeline, Sets};
use crate::engine::neighbor::spatial_order;
use crate::engine::particles::SLOW;
use crate::engine::vec3::norm;

impl Pipeline {
    pub(super) fn rebuild(&mut self, s: &mut Sets) {
        let ps = &mut *s.particles;
        let skin = s.contacts.list.skin;
        let last = if s.rate.active() { SLOW } else { 0 };
        let perm = spatial_order(ps, 2.0 * ps.max_radius() + skin, last);
        ps.permute(&perm);
        let mut new_of_old = vec![0u32; perm.len()];
        for (new, &old) in perm.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        s.bonds.remap(&new_of_old);
        for c in &mut s.contacts.body {
            c.p = new_of_old[c.p as usize];
        }
        s.contacts
            .body
            .sort_unstable_by_key(|c| (c.p, c.body, c.feature));
        // Bonded pairs stay in the list, marked with an infinite offset so their contact is
        // idle while the bond holds; when it breaks the entry is there already (no rebuild).
        let bonded = s.bonds.bonded_ids(ps);
        s.contacts.list.rebuild(ps, &perm, &bonded);
        self.touch.clear();
        self.packed = false;
        self.rebuild_body_candidates(s);
        s.contacts.stale = false;
        self.counters.rebuilds += 1;
    }

    /// Lists, for each particle, the bodies within a skin of it; records the body poses.
    fn rebuild_body_candidates(&mut self, s: &mut Sets) {
        let ps = &*s.particles;
        let bodies = &*s.bodies;
        let skin = s.contacts.list.skin;
        let rows: Vec<Vec<u16>> = (0..ps.len())
            .into_par_iter()
            .map(|i| {
                let mut hits = Vec::new();
                let mut pts = Vec::new();
                let mut row = Vec::new();
                for (bi, b) in bodies.bodies.iter().enumerate() {
                    pts.clear();
                    b.shape.sphere_contacts(
                        &b.frame,
                        b.pos,
                        ps.pos[i],
                        ps.radius[i] + skin,
                        &mut hits,
                        &mut pts,
                    );
                    if !pts.is_empty() {
                        row.push(bi as u16);
                    }
                }
                row
            })
            .collect();
        let c = &mut *s.contacts;
        c.cand_start.clear();
        c.cand_start.push(0);
        c.cand.clear();
        c.cand_particles.clear();
        for (i, r) in rows.into_iter().enumerate() {
            if !r.is_empty() {
                c.cand_particles.push(i as u32);
            }
            c.cand.extend(r);
            c.cand_start.push(c.cand.len() as u32);
        }
        // A rotating body sweeps its surface by angle x distance from its origin; for an
        // unbounded plane the particles farthest from it bound that distance.
        let far = ps
            .pos
            .iter()
            .zip(&ps.radius)
            .fold(0.0f64, |m, (x, r)| m.max(norm(*x) + r));
        c.body_ref = bodies
            .bodies
            .iter()
            .map(|b| {
                let reach = b.shape.bound_radius().unwrap_or(far + norm(b.pos)) + skin;
                (b.pos, b.rot, reach)
            })
            .collect();
    }
}
