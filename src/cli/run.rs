//! `stopgo run SCENARIO [--out FILE.mcap|.csv|.json] [--csv FILE.csv] [--summary FILE.json] [--json] [--live [ADDR]] ...`

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use stopgo_ensemble::{run_ensemble, EnsembleError, EnsembleOptions, SeedRange};
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::background::Background;
use stopgo_sim::observer::{
    Cadence, EndReason, Frame, FrameFields, Observer, ObserverError, RunEnd, RunEvent, RunInfo,
};
use stopgo_sim::summary::SummaryObserver;
use stopgo_sinks::csv::CsvSink;
use stopgo_sinks::live::LiveServer;
use stopgo_sinks::mcap::{ColorBy, LogCompression, McapOptions, McapSink};
use stopgo_sinks::pace::Pacer;

use super::error::{CliError, Context};
use super::shared::{self, threads, CANCEL};
use crate::output::PendingFile;
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo run scenarios/paper-het-delay.json                 # a table (JSON when piped)\n  \
    stopgo run scenarios/paper-het-delay.json --json | jq .tet_s  # the summary JSON\n  \
    stopgo run scenarios/ring-sugiyama.json --csv ring.csv    # trajectory of every vehicle\n  \
    stopgo run scenarios/platoon-brake.json --out brake.mcap  # log for Foxglove\n  \
    stopgo run scenarios/platoon-brake.json --live            # watch it live in Foxglove\n  \
    stopgo run scenarios/paper-het-delay.json --seeds 1:41    # ensemble of 40 seeds\n\n\
    Ensemble (--seeds A:B, seeds A to B-1): one run per seed, in parallel, then one JSON\n  \
    (stdout, or --summary/--out FILE.json; no --csv): {\"scenario\", \"seeds\": [...], \"dt_s\",\n  \
    \"steps\", \"runs\": [{\"seed\", \"collided\", \"max_amplification\", \"min_gap_m\", \"tet_s\",\n  \
    [\"n_star\",] \"end\", \"t_end_s\"}], \"collided_runs\": k, \"collision_probability\":\n  \
    {\"estimate\": k/n, \"wilson95\": [lo, hi]}, \"non_finite_runs\", \"spread\": {\"max_amplification\",\n  \
    \"min_gap_m\", \"tet_s\"[, \"n_star\"]: {\"n\", \"min\", \"q1\", \"median\", \"q3\", \"max\", \"mean\"}}}.\n  \
    n_star (the seed's frequency-domain n*) only when the scenario has a CAV with HDVs behind\n  \
    it; quartiles interpolate linearly (R/NumPy default); a spread is over the runs that have\n  \
    the value (null if none). Byte-identical for any --threads.\n\n\
    On a terminal, run prints a short table: collided?, min gap, TET, TIT, min TTC, the largest\n  \
    amplification and where, string stable, the worst vehicles and the files written. With\n  \
    --json, or when stdout is not a terminal (a pipe, a file), it prints the summary JSON\n  \
    instead, unless an output file was asked for (--out, --csv, --summary) and --json was not.\n\n\
    Live view (--live [ADDR], default 127.0.0.1:8765): the log's topics served over Foxglove's\n  \
    WebSocket protocol while the run simulates, at real time (--speed X: X times real time,\n  \
    --speed max: unpaced). In Foxglove: Open connection -> Foxglove WebSocket -> ws://HOST:PORT\n  \
    (printed on stderr, even with --quiet). After the run the last frame stays on screen until\n  \
    Ctrl-C (--linger S: S more seconds, then exit). Port 0 takes a free port. A port in use\n  \
    is a failed run (exit 1). Combines with --out, --csv, --summary.\n\n\
    Exit status: 0 done (a collision is a result, not a failure; with --seeds so is a blow-up), \
    1 the run failed (I/O, numerical blow-up, interrupted), 2 bad input.")]
