//! A parallel loop over chunks that keeps each thread on its own end of the particles.
//!
//! Rayon's splitting hands a thread different chunks from one pass to the next, so each
//! pass finds its particles in the other core's cache. Here the calling thread takes the
//! chunks from the front and the pool's other threads from the back until they meet: the
//! split follows the work as it goes, and each thread keeps to the same end of the particles
//! from one pass to the next (the one-rank-per-core layout of an MPI code, without its fixed
//! domains). What each chunk computes does not depend on who runs it or when, so the bits
//! do not depend on the number of threads.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// Runs `task(t, &mut items[t])` for every item on the current rayon pool, each once, the
/// calling thread from the front and the others from the back. The items (a chunk's slices
/// and its results) come back in order.
pub(super) fn run_two_ended<T: Send>(items: Vec<T>, task: impl Fn(usize, &mut T) + Sync) -> Vec<T> {
    let len = items.len();
    assert!(len < u32::MAX as usize);
    // Each item is taken by one thread once; the lock is never contended, and costs a few
    // nanoseconds against a chunk's tens of microseconds.
    let items: Vec<Mutex<T>> = items.into_iter().map(Mutex::new).collect();
    // Next front item in the low half, one past the last back item in the high half.
    let ends = AtomicU64::new((len as u64) << 32);
    let take = |front: bool| loop {
        let cur = ends.load(Ordering::Relaxed);
        let (f, b) = (cur & 0xffff_ffff, cur >> 32);
        if f >= b {
            return None;
        }
        let (t, new) = if front {
            (f, cur + 1)
        } else {
            (b - 1, cur - (1 << 32))
        };
        if ends
            .compare_exchange_weak(cur, new, Ordering::Relaxed, Ordering::Relaxed)
            .is_ok()
        {
            return Some(t as usize);
        }
    };
    let work = |front: bool| {
        while let Some(t) = take(front) {
            let mut item = items[t].lock().expect("a chunk task panicked");
            task(t, &mut item);
        }
    };
    let helpers = rayon::current_num_threads().min(len).saturating_sub(1);
    if helpers == 0 {
        work(true);
    } else {
        rayon::scope(|s| {
            for _ in 0..helpers {
                s.spawn(|_| work(false));
            }
            work(true);
        });
    }
    items
        .into_iter()
        .map(|m| m.into_inner().expect("a chunk task panicked"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_is_worked_once_and_comes_back_in_order() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for len in [0usize, 1, 2, 7, 200] {
                let items: Vec<(usize, u32)> = (0..len).map(|t| (t, 0)).collect();
                let out = pool.install(|| {
                    run_two_ended(items, |t, item| {
                        assert_eq!(item.0, t);
                        item.1 += 1;
                    })
                });
                assert_eq!(out.len(), len);
                for (t, item) in out.iter().enumerate() {
                    assert_eq!(*item, (t, 1), "{threads} threads, {len} items");
                }
            }
        }
    }

    #[test]
    fn with_two_threads_the_caller_takes_the_front() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let out = pool.install(|| {
            let me = rayon::current_thread_index();
            run_two_ended(vec![None; 64], |_, item| {
                std::thread::sleep(std::time::Duration::from_micros(200));
                *item = Some(rayon::current_thread_index() == me);
            })
        });
        let mine: Vec<bool> = out.into_iter().map(Option::unwrap).collect();
        // The caller's items are a prefix: once the other thread's begin, the caller's end.
        // (Either may have taken all of them, if the other was descheduled meanwhile.)
        let first_other = mine.iter().position(|m| !m).unwrap_or(mine.len());
        assert!(mine[first_other..].iter().all(|m| !m), "{mine:?}");
    }
}
