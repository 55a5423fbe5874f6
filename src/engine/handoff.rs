//! One fork per step: the step's tasks in a fixed list that the pool's threads take in
//! order, and the slots through which a task hands its results to the later tasks that
//! read them.
//!
//! A fork-join per stage leaves a thread idle at every join (the tail of the last chunk,
//! and the wake-up of the sleeping thread at the next fork); here a thread that runs out of
//! one stage's chunks goes on to the next stage's, waiting only where a result it reads is
//! still being made. What each task computes does not depend on who runs it or when, so
//! the bits do not depend on the number of threads.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};

const EMPTY: u8 = 0;
const CLAIMED: u8 = 1;
const READY: u8 = 2;
/// The task filling the slot panicked: its readers panic too instead of waiting forever.
const FAILED: u8 = 3;

/// Values each made once, by one task, and read by any task once made.
pub(super) struct Handoff<T> {
    cells: Vec<UnsafeCell<T>>,
    state: Vec<AtomicU8>,
}

// SAFETY: a cell is written only through `fill`, which one caller alone can enter (the state
// goes from EMPTY to CLAIMED once), and read only through `wait`/`get` once its state is
// READY, which `fill` sets (Release, paired with the readers' Acquire) after its last write
// and which never changes back. So a `&mut T` never coexists with a `&T` of the same cell:
// values move between threads (Send) and are read from several at once (Sync).
unsafe impl<T: Send + Sync> Sync for Handoff<T> {}

impl<T> Handoff<T> {
    pub(super) fn new(values: impl IntoIterator<Item = T>) -> Self {
        let cells: Vec<UnsafeCell<T>> = values.into_iter().map(UnsafeCell::new).collect();
        let state = (0..cells.len()).map(|_| AtomicU8::new(EMPTY)).collect();
        Self { cells, state }
    }

    /// Runs `f` on value `i` and publishes it. Panics if value `i` was filled before.
    pub(super) fn fill<R>(&self, i: usize, f: impl FnOnce(&mut T) -> R) -> R {
        let claimed =
            self.state[i].compare_exchange(EMPTY, CLAIMED, Ordering::Acquire, Ordering::Relaxed);
        assert!(claimed.is_ok(), "handoff slot {i} filled twice");
        // Marks the slot failed if `f` unwinds, so that no reader waits for it forever.
        struct Failed<'a>(&'a AtomicU8);
        impl Drop for Failed<'_> {
            fn drop(&mut self) {
                self.0.store(FAILED, Ordering::Release);
            }
        }
        let guard = Failed(&self.state[i]);
        // SAFETY: this caller alone moved the state out of EMPTY, and readers wait for READY.
        let r = f(unsafe { &mut *self.cells[i].get() });
        std::mem::forget(guard);
        self.state[i].store(READY, Ordering::Release);
        r
    }

    /// Value `i` once made, waiting for it if another thread is making it.
    ///
    /// Call it only for a value whose task comes earlier in the [`run_in_order`] list than
    /// the caller's: that task has been taken by a running thread, so the wait ends.
    pub(super) fn wait(&self, i: usize) -> &T {
        let mut spins = 0u32;
        loop {
            match self.state[i].load(Ordering::Acquire) {
                READY => break,
                FAILED => panic!("the task making handoff slot {i} failed"),
                _ => {}
            }
            spins += 1;
            if spins < 64 {
                std::hint::spin_loop();
            } else {
                // More threads than cores (several instances side by side): let the one
                // making the value run.
                std::thread::yield_now();
            }
        }
        // SAFETY: READY is final and set after the value's last write.
        unsafe { &*self.cells[i].get() }
    }

    /// The values, all made (panics otherwise: a task was skipped).
    pub(super) fn into_inner(self) -> Vec<T> {
        for (i, s) in self.state.iter().enumerate() {
            assert_eq!(
                s.load(Ordering::Acquire),
                READY,
                "handoff slot {i} not made"
            );
        }
        self.cells.into_iter().map(UnsafeCell::into_inner).collect()
    }
}

/// Runs `task(0)`, `task(1)`, ... `task(len - 1)` on the current rayon pool, each once;
/// the threads take them in order of index. A task may wait (by [`Handoff::wait`]) for the
/// results of tasks before it, never after it: those are all taken by running threads, so
/// every wait ends. With one thread the tasks run in order on the caller's.
pub(super) fn run_in_order(len: usize, task: impl Fn(usize) + Sync) {
    let next = AtomicUsize::new(0);
    let work = || loop {
        let t = next.fetch_add(1, Ordering::Relaxed);
        if t >= len {
            break;
        }
        task(t);
    };
    let helpers = rayon::current_num_threads().min(len).saturating_sub(1);
    if helpers == 0 {
        work();
        return;
    }
    rayon::scope(|s| {
        for _ in 0..helpers {
            s.spawn(|_| work());
        }
        work();
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_tasks_read_what_earlier_ones_made_on_any_number_of_threads() {
        // Task t < n makes t^2; task n + t sums the squares up to t, waiting for them.
        let n = 200;
        for threads in [1, 2, 4] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let squares = Handoff::new(vec![0u64; n]);
            let sums = Handoff::new(vec![0u64; n]);
            pool.install(|| {
                run_in_order(2 * n, |t| {
                    if t < n {
                        squares.fill(t, |v| *v = (t * t) as u64);
                    } else {
                        let k = t - n;
                        sums.fill(k, |v| *v = (0..=k).map(|i| *squares.wait(i)).sum());
                    }
                })
            });
            let sums = sums.into_inner();
            for (k, s) in sums.iter().enumerate() {
                let k = k as u64;
                assert_eq!(*s, k * (k + 1) * (2 * k + 1) / 6, "{threads} threads");
            }
        }
    }

    #[test]
    fn a_failed_task_fails_its_readers_instead_of_hanging_them() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let made = Handoff::new(vec![0u32; 1]);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            pool.install(|| {
                run_in_order(2, |t| {
                    if t == 0 {
                        made.fill(0, |_| panic!("task 0 fails"));
                    } else {
                        let _ = made.wait(0);
                    }
                })
            })
        }));
        assert!(r.is_err());
    }

    #[test]
    #[should_panic(expected = "filled twice")]
    fn a_slot_is_filled_once() {
        let h = Handoff::new(vec![0u8; 1]);
        h.fill(0, |v| *v = 1);
        h.fill(0, |v| *v = 2);
    }
}
