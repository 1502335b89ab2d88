//! stopgo-design: how many CAVs, with which gains, keep a platoon of these drivers *safe*, not
//! only string stable. String stability is a small-signal property; a hard brake, a stop or a
//! cut-in is not small. A design takes the gain grid of `stopgo optimize` (and CAV shares),
//! keeps the candidates the frequency domain admits ([`candidate`]), runs every one of them
//! on every disturbance of a battery ([`battery`]) over the seeds of the sampled population,
//! and reduces the runs ([`run_row`]) per candidate and disturbance ([`cell`]) to the answer
//! ([`answer`]): the safe candidate with the best frequency-domain margin, or the constraint
//! that binds.
//!
//! - [`design`]: the plan (screen, one scenario variant per candidate and disturbance,
//!   [`variant`]), the runs in parallel in run order (deterministic on any thread count,
//!   addressable by index for shards and resumed files) and the result;
//! - [`late_amplification`]: the time-domain amplification after the transient.
//!
//! ```
//! use std::path::Path;
//! use std::sync::atomic::AtomicBool;
//! use stopgo_design::{Battery, DesignInput, DesignPlan, GainGrid, Thresholds};
//! use stopgo_scenario::LoadedScenario;
//!
//! let text = r#"{"format": 1, "name": "doc", "equilibrium_speed_mps": 20.1168,
//!   "vehicles": [
//!     {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
//!     {"type": "hdv", "count": 2, "model": {"type": "fvdm", "alpha_per_s": 0.04,
//!      "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}}, "tau_s": 1.0, "spacing_m": 30.125}}],
//!   "time": {"dt_s": 0.1, "duration_s": 20}}"#;
//! let loaded = LoadedScenario::from_text(text, "doc.json", Path::new("."))?;
//! let mut battery = Battery::default_battery();
//! battery.disturbances.retain(|d| d.name == "brake");
//! let plan = DesignPlan::new(DesignInput {
//!     loaded,
//!     battery,
//!     seeds: "1:3".parse()?,
//!     grid: GainGrid { k1: vec![0.0, 0.5], k2: vec![1.0], k3: vec![0.5] },
//!     penetration: vec![],
//!     min_n_star: Some(0),
//!     thresholds: Thresholds::default(),
//! })?;
//! let runs: Vec<usize> = (0..plan.run_count()).collect();
//! let mut rows = Vec::new();
//! plan.run(&runs, Some(1), &AtomicBool::new(false), &mut |r| { rows.push(r); Ok(()) })?;
//! let result = plan.result(&rows)?;
//! assert_eq!(result.candidates.len() * 2, rows.len());
//! assert!(result.answer.frequency_best.is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod answer;
pub mod battery;
pub mod candidate;
pub mod cell;
pub mod design;
pub mod error;
pub mod late_amplification;
pub mod run_row;
pub mod variant;

pub use answer::{Answer, Binding, Pick};
pub use battery::{Battery, Disturbance, DisturbanceEvent};
pub use candidate::{Candidate, Frequency, GainGrid, Screen};
pub use cell::{Cell, Thresholds};
pub use design::{CandidateResult, DesignInput, DesignPlan, DesignResult};
pub use error::DesignError;
pub use run_row::{RunRow, HEADER};
