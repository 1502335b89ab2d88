//! The imperfections as the scenario file writes them (`model.noise`, `v2v`, `perception`):
//! their serde types and schema, converted to the plain data the simulation core takes.

use serde::{Deserialize, Serialize};

/// An Ornstein–Uhlenbeck acceleration noise (docs/format.md §7 `{"ou": {...}}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OuNoise {
    /// Stationary standard deviation σ, m/s² (> 0).
    pub sd_mps2: f64,
    /// Correlation time θ, s (> 0): the autocorrelation is `e^{−|Δt|/θ}`.
    pub correlation_s: f64,
}

impl From<OuNoise> for stopgo_sim::OuNoise {
    fn from(n: OuNoise) -> Self {
        stopgo_sim::OuNoise {
            sd_mps2: n.sd_mps2,
            correlation_s: n.correlation_s,
        }
    }
}

/// How messages are lost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LossModel {
    /// Each message lost independently with probability `p`.
    Bernoulli {
        /// Loss probability per message, in [0, 1].
        p: f64,
    },
    /// Gilbert–Elliott two-state channel (Gilbert 1960, Elliott 1963): a Markov chain of a
    /// good and a bad state, stepped once per message, each state losing messages with its
    /// own probability. Stationary loss rate `π_b·loss_bad + (1 − π_b)·loss_good`,
    /// `π_b = p_good_to_bad / (p_good_to_bad + p_bad_to_good)`; mean bad spell
    /// `1 / p_bad_to_good` messages.
    GilbertElliott {
        /// Probability of going from good to bad after a message, in [0, 1].
        p_good_to_bad: f64,
        /// Probability of going from bad to good after a message, in [0, 1].
        p_bad_to_good: f64,
        /// Loss probability in the good state, in [0, 1] (default 0).
        #[serde(default)]
        loss_good: f64,
        /// Loss probability in the bad state, in [0, 1] (default 1).
        #[serde(default = "one")]
        loss_bad: f64,
    },
}

fn one() -> f64 {
    1.0
}

impl LossModel {
    /// The probabilities, named as in the file, for the checks.
    pub fn probabilities(&self) -> Vec<(&'static str, f64)> {
        stopgo_sim::LossModel::from(*self).probabilities()
    }
}

impl From<LossModel> for stopgo_sim::LossModel {
    fn from(l: LossModel) -> Self {
        match l {
            LossModel::Bernoulli { p } => stopgo_sim::LossModel::Bernoulli { p },
            LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            } => stopgo_sim::LossModel::GilbertElliott {
                p_good_to_bad,
                p_bad_to_good,
                loss_good,
                loss_bad,
            },
        }
    }
}

/// A CACC group's V2V link (`vehicles[].v2v`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct V2vLink {
    /// Messages per second from the predecessor (> 0).
    pub rate_hz: f64,
    /// How messages are lost (default: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss: Option<LossModel>,
    /// Falls back to the ACC law when no message has arrived for longer than this, s (≥ 0;
    /// default: never).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeout_s: Option<f64>,
}

impl From<V2vLink> for stopgo_sim::V2vLink {
    fn from(l: V2vLink) -> Self {
        stopgo_sim::V2vLink {
            rate_hz: l.rate_hz,
            loss: l.loss.map(Into::into),
            timeout_s: l.timeout_s,
        }
    }
}

/// What filters a CAV's gap and relative-speed measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum PerceptionFilter {
    /// The law reads the held measurements.
    #[default]
    None,
    /// A constant-velocity Kalman filter of `[gap, relative speed]`, run at each update.
    Kalman {
        /// The sd of the predecessor's acceleration relative to the CAV the filter assumes,
        /// m/s² (> 0): larger trusts the measurements more.
        accel_sd_mps2: f64,
    },
}

impl From<PerceptionFilter> for stopgo_sim::PerceptionFilter {
    fn from(f: PerceptionFilter) -> Self {
        match f {
            PerceptionFilter::None => stopgo_sim::PerceptionFilter::None,
            PerceptionFilter::Kalman { accel_sd_mps2 } => {
                stopgo_sim::PerceptionFilter::Kalman { accel_sd_mps2 }
            }
        }
    }
}

/// A CAV group's sensors (`vehicles[].perception`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Perception {
    /// Measurements per second (> 0); held between updates. Above 1/dt it runs at 1/dt.
    pub rate_hz: f64,
    /// Sd of the gap measurement's noise, m (≥ 0; default 0).
    #[serde(default)]
    pub gap_sd_m: f64,
    /// Sd of the relative-speed measurement's noise, m/s (≥ 0; default 0).
    #[serde(default)]
    pub relative_speed_sd_mps: f64,
    /// Sd of the own-speed measurement's noise, m/s (≥ 0; default 0).
    #[serde(default)]
    pub speed_sd_mps: f64,
    /// `"none"` (default) or `{"kalman": {"accel_sd_mps2": σ}}`; the filter needs both the
    /// gap's and the relative speed's sd > 0.
    #[serde(default)]
    pub filter: PerceptionFilter,
}

impl From<Perception> for stopgo_sim::Perception {
    fn from(p: Perception) -> Self {
        stopgo_sim::Perception {
            rate_hz: p.rate_hz,
            gap_sd_m: p.gap_sd_m,
            relative_speed_sd_mps: p.relative_speed_sd_mps,
            speed_sd_mps: p.speed_sd_mps,
            filter: p.filter.into(),
        }
    }
}
