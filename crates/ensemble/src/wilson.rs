//! The Wilson score interval of a binomial proportion (Wilson 1927; Newcombe 1998, method 3):
//! the p whose score test `|p̂ − p| ≤ z √(p(1 − p)/n)` does not reject k successes in n.
//! Unlike p̂ ± z√(p̂(1 − p̂)/n) it never leaves [0, 1] and does not collapse to a point at k = 0
//! or k = n — the cases an ensemble without (or with only) collisions gives.

/// The two-sided 95 % standard normal quantile, Φ⁻¹(0.975).
pub const Z95: f64 = 1.959963984540054;

/// `[lower, upper]` of the Wilson score interval for `k` successes in `n` trials at normal
/// quantile `z`; None when `n` is 0 or `k > n`.
pub fn wilson_interval(k: usize, n: usize, z: f64) -> Option<[f64; 2]> {
    if n == 0 || k > n {
        return None;
    }
    let (kf, nf) = (k as f64, n as f64);
    let z2 = z * z;
    let denom = nf + z2;
    let centre = (kf + z2 / 2.0) / denom;
    let half = z / denom * (kf * (nf - kf) / nf + z2 / 4.0).sqrt();
    // At k = 0 (k = n) the bound is 0 (1) exactly; the difference of two roundings is not.
    let lower = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let upper = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some([lower, upper])
}

/// [`wilson_interval`] at 95 % ([`Z95`]).
pub fn wilson95(k: usize, n: usize) -> Option<[f64; 2]> {
    wilson_interval(k, n, Z95)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// k = 0: the lower bound is 0 and the upper z²/(n + z²) (the score test's root at p̂ = 0).
    #[test]
    fn no_successes_closed_form() {
        for n in [1, 2, 5, 20, 40, 1000, 1_000_000] {
            let [lo, hi] = wilson95(0, n).unwrap();
            let z2 = Z95 * Z95;
            assert_eq!(lo, 0.0);
            assert!(close(hi, z2 / (n as f64 + z2), 1e-15), "n = {n}: {hi}");
            // And all successes, mirrored: lower n/(n + z²), upper 1.
            let [lo, hi] = wilson95(n, n).unwrap();
            assert_eq!(hi, 1.0);
            assert!(
                close(lo, n as f64 / (n as f64 + z2), 1e-15),
                "n = {n}: {lo}"
            );
        }
    }

    /// The bounds are the two roots of (p̂ − p)² = z² p (1 − p)/n, the score test's equality:
    /// found here by the quadratic formula on (1 + z²/n) p² − (2p̂ + z²/n) p + p̂² = 0 and
    /// polished by Newton's method on the equation itself (the formula's discriminant loses
    /// digits near p̂ = 0 or 1).
    #[test]
    fn bounds_are_the_roots_of_the_score_equation() {
        for (k, n) in [
            (18, 40),
            (1, 3),
            (7, 11),
            (123, 1000),
            (1, 1000),
            (999, 1000),
        ] {
            let p = k as f64 / n as f64;
            let zn = Z95 * Z95 / n as f64;
            let (a, b, c) = (1.0 + zn, -(2.0 * p + zn), p * p);
            let disc = (b * b - 4.0 * a * c).sqrt();
            let f = |r: f64| (p - r).powi(2) - zn * r * (1.0 - r);
            let df = |r: f64| -2.0 * (p - r) - zn * (1.0 - 2.0 * r);
            let polish = |mut r: f64| {
                for _ in 0..4 {
                    r -= f(r) / df(r);
                }
                r
            };
            let (r_lo, r_hi) = (
                polish((-b - disc) / (2.0 * a)),
                polish((-b + disc) / (2.0 * a)),
            );
            let [lo, hi] = wilson95(k, n).unwrap();
            assert!(close(lo, r_lo, 1e-15), "{k}/{n}: {lo} vs {r_lo}");
            assert!(close(hi, r_hi, 1e-15), "{k}/{n}: {hi} vs {r_hi}");
        }
    }

    /// Newcombe (1998), Stat. Med. 17:857, Table II, method 3 (score, no continuity
    /// correction), to the four decimals printed there.
    #[test]
    fn published_values() {
        let cases = [
            ((81, 263), [0.2553, 0.3662]),
            ((15, 148), [0.0624, 0.1605]),
            ((0, 20), [0.0, 0.1611]),
            ((1, 29), [0.0061, 0.1718]),
        ];
        for ((k, n), [lo, hi]) in cases {
            let [l, h] = wilson95(k, n).unwrap();
            assert!(
                close(l, lo, 5e-5) && close(h, hi, 5e-5),
                "{k}/{n}: [{l}, {h}]"
            );
        }
    }

    #[test]
    fn swapping_successes_and_failures_mirrors_the_interval() {
        for n in [1, 2, 3, 10, 40, 257] {
            for k in 0..=n {
                let [lo, hi] = wilson95(k, n).unwrap();
                let [lo2, hi2] = wilson95(n - k, n).unwrap();
                assert!(close(lo, 1.0 - hi2, 1e-15) && close(hi, 1.0 - lo2, 1e-15));
                assert!(0.0 <= lo && lo <= k as f64 / n as f64);
                assert!(k as f64 / n as f64 <= hi && hi <= 1.0);
            }
        }
    }

    #[test]
    fn no_trials_no_interval() {
        assert_eq!(wilson95(0, 0), None);
        assert_eq!(wilson95(3, 2), None);
    }
}
