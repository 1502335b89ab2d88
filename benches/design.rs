//! `stopgo design` through the library minus process start-up: the paper's block of one CAV
//! and three drivers (`scenarios/paper-het-delay-3.json`), the default battery.
//!
//! - `screen_21`: the frequency-domain screen of a 21³ grid and the variants of its survivors;
//! - `design_small`: every run of a 3 × 3 × 3 grid's survivors on the five disturbances over
//!   4 seeds (throughput in vehicle-steps, to compare with `run --seeds`).
//!
//! `cargo bench --bench design`, e.g. `-- --warm-up-time 1 --measurement-time 3`.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stopgo_design::{Battery, DesignInput, DesignPlan, GainGrid, Thresholds};
use stopgo_scenario::format::LoadedScenario;

fn input(n: usize, seeds: &str) -> DesignInput {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-het-delay-3.json");
    let axis = |n: usize| {
        (0..n)
            .map(|i| i as f64 / (n - 1) as f64)
            .collect::<Vec<_>>()
    };
    DesignInput {
        loaded: LoadedScenario::from_file(&path).expect("scenario"),
        battery: Battery::default_battery(),
        seeds: seeds.parse().expect("seeds"),
        grid: GainGrid {
            k1: axis(n),
            k2: axis(n),
            k3: axis(n),
        },
        penetration: Vec::new(),
        min_n_star: None,
        thresholds: Thresholds::default(),
    }
}

fn screen_21(c: &mut Criterion) {
    let mut g = c.benchmark_group("design");
    g.sample_size(10);
    g.bench_function("screen_21", |b| {
        b.iter(|| DesignPlan::new(input(21, "0:40")).expect("plan"))
    });
    g.finish();
}

fn design_small(c: &mut Criterion) {
    let plan = DesignPlan::new(input(3, "0:4")).expect("plan");
    let runs: Vec<usize> = (0..plan.run_count()).collect();
    let mut steps = 0u64;
    plan.run(&runs, None, &AtomicBool::new(false), &mut |r| {
        steps += r.vehicle_steps;
        Ok(())
    })
    .expect("runs");
    let mut g = c.benchmark_group("design");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps));
    g.bench_function("design_small", |b| {
        b.iter(|| {
            plan.run(&runs, None, &AtomicBool::new(false), &mut |_| Ok(()))
                .expect("runs")
        })
    });
    g.finish();
}

criterion_group!(benches, screen_21, design_small);
criterion_main!(benches);
