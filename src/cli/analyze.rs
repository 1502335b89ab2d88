//! `stopgo analyze SCENARIO [--omega W ...] [--json]`: the frequency-domain prediction of
//! docs/format.md §5 — per HDV its gains, delay, exact critical frequency, the eq. 25 bound and its
//! peak |T|; per CAV its feasibility (eq. 39); per vehicle the critical delay of its own loop;
//! n_stable, n_safe, n_safe_spacing and n* of the first CAV and the HDVs behind it, with the
//! frequencies that limit them, and the counts of every further chain. The work is in
//! `stopgo_analysis` and `stopgo_freq`; this module maps arguments, errors and text.

use std::fmt::Write as _;
use std::path::PathBuf;

use serde_json::Value;
use stopgo_analysis::{analyze_vehicles, linearise_population, LinearisedVehicle};
use stopgo_ensemble::{analyze_seeds, SeedAnalysis, SeedRange, Spread};
use stopgo_freq::PlatoonAnalysis;
use stopgo_scenario::format::LoadedScenario;
use stopgo_sim::population::Population;

use super::shared::{self, grid, load, threads, CANCEL};
use super::CliError;
use crate::progress::Progress;

#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
    stopgo analyze scenarios/paper-het-delay.json                 # readable table\n  \
    stopgo analyze scenarios/paper-het-delay.json --json > a.json # docs/format.md §5 document\n  \
    stopgo analyze scenarios/paper-het-delay.json --omega 0.1 0.2 0.3\n  \
    stopgo analyze scenarios/paper-het-delay.json --seeds 1:41    # n* over 40 populations\n\n\
    With --seeds A:B (seeds A to B-1) the prediction is made for every seed's population;\n  \
    --json prints {\"scenario\", \"seeds\": [...], \"omega_points\", \"chain_cav\", \"chain_hdvs\",\n  \
    \"runs\": [{\"seed\", \"n_star\", \"omega_bar_rad_s\"}], \"spread\": {\"n_star\", \"omega_bar_rad_s\":\n  \
    {\"n\", \"min\", \"q1\", \"median\", \"q3\", \"max\", \"mean\"}}, \"n_star_counts\": [{\"n_star\", \"seeds\"}],\n  \"n_star_robust\": {\"n\", \"holding\", \"seeds\", \"share\", \"wilson95\"}}.\n\n\
    Exit status: 0 done, 1 failed, 2 bad input.")]
pub struct AnalyzeArgs {
    /// Scenario file (JSON, format 1).
    pub scenario: PathBuf,
    /// Frequencies in rad/s to analyse at, instead of the scenario's analysis.omega_rad_s.
    #[arg(long, value_name = "RAD_PER_S", num_args = 1.., allow_negative_numbers = true)]
    pub omega: Vec<f64>,
    /// Print the JSON document (docs/format.md §5) to stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Seed for every sampled parameter (overrides the scenario's).
    #[arg(long, value_name = "N", value_parser = super::flags::whole_u64, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// The prediction for each of seeds A, A+1, …, B−1 (B excluded): the distribution of n*
    /// and ω̄ over the sampled populations.
    #[arg(
        long,
        value_name = "A:B",
        allow_hyphen_values = true,
        conflicts_with = "seed"
    )]
    pub seeds: Option<SeedRange>,
    /// Worker threads for --seeds (default: one per core).
    #[arg(long, value_name = "N", requires = "seeds", value_parser = super::flags::count_usize, allow_negative_numbers = true)]
    pub threads: Option<usize>,
}

pub fn run(args: AnalyzeArgs) -> Result<(), CliError> {
    if let Some(seeds) = args.seeds {
        return over_seeds(&args, seeds);
    }
    let prepared = load(&args.scenario, args.seed)?;
    let loaded = &prepared.loaded;
    let pop = &prepared.population;
    let omegas = grid(loaded, &args.omega)?;
    let vehicles = linearise_population(loaded, pop)?;
    let analysis = analyze_vehicles(loaded, &vehicles, &omegas)?;
    let text = if args.json {
        json(loaded, pop, &analysis)?
    } else {
        table(loaded, pop, &vehicles, &analysis)
    };
    shared::write_stdout(&text)
}

