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
//!
//! An actuator lag `τ_a` (denominator `s²(1 + τ_a s) + (K s + k1) e^{−sτ}`) adds
//! `τ_a² ω⁴ − 2 τ_a K ω² cos ωτ + 2 τ_a k1 ω sin ωτ` to `F`. Without delay and feed-forward
//! `F` is then the quadratic `τ_a² u² + (1 − 2Kτ_a) u + K² − k3² − 2k1` in `u = ω²`: eq. 39 is
//! its value at `u = 0` only, and no longer decides `|T_A| ≤ 1` (docs/model.md §5b).

use stopgo_model::LinearGains;

/// `F(ω)` (module docs). Dimension 1/s².
pub fn stability_margin(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let w = omega_rad_s;
    let k = g.k_total();
    let (sin, cos) = (w * g.tau_s).sin_cos();
    let lag = g.actuator_lag_s;
    if lag == 0.0 {
        return (1.0 - g.ka * g.ka) * w * w - 2.0 * w * k * sin + k * k - g.k3 * g.k3
            + 2.0 * g.k1 * g.ka
            - 2.0 * g.k1 * cos;
    }
    // By powers of ω, each coefficient summed first: the lag's −2τ_aKω² cancels the ω² of
    // the rest exactly where F(0) = 0 and 1 = 2τ_aK, which a sum in another order rounds
    // below zero at small ω.
    let c0 = k * k - g.k3 * g.k3 + 2.0 * g.k1 * g.ka - 2.0 * g.k1 * cos;
    let c1 = 2.0 * (lag * g.k1 - k) * sin;
    let c2 = (1.0 - g.ka * g.ka) - 2.0 * lag * k * cos;
    c0 + w * (c1 + w * (c2 + w * w * lag * lag))
}

/// A frequency beyond which `F(ω) > 0` for every delay, or `None` when `|ka| ≥ 1` without
/// actuator lag (then `|T| → |ka|` and no such frequency need exist).
///
/// Why: `|sin| ≤ 1` and `cos ≤ 1` give `F(ω) ≥ a ω² − 2|K| ω + C` with `a = 1 − ka²`,
/// `C = K² − k3² + 2 k1 ka − 2|k1|`. That quadratic is positive beyond its largest root
/// `(|K| + sqrt(max(0, K² − a C))) / a`. For `ka = 0` and non-negative gains this is
/// docs/model.md's `K + sqrt(k3² + 2 k1)`.
///
/// With a lag the same bounds give the quartic `τ_a² ω⁴ + (a − 2τ_a|K|) ω² − 2(|K| +
/// τ_a|k1|) ω + C`, positive beyond its largest positive root (its leading coefficient is
/// positive, whatever `ka`).
pub fn scan_upper_bound_rad_s(g: &LinearGains) -> Option<f64> {
    let a = 1.0 - g.ka * g.ka;
    let lag = g.actuator_lag_s;
    if lag > 0.0 && lag.is_finite() && !a.is_nan() {
        let k = g.k_total().abs();
        let c = k * k - g.k3 * g.k3 + 2.0 * g.k1 * g.ka - 2.0 * g.k1.abs();
        let quartic = [
            c,
            -2.0 * (k + lag * g.k1.abs()),
            a - 2.0 * lag * k,
            0.0,
            lag * lag,
        ];
        let roots = crate::local_stability::positive_roots(&quartic);
        return Some(roots.into_iter().fold(0.0, f64::max));
    }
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
/// `F'' = 2a − 2K (2τ cos ωτ − ωτ² sin ωτ) + 2 k1 τ² cos ωτ`, bounded term by term; the
/// lag's terms add `12 τ_a² ω² − 2τ_a K (2 cos ωτ − 4ωτ sin ωτ − ω²τ² cos ωτ)
/// + 2τ_a k1 (2τ cos ωτ − ωτ² sin ωτ)`.
pub(crate) fn curvature_bound(g: &LinearGains, omega_max_rad_s: f64) -> f64 {
    let a = 1.0 - g.ka * g.ka;
    let t = g.tau_s;
    let w = omega_max_rad_s;
    let (k, k1, lag) = (g.k_total().abs(), g.k1.abs(), g.actuator_lag_s.abs());
    2.0 * a.abs()
        + 2.0 * k * (2.0 * t + w * t * t)
        + 2.0 * k1 * t * t
        + 12.0 * lag * lag * w * w
        + 2.0 * lag * k * (2.0 + 4.0 * w * t + w * w * t * t)
        + 2.0 * lag * k1 * (2.0 * t + w * t * t)
}
