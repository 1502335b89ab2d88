//! The design: the screened candidates, each run on every disturbance over the seeds, in
//! parallel, and the answer computed from the runs' rows.
//!
//! Run `k` of a design is candidate `k / (D·S)`, disturbance `(k / S) mod D` and seed
//! `A + k mod S` for D disturbances and S seeds `A..B`: the index a shard (`k mod N = K`)
//! and a resumed file refer to.

use std::sync::atomic::AtomicBool;

use serde::Serialize;
use serde_json::Value;
use stopgo_analysis::{gain_search_chain, linearise_population};
use stopgo_ensemble::{n_star_robust, NStarRobust, SeedRange};
use stopgo_freq::{gain_search, GainSearchInput, LinearGains};
use stopgo_parallel::run_in_order;
use stopgo_scenario::{LoadedScenario, Prepared};
use stopgo_sim::observer::{EndReason, Observer};

use crate::answer::{answer, Answer};
use crate::battery::Battery;
use crate::candidate::{screen, Candidate, GainGrid, Screen};
use crate::cell::{Cell, Thresholds};
use crate::error::DesignError;
use crate::late_amplification::LateAmplificationObserver;
use crate::run_row::{row_prefix, RunRow};
use crate::variant::Variant;

/// What to design.
#[derive(Debug, Clone)]
pub struct DesignInput {
    pub loaded: LoadedScenario,
    pub battery: Battery,
    pub seeds: SeedRange,
    pub grid: GainGrid,
    /// CAV shares (empty: the scenario's own CAVs only).
    pub penetration: Vec<f64>,
    /// The n* the screen asks for (None: the HDVs each CAV leads).
    pub min_n_star: Option<usize>,
    pub thresholds: Thresholds,
}

/// A design ready to run: the screen and one variant per candidate and disturbance.
pub struct DesignPlan {
    pub input: DesignInput,
    pub screen: Screen,
    /// `variants[c][d]`.
    pub variants: Vec<Vec<Variant>>,
    pub v_star_mps: f64,
}

