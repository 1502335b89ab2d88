//! One axis of a sweep: where its values go and which values it takes.
//!
//! ```text
//! {"pointer": "/vehicles/1/model/tau_s", "values": [0.5, 1.0]}     any JSON values
//! {"pointer": "/seed", "range": [0, 10]}                           integers start..end (end
//!                                                                  excluded), optional step
//! {"pointer": "/leader/perturbation/0/omega_rad_s", "linspace": [0.1, 0.5, 5]}
//!                                                                  A + (B − A)·i/(N − 1), the
//!                                                                  decimal when A, B and the
//!                                                                  step are short decimals
//! {"penetration": {"values": [0, 0.1, 0.2], "controller": {...}, ...}}   see `penetration`
//! ```

use std::borrow::Cow;

use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::Value;
use stopgo_freq::even_value;
use stopgo_model::CavControllerSpec;

use super::error::SweepError;
use super::penetration::{Penetration, Placement};

/// Most values one axis may generate (a `range` typo such as `[0, 1e12]` is refused, not
/// allocated).
pub const MAX_AXIS_VALUES: u64 = 10_000_000;

/// Where an axis puts its values.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisTarget {
    /// An RFC 6901 pointer into the scenario.
    Pointer(String),
    /// The share of HDVs turned into CAVs.
    Penetration(Box<Penetration>),
}

/// An axis: a target and the values it takes, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub target: AxisTarget,
    pub values: AxisValues,
}

/// The values of an axis, in order. A `range` or a `linspace` keeps its closed form and
/// computes the value a run asks for: a few bytes of input may ask for 10^7 values per axis,
/// and the sweep's size is checked from the counts alone, so nothing is allocated per value.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// Listed in the file (its memory is the input's).
    List(Vec<Value>),
    /// `start + i·step`, `count` integers.
    Range { start: i64, step: i64, count: usize },
    /// `a + (b − a)·i/(n − 1)`, `n` values (docs/format.md §4's `A:B:N`, [`even_value`]).
    Linspace { a: f64, b: f64, n: usize },
}

impl AxisValues {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            AxisValues::List(v) => v.len(),
            AxisValues::Range { count, .. } => *count,
            AxisValues::Linspace { n, .. } => *n,
        }
    }

    /// True when the axis has no values (refused by [`Axis::from_raw`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` (`None` past the end).
    pub fn get(&self, i: usize) -> Option<Cow<'_, Value>> {
        if i >= self.len() {
            return None;
        }
        Some(match self {
            AxisValues::List(v) => Cow::Borrowed(&v[i]),
            // In i128: i·step alone may pass i64::MAX (start −2^63, step 2^62), the sum
            // never does (it is below the range's end).
            AxisValues::Range { start, step, .. } => {
                let x = i128::from(*start) + i as i128 * i128::from(*step);
                Cow::Owned(Value::from(x as i64))
            }
            AxisValues::Linspace { a, b, n } => Cow::Owned(Value::from(even_value(*a, *b, *n, i))),
        })
    }
}

impl Axis {
    /// The CSV column heading: the pointer, or `penetration`.
    pub fn header(&self) -> &str {
        match &self.target {
            AxisTarget::Pointer(p) => p,
            AxisTarget::Penetration(_) => "penetration",
        }
    }
}

/// Axis as written in the sweep file (checked by [`Axis::from_raw`]).
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawAxis {
    #[serde(default)]
    pointer: Option<String>,
    #[serde(default)]
    values: Option<Vec<Value>>,
    #[serde(default)]
    range: Option<Vec<i64>>,
    #[serde(default)]
    linspace: Option<(f64, f64, u64)>,
    #[serde(default)]
    penetration: Option<RawPenetration>,
}

/// The `penetration` object as written.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPenetration {
    #[serde(default)]
    group: Option<usize>,
    #[serde(default)]
    values: Option<Vec<f64>>,
    #[serde(default)]
    linspace: Option<(f64, f64, u64)>,
    #[serde(default)]
    placement: Placement,
    #[serde(default)]
    seed: Option<u64>,
    /// Parsed by `controller_spec`; its schema lets the sweep file's shape check see inside.
    #[schemars(with = "CavControllerSpec")]
    controller: Value,
    #[serde(default)]
    accel_bounds_mps2: Option<[f64; 2]>,
}

impl RawAxis {
    /// The controller object of a penetration axis, as written (axes inside it edit it).
    pub(crate) fn penetration_controller(&self) -> Option<Value> {
        self.penetration.as_ref().map(|p| p.controller.clone())
    }
}

