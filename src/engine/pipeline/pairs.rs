//! The pair stage: particle-particle contacts, chunk by chunk of row particles. A branch-free
//! distance test finds the touching entries, which go through the block kernel in blocks of
//! one material pair; each chunk writes its forces into its own window and spills, and its
//! histories in place.

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};
use std::time::Instant;

use super::settings::Sleep;
use super::two_rate::{slow_pair, SlowPass};
use super::{SleepingPairs, Sums, CHUNK, WINDOW};
use crate::engine::accum::Spills;
use crate::engine::contact::block::{Block, Side, B as BLOCK};
use crate::engine::contact::{ContactHistory, HistMut};
use crate::engine::material::MaterialTable;
use crate::engine::particles::{ParticleSet, ASLEEP};
use crate::engine::schedule::run_two_ended;
use crate::engine::vec3::*;

/// A pair's parts the energy ledger books with the end-of-step velocities.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PairLedger {
    pub damp: V3,
    pub ts: V3,
    pub roll: V3,
}

/// What every chunk of the pair stage reads: the particles as packed by the integrator, the
/// list, and the step's settings.
#[derive(Clone, Copy)]
pub(super) struct PairPass<'a> {
    pub ps: &'a ParticleSet,
    pub mats: &'a MaterialTable,
    /// The list's rows and partners.
    pub start: &'a [u32],
    pub jlist: &'a [u32],
    /// Row particle of each list entry.
    pub owner: &'a [u32],
    pub xr: &'a [[f64; 4]],
    pub side: &'a [Side],
    /// Wake requests, per particle.
    pub wake: &'a [AtomicBool],
    pub sleep: Option<Sleep>,
    /// Squared wake speed (infinite with sleeping off), m2/s2.
    pub wake2: f64,
    pub keep_ledger: bool,
    pub dt: f64,
    pub sleeping: SleepingPairs,
    /// Two-rate stepping: what this step does with the slow contacts (`None`: single rate).
    pub slow: Option<SlowPass>,
    /// Particles.
    pub n: usize,
}

/// What one chunk of the pair stage writes: its entries' histories, ledger parts and touch
/// states, its force window and spills, and its sums.
pub(super) struct PairChunk<'a> {
    pub hist: HistMut<'a>,
    pub acc: &'a mut [[V3; 2]],
    pub led: &'a mut [PairLedger],
    pub touch: &'a mut [u8],
    pub spill: &'a mut Spills,
    pub sums: Sums,
}

