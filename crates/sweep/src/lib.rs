//! stopgo-sweep: sweeps (docs/format.md §4 `stopgo sweep`): many runs of one base scenario with
//! some of its values changed, in parallel, one CSV row each.
//!
//! - [`SweepFile`] (`sweep_file.rs`): the sweep file — a base scenario and [`Axis`]es, each an
//!   RFC 6901 pointer ([`json_pointer`]) over `values`, a `range` or a `linspace`, or a
//!   [`penetration`] axis that turns a share of the HDVs into CAVs; combined as a product
//!   (last axis fastest) or zipped ([`RunList`]);
//! - [`SweepFile::check_run`] (`run_setup.rs`): each run's scenario, refused before any run
//!   starts when an axis value does not fit (bad input, exit status 2, nothing written);
//! - [`execute`] (`execution.rs`): runs on a rayon pool, rows written in run order, so the
//!   output is byte-identical for any thread count and always a prefix of the run list;
//! - [`csv_row`]: the CSV columns; [`Shard`]: `--shard K/N`; [`output_file`]: the
//!   `FILE.csv.partial` that `--resume` continues; [`merge`]: shards joined back;
//! - [`run_sweep`] (`run_sweep.rs`): all of it, as `stopgo sweep` does it.
//!
//! ```
//! use std::path::Path;
//! use std::sync::atomic::AtomicBool;
//! use stopgo_sweep::{run_sweep, Destination, SweepFile, SweepOptions};
//!
//! // Two delays × two seeds of a short platoon behind a braking leader: 4 runs.
//! let text = r#"{"format": 1,
//!   "scenario": {"format": 1, "name": "doc", "equilibrium_speed_mps": 20.0,
//!     "leader": {"perturbation": [{"type": "brake", "decel_mps2": 2, "start_s": 1, "duration_s": 1}]},
//!     "vehicles": [{"type": "hdv", "count": 3, "model": {"type": "fvdm", "alpha_per_s": 0.5,
//!       "beta_per_s": {"normal": {"mean": 0.2, "sd": 0.02}}, "tau_s": 0.5}}],
//!     "time": {"dt_s": 0.1, "duration_s": 5}},
//!   "axes": [{"pointer": "/vehicles/0/model/tau_s", "values": [0.2, 0.8]},
//!            {"pointer": "/seed", "range": [0, 2]}]}"#;
//! let sweep = SweepFile::from_text(text, "doc-sweep.json", Path::new("."))?;
//! assert_eq!(sweep.run_count(), 4);
//! let mut csv = Vec::new();
//! let report = run_sweep(&sweep, Destination::Writer(&mut csv), &SweepOptions::default(),
//!                        &AtomicBool::new(false), &mut |_, _| {})?;
//! assert_eq!(report.written, 4);
//! let csv = String::from_utf8(csv)?;
//! let lines: Vec<&str> = csv.lines().collect();
//! assert!(lines[0].starts_with("run,/vehicles/0/model/tau_s,/seed,collided,tet_s"));
//! // Last axis fastest: run 1 is the first delay with the second seed.
//! assert!(lines[2].starts_with("1,0.2,1,false,"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod axis;
pub mod csv_row;
pub mod error;
pub mod execution;
pub mod json_pointer;
pub mod merge;
pub mod output_file;
pub mod penetration;
pub mod run_list;
pub mod run_setup;
pub mod run_sweep;
pub mod shard;
pub mod sweep_file;
pub mod value_summary;

pub use axis::{Axis, AxisTarget, AxisValues};
pub use error::SweepError;
pub use execution::{execute, Job, Tally};
pub use merge::{merge_files, merge_texts};
pub use penetration::{Penetration, PenetrationError, Placement};
pub use run_list::{Combine, RunList};
pub use run_setup::{RunCheck, RunSetup};
pub use run_sweep::{
    check_all, check_sweep, run_sweep, thread_pool, Destination, SweepOptions, SweepReport,
};
pub use shard::Shard;
pub use sweep_file::SweepFile;
