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
//! [`CavController`] dispatches for configuration-level code; a hot loop groups by variant.

pub mod acc;
pub mod cacc;
pub mod cacc_multi;
pub mod linear;

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::equilibrium::SteadyStates;
use crate::error::{Location, ModelError, ParamError};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::param_spec::ParamSpec;
use crate::sampling::{check_no_overlap, location_of, SampleContext};
use crate::split_delay_gains::SplitDelayGains;

pub use acc::{AccParams, AccSpec};
pub use cacc::{CaccParams, CaccSpec};
pub use cacc_multi::{CaccMultiParams, CaccMultiSpec};
pub use linear::{LinearCavParams, LinearCavSpec};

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

/// One CAV of any controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CavController {
    /// The paper's linear controller.
    Linear(LinearCavParams),
    /// ACC.
    Acc(AccParams),
    /// CACC.
    Cacc(CaccParams),
    /// Multi-predecessor CACC.
    CaccMulti(CaccMultiParams),
}

impl CavController {
    /// Acceleration, m/s². `speed_n_ahead_mps` is the speed of vehicle i − n as received, used
    /// by `cacc_multi` with n = [`Self::predecessors`] > 1 only (pass anything otherwise).
    #[inline]
    pub fn accel_mps2(&self, obs: Observation, speed_n_ahead_mps: f64) -> f64 {
        match self {
            CavController::Linear(p) => p.accel_mps2(obs),
            CavController::Acc(p) => p.accel_mps2(obs),
            CavController::Cacc(p) => p.accel_mps2(obs),
            CavController::CaccMulti(p) => p.accel_mps2(obs, speed_n_ahead_mps),
        }
    }

    /// How many vehicles ahead it reads (1 except `cacc_multi`).
    pub fn predecessors(&self) -> u32 {
        match self {
            CavController::CaccMulti(p) => p.predecessors,
            _ => 1,
        }
    }

    /// Age of the predecessor data, s.
    pub fn comm_delay_s(&self) -> f64 {
        self.input_delays().predecessor_s
    }

    /// Own inputs current, the predecessors' `comm_delay_s` old.
    pub fn input_delays(&self) -> InputDelays {
        match self {
            CavController::Linear(p) => p.input_delays(),
            CavController::Acc(p) => p.input_delays(),
            CavController::Cacc(p) => p.input_delays(),
            CavController::CaccMulti(p) => p.input_delays(),
        }
    }

    /// The scenario name (`linear`, `acc`, `cacc`, `cacc_multi`).
    pub fn name(&self) -> &'static str {
        match self {
            CavController::Linear(_) => "linear",
            CavController::Acc(_) => "acc",
            CavController::Cacc(_) => "cacc",
            CavController::CaccMulti(_) => "cacc_multi",
        }
    }

    /// Equilibrium spacing at `speed_mps`, m (front to front).
    pub fn equilibrium_spacing_m(&self, speed_mps: f64) -> Result<f64, ModelError> {
        match self {
            CavController::Linear(p) => p.equilibrium_spacing_m(speed_mps),
            CavController::Acc(p) => p.equilibrium_spacing_m(speed_mps),
            CavController::Cacc(p) => p.equilibrium_spacing_m(speed_mps),
            CavController::CaccMulti(p) => p.equilibrium_spacing_m(speed_mps),
        }
    }

    /// The controller's equilibria, for [`crate::ring_equilibrium`].
    pub fn steady_states(&self) -> SteadyStates {
        match self {
            CavController::Linear(p) => p.steady_states(),
            CavController::Acc(p) => p.steady_states(),
            CavController::Cacc(p) => p.steady_states(),
            CavController::CaccMulti(p) => p.steady_states(),
        }
    }

    /// Gains about v* with own inputs current and the predecessor's `comm_delay_s` old.
    pub fn linearise_split(&self, v_star_mps: f64) -> Result<SplitDelayGains, ModelError> {
        match self {
            CavController::Linear(p) => Ok(p.linearise_split()),
            CavController::Acc(p) => Ok(p.linearise_split(v_star_mps)),
            CavController::Cacc(p) => Ok(p.linearise_split(v_star_mps)),
            CavController::CaccMulti(p) => p.linearise_split(v_star_mps),
        }
    }

    /// Single-delay gains about v* (τ = 0); [`ModelError::SplitDelay`] when `comm_delay_s > 0`.
    pub fn linearise(&self, v_star_mps: f64) -> Result<LinearGains, ModelError> {
        self.linearise_split(v_star_mps)?.single_delay()
    }
}

/// The `controller` of a `cav` group (SPEC §3), tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum CavControllerSpec {
    /// `{"type": "linear", ...}`.
    Linear(LinearCavSpec),
    /// `{"type": "acc", ...}`.
    Acc(AccSpec),
    /// `{"type": "cacc", ...}`.
    Cacc(CaccSpec),
    /// `{"type": "cacc_multi", ...}`.
    CaccMulti(CaccMultiSpec),
}

impl CavControllerSpec {
    /// The order in which each vehicle's parameters are drawn.
    pub fn sampling_order(&self) -> &'static [&'static str] {
        match self {
            CavControllerSpec::Linear(_) => &LinearCavSpec::SAMPLING_ORDER,
            CavControllerSpec::Acc(_) => &AccSpec::SAMPLING_ORDER,
            CavControllerSpec::Cacc(_) => &CaccSpec::SAMPLING_ORDER,
            CavControllerSpec::CaccMulti(_) => &CaccMultiSpec::SAMPLING_ORDER,
        }
    }

    /// `count` controllers of the group (see [`crate::sampling`]).
    pub fn sample(
        &self,
        count: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<Vec<CavController>, ParamError> {
        Ok(match self {
            CavControllerSpec::Linear(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(CavController::Linear)
                .collect(),
            CavControllerSpec::Acc(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(CavController::Acc)
                .collect(),
            CavControllerSpec::Cacc(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(CavController::Cacc)
                .collect(),
            CavControllerSpec::CaccMulti(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(CavController::CaccMulti)
                .collect(),
        })
    }
}
