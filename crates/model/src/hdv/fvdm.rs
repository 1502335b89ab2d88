//! Full velocity difference model with reaction delay: Jiang, Wu & Zhu (2001), Phys. Rev. E 64,
//! 017101; the paper's eq. 9 with the per-driver shift of docs/model.md §1 (decision A1).
//!
//! ```text
//! a_i(t) = α_i [V_i(h_i(t−τ_i)) − v_i(t−τ_i)] + β_i dv_i(t−τ_i),    V_i(h) = V(h) + shift_i
//! ```
//!
//! Units: α in 1/s, β in 1/s, τ in s, h in m (front to front), v and dv in m/s.
//! **Delayed inputs:** all of them (spacing, own speed, speed difference) are seen τ_i late
//! (docs/model.md §2): [`InputDelays::uniform`]`(τ_i)`.
//!
//! **Shift (A1):** `shift_i = v* − V(h_i*)` is fixed at sampling from the reference speed v*, so
//! `V_i(h_i*) = v*` and `V_i'(h_i*) = V'(h_i*)`; without `spacing_m`, h_i* = V⁻¹(v*), shift 0.
//!
//! **Linearisation (docs/model.md §4, decision B1):** about h* = V_i⁻¹(v*),
//! `k1 = α V'(h*)`, `k2 = α`, `k3 = β`, `λ2 = 0`, `τ = τ_i` — exactly the paper's eq. 14.
//!
//! **Scenario** (`"type": "fvdm"`), sampled in this order: `alpha_per_s` (> 0), `beta_per_s`
//! (≥ 0), `tau_s` (≥ 0, default 0; `{"c_over_alpha": c}` gives c/α_i), `spacing_m` (h_i* at v*,
//! must exceed the predecessor's length; default V⁻¹(v*)).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{default_tau, OvFields};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::{SpacingCurve, SteadyStates};
use crate::error::{ModelError, ParamError};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, Rule, TauSpec};
use crate::sampling::SampleContext;
use crate::split_delay_gains::SplitDelayGains;

/// One FVDM driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FvdmParams {
    /// Sensitivity to the optimal-velocity error, 1/s.
    pub alpha_per_s: f64,
    /// Sensitivity to the speed difference, 1/s.
    pub beta_per_s: f64,
    /// Perception–reaction delay on every input, s.
    pub tau_s: f64,
    /// Vertical shift of the driver's curve, `v* − V(h_i*)`, m/s (decision A1).
    pub shift_mps: f64,
}

impl FvdmParams {
    /// The speeds the shifted curve takes: V's range moved up by the shift, m/s.
    pub fn speed_range_mps(&self, ov: &OptimalVelocity) -> (f64, f64) {
        let (lo, hi) = ov.valid_speed_range();
        (lo + self.shift_mps, hi + self.shift_mps)
    }
}

impl CarFollowing for FvdmParams {
    /// `a = α [V(h) + shift − v] + β dv`, m/s², from what the driver sees (τ old).
    #[inline]
    fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        self.alpha_per_s * (ov.v(obs.spacing_m) + self.shift_mps - obs.speed_mps)
            + self.beta_per_s * obs.dv_mps
    }

    /// Every input τ late.
    fn input_delays(&self) -> InputDelays {
        InputDelays::uniform(self.tau_s)
    }

    /// `h*(v) = V⁻¹(v − shift)`, m.
    fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        ov.inverse(speed_mps - self.shift_mps)
    }

    /// Gains about the equilibrium at `v_star_mps` (decision B1):
    /// `k1 = α V'(h*)`, `k2 = α`, `k3 = β`, `λ2 = 0`, `τ` on every input.
    fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        let h_star_m = self.equilibrium_spacing_m(ov, v_star_mps)?;
        Ok(LinearGains {
            k1: self.alpha_per_s * ov.dv_dh(h_star_m),
            k2: self.alpha_per_s,
            k3: self.beta_per_s,
            lambda2_s: 0.0,
            tau_s: self.tau_s,
            ka: 0.0,
            actuator_lag_s: 0.0,
        }
        .into())
    }

    /// Equilibria: one spacing per speed on the shifted curve's range.
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        let (me, ov) = (*self, *ov);
        SteadyStates::Curve(SpacingCurve::new(self.speed_range_mps(&ov), move |v| {
            me.equilibrium_spacing_m(&ov, v)
        }))
    }

    fn alpha_per_s(&self) -> Option<f64> {
        Some(self.alpha_per_s)
    }
}

