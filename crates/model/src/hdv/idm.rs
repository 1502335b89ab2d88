//! Intelligent driver model: Treiber, Hennecke & Helbing (2000), Phys. Rev. E 62, 1805, in the
//! standard form of Treiber & Kesting, *Traffic Flow Dynamics* (2013) §11.3 — the form of
//! SUMO's `MSCFModel_IDM` — plus a perception–reaction delay τ.
//!
//! ```text
//! a_i(t) = a [1 − (v/v0)^δ − (s*(v, dv) / s)²]                  all inputs seen τ late
//! s*(v, dv) = s0 + max(0, v T − v dv / (2 √(a b)))               (−dv = v − v_{i−1}, closing)
//! ```
//!
//! `s` is the **gap** (bumper to bumper, `Observation::gap_m`), unlike the OV models. Units:
//! v0 m/s, T s, a and b m/s², s0 m, δ dimensionless, τ s. A negative seen speed counts as 0 in
//! the free-road term, so a non-integer δ never meets a negative base. The gap must stay > 0:
//! at 0 the interaction term is infinite (the runner stops at a collision first).
//!
//! **Delayed inputs:** all of them (gap, own speed, speed difference), τ late.
//!
//! **Equilibrium:** for 0 ≤ v < v0, gap `s_e(v) = (s0 + v T) / sqrt(1 − (v/v0)^δ)`, spacing
//! `s_e(v) + length_{i−1}`.
//!
//! **Linearisation** about (s_e, v*), from the analytic partial derivatives mapped into
//! `δa = k1 δh − (k2 + k3) δv + k3 δv_{i−1}` with λ2 = 0 (`s* = s0 + v* T` there):
//! ```text
//! k1 = ∂a/∂s        = 2 a s*² / s_e³
//! k3 = ∂a/∂v_{i−1}  = a s* v* / (s_e² √(a b))
//! k2 = −∂a/∂v − k3  = a [(δ/v0)(v*/v0)^(δ−1) + 2 s* T / s_e²]
//! ```
//! (uses the branch `vT − v dv/(2√(ab)) > 0`, which holds at any v* > 0 with T > 0).
//!
//! **Scenario** (`"type": "idm"`), sampled in this order, with defaults from Treiber & Kesting's
//! highway set: `v0_mps` (> 0, default 120 km/h = 33.333 m/s; must exceed v*),
//! `time_headway_s` (≥ 0, 1.0), `a_mps2` (> 0, 1.0), `b_mps2` (> 0, 1.5), `s0_m` (≥ 0, 2.0),
//! `delta` (> 0, 4), `tau_s` (≥ 0, 0; no `c_over_alpha`: IDM has no α).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::{SpacingCurve, SteadyStates};
use crate::error::{Location, ModelError, ParamError, ParamProblem};
use crate::linear_gains::LinearGains;
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::{ParamSpec, Rule};
use crate::sampling::{check_fields, check_no_overlap, draw_fields, Field, SampleContext};
use crate::split_delay_gains::SplitDelayGains;

/// One IDM driver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdmParams {
    /// Desired speed v0, m/s.
    pub v0_mps: f64,
    /// Desired time headway T, s.
    pub time_headway_s: f64,
    /// Maximum acceleration a, m/s².
    pub a_mps2: f64,
    /// Comfortable deceleration b, m/s² (positive).
    pub b_mps2: f64,
    /// Minimum gap s0, m.
    pub s0_m: f64,
    /// Acceleration exponent δ.
    pub delta: f64,
    /// Perception–reaction delay on every input, s.
    pub tau_s: f64,
    /// Length of the vehicle ahead, m (IDM works on the gap; its equilibrium spacing needs it).
    pub leader_length_m: f64,
}

impl IdmParams {
    /// `(v/v0)^δ` with v clipped at 0; δ = 4 (the usual value) avoids `powf`.
    #[inline]
    fn free_road_term(&self, speed_mps: f64) -> f64 {
        let r = speed_mps.max(0.0) / self.v0_mps;
        if self.delta == 4.0 {
            let r2 = r * r;
            r2 * r2
        } else {
            r.powf(self.delta)
        }
    }

    /// Desired gap `s* = s0 + max(0, v T − v dv / (2 √(a b)))`, m.
    #[inline]
    pub fn desired_gap_m(&self, speed_mps: f64, dv_mps: f64) -> f64 {
        let v = speed_mps;
        let dynamic =
            v * self.time_headway_s - v * dv_mps / (2.0 * (self.a_mps2 * self.b_mps2).sqrt());
        self.s0_m + dynamic.max(0.0)
    }

    /// Equilibrium gap `s_e(v) = (s0 + v T) / sqrt(1 − (v/v0)^δ)`, m, for 0 ≤ v < v0.
    pub fn equilibrium_gap_m(&self, speed_mps: f64) -> Result<f64, ModelError> {
        if !(speed_mps >= 0.0 && speed_mps < self.v0_mps) {
            return Err(ModelError::SpeedOutsideIdmRange {
                speed_mps,
                v0_mps: self.v0_mps,
            });
        }
        let free = 1.0 - self.free_road_term(speed_mps);
        Ok((self.s0_m + speed_mps * self.time_headway_s) / free.sqrt())
    }
}

