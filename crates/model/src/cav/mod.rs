//! CAV controllers: one file per controller, each optionally acting on predecessor data that
//! are `comm_delay_s` old (the paper assumes none — its stated limitation, lifted here). Own
//! speed and position are always current (on-board sensors).
//!
//! | controller | file | equation |
//! |---|---|---|
//! | `linear` | [`linear`] | a = k1 (h − λ2 v − λ3) − k2 (v − v*) + k3 dv (eq. 17/18, −k2) |
//! | `acc` | [`acc`] | a = Kv dv + Kp (h − h_des) (eq. 1–3) |
//! | `cacc` | [`cacc`] | ACC + Ka a_{i−1} (eq. 4) |
//! | `cacc_multi` | [`cacc_multi`] | ACC + Kv/(n−1) Σ relative speeds ahead (eq. 5) |
//!
//! Each controller implements [`CarFollowing`] (and its scenario form [`ModelSpec`]); the list
//! at the end of this file makes [`CavController`], [`CavControllerSpec`] and [`CavRun`] of
//! them. A hot loop groups vehicles into [`CavRun`]s and visits each with code compiled for its
//! controller.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::car_following::{models, CarFollowing, ModelSpec, RunVisitor};
use rand_chacha::ChaCha8Rng;

use crate::error::{Location, ParamError, ParamProblem};
use crate::param_spec::{ParamSpec, Rule};
use crate::sampling::{check_no_overlap, location_of, SampleContext};

/// λ2 default: 1.125 s (the paper's "0.225 l_c" rule read as a time gap, docs/model.md §7).
pub(crate) fn default_lambda2() -> ParamSpec {
    ParamSpec::Number(1.125)
}

/// The gap at standstill of the default λ3: λ3 = the predecessor's length + 2 m, 7 m behind a
/// 5 m car (the paper gives none, docs/model.md §3 and §7).
pub const STANDSTILL_GAP_M: f64 = 2.0;

/// λ3 of vehicle `vehicle` of the group: drawn from `lambda3` when the file gives one, else
/// the predecessor's length + [`STANDSTILL_GAP_M`] (which draws nothing). λ3 is front to
/// front, so a fixed default would be bad input behind a longer vehicle.
pub(crate) fn lambda3_value(
    lambda3: Option<&ParamSpec>,
    vehicle: usize,
    rng: &mut ChaCha8Rng,
    ctx: &SampleContext,
) -> Result<f64, ParamError> {
    match lambda3 {
        Some(spec) => spec.value("lambda3_m", vehicle, Rule::NonNegative, rng),
        None => Ok(ctx.leader_length_m(vehicle) + STANDSTILL_GAP_M),
    }
}

/// With spacing feedback (`gain` > 0) the controller steers towards λ3 at standstill, so λ3 must
/// exceed the predecessor's length (docs/format.md §7): else it aims for a negative gap in slow
/// traffic.
pub(crate) fn check_standstill_spacing(
    lambda3: Option<&ParamSpec>,
    vehicle: usize,
    lambda3_m: f64,
    gain: (&'static str, f64),
    ctx: &SampleContext,
) -> Result<(), ParamError> {
    let leader_length_m = ctx.leader_length_m(vehicle);
    if gain.1 <= 0.0 || lambda3_m > leader_length_m {
        return Ok(());
    }
    let location = match lambda3.map(|s| location_of(s, vehicle)) {
        Some(Location::ListItem(i)) => Location::ListItem(i),
        _ => Location::Draw(vehicle),
    };
    Err(ParamError {
        field: "lambda3_m",
        location,
        problem: ParamProblem::NegativeStandstillGap {
            lambda3_m,
            leader_length_m,
            length_m: ctx.length_m,
            gain_name: gain.0,
            gain: gain.1,
        },
    })
}

pub(crate) fn default_zero() -> ParamSpec {
    ParamSpec::Number(0.0)
}

/// The equilibrium spacing at v* must exceed the predecessor's length; blamed on `lambda3_m`.
pub(crate) fn check_policy_spacing(
    lambda3: Option<&ParamSpec>,
    vehicle: usize,
    spacing_m: f64,
    ctx: &SampleContext,
) -> Result<(), ParamError> {
    let location = match lambda3.map(|s| location_of(s, vehicle)) {
        Some(Location::ListItem(i)) => Location::ListItem(i),
        _ => Location::Draw(vehicle),
    };
    check_no_overlap(
        "lambda3_m",
        location,
        spacing_m,
        ctx.leader_length_m(vehicle),
    )
}

models! {
    /// One CAV of any controller.
    pub enum CavController;
    /// The `controller` of a `cav` group (docs/format.md §3), tagged by `"type"`.
    pub enum CavControllerSpec;
    /// Consecutive CAVs of one controller, for loops compiled per controller
    /// ([`CavRun::visit`]).
    pub enum CavRun;

    // Variant("type" in the scenario, file, parameters, scenario form):
    /// The paper's linear controller.
    Linear("linear", linear, LinearCavParams, LinearCavSpec),
    /// ACC.
    Acc("acc", acc, AccParams, AccSpec),
    /// CACC.
    Cacc("cacc", cacc, CaccParams, CaccSpec),
    /// Multi-predecessor CACC.
    CaccMulti("cacc_multi", cacc_multi, CaccMultiParams, CaccMultiSpec),
}

impl CavController {
    /// Age of the predecessor data, s.
    pub fn comm_delay_s(&self) -> f64 {
        self.input_delays().predecessor_s
    }
}