impl PairPass<'_> {
    /// Runs every chunk, taken from both ends (see `schedule`), as the gather's are: each
    /// thread finds its particles in its own cache. The sums come back in chunk order.
    pub(super) fn run(&self, chunks: Vec<PairChunk>) -> Vec<Sums> {
        run_two_ended(chunks, |c, chunk| self.chunk(c, chunk))
            .into_iter()
            .map(|chunk| chunk.sums)
            .collect()
    }

    /// The pairs whose row particle is in chunk `c`.
    fn chunk(&self, c: usize, chunk: &mut PairChunk) {
        let PairPass {
            ps,
            mats,
            start,
            jlist,
            owner,
            xr,
            side,
            wake,
            sleep,
            wake2,
            keep_ledger,
            dt,
            sleeping,
            slow,
            n,
        } = *self;
        let flags = &ps.flags;
        let all = sleeping == SleepingPairs::Evaluated;
        let PairChunk {
            hist,
            acc,
            led,
            touch,
            spill,
            sums: out_sums,
        } = chunk;
        let t = Instant::now();
        let mut sums = Sums::default();
        // Pairs of sleeping grains, summed apart so the order of the block
        // flushes does not mix with theirs.
        let mut frozen = Sums::default();
        acc.fill([[0.0; 3]; 2]);
        spill.clear();
        let mut out = Accum {
            lo: c * CHUNK,
            acc,
            spill,
        };
        let lo = c * CHUNK;
        let hi = ((c + 1) * CHUNK).min(n);
        if slow.is_some_and(|p| p.skip() && lo >= p.slow_from) {
            // Every pair of these rows is slow, and this step leaves them be: the touch
            // states and histories wait for the next slow step.
            out.spill.seal();
            sums.busy = t.elapsed();
            *out_sums = sums;
            return;
        }
        let base = start[lo] as usize;
        SCRATCH.with_borrow_mut(|sc| {
            let Scratch { blk, cand } = sc;
            let blk: &mut Block = blk;
            // Pass 1, branch-free on the distance test (about half the entries touch,
            // which no predictor guesses): the touching entries, in entry order.
            let end = start[hi] as usize;
            // Written before it is read: only its length matters.
            if cand.len() < end - base {
                cand.resize(end - base, 0);
            }
            let cnt = touching(
                xr,
                &jlist[base..end],
                &owner[base..end],
                touch,
                hist,
                &mut cand[..end - base],
            );
            // Pass 2: blocks of touching pairs.
            let mut lanes = [(0usize, 0usize, 0usize); BLOCK];
            let mut used = 0;
            // Material pair, and whether the block's pairs are slow ones.
            let mut key = (u16::MAX, u16::MAX, false);
            // Slow contacts' energies, counted apart (see `two_rate`).
            let mut slow_sums = Sums::default();
            // Computes the gathered lanes and writes their results back.
            macro_rules! flush {
                () => {{
                    blk.gather(used, xr, side, hist);
                    let is_slow = key.2;
                    let (dt_c, load) = slow.map_or((dt, 1.0), |p| p.factors(is_slow, dt));
                    flush_block(
                        blk,
                        &lanes[..used],
                        hist,
                        &mut out,
                        led,
                        keep_ledger,
                        (dt_c, load),
                        if is_slow { &mut slow_sums } else { &mut sums },
                    )
                }};
            }
            for (q, &ki) in cand[..cnt].iter().enumerate() {
                let (k, i) = ((ki & 0xffff_ffff) as usize, (ki >> 32) as usize);
                let j = jlist[base + k] as usize;
                if let Some(&ahead) = cand[..cnt].get(q + PREFETCH) {
                    let ka = (ahead & 0xffff_ffff) as usize;
                    prefetch(&hist.xi[ka]);
                    prefetch(&hist.offset[ka]);
                    prefetch(&side[jlist[base + ka] as usize]);
                }
                let off = hist.offset[k];
                let is_slow = slow.is_some() && slow_pair(flags[i], flags[j], off);
                if is_slow && slow.is_some_and(|p| p.skip()) {
                    // A slow contact between slow steps: it waits, as it is.
                    touch[k] = TOUCH;
                    continue;
                }
                if sleep.is_some() {
                    let (si, sj) = (flags[i] & ASLEEP != 0, flags[j] & ASLEEP != 0);
                    if si && sj && off == 0.0 && !all {
                        // Both at rest: the contact holds what it held.
                        if keep_ledger {
                            let p = mats.pair(ps.material[i], ps.material[j]);
                            let (un, ut, ur) = frozen_energy(p, &xr[i], &xr[j], &hist.get(k));
                            frozen.u_n += un;
                            frozen.u_t += ut;
                            frozen.u_r += ur;
                        }
                        touch[k] = TOUCH;
                        continue;
                    }
                    if si != sj {
                        let (asleep, awake) = if si { (i, j) } else { (j, i) };
                        if faster(&side[awake], xr[awake][3], wake2) {
                            wake[asleep].store(true, Relaxed);
                        }
                    }
                }
                if off > 0.0 {
                    let (a, b) = (xr[i], xr[j]);
                    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                    if a[3] + b[3] - norm2(d).sqrt() <= off {
                        // Bonded (infinite offset), or a broken pair still inside the
                        // overlap it had when its bond broke: no contact force.
                        touch[k] = OFFSET;
                        continue;
                    }
                    touch[k] = TOUCH | OFFSET;
                } else {
                    touch[k] = TOUCH;
                }
                let pair_key = (ps.material[i], ps.material[j], is_slow);
                if pair_key != key {
                    if used > 0 {
                        flush!();
                        used = 0;
                    }
                    blk.set_params(mats.pair(pair_key.0, pair_key.1));
                    key = pair_key;
                }
                blk.lane(used, i, j, k);
                lanes[used] = (k, i, j);
                used += 1;
                if used == BLOCK {
                    // The history of a lane is read before its block computes, and
                    // each entry belongs to one lane, so deferring the write is safe.
                    flush!();
                    used = 0;
                }
            }
            if used > 0 {
                flush!();
            }
            out.spill.seal();
            sums.busy = t.elapsed();
            slow_sums.slow_u = [slow_sums.u_n, slow_sums.u_t, slow_sums.u_r];
            (slow_sums.u_n, slow_sums.u_t, slow_sums.u_r) = (0.0, 0.0, 0.0);
            *out_sums = sums.add(frozen).add(slow_sums);
        })
    }
}