impl CarFollowing for IdmParams {
    /// `a [1 − (v/v0)^δ − (s*/s)²]`, m/s², from what the driver sees (τ old); `s` = gap.
    #[inline]
    fn accel_mps2(&self, _ov: &OptimalVelocity, obs: Observation) -> f64 {
        let r = self.desired_gap_m(obs.speed_mps, obs.dv_mps) / obs.gap_m;
        self.a_mps2 * (1.0 - self.free_road_term(obs.speed_mps) - r * r)
    }

    /// Every input τ late.
    fn input_delays(&self) -> InputDelays {
        InputDelays::uniform(self.tau_s)
    }

    /// Equilibrium spacing `s_e(v) + length_{i−1}`, m.
    fn equilibrium_spacing_m(
        &self,
        _ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        Ok(self.equilibrium_gap_m(speed_mps)? + self.leader_length_m)
    }

    /// Gains about the equilibrium at `v_star_mps` from the analytic partial derivatives
    /// (module docs); λ2 = 0, ka = 0, τ on every input.
    fn linearise(
        &self,
        _ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        let s = self.equilibrium_gap_m(v_star_mps)?;
        let v = v_star_mps;
        let (a, t) = (self.a_mps2, self.time_headway_s);
        let s_star = self.s0_m + v * t;
        let k1 = 2.0 * a * s_star * s_star / (s * s * s);
        let k3 = a * s_star * v / (s * s * (a * self.b_mps2).sqrt());
        // d/dv (v/v0)^δ; at v* = 0 its limit: 0 for δ > 1, 1/v0 for δ = 1, ∞ for δ < 1.
        let free_slope = if v > 0.0 {
            self.delta / self.v0_mps * (v / self.v0_mps).powf(self.delta - 1.0)
        } else if self.delta > 1.0 {
            0.0
        } else if self.delta == 1.0 {
            1.0 / self.v0_mps
        } else {
            f64::INFINITY
        };
        let k2 = a * (free_slope + 2.0 * s_star * t / (s * s));
        Ok(LinearGains {
            k1,
            k2,
            k3,
            lambda2_s: 0.0,
            tau_s: self.tau_s,
            ka: 0.0,
            actuator_lag_s: 0.0,
        }
        .into())
    }

    /// Equilibria: one spacing per speed in [0, v0).
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        let (me, ov) = (*self, *ov);
        SteadyStates::Curve(SpacingCurve::new((0.0, self.v0_mps), move |v| {
            me.equilibrium_spacing_m(&ov, v)
        }))
    }

    /// When every driver of the run has δ = 4: [`Self::accel_mps2_vectorised`] then skips the
    /// test of δ (with it, a vectorised loop computes the `powf` for every driver).
    fn vectorises(run: &[Self]) -> bool {
        run.iter().all(|p| p.delta == 4.0)
    }

    /// `accel_mps2` for δ = 4, without the test of δ, so that a loop over drivers
    /// vectorises. The same operations in the same order, so the same bits; for δ ≠ 4 it is
    /// wrong.
    #[inline]
    fn accel_mps2_vectorised(&self, _ov: &OptimalVelocity, obs: Observation) -> f64 {
        debug_assert!(self.delta == 4.0);
        let r = self.desired_gap_m(obs.speed_mps, obs.dv_mps) / obs.gap_m;
        let q = obs.speed_mps.max(0.0) / self.v0_mps;
        let q2 = q * q;
        self.a_mps2 * (1.0 - q2 * q2 - r * r)
    }
}

fn default_v0() -> ParamSpec {
    ParamSpec::Number(120.0 / 3.6)
}
fn default_time_headway() -> ParamSpec {
    ParamSpec::Number(1.0)
}
fn default_a() -> ParamSpec {
    ParamSpec::Number(1.0)
}
fn default_b() -> ParamSpec {
    ParamSpec::Number(1.5)
}
fn default_s0() -> ParamSpec {
    ParamSpec::Number(2.0)
}
fn default_delta() -> ParamSpec {
    ParamSpec::Number(4.0)
}
fn default_zero() -> ParamSpec {
    ParamSpec::Number(0.0)
}

/// Scenario form of the IDM (`"type": "idm"`), docs/format.md §3; every field optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IdmSpec {
    /// v0, m/s (> 0 and above v*; default 120 km/h).
    #[serde(default = "default_v0")]
    pub v0_mps: ParamSpec,
    /// T, s (≥ 0; default 1).
    #[serde(default = "default_time_headway")]
    pub time_headway_s: ParamSpec,
    /// a, m/s² (> 0; default 1).
    #[serde(default = "default_a")]
    pub a_mps2: ParamSpec,
    /// b, m/s² (> 0; default 1.5).
    #[serde(default = "default_b")]
    pub b_mps2: ParamSpec,
    /// s0, m (≥ 0; default 2).
    #[serde(default = "default_s0")]
    pub s0_m: ParamSpec,
    /// δ (> 0; default 4).
    #[serde(default = "default_delta")]
    pub delta: ParamSpec,
    /// τ, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub tau_s: ParamSpec,
}

