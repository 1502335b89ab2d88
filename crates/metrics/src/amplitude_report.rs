//! What the amplitude accumulator found.

use serde::{Deserialize, Serialize};

use crate::string_stability::StringStability;

/// Which measure produced the amplitudes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AmplitudeKind {
    /// DFT bin at the forcing frequency (least-squares sinusoid, see
    /// [`AmplitudeAccumulator`](crate::AmplitudeAccumulator)).
    Dft,
    /// Half the peak-to-peak speed.
    PeakToPeak,
}

/// Speed amplitudes, amplifications and the string-stability verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AmplitudeReport {
    /// The measure.
    pub method: AmplitudeKind,
    /// ω of the DFT; `None` for peak-to-peak.
    pub omega_rad_s: Option<f64>,
    /// The requested window (DFT) or the start (peak-to-peak).
    pub window_start_s: f64,
    /// The requested window end (DFT); `None` for peak-to-peak (to the end of the run).
    pub window_end_s: Option<f64>,
    /// Samples that fell in the window.
    pub samples: u64,
    /// Time of the first and the last of them.
    pub first_sample_s: Option<f64>,
    /// See `first_sample_s`.
    pub last_sample_s: Option<f64>,
    /// The vehicle amplifications are relative to.
    pub reference_vehicle: usize,
    /// One per vehicle, index order.
    pub vehicles: Vec<VehicleAmplitude>,
    /// Does the amplification grow along the platoon?
    pub string_stability: StringStability,
}

/// One vehicle's speed amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleAmplitude {
    /// Vehicle index.
    pub vehicle: usize,
    /// Amplitude of the speed, m/s; `None` when the window held too few samples.
    pub speed_amplitude_mps: Option<f64>,
    /// DFT only: `φ` in `v − mean ≈ A sin(ωt + φ)`, rad, in (−π, π]; `None` otherwise.
    pub phase_rad: Option<f64>,
    /// `speed_amplitude_mps` over the reference vehicle's; `None` when either is unknown or
    /// the reference's is 0.
    pub amplification: Option<f64>,
}