/// Where an axis inside the penetration axis points: `/penetration/controller/...`.
pub const INSIDE_PENETRATION: &str = "/penetration/";

impl Axis {
    /// Checks axis `k` of sweep file `file`.
    pub(crate) fn from_raw(raw: RawAxis, k: usize, file: &str) -> Result<Axis, SweepError> {
        let here = |f: &str| {
            if f.is_empty() {
                format!("axes[{k}]")
            } else {
                format!("axes[{k}].{f}")
            }
        };
        let bad = |f: &str, m: String| SweepError::bad(file, here(f), m);
        if let Some(p) = raw.penetration {
            if raw.pointer.is_some()
                || raw.values.is_some()
                || raw.range.is_some()
                || raw.linspace.is_some()
            {
                return Err(bad(
                    "",
                    "a penetration axis has no pointer, and its values go inside \"penetration\""
                        .into(),
                ));
            }
            return penetration_axis(p, k, file);
        }
        let Some(pointer) = raw.pointer else {
            return Err(bad(
                "",
                "an axis needs a \"pointer\" (or is a \"penetration\" axis)".into(),
            ));
        };
        let given = [
            raw.values.is_some(),
            raw.range.is_some(),
            raw.linspace.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(bad(
                "",
                "give exactly one of \"values\", \"range\" or \"linspace\"".into(),
            ));
        }
        let values = if let Some(v) = raw.values {
            AxisValues::List(v)
        } else if let Some(r) = raw.range {
            range_values(&r).map_err(|m| bad("range", m))?
        } else if let Some((a, b, n)) = raw.linspace {
            let n = linspace_count(n).map_err(|m| bad("linspace", m))?;
            AxisValues::Linspace { a, b, n }
        } else {
            AxisValues::List(Vec::new())
        };
        if values.is_empty() {
            return Err(bad("", "the axis has no values".into()));
        }
        Ok(Axis {
            target: AxisTarget::Pointer(pointer),
            values,
        })
    }
}

fn linspace_count(n: u64) -> Result<usize, String> {
    if n == 0 {
        return Err("[A, B, N] needs N ≥ 1 values".into());
    }
    if n > MAX_AXIS_VALUES {
        return Err(format!(
            "{n} values is more than an axis may take ({MAX_AXIS_VALUES})"
        ));
    }
    Ok(n as usize)
}

/// `[start, end]` or `[start, end, step]`: the integers start, start + step, ... below end.
fn range_values(r: &[i64]) -> Result<AxisValues, String> {
    let (start, end, step) = match *r {
        [s, e] => (s, e, 1),
        [s, e, st] => (s, e, st),
        _ => {
            return Err(format!(
                "write [start, end] or [start, end, step] (end excluded), got {} numbers",
                r.len()
            ))
        }
    };
    if step <= 0 {
        return Err(format!("the step must be a positive integer, got {step}"));
    }
    if start >= end {
        return Err(format!(
            "[{start}, {end}) is empty: the end is excluded and must exceed the start"
        ));
    }
    let span = i128::from(end) - i128::from(start);
    let count = (span + i128::from(step) - 1) / i128::from(step);
    if count > i128::from(MAX_AXIS_VALUES) {
        return Err(format!(
            "{count} values is more than an axis may take ({MAX_AXIS_VALUES})"
        ));
    }
    Ok(AxisValues::Range {
        start,
        step,
        count: count as usize,
    })
}

