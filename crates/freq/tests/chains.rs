//! The order-true spacing count (docs/model.md §5b), every CAV's chain, and the null counts of a
//! chain with a locally unstable vehicle — against closed forms written out here.

use stopgo_freq::{
    analyze_platoon, chain_counts, mag2_eq20, LinearGains, PlatoonVehicle, VehicleKind,
};

mod common;

use common::{MEAN_DRIVER as U, PAPER_CAV as CAV};

/// `|1 − T_i(jω)|²` in closed form: `1 − T = (s² + c s e^{−sτ}) / den`, `c = k2 + k1 λ2`, whose
/// squared modulus over eq. 20's denominator is `(ω⁴ − 2cω³ sin ωτ + c²ω²) / den`.
fn mag2_one_minus(g: &LinearGains, w: f64) -> f64 {
    let c = g.k2 + g.k1 * g.lambda2_s;
    let k = g.k_total();
    let (sin, cos) = (w * g.tau_s).sin_cos();
    let num = w.powi(4) - 2.0 * c * w.powi(3) * sin + c * c * w * w;
    let den = w.powi(4) + w * w * k * k + g.k1 * g.k1
        - 2.0 * w.powi(3) * k * sin
        - 2.0 * w * w * g.k1 * cos;
    num / den
}

#[test]
fn spacing_count_is_the_closed_form_on_a_uniform_chain() {
    // Identical drivers: vehicle m's spacing deviation over the leader's position amplitude
    // is |T_A| r^{m−1} q with r = |T|, q = |1 − T| (docs/model.md §5b), so the count is the largest
    // n with |T_A| r^{n−1} q ≤ η (r > 1 below ω_c), or −1 if |1 − T_A| > η.
    let w = 0.2;
    let ta = (CAV.k3 * CAV.k3 / (w * w + (CAV.k2 + CAV.k3).powi(2))).sqrt();
    let one_minus_ta = ((w * w + CAV.k2 * CAV.k2) / (w * w + (CAV.k2 + CAV.k3).powi(2))).sqrt();
    let r = mag2_eq20(&U, w).sqrt();
    let q = mag2_one_minus(&U, w).sqrt();
    assert!(r > 1.0 && one_minus_ta < 1.0);
    for eta in [0.5, 1.0, 2.0, 5.0] {
        let c = chain_counts(&CAV, &[U; 40], eta, &[w]).expect("valid");
        let expected = if one_minus_ta > eta {
            -1
        } else {
            // |T_A| r^{m−1} q ≤ η  ⇔  m ≤ 1 + ln(η / (|T_A| q)) / ln r.
            let m = 1.0 + (eta / (ta * q)).ln() / r.ln();
            (m.floor() as i32).clamp(0, 40)
        };
        assert_eq!(c.n_safe_spacing[0], expected, "η = {eta}");
        assert_eq!(c.n_safe_spacing_min, expected, "η = {eta}");
    }
    // A budget below the CAV's own |1 − T_A|: the CAV itself fails.
    let c = chain_counts(&CAV, &[U; 3], 0.5 * one_minus_ta, &[w]).expect("valid");
    assert_eq!(c.n_safe_spacing[0], -1);
}

#[test]
fn eq36_and_the_order_true_count_differ() {
    // Eq. 36's n_safe uses |1 − T_A| Π|T_i| (the CAV's spacing behind n HDVs): at η = 2 it
    // is not the count of the platoon in this order.
    let c = chain_counts(&CAV, &[U; 60], 2.0, &[0.05, 0.1, 0.2, 0.3]).expect("valid");
    assert_ne!(c.n_safe, c.n_safe_spacing);
}

fn platoon(kinds: &[(VehicleKind, LinearGains)]) -> Vec<PlatoonVehicle> {
    kinds
        .iter()
        .enumerate()
        .map(|(i, &(k, g))| PlatoonVehicle::new(i + 1, k, g))
        .collect()
}

#[test]
fn every_cav_with_hdvs_behind_it_has_a_chain() {
    use VehicleKind::{Cav as C, Hdv as H};
    // 1 H, 2 C, 3–5 H, 6 C, 7 C, 8–9 H: chains behind 2 and 7; 6 has no HDV behind it.
    let v = platoon(&[
        (H, U),
        (C, CAV),
        (H, U),
        (H, U),
        (H, U),
        (C, CAV),
        (C, CAV),
        (H, U),
        (H, U),
    ]);
    let omega = [0.05, 0.1, 0.2, 0.3];
    let a = analyze_platoon(&v, 2.0, &omega).expect("valid");
    assert_eq!(a.chains.len(), 2);
    assert_eq!(
        (a.chains[0].cav, a.chains[0].hdvs.clone()),
        (2, vec![3, 4, 5])
    );
    assert_eq!((a.chains[1].cav, a.chains[1].hdvs.clone()), (7, vec![8, 9]));
    for (chain, n) in a.chains.iter().zip([3, 2]) {
        let want = chain_counts(&CAV, &vec![U; n], 2.0, &omega).expect("valid");
        assert_eq!(chain.n_star, Some(want.n_star));
        assert_eq!(chain.n_stable_min, Some(want.n_stable_min));
        assert_eq!(chain.n_safe_min, Some(want.n_safe_min));
        assert_eq!(chain.n_safe_spacing_min, Some(want.n_safe_spacing_min));
        assert_eq!(chain.counts_null_reason, None);
    }
    // The top level is the first chain's.
    assert_eq!(a.chain_cav, Some(2));
    assert_eq!(a.n_star, a.chains[0].n_star);
    assert_eq!(a.n_safe_spacing_min, a.chains[0].n_safe_spacing_min);
    assert!(a.locally_unstable.is_empty());
}

#[test]
fn a_cav_followed_by_a_cav_has_no_counts() {
    use VehicleKind::{Cav as C, Hdv as H};
    let a = analyze_platoon(&platoon(&[(C, CAV), (C, CAV), (H, U)]), 2.0, &[0.1]).expect("ok");
    assert_eq!(a.chain_cav, Some(1));
    assert_eq!(a.n_star, None);
    assert!(a.counts_null_reason.is_some());
    assert_eq!(a.chains.len(), 1);
    assert_eq!(a.chains[0].cav, 2);
}

#[test]
fn a_locally_unstable_driver_nulls_its_chain_and_says_so() {
    use VehicleKind::{Cav as C, Hdv as H};
    // Jiang's driver past its critical delay (≈ 1.06 s at V' = 1.19685).
    let jiang = LinearGains {
        k1: 0.41 * 1.196848834867331,
        k2: 0.41,
        k3: 0.5,
        lambda2_s: 0.0,
        tau_s: 1.2,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let v = platoon(&[(C, CAV), (H, U), (H, jiang), (C, CAV), (H, U)]);
    let a = analyze_platoon(&v, 2.0, &[0.1, 0.2]).expect("valid");
    assert_eq!(a.locally_unstable, vec![3]);
    assert!(!a.hdv[1].local_stability.stable);
    assert!(a.hdv[0].local_stability.stable);
    assert_eq!(a.n_star, None);
    assert_eq!(a.n_stable, None);
    let why = a.counts_null_reason.clone().expect("a reason");
    assert!(why.contains("vehicle 3") && why.contains("1.2 s"), "{why}");
    assert_eq!(a.chains[0].n_star, None);
    assert_eq!(a.chains[0].counts_null_reason, Some(why));
    // The second chain has only stable vehicles.
    assert!(a.chains[1].n_star.is_some());
}
