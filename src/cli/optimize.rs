//! `stopgo optimize SCENARIO --k1 A:B:N --k2 A:B:N --k3 A:B:N [--json] [--plot FILE.svg]`:
//! the gain search of the paper's section 4 (Fig. 2) for the first CAV (its λ2 and delay from
//! the scenario) and the HDVs behind it. The HDVs' log-magnitudes are computed once; the
//! triples are scored in parallel (rayon) by `stopgo_freq::gain_search`; infeasible triples
//! (eq. 39) score −2. `--plot` draws the three Fig. 2 heatmaps through the best point with the
//! picture of `stopgo plot optimize` (`stopgo_plot::optimize`), so both draw the same figure.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use serde_json::Value;
use stopgo_analysis::{gain_search_chain, linearise_population};
use stopgo_freq::{
    check_gain_grid, gain_search, parse_gain_range, GainSearchInput, GainSearchResult, LinearGains,
};

use stopgo_plot::optimize::{BestPoint, GainHeatmaps, OptimizeDoc};

use super::error::{CliError, Context};
use super::shared::{self, grid, load, PictureFile};
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo optimize scenarios/paper-het-delay.json --k1 0:1:21 --k2 0:1:21 --k3 0:1:21\n  \
    stopgo optimize scenarios/paper-het-delay.json --plot fig2.svg --json > opt.json\n\n\
    A:B:N is N evenly spaced values from A to B, both included. Exit status: 0 done, 1 failed, 2 bad input.")]
pub struct OptimizeArgs {
    /// Scenario file (JSON, format 1) with at least one CAV.
    pub scenario: PathBuf,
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
    /// Print the JSON document (docs/format.md §5) to stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Draw the three heatmaps of Fig. 2 (k1×k2, k1×k3, k2×k3 through the best point): SVG
    /// or PNG by the extension (.svg or .png, any case; any other is refused).
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Replace an existing plot file.
    #[arg(long)]
    pub force: bool,
    /// Frequencies in rad/s instead of the scenario's analysis.omega_rad_s.
    #[arg(long, value_name = "RAD_PER_S", num_args = 1.., allow_negative_numbers = true)]
    pub omega: Vec<f64>,
    /// Seed for every sampled parameter (overrides the scenario's).
    #[arg(long, value_name = "N", value_parser = super::flags::whole_u64, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Size of the `--plot` picture: three square-ish panels and the legend.
const PLOT_WIDTH_PX: u32 = 1560;
const PLOT_HEIGHT_PX: u32 = 540;

pub fn run(args: OptimizeArgs) -> Result<(), CliError> {
    let axis = |flag: &str, text: &str| parse_gain_range(text).bad_input_in(format!("--{flag}"));
    let (k1, k2, k3) = (
        axis("k1", &args.k1)?,
        axis("k2", &args.k2)?,
        axis("k3", &args.k3)?,
    );
    // The grid's size is usage, refused before the scenario is read.
    check_gain_grid([k1.len(), k2.len(), k3.len()]).bad_input_in("--k1 × --k2 × --k3")?;
    let prepared = load(&args.scenario, args.seed)?;
    let loaded = &prepared.loaded;
    let omegas = grid(loaded, &args.omega)?;
    let vehicles = linearise_population(loaded, &prepared.population)?;
    let chain = gain_search_chain(loaded, &vehicles)?;
    // Check the picture's target before any work.
    let plot_out = args
        .plot
        .clone()
        .map(|p| PictureFile::new("--plot", p, args.force, PLOT_WIDTH_PX, PLOT_HEIGHT_PX))
        .transpose()?;

    let hdvs: Vec<LinearGains> = chain.hdvs.iter().map(|v| v.gains).collect();
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav: chain.cav.gains,
        eta: loaded.scenario.analysis.eta,
        omega_rad_s: &omegas,
        k1: &k1,
        k2: &k2,
        k3: &k3,
    };
    let total = (k1.len() * k2.len() * k3.len()) as u64;
    let progress = Mutex::new(Progress::new(total, "triples", args.quiet));
    let report = |done: u64, _total: u64| {
        if let Ok(mut p) = progress.lock() {
            p.set(done);
        }
    };
    let start = Instant::now();
    let result = gain_search(&input, Some(&report)).bad_input_in(&loaded.file)?;
    let wall_s = start.elapsed().as_secs_f64();
    if let Ok(mut p) = progress.lock() {
        p.finish();
    }