pub struct RunArgs {
    /// Scenario file (JSON, format 1; `stopgo schema` prints its JSON Schema).
    pub scenario: PathBuf,
    /// Write FILE in the format of its extension (any case): .mcap an MCAP log (Foxglove,
    /// MCAP readers) of every recorded step, .csv the trajectory CSV (as --csv), .json the
    /// summary (as --summary; with --seeds the ensemble summary). Any other name is refused.
    #[arg(long, short, value_name = "FILE.mcap|.csv|.json")]
    pub out: Option<PathBuf>,
    /// Write the trajectory CSV: t,vehicle,kind,x,v,a,spacing,gap.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Write the summary JSON (with --seeds: the ensemble summary) to a file (stdout: see
    /// --json).
    #[arg(long, value_name = "FILE.json")]
    pub summary: Option<PathBuf>,
    /// Print the summary JSON on stdout (the default when stdout is not a terminal; on a
    /// terminal a short table is printed instead).
    #[arg(long)]
    pub json: bool,
    /// Seed for every sampled parameter (overrides the scenario's).
    #[arg(long, value_name = "N", value_parser = super::flags::whole_u64, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// An ensemble: run seeds A, A+1, …, B−1 (B excluded, at most 1000000) and write the
    /// ensemble summary (below) instead of one run's outputs.
    #[arg(long, value_name = "A:B", allow_hyphen_values = true, conflicts_with_all = ["seed", "csv"])]
    pub seeds: Option<SeedRange>,
    /// Worker threads for --seeds (default: one per core).
    #[arg(long, value_name = "N", requires = "seeds", value_parser = super::flags::count_usize, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Step in seconds (overrides time.dt_s).
    #[arg(long, value_name = "S", value_parser = super::flags::step_s, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Duration in seconds (overrides time.duration_s).
    #[arg(long, value_name = "S", value_parser = super::flags::positive_s, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Record every K-th step in the CSV and the MCAP log (overrides time.record_every); the
    /// summary uses every step whatever K.
    #[arg(long, value_name = "K", value_parser = super::flags::count_u64, allow_negative_numbers = true)]
    pub record_every: Option<u64>,
    /// Colour of the vehicles in the log's 3D scene: by kind (leader, HDV, CAV) or by speed.
    #[arg(long, value_enum, default_value_t = Colour::Kind)]
    pub color_by: Colour,
    /// Compression of the MCAP log's chunks: zstd (level 1, the smallest file), lz4 (a file
    /// about 2.8 times larger, no faster here) or none (about 14 times larger).
    #[arg(long, value_enum, default_value_t = Compression::Zstd)]
    pub log_compression: Compression,
    /// No progress bar, no notes or step warnings on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
    /// Serve the run live to the Foxglove app (its WebSocket protocol) on ADDR: HOST:PORT or
    /// PORT (default 127.0.0.1:8765; another host only when given).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8765",
          value_parser = super::flags::live_addr, conflicts_with = "seeds")]
    pub live: Option<SocketAddr>,
    /// With --live: simulated seconds per wall-clock second (default 1, real time), or `max`
    /// (as fast as it runs).
    #[arg(long, value_name = "X|max", requires = "live", value_parser = super::flags::speed, allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// With --live: keep serving the last frame S seconds after the run, then exit (default:
    /// until Ctrl-C).
    #[arg(long, value_name = "S", requires = "live", value_parser = super::flags::linger_s, allow_negative_numbers = true)]
    pub linger: Option<f64>,
}

/// `--color-by`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Colour {
    Kind,
    Speed,
}

/// `--log-compression`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Compression {
    Zstd,
    Lz4,
    None,
}

/// An output sink whose failures name its file: with several outputs, "No space left on
/// device" alone does not say which one filled the disk.
struct Named<O> {
    path: String,
    inner: O,
}

impl<O: Observer> Named<O> {
    fn new(path: &Path, inner: O) -> Self {
        Self {
            path: path.display().to_string(),
            inner,
        }
    }

