//! Closed forms against the complex expression, and the band finder against dense sampling,
//! at many random gains (proptest).

use proptest::prelude::*;
use stopgo_freq::{
    abs_t, critical_frequency, eq25_bound, mag2_eq20, mag2_eq27, one_minus_t,
    scan_upper_bound_rad_s, stability_margin, transfer, LinearGains,
};

fn gains() -> impl Strategy<Value = LinearGains> {
    (
        0.0..1.0f64,
        0.0..1.0f64,
        0.0..1.0f64,
        0.0..2.0f64,
        0.0..3.0f64,
        -0.8..0.8f64,
    )
        .prop_map(|(k1, k2, k3, lambda2_s, tau_s, ka)| LinearGains {
            k1,
            k2,
            k3,
            lambda2_s,
            tau_s,
            ka,
            actuator_lag_s: 0.0,
        })
}

/// Sum of the moduli of eq. 20's denominator terms: its rounding error is about eps times it.
fn eq20_den_scale(g: &LinearGains, w: f64) -> f64 {
    let k = g.k_total().abs();
    w.powi(4) + w * w * k * k + g.k1 * g.k1 + 2.0 * w.powi(3) * k + 2.0 * w * w * g.k1.abs()
}

/// `|den|²` of T(jω) = num / den computed from the complex form.
fn den2(g: &LinearGains, w: f64) -> f64 {
    let t = transfer(g, w);
    let a = g.k1 - g.ka * w * w;
    (a * a + w * w * g.k3 * g.k3) / t.norm_sqr()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn eq20_is_the_modulus_squared(g in gains(), w in 1e-3..5.0f64) {
        let exact = transfer(&g, w).norm_sqr();
        let closed = mag2_eq20(&g, w);
        let d2 = den2(&g, w);
        // Relative error of the expanded denominator ~ eps · scale / D.
        let tol = 64.0 * f64::EPSILON * (1.0 + eq20_den_scale(&g, w) / d2);
        prop_assert!((closed / exact - 1.0).abs() <= tol, "{closed} vs {exact}, tol {tol:e}");
    }

    #[test]
    fn eq27_is_the_modulus_squared_without_delay(g in gains(), w in 1e-3..5.0f64) {
        let g = LinearGains { tau_s: 0.0, ..g };
        let exact = transfer(&g, w).norm_sqr();
        let closed = mag2_eq27(&g, w);
        let tol = 64.0 * f64::EPSILON * (1.0 + eq20_den_scale(&g, w) / den2(&g, w));
        prop_assert!((closed / exact - 1.0).abs() <= tol, "{closed} vs {exact}");
        // And eq. 20 at τ = 0 is eq. 27.
        prop_assert!((mag2_eq20(&g, w) / closed - 1.0).abs() <= tol);
    }

    #[test]
    fn f_is_the_scaled_difference_of_squared_moduli(g in gains(), w in 1e-3..5.0f64) {
        // ω² F = |den|² − |num|²: the sign of F is the sign of 1 − |T|.
        let d2 = den2(&g, w);
        let t2 = transfer(&g, w).norm_sqr();
        let lhs = w * w * stability_margin(&g, w);
        let rhs = d2 * (1.0 - t2);
        let scale = eq20_den_scale(&g, w) + d2 * (1.0 + t2);
        prop_assert!((lhs - rhs).abs() <= 64.0 * f64::EPSILON * scale, "{lhs} vs {rhs}");
    }

    #[test]
    fn one_minus_t_is_one_minus_t(g in gains(), w in 1e-3..5.0f64) {
        let t = transfer(&g, w);
        let d = one_minus_t(&g, w);
        prop_assert!((d.re - (1.0 - t.re)).abs() < 1e-9 * (1.0 + t.re.abs()));
        prop_assert!((d.im + t.im).abs() < 1e-9 * (1.0 + t.im.abs()));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Every sampled point with F < 0 lies in a reported band and every point with F ≥ 0
    /// outside, away from the edges; nothing unstable beyond the scan bound.
    #[test]
    fn bands_agree_with_dense_sampling(g in gains()) {
        let c = critical_frequency(&g).expect("|ka| < 1");
        let top = scan_upper_bound_rad_s(&g).expect("|ka| < 1");
        let inside = |w: f64| c.unstable_bands_rad_s.iter().any(|b| b[0] < w && w < b[1]);
        let near_edge = |w: f64| {
            c.unstable_bands_rad_s.iter().any(|b| (w - b[0]).abs() < 1e-9 || (w - b[1]).abs() < 1e-9)
        };
        let samples = 20_000;
        for i in 1..=samples {
            let w = 1.5 * top.max(1e-3) * i as f64 / samples as f64;
            if near_edge(w) {
                continue;
            }
            let f = stability_margin(&g, w);
            prop_assert_eq!(f < 0.0, inside(w), "w = {}, F = {}, bands {:?}", w, f, c.unstable_bands_rad_s);
            if w > top {
                prop_assert!(f > 0.0);
            }
        }
        for b in &c.unstable_bands_rad_s {
            // Edges are roots of F, and |T| > 1 in the middle of each band.
            prop_assert!(b[0] < b[1]);
            let mid = 0.5 * (b[0] + b[1]);
            prop_assert!(abs_t(&g, mid) > 1.0);
        }
        let last = c.unstable_bands_rad_s.last().map_or(0.0, |b| b[1]);
        prop_assert_eq!(c.omega_critical_rad_s, last);
    }

    /// Eq. 25 bounds ω_c from above, and is exact without delay (ka = 0).
    #[test]
    fn eq25_is_an_upper_bound(g in gains()) {
        let g = LinearGains { ka: 0.0, ..g };
        let c = critical_frequency(&g).expect("valid");
        if let Some(w25) = eq25_bound(&g).omega_rad_s {
            prop_assert!(w25 >= c.omega_critical_rad_s - 1e-10, "{} < {}", w25, c.omega_critical_rad_s);
            if g.tau_s == 0.0 {
                prop_assert!((w25 - c.omega_critical_rad_s).abs() < 1e-10);
            }
        } else if eq25_bound(&g).status == stopgo_freq::Eq25Status::StableAllOmega {
            prop_assert!(c.unstable_bands_rad_s.is_empty());
        }
    }
}

/// A band away from ω = 0 that the sufficient condition cannot see, found exactly: the
/// paper-literal λ2 = 1.125 reading of a Jiang driver with τ ≈ 1/(1.025 α) (reference value).
#[test]
fn a_band_away_from_zero() {
    let g = LinearGains {
        k1: 0.5444747341065638,
        k2: 0.41,
        k3: 0.5,
        lambda2_s: 1.125,
        tau_s: 0.9756097560975611,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let c = critical_frequency(&g).expect("valid");
    assert!(!c.unstable_at_low_frequency);
    assert_eq!(c.unstable_bands_rad_s.len(), 1);
    let [lo, hi] = c.unstable_bands_rad_s[0];
    assert!(stability_margin(&g, lo).abs() < 1e-12 && stability_margin(&g, hi).abs() < 1e-12);
    assert!((lo - 0.9524605230790439).abs() < 1e-10 && (hi - 1.7502112191668078).abs() < 1e-10);
}

/// Long delays make F oscillate quickly: many bands, none missed.
#[test]
fn long_delay_many_bands() {
    let g = LinearGains {
        k1: 0.05,
        k2: 0.04,
        k3: 0.185,
        lambda2_s: 0.0,
        tau_s: 40.0,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let c = critical_frequency(&g).expect("valid");
    // Count the bands by brute force: entries into F < 0 on a fine grid.
    let top = scan_upper_bound_rad_s(&g).expect("ka = 0");
    let n = 1_000_000;
    let mut entries = usize::from(stability_margin(&g, 0.0) < 0.0);
    let mut was_neg = entries == 1;
    for i in 1..=n {
        let neg = stability_margin(&g, top * i as f64 / n as f64) < 0.0;
        entries += usize::from(neg && !was_neg);
        was_neg = neg;
    }
    assert!(entries > 1);
    assert_eq!(
        c.unstable_bands_rad_s.len(),
        entries,
        "{:?}",
        c.unstable_bands_rad_s
    );
    for b in &c.unstable_bands_rad_s {
        assert!(abs_t(&g, 0.5 * (b[0] + b[1])) > 1.0);
        assert!(stability_margin(&g, b[1]).abs() < 1e-11);
    }
    // Just beyond ω_c the driver attenuates.
    assert!(abs_t(&g, c.omega_critical_rad_s + 1e-6) <= 1.0);
}
