//! `stopgo design SCENARIO [--battery FILE] [--seeds A:B] [--k1 R] [--k2 R] [--k3 R]
//! [--penetration LIST] [--json] [--out DESIGN.csv]`: which gains (and how many CAVs) keep these
//! drivers safe under a battery of disturbances (stopgo-design). Sharded like `stopgo sweep`:
//! `--shard K/N --out PART.csv [--resume]`, then `--merge PART.csv... --out DESIGN.csv`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use stopgo_design::{
    Battery, Cell, DesignError, DesignInput, DesignPlan, DesignResult, GainGrid, Pick, RunRow,
    Thresholds, HEADER,
};
use stopgo_ensemble::SeedRange;
use stopgo_freq::{check_gain_grid, parse_gain_range};
use stopgo_scenario::LoadedScenario;
use stopgo_sweep::output_file::{self, OutputFile, OutputPlan, RowLayout};
use stopgo_sweep::{merge_texts, Shard};

use super::{shared, CliError};
use crate::output::PendingFile;
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo design scenarios/paper-het-delay-3.json\n  \
    stopgo design scenarios/paper-het-delay.json --penetration 0.1,0.2,0.34 --json > design.json\n  \
    stopgo design scenarios/paper-het-delay-3.json --print-battery > battery.json  # edit, then --battery\n  \
    stopgo design S.json --shard 3/8 --out part-3.csv --resume      # one task of a job array\n  \
    stopgo design S.json --merge part-*.csv --out design.csv         # join and answer\n\n\
    Candidates: every (k1, k2, k3) of the grid (at every --penetration share) that the\n  \
    frequency domain admits — feasible, own loop stable, n* ≥ the HDVs each CAV leads\n  \
    (--min-n-star) — and the frequency-domain best; each runs on every disturbance of the\n  \
    battery for every seed. Safe: no run collides, the least gap ≥ --min-gap-m, DRAC ≤\n  \
    --max-drac-mps2, TET ≤ --max-tet-s. The CSV holds one row per run; the answer is\n  \
    computed from the rows, so merged shards answer as the unsharded design does.\n\n\
    Exit status: 0 done (unsafe candidates are results), 1 interrupted or failed (the rows\n  \
    done are kept: --resume continues), 2 bad input.")]
pub struct DesignArgs {
    /// Scenario file (JSON, format 1) on an open road with a linear CAV.
    pub scenario: PathBuf,
    /// The battery of disturbances (JSON; default: the five of docs/design.md).
    #[arg(long, value_name = "FILE.json")]
    pub battery: Option<PathBuf>,
    /// Print the battery (the default or --battery) as a file to edit, and stop.
    #[arg(long)]
    pub print_battery: bool,
    /// Seeds A..B−1 of the sampled population.
    #[arg(
        long,
        value_name = "A:B",
        default_value = "0:40",
        allow_hyphen_values = true
    )]
    pub seeds: SeedRange,
    /// Values of k1 (1/s²) as A:B:N.
    #[arg(
        long,
        value_name = "A:B:N",
        default_value = "0:1:21",
        allow_hyphen_values = true
    )]
    pub k1: String,
    /// Values of k2 (1/s) as A:B:N.
    #[arg(
        long,
        value_name = "A:B:N",
        default_value = "0:1:21",
        allow_hyphen_values = true
    )]
    pub k2: String,
    /// Values of k3 (1/s) as A:B:N.
    #[arg(
        long,
        value_name = "A:B:N",
        default_value = "0:1:21",
        allow_hyphen_values = true
    )]
    pub k3: String,
    /// CAV shares: that share of the HDVs (evenly placed) becomes CAVs with the candidate's
    /// gains, e.g. 0.1,0.2,0.34 (default: the scenario's CAVs only).
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = share)]
    pub penetration: Vec<f64>,
    /// The n* a candidate needs to be run (default: the HDVs each CAV leads — string stable).
    #[arg(long, value_name = "N")]
    pub min_n_star: Option<usize>,
    /// Safe only if every run's least bumper-to-bumper gap is at least this, m.
    #[arg(long, value_name = "M", default_value_t = Thresholds::default().min_gap_m, value_parser = super::flags::finite, allow_negative_numbers = true)]
    pub min_gap_m: f64,
    /// Safe only if no run needs a DRAC above this, m/s².
    #[arg(long, value_name = "MPS2", default_value_t = Thresholds::default().max_drac_mps2, value_parser = super::flags::positive_s)]
    pub max_drac_mps2: f64,
    /// Safe only if no run spends longer than this with a TTC below the threshold, s.
    #[arg(long, value_name = "S", default_value_t = Thresholds::default().max_tet_s, value_parser = super::flags::time_s)]
    pub max_tet_s: f64,
    /// Print the design as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write one CSV row per run here (as FILE.partial until every row is in).
    #[arg(long, short, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Worker threads (default: one per core); every output is the same for any number.
    #[arg(long, value_name = "N", value_parser = super::flags::count_usize, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    /// Run only the runs whose index ≡ K (mod N), for a job array of N tasks (needs --out).
    #[arg(long, value_name = "K/N", value_parser = parse_shard, requires = "out")]
    pub shard: Option<Shard>,
    /// Continue an interrupted design: keep the rows already in FILE.csv.partial.
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Join shard CSVs of this design (same flags) into --out and answer.
    #[arg(long, num_args = 1.., value_name = "PART.csv", conflicts_with_all = ["threads", "shard", "resume"])]
    pub merge: Option<Vec<PathBuf>>,
    /// Replace an existing output (and an interrupted design's partial file).
    #[arg(long)]
    pub force: bool,
    /// No progress bar, no notes on stderr.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    s.parse()
}