/// Scenario form of the FVDM (`"type": "fvdm"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FvdmSpec {
    /// α, 1/s (> 0).
    pub alpha_per_s: ParamSpec,
    /// β, 1/s (≥ 0).
    pub beta_per_s: ParamSpec,
    /// τ, s (≥ 0; default 0; `{"c_over_alpha": c}` gives c/α_i).
    #[serde(default = "default_tau")]
    pub tau_s: TauSpec,
    /// h_i* at v*, m (default V⁻¹(v*)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<ParamSpec>,
}

impl ModelSpec for FvdmSpec {
    type Params = FvdmParams;

    const SAMPLING_ORDER: &'static [&'static str] =
        &["alpha_per_s", "beta_per_s", "tau_s", "spacing_m"];

    fn check(&self, count: usize) -> Result<(), ParamError> {
        self.fields().check(count)
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<FvdmParams, ParamError> {
        let d = self.fields().draw(j, rng, ctx)?;
        let [beta_per_s] = d.between;
        Ok(FvdmParams {
            alpha_per_s: d.alpha_per_s,
            beta_per_s,
            tau_s: d.tau_s,
            shift_mps: d.shift_mps,
        })
    }
}

impl FvdmSpec {
    /// The fields, β (≥ 0) drawn between α and τ.
    fn fields(&self) -> OvFields<'_, 1> {
        let beta = ("beta_per_s", &self.beta_per_s, Rule::NonNegative);
        OvFields::new(
            &self.alpha_per_s,
            [beta],
            &self.tau_s,
            self.spacing_m.as_ref(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acceleration_by_hand() {
        // V(h) = 10 [tanh(0.1 (h − 20)) + 1]; at h = 20 + ln(3)/0.2, tanh = 1/2 so V = 15.
        let ov = OptimalVelocity {
            v_max_mps: 10.0,
            c_per_m: 0.1,
            h_c_m: 20.0,
            offset: 1.0,
        };
        let h = 20.0 + 3.0_f64.ln() / 0.2;
        let p = FvdmParams {
            alpha_per_s: 0.5,
            beta_per_s: 0.2,
            tau_s: 1.0,
            shift_mps: -1.0,
        };
        // a = 0.5 (15 − 1 − 12) + 0.2 · (−2) = 0.5 · 2 − 0.4 = 0.6
        let obs = Observation::new(h, 5.0, 12.0, -2.0, 0.0);
        assert!((p.accel_mps2(&ov, obs) - 0.6).abs() < 1e-13);
        // At h = h_c, tanh = 0: V = 10; a = 0.5 (10 − 1 − 9) + 0.2 · 1 = 0.2
        let obs = Observation::new(20.0, 5.0, 9.0, 1.0, 0.0);
        assert!((p.accel_mps2(&ov, obs) - 0.2).abs() < 1e-14);
    }

    #[test]
    fn paper_mean_driver_gains() {
        // Paper default point: α = 0.04, β = 0.185, τ = 1, h* = 30.125 at v* = 20.1168.
        // k1 = 0.04 · V'(30.125) = 0.04 · 1.196848834867331 = 0.04787395339469324
        let ov = OptimalVelocity::default();
        let v_star = 20.1168;
        let p = FvdmParams {
            alpha_per_s: 0.04,
            beta_per_s: 0.185,
            tau_s: 1.0,
            shift_mps: v_star - ov.v(30.125),
        };
        let g = p.linearise(&ov, v_star).unwrap().gains;
        assert!((g.k1 - 0.04787395339469324).abs() < 1e-12);
        assert_eq!((g.k2, g.k3, g.lambda2_s, g.tau_s), (0.04, 0.185, 0.0, 1.0));
    }
}
