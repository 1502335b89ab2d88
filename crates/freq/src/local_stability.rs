//! Whether a vehicle's own loop is stable (docs/model.md §5b): the precondition of every `|T|`.
//!
//! With its predecessor held at equilibrium, a linear follower whose own inputs are `θ` old
//! and whose acceleration follows its command through a first-order lag `τ_a` has the
//! characteristic equation
//!
//! ```text
//! P0(s) + P1(s) e^{−sθ} = 0,     P0 = τ_a s³ + s²,   P1 = K s + k1,   K = k2 + k3 + k1 λ2
//! ```
//!
//! Its roots must all lie in the open left half-plane for `T(jω)` to describe a steady state.
//! The method is Walton & Marshall's (1987) direct method for one delay, exact for a retarded
//! quasi-polynomial (`deg P0 > deg P1`):
//!
//! 1. at `θ = 0` the polynomial `P0 + P1` must be Hurwitz (Routh's test);
//! 2. roots can reach the imaginary axis only at `s = jω` with `|P0(jω)| = |P1(jω)|`, the
//!    positive roots of the polynomial `Q(ω) = |P0(jω)|² − |P1(jω)|²`;
//! 3. at such an `ω` the delay is `θ = arg(−P1(jω)/P0(jω)) / ω` (mod `2π/ω`); the smallest
//!    one over every crossing is the critical delay. The first crossing of a loop stable at
//!    `θ = 0` moves a root into the right half-plane (no root can leave it before one enters).
//!
//! For `τ_a = 0` this gives docs/model.md §5b's closed form (used directly then; the crossing
//! method is tested against it) `ω_x² = (K² + √(K⁴ + 4k1²))/2`,
//! `τ_crit = atan2(ω_x K, k1)/ω_x`. With `k1 = 0` both `P0` and `P1` share the root `s = 0`
//! (the position is not regulated: a CAV with `k1 = 0` drifts); it is divided out, leaving the
//! speed loop `τ_a s² + s + K e^{−sθ}` (`τ_crit = π/(2K)` without lag).
//!
//! ```
//! use stopgo_freq::{local_stability, LinearGains};
//!
//! // Jiang's FVDM driver, α = 0.41, β = 0.5, V' = 1.19685 at the 45 mph equilibrium.
//! let g = LinearGains { k1: 0.41 * 1.196848834867331, k2: 0.41, k3: 0.5,
//!                       lambda2_s: 0.0, tau_s: 1.2, ka: 0.0, actuator_lag_s: 0.0 };
//! let s = local_stability(&g);
//! assert!(!s.stable);
//! let crit = s.critical_delay_s.unwrap();
//! assert!(crit > 1.0 && crit < 1.1, "{crit}");
//! ```

use serde::{Deserialize, Serialize};
use stopgo_model::LinearGains;

/// The verdict on one vehicle's own loop (docs/format.md §7 `local_stability`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalStability {
    /// Every root of the characteristic equation in the open left half-plane at the
    /// vehicle's own delay.
    pub stable: bool,
    /// The smallest own-input delay at which the loop loses stability, s; `null` when no
    /// delay destabilises it; 0 when it is unstable without any delay.
    pub critical_delay_s: Option<f64>,
}

/// The loop of the module docs for gains `g` (own delay `g.tau_s`, actuator lag
/// `g.actuator_lag_s`). Gains that are not finite are reported unstable.
pub fn local_stability(g: &LinearGains) -> LocalStability {
    let critical_delay_s = critical_delay(g, g.actuator_lag_s);
    let stable = match critical_delay_s {
        None => true,
        Some(c) => g.tau_s < c,
    };
    LocalStability {
        stable,
        critical_delay_s,
    }
}

/// `P0` and `P1` of the module docs, ascending coefficients, with a common root at 0 divided
/// out when `k1 = 0`.
fn loop_polynomials(g: &LinearGains, actuator_lag_s: f64) -> (Vec<f64>, Vec<f64>) {
    let k = g.k_total();
    let (mut p0, p1) = if g.k1 == 0.0 {
        (vec![0.0, 1.0, actuator_lag_s], vec![k])
    } else {
        (vec![0.0, 0.0, 1.0, actuator_lag_s], vec![g.k1, k])
    };
    if actuator_lag_s == 0.0 {
        p0.pop();
    }
    (p0, p1)
}

/// The critical delay (`None`: stable for every delay; `Some(0)`: unstable at zero delay).
fn critical_delay(g: &LinearGains, actuator_lag_s: f64) -> Option<f64> {
    let finite = [g.k1, g.k2, g.k3, g.lambda2_s, actuator_lag_s]
        .iter()
        .all(|x| x.is_finite());
    if !finite || actuator_lag_s < 0.0 {
        return Some(0.0);
    }
    if actuator_lag_s == 0.0 {
        return closed_form(g);
    }
    crossing_delay(g, actuator_lag_s)
}

