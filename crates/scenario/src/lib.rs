//! stopgo-scenario: the scenario file — its types, one file per part (`format/`: vehicles,
//! leader, events, road, run settings), how a file is loaded (strict JSON, serde with the path
//! of every error, each vehicle group's model or controller read once into its typed form:
//! [`format::load`], [`format::law`]), the checks serde cannot make ([`format::checks`]) and
//! what a refusal says ([`format::messages`]); the population it describes, sampled and placed
//! ([`population`]), and every check of what a user can get wrong, done before anything runs
//! ([`prepare`], [`memory`]). A [`Prepared`] scenario hands the simulation core
//! (`stopgo-sim`) a ready [`stopgo_sim::Simulation`]; [`Prepared::run_summary`]
//! ([`summary_run`]) runs it with the summary as its one output, as sweeps and seed
//! ensembles do.
//!
//! # Example: load a scenario, run it, read its summary
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
//!
//! let text = r#"{"format": 1, "name": "two", "equilibrium_speed_mps": 20.0,
//!   "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.3}]},
//!   "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm",
//!       "alpha_per_s": 0.04, "beta_per_s": 0.185, "tau_s": 1.0}}],
//!   "time": {"dt_s": 0.1, "duration_s": 100.0}}"#;
//! let loaded = LoadedScenario::from_text(text, "two.json", std::path::Path::new("."))?;
//! let prepared = Prepared::new(loaded, &Overrides::default())?;
//! let mut summary = prepared.summary_observer()?;
//! let end = prepared.simulation()?.run(&mut [&mut summary], &AtomicBool::new(false))?;
//! assert_eq!(end.steps, 1000);
//! let s = summary.into_summary().unwrap();
//! assert!(!s.collided);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod format;
pub mod imperfections;
pub mod list_for_object;
pub mod memory;
pub mod population;
pub mod prepare;
pub mod step_warnings;
pub mod summary_run;

pub use format::{LoadedScenario, ScenarioError};
pub use population::build_population;
pub use prepare::{Overrides, Prepared};
pub use step_warnings::{step_warnings, StepWarning};
pub use summary_run::{SummarisedRun, SummaryRunError};
