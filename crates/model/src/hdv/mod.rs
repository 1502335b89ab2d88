//! Human-driven vehicles: one file per model, each with its own perception–reaction delay τ_i
//! on every input it uses (MODEL.md §2).
//!
//! | model | file | equation |
//! |---|---|---|
//! | `ovm` | [`ovm`] | a = α [V_i(h) − v] (Bando 1995/1998; paper eq. 8) |
//! | `fvdm` | [`fvdm`] | a = α [V_i(h) − v] + β dv (Jiang 2001; paper eq. 9) |
//! | `idm` | [`idm`] | a = a_max [1 − (v/v0)^δ − (s*/s)²] (Treiber 2000) |
//! | `linear` | [`linear`] | a = k1 [(h − h*) − λ2 (v − v*)] − k2 (v − v*) + k3 dv (paper eq. 14) |
//!
//! [`HdvModel`] dispatches over the per-vehicle types for configuration-level code; a hot loop
//! groups vehicles by variant and calls the per-type `accel_mps2` directly.

pub mod fvdm;
pub mod idm;
pub mod linear;
pub mod ovm;

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::equilibrium::SteadyStates;
use crate::error::{Location, ModelError, ParamError, ParamProblem};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, Rule, TauSpec};
use crate::sampling::{check_no_overlap, location_of, SampleContext};

pub use fvdm::{FvdmParams, FvdmSpec};
pub use idm::{IdmParams, IdmSpec};
pub use linear::{LinearHdvParams, LinearHdvSpec};
pub use ovm::{OvmParams, OvmSpec};

/// `tau_s` default: no delay.
pub(crate) fn default_tau() -> TauSpec {
    TauSpec::from(0.0)
}

/// Draws h_i* (`spacing_m`, or V⁻¹(v*) when absent) and returns it with the decision-A1 shift
/// `v* − V(h_i*)` (exactly 0 when absent). The spacing must exceed the predecessor's length.
pub(crate) fn ov_spacing_and_shift(
    spacing: Option<&ParamSpec>,
    vehicle: usize,
    ctx: &SampleContext,
    rng: &mut ChaCha8Rng,
) -> Result<(f64, f64), ParamError> {
    let leader_length_m = ctx.leader_length_m(vehicle);
    match spacing {
        Some(spec) => {
            let h = spec.value("spacing_m", vehicle, Rule::Positive, rng)?;
            check_no_overlap("spacing_m", location_of(spec, vehicle), h, leader_length_m)?;
            Ok((h, ctx.v_star_mps - ctx.ov.v(h)))
        }
        None => {
            let h = ctx.ov.inverse(ctx.v_star_mps).map_err(|e| ParamError {
                field: "spacing_m",
                location: Location::Whole,
                problem: ParamProblem::NoEquilibrium(e),
            })?;
            check_no_overlap("spacing_m", Location::Whole, h, leader_length_m)?;
            Ok((h, 0.0))
        }
    }
}

/// One human driver of any model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HdvModel {
    /// Optimal velocity model.
    Ovm(OvmParams),
    /// Full velocity difference model.
    Fvdm(FvdmParams),
    /// Intelligent driver model.
    Idm(IdmParams),
    /// Linear driver (eq. 14).
    Linear(LinearHdvParams),
}

