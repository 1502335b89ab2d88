//! What `stopgo metrics` is asked to measure: the amplitude measure, TTC*, bounds, and how
//! to read the file.

use crate::fcd_reader::FcdOptions;
use crate::trajectory_format::TrajectoryFormat;
use crate::trajectory_reader::CsvOptions;

/// How to measure the speed amplitudes of a file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AmplitudeSpec {
    /// The leader was forced by a sine of frequency ω: DFT over the last `periods` whole
    /// periods ending at the file's last time (that sample excluded, as in the reference
    /// data); `None`: the last quarter of the whole periods in the file
    /// ([`DftWindow::last_quarter`]).
    Sine {
        /// ω, rad/s.
        omega_rad_s: f64,
        /// Number of periods in the window.
        periods: Option<u32>,
    },
    /// Half the peak-to-peak speed from `start_s` (`None`: the first time in the file).
    PeakToPeak {
        /// Start of the measurement, s.
        start_s: Option<f64>,
    },
}

/// Settings of [`trajectory_metrics`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryMetricsConfig {
    /// TTC*, s.
    pub ttc_threshold_s: f64,
    /// Δx⁻, m.
    pub spacing_min_m: Option<f64>,
    /// Δx⁺, m.
    pub spacing_max_m: Option<f64>,
    /// The amplitude measure.
    pub amplitude: AmplitudeSpec,
    /// The file's format; `None`: from its first bytes ([`TrajectoryFormat::from_content`]).
    pub format: Option<TrajectoryFormat>,
    /// How to read a CSV: delimiter, column names, default length.
    pub csv: CsvOptions,
    /// How to find lengths in an FCD file.
    pub fcd: FcdOptions,
    /// On a ring (the file's first vehicle has a spacing: it follows the last), the amplitude
    /// amplifications are relative to, m/s: the dip the disturbance alone imposes,
    /// [`ring_reference_mps`](stopgo_metrics::ring_reference_mps), as in the run's summary. `None`: a
    /// ring's amplifications and verdict are unknown. Refused on an open road, whose
    /// reference is its leader.
    pub ring_reference_mps: Option<f64>,
}

impl Default for TrajectoryMetricsConfig {
    /// TTC* = 3 s (docs/format.md §3's default), no bounds, peak to peak over the whole file,
    /// commas.
    fn default() -> Self {
        Self {
            ttc_threshold_s: 3.0,
            spacing_min_m: None,
            spacing_max_m: None,
            amplitude: AmplitudeSpec::PeakToPeak { start_s: None },
            format: None,
            csv: CsvOptions::default(),
            fcd: FcdOptions::default(),
            ring_reference_mps: None,
        }
    }
}
