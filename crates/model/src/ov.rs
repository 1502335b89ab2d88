//! The optimal-velocity function V(h) of Bando et al. (1995) in the form of SPEC §3 / MODEL.md §1.
//!
//! ```text
//! V(h)   = v_max [tanh(c (h − h_c)) + offset]
//! V'(h)  = v_max c [1 − tanh²(c (h − h_c))]
//! V''(h) = −2 v_max c² tanh(c (h − h_c)) [1 − tanh²(c (h − h_c))]
//! V⁻¹(v) = h_c + atanh(v / v_max − offset) / c,    v_max (offset − 1) < v < v_max (offset + 1)
//! ```
//!
//! `h` is the spacing (front to front, so the vehicle length is inside V), in metres; V in m/s.
//! The default is the paper's eq. 41: `16.8 [tanh(0.086 (h − 25)) + 0.913]`, whose speed range is
//! (−1.4616, 32.1384) m/s.
//!
//! `tanh` is called from this file only (the private `tanh` helper), so a faster exact-enough
//! version can later replace it in one place.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{Location, ModelError, ParamError, ParamProblem};

/// The hyperbolic tangent used by every optimal-velocity evaluation (the only `tanh` of the crate).
#[inline]
fn tanh(x: f64) -> f64 {
    x.tanh()
}

/// Optimal-velocity function `V(h) = v_max [tanh(c (h − h_c)) + offset]` (SPEC §3).
///
/// Deserialises from `{"v_max_mps", "c_per_m", "h_c_m", "offset"}`; a missing field takes the
/// paper's eq. 41 value. Call [`OptimalVelocity::validate`] on user input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct OptimalVelocity {
    /// Speed scale, m/s (eq. 41: 16.8).
    pub v_max_mps: f64,
    /// Steepness, 1/m (eq. 41: 0.086).
    pub c_per_m: f64,
    /// Inflection spacing, m (eq. 41: 25).
    pub h_c_m: f64,
    /// Vertical offset in units of `v_max` (eq. 41: 0.913), dimensionless.
    pub offset: f64,
}

impl Default for OptimalVelocity {
    /// The paper's eq. 41: `V(h) = 16.8 [tanh(0.086 (h − 25)) + 0.913]`.
    fn default() -> Self {
        Self {
            v_max_mps: 16.8,
            c_per_m: 0.086,
            h_c_m: 25.0,
            offset: 0.913,
        }
    }
}