    fn name(&self, r: Result<(), ObserverError>) -> Result<(), ObserverError> {
        r.map_err(|e| e.in_file(&self.path))
    }
}

impl<O: Observer> Observer for Named<O> {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        let r = self.inner.start(info);
        self.name(r)
    }
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        let r = self.inner.record(frame);
        self.name(r)
    }
    fn reads(&self) -> FrameFields {
        self.inner.reads()
    }
    fn cadence(&self) -> Cadence {
        self.inner.cadence()
    }
    fn event(&mut self, event: &RunEvent) -> Result<(), ObserverError> {
        let r = self.inner.event(event);
        self.name(r)
    }
    fn progress(&mut self, step: u64, steps: u64) {
        self.inner.progress(step, steps);
    }
    fn flush(&mut self) -> Result<(), ObserverError> {
        let r = self.inner.flush();
        self.name(r)
    }
    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        let r = self.inner.finish(end);
        self.name(r)
    }
}

/// The summary observer, inline or on a thread of its own.
enum SummaryRun {
    Inline(SummaryObserver),
    Thread(Background<SummaryObserver>),
}

impl SummaryRun {
    fn observer(&mut self) -> &mut dyn Observer {
        match self {
            SummaryRun::Inline(s) => s,
            SummaryRun::Thread(s) => s,
        }
    }

    fn into_inner(self) -> Result<SummaryObserver, CliError> {
        match self {
            SummaryRun::Inline(s) => Ok(s),
            SummaryRun::Thread(s) => Ok(s.into_inner()?),
        }
    }
}

struct ProgressObserver(Progress);

impl Observer for ProgressObserver {
    fn progress(&mut self, step: u64, _steps: u64) {
        self.0.set(step);
    }
}

