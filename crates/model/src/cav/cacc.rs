//! Cooperative adaptive cruise control, the paper's eq. 4 (after Milanés et al. 2013): ACC
//! plus feed-forward of the predecessor's acceleration received over V2V.
//!
//! ```text
//! a_i(t) = Kv (v_{i−1} − v_i) + Kp (h − h_des) + Ka a_{i−1}          h_des as eq. 3
//! ```
//!
//! The first two terms are [`AccParams::accel_mps2`], with the same reading of eq. 1 (relative
//! speed `v_{i−1} − v_i`, Kv ≥ 0) and eq. 3 (λ1 as printed). Ka is dimensionless.
//!
//! **Delayed inputs:** own speed and position current; predecessor's position, speed and
//! acceleration `comm_delay_s` old.
//! **Equilibria:** those of the ACC (a_{i−1} = 0 in steady motion).
//! **Linearisation:** the ACC's gains plus `ka = Ka` (the `ka s²` term of the numerator).
//!
//! **Scenario** (`"type": "cacc"`), sampled in this order: `kv`, `kp`, `lambda1` (default 0),
//! `lambda2_s` (default 1.125 s), `lambda3_m` (default the predecessor's length + 2 m), `ka`,
//! `comm_delay_s` (default 0), all ≥ 0; the checks of `acc`.

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::acc::{acc_fields, AccFields, AccParams};
use super::{default_lambda2, default_zero};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::SteadyStates;
use crate::error::{ModelError, ParamError};
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::ParamSpec;
use crate::sampling::SampleContext;
use crate::split_delay_gains::SplitDelayGains;

/// One CACC vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaccParams {
    /// The ACC part (eq. 1 and 3).
    pub acc: AccParams,
    /// Feed-forward gain on the predecessor's acceleration Ka, dimensionless.
    pub ka: f64,
}

impl CarFollowing for CaccParams {
    const READS_LEADER_ACCEL: bool = true;

    /// ACC + `Ka a_{i−1}`, m/s².
    #[inline]
    fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        self.acc.accel_mps2(ov, obs) + self.ka * obs.leader_accel_mps2
    }

    /// Own inputs current, the predecessor's `comm_delay_s` old.
    fn input_delays(&self) -> InputDelays {
        self.acc.input_delays()
    }

    /// Equilibrium spacing at `speed_mps` (the ACC's), m.
    fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        self.acc.equilibrium_spacing_m(ov, speed_mps)
    }

    /// The ACC's gains with `ka = Ka`; predecessor data `comm_delay_s` old.
    fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        let mut g = self.acc.linearise(ov, v_star_mps)?;
        g.gains.ka = self.ka;
        Ok(g)
    }

    /// Equilibria (the ACC's).
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        self.acc.steady_states(ov)
    }
}

/// Scenario form of CACC (`"type": "cacc"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaccSpec {
    /// Kv, 1/s (≥ 0).
    pub kv: ParamSpec,
    /// Kp, 1/s² (≥ 0).
    pub kp: ParamSpec,
    /// λ1, s²/m (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub lambda1: ParamSpec,
    /// λ2, s (≥ 0; default 1.125).
    #[serde(default = "default_lambda2")]
    pub lambda2_s: ParamSpec,
    /// λ3, m (≥ 0; default: the predecessor's length + 2 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda3_m: Option<ParamSpec>,
    /// Ka (≥ 0).
    pub ka: ParamSpec,
    /// Age of the predecessor's data, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub comm_delay_s: ParamSpec,
}

impl ModelSpec for CaccSpec {
    type Params = CaccParams;

    const SAMPLING_ORDER: &'static [&'static str] = AccFields::ORDER_WITH_KA;

    fn check(&self, count: usize) -> Result<(), ParamError> {
        acc_fields!(self, ka: Some(&self.ka)).check(count)
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<CaccParams, ParamError> {
        let (acc, ka) = acc_fields!(self, ka: Some(&self.ka)).draw(j, rng, ctx)?;
        Ok(CaccParams { acc, ka })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acceleration_by_hand() {
        let p = CaccParams {
            acc: AccParams {
                kv: 0.4,
                kp: 0.1,
                lambda1: 0.01,
                lambda2_s: 1.125,
                lambda3_m: 7.0,
                comm_delay_s: 0.0,
            },
            ka: 0.5,
        };
        // ACC part −0.326 (see acc.rs: −0.8 + 0.1 · (35 − 30.26)); + 0.5 · (−1) = −0.826
        let obs = Observation::new(35.0, 5.0, 20.0, -2.0, -1.0);
        let ov = OptimalVelocity::default();
        assert!((p.accel_mps2(&ov, obs) + 0.826).abs() < 1e-14);
        assert_eq!(p.linearise(&ov, 20.0).unwrap().gains.ka, 0.5);
    }
}
