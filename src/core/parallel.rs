//! Independent runs spread over threads, merged in run order.
//!
//! Every many-run experiment in eppo draws run `r` from its own random stream
//! (see [`crate::numerics::random::stream`]), so runs are independent and their results
//! do not depend on which thread computes them. [`fold_runs`] computes
//! `f(0), f(1), …, f(n−1)` on up to `threads` threads and feeds them, in run
//! order, to a fold on the calling thread. Any reduction done in that order (a
//! Welford mean, a sum) is then the same floating-point computation as the
//! serial loop: bit-identical results for every thread count.
//!
//! Natively (with the default `parallel` feature) the threads are scoped
//! standard-library threads claiming runs in order; without the feature, and on
//! wasm32 (one thread per wasm instance), the same function is a plain serial
//! loop, and the page parallelises across Web Workers instead (`www/pool.js`).

use crate::Error;
use std::sync::atomic::{AtomicBool, Ordering};

/// A map stopped before every run was done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("cancelled")
    }
}

impl std::error::Error for Cancelled {}

/// How a many-run experiment executes: on how many threads, who is told of
/// each finished run, and a flag that stops it. Every experiment's one `run`
/// takes it (argmin's `Executor` with its observers is the model):
///
/// ```
/// use eppo::core::parallel::Execution;
/// use std::sync::atomic::AtomicBool;
///
/// let stop = AtomicBool::new(false);
/// let mut seen = 0;
/// let mut exec = Execution::new()
///     .threads(2)
///     .observe(|done| seen = done)
///     .cancel_on(&stop);
/// assert!(exec.report(1));
/// drop(exec);
/// assert_eq!(seen, 1);
/// ```
pub struct Execution<'a> {
    threads: usize,
    observer: Option<Box<dyn FnMut(usize) + 'a>>,
    cancel: Option<&'a AtomicBool>,
}

impl Default for Execution<'_> {
    fn default() -> Self {
        Execution::new()
    }
}

impl std::fmt::Debug for Execution<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Execution")
            .field("threads", &self.threads)
            .field("observed", &self.observer.is_some())
            .field("cancelled", &self.is_cancelled())
            .finish()
    }
}

impl<'a> Execution<'a> {
    /// One thread, no observer, no cancel flag.
    pub fn new() -> Self {
        Execution {
            threads: 1,
            observer: None,
            cancel: None,
        }
    }

    /// On `threads` threads (0: all cores; wasm32 always runs serially).
    /// The results are the same bits for every count.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// Calls `observer(done)` on the calling thread after each finished run,
    /// in run order.
    pub fn observe(mut self, observer: impl FnMut(usize) + 'a) -> Self {
        self.observer = Some(Box::new(observer));
        self
    }

