//! Properties of the safety metrics on random platoons (proptest).

use proptest::prelude::*;
use stopgo_metrics::{drac_mps2, time_to_collision_s};
use stopgo_model::decimal::decimal_multiple;

#[path = "common/platoon.rs"]
mod platoon;
use platoon::{platoon, run, Platoon};

/// The definitions of docs/model.md §6 applied sample by sample, with no screening or sentinel:
/// (TET, TIT, min TTC, max DRAC) of follower `i`.
fn naive(p: &Platoon, i: usize, thr: f64) -> (f64, f64, Option<f64>, Option<f64>) {
    let (mut exposed, mut tit, mut min_ttc, mut max_drac) = (0u64, 0.0, None::<f64>, None::<f64>);
    for (v, g) in p.speed.iter().zip(&p.gap) {
        let closing = v[i] - v[i - 1];
        if let Some(ttc) = time_to_collision_s(g[i], closing) {
            if ttc <= thr {
                exposed += 1;
                tit += thr - ttc;
            }
            min_ttc = Some(min_ttc.map_or(ttc, |m| m.min(ttc)));
        }
        if let Some(d) = drac_mps2(g[i], closing) {
            max_drac = Some(max_drac.map_or(d, |m| m.max(d)));
        }
    }
    // TET is a count of samples times Δt, the decimal product when Δt is a short decimal
    // (3 · 0.2 is 0.6, not 0.6000000000000001).
    (
        decimal_multiple(exposed, p.dt_s),
        tit * p.dt_s,
        min_ttc,
        max_drac,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The accumulator (which screens divisions away) gives exactly the naive definitions.
    #[test]
    fn accumulator_equals_the_definitions(p in platoon(), thr in 0.0f64..20.0) {
        let r = run(&p, thr);
        for i in 1..p.speed[0].len() {
            let v = &r.vehicles[i];
            prop_assert_eq!((v.tet_s, v.tit_s2, v.min_ttc_s, v.drac_max_mps2), naive(&p, i, thr));
        }
    }

    /// TET is non-decreasing in TTC*: a larger threshold exposes a superset of samples.
    #[test]
    fn tet_grows_with_the_threshold(p in platoon(), a in 0.0f64..10.0, extra in 0.0f64..10.0) {
        let low = run(&p, a);
        let high = run(&p, a + extra);
        prop_assert!(high.tet_s >= low.tet_s);
        for (l, h) in low.vehicles.iter().zip(&high.vehicles) {
            prop_assert!(h.tet_s >= l.tet_s);
        }
    }

    /// 0 ≤ TIT ≤ TET · TTC*, per vehicle and for the platoon: each exposed sample adds
    /// TTC* − TTC ∈ [0, TTC*] times Δt. The 1e-12 relative slack is for the order of the
    /// floating-point sums (Σ(TTC* − TTC)·Δt against count·Δt·TTC*), nothing else.
    #[test]
    fn tit_is_bounded_by_tet_times_threshold(p in platoon(), thr in 0.0f64..10.0) {
        let r = run(&p, thr);
        prop_assert!(r.tit_s2 >= 0.0);
        prop_assert!(r.tit_s2 <= r.tet_s * thr * (1.0 + 1e-12));
        for v in &r.vehicles {
            prop_assert!(v.tit_s2 >= 0.0);
            prop_assert!(v.tit_s2 <= v.tet_s * thr * (1.0 + 1e-12));
            // And TET never exceeds the time observed.
            prop_assert!(v.tet_s <= p.speed.len() as f64 * p.dt_s * (1.0 + 1e-12));
        }
        // A collision is exposure whatever the threshold: TTC = 0.
        prop_assert_eq!(r.collided, r.vehicles.iter().any(|v| v.first_collision_s.is_some()));
        if r.collided {
            prop_assert!(r.tet_s > 0.0);
            prop_assert_eq!(r.min_ttc_s, Some(0.0));
        }
    }

    /// A platoon at one speed never closes in: no exposure, no TTC, no DRAC.
    #[test]
    fn uniform_speed_has_zero_exposure(p in platoon(), v in 0.0f64..40.0, thr in 0.0f64..100.0) {
        let mut p = p;
        for row in &mut p.speed {
            row.fill(v);
        }
        for row in &mut p.gap {
            for g in row.iter_mut().skip(1) {
                *g = g.abs() + 0.1;
            }
        }
        let r = run(&p, thr);
        prop_assert_eq!(r.tet_s, 0.0);
        prop_assert_eq!(r.tit_s2, 0.0);
        prop_assert_eq!(r.min_ttc_s, None);
        prop_assert_eq!(r.drac_max_mps2, None);
        prop_assert!(!r.collided);
    }
}