impl DesignPlan {
    /// Screens the grid and builds every variant (nothing runs yet).
    pub fn new(input: DesignInput) -> Result<DesignPlan, DesignError> {
        let shares: Vec<Option<f64>> = if input.penetration.is_empty() {
            vec![None]
        } else {
            for &p in &input.penetration {
                if !(0.0..=1.0).contains(&p) {
                    return Err(DesignError::Usage(format!(
                        "--penetration: {p} is not a share in [0, 1]"
                    )));
                }
            }
            input.penetration.iter().map(|&p| Some(p)).collect()
        };
        let base = Prepared::new(
            input.loaded.clone(),
            &stopgo_scenario::Overrides {
                seed: Some(input.seeds.start()),
                ..Default::default()
            },
        )?;
        if base.population.ring_length_m.is_some() {
            return Err(DesignError::Usage(format!(
                "{}: design disturbs the leader of an open road; this scenario is a ring",
                input.loaded.file
            )));
        }
        let screen = screen(&base, &input.grid, &shares, input.min_n_star)?;
        let doc: Value = serde_json::from_str(&input.loaded.text)
            .map_err(|e| DesignError::Scenario(format!("{}: {e}", input.loaded.file)))?;
        let v_star_mps = base.population.v_star_mps;
        let omega_bar = screen.search.omega_bar_rad_s;
        let variants = screen
            .candidates
            .iter()
            .map(|c| {
                input
                    .battery
                    .disturbances
                    .iter()
                    .map(|d| Variant::new(&input.loaded, &doc, c, d, v_star_mps, omega_bar))
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<Vec<_>, _>>()?;
        // Each variant with the first seed: what a user can get wrong shows before any run.
        for row in &variants {
            for v in row {
                v.prepare(input.seeds.start())?;
            }
        }
        Ok(DesignPlan {
            input,
            screen,
            variants,
            v_star_mps,
        })
    }

    /// Runs of the whole design.
    pub fn run_count(&self) -> usize {
        self.screen.candidates.len()
            * self.input.battery.disturbances.len()
            * self.input.seeds.len()
    }

    /// (candidate, disturbance, seed) of run `k`.
    pub fn locate(&self, k: usize) -> (usize, usize, u64) {
        let s = self.input.seeds.len();
        let d = self.input.battery.disturbances.len();
        (k / (d * s), (k / s) % d, self.input.seeds.seed(k % s))
    }

    /// Disturbance names, in battery order.
    pub fn names(&self) -> Vec<String> {
        self.input
            .battery
            .disturbances
            .iter()
            .map(|d| d.name.clone())
            .collect()
    }

    /// The identifying start of run `k`'s row.
    pub fn row_prefix(&self, k: usize) -> String {
        let (c, d, seed) = self.locate(k);
        row_prefix(
            k,
            &self.screen.candidates[c],
            &self.input.battery.disturbances[d].name,
            seed,
        )
    }

    /// Run `k`'s row as a CSV line.
    pub fn line(&self, row: &RunRow) -> String {
        row.to_line(
            &self.screen.candidates[row.candidate],
            &self.input.battery.disturbances[row.disturbance].name,
        )
    }

    /// Runs run `k`: `Ok(None)` when `cancel` stopped it.
    pub fn run_one(&self, k: usize, cancel: &AtomicBool) -> Result<Option<RunRow>, DesignError> {
        let (c, d, seed) = self.locate(k);
        let variant = &self.variants[c][d];
        let fail = |source| DesignError::Run {
            candidate: c,
            disturbance: self.input.battery.disturbances[d].name.clone(),
            seed,
            source: Box::new(source),
        };
        let p = variant.prepare(seed)?;
        let mut summary = p
            .summary_observer()
            .map_err(|e| fail(stopgo_scenario::SummaryRunError::Metrics(e)))?;
        let mut late = LateAmplificationObserver::new(variant.window_start_s);
        let mut sim = p
            .simulation()
            .map_err(|e| fail(stopgo_scenario::SummaryRunError::Setup(e)))?;
        let end = {
            let mut observers: [&mut dyn Observer; 2] = [&mut summary, &mut late];
            sim.run(&mut observers, cancel)
                .map_err(|e| fail(stopgo_scenario::SummaryRunError::Run(e)))?
        };
        match &end.reason {
            EndReason::Interrupted => return Ok(None),
            EndReason::OutputFailed { message } => {
                return Err(fail(stopgo_scenario::SummaryRunError::OutputFailed(
                    message.clone(),
                )))
            }
            _ => {}
        }
        let s = summary
            .into_summary()
            .ok_or_else(|| fail(stopgo_scenario::SummaryRunError::NoSummary))?;
        let max_drac = s
            .vehicles
            .iter()
            .filter_map(|v| v.drac_max_mps2)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
        Ok(Some(RunRow {
            run: k,
            candidate: c,
            disturbance: d,
            seed,
            collided: s.collided,
            min_gap_m: s.min_gap_m,
            max_drac_mps2: max_drac,
            tet_s: s.tet_s,
            late_amplification: late.acc.amplification(variant.size_mps),
            end: end.reason.as_str().to_string(),
            t_end_s: s.t_end_s,
            vehicle_steps: end.steps * s.vehicles.len() as u64,
        }))
    }

    /// Runs `runs` (indices, in order) on `threads` workers (None: one per core), handing
    /// each row to `take` in that order. Returns how many were taken; fewer than asked when
    /// `cancel` was set.
    pub fn run(
        &self,
        runs: &[usize],
        threads: Option<usize>,
        cancel: &AtomicBool,
        take: &mut dyn FnMut(RunRow) -> Result<(), DesignError>,
    ) -> Result<usize, DesignError> {
        let (pool, _) = stopgo_parallel::thread_pool(threads, "stopgo-design").map_err(|e| {
            DesignError::Threads {
                threads: stopgo_parallel::thread_pool::threads_or_cores(threads),
                message: e.to_string(),
            }
        })?;
        let work = |j: usize| self.run_one(runs[j], cancel);
        let mut put = |_j: usize, row: RunRow| take(row);
        run_in_order(&pool, runs.len(), cancel, &work, &mut put)
    }

    /// The design's result from the rows of every run (any order).
    pub fn result(&self, rows: &[RunRow]) -> Result<DesignResult, DesignError> {
        let total = self.run_count();
        let mut seen = vec![false; total];
        for r in rows {
            if r.run >= total || seen[r.run] {
                return Err(DesignError::Rows {
                    file: "design rows".into(),
                    message: format!("run {} is out of place or twice", r.run),
                });
            }
            seen[r.run] = true;
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(DesignError::Rows {
                file: "design rows".into(),
                message: format!("run {missing} is missing"),
            });
        }
        let mut by_cell: Vec<Vec<Vec<&RunRow>>> =
            vec![
                vec![Vec::new(); self.input.battery.disturbances.len()];
                self.screen.candidates.len()
            ];
        let mut sorted: Vec<&RunRow> = rows.iter().collect();
        sorted.sort_by_key(|r| r.run);
        for r in sorted {
            by_cell[r.candidate][r.disturbance].push(r);
        }
        let names = self.names();
        let candidates: Vec<CandidateResult> = self
            .screen
            .candidates
            .iter()
            .zip(&by_cell)
            .map(|(c, cells)| {
                let battery: Vec<Cell> = cells
                    .iter()
                    .zip(&names)
                    .map(|(rows, name)| Cell::of(name, rows, &self.input.thresholds))
                    .collect();
                CandidateResult {
                    safe: battery.iter().all(|b| b.safe),
                    candidate: c.clone(),
                    battery,
                }
            })
            .collect();
        let vehicle_steps = rows.iter().map(|r| r.vehicle_steps).sum();
        let answer = answer(&candidates, &self.input.grid, &self.input.penetration);
        let robust_of = answer
            .safe_best
            .as_ref()
            .or(answer.frequency_best.as_ref())
            .map(|p| p.candidate);
        let n_star_robust = match robust_of {
            Some(c) => self.n_star_robust(&self.screen.candidates[c])?,
            None => None,
        };
        Ok(DesignResult {
            scenario: self.input.loaded.scenario.name.clone(),
            seeds: [
                self.input.seeds.start(),
                self.input.seeds.start() + self.input.seeds.len() as u64,
            ],
            thresholds: self.input.thresholds,
            battery: self.input.battery.clone(),
            screened: self.screen.screened,
            chain_hdvs: self.screen.chain_hdvs,
            omega_bar_rad_s: self.screen.search.omega_bar_rad_s,
            runs: total,
            vehicle_steps,
            candidates,
            answer,
            n_star_robust_candidate: robust_of,
            n_star_robust,
        })
    }

    /// The n* of `c`'s gains for each seed's population (the chain of the first CAV), and
    /// the n that holds for ≥ 95 % of them.
    pub fn n_star_robust(&self, c: &Candidate) -> Result<Option<NStarRobust>, DesignError> {
        let loaded = &self.input.loaded;
        let omegas = stopgo_analysis::scenario_omegas(loaded)?;
        let mut n_stars = Vec::with_capacity(self.input.seeds.len());
        for seed in self.input.seeds.seeds() {
            let p = Prepared::new(
                loaded.clone(),
                &stopgo_scenario::Overrides {
                    seed: Some(seed),
                    ..Default::default()
                },
            )?;
            let vehicles = linearise_population(loaded, &p.population)?;
            let chain = gain_search_chain(loaded, &vehicles)?;
            let hdvs: Vec<LinearGains> = chain.hdvs.iter().map(|v| v.gains).collect();
            let r = gain_search(
                &GainSearchInput {
                    hdvs: &hdvs,
                    cav: chain.cav.gains,
                    eta: loaded.scenario.analysis.eta,
                    omega_rad_s: &omegas,
                    k1: &[c.k1],
                    k2: &[c.k2],
                    k3: &[c.k3],
                },
                None,
            )
            .map_err(|e| DesignError::Usage(format!("{}: seed {seed}: {e}", loaded.file)))?;
            n_stars.push(r.best.map(|b| b.n_star));
        }
        Ok(n_star_robust(&n_stars))
    }
}

/// One candidate with its battery.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateResult {
    #[serde(flatten)]
    pub candidate: Candidate,
    pub battery: Vec<Cell>,
    pub safe: bool,
}

/// The whole design (the `--json` document).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignResult {
    pub scenario: String,
    /// `[A, B)`.
    pub seeds: [u64; 2],
    pub thresholds: Thresholds,
    pub battery: Battery,
    /// Triples × shares the frequency domain screened.
    pub screened: usize,
    /// HDVs behind the first CAV (the chain n* is counted on).
    pub chain_hdvs: usize,
    pub omega_bar_rad_s: f64,
    pub runs: usize,
    pub vehicle_steps: u64,
    pub candidates: Vec<CandidateResult>,
    #[serde(flatten)]
    pub answer: Answer,
    /// The candidate the robust n* is of: the safe best, else the frequency-domain best.
    pub n_star_robust_candidate: Option<usize>,
    /// The n its gains keep string stable for ≥ 95 % of the seeds' populations.
    pub n_star_robust: Option<NStarRobust>,
}