fn share(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a share in [0, 1]")),
    }
}

/// The design's rows as the output file sees them.
struct Layout<'a>(&'a DesignPlan);

impl RowLayout for Layout<'_> {
    fn header(&self) -> String {
        HEADER.to_string()
    }
    fn row_prefix(&self, run: usize) -> String {
        self.0.row_prefix(run)
    }
    fn describe(&self, run: usize) -> String {
        let (c, d, seed) = self.0.locate(run);
        let cand = &self.0.screen.candidates[c];
        format!(
            "candidate {c} (k1 = {}, k2 = {}, k3 = {}), {}, seed {seed}",
            cand.k1, cand.k2, cand.k3, self.0.input.battery.disturbances[d].name
        )
    }
}

/// The rows of `text` (a design CSV, header first), each checked to be run `runs[j]`.
fn parse_rows(
    plan: &DesignPlan,
    text: &str,
    runs: &[usize],
    file: &Path,
) -> Result<Vec<RunRow>, CliError> {
    let names = plan.names();
    let bad = |m: String| CliError::BadInput(format!("{}: {m}", file.display()));
    let mut out = Vec::with_capacity(runs.len());
    for (j, line) in text.lines().skip(1).take(runs.len()).enumerate() {
        if !line.starts_with(&plan.row_prefix(runs[j])) {
            return Err(bad(format!(
                "row {} is not run {} of this design",
                j + 1,
                runs[j]
            )));
        }
        out.push(RunRow::parse(line, &names).map_err(|m| bad(format!("row {}: {m}", j + 1)))?);
    }
    Ok(out)
}

