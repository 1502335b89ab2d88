//! What a fit minimises, and the errors every fit reports.

use serde::Serialize;

use crate::follower::{simulate, SimEnd};
use crate::model_params::Driver;
use crate::record::FollowerRecord;

/// The quantity compared with the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Objective {
    /// Spacing NRMSE, `sqrt(mean((s_sim − s_obs)²)) / sqrt(mean(s_obs²))`: it identifies
    /// car-following parameters better than speed or acceleration do.
    Spacing,
    /// Speed NRMSE.
    Speed,
    /// The sum of both NRMSEs.
    Mixed,
}

impl Objective {
    /// The names `--objective` takes.
    pub const NAMES: &'static [&'static str] = &["spacing", "speed", "mixed"];

    /// The objective of a name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "spacing" => Some(Objective::Spacing),
            "speed" => Some(Objective::Speed),
            "mixed" => Some(Objective::Mixed),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Spacing => "spacing",
            Objective::Speed => "speed",
            Objective::Mixed => "mixed",
        }
    }
}

/// Value of a simulation that collided: above any NRMSE of a run that did not (a collision
/// early in the record scores worse than one late).
const COLLISION_PENALTY: f64 = 10.0;

/// The errors of one simulation against its record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Errors {
    /// Spacing RMSE, m.
    pub spacing_rmse_m: f64,
    /// Spacing NRMSE (dimensionless).
    pub spacing_nrmse: f64,
    /// Speed RMSE, m/s.
    pub speed_rmse_mps: f64,
    /// Speed NRMSE (dimensionless).
    pub speed_nrmse: f64,
    /// Whether the follower hit its leader in the simulation (the errors are then of the
    /// stretch before).
    pub collided: bool,
}

impl Errors {
    /// The objective's value: the NRMSE it names; a collision adds a penalty that falls with
    /// how far the run got.
    pub fn value(&self, objective: Objective) -> f64 {
        self.value_penalised(objective, 0.0)
    }

    fn value_penalised(&self, objective: Objective, penalty: f64) -> f64 {
        penalty
            + match objective {
                Objective::Spacing => self.spacing_nrmse,
                Objective::Speed => self.speed_nrmse,
                Objective::Mixed => self.spacing_nrmse + self.speed_nrmse,
            }
    }
}

/// Simulates `driver` on `record` and compares it with the measurement.
pub fn errors(driver: &Driver, record: &FollowerRecord, substeps: usize) -> Errors {
    errors_and_progress(driver, record, substeps).0
}

fn errors_and_progress(driver: &Driver, record: &FollowerRecord, substeps: usize) -> (Errors, f64) {
    let (mut ss, mut so, mut vs, mut vo) = (0.0, 0.0, 0.0, 0.0);
    let mut samples = 0usize;
    let end = simulate(driver, record, substeps, &mut |k, s, v| {
        let (s_obs, v_obs) = (record.spacing_m[k], record.speed_mps[k]);
        ss += (s - s_obs) * (s - s_obs);
        so += s_obs * s_obs;
        vs += (v - v_obs) * (v - v_obs);
        vo += v_obs * v_obs;
        samples += 1;
        true
    });
    let n = samples.max(1) as f64;
    let errors = Errors {
        spacing_rmse_m: (ss / n).sqrt(),
        spacing_nrmse: if so > 0.0 { (ss / so).sqrt() } else { 0.0 },
        speed_rmse_mps: (vs / n).sqrt(),
        speed_nrmse: if vo > 0.0 { (vs / vo).sqrt() } else { 0.0 },
        collided: end != SimEnd::Complete,
    };
    (errors, samples as f64 / record.len().max(1) as f64)
}

/// The objective's value for `driver` on `record` (what the search minimises).
pub fn objective_value(
    driver: &Driver,
    record: &FollowerRecord,
    substeps: usize,
    objective: Objective,
) -> f64 {
    let (e, reached) = errors_and_progress(driver, record, substeps);
    let penalty = if e.collided {
        COLLISION_PENALTY * (2.0 - reached)
    } else {
        0.0
    };
    let value = e.value_penalised(objective, penalty);
    if value.is_finite() {
        value
    } else {
        3.0 * COLLISION_PENALTY
    }
}
