//! Properties of the CSV path on random platoons (proptest): what the reader makes of a
//! platoon written as a file is what the accumulator makes of the platoon itself.

use std::io::Cursor;

use proptest::prelude::*;
use stopgo_trajectory::{trajectory_metrics, TrajectoryMetricsConfig};

// The platoon generator and the direct run are stopgo-metrics' own (its property tests).
#[path = "../../metrics/tests/common/platoon.rs"]
mod platoon;
use platoon::{platoon, run, Platoon};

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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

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
