//! The gain search against the per-triple analysis, its conventions, and its inputs.

mod common;

use common::tau_crit_closed_form;
use std::sync::atomic::{AtomicU64, Ordering};
use stopgo_freq::{
    chain_counts, check_gain_grid, even_values, gain_search, geomspace, is_feasible,
    parse_gain_range, FreqError, GainSearchInput, GainSearchResult, LinearGains,
    MAX_GAIN_GRID_POINTS,
};

fn population() -> Vec<LinearGains> {
    // Eight drivers around the mean of docs/model.md §7, one of them string stable.
    let mut v: Vec<LinearGains> = (0..7)
        .map(|i| {
            let alpha = 0.036 + 0.0012 * i as f64;
            LinearGains {
                k1: alpha * (1.15 + 0.02 * i as f64),
                k2: alpha,
                k3: 0.17 + 0.005 * i as f64,
                lambda2_s: 0.0,
                tau_s: 1.0 / (25.0 * alpha),
                ka: 0.0,
                actuator_lag_s: 0.0,
            }
        })
        .collect();
    v.insert(
        3,
        LinearGains {
            k1: 0.01,
            k2: 0.5,
            k3: 0.0,
            lambda2_s: 0.0,
            tau_s: 0.0,
            ka: 0.0,
            actuator_lag_s: 0.0,
        },
    );
    v
}

fn check_against_chain_counts(cav: LinearGains) {
    let hdvs = population();
    let omega = geomspace(0.01, 2.0, 80).expect("valid");
    let k1 = [0.0, 0.1, 0.4];
    let k2 = even_values(0.0, 1.2, 5);
    let k3 = [0.0, 0.3, 0.6, 1.0];
    let calls = AtomicU64::new(0);
    let last = AtomicU64::new(0);
    let report = |done: u64, total: u64| {
        calls.fetch_add(1, Ordering::Relaxed);
        last.fetch_max(done, Ordering::Relaxed);
        assert_eq!(total, 60);
    };
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav,
        eta: 2.0,
        omega_rad_s: &omega,
        k1: &k1,
        k2: &k2,
        k3: &k3,
    };
    let r = gain_search(&input, Some(&report)).expect("valid");
    assert_eq!(calls.load(Ordering::Relaxed), 15);
    assert_eq!(last.load(Ordering::Relaxed), 60);
    let mut best_star = -2;
    let mut feasible = 0;
    for (i1, &a) in k1.iter().enumerate() {
        for (i2, &b) in k2.iter().enumerate() {
            for (i3, &c) in k3.iter().enumerate() {
                let g = LinearGains {
                    k1: a,
                    k2: b,
                    k3: c,
                    ..cav
                };
                let got = (
                    r.n_stable[i1][i2][i3],
                    r.n_safe[i1][i2][i3],
                    r.n_star[i1][i2][i3],
                );
                if !is_feasible(&g) {
                    assert_eq!(got, (-2, -2, -2), "{g:?}");
                    continue;
                }
                feasible += 1;
                let want = chain_counts(&g, &hdvs, 2.0, &omega).expect("valid");
                assert_eq!(
                    got,
                    (want.n_stable_min, want.n_safe_min, want.n_star),
                    "{g:?}"
                );
                best_star = best_star.max(want.n_star);
            }
        }
    }
    assert!(
        feasible > 10 && feasible < 60,
        "both kinds of triple occur: {feasible}"
    );
    let best = r.best.expect("feasible triples exist");
    assert_eq!(best.n_star, best_star);
    let [i1, i2, i3] = best.index;
    assert_eq!((best.k1, best.k2, best.k3), (k1[i1], k2[i2], k3[i3]));
    assert_eq!(r.n_star[i1][i2][i3], best.n_star);
}

#[test]
fn search_equals_per_triple_counts() {
    check_against_chain_counts(LinearGains {
        k1: 0.0,
        k2: 0.0,
        k3: 0.0,
        lambda2_s: 1.125,
        tau_s: 0.0,
        ka: 0.0,
        actuator_lag_s: 0.0,
    });
}

#[test]
fn search_equals_per_triple_counts_with_delay_and_feed_forward() {
    // A CACC with communication delay: feasibility by the exact scan, T_A with e^{-jωτ}.
    check_against_chain_counts(LinearGains {
        k1: 0.0,
        k2: 0.0,
        k3: 0.0,
        lambda2_s: 0.6,
        tau_s: 0.2,
        ka: 0.3,
        actuator_lag_s: 0.0,
    });
}

#[test]
fn all_infeasible_has_no_best() {
    let hdvs = population();
    let omega = [0.1, 0.2];
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav: LinearGains {
            k1: 0.0,
            k2: 0.0,
            k3: 0.0,
            lambda2_s: 0.0,
            tau_s: 0.0,
            ka: 0.0,
            actuator_lag_s: 0.0,
        },
        eta: 2.0,
        omega_rad_s: &omega,
        // k2 = k3 = 0 with k1 > 0: eq. 39 lhs = −2 k1 < 0.
        k1: &[0.5],
        k2: &[0.0],
        k3: &[0.0],
    };
    let r = gain_search(&input, None).expect("valid");
    assert_eq!(r.n_star, vec![vec![vec![-2]]]);
    assert!(r.best.is_none());
}

#[test]
fn ranges_parse_like_the_spec() {
    assert_eq!(
        parse_gain_range("0:1:5").expect("ok"),
        [0.0, 0.25, 0.5, 0.75, 1.0]
    );
    assert_eq!(parse_gain_range("0.3:0.3:1").expect("ok"), [0.3]);
    let v = parse_gain_range("0:1:21").expect("ok");
    assert_eq!((v[0], v[20], v.len()), (0.0, 1.0, 21));
    assert!((v[7] - 0.35).abs() < 1e-16);
    for bad in [
        "0:1", "a:1:3", "0:1:0", "0:1:x", "0:1:1", "0:inf:3", "0:1:2:3", "0:1:-2",
    ] {
        assert!(
            matches!(parse_gain_range(bad), Err(FreqError::BadRange { .. })),
            "{bad}"
        );
    }
}

