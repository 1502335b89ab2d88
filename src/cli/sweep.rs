//! `stopgo sweep SWEEP.json [--out FILE.csv] [--threads N] [--shard K/N] [--resume]` and
//! `stopgo sweep [SWEEP.json] --merge A.csv B.csv ... [--out ALL.csv]`.

use std::io::Write;
use std::path::PathBuf;

use stopgo_sweep::csv_row::header;
use stopgo_sweep::{
    check_sweep, merge_files, run_sweep, Destination, Shard, SweepError, SweepFile, SweepOptions,
};

use super::shared::{self, CANCEL};
use super::CliError;
use crate::output::PendingFile;
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(after_help = "Sweep file (JSON):\n  \
    {\"format\": 1, \"scenario\": \"base.json\" (relative to the sweep file) or {...inline...},\n   \
     \"axes\": [{\"pointer\": \"/vehicles/1/model/tau_s\", \"values\": [0.5, 1.0]},\n            \
               {\"pointer\": \"/seed\", \"range\": [0, 10]},\n            \
               {\"pointer\": \"/leader/perturbation/0/omega_rad_s\", \"linspace\": [0.1, 0.5, 5]}],\n   \
     \"combine\": \"product\" (last axis fastest) or \"zip\", \"frequency_domain\": false}\n\n\
    Penetration axis: {\"penetration\": {\"values\": [0, 0.05, 0.1], \"group\": 1 (default: all HDVs),\n   \
     \"placement\": \"even\" or \"seeded\", \"seed\": N (default: the scenario's),\n   \
     \"controller\": {\"type\": \"linear\", \"k1\": 0, \"k2\": 1, \"k3\": 0.5}, \"accel_bounds_mps2\": null}}\n  \
    turns round(share x N) of the N HDVs into CAVs; every other driver keeps its sampled\n  \
    parameters. `even`: every N/n-th HDV from the front; `seeded`: a reproducible random choice\n  \
    (a larger share keeps the CAVs of a smaller one).\n\n\
    CSV: run, one column per axis (headed by its pointer, or `penetration`), collided, tet_s,\n  \
    tit_s2, min_ttc_s, min_gap_m, max_amplification, string_stable, [n_star,] end, t_end_s\n  \
    [, penetration_cavs]; rows in run order, identical for any --threads.\n\n\
    Examples:\n  \
    stopgo sweep scenarios/sweeps/paper-1000.json --out paper.csv\n  \
    stopgo sweep grid.json --out part-3.csv --shard 3/8          # one task of a job array\n  \
    stopgo sweep grid.json --out part-3.csv --shard 3/8 --resume # after an interruption\n  \
    stopgo sweep grid.json --merge part-*.csv --out grid.csv     # join the shards\n\n\
    Exit status: 0 done (collisions and blow-ups are rows), 1 interrupted or failed\n  \
    (the rows done are kept: --resume continues), 2 bad input (nothing is run or written).")]
