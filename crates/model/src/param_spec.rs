//! Parameter values of the scenario format (docs/format.md §3): a number, a per-vehicle list, or a
//! distribution; for `tau_s` also `{"c_over_alpha": c}`.
//!
//! ```text
//! 0.04                                              every vehicle of the group
//! [0.04, 0.041, …]                                  one per vehicle, exactly `count` items
//! {"normal": {"mean": m, "sd": s, "min": a?, "max": b?}}   resampled until inside [a, b]
//! {"uniform": {"min": a, "max": b}}
//! {"lognormal": {"mu": μ, "sigma": σ}}              exp(μ + σ z), z standard normal
//! {"c_over_alpha": c}                               tau_s only: τ_i = c / α_i, same driver
//! ```
//!
//! Deserialisation is hand-written so that a wrong shape says which forms are accepted (instead
//! of serde's bare "did not match any variant"). How values are drawn is in [`crate::sampling`].

use std::fmt;

use rand_chacha::ChaCha8Rng;
use schemars::JsonSchema;
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{Location, ParamError, ParamProblem};
use crate::sampling;

/// `{"mean", "sd", "min"?, "max"?}` of a normal distribution (sd, not variance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    /// Mean.
    pub mean: f64,
    /// Standard deviation, ≥ 0.
    pub sd: f64,
    /// Optional lower bound: draws below are redrawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Optional upper bound: draws above are redrawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// `{"min", "max"}` of a uniform distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UniformSpec {
    /// Lower end.
    pub min: f64,
    /// Upper end, ≥ min.
    pub max: f64,
}

/// `{"mu", "sigma"}` of a lognormal distribution: `exp(mu + sigma z)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LognormalSpec {
    /// Mean of the logarithm.
    pub mu: f64,
    /// Standard deviation of the logarithm, ≥ 0.
    pub sigma: f64,
}

/// A parameter value: one number, one per vehicle, or a distribution (docs/format.md §3).
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged, deny_unknown_fields)]
pub enum ParamSpec {
    /// The same value for every vehicle of the group.
    Number(f64),
    /// One value per vehicle, in order; exactly `count` items.
    List(Vec<f64>),
    /// `{"normal": {...}}`.
    Normal {
        /// The distribution.
        normal: NormalSpec,
    },
    /// `{"uniform": {...}}`.
    Uniform {
        /// The distribution.
        uniform: UniformSpec,
    },
    /// `{"lognormal": {...}}`.
    Lognormal {
        /// The distribution.
        lognormal: LognormalSpec,
    },
}

/// A delay value (`tau_s`): a [`ParamSpec`], or `{"c_over_alpha": c}` for τ_i = c / α_i.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(untagged, deny_unknown_fields)]
pub enum TauSpec {
    /// Any parameter value.
    Value(ParamSpec),
    /// τ_i = c / α_i with the same driver's α (the paper's τ ∝ 1/α); c is dimensionless
    /// (α in 1/s gives τ in s).
    COverAlpha {
        /// The constant c (dimensionless), ≥ 0.
        c_over_alpha: f64,
    },
}

/// The rule a field's values must obey.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite.
    Finite,
}

impl Rule {
    fn holds(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Rule::Positive => x > 0.0,
                Rule::NonNegative => x >= 0.0,
                Rule::Finite => true,
            }
    }

    fn requirement(self) -> &'static str {
        match self {
            Rule::Positive => "must be finite and > 0",
            Rule::NonNegative => "must be finite and ≥ 0",
            Rule::Finite => "must be finite",
        }
    }

    /// `Ok(x)` if the rule holds, else the error for `field` at `location`.
    pub(crate) fn check(
        self,
        field: &'static str,
        location: Location,
        x: f64,
    ) -> Result<f64, ParamError> {
        if self.holds(x) {
            Ok(x)
        } else {
            Err(ParamError {
                field,
                location,
                problem: ParamProblem::Invalid {
                    value: x,
                    requirement: self.requirement(),
                },
            })
        }
    }
}

impl From<f64> for ParamSpec {
    fn from(x: f64) -> Self {
        ParamSpec::Number(x)
    }
}

impl From<f64> for TauSpec {
    fn from(x: f64) -> Self {
        TauSpec::Value(ParamSpec::Number(x))
    }
}

impl From<ParamSpec> for TauSpec {
    fn from(p: ParamSpec) -> Self {
        TauSpec::Value(p)
    }
}

fn bad_distribution(field: &'static str, msg: String) -> ParamError {
    ParamError {
        field,
        location: Location::Whole,
        problem: ParamProblem::BadDistribution(msg),
    }
}

