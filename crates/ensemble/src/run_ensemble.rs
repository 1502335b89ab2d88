//! `stopgo run SCENARIO --seeds A:B`: the scenario once per seed, each run's summary reduced
//! to one row, and the ensemble's collision probability and spreads.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use serde::Serialize;
use stopgo_analysis::{analyze_population, scenario_omegas};
use stopgo_parallel::run_in_order;
use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
use stopgo_sim::observer::EndReason;
use stopgo_sim::{Driver, Population};

use crate::error::{pool, EnsembleError};
use crate::seed_range::SeedRange;
use crate::spread::Spread;
use crate::wilson::wilson95;

/// How to run an ensemble.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnsembleOptions {
    /// Worker threads (None: one per core); the result is the same for any number.
    pub threads: Option<usize>,
    /// The overrides of `stopgo run` (`dt_s`, `duration_s`, `record_every`) for every seed;
    /// its `seed` is replaced by each seed of the range.
    pub overrides: Overrides,
}

/// One seed's run, from its summary (docs/format.md §5) as `stopgo run --seed S` writes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedRun {
    pub seed: u64,
    pub collided: bool,
    pub max_amplification: Option<f64>,
    pub min_gap_m: Option<f64>,
    pub tet_s: f64,
    /// Only when the scenario has a CAV with HDVs behind it: that seed's n* (null where the
    /// analysis gives none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_star: Option<Option<i32>>,
    /// How the run ended (`completed`, `collision`, `non_finite`) and when, s.
    pub end: &'static str,
    pub t_end_s: f64,
    /// Whether the state became NaN or infinite (`end` is `non_finite`).
    #[serde(skip)]
    pub non_finite: bool,
}

/// The share of runs that collided.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CollisionProbability {
    /// k / n.
    pub estimate: f64,
    /// Wilson score 95 % interval `[lower, upper]`.
    pub wilson95: [f64; 2],
}

/// The spread of each reported metric over the runs that have it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnsembleSpread {
    pub max_amplification: Option<Spread>,
    pub min_gap_m: Option<Spread>,
    pub tet_s: Option<Spread>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub n_star: Option<Option<Spread>>,
}

/// The ensemble summary (docs/format.md §7). Nothing in it depends on the thread count or the
/// clock.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnsembleSummary {
    pub scenario: String,
    pub seeds: Vec<u64>,
    pub dt_s: f64,
    /// Steps of a whole run (a run that stops at a collision takes fewer).
    pub steps: u64,
    pub runs: Vec<SeedRun>,
    pub collided_runs: usize,
    pub collision_probability: CollisionProbability,
    /// Runs whose state became NaN or infinite (their metrics are those of the steps before).
    pub non_finite_runs: usize,
    pub spread: EnsembleSpread,
}

impl EnsembleSummary {
    /// Pretty JSON with a final newline, as `stopgo run` writes a summary.
    pub fn to_json_pretty(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self).map(|s| s + "\n")
    }
}

/// What running the ensemble took, beside its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct EnsembleRun {
    pub summary: EnsembleSummary,
    /// Worker threads used.
    pub threads: usize,
    /// Wall time of the runs, s.
    pub wall_s: f64,
    /// Followers × steps, summed over the runs.
    pub vehicle_steps: u64,
    /// Seeds whose population the frequency domain could not analyse (their `n_star` is
    /// null), with the reason.
    pub n_star_failures: Vec<(u64, String)>,
}

/// The scenario prepared with seed `seed` and `overrides` (its seed replaced).
pub(crate) fn prepare(
    loaded: &LoadedScenario,
    overrides: &Overrides,
    seed: u64,
) -> Result<Prepared, stopgo_scenario::ScenarioError> {
    let o = Overrides {
        seed: Some(seed),
        ..overrides.clone()
    };
    Prepared::new(loaded.clone(), &o)
}

/// Whether the first CAV has an HDV right behind it: the chain whose n* the frequency domain
/// counts (docs/model.md §5) is then not empty. Vehicles are in platoon order; a ring is
/// analysed as the open chain 0, 1, ….
pub fn has_cav_chain(population: &Population) -> bool {
    let mut drivers = population.vehicles.iter().map(|v| &v.driver);
    drivers.any(|d| matches!(d, Driver::Cav(_))) && matches!(drivers.next(), Some(Driver::Hdv(_)))
}

