//! A whole sweep (or one shard of it): check every run, then run them in parallel into the
//! output, resuming what an interrupted sweep left.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::csv_row;
use super::error::SweepError;
use super::execution::{execute, Job};
use super::output_file::{self, OutputFile, OutputPlan};
use super::run_setup::RunCheck;
use super::shard::Shard;
use super::sweep_file::SweepFile;

/// How to run a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepOptions {
    /// Worker threads (None: one per core).
    pub threads: Option<usize>,
    pub shard: Shard,
    /// Continue the partial output of an interrupted sweep.
    pub resume: bool,
    /// Replace an existing output (or partial output).
    pub force: bool,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            threads: None,
            shard: Shard::ALL,
            resume: false,
            force: false,
        }
    }
}

/// Where the CSV goes.
pub enum Destination<'a> {
    /// A file, written as `FILE.partial` and renamed when complete.
    File(&'a Path),
    /// Any writer (stdout): header and rows as they are done; no resume.
    Writer(&'a mut dyn Write),
}

/// What a sweep did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// Runs of this shard.
    pub runs: usize,
    /// Rows found done by `--resume`.
    pub resumed: usize,
    /// Rows written now.
    pub written: usize,
    /// Of those, runs with a collision, and runs that blew up.
    pub collided: usize,
    pub non_finite: usize,
    /// Runs (of those to do) with a locally unstable vehicle in the frequency domain
    /// (docs/model.md §5b; only with `frequency_domain`): their `n_star` cells are empty.
    pub locally_unstable: usize,
    /// Worker threads used.
    pub threads: usize,
    /// Wall time of the runs (after the checks), s.
    pub run_wall_s: f64,
    /// Wall time of the checks before any run, s.
    pub check_wall_s: f64,
}

/// Runs the sweep (or `options.shard` of it) into `destination`; `progress(done, total)` is
/// told the rows of this shard done so far. Every run of the shard (also those a resume
/// skips) is checked before any starts, so a bad value is refused (bad input) with nothing
/// written. Only the shard's runs: checking the whole sweep in each of N tasks would cost
/// each task N times its share (`stopgo sweep --check` checks all runs once, before a job
/// array is submitted).
/// When `cancel` is set, no new run starts, the rows finished in order are kept, and the
/// result is [`SweepError::Interrupted`].
pub fn run_sweep(
    sweep: &SweepFile,
    destination: Destination<'_>,
    options: &SweepOptions,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SweepReport, SweepError> {
    let (pool, threads) = thread_pool(options.threads)?;
    let runs = options.shard.runs(sweep.run_count());
    let mut report = SweepReport {
        runs: runs.len(),
        resumed: 0,
        written: 0,
        collided: 0,
        non_finite: 0,
        locally_unstable: 0,
        threads,
        run_wall_s: 0.0,
        check_wall_s: 0.0,
    };
    let plan = match &destination {
        Destination::File(target) => {
            output_file::plan(target, sweep, &runs, options.resume, options.force)?
        }
        Destination::Writer(_) if options.resume => {
            return Err(SweepError::Output {
                path: PathBuf::from("<stdout>"),
                message: "--resume needs the file to continue: give it with --out".into(),
            })
        }
        Destination::Writer(_) => OutputPlan::Fresh,
    };
    if plan == OutputPlan::Complete {
        report.resumed = runs.len();
        progress(runs.len(), runs.len());
        return Ok(report);
    }

    let started = Instant::now();
    let checks = check_all(sweep, &runs, &pool, cancel)?;
    report.check_wall_s = started.elapsed().as_secs_f64();

    let done = match plan {
        OutputPlan::Resume { rows, .. } => rows,
        _ => 0,
    };
    report.resumed = done;
    report.locally_unstable = checks[done..].iter().filter(|c| c.locally_unstable).count();
    progress(done, runs.len());
    let job = Job {
        sweep,
        runs: &runs[done..],
        checks: &checks[done..],
    };
    let started = Instant::now();
    let mut on_rows = |n: usize| progress(done + n, runs.len());
    match destination {
        Destination::File(target) => {
            let mut file = OutputFile::open(target, sweep, &plan)?;
            let partial = file.partial().to_path_buf();
            let tally = execute(&job, &pool, cancel, file.writer(), &partial, &mut on_rows)?;
            report.run_wall_s = started.elapsed().as_secs_f64();
            fill(&mut report, tally);
            if done + tally.written < runs.len() {
                return Err(SweepError::Interrupted {
                    written: done + tally.written,
                    total: runs.len(),
                    partial: Some(partial),
                });
            }
            file.complete()?;
        }
        Destination::Writer(out) => {
            let name = PathBuf::from("<stdout>");
            out.write_all(csv_row::header(sweep).as_bytes())
                .map_err(|e| SweepError::io(&name, e))?;
            let tally = execute(&job, &pool, cancel, out, &name, &mut on_rows)?;
            report.run_wall_s = started.elapsed().as_secs_f64();
            fill(&mut report, tally);
            if tally.written < runs.len() {
                return Err(SweepError::Interrupted {
                    written: tally.written,
                    total: runs.len(),
                    partial: None,
                });
            }
        }
    }
    Ok(report)
}

/// A rayon pool of `threads` workers (None or 0: one per core), and its size.
pub fn thread_pool(threads: Option<usize>) -> Result<(rayon::ThreadPool, usize), SweepError> {
    stopgo_parallel::thread_pool(threads, "stopgo-sweep").map_err(|e| SweepError::Threads {
        threads: stopgo_parallel::thread_pool::threads_or_cores(threads),
        message: e.to_string(),
    })
}

/// Checks the runs of `options.shard` (every run without one) as [`run_sweep`] does before
/// running, and runs nothing.
pub fn check_sweep(
    sweep: &SweepFile,
    options: &SweepOptions,
    cancel: &AtomicBool,
) -> Result<Vec<RunCheck>, SweepError> {
    let (pool, _) = thread_pool(options.threads)?;
    let runs = options.shard.runs(sweep.run_count());
    check_all(sweep, &runs, &pool, cancel)
}

fn fill(report: &mut SweepReport, tally: super::execution::Tally) {
    report.written = tally.written;
    report.collided = tally.collided;
    report.non_finite = tally.non_finite;
}

/// Runs checked per batch: the first bad run stops the checks soon, and Ctrl-C is seen.
const CHECK_BATCH: usize = 1024;

/// Checks `runs` (in parallel, in batches) and returns their checks in order. The first bad run
/// in run order is the error, whatever the thread count; `cancel` stops the checks
/// ([`SweepError::Interrupted`], nothing written).
pub fn check_all(
    sweep: &SweepFile,
    runs: &[usize],
    pool: &rayon::ThreadPool,
    cancel: &AtomicBool,
) -> Result<Vec<RunCheck>, SweepError> {
    let mut checks = Vec::with_capacity(runs.len());
    for batch in runs.chunks(CHECK_BATCH) {
        if cancel.load(Ordering::Relaxed) {
            return Err(SweepError::Interrupted {
                written: 0,
                total: runs.len(),
                partial: None,
            });
        }
        let results: Vec<Result<RunCheck, Box<SweepError>>> = pool.install(|| {
            batch
                .par_iter()
                .map(|&run| sweep.check_run(run).map_err(Box::new))
                .collect()
        });
        for r in results {
            checks.push(r.map_err(|e| *e)?);
        }
    }
    Ok(checks)
}
