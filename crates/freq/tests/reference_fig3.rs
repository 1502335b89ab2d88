//! n_stable(ω), n_safe(ω), n*(ω), ω_c, ω̄ and the minima for the four populations of
//! `reference/fig3_recommended.json` (60 ordered HDVs behind the CAV (0, 1, 0.5),
//! η = 2, 500 frequencies).

mod common;

use common::{gains, ints, num, nums, reference, MaxErr};
use serde_json::Value;
use stopgo_freq::{
    abs_one_minus_t, abs_t, analyze_platoon, chain_counts, eq25_bound, even_values, gain_search,
    geomspace, GainSearchInput, LinearGains, PlatoonVehicle, VehicleKind,
};

/// Decisions whose stored margin is within this of a tie are not compared exactly.
const TIE: f64 = 1e-9;

fn setup(d: &Value, name: &str) -> (LinearGains, Vec<LinearGains>, Vec<f64>) {
    let cav = gains(&d["cav"]);
    let hdvs = d["scenarios"][name]["hdvs"]
        .as_array()
        .expect("hdvs")
        .iter()
        .map(gains)
        .collect();
    (cav, hdvs, nums(&d["omega"]))
}

#[test]
fn grid_is_numpy_geomspace() {
    let d = reference("fig3_recommended.json");
    let want = nums(&d["omega"]);
    let got = geomspace(0.001, 2.0, 500).expect("valid");
    assert_eq!(got.len(), want.len());
    assert_eq!((got[0], got[499]), (0.001, 2.0));
    let worst = got
        .iter()
        .zip(&want)
        .map(|(a, b)| (a / b - 1.0).abs())
        .fold(0.0, f64::max);
    eprintln!("geomspace max relative difference from numpy: {worst:e}");
    assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
}