pub fn run(args: DesignArgs) -> Result<(), CliError> {
    shared::threads(args.threads)?;
    if let Some(out) = &args.out {
        super::flags::by_extension("--out", out, &[("csv", ())])?;
    }
    let battery = match &args.battery {
        None => Battery::default_battery(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                CliError::BadInput(format!("--battery {}: cannot read: {e}", p.display()))
            })?;
            Battery::from_text(&text, &p.display().to_string())?
        }
    };
    if args.print_battery {
        return shared::write_stdout(&battery.to_json_pretty());
    }
    let axis = |flag: &str, text: &str| {
        parse_gain_range(text).map_err(|e| CliError::BadInput(format!("--{flag}: {e}")))
    };
    let grid = GainGrid {
        k1: axis("k1", &args.k1)?,
        k2: axis("k2", &args.k2)?,
        k3: axis("k3", &args.k3)?,
    };
    check_gain_grid([grid.k1.len(), grid.k2.len(), grid.k3.len()])
        .map_err(|e| CliError::BadInput(format!("--k1 × --k2 × --k3: {e}")))?;
    let loaded =
        LoadedScenario::from_file(&args.scenario).map_err(|e| CliError::BadInput(e.to_string()))?;
    let started = Instant::now();
    let plan = DesignPlan::new(DesignInput {
        loaded,
        battery,
        seeds: args.seeds,
        grid,
        penetration: args.penetration.clone(),
        min_n_star: args.min_n_star,
        thresholds: Thresholds {
            min_gap_m: args.min_gap_m,
            max_drac_mps2: args.max_drac_mps2,
            max_tet_s: args.max_tet_s,
        },
    })?;
    let total = plan.run_count();
    if let Some(parts) = &args.merge {
        return merge(&args, &plan, parts);
    }
    shared::install_interrupt_handler();
    let shard = args.shard.unwrap_or(Shard::ALL);
    let runs = shard.runs(total);
    let layout = Layout(&plan);
    let (mut rows, mut file) = match &args.out {
        None => (Vec::new(), None),
        Some(out) => {
            let p = output_file::plan(out, &layout, &runs, args.resume, args.force)?;
            match p {
                OutputPlan::Complete => {
                    let text = std::fs::read_to_string(out).map_err(|e| {
                        CliError::Failed(format!("{}: cannot read: {e}", out.display()))
                    })?;
                    (parse_rows(&plan, &text, &runs, out)?, None)
                }
                OutputPlan::Resume { rows, .. } => {
                    let partial = output_file::partial_path(out);
                    let text = std::fs::read_to_string(&partial).map_err(|e| {
                        CliError::Failed(format!("{}: cannot read: {e}", partial.display()))
                    })?;
                    let done = parse_rows(&plan, &text, &runs[..rows], &partial)?;
                    let f = OutputFile::open(out, &layout, &p)?;
                    (done, Some(f))
                }
                OutputPlan::Fresh => {
                    let f = OutputFile::open(out, &layout, &p)?;
                    (Vec::new(), Some(f))
                }
            }
        }
    };
    let resumed = rows.len();
    let todo = &runs[resumed..];
    let mut bar = Progress::new(todo.len() as u64, "runs", args.quiet);
    let run_start = Instant::now();
    let mut written = 0usize;
    let result = {
        let mut take = |row: RunRow| -> Result<(), DesignError> {
            if let Some(f) = file.as_mut() {
                let w = f.writer();
                w.write_all(plan.line(&row).as_bytes())
                    .and_then(|()| w.flush())
                    .map_err(|e| DesignError::Rows {
                        file: "--out".into(),
                        message: format!("cannot write: {e}"),
                    })?;
            }
            rows.push(row);
            written += 1;
            bar.set(written as u64);
            Ok(())
        };
        plan.run(todo, args.threads, &shared::CANCEL, &mut take)
    };
    bar.finish();
    let done = result?;
    let run_wall_s = run_start.elapsed().as_secs_f64();
    if done < todo.len() {
        return Err(CliError::Failed(format!(
            "interrupted after {} of {} runs: the rows done are kept{}",
            resumed + done,
            runs.len(),
            if file.is_some() {
                " (--resume continues)"
            } else {
                ""
            }
        )));
    }
    if let Some(f) = file {
        f.complete()?;
    }
    let steps: u64 = rows[resumed..].iter().map(|r| r.vehicle_steps).sum();
    if !args.quiet {
        eprintln!(
            "stopgo: {written} runs{} in {run_wall_s:.2} s ({:.3e} vehicle-steps/s){}{}; {} candidates screened in {:.2} s",
            if shard == Shard::ALL {
                String::new()
            } else {
                format!(" (shard {shard})")
            },
            if run_wall_s > 0.0 {
                steps as f64 / run_wall_s
            } else {
                0.0
            },
            if resumed > 0 {
                format!(", {resumed} resumed")
            } else {
                String::new()
            },
            args.out
                .as_ref()
                .map(|p| format!(" -> {}", p.display()))
                .unwrap_or_default(),
            plan.screen.candidates.len(),
            started.elapsed().as_secs_f64() - run_wall_s
        );
    }
    if shard != Shard::ALL {
        if !args.quiet {
            eprintln!("stopgo: the answer needs every shard: join them with --merge");
        }
        return Ok(());
    }
    let result = plan.result(&rows)?;
    answer_out(&args, &result)
}

