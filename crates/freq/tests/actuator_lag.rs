//! The frequency domain with an actuator lag (docs/model.md §5b): `T_A(s) = (k1 + k3 s) /
//! (τ_a s³ + s² + K s + k1)` for the linear law, checked against closed forms worked out by
//! hand, and the gain search's use of it.

use stopgo_freq::{
    critical_frequency, gain_search, geomspace, is_feasible, local_stability, stability_margin,
    transfer, GainSearchInput, LinearGains,
};

fn cav(k1: f64, k2: f64, k3: f64, lag: f64) -> LinearGains {
    LinearGains {
        k1,
        k2,
        k3,
        lambda2_s: 1.125,
        tau_s: 0.0,
        ka: 0.0,
        actuator_lag_s: lag,
    }
}

/// `T_A(jω)` straight from the formula of docs/model.md §5b, with ordinary complex arithmetic.
fn t_a_closed_form(g: &LinearGains, w: f64) -> (f64, f64) {
    let k = g.k2 + g.k3 + g.k1 * g.lambda2_s;
    // Numerator k1 + j k3 ω; denominator k1 − ω² + j(Kω − τ_a ω³).
    let (nr, ni) = (g.k1, g.k3 * w);
    let (dr, di) = (g.k1 - w * w, k * w - g.actuator_lag_s * w.powi(3));
    let d2 = dr * dr + di * di;
    ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2)
}

#[test]
fn the_lagged_transfer_function_is_the_closed_form() {
    let mut worst = 0.0_f64;
    for &(k1, k2, k3, lag) in &[
        (0.0, 1.0, 0.5, 0.2),
        (0.4, 0.35, 0.1, 0.5),
        (0.2, 0.6, 0.9, 1.0),
    ] {
        let g = cav(k1, k2, k3, lag);
        for w in geomspace(0.001, 20.0, 300).expect("grid") {
            let t = transfer(&g, w);
            let (re, im) = t_a_closed_form(&g, w);
            let err = ((t.re - re).powi(2) + (t.im - im).powi(2)).sqrt() / (re.hypot(im));
            worst = worst.max(err);
        }
    }
    assert!(worst < 1e-12, "relative error {worst:e}");
}

