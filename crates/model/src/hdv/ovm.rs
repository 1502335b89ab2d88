//! Optimal velocity model with reaction delay: Bando, Hasebe, Nakayama, Shibata & Sugiyama
//! (1995), Phys. Rev. E 51, 1035; with delay Bando, Hasebe, Nakanishi & Nakayama (1998), Phys.
//! Rev. E 58, 5429; the paper's eq. 8, with the per-driver shift of docs/model.md §1 (decision A1).
//!
//! ```text
//! a_i(t) = α_i [V_i(h_i(t−τ_i)) − v_i(t−τ_i)],    V_i(h) = V(h) + shift_i
//! ```
//!
//! Units: α in 1/s, τ in s, h in m (front to front), v in m/s. It is the FVDM with β = 0.
//! **Delayed inputs:** spacing and own speed, both τ_i late ([`InputDelays::uniform`]).
//! **Shift (A1):** `shift_i = v* − V(h_i*)` from the reference v* (0 without `spacing_m`).
//! **Linearisation (B1):** `k1 = α V'(h*)`, `k2 = α`, `k3 = 0`, `λ2 = 0`, `τ = τ_i`.
//!
//! **Scenario** (`"type": "ovm"`), sampled in this order: `alpha_per_s` (> 0), `tau_s` (≥ 0,
//! default 0; `{"c_over_alpha": c}` gives c/α_i), `spacing_m` (default V⁻¹(v*)).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::fvdm::FvdmParams;
use super::{default_tau, OvDriver, OvFields};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::SteadyStates;
use crate::error::{ModelError, ParamError};
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, TauSpec};
use crate::sampling::SampleContext;
use crate::split_delay_gains::SplitDelayGains;

/// One OVM driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OvmParams {
    /// Sensitivity, 1/s.
    pub alpha_per_s: f64,
    /// Perception–reaction delay on every input, s.
    pub tau_s: f64,
    /// Vertical shift of the driver's curve, `v* − V(h_i*)`, m/s (decision A1).
    pub shift_mps: f64,
}

impl OvmParams {
    /// The same driver as an FVDM with β = 0 (equilibria and gains are shared).
    pub fn as_fvdm(&self) -> FvdmParams {
        FvdmParams {
            alpha_per_s: self.alpha_per_s,
            beta_per_s: 0.0,
            tau_s: self.tau_s,
            shift_mps: self.shift_mps,
        }
    }
}

impl CarFollowing for OvmParams {
    /// `a = α [V(h) + shift − v]`, m/s², from what the driver sees (τ old).
    #[inline]
    fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        self.alpha_per_s * (ov.v(obs.spacing_m) + self.shift_mps - obs.speed_mps)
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
        self.as_fvdm().equilibrium_spacing_m(ov, speed_mps)
    }

    /// `k1 = α V'(h*)`, `k2 = α`, `k3 = 0`, `λ2 = 0`, `τ` on every input (decision B1).
    fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        self.as_fvdm().linearise(ov, v_star_mps)
    }

    /// Equilibria: one spacing per speed on the shifted curve's range.
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        self.as_fvdm().steady_states(ov)
    }

    fn alpha_per_s(&self) -> Option<f64> {
        Some(self.alpha_per_s)
    }
}

/// Scenario form of the OVM (`"type": "ovm"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OvmSpec {
    /// α, 1/s (> 0).
    pub alpha_per_s: ParamSpec,
    /// τ, s (≥ 0; default 0; `{"c_over_alpha": c}` gives c/α_i).
    #[serde(default = "default_tau")]
    pub tau_s: TauSpec,
    /// h_i* at v*, m (default V⁻¹(v*)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<ParamSpec>,
}

impl ModelSpec for OvmSpec {
    type Params = OvmParams;

    const SAMPLING_ORDER: &'static [&'static str] = &["alpha_per_s", "tau_s", "spacing_m"];

    fn check(&self, count: usize) -> Result<(), ParamError> {
        self.fields().check(count)
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<OvmParams, ParamError> {
        let OvDriver {
            alpha_per_s,
            tau_s,
            shift_mps,
            ..
        } = self.fields().draw(j, rng, ctx)?;
        Ok(OvmParams {
            alpha_per_s,
            tau_s,
            shift_mps,
        })
    }
}

impl OvmSpec {
    /// The fields, none drawn between α and τ.
    fn fields(&self) -> OvFields<'_, 0> {
        OvFields::new(&self.alpha_per_s, [], &self.tau_s, self.spacing_m.as_ref())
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
        let p = OvmParams {
            alpha_per_s: 0.5,
            tau_s: 0.0,
            shift_mps: 2.0,
        };
        // a = 0.5 (15 + 2 − 10) = 3.5; the speed difference is ignored.
        let obs = Observation::new(h, 5.0, 10.0, 4.0, 0.0);
        assert!((p.accel_mps2(&ov, obs) - 3.5).abs() < 1e-13);
    }
}
