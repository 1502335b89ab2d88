//! Multi-predecessor CACC, the paper's eq. 5 (after Wilmink et al. 2007): the ACC plus the mean
//! relative speed of the n − 1 pairs ahead of the direct predecessor.
//!
//! ```text
//! a_i = Kv (v_{i−1} − v_i) + Kp (h − h_des) + Kv/(n−1) Σ_{k=i−n+1}^{i−1} (v_{k−1} − v_k)
//!       [+ Ka a_{i−1}]
//!     = ACC + Kv/(n−1) (v_{i−n} − v_{i−1})                      (the sum telescopes)
//! ```
//!
//! **Readings:** the relative speeds take the sign of eq. 1 as read in `acc.rs`
//! (`v_{k−1} − v_k`, predecessor minus follower; the paper prints the reverse, which is
//! positive feedback). With n = 1 the sum is empty and Kv/(n−1) is not needed: the controller
//! is the ACC (or CACC). Eq. 5 has no Ka term; `ka` (default 0) adds eq. 4's feed-forward.
//!
//! **Delayed inputs:** own speed and position current; all data from vehicles ahead (the direct
//! predecessor's position, speed, acceleration, and the speed of vehicle i − n)
//! `comm_delay_s` old. The runner supplies v_{i−n} ([`Observation::speed_n_ahead_mps`]);
//! with fewer than n vehicles ahead (the head of an open-road platoon) it should pass the
//! furthest one's (the leader's): the sum then runs over the pairs that exist, still over n − 1.
//!
//! **Equilibria:** the ACC's (all speeds equal in steady motion).
//! **Linearisation:** with n = 1, the CACC's; with n > 1 the vehicle reacts to vehicle i − n,
//! which has no single-predecessor transfer function: [`ModelError::MultiPredecessor`].
//!
//! **Scenario** (`"type": "cacc_multi"`), sampled in this order: `kv`, `kp`, `lambda1`
//! (default 0), `lambda2_s` (default 1.125 s), `lambda3_m` (default the predecessor's length +
//! 2 m), `ka` (default 0), `comm_delay_s` (default 0), all ≥ 0; `predecessors` (an integer
//! n ≥ 1, not sampled); the checks of `acc` (λ3 against the direct predecessor's length).

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::acc::{acc_fields, AccFields};
use super::cacc::CaccParams;
use super::{default_lambda2, default_zero};
use crate::car_following::{CarFollowing, ModelSpec};
use crate::equilibrium::SteadyStates;
use crate::error::{Location, ModelError, ParamError, ParamProblem};
use crate::observation::{InputDelays, Observation};
use crate::ov::OptimalVelocity;
use crate::param_spec::ParamSpec;
use crate::sampling::SampleContext;
use crate::split_delay_gains::SplitDelayGains;

/// One multi-predecessor CACC vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaccMultiParams {
    /// The CACC part (eq. 4; `ka` = 0 for eq. 5 as printed).
    pub cacc: CaccParams,
    /// n, the number of vehicles ahead it listens to (≥ 1).
    pub predecessors: u32,
}

impl CarFollowing for CaccMultiParams {
    const READS_LEADER_ACCEL: bool = true;

    /// `CACC + Kv/(n−1) (v_{i−n} − v_{i−1})`, m/s², with v_{i−n} =
    /// [`Observation::speed_n_ahead_mps`] as received (not read when n = 1).
    #[inline]
    fn accel_mps2(&self, ov: &OptimalVelocity, obs: Observation) -> f64 {
        let base = self.cacc.accel_mps2(ov, obs);
        if self.predecessors > 1 {
            let n_minus_1 = f64::from(self.predecessors - 1);
            base + self.cacc.acc.kv / n_minus_1 * (obs.speed_n_ahead_mps - obs.leader_speed_mps())
        } else {
            base
        }
    }

    /// Own inputs current, everything from ahead `comm_delay_s` old.
    fn input_delays(&self) -> InputDelays {
        self.cacc.input_delays()
    }

    /// Equilibrium spacing at `speed_mps` (the ACC's), m.
    fn equilibrium_spacing_m(
        &self,
        ov: &OptimalVelocity,
        speed_mps: f64,
    ) -> Result<f64, ModelError> {
        self.cacc.equilibrium_spacing_m(ov, speed_mps)
    }