impl ParamSpec {
    /// Checks the shape before anything is drawn: a list has `count` items; a distribution's
    /// settings are finite with sd, sigma ≥ 0 and min ≤ max.
    pub fn check(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        let finite = |name: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(bad_distribution(
                    field,
                    format!("{name} must be finite, got {x}"),
                ))
            }
        };
        match self {
            ParamSpec::Number(_) => Ok(()),
            ParamSpec::List(items) if items.len() != count => Err(ParamError {
                field,
                location: Location::Whole,
                problem: ParamProblem::ListLength {
                    got: items.len(),
                    expected: count,
                },
            }),
            ParamSpec::List(_) => Ok(()),
            ParamSpec::Normal { normal: n } => {
                finite("normal mean", n.mean)?;
                finite("normal sd", n.sd)?;
                if n.sd < 0.0 {
                    return Err(bad_distribution(
                        field,
                        format!("normal sd must be ≥ 0, got {}", n.sd),
                    ));
                }
                if let Some(min) = n.min {
                    finite("normal min", min)?;
                }
                if let Some(max) = n.max {
                    finite("normal max", max)?;
                }
                if let (Some(min), Some(max)) = (n.min, n.max) {
                    if min > max {
                        return Err(bad_distribution(
                            field,
                            format!("normal min {min} exceeds max {max}"),
                        ));
                    }
                }
                Ok(())
            }
            ParamSpec::Uniform { uniform: u } => {
                finite("uniform min", u.min)?;
                finite("uniform max", u.max)?;
                if u.min > u.max {
                    return Err(bad_distribution(
                        field,
                        format!("uniform min {} exceeds max {}", u.min, u.max),
                    ));
                }
                Ok(())
            }
            ParamSpec::Lognormal { lognormal: l } => {
                finite("lognormal mu", l.mu)?;
                finite("lognormal sigma", l.sigma)?;
                if l.sigma < 0.0 {
                    return Err(bad_distribution(
                        field,
                        format!("lognormal sigma must be ≥ 0, got {}", l.sigma),
                    ));
                }
                Ok(())
            }
        }
    }

    /// The value for vehicle `vehicle` of the group, checked against `rule`. Numbers and lists
    /// draw nothing from `rng`; distributions draw as [`crate::sampling`] documents. Call
    /// [`Self::check`] first (a list shorter than `vehicle` is reported, not indexed).
    pub fn value(
        &self,
        field: &'static str,
        vehicle: usize,
        rule: Rule,
        rng: &mut ChaCha8Rng,
    ) -> Result<f64, ParamError> {
        let (x, location) = match self {
            ParamSpec::Number(x) => (*x, Location::Whole),
            ParamSpec::List(items) => match items.get(vehicle) {
                Some(x) => (*x, Location::ListItem(vehicle)),
                None => {
                    return Err(ParamError {
                        field,
                        location: Location::Whole,
                        problem: ParamProblem::ListLength {
                            got: items.len(),
                            expected: vehicle + 1,
                        },
                    })
                }
            },
            ParamSpec::Normal { normal: n } => {
                let min = n.min.unwrap_or(f64::NEG_INFINITY);
                let max = n.max.unwrap_or(f64::INFINITY);
                let x =
                    sampling::bounded_normal(rng, n.mean, n.sd, min, max).ok_or(ParamError {
                        field,
                        location: Location::Draw(vehicle),
                        problem: ParamProblem::HopelessBounds {
                            min,
                            max,
                            tries: sampling::MAX_NORMAL_TRIES,
                        },
                    })?;
                (x, Location::Draw(vehicle))
            }
            ParamSpec::Uniform { uniform: u } => (
                sampling::uniform(rng, u.min, u.max),
                Location::Draw(vehicle),
            ),
            ParamSpec::Lognormal { lognormal: l } => (
                sampling::lognormal(rng, l.mu, l.sigma),
                Location::Draw(vehicle),
            ),
        };
        rule.check(field, location, x)
    }
}

impl TauSpec {
    /// Shape check, as [`ParamSpec::check`]; `c` of `c_over_alpha` must be finite and ≥ 0.
    pub fn check(&self, field: &'static str, count: usize) -> Result<(), ParamError> {
        match self {
            TauSpec::Value(p) => p.check(field, count),
            TauSpec::COverAlpha { c_over_alpha } => Rule::NonNegative
                .check(field, Location::Whole, *c_over_alpha)
                .map(|_| ()),
        }
    }

