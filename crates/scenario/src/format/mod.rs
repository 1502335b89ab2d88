//! The scenario file, format 1, one concern per file: its types ([`Scenario`] here;
//! [`road`], [`leader`], [`vehicles`], [`events`], [`settings`]), how a file is loaded
//! ([`load`]: strict JSON ([`strict_json`]), serde with the path of every error, each group's
//! law read once ([`law`])), the checks of what serde cannot check ([`checks`]) and what a
//! refusal says ([`messages`]).

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use stopgo_model::OptimalVelocity;

use crate::list_for_object;

pub mod checks;
pub mod events;
pub mod law;
pub mod leader;
pub mod load;
pub mod messages;
pub mod road;
pub mod settings;
pub mod strict_json;
pub mod vehicles;

pub use events::EventSpec;
pub use leader::{Disturbance, LeaderSpec, PerturbationSpec};
pub(crate) use load::read_text_file;
pub use load::{LoadedScenario, MAX_SCENARIO_BYTES};
pub use messages::{kind_of, syntax_message, ScenarioError};
pub use road::{Initial, Road};
pub use settings::{
    AnalysisSpec, MethodSpec, OmegaGrid, OnCollision, SafetySpec, TimeSpec, MAX_GEOMSPACE_POINTS,
};
pub use strict_json::parse_json_strict;
pub use vehicles::{EventVehicle, GroupKind, GroupModel, NoiseSpec, VehicleGroup};

/// The defaults serde fills in for fields a file leaves out.
pub(crate) mod defaults {
    pub(crate) fn one() -> f64 {
        1.0
    }
    pub(crate) fn five() -> f64 {
        5.0
    }
    pub(crate) fn three() -> f64 {
        3.0
    }
    pub(crate) fn two() -> f64 {
        2.0
    }
    pub(crate) fn one_u64() -> u64 {
        1
    }
}

/// A scenario file, format 1 (docs/format.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Always 1.
    pub format: u32,
    pub name: String,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub road: Road,
    #[serde(default)]
    pub optimal_velocity: OptimalVelocity,
    /// v*: required on an open road; on a ring it follows from the spacing unless given.
    #[serde(default)]
    pub equilibrium_speed_mps: Option<f64>,
    /// Open road only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader: Option<LeaderSpec>,
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
    /// Cut-ins and cut-outs, in time order (docs/format.md §7; open road only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventSpec>,
    /// Groups, in order from the front.
    pub vehicles: Vec<VehicleGroup>,
    #[serde(default)]
    pub initial: Initial,
    #[serde(default)]
    pub on_collision: OnCollision,
    pub time: TimeSpec,
    #[serde(default)]
    pub safety: SafetySpec,
    #[serde(default)]
    pub analysis: AnalysisSpec,
}

/// The JSON Schema of the format, for editors.
pub fn json_schema() -> Value {
    scenario_schema().clone()
}

/// The schema, built once: every scenario a sweep checks is walked beside it.
pub(crate) fn scenario_schema() -> &'static Value {
    static SCHEMA: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(list_for_object::schema_of::<Scenario>)
}

/// Why a scenario's counts cannot be added up.
pub(crate) const TOO_MANY_VEHICLES: &str = "the counts add up to more vehicles than can be counted";

impl Scenario {
    /// The vehicles of all groups (the open road's leader not included); None when the
    /// counts add up to more than a `usize` holds.
    pub fn vehicle_count(&self) -> Option<usize> {
        self.vehicles
            .iter()
            .try_fold(0usize, |n, g| n.checked_add(g.count))
    }
}
