//! The bond stage: parallel bonds between particles, beside the pairs and bodies (they read
//! the same state and write their own), and what a broken bond leaves to the pair list.

use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::pairs::OFFSET;
use super::Sums;
use crate::engine::bond::{bond_energy, bond_forces, Bond, BondOutput, BondSet};
use crate::engine::neighbor::NeighborList;
use crate::engine::particles::ParticleSet;
use crate::engine::vec3::{norm, sub};

/// Bonds per parallel work unit: small enough that two threads share a buffer's few
/// thousand bonds evenly (at 2,048 the 5,904 bonds of cobweb-lander split 2:1).
const BOND_CHUNK: usize = 512;

/// Bonds per partial sum of the energies: the sums are made in this grouping whatever
/// the work unit, so their bits do not depend on how the work was split.
const SUM_CHUNK: usize = 2048;

/// Evaluates every intact bond over a step of `dt` into `out` (one per bond); returns the
/// sums, reduced in a fixed order. The elastic energy the bonds hold (four divisions a
/// bond) is made only where `energies` asks for it: it is a function of the state, read
/// after the last step of a run of steps, and a bond that breaks books its own.
pub(super) fn bond_pass(
    ps: &ParticleSet,
    bonds: &mut [Bond],
    out: &mut [BondOutput],
    dt: f64,
    energies: bool,
) -> Sums {
    let busy: Duration = bonds
        .par_chunks_mut(BOND_CHUNK)
        .zip(out.par_chunks_mut(BOND_CHUNK))
        .map(|(bonds, outs)| {
            let t = Instant::now();
            for (b, o) in bonds.iter_mut().zip(outs.iter_mut()) {
                if !b.intact {
                    *o = BondOutput::default();
                    continue;
                }
                let (i, j) = (b.i as usize, b.j as usize);
                *o = bond_forces(
                    b,
                    ps.pos[i],
                    ps.pos[j],
                    ps.vel[i],
                    ps.vel[j],
                    ps.omega[i],
                    ps.omega[j],
                    ps.radius[i],
                    ps.radius[j],
                    dt,
                );
                if energies {
                    o.energy = bond_energy(b);
                }
            }
            t.elapsed()
        })
        .sum();
    let t = Instant::now();
    let mut total = out
        .chunks(SUM_CHUNK)
        .map(|outs| {
            let mut sums = Sums::default();
            for o in outs {
                sums.u_b += o.energy;
                sums.released += o.released;
                sums.broke += o.broke as u64;
            }
            sums
        })
        .fold(Sums::default(), Sums::add);
    total.busy = busy + t.elapsed();
    total
}

/// Hands the pairs whose bond broke this step (`out`) to Hertz-Mindlin, from the overlap
/// they have now: a compressed bond that breaks releases its own energy (booked) and no
/// contact energy appears. Marks their list entries in `touch`, and remakes the bond rows.
pub(super) fn release_broken(
    ps: &ParticleSet,
    bonds: &mut BondSet,
    out: &[BondOutput],
    list: &mut NeighborList,
    touch: &mut [u8],
) {
    for (b, o) in bonds.bonds.iter().zip(out) {
        if !o.broke {
            continue;
        }
        let (i, j) = (b.i.min(b.j) as usize, b.i.max(b.j) as usize);
        let row = list.start[i] as usize..list.start[i + 1] as usize;
        if let Some(e) = row.into_iter().find(|&e| list.j[e] as usize == j) {
            let overlap = ps.radius[i] + ps.radius[j] - norm(sub(ps.pos[j], ps.pos[i]));
            list.hist.set_offset(e, overlap.max(0.0));
            if let Some(t) = touch.get_mut(e) {
                *t |= OFFSET;
            }
        }
    }
    bonds.rebuild_rows(ps.len());
}