/// A pair-loop scratch per worker thread: the block is 30 kB, too big to build on every call.
struct Scratch {
    blk: Box<Block>,
    /// Touching entries of a chunk: entry within the chunk | row particle << 32.
    cand: Vec<u64>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch {
        blk: Block::new(),
        cand: Vec::new(),
    });
}

/// Entry state bit: the pair touched at the last evaluation.
pub(super) const TOUCH: u8 = 1;
/// Entry state bit: the pair's history may hold a finite, non-zero offset.
pub(super) const OFFSET: u8 = 2;

/// Ends a pair's history when it parts (state `st`); a broken pair meets afresh next time,
/// and a bonded pair (infinite offset) keeps its mark.
#[inline]
fn separate(h: &mut HistMut, k: usize, st: u8) {
    let off = h.offset[k];
    if st & TOUCH != 0 || (off != 0.0 && off.is_finite()) {
        let offset = if off.is_infinite() { off } else { 0.0 };
        h.set(
            k,
            ContactHistory {
                offset,
                ..Default::default()
            },
        );
    }
}

/// How many touching pairs ahead the pair loop asks for a partner's motion and a pair's
/// history: the partner of a Morton-ordered row is often beyond the L2 cache, and the loop
/// would wait on it. It changes no value.
const PREFETCH: usize = 8;

/// Asks the CPU to bring `x`'s cache line in; changes no value.
#[inline(always)]
fn prefetch<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch is a hint that reads nothing and cannot fault.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
            (x as *const T).cast(),
        )
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// Pass 1 of the pair loop over one chunk's entries (partners `jl`, rows `own`): writes the
/// touching ones to `cand` (entry | row << 32) in entry order and returns their count;
/// ends the history of entries that parted.
fn touching(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
) -> usize {
    let len = jl.len();
    assert!(own.len() == len && touch.len() == len && hist.len() == len && cand.len() == len);
    #[allow(unused_mut)]
    let (mut cnt, mut done) = (0, 0);
    #[cfg(target_arch = "x86_64")]
    {
        // Four-wide row loads, not AVX-512 gathers where the CPU has them: on a CPU with
        // AVX-512 the gathers were the slower of the two.
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2; every index read is a list entry's particle (the
            // list holds only particles of `xr`, checked per group), and `cand`, `touch`
            // and `hist` hold `len` entries, as asserted.
            (cnt, done) = unsafe { touching_avx2(xr, jl, own, touch, hist, cand) };
        }
    }
    touching_from(xr, jl, own, touch, hist, cand, done, cnt)
}

/// The scalar loop of [`touching`] from entry `from` on, `cnt` touching entries found
/// before it; returns the count.
#[allow(clippy::too_many_arguments)]
fn touching_from(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
    from: usize,
    mut cnt: usize,
) -> usize {
    for k in from..jl.len() {
        let (a, b) = (xr[own[k] as usize], xr[jl[k] as usize]);
        let reach = a[3] + b[3];
        let d2 = norm2([b[0] - a[0], b[1] - a[1], b[2] - a[2]]);
        // Coincident centres have no normal: treat as apart (bonded lattices can hold such
        // pairs; their bond carries them).
        let hit = (d2 < reach * reach) & (d2 != 0.0);
        cand[cnt] = k as u64 | ((own[k] as u64) << 32);
        cnt += hit as usize;
        if !hit & (touch[k] != 0) {
            separate(hist, k, touch[k]);
            touch[k] = 0;
        }
    }
    cnt
}

