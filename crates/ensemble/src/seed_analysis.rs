//! `stopgo analyze SCENARIO --seeds A:B`: the frequency-domain prediction of every seed's
//! population — the distribution of n* and of ω̄ over the seeds.

use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

use serde::Serialize;
use stopgo_analysis::analyze_population;
use stopgo_parallel::run_in_order;
use stopgo_scenario::{LoadedScenario, Overrides};

use crate::error::{pool, EnsembleError};
use crate::n_star_robust::{n_star_robust, NStarRobust};
use crate::run_ensemble::prepare;
use crate::seed_range::SeedRange;
use crate::spread::Spread;

/// One seed's prediction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedPrediction {
    pub seed: u64,
    /// n* of the first CAV and the HDVs behind it (null without such a chain).
    pub n_star: Option<i32>,
    /// ω̄ = max ω_c over the HDVs, rad/s.
    pub omega_bar_rad_s: f64,
}

/// How many seeds gave one value of n*.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct NStarCount {
    pub n_star: i32,
    pub seeds: usize,
}

/// The spreads of n* and ω̄ over the seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictionSpread {
    pub n_star: Option<Spread>,
    pub omega_bar_rad_s: Option<Spread>,
}

/// The `analyze --seeds --json` document.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedAnalysis {
    pub scenario: String,
    pub seeds: Vec<u64>,
    /// Grid points analysed at.
    pub omega_points: usize,
    /// The CAV the counts are for, and the HDVs counted behind it (the same for every seed:
    /// the seed samples parameters, not the order of the platoon).
    pub chain_cav: Option<usize>,
    pub chain_hdvs: Vec<usize>,
    pub runs: Vec<SeedPrediction>,
    pub spread: PredictionSpread,
    /// The distribution of n*: each value that occurs, in increasing order, with its count.
    pub n_star_counts: Vec<NStarCount>,
    /// The n that holds for ≥ 95 % of the seeds' populations, with its Wilson interval
    /// (null without seeds with a chain).
    pub n_star_robust: Option<NStarRobust>,
}

impl SeedAnalysis {
    /// Pretty-printed JSON with a final newline, as `analyze --json` writes (every `--json` is).
    pub fn to_json_pretty(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self).map(|s| s + "\n")
    }
}

/// Analyses `loaded` on `omega_rad_s` once for every seed of `seeds` (in parallel on
/// `threads` workers, None: one per core); `progress(done, total)` as in
/// [`run_ensemble`](crate::run_ensemble). The first seed in order that the analysis refuses is
/// the error.
pub fn analyze_seeds(
    loaded: &LoadedScenario,
    seeds: SeedRange,
    omega_rad_s: &[f64],
    threads: Option<usize>,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SeedAnalysis, EnsembleError> {
    let overrides = Overrides::default();
    let first = prepare(loaded, &overrides, seeds.start()).map_err(EnsembleError::Scenario)?;
    let a = analyze_population(&first.loaded, &first.population, omega_rad_s)
        .map_err(EnsembleError::Analysis)?;
    let (chain_cav, chain_hdvs) = (a.chain_cav, a.chain_hdvs);
    let (pool, _) = pool(threads)?;
    let work = |k: usize| -> Result<Option<SeedPrediction>, EnsembleError> {
        let seed = seeds.seed(k);
        let p = prepare(loaded, &overrides, seed)
            .map_err(|source| EnsembleError::SeedScenario { seed, source })?;
        let a = analyze_population(&p.loaded, &p.population, omega_rad_s)
            .map_err(|source| EnsembleError::SeedAnalysis { seed, source })?;
        Ok(Some(SeedPrediction {
            seed,
            n_star: a.n_star,
            omega_bar_rad_s: a.omega_bar_rad_s,
        }))
    };
    let total = seeds.len();
    let mut runs = Vec::with_capacity(total);
    let mut take = |k: usize, row: SeedPrediction| -> Result<(), EnsembleError> {
        runs.push(row);
        progress(k + 1, total);
        Ok(())
    };
    let done = run_in_order(&pool, total, cancel, &work, &mut take)?;
    if done < total {
        return Err(EnsembleError::Interrupted { done, total });
    }
    let mut counts: BTreeMap<i32, usize> = BTreeMap::new();
    for n in runs.iter().filter_map(|r| r.n_star) {
        *counts.entry(n).or_default() += 1;
    }
    Ok(SeedAnalysis {
        scenario: first.settings.scenario_name.clone(),
        seeds: seeds.seeds().collect(),
        omega_points: omega_rad_s.len(),
        chain_cav,
        chain_hdvs,
        spread: PredictionSpread {
            n_star: Spread::of_present(runs.iter().map(|r| r.n_star.map(f64::from))),
            omega_bar_rad_s: Spread::of_present(runs.iter().map(|r| Some(r.omega_bar_rad_s))),
        },
        n_star_robust: chain_cav
            .and_then(|_| n_star_robust(&runs.iter().map(|r| r.n_star).collect::<Vec<_>>())),
        n_star_counts: counts
            .into_iter()
            .map(|(n_star, seeds)| NStarCount { n_star, seeds })
            .collect(),
        runs,
    })
}
