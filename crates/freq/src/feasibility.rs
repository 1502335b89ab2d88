//! Whether a CAV controller is admissible in the gain search: eq. 39 with eq. 40.
//!
//! For a delay-free CAV without feed-forward, `|T_A(jω)| ≤ 1` at every ω iff
//! `K_A² − k3² − 2 k1 ≥ 0` (eq. 39 = eq. 29, `F` of eq. 21 at `τ = 0` is
//! `ω² + K_A² − k3² − 2k1`); with gains `≥ 0` (eq. 40) and `K_A > 0` the closed loop is
//! stable as well. A CAV with a communication delay, feed-forward `ka` or an actuator lag
//! has no such closed form: then "feasible" means the exact scan of [`critical_frequency`]
//! finds no band (`sup_ω |T_A| ≤ 1`, docs/model.md §5b), and the gain search checks the loop's
//! own stability apart ([`crate::local_stability()`]): with a lag, `K_A > 0` no longer
//! implies it.

use crate::critical_frequency::critical_frequency;
use stopgo_model::LinearGains;

/// `K_A² − k3² − 2 k1` (the left side of eq. 39, expanded there as
/// `k2² + k1²λ2² + 2k2k3 + 2k1k2λ2 + 2k1k3λ2 − 2k1`).
pub fn eq39_lhs(g: &LinearGains) -> f64 {
    let k = g.k_total();
    k * k - g.k3 * g.k3 - 2.0 * g.k1
}

/// Eq. 39 within rounding: `K_A² − k3² − 2 k1 ≥ −ε (K_A² + k3² + 2 k1)`. Its three terms are
/// each rounded, so gains on the boundary in exact arithmetic (say (k1, k2, k3) = (0.4, 0.35,
/// 0.1) with λ2 = 1.125, where K_A² = 0.81 = k3² + 2 k1) may land a few ulps below zero; a
/// tolerance relative to the terms' size keeps them, and nothing further inside is kept.
fn eq39_holds(g: &LinearGains) -> bool {
    let k = g.k_total();
    let scale = k * k + g.k3 * g.k3 + 2.0 * g.k1;
    eq39_lhs(g) >= -EQ39_ULPS * f64::EPSILON * scale
}

/// Roundings the boundary test allows for: the products and sums of `eq39_lhs`, a few each.
const EQ39_ULPS: f64 = 8.0;

/// Eq. 39 and eq. 40: gains `≥ 0`, `K_A > 0`, and `|T_A| ≤ 1` at every frequency (by eq. 39
/// when `tau_s = 0`, `ka = 0` and no actuator lag, by the exact scan otherwise; `|ka| ≥ 1`
/// without lag is infeasible).
pub fn is_feasible(g: &LinearGains) -> bool {
    let signs = g.k1 >= 0.0 && g.k2 >= 0.0 && g.k3 >= 0.0;
    // `is_nan` keeps a NaN gain infeasible.
    let k = g.k_total();
    if !signs || k.is_nan() || k <= 0.0 {
        return false;
    }
    if g.tau_s == 0.0 && g.ka == 0.0 && g.actuator_lag_s == 0.0 {
        return eq39_holds(g);
    }
    match critical_frequency(g) {
        Ok(c) => c.unstable_bands_rad_s.is_empty(),
        Err(_) => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cav(k1: f64, k2: f64, k3: f64) -> LinearGains {
        LinearGains {
            k1,
            k2,
            k3,
            lambda2_s: 1.125,
            tau_s: 0.0,
            ka: 0.0,
            actuator_lag_s: 0.0,
        }
    }

    #[test]
    fn the_boundary_of_eq39_is_feasible_and_just_inside_it_is_not() {
        // K_A = 0.35 + 0.1 + 0.4 · 1.125 = 0.9: K_A² − k3² − 2k1 = 0.81 − 0.01 − 0.8 = 0.
        let on = cav(0.4, 0.35, 0.1);
        assert!(eq39_lhs(&on).abs() < 1e-15, "{}", eq39_lhs(&on));
        assert!(is_feasible(&on));
        // A hair smaller k3: the left side is −1.6 δ, far beyond rounding.
        let off = cav(0.4, 0.35, 0.1 - 1e-9);
        assert!(eq39_lhs(&off) < -1e-9);
        assert!(!is_feasible(&off));
        // A hair larger: feasible, as before.
        assert!(is_feasible(&cav(0.4, 0.35, 0.1 + 1e-9)));
    }

    #[test]
    fn on_the_boundary_sup_abs_t_is_one() {
        // |T_A(jω)|² = (k1² + ω² k3²) / ((k1 − ω²)² + ω² K²) (eq. 27): on the boundary its
        // supremum is 1, approached as ω → 0, and it never exceeds 1 by more than rounding.
        let g = cav(0.4, 0.35, 0.1);
        let worst = (1..=20_000)
            .map(|i| crate::mag2_eq27(&g, i as f64 * 1e-4))
            .fold(0.0_f64, f64::max);
        assert!(worst <= 1.0 + 1e-12 && worst > 1.0 - 1e-6, "{worst}");
    }
}
