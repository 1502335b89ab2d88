//! stopgo-runner: everything between a scenario file and its results — loading and checking
//! the scenario (SPEC §3), sampling the population, the simulation loop, and the observers
//! that watch it from outside (summary, trajectory CSV, MCAP log), sweeps and the
//! frequency-domain analysis of a scenario.
//!
//! The loop ([`simulation`]) knows nothing of files, MCAP, progress bars or the command line:
//! it calls [`observer::Observer`]s, and the sinks in [`sink`] implement that trait.
//! [`background::Background`] runs any observer on a thread of its own (`stopgo run` puts a
//! platoon's summary there below 2¹⁵ vehicles; above, the summary's accumulators split each
//! frame between rayon's threads inline), and the MCAP sink formats and writes on threads of
//! its own.
//!
//! # Example: simulate a scenario and read its summary
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use stopgo_runner::prepare::{Overrides, Prepared};
//! use stopgo_runner::scenario::LoadedScenario;
//! use stopgo_runner::summary::SummaryObserver;
//!
//! let text = r#"{"format": 1, "name": "two", "equilibrium_speed_mps": 20.0,
//!   "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.3}]},
//!   "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm",
//!       "alpha_per_s": 0.04, "beta_per_s": 0.185, "tau_s": 1.0}}],
//!   "time": {"dt_s": 0.1, "duration_s": 100.0}}"#;
//! let loaded = LoadedScenario::from_text(text, "two.json", std::path::Path::new("."))?;
//! let prepared = Prepared::new(loaded, &Overrides::default())?;
//! let mut summary = SummaryObserver::new(&prepared)?;
//! let end = prepared.simulation()?.run(&mut [&mut summary], &AtomicBool::new(false))?;
//! assert_eq!(end.steps, 1000);
//! let s = summary.into_summary().unwrap();
//! assert!(!s.collided);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analysis;
pub mod background;
pub mod inspect;
pub mod leader;
pub mod list_for_object;
pub mod observer;
pub mod platoon;
pub mod population;
pub mod prepare;
pub mod scenario;
pub mod simulation;
pub mod sink;
pub mod summary;
pub mod sweep;
