//! Seed ensembles through the library, as `stopgo run --seeds` and `stopgo analyze --seeds`
//! do them minus process start-up: the 21-vehicle paper platoon
//! (`scenarios/paper-het-delay.json`, 600 s at dt 0.05 s) over many seeds, on the default pool
//! (one worker per core). Throughput of the runs is in vehicle-steps (followers × steps).
//!
//! `cargo bench --bench ensemble`, or e.g. `cargo bench --bench ensemble -- analyze_seeds`.

use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stopgo_analysis::scenario_omegas;
use stopgo_ensemble::{analyze_seeds, run_ensemble, EnsembleOptions, SeedRange};
use stopgo_scenario::format::LoadedScenario;

fn paper() -> LoadedScenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-het-delay.json");
    LoadedScenario::from_file(&path).expect("paper scenario")
}

fn seeds(text: &str) -> SeedRange {
    text.parse().expect("seed range")
}

/// `analyze --seeds 1:41`: n* and ω̄ of 40 sampled populations on the scenario's 500-point grid.
fn analyze_40(c: &mut Criterion) {
    let loaded = paper();
    let omegas = scenario_omegas(&loaded).expect("grid");
    let mut g = c.benchmark_group("ensemble");
    g.sample_size(20);
    g.throughput(Throughput::Elements(40));
    g.bench_function("analyze_seeds_40", |b| {
        b.iter(|| {
            analyze_seeds(
                &loaded,
                seeds("1:41"),
                &omegas,
                None,
                &AtomicBool::new(false),
                &mut |_, _| {},
            )
            .expect("analysis")
        })
    });
    g.finish();
}

/// `run --seeds 1:1001`: 1000 whole runs with their summaries and each seed's n*.
fn run_1000(c: &mut Criterion) {
    let loaded = paper();
    let options = EnsembleOptions::default();
    let probe = run_ensemble(
        &loaded,
        seeds("1:1001"),
        &options,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .expect("ensemble");
    let mut g = c.benchmark_group("ensemble");
    // Each iteration takes seconds: criterion's smallest sample.
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(1));
    g.measurement_time(Duration::from_secs(60));
    g.throughput(Throughput::Elements(probe.vehicle_steps));
    g.bench_function("run_seeds_1000", |b| {
        b.iter(|| {
            run_ensemble(
                &loaded,
                seeds("1:1001"),
                &options,
                &AtomicBool::new(false),
                &mut |_, _| {},
            )
            .expect("ensemble")
        })
    });
    g.finish();
}

criterion_group!(benches, analyze_40, run_1000);
criterion_main!(benches);
