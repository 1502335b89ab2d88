//! What the imperfections of docs/format.md §7 cost (the budget: within 1.3× the ideal run):
//! each case beside the same run without it. Throughput in vehicle-steps (followers × steps).
//!
//! `cargo bench --bench imperfections` (`-- cacc_100` for the V2V pair alone, `-- acc_100` for
//! the sensors').

use std::sync::atomic::AtomicBool;
use std::time::Duration;

mod common;

use common::{prepared, scenarios_dir, vehicle_steps};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use serde_json::json;
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::Observer;

/// One whole run with its summary, as `stopgo run` makes it.
fn run(p: &Prepared) -> u64 {
    let mut sim = p.simulation().expect("simulation");
    let mut s = p.summary_observer().expect("summary");
    let mut observers: Vec<&mut dyn Observer> = vec![&mut s];
    let end = sim
        .run(&mut observers, &AtomicBool::new(false))
        .expect("run");
    end.steps * p.population.len() as u64
}

fn bench_imperfections(c: &mut Criterion) {
    let mut g = c.benchmark_group("imperfections");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let ring = |noise: bool| {
        prepared("ring-fvdm-1000", |v| {
            v["time"]["duration_s"] = 300.into();
            if noise {
                v["vehicles"][0]["model"]["noise"] =
                    json!({"ou": {"sd_mps2": 0.1, "correlation_s": 2.0}});
            }
        })
    };
    let lagged = |lag: bool| {
        prepared("ring-fvdm-1000", |v| {
            v["time"]["duration_s"] = 300.into();
            if lag {
                v["vehicles"][0]["actuator_lag_s"] = 0.3.into();
            }
        })
    };
    // 100 CACCs behind a sine leader; with a 10 Hz link, bursty loss and a timeout (so that
    // fallbacks start and end) beside the ideal continuous feed-forward.
    let cacc = |link: bool| {
        let mut v = json!({"format": 1, "name": "cacc-100", "equilibrium_speed_mps": 25.0,
            "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 1.0,
                                         "omega_rad_s": 0.6}]},
            "vehicles": [{"type": "cav", "count": 100, "controller": {"type": "cacc",
                "kv": 0.6, "kp": 0.2, "lambda2_s": 0.6, "ka": 0.8, "comm_delay_s": 0.1}}],
            "time": {"dt_s": 0.05, "duration_s": 300.0, "method": "rk4"}});
        if link {
            v["vehicles"][0]["v2v"] = json!({"rate_hz": 10, "timeout_s": 0.3,
                "loss": {"gilbert_elliott": {"p_good_to_bad": 0.02, "p_bad_to_good": 0.1}}});
        }
        let text = v.to_string();
        let loaded =
            LoadedScenario::from_value(v, text, "cacc-100", &scenarios_dir()).expect("valid");
        Prepared::new(loaded, &Overrides::default()).expect("prepared")
    };
    // 100 ACCs behind a sine leader; with a noisy 10 Hz radar through the Kalman filter
    // beside exact continuous sensing.
    let acc = |radar: bool| {
        let mut v = json!({"format": 1, "name": "acc-100", "equilibrium_speed_mps": 25.0,
            "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 1.0,
                                         "omega_rad_s": 0.5}]},
            "vehicles": [{"type": "cav", "count": 100, "controller": {"type": "acc",
                "kv": 0.6, "kp": 0.2, "lambda2_s": 1.0}}],
            "time": {"dt_s": 0.05, "duration_s": 300.0, "method": "rk4"}});
        if radar {
            v["vehicles"][0]["perception"] = json!({"rate_hz": 10, "gap_sd_m": 0.5,
                "relative_speed_sd_mps": 0.25, "speed_sd_mps": 0.05,
                "filter": {"kalman": {"accel_sd_mps2": 2.0}}});
        }
        let text = v.to_string();
        let loaded =
            LoadedScenario::from_value(v, text, "acc-100", &scenarios_dir()).expect("valid");
        Prepared::new(loaded, &Overrides::default()).expect("prepared")
    };
    let cases = [
        ("ring_fvdm_1000", "ideal", ring(false)),
        ("ring_fvdm_1000", "ou_noise", ring(true)),
        ("ring_fvdm_1000", "actuator_lag_every_driver", lagged(true)),
        ("cacc_100", "ideal", cacc(false)),
        ("cacc_100", "v2v_bursty_loss", cacc(true)),
        ("acc_100", "ideal", acc(false)),
        ("acc_100", "radar_kalman", acc(true)),
    ];
    for (name, label, p) in &cases {
        g.throughput(Throughput::Elements(vehicle_steps(p)));
        g.bench_function(BenchmarkId::new(*name, label), |b| b.iter(|| run(p)));
    }
    g.finish();
}

criterion_group!(benches, bench_imperfections);
criterion_main!(benches);
