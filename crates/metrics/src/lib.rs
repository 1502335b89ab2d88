//! stopgo-metrics: safety and wave metrics of a platoon, from numbers alone.
//!
//! It knows nothing of models, integrators or scenarios: it takes, step by step, each
//! vehicle's speed, spacing and gap (docs/model.md §6, docs/format.md §2), and gives
//!
//! - per follower and for the platoon: time to collision (undefined is `None`, never a magic
//!   number), TET and TIT for a threshold TTC* (Minderhoud & Bovy 2001), DRAC, minimum gap and
//!   TTC, time outside the spacing bounds Δx⁻ ≤ h ≤ Δx⁺ (paper eq. 35), collisions (gap ≤ 0):
//!   [`SafetyAccumulator`];
//! - each vehicle's speed amplitude at the forcing frequency (DFT bin over whole periods) or
//!   half its peak-to-peak speed, its amplification over the leader's, and a string-stability
//!   verdict: [`AmplitudeAccumulator`], [`StringStability`]; on a ring, relative to the
//!   disturbance's own dip ([`ring_reference_mps`]);
//! - each vehicle's speed range over a stretch of the run, a live gauge of the waves:
//!   [`SpeedRanges`];
//! - all of them fed as one: [`MetricSet`], what the run summary, the MCAP log's running
//!   metrics and `stopgo metrics` build, so that a new metric is added in one place.
//!
//! It knows no file format: stopgo-trajectory reads trajectory files into these samples.
//!
//! The accumulators stream: O(vehicles) memory, a few nanoseconds per vehicle per sample, no
//! allocation after construction, so the runner can feed them every recorded step. From
//! [`PARALLEL_VEHICLES`] on they split each sample between rayon's threads, with the same
//! result (each vehicle's metrics depend on its own values alone).
//!
//! ```
//! use stopgo_metrics::{AmplitudeConfig, DftWindow, MetricSet, MetricSetConfig, Sample, SafetyConfig};
//!
//! // A leader with a sine on its speed and one follower that copies it with twice the swing,
//! // sampled every 0.5 s for 40 s; ω = π/10 rad/s, 40 samples per period.
//! let (dt, omega) = (0.5, std::f64::consts::PI / 10.0);
//! let window = DftWindow::last_periods(omega, 40.0, 2)?;
//! let config = MetricSetConfig::safety(SafetyConfig::new(3.0, dt)?)
//!     .with_amplitude(AmplitudeConfig::dft(window, dt));
//! let mut metrics = MetricSet::new(config, 2)?;
//! for k in 0..=80 {
//!     let t = k as f64 * dt;
//!     let speed = [20.0 + 0.1 * (omega * t).sin(), 20.0 + 0.2 * (omega * t).sin()];
//!     // Open road: the leader has no predecessor (NaN); the follower keeps 25 m of gap.
//!     let (spacing_m, gap_m) = ([f64::NAN, 30.0], [f64::NAN, 25.0]);
//!     let sample = Sample { speed_mps: &speed, spacing_m: &spacing_m, gap_m: &gap_m };
//!     // No predecessor list: vehicle i follows i − 1.
//!     metrics.observe(t, &sample, &[])?;
//! }
//! let report = metrics.finish();
//! // Closing at most 0.1 m/s on 25 m: TTC ≥ 250 s, never below TTC* = 3 s.
//! assert_eq!(report.safety.tet_s, 0.0);
//! assert!(report.safety.min_ttc_s.unwrap() >= 250.0);
//! let waves = report.amplitude.unwrap();
//! let amplification = waves.vehicles[1].amplification.unwrap();
//! assert!((amplification - 2.0).abs() < 1e-12);
//! assert_eq!(waves.string_stability.string_stable, Some(false));
//! # Ok::<(), stopgo_metrics::MetricsError>(())
//! ```

mod amplitude_accumulator;
mod amplitude_config;
mod amplitude_report;
mod dft_window;
mod drac;
mod error;
mod metric_set;
mod parallel;
mod phasor;
mod ring_amplification;
mod safety_accumulator;
mod safety_config;
mod safety_report;
mod sample;
mod speed_range;
mod string_stability;
mod ttc;

pub use amplitude_accumulator::AmplitudeAccumulator;
pub use amplitude_config::{AmplitudeConfig, AmplitudeMethod};
pub use amplitude_report::{AmplitudeKind, AmplitudeReport, VehicleAmplitude};
pub use dft_window::DftWindow;
pub use drac::drac_mps2;
pub use error::MetricsError;
pub use metric_set::{MetricReport, MetricSet, MetricSetConfig, Road, VehicleMetrics};
pub use parallel::PARALLEL_VEHICLES;
pub use ring_amplification::ring_reference_mps;
pub use safety_accumulator::SafetyAccumulator;
pub use safety_config::{check_spacing_bounds, SafetyConfig};
pub use safety_report::{Collision, SafetyReport, SafetyTotals, VehicleSafety};
pub use sample::Sample;
pub use speed_range::SpeedRanges;
pub use string_stability::{StringStability, DEFAULT_STABILITY_TOLERANCE};
pub use ttc::time_to_collision_s;
