//! What the safety accumulator found, per vehicle and for the platoon.

use serde::{Deserialize, Serialize};

/// Safety metrics of a whole run (docs/model.md §6). Every `Option` is `None` (JSON `null`) when
/// the quantity never existed: a vehicle without a predecessor has no gap, a run that never
/// closed has no TTC and no DRAC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyReport {
    /// TTC* used for TET and TIT.
    pub ttc_threshold_s: f64,
    /// Δt, the weight of each sample.
    pub sample_interval_s: f64,
    /// Recorded steps observed.
    pub samples: u64,
    /// Δx⁻, when given.
    pub spacing_min_m: Option<f64>,
    /// Δx⁺, when given.
    pub spacing_max_m: Option<f64>,
    /// Platoon TET: the sum over vehicles.
    pub tet_s: f64,
    /// Platoon TIT: the sum over vehicles.
    pub tit_s2: f64,
    /// Smallest TTC of any vehicle at any sample.
    pub min_ttc_s: Option<f64>,
    /// Smallest gap of any vehicle at any sample.
    pub min_gap_m: Option<f64>,
    /// Largest DRAC of any vehicle at any sample.
    pub drac_max_mps2: Option<f64>,
    /// Time outside the spacing bounds, summed over vehicles.
    pub spacing_violations_s: f64,
    /// Whether any gap reached 0 or less.
    pub collided: bool,
    /// The earliest collision (ties: the lowest vehicle index).
    pub first_collision: Option<Collision>,
    /// One entry per vehicle, in index order (vehicle 0 first).
    pub vehicles: Vec<VehicleSafety>,
}

/// When and who: the first sample at which a vehicle's gap was ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Collision {
    /// Index of the follower whose gap closed.
    pub vehicle: usize,
    /// Time of the sample, s.
    pub t_s: f64,
}

/// Safety metrics of one vehicle, measured against its predecessor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleSafety {
    /// Index of the vehicle (0 = leader, or first vehicle on a ring).
    pub vehicle: usize,
    /// Time exposed: Σ 1[0 ≤ TTC ≤ TTC*] Δt.
    pub tet_s: f64,
    /// Time integrated: Σ 1[0 ≤ TTC ≤ TTC*] (TTC* − TTC) Δt.
    pub tit_s2: f64,
    /// Smallest defined TTC.
    pub min_ttc_s: Option<f64>,
    /// Smallest gap (bumper to bumper).
    pub min_gap_m: Option<f64>,
    /// Smallest spacing (front to front).
    pub min_spacing_m: Option<f64>,
    /// Largest spacing.
    pub max_spacing_m: Option<f64>,
    /// Largest DRAC.
    pub drac_max_mps2: Option<f64>,
    /// Time with the spacing outside [Δx⁻, Δx⁺].
    pub spacing_violations_s: f64,
    /// Time of the first sample with gap ≤ 0.
    pub first_collision_s: Option<f64>,
}

/// Running platoon totals, cheap to take at any step (for live displays and logs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SafetyTotals {
    /// Platoon TET so far.
    pub tet_s: f64,
    /// Platoon TIT so far.
    pub tit_s2: f64,
    /// Smallest TTC so far.
    pub min_ttc_s: Option<f64>,
    /// Smallest gap so far.
    pub min_gap_m: Option<f64>,
    /// Whether any gap has reached 0.
    pub collided: bool,
}

impl SafetyReport {
    /// The platoon totals of the report.
    pub fn totals(&self) -> SafetyTotals {
        SafetyTotals {
            tet_s: self.tet_s,
            tit_s2: self.tit_s2,
            min_ttc_s: self.min_ttc_s,
            min_gap_m: self.min_gap_m,
            collided: self.collided,
        }
    }
}