/// [`touching`] four entries at a time, for the whole groups of four, where the CPU has
/// AVX2: each side's packed
/// row (centre and radius) is one 256-bit load, four rows are transposed into columns, and
/// the touching entries are written with a branch-free count as the scalar loop does.
/// Returns the count and how many entries it did; the same comparisons on the same values
/// as the scalar loop (a subtraction, three products and two sums in its order).
///
/// # Safety
/// The CPU must have AVX2, and `own`, `touch`, `hist` and `cand` must hold `jl.len()`
/// entries.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn touching_avx2(
    xr: &[[f64; 4]],
    jl: &[u32],
    own: &[u32],
    touch: &mut [u8],
    hist: &mut HistMut,
    cand: &mut [u64],
) -> (usize, usize) {
    use crate::engine::contact::block::transpose4;
    use std::arch::x86_64::*;
    let len = jl.len() / 4 * 4;
    let n = xr.len();
    let mut cnt = 0;
    for g in (0..len).step_by(4) {
        let jj = [0, 1, 2, 3].map(|l| *jl.get_unchecked(g + l) as usize);
        let ii = [0, 1, 2, 3].map(|l| *own.get_unchecked(g + l) as usize);
        // A list names only its own particles; a stale one must not read past them.
        assert!(
            jj.iter().chain(&ii).all(|&p| p < n),
            "a list entry beyond the particles"
        );
        let a = transpose4(ii.map(|i| _mm256_loadu_pd(xr.as_ptr().add(i).cast())));
        let b = transpose4(jj.map(|j| _mm256_loadu_pd(xr.as_ptr().add(j).cast())));
        let dx = _mm256_sub_pd(b[0], a[0]);
        let dy = _mm256_sub_pd(b[1], a[1]);
        let dz = _mm256_sub_pd(b[2], a[2]);
        let reach = _mm256_add_pd(a[3], b[3]);
        let d2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
            _mm256_mul_pd(dz, dz),
        );
        let hit = _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_mul_pd(reach, reach)),
            _mm256_cmp_pd::<_CMP_NEQ_UQ>(d2, _mm256_setzero_pd()),
        );
        let bits = _mm256_movemask_pd(hit) as u32;
        for (l, &i) in ii.iter().enumerate() {
            *cand.get_unchecked_mut(cnt) = (g + l) as u64 | ((i as u64) << 32);
            cnt += ((bits >> l) & 1) as usize;
        }
        // Entries that touched and touch no more: rare, so one branch for the four (a
        // branch per entry on the touch test is a coin toss for the predictor).
        let was = (0..4).fold(0u32, |m, l| {
            m | ((*touch.get_unchecked(g + l) != 0) as u32) << l
        });
        end_parted(hist, touch, g, was & !bits);
    }
    (cnt, len)
}

/// Ends the contacts of the entries from `g` whose bit is set in `parted` (they touched
/// and touch no more): their histories cleared, their touch flags reset.
#[inline(always)]
fn end_parted(hist: &mut HistMut, touch: &mut [u8], g: usize, mut parted: u32) {
    while parted != 0 {
        let k = g + parted.trailing_zeros() as usize;
        separate(hist, k, touch[k]);
        touch[k] = 0;
        parted &= parted - 1;
    }
}

/// Where a chunk's pair forces go: its window over itself and the next chunk, and spills.
type Accum<'a> = crate::engine::accum::Accum<'a, CHUNK, WINDOW>;

/// Computes a block of touching pairs and writes back their histories and forces.
#[allow(clippy::too_many_arguments)]
#[inline]
fn flush_block(
    blk: &mut Block,
    lanes: &[(usize, usize, usize)],
    hist: &mut HistMut,
    out: &mut Accum,
    led: &mut [PairLedger],
    keep_ledger: bool,
    (dt, load): (f64, f64),
    sums: &mut Sums,
) {
    blk.compute(dt);
    // Bounded by the block, so the lane reads need no checks.
    let lanes = &lanes[..lanes.len().min(BLOCK)];
    for (l, &(k, i, j)) in lanes.iter().enumerate() {
        // The offset stays, and a constant-torque pair keeps no rolling history.
        hist.xi[k] = [blk.xi[0][l], blk.xi[1][l], blk.xi[2][l]];
        if blk.sd {
            hist.roll[k] = [blk.roll[0][l], blk.roll[1][l], blk.roll[2][l]];
        }
        // A slow contact on its slow step carries the loads of the steps it spans (`load`
        // is 1, exactly, otherwise: no bit changes).
        let g = |a: &[[f64; BLOCK]; 3]| scale([a[0][l], a[1][l], a[2][l]], load);
        let f = g(&blk.f);
        out.add(i, scale(f, -1.0), g(&blk.ti));
        out.add(j, f, g(&blk.tj));
        if keep_ledger {
            led[k] = PairLedger {
                damp: g(&blk.damp),
                ts: g(&blk.ts),
                roll: g(&blk.ra),
            };
        }
        sums.u_n += blk.u_n[l];
        sums.u_t += blk.u_t[l];
        sums.u_r += blk.u_r[l];
    }
}

/// True when a particle of radius `r` moving as `s` goes faster than `sqrt(v2)` at its
/// centre or at its rim.
#[inline]
fn faster(s: &Side, r: f64, v2: f64) -> bool {
    norm2(s.v) > v2 || norm2(s.w) * r * r > v2
}

