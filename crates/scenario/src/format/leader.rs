//! What drives the vehicles from outside: the open road's leader (`leader`, its speed and its
//! perturbations) and the acceleration overrides of any vehicle (`disturbances`).

use std::path::PathBuf;

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::defaults::{five, one};

/// One change of the open-road leader's speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PerturbationSpec {
    /// `A sin(ω (t − start))` while `start ≤ t < end` (end null: forever).
    Sine {
        amplitude_mps: f64,
        omega_rad_s: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default)]
        end_s: Option<f64>,
    },
    /// Brake at `decel_mps2` for `duration_s`, then recover at `recover_mps2` (default 1).
    Brake {
        decel_mps2: f64,
        start_s: f64,
        duration_s: f64,
        #[serde(default = "one")]
        recover_mps2: f64,
    },
    /// A jump of the speed by `delta_mps` at `start_s`.
    Step {
        delta_mps: f64,
        #[serde(default)]
        start_s: f64,
    },
    /// A measured speed trace: CSV with columns `t,v` (absolute speed, m/s), path relative to
    /// the scenario file; it replaces v* as the base speed, other perturbations add to it.
    Trace { csv: PathBuf },
}

/// The open-road leader.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaderSpec {
    #[serde(default = "five")]
    pub length_m: f64,
    #[serde(default)]
    pub perturbation: Vec<PerturbationSpec>,
}

impl Default for LeaderSpec {
    fn default() -> Self {
        LeaderSpec {
            length_m: 5.0,
            perturbation: Vec::new(),
        }
    }
}

/// Overrides one vehicle's acceleration for a while (any road).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub vehicle: usize,
    pub accel_mps2: f64,
    pub start_s: f64,
    pub duration_s: f64,
}