    /// The CACC's gains when n = 1; [`ModelError::MultiPredecessor`] when n > 1.
    fn linearise(
        &self,
        ov: &OptimalVelocity,
        v_star_mps: f64,
    ) -> Result<SplitDelayGains, ModelError> {
        if self.predecessors > 1 {
            return Err(ModelError::MultiPredecessor {
                predecessors: self.predecessors,
            });
        }
        self.cacc.linearise(ov, v_star_mps)
    }

    /// Equilibria (the ACC's).
    fn steady_states(&self, ov: &OptimalVelocity) -> SteadyStates {
        self.cacc.steady_states(ov)
    }

    /// n: the runner supplies the speed of vehicle i − n.
    fn predecessors(&self) -> u32 {
        self.predecessors
    }
}

/// Scenario form of the multi-predecessor CACC (`"type": "cacc_multi"`), docs/format.md §3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaccMultiSpec {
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
    /// Ka (≥ 0; default 0: eq. 5 has none).
    #[serde(default = "default_zero")]
    pub ka: ParamSpec,
    /// n, vehicles ahead it listens to (≥ 1).
    pub predecessors: u32,
    /// Age of the data from ahead, s (≥ 0; default 0).
    #[serde(default = "default_zero")]
    pub comm_delay_s: ParamSpec,
}

impl ModelSpec for CaccMultiSpec {
    type Params = CaccMultiParams;

    const SAMPLING_ORDER: &'static [&'static str] = AccFields::ORDER_WITH_KA;

    fn check(&self, count: usize) -> Result<(), ParamError> {
        if self.predecessors == 0 {
            return Err(ParamError {
                field: "predecessors",
                location: Location::Whole,
                problem: ParamProblem::Invalid {
                    value: 0.0,
                    requirement: "must be an integer ≥ 1",
                },
            });
        }
        acc_fields!(self, ka: Some(&self.ka)).check(count)
    }

    fn draw(
        &self,
        j: usize,
        rng: &mut ChaCha8Rng,
        ctx: &SampleContext,
    ) -> Result<CaccMultiParams, ParamError> {
        let (acc, ka) = acc_fields!(self, ka: Some(&self.ka)).draw(j, rng, ctx)?;
        Ok(CaccMultiParams {
            cacc: CaccParams { acc, ka },
            predecessors: self.predecessors,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cav::acc::AccParams;

    fn hand(predecessors: u32) -> CaccMultiParams {
        CaccMultiParams {
            cacc: CaccParams {
                acc: AccParams {
                    kv: 0.4,
                    kp: 0.1,
                    lambda1: 0.01,
                    lambda2_s: 1.125,
                    lambda3_m: 7.0,
                    comm_delay_s: 0.0,
                },
                ka: 0.5,
            },
            predecessors,
        }
    }

    #[test]
    fn acceleration_by_hand() {
        // CACC part −0.826 (cacc.rs); n = 3, v_{i−3} = 16, v_{i−1} = 18:
        // + 0.4/2 · (16 − 18) = −0.4  →  −1.226
        let ov = OptimalVelocity::default();
        let obs = Observation::new(35.0, 5.0, 20.0, -2.0, -1.0);
        let far = |v: f64| obs.with_speed_n_ahead(v);
        assert!((hand(3).accel_mps2(&ov, far(16.0)) + 1.226).abs() < 1e-14);
        // The telescoped sum equals the printed one: pairs (i−3, i−2), (i−2, i−1) with
        // v_{i−2} = 17: (16 − 17) + (17 − 18) = −2, the same −2 as v_{i−3} − v_{i−1}.
        // n = 1 is the CACC itself; the far speed is ignored.
        assert!((hand(1).accel_mps2(&ov, far(123.0)) + 0.826).abs() < 1e-14);
    }

    #[test]
    fn several_predecessors_have_no_single_transfer_function() {
        let ov = OptimalVelocity::default();
        assert_eq!(
            hand(2).linearise(&ov, 20.0),
            Err(ModelError::MultiPredecessor { predecessors: 2 })
        );
        assert!(hand(1).linearise(&ov, 20.0).is_ok());
    }
}