/// docs/model.md §5b's closed form for the loop without lag, `s² + (K s + k1) e^{−sθ}`: Hurwitz at
/// θ = 0 iff K > 0 and k1 ≥ 0 (k1 = 0: the speed loop `s + K e^{−sθ}`). It allocates nothing:
/// the gain search calls it per triple.
fn closed_form(g: &LinearGains) -> Option<f64> {
    let k = g.k_total();
    if !(k > 0.0 && g.k1 >= 0.0) {
        return Some(0.0);
    }
    if g.k1 == 0.0 {
        return Some(std::f64::consts::PI / (2.0 * k));
    }
    let wx = ((k * k + (k.powi(4) + 4.0 * g.k1 * g.k1).sqrt()) / 2.0).sqrt();
    Some((wx * k).atan2(g.k1) / wx)
}

/// The crossing method of the module docs, for any lag.
fn crossing_delay(g: &LinearGains, actuator_lag_s: f64) -> Option<f64> {
    let (p0, p1) = loop_polynomials(g, actuator_lag_s);
    if !is_hurwitz(&add(&p0, &p1)) {
        return Some(0.0);
    }
    let q = sub(&abs2_on_axis(&p0), &abs2_on_axis(&p1));
    positive_roots(&q)
        .into_iter()
        .filter_map(|w| {
            let ratio = eval_jw(&p1, w) / eval_jw(&p0, w);
            // θ with e^{−jωθ} = −P0/P1, i.e. ωθ = arg(−P1/P0) mod 2π.
            let phase = (-ratio).arg().rem_euclid(std::f64::consts::TAU);
            let theta = phase / w;
            theta.is_finite().then_some(theta)
        })
        .min_by(f64::total_cmp)
}

/// `P(jω)`.
fn eval_jw(p: &[f64], w: f64) -> crate::Complex {
    let s = crate::Complex::new(0.0, w);
    p.iter()
        .rev()
        .fold(crate::Complex::new(0.0, 0.0), |acc, &c| {
            acc * s + crate::Complex::new(c, 0.0)
        })
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len()))
        .map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0))
        .collect()
}

fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len()))
        .map(|i| a.get(i).unwrap_or(&0.0) - b.get(i).unwrap_or(&0.0))
        .collect()
}

fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// `|P(jω)|²` as a polynomial in `ω`: `Re² + Im²` with `Re = Σ_{k even} a_k (−1)^{k/2} ω^k`,
/// `Im = Σ_{k odd} a_k (−1)^{(k−1)/2} ω^k`.
fn abs2_on_axis(p: &[f64]) -> Vec<f64> {
    let mut re = vec![0.0; p.len()];
    let mut im = vec![0.0; p.len()];
    for (k, &a) in p.iter().enumerate() {
        let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
        if k % 2 == 0 {
            re[k] = sign * a;
        } else {
            im[k] = sign * a;
        }
    }
    add(&mul(&re, &re), &mul(&im, &im))
}

/// Routh's test: every root of `p` (ascending coefficients) in the open left half-plane.
/// A zero in the first column counts as not Hurwitz (a root on or right of the axis, or a
/// degenerate case this module's loops never reach).
fn is_hurwitz(p: &[f64]) -> bool {
    let mut desc: Vec<f64> = p.iter().rev().copied().collect();
    while desc.first() == Some(&0.0) {
        desc.remove(0);
    }
    if desc.len() < 2 {
        return false;
    }
    let sign = desc[0].signum();
    let mut upper: Vec<f64> = desc.iter().step_by(2).copied().collect();
    let mut lower: Vec<f64> = desc.iter().skip(1).step_by(2).copied().collect();
    for _ in 0..desc.len() - 1 {
        let pivot = lower.first().copied().unwrap_or(0.0);
        if pivot * sign <= 0.0 || !pivot.is_finite() {
            return false;
        }
        let next: Vec<f64> = (0..upper.len().saturating_sub(1))
            .map(|i| {
                let a = upper.get(i + 1).copied().unwrap_or(0.0);
                let b = lower.get(i + 1).copied().unwrap_or(0.0);
                (pivot * a - upper[0] * b) / pivot
            })
            .collect();
        upper = std::mem::replace(&mut lower, next);
    }
    upper.first().is_some_and(|&c| c * sign > 0.0)
}

