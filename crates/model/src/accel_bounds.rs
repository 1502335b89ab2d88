//! Acceleration bounds of the paper's eq. 2, `a_min ≤ a_i(t) ≤ a_max`, for any vehicle.

use std::borrow::Cow;

use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Location, ParamError, ParamProblem};

/// `[a_min, a_max]` in m/s² (scenario field `accel_bounds_mps2`), with `a_min ≤ 0 ≤ a_max` so that
/// the equilibrium (a = 0) stays reachable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelBounds {
    /// Largest deceleration as a negative number, m/s².
    pub min_mps2: f64,
    /// Largest acceleration, m/s².
    pub max_mps2: f64,
}

impl AccelBounds {
    /// Checked bounds: finite, `min ≤ 0 ≤ max`.
    pub fn new(min_mps2: f64, max_mps2: f64) -> Result<Self, ParamError> {
        let bad = |value, requirement| ParamError {
            field: "accel_bounds_mps2",
            location: Location::Whole,
            problem: ParamProblem::Invalid { value, requirement },
        };
        if !(min_mps2.is_finite() && min_mps2 <= 0.0) {
            return Err(bad(min_mps2, "(a_min) must be finite and ≤ 0"));
        }
        if !(max_mps2.is_finite() && max_mps2 >= 0.0) {
            return Err(bad(max_mps2, "(a_max) must be finite and ≥ 0"));
        }
        Ok(Self { min_mps2, max_mps2 })
    }

    /// `a` limited to `[a_min, a_max]` (eq. 2). Written with `max`/`min` rather than
    /// `f64::clamp`, which panics on inverted bounds; `f64::max` returns its non-NaN argument,
    /// so a NaN acceleration comes out as `a_min` (brake) instead of poisoning the state.
    #[inline]
    pub fn clamp(&self, accel_mps2: f64) -> f64 {
        accel_mps2.max(self.min_mps2).min(self.max_mps2)
    }
}

impl Serialize for AccelBounds {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        [self.min_mps2, self.max_mps2].serialize(s)
    }
}

impl<'de> Deserialize<'de> for AccelBounds {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let [min, max] = <[f64; 2]>::deserialize(d)?;
        AccelBounds::new(min, max).map_err(serde::de::Error::custom)
    }
}

impl JsonSchema for AccelBounds {
    fn schema_name() -> Cow<'static, str> {
        "AccelBounds".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "description": "[a_min, a_max] in m/s², a_min ≤ 0 ≤ a_max (paper eq. 2)",
            "type": "array",
            "items": {"type": "number"},
            "minItems": 2,
            "maxItems": 2
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamps_and_keeps_inside_values() {
        let b = AccelBounds::new(-3.0, 2.0).unwrap();
        assert_eq!(b.clamp(-5.0), -3.0);
        assert_eq!(b.clamp(2.5), 2.0);
        assert_eq!(b.clamp(0.7), 0.7);
        assert_eq!(b.clamp(f64::NAN), -3.0);
    }

    #[test]
    fn refuses_bounds_that_exclude_zero() {
        assert!(AccelBounds::new(1.0, 2.0).is_err());
        assert!(AccelBounds::new(-1.0, -0.5).is_err());
        assert!(AccelBounds::new(f64::NAN, 1.0).is_err());
    }
}
