//! How the speed amplitude of each vehicle is measured.

use crate::dft_window::DftWindow;
use crate::error::{finite, non_negative, positive, MetricsError};
use crate::string_stability::DEFAULT_STABILITY_TOLERANCE;

/// The two measures of docs/format.md §5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AmplitudeMethod {
    /// Sine forcing: the amplitude of the speed at ω, from the samples in the window.
    Dft(DftWindow),
    /// Anything else: half the peak-to-peak speed over the samples at `t ≥ start_s` (the
    /// disturbance's start), `start_s − Δt/2` on the grid.
    PeakToPeak {
        /// When the disturbance starts.
        start_s: f64,
    },
}

/// Settings of an [`AmplitudeAccumulator`](crate::AmplitudeAccumulator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmplitudeConfig {
    /// The measure.
    pub method: AmplitudeMethod,
    /// Δt between the samples the accumulator is given (uniform).
    pub sample_interval_s: f64,
    /// The vehicle whose amplitude the others are divided by: 0 (the leader) by default.
    pub reference_vehicle: usize,
    /// Slack of the string-stability verdict
    /// ([`StringStability`](crate::StringStability)).
    pub stability_tolerance: f64,
}

impl AmplitudeConfig {
    /// DFT at the window's ω, reference vehicle 0, default tolerance.
    pub fn dft(window: DftWindow, sample_interval_s: f64) -> Self {
        Self {
            method: AmplitudeMethod::Dft(window),
            sample_interval_s,
            reference_vehicle: 0,
            stability_tolerance: DEFAULT_STABILITY_TOLERANCE,
        }
    }

    /// Half peak-to-peak from `start_s`, reference vehicle 0, default tolerance.
    pub fn peak_to_peak(start_s: f64, sample_interval_s: f64) -> Self {
        Self {
            method: AmplitudeMethod::PeakToPeak { start_s },
            sample_interval_s,
            reference_vehicle: 0,
            stability_tolerance: DEFAULT_STABILITY_TOLERANCE,
        }
    }

    /// Another reference vehicle (e.g. the one a disturbance acts on).
    pub fn with_reference_vehicle(mut self, vehicle: usize) -> Self {
        self.reference_vehicle = vehicle;
        self
    }

    /// Another tolerance for the verdict.
    pub fn with_stability_tolerance(mut self, tolerance: f64) -> Self {
        self.stability_tolerance = tolerance;
        self
    }

    /// Checks the fields for `n_vehicles` vehicles.
    pub fn validate(&self, n_vehicles: usize) -> Result<(), MetricsError> {
        let dt = positive("sample_interval_s", self.sample_interval_s)?;
        non_negative("stability_tolerance", self.stability_tolerance)?;
        if n_vehicles > 0 && self.reference_vehicle >= n_vehicles {
            return Err(MetricsError::ReferenceVehicle {
                reference: self.reference_vehicle,
                n_vehicles,
            });
        }
        match self.method {
            AmplitudeMethod::Dft(w) => {
                // Re-check: the fields are public.
                DftWindow::new(w.omega_rad_s, w.start_s, w.end_s)?;
                if w.omega_rad_s * dt >= std::f64::consts::PI {
                    return Err(MetricsError::Nyquist {
                        omega_rad_s: w.omega_rad_s,
                        sample_interval_s: dt,
                    });
                }
            }
            AmplitudeMethod::PeakToPeak { start_s } => {
                finite("start_s", start_s)?;
            }
        }
        Ok(())
    }
}