/// Runs `loaded` once for every seed of `seeds` (in parallel) and summarises the runs.
/// `progress(done, total)` is told the runs done so far, in seed order. A collision or a
/// blow-up is a row, not an error; the first seed in order whose run fails is the error.
/// When `cancel` is set no new run starts and the result is [`EnsembleError::Interrupted`].
pub fn run_ensemble(
    loaded: &LoadedScenario,
    seeds: SeedRange,
    options: &EnsembleOptions,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<EnsembleRun, EnsembleError> {
    let first =
        prepare(loaded, &options.overrides, seeds.start()).map_err(EnsembleError::Scenario)?;
    let chain = has_cav_chain(&first.population);
    // A grid the analysis refuses leaves every n* null (noted), not the runs undone.
    let omegas = chain.then(|| scenario_omegas(&first.loaded).map_err(|e| e.to_string()));
    let (pool, threads) = pool(options.threads)?;

    let work = |k: usize| -> Result<Option<(SeedRun, u64, Option<String>)>, EnsembleError> {
        let seed = seeds.seed(k);
        let p = prepare(loaded, &options.overrides, seed)
            .map_err(|source| EnsembleError::SeedScenario { seed, source })?;
        let Some(done) = p
            .run_summary(cancel)
            .map_err(|source| EnsembleError::Run { seed, source })?
        else {
            return Ok(None);
        };
        let s = &done.summary;
        let (n_star, failure) = match &omegas {
            None => (None, None),
            Some(Err(e)) => (Some(None), Some(e.clone())),
            Some(Ok(w)) => match analyze_population(&p.loaded, &p.population, w) {
                Ok(a) => (Some(a.n_star), None),
                Err(e) => (Some(None), Some(e.to_string())),
            },
        };
        let row = SeedRun {
            seed,
            collided: s.collided,
            max_amplification: s.max_amplification,
            min_gap_m: s.min_gap_m,
            tet_s: s.tet_s,
            n_star,
            end: done.end.reason.as_str(),
            t_end_s: s.t_end_s,
            non_finite: matches!(done.end.reason, EndReason::NonFinite { .. }),
        };
        let vehicle_steps = done.end.steps * s.vehicles.len() as u64;
        Ok(Some((row, vehicle_steps, failure)))
    };
    let started = Instant::now();
    let mut runs = Vec::with_capacity(seeds.len());
    let mut vehicle_steps = 0u64;
    let mut n_star_failures = Vec::new();
    let total = seeds.len();
    let mut take = |k: usize,
                    (row, steps, failure): (SeedRun, u64, Option<String>)|
     -> Result<(), EnsembleError> {
        vehicle_steps = vehicle_steps.saturating_add(steps);
        if let Some(f) = failure {
            n_star_failures.push((row.seed, f));
        }
        runs.push(row);
        progress(k + 1, total);
        Ok(())
    };
    let done = run_in_order(&pool, total, cancel, &work, &mut take)?;
    let wall_s = started.elapsed().as_secs_f64();
    if done < total {
        return Err(EnsembleError::Interrupted { done, total });
    }
    Ok(EnsembleRun {
        summary: summarise(&first, seeds, runs, chain),
        threads,
        wall_s,
        vehicle_steps,
        n_star_failures,
    })
}

fn summarise(
    first: &Prepared,
    seeds: SeedRange,
    runs: Vec<SeedRun>,
    chain: bool,
) -> EnsembleSummary {
    let n = runs.len();
    let collided_runs = runs.iter().filter(|r| r.collided).count();
    let non_finite_runs = runs.iter().filter(|r| r.non_finite).count();
    let spread = EnsembleSpread {
        max_amplification: Spread::of_present(runs.iter().map(|r| r.max_amplification)),
        min_gap_m: Spread::of_present(runs.iter().map(|r| r.min_gap_m)),
        tet_s: Spread::of_present(runs.iter().map(|r| Some(r.tet_s))),
        n_star: chain
            .then(|| Spread::of_present(runs.iter().map(|r| r.n_star.flatten().map(f64::from)))),
    };
    EnsembleSummary {
        scenario: first.settings.scenario_name.clone(),
        seeds: seeds.seeds().collect(),
        dt_s: first.settings.dt_s,
        steps: first.settings.steps,
        collided_runs,
        collision_probability: CollisionProbability {
            estimate: collided_runs as f64 / n as f64,
            // n ≥ 1 and k ≤ n: always an interval.
            wilson95: wilson95(collided_runs, n).unwrap_or([0.0, 1.0]),
        },
        non_finite_runs,
        spread,
        runs,
    }
}
