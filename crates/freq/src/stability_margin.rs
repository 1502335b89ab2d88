//! `F(ω)`, the sign of `|T(jω)|² − 1` (eq. 21), and the frequency beyond which it is positive.
//!
//! With `|T|² = N/D` (eq. 20, numerator generalised to `ka`), `D − N = ω² F(ω)` where
//!
//! ```text
//! F(ω) = (1 − ka²) ω² − 2 ω K sin ωτ + K² − k3² + 2 k1 ka − 2 k1 cos ωτ
//! ```
//!
//! which is the paper's eq. 21 divided by `ω²` when `ka = 0`. So for `ω > 0`,
//! `|T(jω)| ≤ 1 ⇔ F(ω) ≥ 0`; unlike `|T|² − 1`, `F` does not vanish at `ω → 0`, so its sign
//! there (`F(0) = K² − k3² − 2k1(1 − ka)`) says whether the driver amplifies slow waves.

use stopgo_model::LinearGains;

/// `F(ω)` (module docs). Dimension 1/s².
pub fn stability_margin(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let w = omega_rad_s;
    let k = g.k_total();
    let (sin, cos) = (w * g.tau_s).sin_cos();
    (1.0 - g.ka * g.ka) * w * w - 2.0 * w * k * sin + k * k - g.k3 * g.k3 + 2.0 * g.k1 * g.ka
        - 2.0 * g.k1 * cos
}

/// A frequency beyond which `F(ω) > 0` for every delay, or `None` when `|ka| ≥ 1` (then
/// `|T| → |ka|` and no such frequency need exist).
///
/// Why: `|sin| ≤ 1` and `cos ≤ 1` give `F(ω) ≥ a ω² − 2|K| ω + C` with `a = 1 − ka²`,
/// `C = K² − k3² + 2 k1 ka − 2|k1|`. That quadratic is positive beyond its largest root
/// `(|K| + sqrt(max(0, K² − a C))) / a`. For `ka = 0` and non-negative gains this is
/// MODEL.md's `K + sqrt(k3² + 2 k1)`.
pub fn scan_upper_bound_rad_s(g: &LinearGains) -> Option<f64> {
    let a = 1.0 - g.ka * g.ka;
    // `is_nan` keeps a NaN `ka` out as well.
    if a.is_nan() || a <= 0.0 {
        return None;
    }
    let k = g.k_total().abs();
    let c = k * k - g.k3 * g.k3 + 2.0 * g.k1 * g.ka - 2.0 * g.k1.abs();
    Some((k + (k * k - a * c).max(0.0).sqrt()) / a)
}

/// `sup |F''(ω)|` on `[0, omega_max]`, used to certify that no band hides between samples.
///
/// `F'' = 2a − 2K (2τ cos ωτ − ωτ² sin ωτ) + 2 k1 τ² cos ωτ`, bounded term by term.
pub(crate) fn curvature_bound(g: &LinearGains, omega_max_rad_s: f64) -> f64 {
    let a = 1.0 - g.ka * g.ka;
    let t = g.tau_s;
    2.0 * a.abs()
        + 2.0 * g.k_total().abs() * (2.0 * t + omega_max_rad_s * t * t)
        + 2.0 * g.k1.abs() * t * t
}