/// The positive real roots of `p` (ascending coefficients), each once: the roots of a
/// polynomial are isolated by those of its derivative (between two consecutive critical
/// points it is monotonic), recursively, and each bracket is bisected to full precision.
pub(crate) fn positive_roots(p: &[f64]) -> Vec<f64> {
    let mut p = p.to_vec();
    while p.len() > 1 && p.last() == Some(&0.0) {
        p.pop();
    }
    if p.len() < 2 {
        return Vec::new();
    }
    let lead = p[p.len() - 1];
    // Cauchy's bound: every root has |ω| < 1 + max |a_k / a_n|.
    let bound = 1.0
        + p[..p.len() - 1]
            .iter()
            .fold(0.0_f64, |m, &a| m.max((a / lead).abs()));
    roots_in(&p, 0.0, bound)
        .into_iter()
        .filter(|&w| w > 0.0)
        .collect()
}

fn horner(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

fn derivative(p: &[f64]) -> Vec<f64> {
    p.iter()
        .enumerate()
        .skip(1)
        .map(|(k, &c)| k as f64 * c)
        .collect()
}

/// Roots of `p` in `(lo, hi]`, ascending.
fn roots_in(p: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    if p.len() < 2 {
        return Vec::new();
    }
    let mut cuts = vec![lo];
    cuts.extend(roots_in(&derivative(p), lo, hi));
    cuts.push(hi);
    let mut out: Vec<f64> = Vec::new();
    for pair in cuts.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let (fa, fb) = (horner(p, a), horner(p, b));
        let root = if fb == 0.0 {
            Some(b)
        } else if fa * fb < 0.0 {
            Some(bisect(p, a, b, fa))
        } else {
            None
        };
        if let Some(r) = root {
            if r > lo && out.last() != Some(&r) {
                out.push(r);
            }
        }
    }
    out
}