    if let Some(out) = plot_out {
        let title = match result.best {
            Some(b) => format!(
                "{}: n* of CAV {} and {} HDVs — best (k1, k2, k3) = ({}, {}, {}), n* = {}",
                loaded.scenario.name,
                chain.cav.vehicle,
                hdvs.len(),
                trim(b.k1),
                trim(b.k2),
                trim(b.k3),
                b.n_star
            ),
            None => format!("{}: no feasible gains in the ranges", loaded.scenario.name),
        };
        let doc = OptimizeDoc {
            k1: result.k1.clone(),
            k2: result.k2.clone(),
            k3: result.k3.clone(),
            n_star: result.n_star.clone(),
            best: result.best.map(|b| BestPoint {
                k1: b.k1,
                k2: b.k2,
                k3: b.k3,
                n_star: b.n_star,
            }),
            scenario: Some(loaded.scenario.name.clone()),
        };
        let picture = GainHeatmaps::from_doc(&doc, &loaded.file, Some(title))?;
        out.save(&picture)?;
    }
    let text = if args.json {
        let mut doc = serde_json::to_value(&result)?;
        if let Value::Object(map) = &mut doc {
            map.insert("scenario".into(), Value::from(loaded.scenario.name.clone()));
            map.insert("cav_vehicle".into(), Value::from(chain.cav.vehicle));
            map.insert(
                "hdv_vehicles".into(),
                Value::from(chain.hdvs.iter().map(|v| v.vehicle).collect::<Vec<_>>()),
            );
            map.insert("frequencies".into(), Value::from(omegas.len()));
            map.insert("wall_s".into(), Value::from(wall_s));
        }
        serde_json::to_string_pretty(&doc)? + "\n"
    } else {
        summary(
            &loaded.scenario.name,
            chain.cav.vehicle,
            hdvs.len(),
            &omegas,
            &result,
            wall_s,
        )
    };
    shared::write_stdout(&text)
}

fn summary(
    name: &str,
    cav: usize,
    n_hdv: usize,
    omegas: &[f64],
    r: &GainSearchResult,
    wall_s: f64,
) -> String {
    let mut s = String::new();
    let (n1, n2, n3) = (r.k1.len(), r.k2.len(), r.k3.len());
    let cells = || {
        r.n_star.iter().enumerate().flat_map(move |(i1, a)| {
            a.iter().enumerate().flat_map(move |(i2, b)| {
                b.iter().enumerate().map(move |(i3, &n)| ([i1, i2, i3], n))
            })
        })
    };
    let feasible = cells().filter(|&(_, n)| n != -2).count();
    let window = omegas.iter().filter(|&&w| w < r.omega_bar_rad_s).count();
    let _ = writeln!(
        s,
        "{name}: gain search for CAV {cav} (λ2 = {} s) and the {n_hdv} HDVs behind it, η = {}",
        r.lambda2_s, r.eta
    );
    let _ = writeln!(
        s,
        "{n1} × {n2} × {n3} = {} triples, {} frequencies ({window} below ω̄ = {:.6} rad/s), {wall_s:.3} s",
        n1 * n2 * n3,
        omegas.len(),
        r.omega_bar_rad_s
    );
    let _ = writeln!(
        s,
        "feasible (eq. 39): {feasible} triples; {} infeasible and {} with an unstable own loop (docs/model.md §5b) score −2",
        r.infeasible_triples, r.unstable_triples
    );
    let Some(b) = r.best else {
        let _ = writeln!(s, "no feasible triple: widen the ranges");
        return s;
    };
    let _ = writeln!(
        s,
        "best: k1 = {} 1/s², k2 = {} 1/s, k3 = {} 1/s  →  n* = {} (n_stable {}, n_safe {}; fractional n* {:.4})",
        b.k1, b.k2, b.k3, b.n_star, b.n_stable, b.n_safe, b.n_star_frac
    );
    if b.k3 > 0.0 {
        let _ = writeln!(
            s,
            "      k2/k3 = {:.4} against η = {} (the paper's optimum: k1 = 0, k2 ≈ η k3)",
            b.k2 / b.k3,
            r.eta
        );
    }
    let _ = writeln!(
        s,
        "{} triples reach n* = {} ({} of them with k1 = 0); the best among them: {}",
        r.ties_at_best, b.n_star, r.ties_at_best_k1_zero, r.tie_break
    );
    for e in &r.best_on_edge {
        let _ = writeln!(
            s,
            "warning: the best point lies on the grid's edge, {e}: the optimum may lie beyond it; widen that range"
        );
    }
    // The k2 × k3 slice through the best k1: where the paper's ridge k2 ≈ η k3 shows.
    if n2 <= 41 && n3 <= 41 {
        let slice = &r.n_star[b.index[0]];
        let _ = writeln!(
            s,
            "\nn* at k1 = {} over k2 (rows, 1/s) × k3 (columns, 1/s); · infeasible, * the best",
            b.k1
        );
        let _ = write!(s, "{:>8}", "k2 \\ k3");
        for k in &r.k3 {
            let _ = write!(s, "{:>5} ", trim(*k));
        }
        let _ = writeln!(s);
        for (i2, row) in slice.iter().enumerate() {
            let _ = write!(s, "{:>8}", trim(r.k2[i2]));
            for (i3, &n) in row.iter().enumerate() {
                let cell = if n == -2 {
                    "·".to_string()
                } else {
                    n.to_string()
                };
                let mark = if [b.index[0], i2, i3] == b.index {
                    '*'
                } else {
                    ' '
                };
                let _ = write!(s, "{cell:>5}{mark}");
            }
            let _ = writeln!(s);
        }
    }
    s.lines().map(str::trim_end).collect::<Vec<_>>().join("\n") + "\n"
}

/// A gain for a column head or title: at most 4 decimals, no trailing zeros.
fn trim(x: f64) -> String {
    let t = format!("{x:.4}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t.is_empty() || t == "-" {
        "0".into()
    } else {
        t.to_string()
    }
}