impl HdvModel {
    /// Acceleration, m/s², from what the driver sees (`ov` is used by the OV models only).
    #[inline]
    pub fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        match self {
            HdvModel::Ovm(p) => p.accel_mps2(ov, obs),
            HdvModel::Fvdm(p) => p.accel_mps2(ov, obs),
            HdvModel::Idm(p) => p.accel_mps2(obs),
            HdvModel::Linear(p) => p.accel_mps2(obs),
        }
    }

    /// The perception–reaction delay τ_i, s (on every input).
    pub fn tau_s(&self) -> f64 {
        match self {
            HdvModel::Ovm(p) => p.tau_s,
            HdvModel::Fvdm(p) => p.tau_s,
            HdvModel::Idm(p) => p.tau_s,
            HdvModel::Linear(p) => p.tau_s,
        }
    }

    /// How old the inputs are: τ_i on all of them.
    pub fn input_delays(&self) -> InputDelays {
        InputDelays::uniform(self.tau_s())
    }

    /// The sensitivity α, 1/s, for the OV models (`None` otherwise).
    pub fn alpha_per_s(&self) -> Option<f64> {
        match self {
            HdvModel::Ovm(p) => Some(p.alpha_per_s),
            HdvModel::Fvdm(p) => Some(p.alpha_per_s),
            HdvModel::Idm(_) | HdvModel::Linear(_) => None,
        }
    }

    /// The scenario name of the model (`ovm`, `fvdm`, `idm`, `linear`).
    pub fn name(&self) -> &'static str {
        match self {
            HdvModel::Ovm(_) => "ovm",
            HdvModel::Fvdm(_) => "fvdm",
            HdvModel::Idm(_) => "idm",
            HdvModel::Linear(_) => "linear",
        }
    }

    /// Equilibrium spacing at `speed_mps`, m (front to front).
    pub fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        match self {
            HdvModel::Ovm(p) => p.equilibrium_spacing_m(ov, speed_mps),
            HdvModel::Fvdm(p) => p.equilibrium_spacing_m(ov, speed_mps),
            HdvModel::Idm(p) => p.equilibrium_spacing_m(speed_mps),
            HdvModel::Linear(p) => p.equilibrium_spacing_m(speed_mps),
        }
    }

    /// The driver's equilibria, for [`crate::ring_equilibrium`].
    pub fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        match self {
            HdvModel::Ovm(p) => p.steady_states(ov),
            HdvModel::Fvdm(p) => p.steady_states(ov),
            HdvModel::Idm(p) => p.steady_states(),
            HdvModel::Linear(p) => p.steady_states(),
        }
    }

    /// Gains about the equilibrium at `v_star_mps` (MODEL.md §4).
    pub fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<LinearGains, ModelError> {
        match self {
            HdvModel::Ovm(p) => p.linearise(ov, v_star_mps),
            HdvModel::Fvdm(p) => p.linearise(ov, v_star_mps),
            HdvModel::Idm(p) => p.linearise(v_star_mps),
            HdvModel::Linear(p) => Ok(p.linearise()),
        }
    }
}

/// The `model` of an `hdv` group (SPEC §3), tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum HdvModelSpec {
    /// `{"type": "ovm", ...}`.
    Ovm(OvmSpec),
    /// `{"type": "fvdm", ...}`.
    Fvdm(FvdmSpec),
    /// `{"type": "idm", ...}`.
    Idm(IdmSpec),
    /// `{"type": "linear", ...}`.
    Linear(LinearHdvSpec),
}

impl HdvModelSpec {
    /// The order in which each vehicle's parameters are drawn.
    pub fn sampling_order(&self) -> &'static [&'static str] {
        match self {
            HdvModelSpec::Ovm(_) => &OvmSpec::SAMPLING_ORDER,
            HdvModelSpec::Fvdm(_) => &FvdmSpec::SAMPLING_ORDER,
            HdvModelSpec::Idm(_) => &IdmSpec::SAMPLING_ORDER,
            HdvModelSpec::Linear(_) => &LinearHdvSpec::SAMPLING_ORDER,
        }
    }

    /// `count` drivers of the group (see [`crate::sampling`] for the order and the algorithm).
    pub fn sample(
        &self,
        count: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<Vec<HdvModel>, ParamError> {
        Ok(match self {
            HdvModelSpec::Ovm(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(HdvModel::Ovm)
                .collect(),
            HdvModelSpec::Fvdm(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(HdvModel::Fvdm)
                .collect(),
            HdvModelSpec::Idm(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(HdvModel::Idm)
                .collect(),
            HdvModelSpec::Linear(s) => s
                .sample(count, rng, ctx)?
                .into_iter()
                .map(HdvModel::Linear)
                .collect(),
        })
    }
}
