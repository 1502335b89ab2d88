//! The lane's events (`events`): vehicles that enter (a cut-in, with the vehicle that enters)
//! or leave (a cut-out) during the run.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::vehicles::EventVehicle;

/// A vehicle entering or leaving the lane during the run (docs/format.md §7 `events`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum EventSpec {
    /// A vehicle enters the lane in front of vehicle `ahead_of` (an id) at bumper-to-bumper
    /// gap `gap_m` to it and speed `speed_mps`, having driven at that speed before; it takes
    /// the next free id (the vehicle count, then one more per earlier cut-in).
    CutIn {
        t_s: f64,
        ahead_of: usize,
        gap_m: f64,
        speed_mps: f64,
        /// The entering vehicle: a group of `vehicles` without `count`.
        vehicle: Box<EventVehicle>,
    },
    /// Vehicle `vehicle` (an id, not the leader) leaves the lane.
    CutOut { t_s: f64, vehicle: usize },
}

impl EventSpec {
    pub fn t_s(&self) -> f64 {
        match self {
            EventSpec::CutIn { t_s, .. } | EventSpec::CutOut { t_s, .. } => *t_s,
        }
    }
}
