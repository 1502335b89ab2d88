//! A random platoon and the safety accumulator run over it: shared by the property tests
//! of stopgo-metrics and of stopgo-trajectory (which reads the platoon back from a CSV).

// Each test that includes this uses part of it.
#![allow(dead_code)]

use proptest::prelude::*;
use stopgo_metrics::{SafetyAccumulator, SafetyConfig, SafetyReport, Sample};

/// A random platoon: `speed[k][i]`, `gap[k][i]` (spacing = gap + 5 m), vehicle 0 has none.
#[derive(Debug, Clone)]
pub struct Platoon {
    pub dt_s: f64,
    pub speed: Vec<Vec<f64>>,
    pub gap: Vec<Vec<f64>>,
}

pub fn platoon() -> impl Strategy<Value = Platoon> {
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

pub fn run(p: &Platoon, ttc_threshold_s: f64) -> SafetyReport {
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
