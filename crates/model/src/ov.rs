//! The optimal-velocity function V(h) of Bando et al. (1995) in the form of docs/format.md §3 /
//! docs/model.md §1.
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
//! Every evaluation goes through [`tanh`], this file's branch-free hyperbolic tangent: the
//! simulation's hot loop evaluates V once per driver per stage, and libm's `tanh` (a call the
//! compiler cannot vectorise) would dominate a run. [`tanh`] is a few ulp from libm's over the
//! whole real line (its test measures it), a million times below what the integrator's step
//! changes; see `docs/performance.md`.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::error::{Location, ModelError, ParamError, ParamProblem};

/// Hyperbolic tangent without branches or calls, so that a loop over drivers vectorises; used by
/// every optimal-velocity evaluation (the only `tanh` of the crate).
///
/// Cephes' method (S. L. Moshier, `tanh.c`, `exp.c`), written branch-free:
/// - |x| < 0.625: `x + x³ P(x²)/Q(x²)` (rational, degrees 2/3);
/// - above: `1 − 2/(e^{2|x|} + 1)`, with `e^y = 2^k (Q(r²) + r P(r²))/(Q(r²) − r P(r²))` after
///   the Cody–Waite reduction `y = k ln2 + r`, |r| ≤ ln2/2, and `2^k` built from the bits;
///   tanh is 1 in f64 beyond |x| ≈ 19.06, so |x| is clamped at 20.
///
/// Both forms are computed and one is selected, with a single division; the sign is copied
/// from x at the end, so `tanh(−0) = −0`. NaN gives NaN, ±∞ gives ±1.
///
/// Accuracy (measured by the test `fast_tanh_is_within_a_few_ulp_of_libm` over the whole
/// line): at most 2 ulp from glibc's `tanh` and from the `libm` crate's (which differ from each
/// other by up to 3 ulp), |error| ≤ 2.3e-16.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    // tanh.c: relative error 2.5e-16 on |x| < 0.625.
    const P: [f64; 3] = [-0.9643991794250523, -99.28772310019185, -1614.6876844170845];
    const Q: [f64; 3] = [112.81167849163293, 2235.4883906010045, 4844.063053251255];
    let a = x.abs();
    let z = a * a;
    let p = (P[0] * z + P[1]) * z + P[2];
    let q = ((z + Q[0]) * z + Q[1]) * z + Q[2];

    // Written so that NaN passes through (the comparison is false).
    let y = 2.0 * if a > 20.0 { 20.0 } else { a };
    let (e_num, e_den) = exp_fraction(y);

    // Select the numerator and denominator, then divide once:
    // small: a + (a z p) / q;   large: 1 − 2/(e + 1) = 1 + (−2 e_den)/(e_num + e_den).
    let small = a < 0.625;
    let base = if small { a } else { 1.0 };
    let num = if small { a * z * p } else { -2.0 * e_den };
    let den = if small { q } else { e_num + e_den };
    (base + num / den).copysign(x)
}

/// `e^y = e_num / e_den` for 0 ≤ y ≤ 40 (or NaN), branch-free: the helper of [`tanh`].
#[inline(always)]
fn exp_fraction(y: f64) -> (f64, f64) {
    // exp.c: e^r = 1 + 2 r P(r²) / (Q(r²) − r P(r²)), relative error 2.2e-16 on |r| ≤ ln2/2.
    const P: [f64; 3] = [0.00012617719307481058, 0.030299440770744195, 1.0];
    const Q: [f64; 4] = [
        3.0019850513866446e-06,
        0.002524483403496841,
        0.22726554820815503,
        2.0,
    ];
    // Adding 1.5·2^52 rounds to an integer held in the low mantissa bits (no float→int
    // conversion, which baseline x86-64 cannot vectorise).
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    // ln 2 split so that k·LN2_HI is exact for |k| < 2^20 (fdlibm's constants).
    const LN2_HI: f64 = 0.6931471803691238;
    const LN2_LO: f64 = 1.9082149292705877e-10;
    let kd = y * std::f64::consts::LOG2_E + SHIFTER;
    let k = kd - SHIFTER;
    let r = (y - k * LN2_HI) - k * LN2_LO;
    let rr = r * r;
    let rp = r * ((P[0] * rr + P[1]) * rr + P[2]);
    let q = ((Q[0] * rr + Q[1]) * rr + Q[2]) * rr + Q[3];
    // 2^k: the low bits of kd hold k; k + 1023 goes into the exponent field (0 ≤ k ≤ 58).
    let scale = f64::from_bits(kd.to_bits().wrapping_add(1023) << 52);
    (scale * (q + rp), q - rp)
}

/// Optimal-velocity function `V(h) = v_max [tanh(c (h − h_c)) + offset]` (docs/format.md §3).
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

    /// Distance in units in the last place between two finite f64 of the same sign (or zero).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert!(a.signum() == b.signum(), "{a} and {b} differ in sign");
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn fast_tanh_is_within_a_few_ulp_of_libm() {
        // The whole line: a fine uniform grid over [−20.5, 20.5] (tanh is 1 in f64 beyond
        // ≈ 19.06), magnitudes log-spaced from subnormals up, and both sides of the switch
        // between the rational and the exponential form at 0.625.
        let uniform = (0..=2_000_000).map(|i| -20.5 + 41.0 * i as f64 / 2e6);
        let log = (-323_000..=1_400).flat_map(|i| {
            let m = 10f64.powf(i as f64 / 1000.0);
            [m, -m]
        });
        let switch = (-1000..=1000).map(|i| 0.625 + i as f64 * 1e-15);
        let (mut worst_std, mut worst_libm, mut worst_abs) = (0, 0, 0.0_f64);
        for x in uniform.chain(log).chain(switch) {
            let t = tanh(x);
            worst_std = worst_std.max(ulps(t, x.tanh()));
            worst_libm = worst_libm.max(ulps(t, libm::tanh(x)));
            worst_abs = worst_abs.max((t - x.tanh()).abs());
        }
        eprintln!("fast tanh: max {worst_std} ulp from std, {worst_libm} ulp from libm, |err| ≤ {worst_abs:e}");
        assert!(
            worst_std <= 2 && worst_libm <= 2,
            "{worst_std} / {worst_libm} ulp"
        );
        assert!(worst_abs < 4.5e-16);
    }

    #[test]
    fn fast_tanh_special_values() {
        assert_eq!(tanh(0.0).to_bits(), 0.0_f64.to_bits());
        assert_eq!(tanh(-0.0).to_bits(), (-0.0_f64).to_bits());
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert_eq!(tanh(1e300), 1.0);
        assert_eq!(tanh(-25.0), -1.0);
        assert!(tanh(f64::NAN).is_nan());
        // Odd, and tiny arguments are returned as they are (tanh x = x − x³/3 + …).
        assert_eq!(tanh(1e-200), 1e-200);
        assert_eq!(tanh(f64::MIN_POSITIVE / 8.0), f64::MIN_POSITIVE / 8.0);
        for x in [0.1, 0.624, 0.625, 0.7, 3.0, 17.0] {
            assert_eq!(tanh(-x), -tanh(x));
        }
        // tanh(ln(m)/2) = (m − 1)/(m + 1): 1/2 at m = 3 (0.549, the rational form), 2/3 at
        // m = 5 (0.805, the exponential form).
        assert!(ulps(tanh(3.0_f64.ln() / 2.0), 0.5) <= 1);
        assert!(ulps(tanh(5.0_f64.ln() / 2.0), 2.0 / 3.0) <= 2);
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