    /// Stops once `flag` is set (by the observer or another thread): no run
    /// starts after that, and the experiment returns [`Error::Cancelled`].
    pub fn cancel_on(mut self, flag: &'a AtomicBool) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// The threads asked for (0 for all cores).
    ///
    /// # Errors
    /// A count outside [`crate::core::ranges::THREADS`].
    pub fn thread_count(&self) -> Result<usize, Error> {
        crate::core::ranges::THREADS.check(self.threads)
    }

    /// Whether the cancel flag is set.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Tells the observer that `done` runs have finished, and whether to go on.
    pub fn report(&mut self, done: usize) -> bool {
        if let Some(observe) = self.observer.as_mut() {
            observe(done);
        }
        !self.is_cancelled()
    }
}

/// The number of threads `threads` asks for: itself, or all cores for 0.
pub fn resolve_threads(threads: usize) -> usize {
    if threads > 0 {
        threads
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// Feeds `f(0), …, f(n−1)` in run order to `fold` on the calling thread,
/// computing them on `threads` threads (0: all cores; the calling thread is
/// one of them, folding between its runs): a pipeline, with no pause of the
/// workers between groups of runs. A worker starts run `r` only once `r < folded + threads ·
/// block_per_thread` (`folded` the runs folded so far), so that at most that
/// many results wait at once; results that arrive ahead of their turn wait in
/// a reorder buffer. `fold(run, result)` returning `false` cancels (also after
/// the last run, as the serial progress callbacks always did): no run starts
/// after that.
///
/// # Errors
/// [`Cancelled`] when `fold` returned `false` before the last run.
pub fn fold_runs<T, F, G>(
    n: usize,
    threads: usize,
    block_per_thread: usize,
    f: F,
    mut fold: G,
) -> Result<(), Cancelled>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
    G: FnMut(usize, T) -> bool,
{
    // One thread, wasm32 (one thread per instance) or no `parallel` feature: the serial loop.
    #[cfg(all(feature = "parallel", not(target_arch = "wasm32")))]
    {
        let threads = resolve_threads(threads).min(n);
        if threads > 1 {
            let window = threads * block_per_thread.max(1);
            return pipeline::fold(n, threads, window, &f, fold);
        }
    }
    #[cfg(any(not(feature = "parallel"), target_arch = "wasm32"))]
    let _ = (threads, block_per_thread);
    for r in 0..n {
        if !fold(r, f(r)) {
            return Err(Cancelled);
        }
    }
    Ok(())
}

/// As [`fold_runs`] for runs that can fail: `fold` sees the values in run
/// order, and the first error in run order stops the fold.
///
/// # Errors
/// That first error, or [`Error::Cancelled`] when `fold` returned `false`.
pub fn try_fold_runs<T, F, G>(
    n: usize,
    threads: usize,
    block_per_thread: usize,
    f: F,
    mut fold: G,
) -> Result<(), Error>
where
    T: Send,
    F: Fn(usize) -> Result<T, Error> + Sync,
    G: FnMut(usize, T) -> bool,
{
    let mut failed = None;
    let outcome = fold_runs(n, threads, block_per_thread, f, |r, result| match result {
        Ok(t) => fold(r, t),
        Err(e) => {
            failed = Some(e);
            false
        }
    });
    match (failed, outcome) {
        (Some(e), _) => Err(e),
        (None, Err(Cancelled)) => Err(Error::Cancelled),
        (None, Ok(())) => Ok(()),
    }
}

/// The native pipeline of [`fold_runs`]: the calling thread and `threads − 1`
/// scoped workers claim runs in order from a shared counter; the workers send
/// `(run, result)` to the calling thread, which between its own runs folds
/// whatever has arrived, in run order. No thread waits for a block to end,
/// and none is woken per result (the calling thread looks at the channel
/// between its runs and only blocks on it when it has nothing to run).
#[cfg(all(feature = "parallel", not(target_arch = "wasm32")))]
mod pipeline {
    use super::Cancelled;
    use std::collections::BTreeMap;
    use std::sync::{mpsc, Condvar, Mutex, MutexGuard, PoisonError};

    /// What the threads share.
    struct Claims {
        /// The next run to start.
        next: usize,
        /// Runs folded so far.
        folded: usize,
        /// The fold said stop (or ended): start nothing more.
        stop: bool,
    }

    /// What a claim found.
    enum Claim {
        Run(usize),
        /// The window is full: the fold must catch up first.
        Full,
        Done,
    }

    struct Shared {
        claims: Mutex<Claims>,
        turn: Condvar,
        n: usize,
        window: usize,
    }

    impl Shared {
        // A worker that panicked poisons nothing that matters here: the scope
        // re-raises its panic when it joins.
        fn lock(&self) -> MutexGuard<'_, Claims> {
            self.claims.lock().unwrap_or_else(PoisonError::into_inner)
        }
        fn try_claim(&self, c: &mut Claims) -> Claim {
            if c.stop || c.next >= self.n {
                Claim::Done
            } else if c.next < c.folded + self.window {
                c.next += 1;
                Claim::Run(c.next - 1)
            } else {
                Claim::Full
            }
        }
        /// A worker's claim: waits while the window is full.
        fn claim(&self) -> Option<usize> {
            let mut c = self.lock();
            loop {
                match self.try_claim(&mut c) {
                    Claim::Run(r) => return Some(r),
                    Claim::Done => return None,
                    Claim::Full => c = self.turn.wait(c).unwrap_or_else(PoisonError::into_inner),
                }
            }
        }
        /// Records `folded` runs folded (and `stop`), waking waiting workers.
        fn folded(&self, folded: usize, stop: bool) {
            let mut c = self.lock();
            c.folded = folded;
            c.stop |= stop;
            drop(c);
            self.turn.notify_all();
        }
    }

    pub(super) fn fold<T: Send>(
        n: usize,
        threads: usize,
        window: usize,
        f: &(impl Fn(usize) -> T + Sync),
        mut fold: impl FnMut(usize, T) -> bool,
    ) -> Result<(), Cancelled> {
        let shared = Shared {
            claims: Mutex::new(Claims {
                next: 0,
                folded: 0,
                stop: false,
            }),
            turn: Condvar::new(),
            n,
            window,
        };
        let shared = &shared;
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            for _ in 1..threads {
                let tx = tx.clone();
                s.spawn(move || {
                    while let Some(r) = shared.claim() {
                        if tx.send((r, f(r))).is_err() {
                            return;
                        }
                    }
                });
            }
            drop(tx);
            let mut early = BTreeMap::new();
            let mut want = 0;
            // Folds the results that are next in run order; false once the
            // fold said stop.
            let mut catch_up = |early: &mut BTreeMap<usize, T>, want: &mut usize| {
                let before = *want;
                let mut go_on = true;
                while go_on {
                    let Some(t) = early.remove(want) else { break };
                    go_on = fold(*want, t);
                    *want += 1;
                }
                if *want > before || !go_on {
                    shared.folded(*want, !go_on);
                }
                go_on
            };
            loop {
                while let Ok((r, t)) = rx.try_recv() {
                    early.insert(r, t);
                }
                if !catch_up(&mut early, &mut want) {
                    return Err(Cancelled);
                }
                let claim = {
                    let mut c = shared.lock();
                    shared.try_claim(&mut c)
                };
                match claim {
                    Claim::Run(r) => {
                        early.insert(r, f(r));
                    }
                    // Wait for a worker's result (none left: a worker
                    // panicked, which the scope re-raises).
                    Claim::Full | Claim::Done if want < n => match rx.recv() {
                        Ok((r, t)) => {
                            early.insert(r, t);
                        }
                        Err(_) => break,
                    },
                    Claim::Full | Claim::Done => break,
                }
            }
            shared.folded(want, true);
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use std::sync::atomic::AtomicUsize;

    #[test]
    fn results_come_back_in_run_order_for_any_thread_count() {
        for threads in [1, 2, 3, 0] {
            let mut v = Vec::new();
            fold_runs(
                37,
                threads,
                2,
                |r| r * r,
                |_, x| {
                    v.push(x);
                    true
                },
            )
            .unwrap();
            assert_eq!(v, (0..37).map(|r| r * r).collect::<Vec<_>>());
        }
    }

    #[test]
    fn a_cancelled_fold_says_so() {
        let mut seen = Vec::new();
        let r = fold_runs(
            10,
            2,
            1,
            |r| r,
            |r, _| {
                seen.push(r);
                r < 3
            },
        );
        assert_eq!(r, Err(Cancelled));
        assert_eq!(seen, [0, 1, 2, 3]);
    }

    #[test]
    fn fold_sees_every_run_in_order_across_blocks() {
        let mut seen = Vec::new();
        fold_runs(
            23,
            2,
            3,
            |r| 2 * r,
            |r, t| {
                seen.push((r, t));
                true
            },
        )
        .unwrap();
        assert_eq!(seen, (0..23).map(|r| (r, 2 * r)).collect::<Vec<_>>());
    }

    #[test]
    fn a_cancelled_fold_computes_no_block_after() {
        let calls = AtomicUsize::new(0);
        let r = fold_runs(
            100,
            2,
            1,
            |r| {
                calls.fetch_add(1, Ordering::Relaxed);
                r
            },
            |r, _| r < 3,
        );
        assert_eq!(r, Err(Cancelled));
        // A window of 2 runs: run r starts once r < folded + 2, so nothing
        // after run 4 (which may start once 0, 1 and 2 are folded) starts.
        assert!((4..=5).contains(&calls.load(Ordering::Relaxed)));
    }

    #[test]
    fn no_run_starts_more_than_a_window_ahead_of_the_fold() {
        // Run 0 is slow, so the others pile up behind it unless held back.
        let folded = AtomicUsize::new(0);
        let ahead = AtomicUsize::new(0);
        fold_runs(
            40,
            3,
            2,
            |r| {
                ahead.fetch_max(r - folded.load(Ordering::SeqCst), Ordering::SeqCst);
                if r == 0 {
                    std::thread::sleep(std::time::Duration::from_millis(20));
                }
                r
            },
            |r, t| {
                assert_eq!(r, t);
                folded.fetch_add(1, Ordering::SeqCst);
                true
            },
        )
        .unwrap();
        assert_eq!(folded.load(Ordering::SeqCst), 40);
        // A window of 3 threads × 2 runs: r < folded + 6.
        assert!(ahead.load(Ordering::SeqCst) < 6);
    }
}