pub fn run(args: RunArgs) -> Result<(), CliError> {
    let loaded = LoadedScenario::from_file(&args.scenario)?;
    let overrides = Overrides {
        seed: args.seed,
        dt_s: args.dt,
        duration_s: args.duration,
        record_every: args.record_every,
    };
    let outputs = Outputs::of(&args)?;
    if let Some(seeds) = args.seeds {
        return ensemble(&args, &outputs, &loaded, overrides, seeds);
    }
    let prepared = Prepared::new(loaded, &overrides)?;
    if !args.quiet {
        for w in stopgo_scenario::step_warnings(&prepared) {
            eprintln!("stopgo: warning: {w}");
        }
        for u in stopgo_analysis::locally_unstable(&prepared.loaded, &prepared.population) {
            eprintln!(
                "stopgo: warning: vehicle {} is locally unstable (docs/model.md §5b): its own delay {} s is not below its \
                 critical delay {:.4} s, so its oscillations grow whatever its predecessor does (`stopgo analyze` shows it)",
                u.vehicle, u.tau_s, u.critical_delay_s
            );
        }
    }

    // Check every output before simulating anything.
    let pending = |p: &Option<PathBuf>| {
        p.as_deref()
            .map(|p| PendingFile::create(p, args.force))
            .transpose()
    };
    let csv_file = pending(&outputs.csv)?;
    let mcap_file = pending(&outputs.mcap)?;
    let summary_file = pending(&outputs.summary)?;
    let any_file = outputs.mcap.is_some() || outputs.csv.is_some() || outputs.summary.is_some();
    let on_terminal = std::io::IsTerminal::is_terminal(&std::io::stdout());
    let print = if args.json || (!on_terminal && !any_file) {
        Print::Json
    } else if on_terminal {
        Print::Table
    } else {
        Print::Nothing
    };

    let summary = prepared
        .summary_observer()
        .bad_input_in(args.scenario.display())?;
    // A small platoon's metrics on a thread of their own: on two cores they overlap the run.
    // A large one's are split between the pool's threads inline (`wants_thread`).
    let mut summary = if summary.wants_thread() {
        SummaryRun::Thread(Background::spawn(summary)?)
    } else {
        SummaryRun::Inline(summary)
    };
    let mut csv = match &csv_file {
        Some(f) => Some(Named::new(f.target(), CsvSink::new(f.writer()?))),
        None => None,
    };
    let live = match args.live {
        Some(addr) => Some(start_live(addr)?),
        None => None,
    };
    let mut mcap = match (&mcap_file, &live) {
        (Some(f), _) => Some(Named::new(
            f.target(),
            mcap_sink(Some(f), live.clone(), &prepared, &args)?,
        )),
        (None, Some(l)) => Some(Named::new(
            Path::new(&l.url()),
            mcap_sink(None, live.clone(), &prepared, &args)?,
        )),
        (None, None) => None,
    };
    let mut pacer = live
        .as_ref()
        .map(|_| Pacer::new(args.speed.unwrap_or(1.0), &CANCEL));
    let mut progress =
        ProgressObserver(Progress::new(prepared.settings.steps, "steps", args.quiet));
    shared::install_interrupt_handler();

    let mut sim = prepared.simulation()?;
    let end = {
        let mut observers: Vec<&mut dyn Observer> = vec![summary.observer(), &mut progress];
        if let Some(c) = csv.as_mut() {
            observers.push(c);
        }
        // Before the log: the end of the run is published once its time has come.
        if let Some(p) = pacer.as_mut() {
            observers.push(p);
        }
        if let Some(m) = mcap.as_mut() {
            observers.push(m);
        }
        sim.run(&mut observers, &CANCEL)
    };
    progress.0.finish();

    // The log was finished with what was simulated, whatever happened: keep it if it is whole.
    if let (Some(sink), Some(file)) = (mcap, mcap_file) {
        let shown = file.target().display().to_string();
        match sink.inner.into_inner() {
            Ok(mut w) => {
                std::io::Write::flush(&mut w).failed_in(&shown)?;
                drop(w);
                file.commit()?;
            }
            Err(e) if end.is_ok() => return Err(e).failed_in(&shown),
            Err(_) => {}
        }
    }
    // The error names the output that failed (see `Named`).
    let end = end.map_err(|e| CliError::Output(Box::new(e)))?;

    // Outputs are whole: the sinks have flushed; now put them in place.
    if let (Some(sink), Some(file)) = (csv, csv_file) {
        sink.inner.into_inner().failed_in(file.target().display())?;
        file.commit()?;
    }
    let mut summary = summary
        .into_inner()?
        .into_summary()
        .ok_or_else(|| CliError::Failed("the run produced no summary".into()))?;
    let text = summary.to_json_pretty()? + "\n";
    if let Some(file) = summary_file {
        file.write_and_commit(text.as_bytes())?;
    }
    match print {
        Print::Json => shared::write_stdout(&text)?,
        Print::Table => {
            let files: Vec<(&str, &Path)> = [
                ("trajectory CSV", &outputs.csv),
                ("MCAP log", &outputs.mcap),
                ("summary JSON", &outputs.summary),
            ]
            .into_iter()
            .filter_map(|(what, p)| p.as_deref().map(|p| (what, p)))
            .collect();
            shared::write_stdout(&super::run_table::format_table(&summary, &files))?;
        }
        Print::Nothing => {}
    }
    let result = outcome(&args, &summary, &end);
    if let Some(live) = live {
        if result.is_ok() {
            linger(&live, args.linger, args.quiet);
        }
        live.stop();
    }
    result
}

