//! Parallel execution: the runs go to a rayon pool, the rows come out in run order.
//!
//! stopgo-parallel's [`run_in_order`] hands the rows back in run order, and each is written
//! and flushed as it comes. The output is therefore always the first rows of the run list —
//! whole rows, in order — whatever the thread count, and an interrupted sweep loses at most
//! the runs that were in flight. Each run is simulated independently of every
//! other (its own scenario, population and integrator), so its row does not depend on which
//! thread ran it or when.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use super::csv_row;
use super::error::SweepError;
use super::run_setup::RunCheck;
use super::sweep_file::SweepFile;
use stopgo_parallel::run_in_order;
use stopgo_sim::observer::EndReason;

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
    let setup = sweep.setup(run)?;
    // A failed run (exit status 1): the rows before it stay in the partial file for --resume.
    let Some(done) = setup
        .prepared
        .run_summary(cancel)
        .map_err(|e| SweepError::RunFailed {
            run,
            message: e.to_string(),
        })?
    else {
        return Ok(None);
    };
    let s = &done.summary;
    Ok(Some(Finished {
        row: csv_row::row(sweep, run, s, check.n_star, setup.penetration_cavs),
        collided: s.collided,
        non_finite: matches!(done.end.reason, EndReason::NonFinite { .. }),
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
    let mut tally = Tally::default();
    let work = |k: usize| simulate(sweep, runs[k], &checks[k], cancel);
    let mut take = |_: usize, f: Finished| -> Result<(), SweepError> {
        // Whole rows reach the file as they are done: an interrupted sweep keeps them.
        out.write_all(f.row.as_bytes())
            .and_then(|()| out.flush())
            .map_err(|e| SweepError::io(out_name, e))?;
        tally.written += 1;
        tally.collided += usize::from(f.collided);
        tally.non_finite += usize::from(f.non_finite);
        on_rows(tally.written);
        Ok(())
    };
    run_in_order(pool, runs.len(), cancel, &work, &mut take)?;
    Ok(tally)
}
