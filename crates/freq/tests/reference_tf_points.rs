//! Transfer functions, closed forms, F, eq. 25, bands, ω_c and feasibility against
//! `reference/tf_points.json` (an independent Python/sympy implementation).

mod common;

use common::{gains, num, reference, MaxErr};
use stopgo_freq::{
    abs_one_minus_t, abs_t, critical_frequency, eq25_bound, eq39_lhs, is_feasible, local_stability,
    mag2_eq20, mag2_eq27, stability_margin, t_cav, t_hdv, Eq25Status,
};

#[test]
fn hdv_points_bands_and_critical_frequencies() {
    let d = reference("tf_points.json");
    let hdvs = d["hdv"].as_array().expect("hdv list");
    assert_eq!(hdvs.len(), 16);
    let mut e_t = MaxErr("T_i re/im", 0.0);
    let mut e_abs = MaxErr("|T_i|", 0.0);
    let mut e_20 = MaxErr("eq.20", 0.0);
    let mut e_f = MaxErr("F", 0.0);
    let mut e_25 = MaxErr("eq.25", 0.0);
    let mut e_band = MaxErr("band edges", 0.0);
    let mut e_wc = MaxErr("omega_c", 0.0);
    for h in hdvs {
        let name = format!("{} {}", h["name"], h["form"]);
        let g = gains(h);
        assert!((g.k_total() - num(h, "K")).abs() < 1e-15, "{name}: K");
        for p in h["points"].as_array().expect("points") {
            let w = num(p, "w");
            let t = t_hdv(&g, w);
            e_t.check(t.re, p["T"][0].as_f64().expect("re"), 1e-10, &name);
            e_t.check(t.im, p["T"][1].as_f64().expect("im"), 1e-10, &name);
            e_abs.check(abs_t(&g, w), num(p, "absT"), 1e-10, &name);
            e_20.check(mag2_eq20(&g, w), num(p, "mag2_eq20"), 1e-10, &name);
            e_f.check(stability_margin(&g, w), num(p, "F"), 1e-10, &name);
        }

        let b = eq25_bound(&g);
        match h["omega0_eq25_status"].as_str().expect("status") {
            "ok" => {
                assert_eq!(b.status, Eq25Status::Ok, "{name}");
                let got = b.omega_rad_s.expect("ok has a value");
                e_25.check(got, num(h, "omega0_eq25"), 1e-10, &name);
            }
            "stable_all_w" => {
                // The reference stores 0 here; we report null with this status (docs/model.md §5).
                assert_eq!(b.status, Eq25Status::StableAllOmega, "{name}");
                assert_eq!(b.omega_rad_s, None);
                assert_eq!(num(h, "omega0_eq25"), 0.0);
            }
            "inapplicable" => {
                assert_eq!(b.status, Eq25Status::Inapplicable, "{name}");
                assert!(
                    h["omega0_eq25"].is_null() && b.omega_rad_s.is_none(),
                    "{name}"
                );
            }
            other => panic!("unknown status {other}"),
        }

        let c = critical_frequency(&g).expect("valid gains");
        let bands = h["unstable_bands_exact"].as_array().expect("bands");
        assert_eq!(
            c.unstable_bands_rad_s.len(),
            bands.len(),
            "{name}: band count"
        );
        for (got, want) in c.unstable_bands_rad_s.iter().zip(bands) {
            e_band.check(got[0], want[0].as_f64().expect("lo"), 1e-10, &name);
            e_band.check(got[1], want[1].as_f64().expect("hi"), 1e-10, &name);
        }
        e_wc.check(c.omega_critical_rad_s, num(h, "omega_c_exact"), 1e-8, &name);
        assert_eq!(
            c.unstable_at_low_frequency,
            h["low_freq_unstable"].as_bool().expect("bool"),
            "{name}"
        );
        // The bound really bounds (and is exact without delay).
        if let Some(w25) = b.omega_rad_s {
            assert!(
                w25 >= c.omega_critical_rad_s - 1e-12,
                "{name}: eq.25 below omega_c"
            );
        }
    }
}

#[test]
fn cav_points_and_feasibility() {
    let d = reference("tf_points.json");
    let cavs = d["cav"].as_array().expect("cav list");
    assert_eq!(cavs.len(), 7);
    let mut e_t = MaxErr("T_A re/im", 0.0);
    let mut e_abs = MaxErr("|T_A|, |1-T_A|", 0.0);
    let mut e_27 = MaxErr("eq.27", 0.0);
    let mut e_39 = MaxErr("eq.39 lhs", 0.0);
    for c in cavs {
        let g = gains(c);
        let name = format!("cav {g:?}");
        assert!((g.k_total() - num(c, "KA")).abs() < 1e-15, "{name}: K_A");
        e_39.check(eq39_lhs(&g), num(c, "eq39_lhs"), 1e-10, &name);
        assert_eq!(
            is_feasible(&g),
            c["feasible"].as_bool().expect("bool"),
            "{name}"
        );
        for p in c["points"].as_array().expect("points") {
            let w = num(p, "w");
            let t = t_cav(&g, w);
            e_t.check(t.re, p["TA"][0].as_f64().expect("re"), 1e-10, &name);
            e_t.check(t.im, p["TA"][1].as_f64().expect("im"), 1e-10, &name);
            e_abs.check(abs_t(&g, w), num(p, "absTA"), 1e-10, &name);
            e_abs.check(abs_one_minus_t(&g, w), num(p, "abs1mTA"), 1e-10, &name);
            e_27.check(mag2_eq27(&g, w), num(p, "mag2_eq27"), 1e-10, &name);
        }
    }
}

/// The reference's rightmost characteristic root (found by its own root finder) decides
/// stability independently of the crossing analysis: stable iff its real part is negative.
#[test]
fn local_stability_agrees_with_the_rightmost_root() {
    let d = reference("tf_points.json");
    let hdvs = d["hdv"].as_array().expect("hdv list");
    let mut unstable = 0;
    for h in hdvs {
        let name = format!("{} {}", h["name"], h["form"]);
        let g = gains(h);
        let re = h["rightmost_char_root"][0].as_f64().expect("re");
        // No reference root lies so near the axis that the verdict is a matter of rounding.
        assert!(re.abs() > 1e-3, "{name}: {re}");
        let s = local_stability(&g);
        assert_eq!(s.stable, re < 0.0, "{name}: root {re}, {s:?}");
        unstable += usize::from(!s.stable);
    }
    // The set holds an unstable loop (Jiang's driver near its limit, with λ2 = 1.125).
    assert!(unstable >= 1);
}