pub struct SweepArgs {
    /// Sweep file (JSON, format 1). With --merge: optional, to check the shards against it.
    #[arg(value_name = "SWEEP.json")]
    pub sweep: Option<PathBuf>,
    /// Write the CSV here (as FILE.partial until every row is in); without it, to stdout. The
    /// name must end in .csv (any case).
    #[arg(long, short, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core); the CSV is the same for any number.
    #[arg(long, value_name = "N", value_parser = super::flags::count_usize, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Run only the runs whose index ≡ K (mod N), for a job array of N tasks.
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
    /// Continue an interrupted sweep: skip the rows already in FILE.csv.partial.
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Join shard CSVs into one (checks that no run is missing).
    #[arg(long, num_args = 1.., value_name = "SHARD.csv", conflicts_with_all = ["threads", "shard", "resume"])]
    pub merge: Option<Vec<PathBuf>>,
    /// Check the sweep file and every run's scenario, run nothing (e.g. before submitting a
    /// job array): prints the number of runs and the CSV header.
    #[arg(long, conflicts_with_all = ["resume", "merge"])]
    pub check: bool,
    /// Replace an existing output (and an interrupted sweep's partial file).
    #[arg(long)]
    pub force: bool,
    /// Write the per-value summary (for every axis value: runs, collided with the Wilson
    /// 95 % interval, share string stable, amplification and min-gap quantiles) to this CSV;
    /// the table goes to stderr unless --quiet. Needs --out (or --merge).
    #[arg(long, value_name = "FILE.csv")]
    pub by_value: Option<PathBuf>,
    /// No progress bar, no notes on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// The per-value summary of a finished sweep's CSV text: the table on stderr, the CSV to
/// `--by-value`.
fn by_value(args: &SweepArgs, text: &str) -> Result<(), CliError> {
    let Some(target) = &args.by_value else {
        return Ok(());
    };
    let summaries = stopgo_sweep::value_summary::value_summaries(text)
        .map_err(|m| CliError::Failed(format!("--by-value: {m}")))?;
    PendingFile::create(target, args.force)?
        .write_and_commit(stopgo_sweep::value_summary::to_csv(&summaries).as_bytes())?;
    if !args.quiet {
        eprint!("{}", stopgo_sweep::value_summary::table(&summaries));
    }
    Ok(())
}

/// `--out` must be a `.csv` (any case), docs/format.md §7.
fn check_out(args: &SweepArgs) -> Result<(), CliError> {
    match &args.out {
        Some(out) => super::flags::by_extension("--out", out, &[("csv", ())]),
        None => Ok(()),
    }
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

pub fn run(args: SweepArgs) -> Result<(), CliError> {
    if let Some(inputs) = &args.merge {
        return merge(&args, inputs);
    }
    let Some(path) = &args.sweep else {
        return Err(CliError::BadInput(
            "stopgo sweep needs a sweep file (or --merge and the shard files)".into(),
        ));
    };
    shared::threads(args.threads)?;
    check_out(&args)?;
    if args.by_value.is_some() && args.out.is_none() {
        return Err(CliError::BadInput(
            "--by-value needs --out (the sweep's CSV)".into(),
        ));
    }
    let sweep = SweepFile::from_file(path)?;
    let options = SweepOptions {
        threads: args.threads,
        shard: args.shard.unwrap_or(Shard::ALL),
        resume: args.resume,
        force: args.force,
    };
    if args.check {
        shared::install_interrupt_handler();
        let checks = check_sweep(&sweep, &options, &CANCEL)?;
        let shard = match args.shard {
            Some(s) => format!(", {} in shard {s}", checks.len()),
            None => String::new(),
        };
        let text = format!(
            "{}: {} runs{shard}, every one checked\n{}",
            path.display(),
            sweep.run_count(),
            header(&sweep)
        );
        return shared::write_stdout(&text);
    }
    shared::install_interrupt_handler();
    let mut bar: Option<Progress> = None;
    let quiet = args.quiet;
    let mut progress = |done: usize, total: usize| {
        bar.get_or_insert_with(|| Progress::new(total as u64, "runs", quiet))
            .set(done as u64);
    };
    let result = match &args.out {
        Some(out) => run_sweep(
            &sweep,
            Destination::File(out),
            &options,
            &CANCEL,
            &mut progress,
        ),
        None => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            let r = run_sweep(
                &sweep,
                Destination::Writer(&mut lock),
                &options,
                &CANCEL,
                &mut progress,
            );
            let _ = lock.flush();
            // A reader that closed stdout (`| head`) has what it wanted: no failure.
            match r {
                Err(SweepError::Io { source, .. })
                    if source.kind() == std::io::ErrorKind::BrokenPipe =>
                {
                    return Ok(());
                }
                r => r,
            }
        }
    };
    // The bar goes before any message (the closure's borrow ends with its last use above).
    if let Some(mut b) = bar {
        b.finish();
    }
    let report = result?;
    if report.locally_unstable > 0 {
        eprintln!(
            "stopgo: warning: {} run(s) have a locally unstable vehicle (docs/model.md §5b): no steady state, n_star left empty; \
             `stopgo analyze` on such a run names the vehicle",
            report.locally_unstable
        );
    }
    if !args.quiet {
        let shard = match args.shard {
            Some(s) => format!(" (shard {s})"),
            None => String::new(),
        };
        if report.written == 0 && report.resumed == report.runs {
            eprintln!("stopgo: all {} runs{shard} were already done", report.runs);
        } else {
            let rate = if report.run_wall_s > 0.0 {
                report.written as f64 / report.run_wall_s
            } else {
                0.0
            };
            eprintln!(
                "stopgo: {} runs{shard} in {:.2} s on {} threads ({rate:.1} runs/s){}; \
                 {} collided, {} blew up{}",
                report.written,
                report.run_wall_s,
                report.threads,
                if report.resumed > 0 {
                    format!(", {} resumed", report.resumed)
                } else {
                    String::new()
                },
                report.collided,
                report.non_finite,
                args.out
                    .as_ref()
                    .map(|p| format!(" -> {}", p.display()))
                    .unwrap_or_default()
            );
        }
    }
    if let (Some(out), Some(_)) = (&args.out, &args.by_value) {
        if args.shard.is_none() {
            let text = std::fs::read_to_string(out)
                .map_err(|e| CliError::Failed(format!("{}: cannot read: {e}", out.display())))?;
            by_value(&args, &text)?;
        }
    }
    Ok(())
}

fn merge(args: &SweepArgs, inputs: &[PathBuf]) -> Result<(), CliError> {
    let sweep = args
        .sweep
        .as_deref()
        .map(SweepFile::from_file)
        .transpose()?;
    check_out(args)?;
    // Check the output before reading the shards: a refused --out costs nothing.
    let pending = args
        .out
        .as_deref()
        .map(|p| PendingFile::create(p, args.force))
        .transpose()?;
    let text = merge_files(inputs, sweep.as_ref())?;
    by_value(args, &text)?;
    match pending {
        Some(file) => file.write_and_commit(text.as_bytes())?,
        None => {
            shared::write_stdout(&text)?;
        }
    }
    if !args.quiet {
        let rows = text.lines().count().saturating_sub(1);
        eprintln!(
            "stopgo: {} shard files joined, {rows} runs{}",
            inputs.len(),
            args.out
                .as_ref()
                .map(|p| format!(" -> {}", p.display()))
                .unwrap_or_default()
        );
    }
    Ok(())
}
