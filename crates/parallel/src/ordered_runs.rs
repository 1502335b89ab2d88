//! Independent jobs on a pool, their results taken in job order.
//!
//! Workers take the next job from a shared counter, so jobs start in order and finish nearly
//! in order; the calling thread buffers results that finish early and hands on the contiguous
//! prefix. What the caller sees is therefore always the first results, in order, whatever the
//! thread count; and since every job before a failed one has started, the error reported is
//! that of the first failing job in job order, also whatever the thread count.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `work(k)` for `k` in `0..count` on `pool` and hands each result to `take(k, result)`
/// on the calling thread, in order `k = 0, 1, …`.
///
/// `work` returns `Ok(None)` when it was interrupted midway. No new job starts once `cancel`
/// is set, a job was interrupted, or a job failed; the results before are still taken.
/// Returns the number taken (`count` unless interrupted), or the first failing job's error
/// (or `take`'s).
pub fn run_in_order<T: Send, E: Send>(
    pool: &rayon::ThreadPool,
    count: usize,
    cancel: &AtomicBool,
    work: &(dyn Fn(usize) -> Result<Option<T>, E> + Sync),
    take: &mut dyn FnMut(usize, T) -> Result<(), E>,
) -> Result<usize, E> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Result<Option<T>, E>)>();
    let mut taken = 0;
    let mut failure: Option<(usize, E)> = None;
    let mut take_failure: Option<E> = None;
    std::thread::scope(|scope| {
        let (next, stop) = (&next, &stop);
        scope.spawn(move || {
            let tx = tx;
            pool.broadcast(|_| loop {
                if stop.load(Ordering::Relaxed) || cancel.load(Ordering::Relaxed) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= count {
                    break;
                }
                if tx.send((k, work(k))).is_err() {
                    break;
                }
            });
            // `tx` drops here: the loop below ends once every worker has finished.
        });
        let mut pending: BTreeMap<usize, T> = BTreeMap::new();
        for (k, result) in rx {
            match result {
                Ok(Some(t)) => {
                    pending.insert(k, t);
                }
                Ok(None) => stop.store(true, Ordering::Relaxed),
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    if failure.as_ref().is_none_or(|(j, _)| k < *j) {
                        failure = Some((k, e));
                    }
                }
            }
            while let Some(t) = pending.remove(&taken) {
                if let Err(e) = take(taken, t) {
                    take_failure = Some(e);
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                taken += 1;
            }
        }
    });
    match (take_failure, failure) {
        (Some(e), _) | (None, Some((_, e))) => Err(e),
        (None, None) => Ok(taken),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::thread_pool;

    /// Jobs that finish out of order (later ones sooner) still come out in order.
    #[test]
    fn results_come_in_job_order_for_any_thread_count() {
        for threads in [1, 2, 4] {
            let (pool, _) = thread_pool(Some(threads), "test").unwrap();
            let work = |k: usize| -> Result<Option<usize>, String> {
                std::thread::sleep(std::time::Duration::from_micros(((40 - k) * 50) as u64));
                Ok(Some(k * k))
            };
            let mut seen = Vec::new();
            let n = run_in_order(&pool, 40, &AtomicBool::new(false), &work, &mut |k, v| {
                seen.push((k, v));
                Ok(())
            })
            .unwrap();
            assert_eq!(n, 40);
            let expected: Vec<(usize, usize)> = (0..40).map(|k| (k, k * k)).collect();
            assert_eq!(seen, expected, "{threads} threads");
        }
    }

    /// Two failing jobs: the first in job order is the error, and every result before it is
    /// taken.
    #[test]
    fn the_first_failing_job_is_the_error() {
        for threads in [1, 2, 4] {
            let (pool, _) = thread_pool(Some(threads), "test").unwrap();
            let work = |k: usize| -> Result<Option<usize>, String> {
                match k {
                    // The later failure comes back first.
                    17 => {
                        std::thread::sleep(std::time::Duration::from_millis(20));
                        Err("job 17".into())
                    }
                    18 => Err("job 18".into()),
                    _ => Ok(Some(k)),
                }
            };
            let mut seen = Vec::new();
            let e = run_in_order(&pool, 40, &AtomicBool::new(false), &work, &mut |k, _| {
                seen.push(k);
                Ok(())
            })
            .unwrap_err();
            assert_eq!(e, "job 17", "{threads} threads");
            assert_eq!(seen, (0..17).collect::<Vec<_>>());
        }
    }

    #[test]
    fn an_interrupted_job_stops_the_rest_and_keeps_the_prefix() {
        let (pool, _) = thread_pool(Some(1), "test").unwrap();
        let work = |k: usize| -> Result<Option<usize>, String> { Ok((k != 5).then_some(k)) };
        let mut seen = Vec::new();
        let n = run_in_order(&pool, 40, &AtomicBool::new(false), &work, &mut |k, _| {
            seen.push(k);
            Ok(())
        })
        .unwrap();
        assert_eq!(n, 5);
        assert_eq!(seen, vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_set_cancel_flag_starts_nothing() {
        let (pool, _) = thread_pool(Some(2), "test").unwrap();
        let work = |_: usize| -> Result<Option<usize>, String> { panic!("no job may start") };
        let n = run_in_order(&pool, 10, &AtomicBool::new(true), &work, &mut |_, _| Ok(())).unwrap();
        assert_eq!(n, 0);
    }
}