#[test]
fn counts_match_for_all_four_populations() {
    let d = reference("fig3_recommended.json");
    assert_eq!(num(&d, "eta"), 2.0);
    let mut e_ln = MaxErr("ln|T_A|, ln|1-T_A|, ln|T_i|", 0.0);
    let mut e_wc = MaxErr("omega_c per HDV", 0.0);
    let mut e_25 = MaxErr("eq.25 per HDV", 0.0);
    let mut e_margin = MaxErr("tie margins", 0.0);
    let mut e_frac = MaxErr("fractional minima", 0.0);
    let mut compared = 0;
    for name in ["homo_nodelay", "homo_delay", "het_nodelay", "het_delay"] {
        let s = &d["scenarios"][name];
        let (cav, hdvs, omega) = setup(&d, name);
        assert_eq!(hdvs.len(), 60);
        let c = chain_counts(&cav, &hdvs, 2.0, &omega).expect("valid input");

        for (j, &w) in omega.iter().enumerate() {
            e_ln.check(
                abs_t(&cav, w).ln(),
                s["lnTA"][j].as_f64().expect("x"),
                1e-12,
                name,
            );
            let want = s["ln1mTA"][j].as_f64().expect("x");
            e_ln.check(abs_one_minus_t(&cav, w).ln(), want, 1e-12, name);
            for (i, g) in hdvs.iter().take(10).enumerate() {
                let want = s["lnT_first10"][i][j].as_f64().expect("x");
                e_ln.check(abs_t(g, w).ln(), want, 1e-12, name);
            }
        }
        for (i, g) in hdvs.iter().enumerate() {
            let want = s["omega_c_exact"][i].as_f64().expect("x");
            e_wc.check(c.omega_critical_rad_s[i], want, 1e-8, name);
            if let Some(w25) = eq25_bound(g).omega_rad_s {
                e_25.check(w25, s["omega0_eq25"][i].as_f64().expect("x"), 1e-10, name);
            }
        }
        e_wc.check(c.omega_bar_rad_s, num(s, "omega_bar"), 1e-8, name);

        let (want_s, want_e, want_star) =
            (ints(&s["n_stable"]), ints(&s["n_se"]), ints(&s["n_star"]));
        let (margin_s, margin_e) = (nums(&s["margin_stable"]), nums(&s["margin_se"]));
        for j in 0..omega.len() {
            let what = format!("{name} at omega[{j}] = {}", omega[j]);
            e_margin.check(c.margin_stable[j], margin_s[j], 1e-10, &what);
            e_margin.check(c.margin_safe[j], margin_e[j], 1e-10, &what);
            if margin_s[j] > TIE {
                assert_eq!(c.n_stable[j], want_s[j], "n_stable {what}");
                compared += 1;
            }
            if margin_e[j] > TIE {
                assert_eq!(c.n_safe[j], want_e[j], "n_safe {what}");
                compared += 1;
            }
            if margin_s[j] > TIE && margin_e[j] > TIE {
                assert_eq!(c.n_star_by_omega[j], want_star[j], "n_star {what}");
            }
        }

        let sc = &s["scalar"];
        assert_eq!(c.n_stable_min, num(sc, "n_stable") as i32, "{name}");
        assert_eq!(c.n_safe_min, num(sc, "n_se") as i32, "{name}");
        assert_eq!(c.n_star, num(sc, "n_star") as i32, "{name}");
        e_frac.check(c.n_stable_frac_min, num(sc, "nfrac_stable"), 1e-9, name);
        e_frac.check(c.n_safe_frac_min, num(sc, "nfrac_se"), 1e-9, name);
        assert_eq!(
            c.omega_limit_stable_rad_s,
            Some(num(sc, "argmin_omega_stable")),
            "{name}"
        );

        // The whole-platoon entry point gives the same counts.
        let mut platoon = vec![PlatoonVehicle::new(1, VehicleKind::Cav, cav)];
        platoon.extend(
            hdvs.iter()
                .enumerate()
                .map(|(i, g)| PlatoonVehicle::new(i + 2, VehicleKind::Hdv, *g)),
        );
        let a = analyze_platoon(&platoon, 2.0, &omega).expect("valid");
        assert_eq!(a.n_stable.as_deref(), Some(&c.n_stable[..]));
        assert_eq!(a.n_safe.as_deref(), Some(&c.n_safe[..]));
        assert_eq!(a.n_star, Some(c.n_star));
        assert_eq!(a.omega_bar_rad_s, c.omega_bar_rad_s);
        assert_eq!(a.chain_hdvs.len(), 60);
    }
    eprintln!("decisions compared exactly: {compared} of 4000");
    assert_eq!(compared, 4000, "every stored margin exceeds 1e-9");
}

/// The reference's `own_grid_optimum`: on k1, k2, k3 ∈ {0, 0.05, …, 1} the best CAV for the
/// heterogeneous delayed population is (0, 1, 0.5) with n* = 2 (k2 = η k3).
#[test]
fn gain_search_finds_the_reference_optimum() {
    let d = reference("fig3_recommended.json");
    let (cav, hdvs, omega) = setup(&d, "het_delay");
    let opt = &d["scenarios"]["het_delay"]["scalar"]["own_grid_optimum"];
    let axis = even_values(0.0, 1.0, 21);
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav,
        eta: 2.0,
        omega_rad_s: &omega,
        k1: &axis,
        k2: &axis,
        k3: &axis,
    };
    let r = gain_search(&input, None).expect("valid input");
    let best = r.best.expect("some triple is feasible");
    let want = nums(&opt["k"]);
    assert_eq!([best.k1, best.k2, best.k3], [want[0], want[1], want[2]]);
    assert_eq!(best.n_star, num(opt, "n_star") as i32);
    assert_eq!(best.n_stable, num(opt, "n_stable") as i32);
    assert_eq!(best.n_safe, num(opt, "n_se") as i32);
    let frac = num(opt, "nfrac_stable").min(num(opt, "nfrac_se"));
    assert!(
        (best.n_star_frac - frac).abs() < 1e-9,
        "{} vs {frac}",
        best.n_star_frac
    );
}