impl OptimalVelocity {
    /// Checks that the curve is usable: `v_max > 0`, `c > 0` (so V is increasing and V⁻¹ exists),
    /// every field finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        let checks: [(&'static str, f64, bool, &'static str); 4] = [
            (
                "v_max_mps",
                self.v_max_mps,
                self.v_max_mps > 0.0,
                "must be > 0",
            ),
            ("c_per_m", self.c_per_m, self.c_per_m > 0.0, "must be > 0"),
            ("h_c_m", self.h_c_m, true, "must be finite"),
            ("offset", self.offset, true, "must be finite"),
        ];
        for (field, value, ok, requirement) in checks {
            if !(ok && value.is_finite()) {
                return Err(ParamError {
                    field,
                    location: Location::Whole,
                    problem: ParamProblem::Invalid { value, requirement },
                });
            }
        }
        Ok(())
    }

    /// `V(h)`, m/s, at spacing `spacing_m`.
    #[inline]
    pub fn v(&self, spacing_m: f64) -> f64 {
        self.v_max_mps * (tanh(self.c_per_m * (spacing_m - self.h_c_m)) + self.offset)
    }

    /// `V'(h) = dV/dh`, 1/s.
    #[inline]
    pub fn dv_dh(&self, spacing_m: f64) -> f64 {
        let t = tanh(self.c_per_m * (spacing_m - self.h_c_m));
        self.v_max_mps * self.c_per_m * (1.0 - t * t)
    }

    /// `V''(h) = d²V/dh²`, 1/(m·s).
    #[inline]
    pub fn d2v_dh2(&self, spacing_m: f64) -> f64 {
        let t = tanh(self.c_per_m * (spacing_m - self.h_c_m));
        -2.0 * self.v_max_mps * self.c_per_m * self.c_per_m * t * (1.0 - t * t)
    }

    /// The open interval `(v_max (offset − 1), v_max (offset + 1))` of speeds V takes, m/s.
    pub fn valid_speed_range(&self) -> (f64, f64) {
        (
            self.v_max_mps * (self.offset - 1.0),
            self.v_max_mps * (self.offset + 1.0),
        )
    }

    /// `V⁻¹(v)`: the spacing at which the optimal velocity is `speed_mps`, m.
    ///
    /// Errors with [`ModelError::SpeedOutsideOvRange`] outside [`Self::valid_speed_range`]
    /// (the curve never reaches that speed).
    pub fn inverse(&self, speed_mps: f64) -> Result<f64, ModelError> {
        let (min_mps, max_mps) = self.valid_speed_range();
        let u = speed_mps / self.v_max_mps - self.offset;
        // Both tests: the range as `valid_speed_range` reports it, and `u` strictly inside
        // (−1, 1) as atanh sees it — rounding can make either one pass alone at the ends.
        let inside = speed_mps > min_mps && speed_mps < max_mps && u > -1.0 && u < 1.0;
        if !inside {
            return Err(ModelError::SpeedOutsideOvRange {
                speed_mps,
                min_mps,
                max_mps,
            });
        }
        Ok(self.h_c_m + u.atanh() / self.c_per_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve where c (h − h_c) = ln(3)/2 gives tanh = (3 − 1)/(3 + 1) = 1/2 exactly.
    fn half_tanh_point() -> (OptimalVelocity, f64) {
        let ov = OptimalVelocity {
            v_max_mps: 10.0,
            c_per_m: 0.1,
            h_c_m: 20.0,
            offset: 1.0,
        };
        // h = 20 + ln(3)/(2·0.1) = 20 + 5.493061443340549
        (ov, 20.0 + 3.0_f64.ln() / 0.2)
    }

    #[test]
    fn values_at_tanh_one_half() {
        let (ov, h) = half_tanh_point();
        // V = 10 (1/2 + 1) = 15
        assert!((ov.v(h) - 15.0).abs() < 1e-13);
        // V' = 10 · 0.1 · (1 − 1/4) = 0.75
        assert!((ov.dv_dh(h) - 0.75).abs() < 1e-14);
        // V'' = −2 · 10 · 0.01 · 1/2 · 3/4 = −0.075
        assert!((ov.d2v_dh2(h) + 0.075).abs() < 1e-14);
        // V⁻¹(15) = 20 + atanh(1/2)/0.1 = 20 + 10 · ln(3)/2
        assert!((ov.inverse(15.0).unwrap() - h).abs() < 1e-12);
    }

    #[test]
    fn paper_curve_range_and_inflection() {
        let ov = OptimalVelocity::default();
        let (lo, hi) = ov.valid_speed_range();
        // 16.8 (0.913 − 1) = −1.4616; 16.8 (0.913 + 1) = 32.1384
        assert!((lo + 1.4616).abs() < 1e-12 && (hi - 32.1384).abs() < 1e-12);
        // At h = h_c: V = 16.8 · 0.913 = 15.3384, V' = 16.8 · 0.086 = 1.4448
        assert!((ov.v(25.0) - 15.3384).abs() < 1e-12);
        assert!((ov.dv_dh(25.0) - 1.4448).abs() < 1e-13);
    }

    #[test]
    fn inverse_refuses_speeds_outside_the_range() {
        let ov = OptimalVelocity::default();
        let (lo, hi) = ov.valid_speed_range();
        // The ends themselves (as computed in floating point) and beyond.
        for v in [lo, -2.0, hi, 40.0, f64::NAN] {
            assert!(matches!(
                ov.inverse(v),
                Err(ModelError::SpeedOutsideOvRange { .. })
            ));
        }
        assert!(ov.inverse(-1.46).is_ok() && ov.inverse(32.13).is_ok());
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let ov = OptimalVelocity::default();
        for h in [7.0, 15.0, 25.0, 28.4, 33.0, 40.0] {
            let e = 1e-4;
            let fd1 = (ov.v(h + e) - ov.v(h - e)) / (2.0 * e);
            let fd2 = (ov.dv_dh(h + e) - ov.dv_dh(h - e)) / (2.0 * e);
            assert!((fd1 - ov.dv_dh(h)).abs() < 1e-8, "V' at {h}");
            assert!((fd2 - ov.d2v_dh2(h)).abs() < 1e-8, "V'' at {h}");
        }
    }

    #[test]
    fn validate_names_the_bad_field() {
        let ov = OptimalVelocity {
            c_per_m: 0.0,
            ..OptimalVelocity::default()
        };
        let err = ov.validate().unwrap_err();
        assert_eq!(err.field, "c_per_m");
        assert!(OptimalVelocity::default().validate().is_ok());
    }
}
