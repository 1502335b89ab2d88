//! What the safety accumulator is asked to measure.

use crate::error::{finite, non_negative, positive, MetricsError};

/// Settings of a [`SafetyAccumulator`](crate::SafetyAccumulator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyConfig {
    /// TTC* of Minderhoud & Bovy: a sample counts as exposed when `0 <= TTC <= TTC*`.
    pub ttc_threshold_s: f64,
    /// Time between recorded samples: the weight Δt of each sample in TET, TIT and the time
    /// outside the spacing bounds. Sampling is assumed uniform.
    pub sample_interval_s: f64,
    /// Δx⁻ of paper eq. 35: spacings below it count as violations. `None`: no lower bound.
    pub spacing_min_m: Option<f64>,
    /// Δx⁺ of paper eq. 35: spacings above it count as violations. `None`: no upper bound.
    pub spacing_max_m: Option<f64>,
}

impl SafetyConfig {
    /// TTC* and Δt, no spacing bounds.
    pub fn new(ttc_threshold_s: f64, sample_interval_s: f64) -> Result<Self, MetricsError> {
        let config = Self {
            ttc_threshold_s,
            sample_interval_s,
            spacing_min_m: None,
            spacing_max_m: None,
        };
        config.validate()?;
        Ok(config)
    }

    /// The same with spacing bounds Δx⁻ ≤ h ≤ Δx⁺ (either may be absent).
    pub fn with_spacing_bounds(
        mut self,
        spacing_min_m: Option<f64>,
        spacing_max_m: Option<f64>,
    ) -> Result<Self, MetricsError> {
        self.spacing_min_m = spacing_min_m;
        self.spacing_max_m = spacing_max_m;
        self.validate()?;
        Ok(self)
    }

    /// Checks every field (the fields are public, so the accumulator checks again).
    pub fn validate(&self) -> Result<(), MetricsError> {
        non_negative("ttc_threshold_s", self.ttc_threshold_s)?;
        positive("sample_interval_s", self.sample_interval_s)?;
        check_spacing_bounds(self.spacing_min_m, self.spacing_max_m)
    }
}

/// The rule for spacing bounds Δx⁻ ≤ h ≤ Δx⁺, wherever they are given (the scenario, the
/// MCAP log's options, [`SafetyConfig`]): each finite when present, and Δx⁻ ≤ Δx⁺.
pub fn check_spacing_bounds(
    spacing_min_m: Option<f64>,
    spacing_max_m: Option<f64>,
) -> Result<(), MetricsError> {
    if let Some(min_m) = spacing_min_m {
        finite("spacing_min_m", min_m)?;
    }
    if let Some(max_m) = spacing_max_m {
        finite("spacing_max_m", max_m)?;
    }
    if let (Some(min_m), Some(max_m)) = (spacing_min_m, spacing_max_m) {
        if min_m > max_m {
            return Err(MetricsError::SpacingBounds { min_m, max_m });
        }
    }
    Ok(())
}
