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
//! Each model implements [`CarFollowing`] (and its scenario form [`ModelSpec`]); the list at
//! the end of this file makes [`HdvModel`], [`HdvModelSpec`] and [`HdvRun`] of them. A hot loop
//! groups vehicles into [`HdvRun`]s and visits each with code compiled for its model.

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::car_following::{models, CarFollowing, ModelSpec, RunVisitor};
use crate::error::{Location, ParamError, ParamProblem};
use crate::param_spec::{ParamSpec, Rule, TauSpec};
use crate::sampling::{check_no_overlap, location_of, SampleContext};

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

models! {
    /// One human driver of any model.
    pub enum HdvModel;
    /// The `model` of an `hdv` group (SPEC §3), tagged by `"type"`.
    pub enum HdvModelSpec;
    /// Consecutive human drivers of one model, for loops compiled per model
    /// ([`HdvRun::visit`]).
    pub enum HdvRun;

    // Variant("type" in the scenario, file, parameters, scenario form):
    /// Optimal velocity model.
    Ovm("ovm", ovm, OvmParams, OvmSpec),
    /// Full velocity difference model.
    Fvdm("fvdm", fvdm, FvdmParams, FvdmSpec),
    /// Intelligent driver model.
    Idm("idm", idm, IdmParams, IdmSpec),
    /// Linear driver (eq. 14).
    Linear("linear", linear, LinearHdvParams, LinearHdvSpec),
}

impl HdvModel {
    /// The perception–reaction delay τ_i, s (on every input).
    pub fn tau_s(&self) -> f64 {
        self.input_delays().own_s
    }
}
