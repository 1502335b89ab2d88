//! Adaptive cruise control, the paper's eq. 1–3 (after Ioannou & Chien 1993; the paper's §2.1).
//!
//! ```text
//! a_i(t) = Kv (v_{i−1} − v_i) + Kp (h − h_des)                              (eq. 1, read)
//! h_des  = λ1 (v_i² − v_{i−1}²) + λ2 v_i + λ3                               (eq. 3)
//! ```
//!
//! **Reading of eq. 1:** the paper prints `Kv (v_i − v_{i−1})`; with the positive Kv it asks for
//! that is positive feedback on the closing speed (a faster follower would speed up further).
//! We use `Kv (v_{i−1} − v_i) = Kv dv` with Kv ≥ 0, the standard ACC law.
//! **Reading of eq. 3:** kept as printed: when closing in (v_i > v_{i−1}) the desired spacing
//! grows by λ1 (v_i² − v_{i−1}²) — the difference of the two braking distances when
//! λ1 = 1/(2b) — so the controller brakes earlier; λ1 ≥ 0, in s²/m. At equal speeds it
//! vanishes and h_des = λ2 v + λ3 (the paper's "tight following" form).
//! The bounds of eq. 2 are [`crate::AccelBounds`], applied by the caller to any vehicle.
//!
//! Units: Kv 1/s, Kp 1/s², λ1 s²/m, λ2 s, λ3 m, h m (front to front).
//!
//! **Delayed inputs:** own speed and position current; predecessor's position and speed
//! `comm_delay_s` old (seen spacing `x_{i−1}(t−θ) − x_i(t)` = h − vθ in steady motion).
//!
//! **Equilibria:** with Kp > 0, `h(v) = λ2 v + λ3 + v θ` at every speed; with Kp = 0 any
//! spacing at any speed (`equilibrium_spacing_m` gives the policy spacing).
//!
//! **Linearisation** from the partial derivatives at (h(v*), v*, dv = 0), mapped into
//! `δa = k1 (δh − λ2 δv) − k2 δv + k3 (δv_{i−1} − δv)`:
//! `∂a/∂h = Kp`, `∂a/∂v_{i−1} = Kv + 2 Kp λ1 v*`, `∂a/∂v_i = −Kv − Kp (2 λ1 v* + λ2)`, so
//! `k1 = Kp`, `k3 = Kv + 2 Kp λ1 v*`, `λ2 = λ2`, `k2 = 0` (λ2 is kept as the policy's time gap,
//! which makes k2 exactly 0; the split between k2 and k1 λ2 is otherwise free).
//!
//! **Scenario** (`"type": "acc"`), sampled in this order: `kv`, `kp` (≥ 0), `lambda1` (≥ 0,
//! default 0), `lambda2_s` (≥ 0, default 1.125 s), `lambda3_m` (≥ 0, default the predecessor's
//! length + 2 m, which draws nothing), `comm_delay_s` (≥ 0, default 0). The equilibrium spacing
//! at v* must exceed the predecessor's length, and with Kp > 0 so must λ3 (the spacing it
//! steers towards at standstill; docs/format.md §7).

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
use crate::sampling::{check_fields, check_shapes, draw_fields, Field, SampleContext};
use crate::split_delay_gains::SplitDelayGains;

/// One ACC vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccParams {
    /// Relative-speed gain Kv, 1/s.
    pub kv: f64,
    /// Spacing-error gain Kp, 1/s².
    pub kp: f64,
    /// Closing-speed term of the spacing policy λ1, s²/m.
    pub lambda1: f64,
    /// Time gap of the spacing policy λ2, s.
    pub lambda2_s: f64,
    /// Standstill spacing λ3, m (front to front).
    pub lambda3_m: f64,
    /// Age of the predecessor's data, s.
    pub comm_delay_s: f64,
}

impl AccParams {
    /// Desired spacing of eq. 3, `λ1 (v² − v_{i−1}²) + λ2 v + λ3`, m.
    #[inline]
    pub fn desired_spacing_m(&self, speed_mps: f64, leader_speed_mps: f64) -> f64 {
        self.lambda1 * (speed_mps * speed_mps - leader_speed_mps * leader_speed_mps)
            + self.lambda2_s * speed_mps
            + self.lambda3_m
    }

