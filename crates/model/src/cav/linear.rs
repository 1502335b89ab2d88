//! The paper's CAV controller (eq. 17, with the sign of eq. 18 — decision C1 of docs/model.md §3):
//! the FVDM without delay, linear, about the policy spacing λ2 v + λ3.
//!
//! ```text
//! a_i(t) = k1 (h − λ2 v − λ3) − k2 (v − v*) + k3 dv
//! ```
//!
//! Eq. 17 prints `+k2 (v − v*)`, positive speed feedback that destabilises for every k2 > 0;
//! eq. 18 and the transfer function eq. 19 use `−k2`, as here. Units: k1 1/s², k2 and k3 1/s,
//! λ2 s, λ3 m, h m (front to front), v m/s.
//!
//! **Delayed inputs:** its own speed and position are current; the predecessor's position and
//! speed are `comm_delay_s` old (V2V data; the paper assumes 0). So the spacing it sees is
//! `x_{i−1}(t − θ) − x_i(t)`, which in steady motion is `h − v θ`.
//!
//! **Equilibria:** with k1 > 0, `h(v) = λ2 v + λ3 + v θ + (k2/k1)(v − v*)` (at v*: the policy
//! spacing plus the distance the stale predecessor data lag). With k1 = 0 (the paper's optimum)
//! there is no gap regulation: any spacing is an equilibrium, at v* (k2 > 0) or at any speed
//! (k2 = 0); `equilibrium_spacing_m` then returns the policy spacing `λ2 v + λ3 + v θ`, the
//! natural place to start it.
//!
//! **Linearisation:** its own gains (k1, k2, k3, λ2), ka = 0; with θ > 0 own inputs are current
//! and the predecessor's θ old, see [`crate::SplitDelayGains`].
//!
//! **Scenario** (`"type": "linear"`), sampled in this order: `k1`, `k2`, `k3` (≥ 0),
//! `lambda2_s` (≥ 0, default 1.125 s), `lambda3_m` (≥ 0, default the predecessor's length + 2 m,
//! which draws nothing), `comm_delay_s` (≥ 0, default 0). The equilibrium spacing at v* must
//! exceed the predecessor's length, and with k1 > 0 so must λ3 (the spacing it steers towards
//! at standstill; docs/format.md §7).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{
    check_policy_spacing, check_standstill_spacing, default_lambda2, default_zero, lambda3_value,
};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::{SpacingCurve, SteadyStates};
use crate::error::{ModelError, ParamError};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, Rule};
use crate::sampling::{
    check_fields, check_shapes, draw_fields, linear_gain_fields, Field, SampleContext,
};
use crate::split_delay_gains::SplitDelayGains;

/// One CAV with the paper's linear controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearCavParams {
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Speed gain (towards v*), 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Time gap of the spacing policy, s.
    pub lambda2_s: f64,
    /// Standstill spacing of the policy, m (front to front).
    pub lambda3_m: f64,
    /// Reference equilibrium speed v*, m/s.
    pub v_star_mps: f64,
    /// Age of the predecessor's data, s.
    pub comm_delay_s: f64,
}

impl LinearCavParams {
    /// `λ2 v + λ3 + v θ`, the spacing it holds at speed v when v = v* (or k2 = 0), m.
    pub fn policy_spacing_m(&self, speed_mps: f64) -> f64 {
        (self.lambda2_s + self.comm_delay_s) * speed_mps + self.lambda3_m
    }
}

impl CarFollowing for LinearCavParams {
    /// `k1 (h − λ2 v − λ3) − k2 (v − v*) + k3 dv`, m/s².
    #[inline]
    fn accel_mps2(&self, _ov: &OptimalVelocity, obs: Observation) -> f64 {
        self.k1 * (obs.spacing_m - self.lambda2_s * obs.speed_mps - self.lambda3_m)
            - self.k2 * (obs.speed_mps - self.v_star_mps)
            + self.k3 * obs.dv_mps
    }

    /// Own inputs current, the predecessor's `comm_delay_s` old.
    fn input_delays(&self) -> InputDelays {
        InputDelays {
            own_s: 0.0,
            predecessor_s: self.comm_delay_s,
        }
    }

    /// Equilibrium spacing at `speed_mps`, m (module docs).
    fn equilibrium_spacing_m(
        &self,
        _ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        if self.k1 > 0.0 {
            Ok(
                self.policy_spacing_m(speed_mps)
                    + self.k2 / self.k1 * (speed_mps - self.v_star_mps),
            )
        } else if self.k2 == 0.0 || speed_mps == self.v_star_mps {
            Ok(self.policy_spacing_m(speed_mps))
        } else {
            Err(ModelError::NoSpacingFeedback {
                model: "linear CAV",
                speed_mps,
                reference_mps: self.v_star_mps,
            })
        }
    }

