//! The JSON of `stopgo metrics --json`.

use serde::{Deserialize, Serialize};
use stopgo_metrics::{SafetyTotals, VehicleMetrics};

use crate::trajectory_metrics::TrajectoryMetrics;

/// The JSON of `stopgo metrics --json`: exactly these keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricsSummary {
    /// TTC*, s.
    pub ttc_threshold_s: f64,
    /// Platoon TET, TIT, smallest TTC and gap, whether any gap reached 0.
    #[serde(flatten)]
    pub platoon: SafetyTotals,
    /// Whether the file is a ring (its first vehicle has a spacing).
    pub ring: bool,
    /// Largest amplification, as the run's summary has it: of a follower over the leader on
    /// an open road; of any vehicle over the ring's reference amplitude on a ring (`null`
    /// there without one).
    pub max_amplification: Option<f64>,
    /// The vehicle (its id in the file) with it.
    pub max_amplification_vehicle: Option<u64>,
    /// No amplification above 1 + 10⁻³ (`null` when there is none to judge).
    pub string_stable: Option<bool>,
    /// Per vehicle, in platoon order (ascending id for numbers).
    pub vehicles: Vec<VehicleSummary>,
}

/// One vehicle of [`MetricsSummary`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleSummary {
    /// The id in the file (for names: its number by first appearance).
    pub vehicle: u64,
    /// The file's id when ids are names (`veh0`); absent for numbers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Its metrics (`min_gap_m` is `null` for a vehicle without a predecessor).
    #[serde(flatten)]
    pub metrics: VehicleMetrics,
}

impl TrajectoryMetrics {
    /// The `--json` summary.
    pub fn summary(&self) -> MetricsSummary {
        let vehicles = self
            .safety
            .vehicles
            .iter()
            .zip(&self.amplitude.vehicles)
            .zip(&self.vehicle_ids)
            .enumerate()
            .map(|(i, ((s, a), &vehicle))| VehicleSummary {
                vehicle,
                name: self
                    .vehicle_names
                    .as_ref()
                    .and_then(|names| names.get(i).cloned()),
                metrics: VehicleMetrics::of(s, Some(a)),
            })
            .collect();
        let st = &self.amplitude.string_stability;
        MetricsSummary {
            ttc_threshold_s: self.safety.ttc_threshold_s,
            platoon: self.safety.totals(),
            ring: self.ring,
            max_amplification: st.max_amplification,
            max_amplification_vehicle: st
                .worst_vehicle
                .and_then(|i| self.vehicle_ids.get(i).copied()),
            string_stable: st.string_stable,
            vehicles,
        }
    }
}
