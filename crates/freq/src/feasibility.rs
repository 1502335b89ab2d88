//! Whether a CAV controller is admissible in the gain search: eq. 39 with eq. 40.
//!
//! For a delay-free CAV without feed-forward, `|T_A(jω)| ≤ 1` at every ω iff
//! `K_A² − k3² − 2 k1 ≥ 0` (eq. 39 = eq. 29, `F` of eq. 21 at `τ = 0` is
//! `ω² + K_A² − k3² − 2k1`); with gains `≥ 0` (eq. 40) and `K_A > 0` the closed loop is
//! stable as well. A CAV with a communication delay or feed-forward `ka` has no such closed
//! form: then "feasible" means the exact scan of [`critical_frequency`] finds no band.

use crate::critical_frequency::critical_frequency;
use stopgo_model::LinearGains;

/// `K_A² − k3² − 2 k1` (the left side of eq. 39, expanded there as
/// `k2² + k1²λ2² + 2k2k3 + 2k1k2λ2 + 2k1k3λ2 − 2k1`).
pub fn eq39_lhs(g: &LinearGains) -> f64 {
    let k = g.k_total();
    k * k - g.k3 * g.k3 - 2.0 * g.k1
}

/// Eq. 39 and eq. 40: gains `≥ 0`, `K_A > 0`, and `|T_A| ≤ 1` at every frequency (by eq. 39
/// when `tau_s = 0` and `ka = 0`, by the exact scan otherwise; `|ka| ≥ 1` is infeasible).
pub fn is_feasible(g: &LinearGains) -> bool {
    let signs = g.k1 >= 0.0 && g.k2 >= 0.0 && g.k3 >= 0.0;
    // `is_nan` keeps a NaN gain infeasible.
    let k = g.k_total();
    if !signs || k.is_nan() || k <= 0.0 {
        return false;
    }
    if g.tau_s == 0.0 && g.ka == 0.0 {
        return eq39_lhs(g) >= 0.0;
    }
    match critical_frequency(g) {
        Ok(c) => c.unstable_bands_rad_s.is_empty(),
        Err(_) => false,
    }
}
