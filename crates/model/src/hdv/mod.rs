//! Human-driven vehicles: one file per model, each with its own perception–reaction delay τ_i
//! on every input it uses (docs/model.md §2).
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
use crate::sampling::{
    check_fields, check_no_overlap, check_shapes, draw_fields, location_of, Field, SampleContext,
};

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
                location: Location::Default,
                problem: ParamProblem::NoEquilibrium(e),
            })?;
            check_no_overlap("spacing_m", Location::Default, h, leader_length_m)?;
            Ok((h, 0.0))
        }
    }
}

/// The fields of a driver of the optimal-velocity family (`ovm`, `fvdm`) as its form gives
/// them: α, the fields drawn between α and τ (the FVDM's β), τ and h_i*.
pub(crate) struct OvFields<'a, const N: usize> {
    pub alpha_per_s: &'a ParamSpec,
    pub between: [Field<'a>; N],
    pub tau_s: &'a TauSpec,
    pub spacing_m: Option<&'a ParamSpec>,
}

/// One driver of the optimal-velocity family as drawn: α, the values between, τ, the shift.
pub(crate) struct OvDriver<const N: usize> {
    pub alpha_per_s: f64,
    pub between: [f64; N],
    pub tau_s: f64,
    pub shift_mps: f64,
}

impl<'a, const N: usize> OvFields<'a, N> {
    pub(crate) fn new(
        alpha_per_s: &'a ParamSpec,
        between: [Field<'a>; N],
        tau_s: &'a TauSpec,
        spacing_m: Option<&'a ParamSpec>,
    ) -> Self {
        OvFields {
            alpha_per_s,
            between,
            tau_s,
            spacing_m,
        }
    }

    /// The shapes, in the order they are drawn.
    pub(crate) fn check(&self, count: usize) -> Result<(), ParamError> {
        self.alpha_per_s.check("alpha_per_s", count)?;
        check_fields(count, &self.between)?;
        self.tau_s.check("tau_s", count)?;
        check_shapes(count, &[("spacing_m", &self.spacing_m)])
    }

    /// Driver `j`: α (> 0), the fields between, τ (`c_over_alpha` with this α), h_i* and the
    /// shift.
    pub(crate) fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<OvDriver<N>, ParamError> {
        let alpha_per_s = self
            .alpha_per_s
            .value("alpha_per_s", j, Rule::Positive, rng)?;
        let between = draw_fields(&self.between, j, rng)?;
        let tau_s = self.tau_s.value("tau_s", j, Some(alpha_per_s), rng)?;
        let (_, shift_mps) = ov_spacing_and_shift(self.spacing_m, j, ctx, rng)?;
        Ok(OvDriver {
            alpha_per_s,
            between,
            tau_s,
            shift_mps,
        })
    }
}

models! {
    /// One human driver of any model.
    pub enum HdvModel;
    /// The `model` of an `hdv` group (docs/format.md §3), tagged by `"type"`.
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