/// `analyze --seeds A:B`.
fn over_seeds(args: &AnalyzeArgs, seeds: SeedRange) -> Result<(), CliError> {
    let loaded = LoadedScenario::from_file(&args.scenario)?;
    let omegas = grid(&loaded, &args.omega)?;
    let threads = threads(args.threads)?;
    shared::install_interrupt_handler();
    let mut bar: Option<Progress> = None;
    let mut progress = |done: usize, total: usize| {
        // Quiet with --json, like the rest of analyze; a bar only shows after a second.
        bar.get_or_insert_with(|| Progress::new(total as u64, "seeds", false))
            .set(done as u64);
    };
    let result = analyze_seeds(&loaded, seeds, &omegas, threads, &CANCEL, &mut progress);
    if let Some(mut b) = bar {
        b.finish();
    }
    let a = result?;
    let text = if args.json {
        a.to_json_pretty()?
    } else {
        seeds_table(&a)
    };
    shared::write_stdout(&text)
}

/// The readable form of `analyze --seeds`.
fn seeds_table(a: &SeedAnalysis) -> String {
    let mut s = String::new();
    let (first, last) = (a.seeds[0], a.seeds[a.seeds.len() - 1]);
    let _ = writeln!(
        s,
        "{}: seeds {first}–{last} ({} populations), {} grid frequencies",
        a.scenario,
        a.seeds.len(),
        a.omega_points
    );
    let chain = a.chain_cav.filter(|_| !a.chain_hdvs.is_empty());
    match chain {
        Some(cav) => {
            let _ = writeln!(
                s,
                "n* of CAV {cav} and the {} HDVs behind it; ω̄ = max ω_c over the HDVs",
                a.chain_hdvs.len()
            );
        }
        None => {
            let _ = writeln!(
                s,
                "No CAV with HDVs behind it: no n*. ω̄ = max ω_c over the HDVs"
            );
        }
    }
    let _ = writeln!(s, "\n{:>20} {:>5} {:>12}", "seed", "n*", "ω̄ (rad/s)");
    for r in &a.runs {
        let n = r.n_star.map_or_else(|| "—".to_string(), |n| n.to_string());
        let _ = writeln!(s, "{:>20} {n:>5} {:>12.6}", r.seed, r.omega_bar_rad_s);
    }
    let line = |name: &str, sp: &Option<Spread>, d: usize| {
        match sp {
        Some(p) => format!(
            "{name}: min {:.d$}, q1 {:.d$}, median {:.d$}, q3 {:.d$}, max {:.d$}, mean {:.4} ({} seeds)\n",
            p.min, p.q1, p.median, p.q3, p.max, p.mean, p.n
        ),
        None => String::new(),
    }
    };
    let _ = writeln!(s);
    if chain.is_some() {
        s.push_str(&line("n*", &a.spread.n_star, 2));
        let counts: Vec<String> = a
            .n_star_counts
            .iter()
            .map(|c| format!("n* = {}: {}", c.n_star, c.seeds))
            .collect();
        let _ = writeln!(s, "seeds by n*: {}", counts.join(", "));
        if let Some(r) = &a.n_star_robust {
            let _ = writeln!(
                s,
                "robust n* (holds for ≥ 95 % of the populations): {} — {} of {} seeds, Wilson 95 % [{:.3}, {:.3}]",
                r.n, r.holding, r.seeds, r.wilson95[0], r.wilson95[1]
            );
        }
    }
    s.push_str(&line("ω̄ (rad/s)", &a.spread.omega_bar_rad_s, 6));
    s
}

fn json(
    loaded: &LoadedScenario,
    pop: &Population,
    a: &PlatoonAnalysis,
) -> Result<String, CliError> {
    let mut doc = serde_json::to_value(a)?;
    if let Value::Object(map) = &mut doc {
        map.insert("scenario".into(), Value::from(loaded.scenario.name.clone()));
        map.insert("v_star_mps".into(), Value::from(pop.v_star_mps));
    }
    let mut text = serde_json::to_string_pretty(&doc)?;
    text.push('\n');
    Ok(text)
}