fn merge(args: &DesignArgs, plan: &DesignPlan, parts: &[PathBuf]) -> Result<(), CliError> {
    let pending = args
        .out
        .as_deref()
        .map(|p| PendingFile::create(p, args.force))
        .transpose()?;
    let inputs = parts
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .map(|t| (p.display().to_string(), t))
                .map_err(|e| CliError::BadInput(format!("{}: cannot read: {e}", p.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let text = merge_texts(&inputs, Some((HEADER, plan.run_count())))?;
    let all: Vec<usize> = (0..plan.run_count()).collect();
    let rows = parse_rows(plan, &text, &all, Path::new("--merge"))?;
    if let Some(file) = pending {
        file.write_and_commit(text.as_bytes())?;
    }
    let result = plan.result(&rows)?;
    answer_out(args, &result)
}

fn answer_out(args: &DesignArgs, result: &DesignResult) -> Result<(), CliError> {
    let text = if args.json {
        serde_json::to_string_pretty(result)
            .map_err(|e| CliError::Failed(format!("cannot write JSON: {e}")))?
            + "\n"
    } else {
        table(result)
    };
    shared::write_stdout(&text)
}

fn gains(p: &Pick) -> String {
    let share = p
        .penetration
        .map(|s| format!(", CAV share {s}"))
        .unwrap_or_default();
    format!(
        "k1 = {}, k2 = {}, k3 = {}{share} (n* = {}, fractional {:.3})",
        p.k1, p.k2, p.k3, p.n_star, p.n_star_frac
    )
}

fn fmt_opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |x| format!("{x:.digits$}"))
}

fn cell_line(s: &mut String, b: &Cell) {
    let _ = writeln!(
        s,
        "  {:<10} {:>3}/{:<3} [{:.3}, {:.3}] {:>9} {:>9} {:>8} {:>7.1} {:>8}  {}",
        b.disturbance,
        b.collided_runs,
        b.runs,
        b.collision_probability.wilson95[0],
        b.collision_probability.wilson95[1],
        fmt_opt(b.min_gap_m, 2),
        fmt_opt(b.min_gap_p5_m, 2),
        fmt_opt(b.max_drac_mps2, 2),
        b.max_tet_s,
        fmt_opt(b.late_amplification, 3),
        if b.safe {
            "safe".to_string()
        } else {
            b.violations.join(", ")
        }
    );
}

fn battery_table(s: &mut String, result: &DesignResult, candidate: usize) {
    let _ = writeln!(
        s,
        "  {:<10} {:>7} {:>16} {:>9} {:>9} {:>8} {:>7} {:>8}",
        "", "collided", "Wilson 95 %", "gap m", "gap p5 m", "DRAC", "TET s", "late amp"
    );
    for b in &result.candidates[candidate].battery {
        cell_line(s, b);
    }
}

fn table(r: &DesignResult) -> String {
    let mut s = String::new();
    let t = &r.thresholds;
    let _ = writeln!(
        s,
        "{}: {} candidates of {} screened (n* on the first CAV and its {} HDVs, ω̄ = {:.4} rad/s), \
         {} disturbances, seeds {}:{}: {} runs",
        r.scenario,
        r.candidates.len(),
        r.screened,
        r.chain_hdvs,
        r.omega_bar_rad_s,
        r.battery.disturbances.len(),
        r.seeds[0],
        r.seeds[1],
        r.runs
    );
    let _ = writeln!(
        s,
        "safe: no collision, least gap ≥ {} m, DRAC ≤ {} m/s², TET ≤ {} s; late amplification over the last third of each run",
        t.min_gap_m, t.max_drac_mps2, t.max_tet_s
    );
    let safe = r.candidates.iter().filter(|c| c.safe).count();
    let _ = writeln!(s, "{safe} of {} candidates safe", r.candidates.len());
    let a = &r.answer;
    if let Some(f) = &a.frequency_best {
        let _ = writeln!(
            s,
            "\nfrequency_best: {} — {}",
            gains(f),
            if f.safe { "safe" } else { "UNSAFE" }
        );
        battery_table(&mut s, r, f.candidate);
    }
    match (&a.safe_best, &a.least_unsafe) {
        (Some(b), _) => {
            let _ = writeln!(s, "\nsafe_best: {}", gains(b));
            battery_table(&mut s, r, b.candidate);
        }
        (None, least) => {
            let _ = writeln!(s, "\nsafe_best: none");
            if let Some(b) = &a.binding_constraint {
                let _ = writeln!(s, "binding constraint: {} — {}", b.constraint, b.reason);
            }
            if let Some(l) = least {
                let _ = writeln!(s, "least unsafe: {}", gains(l));
                battery_table(&mut s, r, l.candidate);
            }
        }
    }
    if let (Some(n), Some(c)) = (&r.n_star_robust, r.n_star_robust_candidate) {
        let _ = writeln!(
            s,
            "\nn_star_robust (candidate {c}): n = {} holds for {} of {} populations ({:.3}, Wilson 95 % [{:.3}, {:.3}])",
            n.n, n.holding, n.seeds, n.share, n.wilson95[0], n.wilson95[1]
        );
    }
    s.lines().map(str::trim_end).collect::<Vec<_>>().join("\n") + "\n"
}
