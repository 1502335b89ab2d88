//! stopgo-ensemble: one scenario over many seeds. A seed stands for one random population
//! (every sampled driver parameter); what a heterogeneous platoon does — whether it collides,
//! how far its waves grow, how many drivers a CAV keeps string stable (n*) — is a random
//! variable, and one seed is one draw of it. An ensemble runs seeds A..B−1 and reports each
//! seed's row and the distribution.
//!
//! - [`run_ensemble`] (`run_ensemble.rs`, `stopgo run --seeds A:B`): each seed's run as
//!   `stopgo run --seed S` makes it ([`Prepared::run_summary`](stopgo_scenario::Prepared::run_summary)),
//!   reduced to collided, max amplification, min gap, TET and, when the scenario has a CAV
//!   with HDVs behind it, that seed's n* (stopgo-analysis); the collision probability with its
//!   [`wilson95`] interval (`wilson.rs`) and the [`Spread`] (`spread.rs`) of each metric;
//! - [`analyze_seeds`] (`seed_analysis.rs`, `stopgo analyze --seeds A:B`): n* and ω̄ of every
//!   seed's population, their spreads and the distribution of n*;
//! - [`n_star_robust`] (`n_star_robust.rs`): the n that holds for ≥ 95 % of the seeds'
//!   populations, with the Wilson interval of that share;
//! - [`SeedRange`] (`seed_range.rs`): `A:B`, B excluded, checked.
//!
//! Seeds run in parallel on a rayon pool and come back in seed order (stopgo-parallel's
//! `run_in_order`); nothing reported depends on the thread count or the clock, so the JSON is
//! byte-identical for any number of threads.
//!
//! ```
//! use std::path::Path;
//! use std::sync::atomic::AtomicBool;
//! use stopgo_ensemble::{run_ensemble, EnsembleOptions, SeedRange};
//! use stopgo_scenario::LoadedScenario;
//!
//! // A CAV in front of three drivers with sampled sensitivities, 20 s behind a sine leader.
//! let text = r#"{"format": 1, "name": "doc", "equilibrium_speed_mps": 20.1168,
//!   "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.3}]},
//!   "vehicles": [
//!     {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
//!     {"type": "hdv", "count": 3, "model": {"type": "fvdm", "alpha_per_s": 0.04,
//!      "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}}, "tau_s": 1.0, "spacing_m": 30.125}}],
//!   "time": {"dt_s": 0.1, "duration_s": 20}}"#;
//! let loaded = LoadedScenario::from_text(text, "doc.json", Path::new("."))?;
//! let seeds: SeedRange = "1:5".parse()?;
//! let run = run_ensemble(&loaded, seeds, &EnsembleOptions::default(),
//!                        &AtomicBool::new(false), &mut |_, _| {})?;
//! let s = &run.summary;
//! assert_eq!(s.seeds, vec![1, 2, 3, 4]);
//! assert_eq!(s.runs.len(), 4);
//! assert_eq!(s.collided_runs, 0);
//! // No collision in 4 runs: the estimate is 0, the interval's upper end z²/(4 + z²).
//! assert_eq!(s.collision_probability.wilson95[0], 0.0);
//! assert!((s.collision_probability.wilson95[1] - 0.4899).abs() < 1e-4);
//! // A CAV with HDVs behind it: every row has n*, and the spread says how it varies.
//! assert!(s.runs.iter().all(|r| r.n_star.is_some()));
//! assert_eq!(s.spread.n_star.flatten().map(|n| n.n), Some(4));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod error;
pub mod n_star_robust;
pub mod run_ensemble;
pub mod seed_analysis;
pub mod seed_range;
pub mod spread;
pub mod wilson;

pub use error::EnsembleError;
pub use n_star_robust::{n_star_robust, NStarRobust, ROBUST_SHARE};
pub use run_ensemble::{
    has_cav_chain, run_ensemble, CollisionProbability, EnsembleOptions, EnsembleRun,
    EnsembleSpread, EnsembleSummary, SeedRun,
};
pub use seed_analysis::{
    analyze_seeds, NStarCount, PredictionSpread, SeedAnalysis, SeedPrediction,
};
pub use seed_range::{SeedRange, SeedRangeError, MAX_SEEDS};
pub use spread::Spread;
pub use wilson::{wilson95, wilson_interval, Z95};