#[test]
fn the_margin_with_lag_is_the_sign_of_one_minus_the_squared_modulus() {
    // D − N = ω² F for any delay, lag and feed-forward: F from its formula against |T|².
    for &(k1, k2, k3, tau, ka, lag) in &[
        (0.05, 0.04, 0.185, 1.0, 0.0, 0.3),
        (0.3, 0.5, 0.2, 0.4, 0.4, 0.25),
        (0.0, 1.0, 0.5, 0.2, 0.0, 0.6),
    ] {
        let g = LinearGains {
            k1,
            k2,
            k3,
            lambda2_s: 0.0,
            tau_s: tau,
            ka,
            actuator_lag_s: lag,
        };
        for w in geomspace(0.01, 10.0, 200).expect("grid") {
            let t = transfer(&g, w);
            let den2 = {
                // |s²(1 + τ_a s) + (K s + k1) e^{−sτ}|² at s = jω, written out.
                let k = g.k_total();
                let (s, c) = (w * tau).sin_cos();
                let re = -w * w + k1 * c + k * w * s;
                let im = -lag * w.powi(3) + k * w * c - k1 * s;
                re * re + im * im
            };
            let want = (1.0 - t.norm_sqr()) * den2 / (w * w);
            let got = stability_margin(&g, w);
            assert!(
                (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "ω = {w}: F = {got}, from |T|: {want}"
            );
        }
    }
}

#[test]
fn without_delay_the_unstable_band_is_the_quadratic_in_omega_squared() {
    // F = τ_a² u² + (1 − 2Kτ_a) u + (K² − k3² − 2k1), u = ω². With k1 = 0, k2 = 0.05,
    // k3 = 0.5 (K = 0.55) eq. 39 holds (F(0) = 0.0525), but τ_a = 2 s makes the quadratic
    // negative between its two positive roots: a band eq. 39 cannot see.
    let lag = 2.0;
    let g = cav(0.0, 0.05, 0.5, lag);
    let k = g.k_total();
    let (a, b, c) = (lag * lag, 1.0 - 2.0 * k * lag, k * k - 0.25);
    let disc = b * b - 4.0 * a * c;
    assert!(
        disc > 0.0 && b < 0.0,
        "the case must have a band: {disc} {b}"
    );
    let lo = ((-b - disc.sqrt()) / (2.0 * a)).sqrt();
    let hi = ((-b + disc.sqrt()) / (2.0 * a)).sqrt();
    let crit = critical_frequency(&g).expect("finite");
    assert_eq!(crit.unstable_bands_rad_s.len(), 1, "{crit:?}");
    let band = crit.unstable_bands_rad_s[0];
    assert!((band[0] - lo).abs() < 1e-10, "{} vs {lo}", band[0]);
    assert!((band[1] - hi).abs() < 1e-10, "{} vs {hi}", band[1]);
    // Eq. 39 alone would have called it feasible.
    let no_lag = LinearGains {
        actuator_lag_s: 0.0,
        ..g
    };
    assert!(is_feasible(&no_lag));
    assert!(!is_feasible(&g));
    // Its loop is still stable (k1 = 0: τ_a s² + s + K is Hurwitz), so what fails here is
    // the string-stability bound, not the loop.
    assert!(local_stability(&g).stable);
}

#[test]
fn the_gain_search_refuses_lagged_triples_by_the_lagged_bound_and_the_loop() {
    let hdv = LinearGains {
        k1: 0.04 * 1.196848834867331,
        k2: 0.04,
        k3: 0.185,
        lambda2_s: 0.0,
        tau_s: 1.0,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let hdvs = vec![hdv; 6];
    let omega = geomspace(0.01, 2.0, 60).expect("grid");
    let (k1, k2, k3) = ([0.0, 0.2, 1.0], [0.0, 0.1, 0.3, 1.0], [0.0, 0.5, 1.0]);
    let lag = 1.0;
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav: cav(0.0, 0.0, 0.0, lag),
        eta: 2.0,
        omega_rad_s: &omega,
        k1: &k1,
        k2: &k2,
        k3: &k3,
    };
    let r = gain_search(&input, None).expect("search");
    let (mut infeasible, mut unstable, mut counted, mut eq39_only) = (0, 0, 0, 0);
    for (i1, &a) in k1.iter().enumerate() {
        for (i2, &b) in k2.iter().enumerate() {
            for (i3, &c) in k3.iter().enumerate() {
                let g = cav(a, b, c, lag);
                let k = g.k_total();
                // Expected from the closed forms: signs and K > 0, then the quadratic
                // F ≥ 0 on u > 0 (no delay), then Routh for τ_a s³ + s² + K s + k1.
                let (qa, qb, qc) = (lag * lag, 1.0 - 2.0 * k * lag, k * k - c * c - 2.0 * a);
                let min_f = if qb >= 0.0 {
                    qc
                } else {
                    qc - qb * qb / (4.0 * qa)
                };
                let cell = r.n_star[i1][i2][i3];
                if k <= 0.0 || min_f < -1e-12 {
                    infeasible += 1;
                    if k > 0.0 && qc >= 0.0 {
                        // Eq. 39 (F(0) ≥ 0) holds: only the lag makes it infeasible.
                        eq39_only += 1;
                    }
                    assert_eq!(cell, -2, "{a} {b} {c} infeasible");
                } else if a > 0.0 && k <= lag * a {
                    unstable += 1;
                    assert_eq!(cell, -2, "{a} {b} {c} unstable loop");
                } else {
                    counted += 1;
                    assert!(cell >= 0, "{a} {b} {c} counted: {cell}");
                }
            }
        }
    }
    assert_eq!(r.infeasible_triples, infeasible);
    assert_eq!(r.unstable_triples, unstable);
    // On this grid every lagged loop that fails Routh (K ≤ τ_a k1) also fails the bound, so
    // `unstable` stays 0 here; delayed CAVs have triples refused for their loop alone
    // (tests/gain_search.rs).
    assert!(
        eq39_only > 0 && counted > 0,
        "{eq39_only} {counted} {unstable}"
    );
}