    /// Its own gains (those of eq. 18/19), own inputs current and the predecessor's
    /// `comm_delay_s` old.
    fn linearise(
        &self,
        _ov: &OptimalVelocity,
        _v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        Ok(SplitDelayGains {
            gains: LinearGains {
                k1: self.k1,
                k2: self.k2,
                k3: self.k3,
                lambda2_s: self.lambda2_s,
                tau_s: 0.0,
                ka: 0.0,
                actuator_lag_s: 0.0,
            },
            predecessor_delay_s: self.comm_delay_s,
        })
    }

    /// Equilibria (module docs).
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        if self.k1 > 0.0 {
            let (me, ov) = (*self, *ov);
            SteadyStates::Curve(SpacingCurve::new(
                (f64::NEG_INFINITY, f64::INFINITY),
                move |v| me.equilibrium_spacing_m(&ov, v),
            ))
        } else {
            SteadyStates::AnySpacing {
                speed_mps: (self.k2 != 0.0).then_some(self.v_star_mps),
            }
        }
    }
}

/// Scenario form of the linear CAV controller (`"type": "linear"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearCavSpec {
    /// k1, 1/s² (≥ 0).
    pub k1: ParamSpec,
    /// k2, 1/s (≥ 0).
    pub k2: ParamSpec,
    /// k3, 1/s (≥ 0).
    pub k3: ParamSpec,
    /// λ2, s (≥ 0; default 1.125).
    #[serde(default = "default_lambda2")]
    pub lambda2_s: ParamSpec,
    /// λ3, m (≥ 0; default: the predecessor's length + 2 m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lambda3_m: Option<ParamSpec>,
    /// Age of the predecessor's data, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub comm_delay_s: ParamSpec,
}

impl ModelSpec for LinearCavSpec {
    type Params = LinearCavParams;

    const SAMPLING_ORDER: &'static [&'static str] =
        &["k1", "k2", "k3", "lambda2_s", "lambda3_m", "comm_delay_s"];

    fn check(&self, count: usize) -> Result<(), ParamError> {
        check_fields(count, &self.gains())?;
        check_shapes(
            count,
            &[
                ("lambda3_m", &self.lambda3_m),
                ("comm_delay_s", &self.comm_delay_s),
            ],
        )
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<LinearCavParams, ParamError> {
        let lambda3 = self.lambda3_m.as_ref();
        let [k1, k2, k3, lambda2_s] = draw_fields(&self.gains(), j, rng)?;
        let lambda3_m = lambda3_value(lambda3, j, rng, ctx)?;
        let comm_delay_s = self
            .comm_delay_s
            .value("comm_delay_s", j, Rule::NonNegative, rng)?;
        let p = LinearCavParams {
            k1,
            k2,
            k3,
            lambda2_s,
            lambda3_m,
            v_star_mps: ctx.v_star_mps,
            comm_delay_s,
        };
        check_standstill_spacing(lambda3, j, lambda3_m, ("k1", k1), ctx)?;
        check_policy_spacing(lambda3, j, p.policy_spacing_m(ctx.v_star_mps), ctx)?;
        Ok(p)
    }
}

impl LinearCavSpec {
    /// The gains, in the order they are drawn.
    fn gains(&self) -> [Field<'_>; 4] {
        linear_gain_fields([&self.k1, &self.k2, &self.k3, &self.lambda2_s])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acceleration_by_hand() {
        let ov = OptimalVelocity::default();
        let p = LinearCavParams {
            k1: 0.1,
            k2: 1.0,
            k3: 0.5,
            lambda2_s: 1.125,
            lambda3_m: 7.0,
            v_star_mps: 20.0,
            comm_delay_s: 0.0,
        };
        // h = 35, v = 21, dv = −1: spacing error 35 − 1.125·21 − 7 = 35 − 23.625 − 7 = 4.375
        // a = 0.1 · 4.375 − 1 · (21 − 20) + 0.5 · (−1) = 0.4375 − 1 − 0.5 = −1.0625
        let obs = Observation::new(35.0, 5.0, 21.0, -1.0, 0.0);
        assert!((p.accel_mps2(&ov, obs) + 1.0625).abs() < 1e-14);
    }

    #[test]
    fn equilibrium_includes_the_distance_stale_data_lag() {
        let ov = OptimalVelocity::default();
        let p = LinearCavParams {
            k1: 0.2,
            k2: 0.4,
            k3: 0.5,
            lambda2_s: 1.0,
            lambda3_m: 7.0,
            v_star_mps: 20.0,
            comm_delay_s: 0.1,
        };
        // At v = 25: (1 + 0.1) · 25 + 7 + (0.4/0.2) · 5 = 27.5 + 7 + 10 = 44.5
        let h = p.equilibrium_spacing_m(&ov, 25.0).unwrap();
        assert!((h - 44.5).abs() < 1e-12);
        // The seen spacing is h − v θ = 44.5 − 2.5 = 42; the controller is then at rest.
        let seen = Observation::new(h - 25.0 * 0.1, 5.0, 25.0, 0.0, 0.0);
        assert!(p.accel_mps2(&ov, seen).abs() < 1e-13);
        assert!(matches!(
            p.linearise(&ov, 25.0)
                .and_then(SplitDelayGains::single_delay),
            Err(ModelError::SplitDelay { .. })
        ));
    }
}
