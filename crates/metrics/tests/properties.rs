//! Properties of the safety metrics on random platoons (proptest).

use std::io::Cursor;

use proptest::prelude::*;
use stopgo_metrics::{
    drac_mps2, time_to_collision_s, trajectory_metrics, SafetyAccumulator, SafetyConfig,
    SafetyReport, Sample, TrajectoryMetricsConfig,
};
use stopgo_model::decimal::decimal_multiple;

/// A random platoon: `speed[k][i]`, `gap[k][i]` (spacing = gap + 5 m), vehicle 0 has none.
#[derive(Debug, Clone)]
struct Platoon {
    dt_s: f64,
    speed: Vec<Vec<f64>>,
    gap: Vec<Vec<f64>>,
}

fn platoon() -> impl Strategy<Value = Platoon> {
    (
        // Up to 20 vehicles: several screened runs of 8 followers and a partial one.
        2usize..20,
        2usize..25,
        prop_oneof![Just(0.05), Just(0.1), Just(0.5)],
    )
        .prop_flat_map(|(n, steps, dt_s)| {
            (
                prop::collection::vec(prop::collection::vec(0.0f64..30.0, n), steps),
                // Some overlap (gap < 0) is allowed: collisions must be handled too.
                prop::collection::vec(prop::collection::vec(-3.0f64..60.0, n), steps),
            )
                .prop_map(move |(speed, mut gap)| {
                    for g in &mut gap {
                        g[0] = f64::NAN;
                    }
                    Platoon { dt_s, speed, gap }
                })
        })
}

fn run(p: &Platoon, ttc_threshold_s: f64) -> SafetyReport {
    let n = p.speed[0].len();
    let config = SafetyConfig::new(ttc_threshold_s, p.dt_s)
        .and_then(|c| c.with_spacing_bounds(Some(7.0), Some(50.0)))
        .expect("valid");
    let mut acc = SafetyAccumulator::new(config, n).expect("valid");
    for (k, (v, g)) in p.speed.iter().zip(&p.gap).enumerate() {
        let h: Vec<f64> = g.iter().map(|g| g + 5.0).collect();
        let sample = Sample {
            speed_mps: v,
            spacing_m: &h,
            gap_m: g,
        };
        acc.observe(k as f64 * p.dt_s, &sample).expect("observe");
    }
    acc.finish()
}

/// The platoon as a CSV with positions (the reader computes spacings), vehicle ids from
/// `ids` (ascending), rows within each step in the order `row_order`, columns permuted.
fn csv(p: &Platoon, ids: &[u64], row_order: &[usize], columns_reversed: bool) -> String {
    let n = ids.len();
    let mut out = String::from(if columns_reversed {
        "note,v,x,vehicle,t\n"
    } else {
        "t,vehicle,x,v,note\n"
    });
    for (k, (v, g)) in p.speed.iter().zip(&p.gap).enumerate() {
        let t = k as f64 * p.dt_s;
        let mut x = vec![0.0; n];
        x[0] = 1000.0 + k as f64;
        for i in 1..n {
            x[i] = x[i - 1] - (g[i] + 5.0);
        }
        for &i in row_order {
            if columns_reversed {
                out.push_str(&format!("z,{},{},{},{t}\n", v[i], x[i], ids[i]));
            } else {
                out.push_str(&format!("{t},{},{},{},z\n", ids[i], x[i], v[i]));
            }
        }
    }
    out
}

/// The definitions of MODEL.md §6 applied sample by sample, with no screening or sentinel:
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

    /// Relabelling the vehicles consistently (ids through an increasing map, so the order
    /// along the road is kept), shuffling the rows within each step and permuting the
    /// columns changes nothing but the ids in the report.
    #[test]
    fn relabelling_changes_nothing(
        p in platoon(),
        offsets in prop::collection::vec(1u64..1000, 20),
        seed in any::<u64>(),
    ) {
        let n = p.speed[0].len();
        let plain: Vec<u64> = (0..n as u64).collect();
        let mut relabelled = Vec::with_capacity(n);
        let mut id = offsets[0] * 7;
        for off in offsets.iter().take(n) {
            id += off;
            relabelled.push(id);
        }
        let identity: Vec<usize> = (0..n).collect();
        let mut shuffled = identity.clone();
        // A seeded Fisher–Yates so the case can be replayed.
        let mut state = seed | 1;
        for i in (1..n).rev() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            shuffled.swap(i, (state % (i as u64 + 1)) as usize);
        }
        let config = TrajectoryMetricsConfig::default();
        let a = trajectory_metrics(Cursor::new(csv(&p, &plain, &identity, false).into_bytes()), &config)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let b = trajectory_metrics(Cursor::new(csv(&p, &relabelled, &shuffled, true).into_bytes()), &config)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&b.vehicle_ids, &relabelled);
        prop_assert_eq!(&a.safety, &b.safety);
        prop_assert_eq!(&a.amplitude, &b.amplitude);
        let (sa, sb) = (a.summary(), b.summary());
        for ((va, vb), id) in sa.vehicles.iter().zip(&sb.vehicles).zip(&relabelled) {
            prop_assert_eq!(vb.vehicle, *id);
            let mut vb = vb.clone();
            vb.vehicle = va.vehicle;
            prop_assert_eq!(va, &vb);
        }
    }

    /// The CSV path and the accumulator agree (the reader's spacing from positions is the
    /// gap + 5 m the accumulator was given, up to the rounding of the positions).
    #[test]
    fn csv_path_matches_the_accumulator(p in platoon(), thr in 0.5f64..6.0) {
        let n = p.speed[0].len();
        let ids: Vec<u64> = (0..n as u64).collect();
        let order: Vec<usize> = (0..n).collect();
        let config = TrajectoryMetricsConfig { ttc_threshold_s: thr, spacing_min_m: Some(7.0), spacing_max_m: Some(50.0), ..TrajectoryMetricsConfig::default() };
        let m = trajectory_metrics(Cursor::new(csv(&p, &ids, &order, false).into_bytes()), &config)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let direct = run(&p, thr);
        for (a, b) in m.safety.vehicles.iter().zip(&direct.vehicles) {
            match (a.min_gap_m, b.min_gap_m) {
                (Some(x), Some(y)) => prop_assert!((x - y).abs() < 1e-9),
                (x, y) => prop_assert_eq!(x, y),
            }
        }
    }
}