/// The critical delay of a vehicle's own loop, `∞` when no delay destabilises it, marked `!`
/// when the vehicle's delay is past it.
fn critical_delay(l: &stopgo_freq::LocalStability) -> String {
    let mark = if l.stable { "" } else { "!" };
    match l.critical_delay_s {
        Some(c) => format!("{c:.4}{mark}"),
        None => "∞".to_string(),
    }
}

/// `x` with `d` decimals, or `—` when absent.
fn opt(x: Option<f64>, d: usize) -> String {
    x.map_or_else(|| "—".to_string(), |x| format!("{x:.d$}"))
}

fn table(
    loaded: &LoadedScenario,
    pop: &Population,
    vehicles: &[LinearisedVehicle],
    a: &PlatoonAnalysis,
) -> String {
    let mut s = String::new();
    let road = if pop.is_open_road() {
        "open road"
    } else {
        "ring (analysed as the open chain 0, 1, …)"
    };
    let (lo, hi) = a
        .omega_rad_s
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &w| (l.min(w), h.max(w)));
    let _ = writeln!(
        s,
        "{}: {} followers, {road}, v* = {:.4} m/s, η = {}",
        loaded.scenario.name,
        vehicles.len(),
        pop.v_star_mps,
        a.eta
    );
    let _ = writeln!(
        s,
        "frequency grid: {} points from {lo} to {hi} rad/s",
        a.omega_rad_s.len()
    );
    let model_of = |n: usize| {
        vehicles
            .iter()
            .find(|v| v.vehicle == n)
            .map_or("?", |v| v.model)
    };

    if !a.hdv.is_empty() {
        let _ = writeln!(
            s,
            "\nHuman drivers (HDV): |T| > 1 below ω_c, where they amplify waves"
        );
        let _ = writeln!(
            s,
            "{:>7}  {:<6} {:>10} {:>9} {:>9} {:>7} {:>7} {:>9} {:>12} {:>14} {:>9} {:>11}",
            "vehicle",
            "model",
            "k1 (1/s²)",
            "k2 (1/s)",
            "k3 (1/s)",
            "λ2 (s)",
            "τ (s)",
            "τ_crit (s)",
            "ω_c (rad/s)",
            "eq.25 (rad/s)",
            "peak |T|",
            "at (rad/s)"
        );
        for h in &a.hdv {
            let _ = writeln!(
                s,
                "{:>7}  {:<6} {:>10.6} {:>9.6} {:>9.6} {:>7.3} {:>7.4} {:>9} {:>12.6} {:>14} {:>9.4} {:>11.5}",
                h.vehicle,
                model_of(h.vehicle),
                h.k1,
                h.k2,
                h.k3,
                h.lambda2_s,
                h.tau_s,
                critical_delay(&h.local_stability),
                h.omega_critical_rad_s,
                opt(h.omega_eq25_rad_s, 6),
                h.abs_t_peak,
                h.omega_peak_rad_s
            );
        }
    }
    if !a.cav.is_empty() {
        let _ = writeln!(s, "\nAutomated vehicles (CAV): feasible when eq. 39 holds, K_A² − k3² − 2k1 ≥ 0 (|T_A| ≤ 1 at every ω)");
        let _ = writeln!(
            s,
            "{:>7}  {:<10} {:>10} {:>9} {:>9} {:>7} {:>10} {:>10} {:>10} {:>9} {:>10} {:>12}",
            "vehicle",
            "controller",
            "k1 (1/s²)",
            "k2 (1/s)",
            "k3 (1/s)",
            "λ2 (s)",
            "V2V τ (s)",
            "τ_crit (s)",
            "eq.39 lhs",
            "feasible",
            "max |T_A|",
            "max |1−T_A|"
        );
        for c in &a.cav {
            let comm = vehicles
                .iter()
                .find(|v| v.vehicle == c.vehicle)
                .map_or(c.tau_s, |v| v.predecessor_delay_s);
            let max = |x: &[f64]| x.iter().fold(0.0_f64, |m, &v| m.max(v));
            let _ = writeln!(
                s,
                "{:>7}  {:<10} {:>10.6} {:>9.6} {:>9.6} {:>7.3} {:>10.4} {:>10} {:>10.5} {:>9} {:>10.5} {:>12.5}",
                c.vehicle,
                model_of(c.vehicle),
                c.k1,
                c.k2,
                c.k3,
                c.lambda2_s,
                comm,
                critical_delay(&c.local_stability),
                c.eq39_lhs,
                if c.feasible { "yes" } else { "NO" },
                max(&c.abs_t),
                max(&c.abs_one_minus_t)
            );
        }
    }
    let _ = writeln!(s);
    match (a.chain_cav, a.n_stable_min, a.n_safe_min, a.n_star) {
        (Some(cav), Some(ns), Some(ng), Some(nstar)) => {
            let behind = match (a.chain_hdvs.first(), a.chain_hdvs.last()) {
                (Some(f), Some(l)) if f == l => format!("vehicle {f}"),
                (Some(f), Some(l)) => format!("vehicles {f}–{l}"),
                _ => "none".to_string(),
            };
            let _ = writeln!(
                s,
                "CAV {cav} and the {} HDVs behind it ({behind}); minima over the {} grid frequencies below ω̄ = max ω_c = {:.6} rad/s:",
                a.chain_hdvs.len(),
                a.omega_rad_s.iter().filter(|&&w| w < a.omega_bar_rad_s).count(),
                a.omega_bar_rad_s
            );
            let at = |w: Option<f64>| {
                w.map_or_else(
                    || "no grid frequency below ω̄: nothing limits it".into(),
                    |w| format!("limited at ω = {w:.6} rad/s"),
                )
            };
            let _ = writeln!(
                s,
                "  n_stable = {ns:>3}   {}   (string stable: |T_A| Π|T_i| ≤ 1)",
                at(a.omega_limit_stable_rad_s)
            );
            let _ = writeln!(
                s,
                "  n_safe   = {ng:>3}   {}   (eq. 36: |1−T_A| Π|T_i| ≤ η, the CAV's spacing behind n HDVs)",
                at(a.omega_limit_safe_rad_s)
            );
            if let Some(nsp) = a.n_safe_spacing_min {
                let _ = writeln!(
                    s,
                    "  n_safe_spacing = {nsp:>3}   (this order: every vehicle's own spacing within η, |T_A| Π_{{i<m}}|T_i| |1−T_m| ≤ η)"
                );
            }
            let _ = writeln!(
                s,
                "  n*       = {nstar:>3}   {}",
                a.omega_limit_rad_s.map_or_else(
                    || "no grid frequency below ω̄".into(),
                    |w| format!("most unfavourable ω = {w:.6} rad/s")
                )
            );
            if let Some(c) = a.cav.iter().find(|c| c.vehicle == cav) {
                if !c.feasible {
                    let _ = writeln!(
                        s,
                        "  note: CAV {cav} fails eq. 39, so it amplifies some frequency itself"
                    );
                }
            }
            if ns < 0 || ng < 0 {
                let _ = writeln!(
                    s,
                    "  (−1: the CAV alone already breaks the condition at that frequency)"
                );
            }
        }
        _ => match &a.counts_null_reason {
            Some(why) => {
                let _ = writeln!(s, "No counts: {why}.");
            }
            None => {
                let _ = writeln!(
                    s,
                    "No CAV: n_stable, n_safe and n* count the HDVs behind the first CAV. ω̄ = max ω_c = {:.6} rad/s.",
                    a.omega_bar_rad_s
                );
            }
        },
    }
    for c in a.chains.iter().skip(1) {
        let counts = match (c.n_star, c.n_safe_spacing_min) {
            (Some(n), Some(sp)) => format!("n* = {n}, n_safe_spacing = {sp}"),
            _ => format!(
                "no counts: {}",
                c.counts_null_reason.as_deref().unwrap_or("—")
            ),
        };
        let _ = writeln!(
            s,
            "Chain of CAV {} ({} HDVs behind it): {counts}",
            c.cav,
            c.hdvs.len()
        );
    }
    if !a.locally_unstable.is_empty() {
        let _ = writeln!(
            s,
            "\nwarning: locally unstable (own loop, docs/model.md §5b): vehicle(s) {:?}. Their |T| describes no steady \
             state: a time-domain run grows without bound.",
            a.locally_unstable
        );
    }
    let _ = writeln!(
        s,
        "\nω_c is exact (the largest ω with |T| > 1; 0 if never). eq. 25 is the paper's closed form: an upper bound on ω_c, \
         not its value (— where it does not apply)."
    );
    s
}
