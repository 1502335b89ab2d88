//! The paper's linear human driver (eq. 14) written in absolute variables about its own
//! equilibrium (h*, v*):
//!
//! ```text
//! a_i(t) = k1 [(h − h*) − λ2 (v − v*)] − k2 (v − v*) + k3 dv,     every input seen τ late
//! ```
//!
//! This is eq. 14 with `x̃ = x − x*`: it is its own linearisation. Units: k1 1/s², k2 and k3 1/s,
//! λ2 s, τ s, h m, v m/s. **Delayed inputs:** all of them, τ late.
//!
//! **Equilibria:** with k1 > 0, `h(v) = h* + (λ2 + k2/k1)(v − v*)` at every speed; with
//! k1 = 0 any spacing is an equilibrium, at v* (k2 > 0) or at any speed (k2 = 0);
//! [`LinearHdvParams::equilibrium_spacing_m`] then gives h*.
//!
//! **Scenario** (`"type": "linear"`), sampled in this order: `k1`, `k2`, `k3` (≥ 0), `lambda2_s`
//! (≥ 0, default 0 — decision B1: λ2 belongs to the CAV), `tau_s` (≥ 0, default 0;
//! `{"c_over_alpha": c}` gives c/k2, k2 playing α as in B1), `spacing_m` (h* at v*, must exceed
//! the predecessor's length; default V⁻¹(v*) on the scenario's curve).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::{default_tau, ov_spacing_and_shift};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::{SpacingCurve, SteadyStates};
use crate::error::{ModelError, ParamError};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, TauSpec};
use crate::sampling::{
    check_fields, check_shapes, draw_fields, linear_gain_fields, Field, SampleContext,
};
use crate::split_delay_gains::SplitDelayGains;

/// One linear human driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearHdvParams {
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Own-speed gain, 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Time gap of the spacing term, s.
    pub lambda2_s: f64,
    /// Perception–reaction delay on every input, s.
    pub tau_s: f64,
    /// Equilibrium spacing h* at the reference speed, m.
    pub spacing_m: f64,
    /// Reference equilibrium speed v*, m/s.
    pub v_star_mps: f64,
}

impl CarFollowing for LinearHdvParams {
    /// `k1 [(h − h*) − λ2 (v − v*)] − k2 (v − v*) + k3 dv`, m/s², from what the driver sees.
    #[inline]
    fn accel_mps2(&self, _ov: &OptimalVelocity, obs: Observation) -> f64 {
        let dv_star = obs.speed_mps - self.v_star_mps;
        self.k1 * ((obs.spacing_m - self.spacing_m) - self.lambda2_s * dv_star) - self.k2 * dv_star
            + self.k3 * obs.dv_mps
    }

    /// Every input τ late.
    fn input_delays(&self) -> InputDelays {
        InputDelays::uniform(self.tau_s)
    }

    /// `h* + (λ2 + k2/k1)(v − v*)`, m; with k1 = 0, h* where it is an equilibrium.
    fn equilibrium_spacing_m(
        &self,
        _ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        if self.k1 > 0.0 {
            Ok(self.spacing_m
                + (self.lambda2_s + self.k2 / self.k1) * (speed_mps - self.v_star_mps))
        } else if self.k2 == 0.0 || speed_mps == self.v_star_mps {
            Ok(self.spacing_m)
        } else {
            Err(ModelError::NoSpacingFeedback {
                model: "linear HDV",
                speed_mps,
                reference_mps: self.v_star_mps,
            })
        }
    }

    /// Its own gains (eq. 14 is linear), whatever the speed; τ on every input.
    fn linearise(
        &self,
        _ov: &OptimalVelocity,
        _v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        Ok(LinearGains {
            k1: self.k1,
            k2: self.k2,
            k3: self.k3,
            lambda2_s: self.lambda2_s,
            tau_s: self.tau_s,
            ka: 0.0,
            actuator_lag_s: 0.0,
        }
        .into())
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

fn default_zero() -> ParamSpec {
    ParamSpec::Number(0.0)
}

/// Scenario form of the linear HDV (`"type": "linear"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinearHdvSpec {
    /// k1, 1/s² (≥ 0).
    pub k1: ParamSpec,
    /// k2, 1/s (≥ 0).
    pub k2: ParamSpec,
    /// k3, 1/s (≥ 0).
    pub k3: ParamSpec,
    /// λ2, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub lambda2_s: ParamSpec,
    /// τ, s (≥ 0; default 0; `{"c_over_alpha": c}` gives c/k2).
    #[serde(default = "default_tau")]
    pub tau_s: TauSpec,
    /// h* at v*, m (default V⁻¹(v*)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<ParamSpec>,
}

impl ModelSpec for LinearHdvSpec {
    type Params = LinearHdvParams;

    const SAMPLING_ORDER: &'static [&'static str] =
        &["k1", "k2", "k3", "lambda2_s", "tau_s", "spacing_m"];

    fn check(&self, count: usize) -> Result<(), ParamError> {
        check_fields(count, &self.gains())?;
        check_shapes(
            count,
            &[("tau_s", &self.tau_s), ("spacing_m", &self.spacing_m)],
        )
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<LinearHdvParams, ParamError> {
        let [k1, k2, k3, lambda2_s] = draw_fields(&self.gains(), j, rng)?;
        let tau_s = self.tau_s.value("tau_s", j, Some(k2), rng)?;
        let (spacing_m, _) = ov_spacing_and_shift(self.spacing_m.as_ref(), j, ctx, rng)?;
        Ok(LinearHdvParams {
            k1,
            k2,
            k3,
            lambda2_s,
            tau_s,
            spacing_m,
            v_star_mps: ctx.v_star_mps,
        })
    }
}

impl LinearHdvSpec {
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
        let p = LinearHdvParams {
            k1: 0.05,
            k2: 0.04,
            k3: 0.2,
            lambda2_s: 1.0,
            tau_s: 1.0,
            spacing_m: 30.0,
            v_star_mps: 20.0,
        };
        // h = 32, v = 21, dv = −1:
        // 0.05 [(32 − 30) − 1 · (21 − 20)] − 0.04 · 1 + 0.2 · (−1) = 0.05 − 0.04 − 0.2 = −0.19
        let obs = Observation::new(32.0, 5.0, 21.0, -1.0, 0.0);
        assert!((p.accel_mps2(&ov, obs) + 0.19).abs() < 1e-15);
        // Equilibrium at 22 m/s: 30 + (1 + 0.04/0.05) · 2 = 33.6, and a = 0 there.
        let h = p.equilibrium_spacing_m(&ov, 22.0).unwrap();
        assert!((h - 33.6).abs() < 1e-12);
        assert!(
            p.accel_mps2(&ov, Observation::new(h, 5.0, 22.0, 0.0, 0.0))
                .abs()
                < 1e-14
        );
    }

    #[test]
    fn without_spacing_feedback_only_the_reference_speed_is_an_equilibrium() {
        let ov = OptimalVelocity::default();
        let p = LinearHdvParams {
            k1: 0.0,
            k2: 0.3,
            k3: 0.2,
            lambda2_s: 0.0,
            tau_s: 0.0,
            spacing_m: 30.0,
            v_star_mps: 20.0,
        };
        assert_eq!(p.equilibrium_spacing_m(&ov, 20.0), Ok(30.0));
        assert!(p.equilibrium_spacing_m(&ov, 21.0).is_err());
        assert!(matches!(
            p.steady_states(&ov),
            SteadyStates::AnySpacing {
                speed_mps: Some(20.0)
            }
        ));
    }
}