#[test]
fn an_axis_or_a_grid_beyond_the_cap_is_refused_before_it_is_built() {
    // 10^8 values would be 800 MB for the axis alone, and 7·10^10 scores behind it.
    match parse_gain_range("0:1:100000000") {
        Err(FreqError::BadRange { reason, .. }) => {
            assert!(
                reason.contains("100000000") && reason.contains("1000000"),
                "{reason}"
            )
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        parse_gain_range(&format!("0:1:{MAX_GAIN_GRID_POINTS}"))
            .expect("at the cap")
            .len(),
        MAX_GAIN_GRID_POINTS
    );
    assert_eq!(check_gain_grid([100, 100, 100]), Ok(MAX_GAIN_GRID_POINTS));
    let e = check_gain_grid([1000, 1000, 1000]).expect_err("10^9 triples");
    assert_eq!(
        e.to_string(),
        "1000 × 1000 × 1000 = 1000000000 gain triples is more than a search may score \
         (1000000): use fewer values"
    );
    // No overflow however long the axes a caller builds.
    assert!(check_gain_grid([usize::MAX, usize::MAX, 2]).is_err());
    // The library refuses it too, before scoring anything.
    let hdvs = population();
    let (k1, k2) = (even_values(0.0, 1.0, 1001), even_values(0.0, 1.0, 1000));
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav: LinearGains {
            k1: 0.0,
            k2: 1.0,
            k3: 0.5,
            lambda2_s: 1.0,
            tau_s: 0.0,
            ka: 0.0,
            actuator_lag_s: 0.0,
        },
        eta: 2.0,
        omega_rad_s: &[0.1, 0.2],
        k1: &k1,
        k2: &k2,
        k3: &[0.5],
    };
    assert!(matches!(
        gain_search(&input, None),
        Err(FreqError::GainGridTooLarge {
            points: 1_001_000,
            ..
        })
    ));
}

/// The search over [`population`] on 60 frequencies, η = 2.
fn search_population(cav: LinearGains, k1: &[f64], k2: &[f64], k3: &[f64]) -> GainSearchResult {
    let hdvs = population();
    let omega = geomspace(0.01, 2.0, 60).expect("valid");
    let input = GainSearchInput {
        hdvs: &hdvs,
        cav,
        eta: 2.0,
        omega_rad_s: &omega,
        k1,
        k2,
        k3,
    };
    gain_search(&input, None).expect("valid")
}

#[test]
fn a_delayed_cav_with_an_unstable_own_loop_is_excluded_and_counted() {
    let cav = LinearGains {
        k1: 0.0,
        k2: 0.0,
        k3: 0.0,
        lambda2_s: 0.6,
        tau_s: 0.8,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let (k1, k2, k3) = ([0.0, 0.3, 1.0], even_values(0.2, 3.0, 8), [0.5, 1.5]);
    let r = search_population(cav, &k1, &k2, &k3);
    let (mut unstable, mut infeasible) = (0, 0);
    for (i1, &a) in k1.iter().enumerate() {
        for (i2, &b) in k2.iter().enumerate() {
            for (i3, &c) in k3.iter().enumerate() {
                let g = LinearGains {
                    k1: a,
                    k2: b,
                    k3: c,
                    ..cav
                };
                if !is_feasible(&g) {
                    infeasible += 1;
                } else if g.tau_s >= tau_crit_closed_form(&g) {
                    unstable += 1;
                    assert_eq!(r.n_star[i1][i2][i3], -2, "{g:?}");
                } else {
                    assert!(r.n_star[i1][i2][i3] >= -1, "{g:?}");
                }
            }
        }
    }
    assert!(unstable > 0, "the grid reaches past the critical delay");
    assert_eq!(r.unstable_triples, unstable);
    assert_eq!(r.infeasible_triples, infeasible);
    let best = r.best.expect("stable triples exist");
    assert!(best.n_star >= -1);
    let ties = r
        .n_star
        .iter()
        .flatten()
        .flatten()
        .filter(|&&n| n == best.n_star)
        .count();
    assert_eq!(r.ties_at_best, ties as u64);
}

#[test]
fn the_best_point_on_an_upper_end_is_named() {
    // One k1, k3 axis stopping short: the paper's optimum wants k3 large.
    let cav = LinearGains {
        k1: 0.0,
        k2: 0.0,
        k3: 0.0,
        lambda2_s: 1.125,
        tau_s: 0.0,
        ka: 0.0,
        actuator_lag_s: 0.0,
    };
    let (k1, k2, k3) = ([0.0], even_values(0.0, 2.0, 11), even_values(0.0, 0.3, 4));
    let r = search_population(cav, &k1, &k2, &k3);
    let best = r.best.expect("feasible");
    let on_upper = |axis: &[f64], i: usize| i + 1 == axis.len();
    let want: Vec<String> = [
        ("k2", &k2[..], best.index[1]),
        ("k3", &k3[..], best.index[2]),
    ]
    .iter()
    .filter(|&&(_, a, i)| on_upper(a, i))
    .map(|&(n, a, i)| format!("{n} = {} (upper end)", a[i]))
    .collect();
    assert!(!want.is_empty(), "the grid is cut short: {best:?}");
    assert_eq!(r.best_on_edge, want);
    // k1 has one value: never an edge.
    assert!(r.best_on_edge.iter().all(|e| !e.starts_with("k1")));
}