impl ModelSpec for IdmSpec {
    type Params = IdmParams;

    const SAMPLING_ORDER: &'static [&'static str] = &[
        "v0_mps",
        "time_headway_s",
        "a_mps2",
        "b_mps2",
        "s0_m",
        "delta",
        "tau_s",
    ];

    fn check(&self, count: usize) -> Result<(), ParamError> {
        check_fields(count, &self.fields())
    }

    /// Each driver must have an equilibrium at the reference v* (v* < v0) with a gap > 0.
    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<IdmParams, ParamError> {
        let [v0_mps, time_headway_s, a_mps2, b_mps2, s0_m, delta, tau_s] =
            draw_fields(&self.fields(), j, rng)?;
        let p = IdmParams {
            v0_mps,
            time_headway_s,
            a_mps2,
            b_mps2,
            s0_m,
            delta,
            tau_s,
            leader_length_m: ctx.leader_length_m(j),
        };
        let spacing = p
            .equilibrium_spacing_m(&ctx.ov, ctx.v_star_mps)
            .map_err(|e| ParamError {
                field: "v0_mps",
                location: crate::sampling::location_of(&self.v0_mps, j),
                problem: ParamProblem::NoEquilibrium(e),
            })?;
        let location = match crate::sampling::location_of(&self.s0_m, j) {
            Location::Whole => Location::Draw(j),
            l => l,
        };
        check_no_overlap("s0_m", location, spacing, p.leader_length_m)?;
        Ok(p)
    }
}

impl IdmSpec {
    /// The fields, in the order they are drawn.
    fn fields(&self) -> [Field<'_>; 7] {
        [
            ("v0_mps", &self.v0_mps, Rule::Positive),
            ("time_headway_s", &self.time_headway_s, Rule::NonNegative),
            ("a_mps2", &self.a_mps2, Rule::Positive),
            ("b_mps2", &self.b_mps2, Rule::Positive),
            ("s0_m", &self.s0_m, Rule::NonNegative),
            ("delta", &self.delta, Rule::Positive),
            ("tau_s", &self.tau_s, Rule::NonNegative),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// V, which the IDM does not read.
    fn ov() -> OptimalVelocity {
        OptimalVelocity::default()
    }

    fn hand_driver() -> IdmParams {
        IdmParams {
            v0_mps: 20.0,
            time_headway_s: 1.0,
            a_mps2: 1.0,
            b_mps2: 1.0,
            s0_m: 2.0,
            delta: 4.0,
            tau_s: 0.5,
            leader_length_m: 5.0,
        }
    }

    #[test]
    fn acceleration_by_hand() {
        let p = hand_driver();
        // v = 10, closing at 2 m/s (dv = −2), gap 20; 2√(ab) = 2.
        // s* = 2 + max(0, 10·1 + 10·2/2) = 22; (v/v0)^4 = 0.0625; (22/20)² = 1.21
        // a = 1 − 0.0625 − 1.21 = −0.2725
        let obs = Observation::new(25.0, 5.0, 10.0, -2.0, 0.0);
        assert!((p.accel_mps2(&ov(), obs) + 0.2725).abs() < 1e-14);
        // Leader 20 m/s faster: 10 − 10·20/2 = −90 → max gives 0; s* = 2; (2/20)² = 0.01
        // a = 1 − 0.0625 − 0.01 = 0.9275
        let obs = Observation::new(25.0, 5.0, 10.0, 20.0, 0.0);
        assert!((p.accel_mps2(&ov(), obs) - 0.9275).abs() < 1e-14);
        // Same with δ = 2 through powf: (0.5)² = 0.25 → a = 1 − 0.25 − 0.01 = 0.74
        let p2 = IdmParams { delta: 2.0, ..p };
        assert!((p2.accel_mps2(&ov(), obs) - 0.74).abs() < 1e-14);
    }

    #[test]
    fn equilibrium_by_hand() {
        let p = hand_driver();
        // v = 10: s_e = (2 + 10) / sqrt(1 − 0.0625) = 12 / 0.9682458365518543
        let s_e = p.equilibrium_gap_m(10.0).unwrap();
        assert!((s_e - 12.0 / 0.9375_f64.sqrt()).abs() < 1e-12);
        assert!((p.equilibrium_spacing_m(&ov(), 10.0).unwrap() - s_e - 5.0).abs() < 1e-12);
        // Zero acceleration there.
        let obs = Observation::new(s_e + 5.0, 5.0, 10.0, 0.0, 0.0);
        assert!(p.accel_mps2(&ov(), obs).abs() < 1e-14);
        assert!(matches!(
            p.equilibrium_gap_m(20.0),
            Err(ModelError::SpeedOutsideIdmRange { .. })
        ));
        assert!(p.equilibrium_gap_m(-0.1).is_err());
    }
}