/// The exit of a run that wrote its outputs.
fn outcome(
    args: &RunArgs,
    summary: &stopgo_sim::summary::Summary,
    end: &RunEnd,
) -> Result<(), CliError> {
    match end.reason.clone() {
        EndReason::Completed => Ok(()),
        EndReason::Collision => {
            if !args.quiet {
                if let Some(c) = summary.collisions.first() {
                    eprintln!(
                        "stopgo: collision at t = {} s: vehicle {} hit vehicle {} (on_collision: stop)",
                        c.t_s, c.follower, c.leader
                    );
                }
            }
            Ok(())
        }
        EndReason::Interrupted => Err(CliError::Failed(format!(
            "interrupted at t = {} s; the outputs hold what was simulated",
            end.t_end_s
        ))),
        // `sim.run` returns the observer's error first; kept for completeness.
        EndReason::OutputFailed { message } => Err(CliError::Failed(format!(
            "run failed writing an output: {message}"
        ))),
        EndReason::NonFinite { t_s, vehicle } => Err(CliError::Failed(format!(
            "the state of vehicle {vehicle} became NaN or infinite at t = {t_s} s: the run blew up \
             (try a smaller time.dt_s, or check the model parameters); the outputs hold what came before"
        ))),
    }
}

/// What goes to stdout after a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Print {
    Json,
    Table,
    Nothing,
}

/// What `--out FILE` is, by its extension (docs/format.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutKind {
    Mcap,
    Csv,
    Summary,
}

/// The files a run writes, `--out` resolved into one of the three.
#[derive(Debug, Default)]
struct Outputs {
    mcap: Option<PathBuf>,
    csv: Option<PathBuf>,
    summary: Option<PathBuf>,
}

impl Outputs {
    fn of(args: &RunArgs) -> Result<Self, CliError> {
        let mut outputs = Outputs {
            mcap: None,
            csv: args.csv.clone(),
            summary: args.summary.clone(),
        };
        let Some(out) = &args.out else {
            return Ok(outputs);
        };
        let accepted: &[(&str, OutKind)] = if args.seeds.is_some() {
            // An ensemble writes no log and no trajectory: only its summary.
            &[("json", OutKind::Summary)]
        } else {
            &[
                ("mcap", OutKind::Mcap),
                ("csv", OutKind::Csv),
                ("json", OutKind::Summary),
            ]
        };
        let kind = super::flags::by_extension("--out", out, accepted).map_err(|e| {
            if args.seeds.is_some() {
                CliError::BadInput(format!("{e} (with --seeds only the ensemble summary)"))
            } else {
                e
            }
        })?;
        let (slot, twin) = match kind {
            OutKind::Mcap => (&mut outputs.mcap, None),
            OutKind::Csv => (&mut outputs.csv, Some("--csv")),
            OutKind::Summary => (&mut outputs.summary, Some("--summary")),
        };
        if let (Some(other), Some(flag)) = (slot.as_ref(), twin) {
            return Err(CliError::BadInput(format!(
                "--out {} and {flag} {} ask for the same output: give one of them",
                out.display(),
                other.display()
            )));
        }
        *slot = Some(out.clone());
        Ok(outputs)
    }
}

/// `run --seeds A:B`: the ensemble summary (docs/format.md §7) to `--summary` or stdout.
fn ensemble(
    args: &RunArgs,
    outputs: &Outputs,
    loaded: &LoadedScenario,
    overrides: Overrides,
    seeds: SeedRange,
) -> Result<(), CliError> {
    let options = EnsembleOptions {
        threads: threads(args.threads)?,
        overrides,
    };
    let file = outputs
        .summary
        .as_deref()
        .map(|p| PendingFile::create(p, args.force))
        .transpose()?;
    shared::install_interrupt_handler();
    let mut bar: Option<Progress> = None;
    let mut progress = |done: usize, total: usize| {
        bar.get_or_insert_with(|| Progress::new(total as u64, "runs", args.quiet))
            .set(done as u64);
    };
    let result = run_ensemble(loaded, seeds, &options, &CANCEL, &mut progress);
    if let Some(mut b) = bar {
        b.finish();
    }
    let run = result.map_err(|e| match e {
        e @ EnsembleError::Interrupted { .. } => CliError::NothingWritten(Box::new(e)),
        e => CliError::from(e),
    })?;
    let text = run.summary.to_json_pretty()?;
    match file {
        Some(f) => f.write_and_commit(text.as_bytes())?,
        None => shared::write_stdout(&text)?,
    }
    if !args.quiet {
        let s = &run.summary;
        let [lo, hi] = s.collision_probability.wilson95;
        eprintln!(
            "stopgo: {} runs (seeds {}..{}) in {:.2} s on {} threads; {} collided \
             (p = {:.3}, Wilson 95 % {lo:.3}–{hi:.3}){}",
            s.runs.len(),
            seeds.start(),
            seeds.end() - 1,
            run.wall_s,
            run.threads,
            s.collided_runs,
            s.collision_probability.estimate,
            if s.non_finite_runs > 0 {
                format!(", {} blew up", s.non_finite_runs)
            } else {
                String::new()
            }
        );
        if let Some((seed, why)) = run.n_star_failures.first() {
            eprintln!(
                "stopgo: no n* for {} of the seeds (n_star null), e.g. seed {seed}: {why}",
                run.n_star_failures.len()
            );
        }
    }
    Ok(())
}

