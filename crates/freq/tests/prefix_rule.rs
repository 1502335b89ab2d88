//! A hand-built platoon where a string-stable HDV makes S_m non-monotone: the count stops at
//! the first violation (docs/model.md §5), and ω̄ is the max (not the min) of the ω_c,i.

mod common;

use common::{MEAN_DRIVER as U, PAPER_CAV as CAV};
use stopgo_freq::{chain_counts, critical_frequency, mag2_eq20, LinearGains};

/// A sluggish, well-damped driver on the flat part of V (OVM, α = 0.5, V' = 0.02, no
/// delay): string stable at every frequency (F = ω² + 0.23 > 0) and a strong low-pass.
const S: LinearGains = LinearGains {
    k1: 0.01,
    k2: 0.5,
    k3: 0.0,
    lambda2_s: 0.0,
    tau_s: 0.0,
    ka: 0.0,
    actuator_lag_s: 0.0,
};

/// `S_m` from the closed forms alone: eq. 27 gives `|T_A|` (k1 = 0: `k3 / |jω + K_A|`),
/// eq. 20 each `|T_i|`.
fn s_sequence(cav: &LinearGains, chain: &[LinearGains], w: f64) -> Vec<f64> {
    let k = cav.k_total();
    let ln_ta = (cav.k3 / (w * w + k * k).sqrt()).ln();
    let mut s = vec![ln_ta];
    for g in chain {
        let last = s[s.len() - 1];
        s.push(last + 0.5 * mag2_eq20(g, w).ln());
    }
    s
}

#[test]
fn count_stops_at_the_first_violation() {
    let chain = [U, U, U, S, U, U];
    let w = 0.22;
    let s = s_sequence(&CAV, &chain, w);
    // Precondition of the test: S goes up through 0 at m = 3 and comes back below later.
    assert!(s[..3].iter().all(|&x| x <= 0.0), "{s:?}");
    assert!(s[3] > 0.0, "{s:?}");
    let back = s.iter().rposition(|&x| x <= 0.0).expect("back below 0");
    assert!(back >= 5, "{s:?}");

    let c = chain_counts(&CAV, &chain, 2.0, &[w]).expect("valid");
    assert_eq!(c.n_stable, vec![2], "{s:?}");
    // ω̄ is the unstable driver's ω_c: the stable one (ω_c = 0) does not empty the window.
    assert_eq!(
        critical_frequency(&S).expect("valid").omega_critical_rad_s,
        0.0
    );
    assert!((c.omega_bar_rad_s - 0.3615263342612101).abs() < 1e-9);
    assert_eq!(c.n_stable_min, 2);
}

#[test]
fn an_amplifying_cav_counts_minus_one_even_if_hdvs_recover() {
    // Infeasible CAV (eq. 39 lhs = −0.43): |T_A| > 1 for ω < sqrt(0.43) ≈ 0.65 rad/s.
    let cav = LinearGains {
        k1: 0.5,
        k2: 0.1,
        k3: 0.1,
        ..CAV
    };
    let w = 0.3;
    let k = cav.k_total();
    let ta2 =
        (cav.k1 * cav.k1 + w * w * cav.k3 * cav.k3) / ((cav.k1 - w * w).powi(2) + w * w * k * k);
    assert!(ta2 > 1.0);
    // U makes the window non-empty; S then pulls S_m below zero.
    let chain = [S, S, S, U];
    let mut s = 0.5 * ta2.ln();
    s += 0.5 * mag2_eq20(&S, w).ln();
    assert!(
        s < 0.0,
        "the first stable HDV already undoes the CAV's overshoot"
    );
    let c = chain_counts(&cav, &chain, 2.0, &[0.1, w]).expect("valid");
    assert_eq!(c.n_stable[1], -1);
    assert_eq!(c.n_stable_min, -1);
}

#[test]
fn empty_window_saturates() {
    // Only string-stable HDVs: ω̄ = 0, nothing below it, minima are N.
    let c = chain_counts(&CAV, &[S, S, S], 2.0, &[0.01, 0.1, 1.0]).expect("valid");
    assert_eq!(c.omega_bar_rad_s, 0.0);
    assert_eq!((c.n_stable_min, c.n_safe_min, c.n_star), (3, 3, 3));
    assert_eq!(c.omega_limit_rad_s, None);
    assert_eq!(c.n_stable, vec![3, 3, 3]);
}

#[test]
fn homogeneous_chain_has_the_closed_form_count() {
    // With identical HDVs, S_m = a + m u with u = ln|T| > 0: n = floor(−a / u).
    let w = 0.2;
    let s = s_sequence(&CAV, &[U], w);
    let (a, u) = (s[0], s[1] - s[0]);
    let want = (-a / u).floor() as i32;
    let c = chain_counts(&CAV, &[U; 30], 2.0, &[w]).expect("valid");
    assert_eq!(c.n_stable, vec![want]);
    // |1 − T_A| for k1 = 0 is |jω + k2| / |jω + K_A| (k2 = 1, K_A = 1.5).
    let b = ((w * w + 1.0) / (w * w + 2.25)).sqrt().ln() - 2f64.ln();
    assert_eq!(c.n_safe, vec![(-b / u).floor() as i32]);
}
