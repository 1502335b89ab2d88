//! The search space of a fit: which parameters are free, in which box, and the values of the
//! held ones, from the model's defaults, `--fix NAME=VALUE` and `--bounds NAME=LO:HI`.

use crate::error::CalibrateError;
use crate::model_params::{Driver, ModelKind};

/// The free parameters' box and every held value.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    pub model: ModelKind,
    /// Indices (into [`ModelKind::params`]) of the free parameters.
    pub free: Vec<usize>,
    /// Their box.
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// A full value vector: the held values in place (the free ones are overwritten).
    pub base: Vec<f64>,
}

/// `NAME=VALUE` of `--fix`.
pub fn parse_fix(text: &str) -> Result<(String, f64), CalibrateError> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| CalibrateError::flag("--fix", format!("`{text}`: expected NAME=VALUE")))?;
    let value: f64 = value.trim().parse().map_err(|_| {
        CalibrateError::flag("--fix", format!("`{text}`: `{value}` is not a number"))
    })?;
    Ok((name.trim().to_string(), value))
}

/// `NAME=LO:HI` of `--bounds`.
pub fn parse_bounds(text: &str) -> Result<(String, f64, f64), CalibrateError> {
    let bad = |why: &str| CalibrateError::flag("--bounds", format!("`{text}`: {why}"));
    let (name, range) = text
        .split_once('=')
        .ok_or_else(|| bad("expected NAME=LO:HI"))?;
    let (lo, hi) = range
        .split_once(':')
        .ok_or_else(|| bad("expected NAME=LO:HI"))?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad("LO is not a number"))?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad("HI is not a number"))?;
    Ok((name.trim().to_string(), lo, hi))
}

impl Space {
    /// The space of `model` with `fixes` (NAME, VALUE) and `bounds` (NAME, LO, HI); a name the
    /// model lacks, a value or bound outside its domain, LO ≥ HI, or a name both fixed and
    /// bounded is an error naming the flag.
    pub fn new(
        model: ModelKind,
        fixes: &[(String, f64)],
        bounds: &[(String, f64, f64)],
    ) -> Result<Self, CalibrateError> {
        let defs = model.params();
        let mut base: Vec<f64> = defs
            .iter()
            .map(|p| {
                p.fixed_by_default
                    .unwrap_or(0.5 * (p.default_bounds.0 + p.default_bounds.1))
            })
            .collect();
        let mut held: Vec<bool> = defs.iter().map(|p| p.fixed_by_default.is_some()).collect();
        let mut boxes: Vec<(f64, f64)> = defs.iter().map(|p| p.default_bounds).collect();
        let mut bounded = vec![false; defs.len()];
        for (name, lo, hi) in bounds {
            let i = model.index_of(name, "--bounds")?;
            let (dlo, dhi) = defs[i].domain;
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(CalibrateError::flag(
                    "--bounds",
                    format!("{name}={lo}:{hi}: LO must be below HI, both finite"),
                ));
            }
            if *lo < dlo || *hi > dhi {
                return Err(CalibrateError::flag(
                    "--bounds",
                    format!("{name}={lo}:{hi} leaves the model's domain [{dlo}, {dhi}] of {name}"),
                ));
            }
            boxes[i] = (*lo, *hi);
            held[i] = false;
            bounded[i] = true;
        }
        for (name, value) in fixes {
            let i = model.index_of(name, "--fix")?;
            let (dlo, dhi) = defs[i].domain;
            if !(value.is_finite() && *value >= dlo && *value <= dhi) {
                return Err(CalibrateError::flag(
                    "--fix",
                    format!("{name}={value} is outside the model's domain [{dlo}, {dhi}]"),
                ));
            }
            if bounded[i] {
                return Err(CalibrateError::flag(
                    "--fix",
                    format!("{name} is both fixed and given --bounds"),
                ));
            }
            base[i] = *value;
            held[i] = true;
        }
        let free: Vec<usize> = (0..defs.len()).filter(|&i| !held[i]).collect();
        if free.is_empty() {
            return Err(CalibrateError::flag(
                "--fix",
                "every parameter is fixed: nothing is left to fit",
            ));
        }
        Ok(Space {
            model,
            lo: free.iter().map(|&i| boxes[i].0).collect(),
            hi: free.iter().map(|&i| boxes[i].1).collect(),
            free,
            base,
        })
    }

    /// The full value vector with `free_values` in place.
    pub fn full(&self, free_values: &[f64]) -> Vec<f64> {
        let mut v = self.base.clone();
        for (&i, &x) in self.free.iter().zip(free_values) {
            v[i] = x;
        }
        v
    }

    /// The driver of `free_values`.
    pub fn driver(&self, free_values: &[f64], leader_length_m: f64) -> Driver {
        self.model.driver(&self.full(free_values), leader_length_m)
    }

    /// The free parameters' names.
    pub fn free_names(&self) -> Vec<&'static str> {
        self.free
            .iter()
            .map(|&i| self.model.params()[i].name)
            .collect()
    }
}
