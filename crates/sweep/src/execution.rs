//! Parallel execution: the runs go to a rayon pool, the rows come out in run order.
//!
//! Workers take the next run from a shared counter, so runs start in order and finish nearly
//! in order; the calling thread buffers rows that finish early and writes the contiguous
//! prefix, flushing after each write. The output is therefore always the first rows of the
//! run list — whole rows, in order — whatever the thread count, and an interrupted sweep
//! loses at most the runs that were in flight. Each run is simulated independently of every
//! other (its own scenario, population and integrator), so its row does not depend on which
//! thread ran it or when.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use super::csv_row;
use super::error::SweepError;
use super::run_setup::RunCheck;
use super::sweep_file::SweepFile;
use stopgo_sim::observer::{EndReason, Observer};

/// What the written rows say, counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    /// Rows written (all runs asked for, unless interrupted).
    pub written: usize,
    /// Runs with a collision.
    pub collided: usize,
    /// Runs whose state blew up (`end` = `non_finite`).
    pub non_finite: usize,
}

/// A finished run's row.
struct Finished {
    row: String,
    collided: bool,
    non_finite: bool,
}

/// Simulates run `run` with no trajectory output; `None` when `cancel` stopped it midway.
fn simulate(
    sweep: &SweepFile,
    run: usize,
    check: &RunCheck,
    cancel: &AtomicBool,
) -> Result<Option<Finished>, SweepError> {
    let failed = |message: String| SweepError::RunFailed { run, message };
    let setup = sweep.setup(run)?;
    let mut summary = setup
        .prepared
        .summary_observer()
        .map_err(|e| failed(e.to_string()))?;
    let mut sim = setup
        .prepared
        .simulation()
        .map_err(|e| failed(e.to_string()))?;
    let end = {
        let mut observers: [&mut dyn Observer; 1] = [&mut summary];
        sim.run(&mut observers, cancel)
            .map_err(|e| failed(e.to_string()))?
    };
    match end.reason {
        EndReason::Interrupted => return Ok(None),
        // Not an interruption: the run failed (exit status 1), and the rows before it stay in
        // the partial file for --resume. (The summary writes nothing, so `run` reports such a
        // failure as an error first; this keeps the two apart should a row sink come.)
        EndReason::OutputFailed { message } => return Err(failed(message)),
        _ => {}
    }
    let s = summary
        .into_summary()
        .ok_or_else(|| failed("the run produced no summary".into()))?;
    Ok(Some(Finished {
        row: csv_row::row(sweep, run, &s, check.n_star, setup.penetration_cavs),
        collided: s.collided,
        non_finite: matches!(end.reason, EndReason::NonFinite { .. }),
    }))
}

/// Runs to carry out: run numbers and their checks, in the same order.
#[derive(Debug, Clone, Copy)]
pub struct Job<'a> {
    pub sweep: &'a SweepFile,
    pub runs: &'a [usize],
    pub checks: &'a [RunCheck],
}

/// Runs the job on `pool` and writes its rows to `out` in order; `on_rows` is told the number
/// written after each write. Stops starting runs when `cancel` is set; then
/// `Tally::written < runs.len()`. `out_name` names `out` in messages.
pub fn execute(
    job: &Job<'_>,
    pool: &rayon::ThreadPool,
    cancel: &AtomicBool,
    out: &mut dyn Write,
    out_name: &Path,
    on_rows: &mut dyn FnMut(usize),
) -> Result<Tally, SweepError> {
    let Job {
        sweep,
        runs,
        checks,
    } = *job;
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Result<Option<Finished>, SweepError>)>();
    let mut tally = Tally::default();
    let mut failure: Option<(usize, SweepError)> = None;
    std::thread::scope(|scope| {
        let (next, stop) = (&next, &stop);
        scope.spawn(move || {
            let tx = tx;
            pool.broadcast(|_| loop {
                if stop.load(Ordering::Relaxed) || cancel.load(Ordering::Relaxed) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::Relaxed);
                if k >= runs.len() {
                    break;
                }
                let result = simulate(sweep, runs[k], &checks[k], cancel);
                if tx.send((k, result)).is_err() {
                    break;
                }
            });
            // `tx` drops here: the loop below ends once every worker has finished.
        });
        let mut pending: BTreeMap<usize, Finished> = BTreeMap::new();
        for (k, result) in rx {
            match result {
                Ok(Some(f)) => {
                    pending.insert(k, f);
                }
                // Interrupted midway: the rows before it are still written.
                Ok(None) => stop.store(true, Ordering::Relaxed),
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    if failure.as_ref().is_none_or(|(j, _)| k < *j) {
                        failure = Some((k, e));
                    }
                }
            }
            let before = tally.written;
            while let Some(f) = pending.remove(&tally.written) {
                if let Err(e) = out.write_all(f.row.as_bytes()) {
                    failure = Some((0, SweepError::io(out_name, e)));
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                tally.written += 1;
                tally.collided += usize::from(f.collided);
                tally.non_finite += usize::from(f.non_finite);
            }
            if tally.written > before {
                // Whole rows reach the file as they are done: an interrupted sweep keeps them.
                if let Err(e) = out.flush() {
                    failure = Some((0, SweepError::io(out_name, e)));
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                on_rows(tally.written);
            }
        }
    });
    match failure {
        Some((_, e)) => Err(e),
        None => Ok(tally),
    }
}
