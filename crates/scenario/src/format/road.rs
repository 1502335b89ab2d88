//! Where the vehicles drive and how they start: the road (`road`) and the initial state
//! (`initial`).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Road {
    /// Vehicle 0 is the leader, driven by `leader.perturbation`.
    #[default]
    Open,
    /// A circle: every vehicle follows its predecessor, vehicle 0 follows the last.
    Ring { length_m: f64 },
}

/// The initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Initial {
    /// Every vehicle at its equilibrium spacing and speed; the history before t = 0 is the
    /// equilibrium motion. On a ring, `position_noise_m` adds a seeded normal offset (sd, m).
    Equilibrium {
        #[serde(default)]
        position_noise_m: Option<f64>,
    },
}

impl Default for Initial {
    fn default() -> Self {
        Initial::Equilibrium {
            position_noise_m: None,
        }
    }
}