fn bisect(p: &[f64], mut a: f64, mut b: f64, mut fa: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = horner(p, m);
        if fm == 0.0 {
            return m;
        }
        if fa * fm < 0.0 {
            b = m;
        } else {
            a = m;
            fa = fm;
        }
    }
    0.5 * (a + b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_lag(g: &LinearGains, lag: f64) -> LinearGains {
        LinearGains {
            actuator_lag_s: lag,
            ..*g
        }
    }
    use crate::Complex;
    use std::f64::consts::PI;

    fn gains(k1: f64, k2: f64, k3: f64, tau_s: f64) -> LinearGains {
        LinearGains {
            k1,
            k2,
            k3,
            lambda2_s: 0.0,
            tau_s,
            ka: 0.0,
            actuator_lag_s: 0.0,
        }
    }

    /// The number of roots in the right half-plane by the argument principle (Stépán's
    /// formula for a retarded quasi-polynomial of degree n: Z = n/2 − Δarg f(jω)|₀^∞ / π),
    /// from a dense walk of f(jω) = P0(jω) + P1(jω) e^{−jωθ}: independent of the crossing
    /// analysis above.
    fn rhp_roots(g: &LinearGains, lag: f64) -> f64 {
        let (p0, p1) = loop_polynomials(g, lag);
        let n = (p0.len() - 1) as f64;
        let p0_at = |w: f64| eval_jw(&p0, w);
        let f = |w: f64| p0_at(w) + eval_jw(&p1, w) * Complex::cis(-w * g.tau_s);
        let wrap = |mut d: f64| {
            while d > PI {
                d -= 2.0 * PI;
            }
            while d < -PI {
                d += 2.0 * PI;
            }
            d
        };
        let step = 1e-3 / (1.0 + g.tau_s);
        let mut w = 1e-9;
        let mut prev = f(w).arg();
        let mut total = 0.0;
        // Walk until P1 e^{−jωθ} is below 1 % of P0: from there on f/P0 stays within 0.01 of
        // 1 and cannot wind.
        while eval_jw(&p1, w).abs() > 1e-2 * p0_at(w).abs() {
            w += step;
            let a = f(w).arg();
            total += wrap(a - prev);
            prev = a;
        }
        // The rest: arg P0 runs on to nπ/2 (positive leading coefficient), f/P0 back to 1.
        let p0_rest = wrap(n * PI / 2.0 - p0_at(w).arg());
        total += p0_rest - (f(w) / p0_at(w)).arg();
        n / 2.0 - total / PI
    }

    #[test]
    fn matches_the_closed_form_without_lag() {
        for &(k1, k2, k3) in &[
            (0.04 * 1.196848834867331, 0.04, 0.185),
            (0.41 * 1.3279871563574728, 0.41, 0.5),
            (0.5, 0.2, 0.1),
            (0.0, 1.0, 0.5),
            (2.0, 0.0, 0.0),
        ] {
            // The crossing method (used with lag) against the closed form (used without).
            let g = gains(k1, k2, k3, 0.0);
            let c = crossing_delay(&g, 0.0).unwrap();
            let exact = closed_form(&g).unwrap();
            assert!(
                (c - exact).abs() <= 1e-12 * exact,
                "{k1} {k2} {k3}: {c} vs {exact}"
            );
        }
    }

    #[test]
    fn jiang_driver_loses_stability_near_1_06_s() {
        // docs/model.md §5b: α = 0.41, β = 0.5 near τ ≈ 1.06 s; the §7 drivers near 3.3 s.
        let jiang = gains(0.41 * 1.196848834867331, 0.41, 0.5, 1.0);
        let c = local_stability(&jiang).critical_delay_s.unwrap();
        assert!((c - 1.06).abs() < 0.01, "{c}");
        let mean = gains(0.04 * 1.196848834867331, 0.04, 0.185, 1.0);
        let c = local_stability(&mean).critical_delay_s.unwrap();
        assert!((c - 3.3).abs() < 0.05, "{c}");
    }

    #[test]
    fn on_either_side_of_the_critical_delay_the_argument_principle_agrees() {
        for &(k1, k2, k3, lag) in &[
            (0.41 * 1.3279871563574728, 0.41, 0.5, 0.0),
            (0.04 * 1.196848834867331, 0.04, 0.185, 0.0),
            (0.5, 0.4, 0.6, 0.3),
            (0.2, 1.0, 0.5, 0.5),
            (0.0, 1.0, 0.5, 0.4),
        ] {
            let g0 = gains(k1, k2, k3, 0.0);
            let c = local_stability(&with_lag(&g0, lag))
                .critical_delay_s
                .unwrap();
            for (tau, stable) in [(0.9 * c, true), (1.1 * c, false)] {
                let g = gains(k1, k2, k3, tau);
                assert_eq!(
                    local_stability(&with_lag(&g, lag)).stable,
                    stable,
                    "{k1} {k2} {k3} {lag}"
                );
                let z = rhp_roots(&g, lag);
                let expected = if stable { 0.0 } else { 2.0 };
                assert!(
                    (z - expected).abs() < 0.05,
                    "{k1} {k2} {k3} {lag} τ={tau}: Z = {z}"
                );
            }
        }
    }

    #[test]
    fn at_the_critical_delay_a_root_sits_on_the_axis() {
        let g0 = gains(0.5, 0.4, 0.6, 0.0);
        let lag = 0.3;
        let c = local_stability(&with_lag(&g0, lag))
            .critical_delay_s
            .unwrap();
        let (p0, p1) = loop_polynomials(&g0, lag);
        let q = sub(&abs2_on_axis(&p0), &abs2_on_axis(&p1));
        let w = positive_roots(&q)[0];
        let f = eval_jw(&p0, w) + eval_jw(&p1, w) * Complex::cis(-w * c);
        assert!(f.abs() < 1e-12 * eval_jw(&p0, w).abs(), "{}", f.abs());
    }

    #[test]
    fn unstable_without_delay_has_critical_delay_zero() {
        // Negative spacing gain (an OV driver beyond the inflection point of V).
        assert_eq!(crossing_delay(&gains(-0.1, 0.5, 0.5, 0.0), 0.0), Some(0.0));
        let s = local_stability(&gains(-0.1, 0.5, 0.5, 0.0));
        assert_eq!(
            s,
            LocalStability {
                stable: false,
                critical_delay_s: Some(0.0)
            }
        );
        // Lag so large that the cubic fails Routh: τ_a K k1 ... a2 a1 = K < a3 a0 = τ_a k1.
        let s = local_stability(&with_lag(&gains(1.0, 0.1, 0.1, 0.0), 1.0));
        assert!(!s.stable);
        assert_eq!(s.critical_delay_s, Some(0.0));
    }

    #[test]
    fn routh_agrees_with_the_textbook_cubic_condition() {
        // a3 s³ + a2 s² + a1 s + a0, all positive: Hurwitz iff a2 a1 > a3 a0.
        assert!(is_hurwitz(&[1.0, 2.0, 1.0, 0.5]));
        assert!(!is_hurwitz(&[3.0, 1.0, 1.0, 1.0]));
        assert!(is_hurwitz(&[2.0, 3.0, 1.0]));
        assert!(!is_hurwitz(&[-2.0, 3.0, 1.0]));
        assert!(!is_hurwitz(&[0.0, 3.0, 1.0]));
    }

    #[test]
    fn positive_roots_of_known_polynomials() {
        // (ω − 1)(ω − 2)(ω + 3) = ω³ − 7ω + 6.
        let r = positive_roots(&[6.0, -7.0, 0.0, 1.0]);
        assert_eq!(r.len(), 2);
        assert!(
            (r[0] - 1.0).abs() < 1e-14 && (r[1] - 2.0).abs() < 1e-14,
            "{r:?}"
        );
        assert!(positive_roots(&[1.0, 0.0, 1.0]).is_empty());
    }
}