/// The elastic energies (normal, tangential, rolling) a touching pair at rest holds, J:
/// the same springs the block kernel evaluates, read from the pair's history without
/// advancing it. Used for pairs of sleeping grains, whose contacts are not evaluated; a
/// pure function of state that does not change while both sleep.
fn frozen_energy(
    p: &crate::engine::material::PairParams,
    a: &[f64; 4],
    b: &[f64; 4],
    h: &ContactHistory,
) -> (f64, f64, f64) {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let delta = a[3] + b[3] - norm2(d).sqrt();
    if delta <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    let r_eff = a[3] * b[3] / (a[3] + b[3]);
    let sqrt_rd = (r_eff * delta).sqrt();
    let u_n = 8.0 / 15.0 * p.e_star * sqrt_rd * delta * delta;
    let s_t = 8.0 * p.g_star * sqrt_rd;
    let u_t = 0.5 * s_t * norm2(h.xi);
    let u_r = if p.rolling == crate::engine::material::RollingModel::SpringDashpot {
        let mu_r = p.mu_r * p.rolling_arm;
        let f_el = 4.0 / 3.0 * p.e_star * sqrt_rd * delta;
        let k_r = 2.25 * (f_el / delta) * mu_r * mu_r * r_eff * r_eff;
        if k_r > 0.0 {
            0.5 * norm2(h.roll) / k_r
        } else {
            0.0
        }
    } else {
        0.0
    };
    (u_n, u_t, u_r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::contact::Histories;

    /// The vectorised distance test (AVX2, where the CPU has it) finds the
    /// same touching entries in the same order, and ends the same parted histories, as the
    /// scalar loop does, on entries that touch, part, coincide and stand apart, with a
    /// partial last group.
    #[test]
    fn vectorised_touching_equals_the_scalar_loop() {
        let mut next = crate::engine::test_rng::uniform(0x2545_f491_4f6c_dd1d);
        let n = 61;
        let mut xr: Vec<[f64; 4]> = (0..n)
            .map(|_| {
                [
                    next() * 0.01,
                    next() * 0.01,
                    next() * 0.01,
                    0.001 + 0.002 * next(),
                ]
            })
            .collect();
        // Two coincident centres: apart by the rule, however large the radii.
        xr[7] = xr[3];
        let ne = 4 * 53 + 3;
        let own: Vec<u32> = (0..ne).map(|k| (k * n / ne) as u32).collect();
        let jl: Vec<u32> = (0..ne)
            .map(|k| {
                if k == 40 {
                    7
                } else {
                    ((k * 29 + 11) % n) as u32
                }
            })
            .collect();
        let own = {
            let mut o = own;
            o[40] = 3;
            o
        };
        let touch0: Vec<u8> = (0..ne)
            .map(|k| [0, TOUCH, OFFSET, TOUCH | OFFSET][k % 4])
            .collect();
        let mut runs = Vec::new();
        for fast in [true, false] {
            let mut hs = Histories::new(ne);
            for e in 0..ne {
                let off = [0.0, 1e-6, f64::INFINITY][e % 3];
                hs.set(
                    e,
                    ContactHistory {
                        xi: [1.0, 2.0, e as f64],
                        roll: [3.0, 4.0, 5.0],
                        offset: off,
                    },
                );
            }
            let mut touch = touch0.clone();
            let mut cand = vec![0u64; ne];
            let cnt = {
                let mut hist = hs.split_at_ends(&[ne]).pop().unwrap();
                if fast {
                    touching(&xr, &jl, &own, &mut touch, &mut hist, &mut cand)
                } else {
                    touching_from(&xr, &jl, &own, &mut touch, &mut hist, &mut cand, 0, 0)
                }
            };
            let hist: Vec<String> = (0..ne).map(|e| format!("{:?}", hs.get(e))).collect();
            runs.push((cand[..cnt].to_vec(), touch, hist));
        }
        let (fast, slow) = (&runs[0], &runs[1]);
        assert!(
            slow.0.len() > ne / 10 && slow.0.len() < ne * 9 / 10,
            "the scene mixes touching and apart entries: {} of {ne} touch",
            slow.0.len()
        );
        assert!(
            !slow.0.iter().any(|&c| c & 0xffff_ffff == 40),
            "coincident centres touch"
        );
        assert_eq!(fast.0, slow.0, "touching entries");
        assert_eq!(fast.1, slow.1, "touch states");
        assert_eq!(fast.2, slow.2, "histories");
    }
}
