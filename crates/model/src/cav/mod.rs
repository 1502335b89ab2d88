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
use crate::error::{Location, ParamError};
use crate::param_spec::ParamSpec;
use crate::sampling::{check_no_overlap, location_of, SampleContext};

/// λ2 default: 1.125 s (the paper's "0.225 l_c" rule read as a time gap, MODEL.md §7).
pub(crate) fn default_lambda2() -> ParamSpec {
    ParamSpec::Number(1.125)
}

/// λ3 default: 2 m (the paper gives none, MODEL.md §3).
pub(crate) fn default_lambda3() -> ParamSpec {
    ParamSpec::Number(2.0)
}

pub(crate) fn default_zero() -> ParamSpec {
    ParamSpec::Number(0.0)
}

/// The equilibrium spacing at v* must exceed the predecessor's length; blamed on `lambda3_m`.
pub(crate) fn check_policy_spacing(
    lambda3: &ParamSpec,
    vehicle: usize,
    spacing_m: f64,
    ctx: &SampleContext,
) -> Result<(), ParamError> {
    let location = match location_of(lambda3, vehicle) {
        Location::Whole => Location::Draw(vehicle),
        l => l,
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
    /// The `controller` of a `cav` group (SPEC §3), tagged by `"type"`.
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