    /// `λ2 v + λ3 + v θ`, m.
    pub fn policy_spacing_m(&self, speed_mps: f64) -> f64 {
        (self.lambda2_s + self.comm_delay_s) * speed_mps + self.lambda3_m
    }
}

impl CarFollowing for AccParams {
    /// `Kv dv + Kp (h − h_des)`, m/s² (eq. 1 as read above).
    #[inline]
    fn accel_mps2(&self, _ov: &OptimalVelocity, obs: Observation) -> f64 {
        let h_des = self.desired_spacing_m(obs.speed_mps, obs.leader_speed_mps());
        self.kv * obs.dv_mps + self.kp * (obs.spacing_m - h_des)
    }

    /// Own inputs current, the predecessor's `comm_delay_s` old.
    fn input_delays(&self) -> InputDelays {
        InputDelays {
            own_s: 0.0,
            predecessor_s: self.comm_delay_s,
        }
    }

    /// Equilibrium spacing at `speed_mps`: the policy spacing, m (any speed).
    fn equilibrium_spacing_m(
        &self,
        _ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        Ok(self.policy_spacing_m(speed_mps))
    }

    /// Gains about v* (module docs); own inputs current, predecessor's `comm_delay_s` old.
    fn linearise(
        &self,
        _ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        Ok(SplitDelayGains {
            gains: LinearGains {
                k1: self.kp,
                k2: 0.0,
                k3: self.kv + 2.0 * self.kp * self.lambda1 * v_star_mps,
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
        if self.kp > 0.0 {
            let (me, ov) = (*self, *ov);
            SteadyStates::Curve(SpacingCurve::new(
                (f64::NEG_INFINITY, f64::INFINITY),
                move |v| me.equilibrium_spacing_m(&ov, v),
            ))
        } else {
            SteadyStates::AnySpacing { speed_mps: None }
        }
    }
}

/// The ACC fields shared by `acc`, `cacc` and `cacc_multi` (built from a form by
/// [`acc_fields!`]); [`AccFields::draw`] draws them in the order `kv, kp, lambda1, lambda2_s,
/// lambda3_m`, then `ka` when given, then `comm_delay_s`, and returns the ACC with its ka (0
/// when absent).
pub(crate) struct AccFields<'a> {
    pub kv: &'a ParamSpec,
    pub kp: &'a ParamSpec,
    pub lambda1: &'a ParamSpec,
    pub lambda2_s: &'a ParamSpec,
    /// None: the predecessor's length + 2 m.
    pub lambda3_m: Option<&'a ParamSpec>,
    pub ka: Option<&'a ParamSpec>,
    pub comm_delay_s: &'a ParamSpec,
}

/// The [`AccFields`] of a scenario form of the ACC family, whose fields have the ACC's names;
/// `ka` is its feed-forward gain's field, if it has one.
macro_rules! acc_fields {
    ($spec:expr, ka: $ka:expr) => {
        $crate::cav::acc::AccFields {
            kv: &$spec.kv,
            kp: &$spec.kp,
            lambda1: &$spec.lambda1,
            lambda2_s: &$spec.lambda2_s,
            lambda3_m: $spec.lambda3_m.as_ref(),
            ka: $ka,
            comm_delay_s: &$spec.comm_delay_s,
        }
    };
}
pub(crate) use acc_fields;

impl AccFields<'_> {
    /// The order [`AccFields::draw`] draws them in, without `ka`.
    pub(crate) const ORDER: &'static [&'static str] = &[
        "kv",
        "kp",
        "lambda1",
        "lambda2_s",
        "lambda3_m",
        "comm_delay_s",
    ];

