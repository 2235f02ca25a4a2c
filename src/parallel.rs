//! Independent runs spread over threads, merged in run order.
//!
//! Every many-run experiment in eppo draws run `r` from its own random stream
//! (see [`crate::sampling::stream`]), so runs are independent and their results
//! do not depend on which thread computes them. [`map_runs`] computes
//! `f(0), f(1), …, f(n−1)` on up to `threads` threads and returns them in run
//! order; [`fold_runs`] feeds them, in run order, to a fold on the calling
//! thread. Any reduction done in that order (a Welford mean, a sum) is then the
//! same floating-point computation as the serial loop: bit-identical results for
//! every thread count.
//!
//! Natively the threads are a rayon pool of the requested size; on wasm32 (one
//! thread per wasm instance) the same functions are a plain serial loop, and the
//! page parallelises across Web Workers instead (`www/pool.js`).

use crate::Error;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A map stopped before every run was done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("cancelled")
    }
}

impl std::error::Error for Cancelled {}

/// Progress and cancellation shared between the runs and whoever watches
/// them (another thread may poll [`Control::done`] and call [`Control::cancel`]).
#[derive(Debug, Default)]
pub struct Control {
    done: AtomicUsize,
    cancelled: AtomicBool,
}

impl Control {
    /// Runs finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
    /// Asks the map to stop: runs not yet started are skipped and the map
    /// returns [`Cancelled`].
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::Relaxed);
    }
    /// Whether [`Control::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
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

/// `[f(0), …, f(n−1)]`, computed on `threads` threads (0: all cores), in run
/// order. `control` counts finished runs and can cancel the map.
///
/// # Errors
/// [`Cancelled`] when `control` was cancelled before every run finished.
pub fn map_runs<T, F>(
    n: usize,
    threads: usize,
    control: &Control,
    f: F,
) -> Result<Vec<T>, Cancelled>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
{
    map_range(0..n, threads, control, &f)
}

/// Feeds `f(0), …, f(n−1)` in run order to `fold` on the calling thread,
/// computing them `threads` at a time (0: all cores) in blocks of about
/// `block_per_thread` runs per thread, so that at most one block of results
/// is held at once. `fold(run, result)` returning `false` cancels (also after
/// the last run, as the serial progress callbacks always did).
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
    let block = resolve_threads(threads).max(1) * block_per_thread.max(1);
    let control = Control::default();
    let mut start = 0;
    while start < n {
        let end = (start + block).min(n);
        let results = map_range(start..end, threads, &control, &f)?;
        for (r, t) in (start..end).zip(results) {
            if !fold(r, t) {
                return Err(Cancelled);
            }
        }
        start = end;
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

/// One run, unless cancelled.
fn one<T>(r: usize, control: &Control, f: &impl Fn(usize) -> T) -> Option<T> {
    if control.is_cancelled() {
        return None;
    }
    let t = f(r);
    control.done.fetch_add(1, Ordering::Relaxed);
    Some(t)
}

#[cfg(not(target_arch = "wasm32"))]
fn map_range<T, F>(
    runs: std::ops::Range<usize>,
    threads: usize,
    control: &Control,
    f: &F,
) -> Result<Vec<T>, Cancelled>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
{
    use rayon::prelude::*;
    let threads = resolve_threads(threads);
    let out: Vec<Option<T>> = if threads == 1 || runs.len() < 2 {
        runs.map(|r| one(r, control, f)).collect()
    } else {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|_| Cancelled);
        match pool {
            // `collect` on an indexed parallel iterator keeps the input order.
            Ok(pool) => pool.install(|| {
                runs.into_par_iter()
                    .with_max_len(1)
                    .map(|r| one(r, control, f))
                    .collect()
            }),
            // No threads to be had: the serial loop gives the same results.
            Err(_) => runs.map(|r| one(r, control, f)).collect(),
        }
    };
    out.into_iter().collect::<Option<Vec<T>>>().ok_or(Cancelled)
}

#[cfg(target_arch = "wasm32")]
fn map_range<T, F>(
    runs: std::ops::Range<usize>,
    _threads: usize,
    control: &Control,
    f: &F,
) -> Result<Vec<T>, Cancelled>
where
    F: Fn(usize) -> T,
{
    runs.map(|r| one(r, control, f))
        .collect::<Option<Vec<T>>>()
        .ok_or(Cancelled)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_run_order_for_any_thread_count() {
        for threads in [1, 2, 3, 0] {
            let c = Control::default();
            let v = map_runs(37, threads, &c, |r| r * r).unwrap();
            assert_eq!(v, (0..37).map(|r| r * r).collect::<Vec<_>>());
            assert_eq!(c.done(), 37);
        }
    }

    #[test]
    fn a_cancelled_map_says_so() {
        let c = Control::default();
        c.cancel();
        assert_eq!(map_runs(5, 2, &c, |r| r), Err(Cancelled));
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
}
