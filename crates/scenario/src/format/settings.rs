//! How a run is computed and judged: the time grid and method (`time`), what a collision does
//! (`on_collision`), the safety thresholds (`safety`) and the frequency-domain settings
//! (`analysis`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::defaults::{one_u64, three, two};

pub use stopgo_sim::OnCollision;

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum MethodSpec {
    Euler,
    Heun,
    #[default]
    Rk4,
}

impl From<MethodSpec> for stopgo_dde::Method {
    fn from(m: MethodSpec) -> Self {
        match m {
            MethodSpec::Euler => stopgo_dde::Method::Euler,
            MethodSpec::Heun => stopgo_dde::Method::Heun,
            MethodSpec::Rk4 => stopgo_dde::Method::Rk4,
        }
    }
}

/// Time grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub dt_s: f64,
    pub duration_s: f64,
    #[serde(default)]
    pub method: MethodSpec,
    /// Steps between recorded frames (CSV rows, MCAP messages); the summary uses every step.
    #[serde(default = "one_u64")]
    pub record_every: u64,
}

/// Safety thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    #[serde(default = "three")]
    pub ttc_threshold_s: f64,
    #[serde(default)]
    pub spacing_min_m: Option<f64>,
    #[serde(default)]
    pub spacing_max_m: Option<f64>,
}

impl Default for SafetySpec {
    fn default() -> Self {
        SafetySpec {
            ttc_threshold_s: 3.0,
            spacing_min_m: None,
            spacing_max_m: None,
        }
    }
}

/// Most frequencies `{"geomspace": [lo, hi, n]}` may ask for (8 MB per array over the grid).
pub const MAX_GEOMSPACE_POINTS: usize = 1_000_000;

/// A frequency grid: a list, or `{"geomspace": [lo, hi, n]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum OmegaGrid {
    List(Vec<f64>),
    Geomspace { geomspace: (f64, f64, usize) },
}

impl Default for OmegaGrid {
    fn default() -> Self {
        OmegaGrid::Geomspace {
            geomspace: (0.001, 2.0, 500),
        }
    }
}

/// Frequency-domain settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// η = allowed spacing deviation / disturbance position amplitude (docs/model.md §5).
    #[serde(default = "two")]
    pub eta: f64,
    #[serde(default)]
    pub omega_rad_s: OmegaGrid,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        AnalysisSpec {
            eta: 2.0,
            omega_rad_s: OmegaGrid::default(),
        }
    }
}
