//! stopgo-sinks: observers that write a run somewhere — the trajectory CSV ([`csv`]) and the
//! MCAP log ([`mcap`], docs/format.md §5), also served live to Foxglove ([`live`], paced by
//! [`pace`]) — and the reader behind `stopgo inspect` ([`inspect`]). They
//! sit outside the simulation core and see it only through
//! [`Observer`](stopgo_sim::observer::Observer).
//!
//! # Example: a run's trajectory as CSV, in memory
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
//! use stopgo_sinks::csv::CsvSink;
//!
//! let text = r#"{"format": 1, "name": "two", "equilibrium_speed_mps": 20.0,
//!   "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm",
//!       "alpha_per_s": 0.5, "beta_per_s": 0.2, "tau_s": 0.3}}],
//!   "time": {"dt_s": 0.1, "duration_s": 1.0}}"#;
//! let loaded = LoadedScenario::from_text(text, "two.json", std::path::Path::new("."))?;
//! let prepared = Prepared::new(loaded, &Overrides::default())?;
//! let mut csv = CsvSink::new(Vec::new());
//! prepared.simulation()?.run(&mut [&mut csv], &AtomicBool::new(false))?;
//! let text = String::from_utf8(csv.into_inner()?)?;
//! assert!(text.starts_with("t,vehicle,kind,x,v,a,spacing,gap\n"));
//! assert_eq!(text.lines().count(), 1 + 11 * 3); // header, 11 recorded steps of 3 vehicles
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod csv;
pub mod inspect;
pub mod live;
pub mod mcap;
pub mod pace;