/// The live view's server, bound and announced on stderr.
fn start_live(addr: SocketAddr) -> Result<LiveServer, CliError> {
    let live = LiveServer::start(addr, "stopgo")?;
    // Printed even with --quiet: it is where the output is.
    eprintln!(
        "stopgo: live view on {} (Foxglove: Open connection -> Foxglove WebSocket -> {})",
        live.url(),
        live.url()
    );
    if !live.local_addr().ip().is_loopback() {
        eprintln!(
            "stopgo: note: the live view listens on {}: anyone who can reach it can watch",
            live.local_addr()
        );
    }
    Ok(live)
}

/// After the run: the last frame stays on screen for `linger_s`, or until Ctrl-C.
fn linger(live: &LiveServer, linger_s: Option<f64>, quiet: bool) {
    // A linger the clock cannot add (the flag bounds it) stays until Ctrl-C.
    let until = linger_s
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .and_then(|d| Instant::now().checked_add(d));
    if !quiet {
        match linger_s {
            None => eprintln!(
                "stopgo: run over; the live view keeps its last frame on {} until Ctrl-C",
                live.url()
            ),
            Some(s) if s > 0.0 => {
                eprintln!("stopgo: run over; the live view stays up {s} s more")
            }
            Some(_) => {}
        }
    }
    while !CANCEL.load(Ordering::SeqCst) {
        let now = Instant::now();
        let left = match until {
            Some(until) if now >= until => break,
            Some(until) => until - now,
            None => Duration::from_millis(100),
        };
        std::thread::sleep(left.min(Duration::from_millis(100)));
    }
}

/// The MCAP log of docs/format.md §5, on a pending file, the live view, or both.
fn mcap_sink(
    file: Option<&PendingFile>,
    live: Option<LiveServer>,
    prepared: &Prepared,
    args: &RunArgs,
) -> Result<McapSink<std::io::BufWriter<std::fs::File>>, CliError> {
    let s = &prepared.loaded.scenario;
    let options = McapOptions {
        scenario_text: prepared.loaded.text.clone(),
        scenario_file: Some(args.scenario.display().to_string()),
        stopgo_version: env!("CARGO_PKG_VERSION").to_string(),
        ttc_threshold_s: s.safety.ttc_threshold_s,
        spacing_min_m: s.safety.spacing_min_m,
        spacing_max_m: s.safety.spacing_max_m,
        color_by: match args.color_by {
            Colour::Kind => ColorBy::Kind,
            Colour::Speed => ColorBy::Speed,
        },
        compression: match args.log_compression {
            Compression::Zstd => LogCompression::Zstd,
            Compression::Lz4 => LogCompression::Lz4,
            Compression::None => LogCompression::None,
        },
        ..McapOptions::default()
    };
    let writer = file.map(|f| f.writer()).transpose()?;
    let shown = match (file, &live) {
        (Some(f), _) => f.target().display().to_string(),
        (None, Some(l)) => l.url(),
        (None, None) => String::new(),
    };
    McapSink::create_with_live(writer, live, options).failed_in(&shown)
}