    /// The order [`AccFields::draw`] draws them in, with `ka`.
    pub(crate) const ORDER_WITH_KA: &'static [&'static str] = &[
        "kv",
        "kp",
        "lambda1",
        "lambda2_s",
        "lambda3_m",
        "ka",
        "comm_delay_s",
    ];

    /// The gains before λ3 and the fields after it, in the order they are drawn.
    fn head_and_tail(&self) -> ([Field<'_>; 4], Vec<Field<'_>>) {
        let head = [
            ("kv", self.kv, Rule::NonNegative),
            ("kp", self.kp, Rule::NonNegative),
            ("lambda1", self.lambda1, Rule::NonNegative),
            ("lambda2_s", self.lambda2_s, Rule::NonNegative),
        ];
        let mut tail = Vec::with_capacity(2);
        if let Some(ka) = self.ka {
            tail.push(("ka", ka, Rule::NonNegative));
        }
        tail.push(("comm_delay_s", self.comm_delay_s, Rule::NonNegative));
        (head, tail)
    }

    /// The shapes: the gains, `ka`, `comm_delay_s`, then λ3.
    pub(crate) fn check(&self, count: usize) -> Result<(), ParamError> {
        let (head, tail) = self.head_and_tail();
        check_fields(count, &head)?;
        check_fields(count, &tail)?;
        check_shapes(count, &[("lambda3_m", &self.lambda3_m)])
    }

    /// Vehicle `j`'s ACC and ka, with its standstill and policy spacings checked.
    pub(crate) fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<(AccParams, f64), ParamError> {
        let (head, tail) = self.head_and_tail();
        let [kv, kp, lambda1, lambda2_s] = draw_fields(&head, j, rng)?;
        let lambda3_m = lambda3_value(self.lambda3_m, j, rng, ctx)?;
        let mut y = [0.0; 2];
        for (slot, (name, spec, rule)) in y.iter_mut().zip(&tail) {
            *slot = spec.value(name, j, *rule, rng)?;
        }
        let (ka, comm_delay_s) = if self.ka.is_some() {
            (y[0], y[1])
        } else {
            (0.0, y[0])
        };
        let p = AccParams {
            kv,
            kp,
            lambda1,
            lambda2_s,
            lambda3_m,
            comm_delay_s,
        };
        check_standstill_spacing(self.lambda3_m, j, lambda3_m, ("kp", p.kp), ctx)?;
        check_policy_spacing(self.lambda3_m, j, p.policy_spacing_m(ctx.v_star_mps), ctx)?;
        Ok((p, ka))
    }
}

/// Scenario form of ACC (`"type": "acc"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AccSpec {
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
    /// Age of the predecessor's data, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub comm_delay_s: ParamSpec,
}

impl ModelSpec for AccSpec {
    type Params = AccParams;

    const SAMPLING_ORDER: &'static [&'static str] = AccFields::ORDER;

    fn check(&self, count: usize) -> Result<(), ParamError> {
        acc_fields!(self, ka: None).check(count)
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<AccParams, ParamError> {
        Ok(acc_fields!(self, ka: None).draw(j, rng, ctx)?.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn hand_acc() -> AccParams {
        AccParams {
            kv: 0.4,
            kp: 0.1,
            lambda1: 0.01,
            lambda2_s: 1.125,
            lambda3_m: 7.0,
            comm_delay_s: 0.0,
        }
    }

    #[test]
    fn acceleration_by_hand() {
        // v = 20, leader 18 (dv = −2), h = 35:
        // h_des = 0.01 (400 − 324) + 1.125 · 20 + 7 = 0.76 + 22.5 + 7 = 30.26
        // a = 0.4 · (−2) + 0.1 · (35 − 30.26) = −0.8 + 0.474 = −0.326
        let obs = Observation::new(35.0, 5.0, 20.0, -2.0, 0.0);
        assert!((hand_acc().accel_mps2(&OptimalVelocity::default(), obs) + 0.326).abs() < 1e-14);
    }

    #[test]
    fn gains_by_hand() {
        // At v* = 20: k1 = 0.1, k3 = 0.4 + 2 · 0.1 · 0.01 · 20 = 0.44, k2 = 0, λ2 = 1.125
        let split = hand_acc()
            .linearise(&OptimalVelocity::default(), 20.0)
            .unwrap();
        assert_eq!(split.predecessor_delay_s, 0.0);
        let g = split.single_delay().unwrap();
        assert_eq!((g.k1, g.k2, g.lambda2_s, g.ka), (0.1, 0.0, 1.125, 0.0));
        assert!((g.k3 - 0.44).abs() < 1e-15);
    }
}
