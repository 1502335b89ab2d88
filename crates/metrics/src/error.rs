//! Errors of the accumulators: a bad configuration, or a sample that does not fit.

/// Why an accumulator could not be built or could not take a sample.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// A quantity that must be a finite number > 0.
    #[error("{name} must be a finite number > 0, got {value}")]
    NotPositive { name: &'static str, value: f64 },
    /// A quantity that must be a finite number ≥ 0.
    #[error("{name} must be a finite number >= 0, got {value}")]
    Negative { name: &'static str, value: f64 },
    /// A quantity that must be finite.
    #[error("{name} must be a finite number, got {value}")]
    NotFinite { name: &'static str, value: f64 },
    /// Spacing bounds with Δx⁻ > Δx⁺.
    #[error("spacing bounds need min <= max, got min {min_m} m and max {max_m} m")]
    SpacingBounds { min_m: f64, max_m: f64 },
    /// The forcing frequency is at or above the Nyquist frequency of the sampling.
    #[error(
        "sampling interval {sample_interval_s} s is too coarse for omega {omega_rad_s} rad/s \
         (need omega * dt < pi)"
    )]
    Nyquist {
        omega_rad_s: f64,
        sample_interval_s: f64,
    },
    /// A DFT window shorter than one forcing period, or one that does not fit in the data.
    #[error("DFT window [{start_s}, {end_s}) s: {reason}")]
    Window {
        start_s: f64,
        end_s: f64,
        reason: &'static str,
    },
    /// The vehicle amplitudes are divided by does not exist.
    #[error("reference vehicle {reference} is not among the {n_vehicles} vehicles")]
    ReferenceVehicle { reference: usize, n_vehicles: usize },
    /// A sample whose slices do not have one value per vehicle.
    #[error("sample has {got} {field} values for {expected} vehicles")]
    LengthMismatch {
        field: &'static str,
        got: usize,
        expected: usize,
    },
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, MetricsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(MetricsError::NotPositive { name, value })
    }
}

pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, MetricsError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(MetricsError::Negative { name, value })
    }
}

pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, MetricsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(MetricsError::NotFinite { name, value })
    }
}

pub(crate) fn check_len(
    field: &'static str,
    got: usize,
    expected: usize,
) -> Result<(), MetricsError> {
    if got == expected {
        Ok(())
    } else {
        Err(MetricsError::LengthMismatch {
            field,
            got,
            expected,
        })
    }
}