fn penetration_axis(p: RawPenetration, k: usize, file: &str) -> Result<Axis, SweepError> {
    let here = |f: &str| format!("axes[{k}].penetration.{f}");
    let bad = |f: &str, m: String| SweepError::bad(file, here(f), m);
    let shares = match (p.values, p.linspace) {
        (Some(v), None) => AxisValues::List(v.into_iter().map(Value::from).collect()),
        (None, Some((a, b, n))) => AxisValues::Linspace {
            a,
            b,
            n: linspace_count(n).map_err(|m| bad("linspace", m))?,
        },
        _ => {
            return Err(SweepError::bad(
                file,
                format!("axes[{k}].penetration"),
                "give exactly one of \"values\" or \"linspace\" (shares of the HDVs, 0 to 1)",
            ))
        }
    };
    if shares.is_empty() {
        return Err(bad("values", "the axis has no values".into()));
    }
    // Value by value, as a run will see it (a NaN in the list is `null`, refused too).
    if let Some(s) = (0..shares.len())
        .filter_map(|i| shares.get(i))
        .map(|v| v.as_f64().unwrap_or(f64::NAN))
        .find(|s| !(0.0..=1.0).contains(s))
    {
        return Err(bad(
            "values",
            format!("a share of the HDVs is between 0 and 1, got {s}"),
        ));
    }
    if let Some([lo, hi]) = p.accel_bounds_mps2 {
        if !(lo.is_finite() && hi.is_finite() && lo <= 0.0 && hi >= 0.0 && lo < hi) {
            return Err(bad(
                "accel_bounds_mps2",
                format!("must be [a_min, a_max] with a_min ≤ 0 ≤ a_max, a_min < a_max; got [{lo}, {hi}]"),
            ));
        }
    }
    let controller = controller_spec(&p.controller).map_err(|(f, m)| bad(&f, m))?;
    Ok(Axis {
        target: AxisTarget::Penetration(Box::new(Penetration {
            group: p.group,
            placement: p.placement,
            seed: p.seed,
            controller,
            accel_bounds_mps2: p.accel_bounds_mps2,
        })),
        values: shares,
    })
}

/// The CAV controller of a penetration axis (the same object as a `cav` group's).
pub(crate) fn controller_spec(v: &Value) -> Result<CavControllerSpec, (String, String)> {
    let field = "controller".to_string();
    match v.as_object() {
        Some(obj) if obj.contains_key("type") => {}
        Some(_) => return Err((format!("{field}.type"), "missing field `type`".into())),
        None => {
            return Err((
                field,
                "expected a CAV controller object with a \"type\" (as in a cav group)".into(),
            ))
        }
    }
    serde_path_to_error::deserialize::<_, CavControllerSpec>(v).map_err(|e| {
        let inner = e.path().to_string();
        let path = if inner == "." {
            field
        } else {
            format!("{field}.{inner}")
        };
        (path, e.into_inner().to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(v: &AxisValues) -> Vec<Value> {
        (0..v.len())
            .map(|i| v.get(i).unwrap().into_owned())
            .collect()
    }

    #[test]
    fn linspace_is_the_closed_form_with_both_ends() {
        let v = AxisValues::Linspace {
            a: 0.1,
            b: 0.5,
            n: 5,
        };
        assert_eq!(v.len(), 5);
        assert_eq!(v.get(0).unwrap().as_f64(), Some(0.1));
        assert_eq!(v.get(4).unwrap().as_f64(), Some(0.5));
        assert_eq!(v.get(5), None);
        // The decimals typed, not 0.1 + 0.4·i/4 (0.30000000000000004, 0.4000000000000001).
        let values: Vec<f64> = (0..5)
            .map(|i| v.get(i).unwrap().as_f64().unwrap())
            .collect();
        assert_eq!(values, [0.1, 0.2, 0.3, 0.4, 0.5]);
        // Thirds have no short decimal: the f64 formula, as accurate as it is.
        let thirds = AxisValues::Linspace {
            a: 0.0,
            b: 1.0,
            n: 4,
        };
        let values: Vec<f64> = (0..4)
            .map(|i| thirds.get(i).unwrap().as_f64().unwrap())
            .collect();
        assert_eq!(values, [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]);
        let one = AxisValues::Linspace {
            a: 2.0,
            b: 3.0,
            n: 1,
        };
        assert_eq!(all(&one), [Value::from(2.0)]);
    }

    #[test]
    fn range_excludes_the_end() {
        let v = range_values(&[0, 10, 3]).unwrap();
        assert_eq!(all(&v), [0, 3, 6, 9].map(Value::from));
        assert_eq!(v.get(4), None);
        assert_eq!(
            all(&range_values(&[-2, 1]).unwrap()),
            [-2, -1, 0].map(Value::from)
        );
        // The last value of a range reaching i64::MAX is computed without overflow.
        let top = range_values(&[i64::MAX - 4, i64::MAX, 2]).unwrap();
        assert_eq!(all(&top), [i64::MAX - 4, i64::MAX - 2].map(Value::from));
        let wide = range_values(&[i64::MIN, i64::MAX, 1 << 62]).unwrap();
        assert_eq!(wide.get(3), Some(Cow::Owned(Value::from(1_i64 << 62))));
        assert!(range_values(&[3, 3]).is_err());
        assert!(range_values(&[0, 5, 0]).is_err());
        assert!(range_values(&[0]).is_err());
        assert!(range_values(&[0, i64::MAX]).is_err());
    }
}
