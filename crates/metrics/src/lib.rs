//! stopgo-metrics: safety and wave metrics of a platoon, from numbers alone.
//!
//! It knows nothing of models, integrators or scenarios: it takes, step by step, each
//! vehicle's speed, spacing and gap (MODEL.md §6, SPEC §2), and gives
//!
//! - per follower and for the platoon: time to collision (undefined is `None`, never a magic
//!   number), TET and TIT for a threshold TTC* (Minderhoud & Bovy 2001), DRAC, minimum gap and
//!   TTC, time outside the spacing bounds Δx⁻ ≤ h ≤ Δx⁺ (paper eq. 35), collisions (gap ≤ 0):
//!   [`SafetyAccumulator`];
//! - each vehicle's speed amplitude at the forcing frequency (DFT bin over whole periods) or
//!   half its peak-to-peak speed, its amplification over the leader's, and a string-stability
//!   verdict: [`AmplitudeAccumulator`], [`StringStability`]; on a ring, relative to the
//!   disturbance's own dip ([`ring_reference_mps`]);
//! - the same for any trajectory CSV (SPEC §5), simulated or measured:
//!   [`TrajectoryReader`], [`trajectory_metrics`] (behind `stopgo metrics`).
//!
//! The accumulators stream: O(vehicles) memory, a few nanoseconds per vehicle per sample, no
//! allocation after construction, so the runner can feed them every recorded step. From
//! [`PARALLEL_VEHICLES`] on they split each sample between rayon's threads, with the same
//! result (each vehicle's metrics depend on its own values alone).
//!
//! ```
//! use stopgo_metrics::{
//!     AmplitudeAccumulator, AmplitudeConfig, DftWindow, Sample, SafetyAccumulator, SafetyConfig,
//! };
//!
//! // A leader with a sine on its speed and one follower that copies it with twice the swing,
//! // sampled every 0.5 s for 40 s; ω = π/10 rad/s, 40 samples per period.
//! let (dt, omega) = (0.5, std::f64::consts::PI / 10.0);
//! let mut safety = SafetyAccumulator::new(SafetyConfig::new(3.0, dt)?, 2)?;
//! let window = DftWindow::last_periods(omega, 40.0, 2)?;
//! let mut waves = AmplitudeAccumulator::new(AmplitudeConfig::dft(window, dt), 2)?;
//! for k in 0..=80 {
//!     let t = k as f64 * dt;
//!     let speed = [20.0 + 0.1 * (omega * t).sin(), 20.0 + 0.2 * (omega * t).sin()];
//!     // Open road: the leader has no predecessor (NaN); the follower keeps 25 m of gap.
//!     let (spacing_m, gap_m) = ([f64::NAN, 30.0], [f64::NAN, 25.0]);
//!     let sample = Sample { speed_mps: &speed, spacing_m: &spacing_m, gap_m: &gap_m };
//!     safety.observe(t, &sample)?;
//!     waves.observe(t, &speed)?;
//! }
//! let safety = safety.finish();
//! // Closing at most 0.1 m/s on 25 m: TTC ≥ 250 s, never below TTC* = 3 s.
//! assert_eq!(safety.tet_s, 0.0);
//! assert!(safety.min_ttc_s.unwrap() >= 250.0);
//! let waves = waves.finish();
//! let amplification = waves.vehicles[1].amplification.unwrap();
//! assert!((amplification - 2.0).abs() < 1e-12);
//! assert_eq!(waves.string_stability.string_stable, Some(false));
//! # Ok::<(), stopgo_metrics::MetricsError>(())
//! ```

mod amplitude_accumulator;
mod amplitude_config;
mod amplitude_report;
mod column_map;
mod dft_window;
mod drac;
mod error;
mod fcd_reader;
mod parallel;
mod phasor;
mod ring_amplification;
mod safety_accumulator;
mod safety_config;
mod safety_report;
mod sample;
mod step_source;
mod string_stability;
mod trajectory_error;
mod trajectory_format;
mod trajectory_metrics;
mod trajectory_reader;
mod ttc;
mod vehicle_lengths;

pub use amplitude_accumulator::AmplitudeAccumulator;
pub use amplitude_config::{AmplitudeConfig, AmplitudeMethod};
pub use amplitude_report::{AmplitudeKind, AmplitudeReport, VehicleAmplitude};
pub use column_map::{ColumnMap, ROLE_NAMES};
pub use dft_window::DftWindow;
pub use drac::drac_mps2;
pub use error::MetricsError;
pub use fcd_reader::{FcdOptions, FcdReader};
pub use parallel::PARALLEL_VEHICLES;
pub use ring_amplification::ring_reference_mps;
pub use safety_accumulator::SafetyAccumulator;
pub use safety_config::{check_spacing_bounds, SafetyConfig};
pub use safety_report::{Collision, SafetyReport, SafetyTotals, VehicleSafety};
pub use sample::Sample;
pub use string_stability::{StringStability, DEFAULT_STABILITY_TOLERANCE};
pub use trajectory_error::TrajectoryError;
pub use trajectory_format::TrajectoryFormat;
pub use trajectory_metrics::{
    trajectory_metrics, trajectory_metrics_file, AmplitudeSpec, MetricsSummary, TrajectoryMetrics,
    TrajectoryMetricsConfig, VehicleSummary,
};
pub use trajectory_reader::{
    check_delimiter, clean_cell, last_time_s, last_time_s_delimited, CsvOptions, LaneVehicles,
    TrajectoryReader, TrajectoryStep, DEFAULT_DELIMITER, DEFAULT_LENGTH_M, SAMPLING_TOLERANCE,
};
pub use ttc::time_to_collision_s;
pub use vehicle_lengths::{VehicleLengths, SUMO_DEFAULT_LENGTH_M};