    /// The delay of vehicle `vehicle`, ≥ 0. `alpha_per_s` is that driver's sensitivity (already
    /// drawn), or `None` for a model without one, where `c_over_alpha` is an error.
    pub fn value(
        &self,
        field: &'static str,
        vehicle: usize,
        alpha_per_s: Option<f64>,
        rng: &mut ChaCha8Rng,
    ) -> Result<f64, ParamError> {
        match self {
            TauSpec::Value(p) => p.value(field, vehicle, Rule::NonNegative, rng),
            TauSpec::COverAlpha { c_over_alpha } => match alpha_per_s {
                Some(alpha) => {
                    Rule::NonNegative.check(field, Location::Draw(vehicle), c_over_alpha / alpha)
                }
                None => Err(ParamError {
                    field,
                    location: Location::Whole,
                    problem: ParamProblem::COverAlphaWithoutAlpha,
                }),
            },
        }
    }
}

const PARAM_FORMS: &str = "a number, a list of numbers (one per vehicle), \
    {\"normal\": {\"mean\", \"sd\", \"min\"?, \"max\"?}}, {\"uniform\": {\"min\", \"max\"}} \
    or {\"lognormal\": {\"mu\", \"sigma\"}}";

/// What the shared visitor found.
enum Parsed {
    Spec(ParamSpec),
    COverAlpha(f64),
}

struct ParamVisitor {
    allow_c_over_alpha: bool,
}

impl<'de> Visitor<'de> for ParamVisitor {
    type Value = Parsed;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.allow_c_over_alpha {
            write!(f, "{PARAM_FORMS}, or {{\"c_over_alpha\": c}}")
        } else {
            f.write_str(PARAM_FORMS)
        }
    }

    fn visit_f64<E: de::Error>(self, x: f64) -> Result<Parsed, E> {
        Ok(Parsed::Spec(ParamSpec::Number(x)))
    }

    fn visit_i64<E: de::Error>(self, x: i64) -> Result<Parsed, E> {
        Ok(Parsed::Spec(ParamSpec::Number(x as f64)))
    }

    fn visit_u64<E: de::Error>(self, x: u64) -> Result<Parsed, E> {
        Ok(Parsed::Spec(ParamSpec::Number(x as f64)))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Parsed, A::Error> {
        let mut items = Vec::with_capacity(seq.size_hint().unwrap_or(0));
        while let Some(x) = seq.next_element::<f64>()? {
            items.push(x);
        }
        Ok(Parsed::Spec(ParamSpec::List(items)))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Parsed, A::Error> {
        let Some(key) = map.next_key::<String>()? else {
            return Err(de::Error::custom(format!(
                "empty object: expected {}",
                Expecting(&self)
            )));
        };
        let parsed = match key.as_str() {
            "normal" => Parsed::Spec(ParamSpec::Normal {
                normal: map.next_value()?,
            }),
            "uniform" => Parsed::Spec(ParamSpec::Uniform {
                uniform: map.next_value()?,
            }),
            "lognormal" => Parsed::Spec(ParamSpec::Lognormal {
                lognormal: map.next_value()?,
            }),
            "c_over_alpha" if self.allow_c_over_alpha => Parsed::COverAlpha(map.next_value()?),
            "c_over_alpha" => {
                return Err(de::Error::custom(
                    "{\"c_over_alpha\": c} is accepted only by tau_s (of ovm, fvdm and linear)",
                ))
            }
            other => {
                return Err(de::Error::custom(format!(
                    "unknown distribution `{other}`: expected {}",
                    Expecting(&self)
                )))
            }
        };
        if let Some(extra) = map.next_key::<String>()? {
            return Err(de::Error::custom(format!(
                "a distribution object has exactly one key (`{key}`), found also `{extra}`"
            )));
        }
        Ok(parsed)
    }
}

/// `Display` of a visitor's `expecting`, for custom messages.
struct Expecting<'a>(&'a ParamVisitor);

impl fmt::Display for Expecting<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.expecting(f)
    }
}

impl<'de> Deserialize<'de> for ParamSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_any(ParamVisitor {
            allow_c_over_alpha: false,
        })? {
            Parsed::Spec(p) => Ok(p),
            // The visitor refuses c_over_alpha when it is not allowed.
            Parsed::COverAlpha(_) => Err(de::Error::custom("c_over_alpha is for tau_s only")),
        }
    }
}

impl<'de> Deserialize<'de> for TauSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(
            match d.deserialize_any(ParamVisitor {
                allow_c_over_alpha: true,
            })? {
                Parsed::Spec(p) => TauSpec::Value(p),
                Parsed::COverAlpha(c) => TauSpec::COverAlpha { c_over_alpha: c },
            },
        )
    }
}
