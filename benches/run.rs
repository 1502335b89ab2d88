//! Whole runs through the library, as `stopgo run` does them minus process start-up and file
//! reading: scenario → population → integrator → steps → summary. Throughput is in
//! vehicle-steps (followers × steps). The scenarios are `benches/scenarios/*.json`; the
//! process-level figures of `docs/performance.md` come from the same files.
//!
//! `cargo bench --bench run` (all), or e.g. `cargo bench --bench run -- run/ring_fvdm_rk4`.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

mod common;

use common::{prepared, vehicle_steps};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stopgo_metrics::{SafetyAccumulator, SafetyConfig, Sample};
use stopgo_scenario::prepare::Prepared;
use stopgo_sim::background::Background;
use stopgo_sim::observer::{Frame, Observer, ObserverError};

/// The ring of `n` FVDM drivers at the spacing of the 1000-driver file, `steps` steps.
fn ring(n: usize, method: &str, steps: u64) -> Prepared {
    prepared("ring-fvdm-1000", |v| {
        v["vehicles"][0]["count"] = n.into();
        v["road"]["length_m"] = (30.125 * n as f64).into();
        v["time"]["method"] = method.into();
        v["time"]["duration_s"] = (0.1 * steps as f64).into();
    })
}

/// [`ring`] with RK4, recording every `every`-th step.
fn ring_recording(n: usize, steps: u64, every: u64) -> Prepared {
    prepared("ring-fvdm-1000", |v| {
        v["vehicles"][0]["count"] = n.into();
        v["road"]["length_m"] = (30.125 * n as f64).into();
        v["time"]["duration_s"] = (0.1 * steps as f64).into();
        v["time"]["record_every"] = every.into();
    })
}

/// One whole run; the summary observer on or off. Returns the vehicle-steps simulated.
fn run(p: &Prepared, summary: bool) -> u64 {
    let mut sim = p.simulation().expect("simulation");
    let mut s = p.summary_observer().expect("summary");
    let cancel = AtomicBool::new(false);
    let mut observers: Vec<&mut dyn Observer> = Vec::new();
    if summary {
        observers.push(&mut s);
    }
    let end = sim.run(&mut observers, &cancel).expect("run");
    end.steps * p.population.len() as u64
}

/// The streaming TTC/TET/TIT alone (the target "safety metrics ≤ 10 % of a run"), fed every
/// step as the summary feeds it.
struct SafetyOnly(SafetyAccumulator);

impl Observer for SafetyOnly {
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let sample = Sample {
            speed_mps: f.v_mps,
            spacing_m: f.spacing_m,
            gap_m: f.gap_m,
        };
        self.0.observe(f.t_s, &sample).map_err(ObserverError::from)
    }
}

fn run_background_summary(p: &Prepared) -> u64 {
    let mut sim = p.simulation().expect("simulation");
    let summary = p.summary_observer().expect("summary");
    let mut s = Background::spawn(summary).expect("thread");
    let cancel = AtomicBool::new(false);
    let end = sim.run(&mut [&mut s], &cancel).expect("run");
    std::hint::black_box(s.into_inner().expect("finished").into_summary());
    end.steps * p.population.len() as u64
}

fn run_safety_only(p: &Prepared) -> u64 {
    let mut sim = p.simulation().expect("simulation");
    let config = SafetyConfig::new(3.0, p.settings.dt_s).expect("safety config");
    let mut safety = SafetyOnly(SafetyAccumulator::new(config, p.population.len()).expect("n"));
    let cancel = AtomicBool::new(false);
    let end = sim.run(&mut [&mut safety], &cancel).expect("run");
    std::hint::black_box(safety.0.totals());
    end.steps * p.population.len() as u64
}

fn bench_goals(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    let cases = [
        ("ring_fvdm_rk4", ring(1000, "rk4", 3000)),
        ("ring_fvdm_euler", ring(1000, "euler", 3000)),
        ("idm_platoon_euler", prepared("idm-platoon-1000", |_| {})),
        (
            "idm_platoon_rk4",
            prepared("idm-platoon-1000", |v| v["time"]["method"] = "rk4".into()),
        ),
    ];
    for (name, p) in &cases {
        g.throughput(Throughput::Elements(vehicle_steps(p)));
        g.bench_function(BenchmarkId::new(*name, 1000), |b| b.iter(|| run(p, true)));
    }
    // The summary's safety and amplitude accumulators (fed every step): with and without.
    let p = ring(1000, "rk4", 3000);
    g.throughput(Throughput::Elements(vehicle_steps(&p)));
    for (label, on) in [("without", false), ("with", true)] {
        g.bench_function(BenchmarkId::new("summary_share", label), |b| {
            b.iter(|| run(&p, on))
        });
    }
    // The summary on a thread of its own, as `stopgo run` has it.
    g.bench_function(BenchmarkId::new("summary_share", "background"), |b| {
        b.iter(|| run_background_summary(&p))
    });
    // The safety metrics alone, against `summary_share/without`.
    g.bench_function(BenchmarkId::new("safety_share", "with"), |b| {
        b.iter(|| run_safety_only(&p))
    });
    // The summary with `time.record_every` 1 and 10, inline and on its own thread. It is
    // computed on every integration step whatever `record_every` (docs/model.md §6), so recording
    // less must not cost it more than recording everything.
    for every in [1u64, 10] {
        let p = ring_recording(1000, 3000, every);
        g.bench_function(
            BenchmarkId::new("summary_record_every", format!("inline_{every}")),
            |b| b.iter(|| run(&p, true)),
        );
        g.bench_function(
            BenchmarkId::new("summary_record_every", format!("background_{every}")),
            |b| b.iter(|| run_background_summary(&p)),
        );
    }
    g.finish();
}

fn bench_scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    // Vehicles: about 10^7 vehicle-steps per run (at least 100 steps).
    for n in [100usize, 1000, 10_000, 100_000] {
        let p = ring(n, "rk4", (10_000_000 / n as u64).max(100));
        g.throughput(Throughput::Elements(vehicle_steps(&p)));
        g.bench_function(BenchmarkId::new("scaling", n), |b| b.iter(|| run(&p, true)));
    }
    // Duration, 1000 vehicles.
    for seconds in [75u64, 300, 1200] {
        let p = ring(1000, "rk4", seconds * 10);
        g.throughput(Throughput::Elements(vehicle_steps(&p)));
        g.bench_function(BenchmarkId::new("duration_s", seconds), |b| {
            b.iter(|| run(&p, true))
        });
    }
    // Threads, on a platoon large enough to be cut into units (same results on each).
    let p = ring(100_000, "rk4", 100);
    g.throughput(Throughput::Elements(vehicle_steps(&p)));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        g.bench_function(BenchmarkId::new("threads_100000", threads), |b| {
            b.iter(|| pool.install(|| run(&p, true)))
        });
    }
    g.finish();
}

/// The optimal-velocity function's tanh against libm's, over 1000 spacings.
fn bench_tanh(c: &mut Criterion) {
    let mut g = c.benchmark_group("ov");
    let xs: Vec<f64> = (0..1000).map(|i| -3.0 + 6e-3 * i as f64).collect();
    let mut out = vec![0.0; xs.len()];
    g.throughput(Throughput::Elements(xs.len() as u64));
    g.bench_function("tanh/fast", |b| {
        b.iter(|| {
            for (o, &x) in out.iter_mut().zip(std::hint::black_box(&xs)) {
                *o = stopgo_model::ov::tanh(x);
            }
            std::hint::black_box(&out);
        })
    });
    g.bench_function("tanh/std", |b| {
        b.iter(|| {
            for (o, &x) in out.iter_mut().zip(std::hint::black_box(&xs)) {
                *o = x.tanh();
            }
            std::hint::black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, bench_goals, bench_scaling, bench_tanh);
criterion_main!(benches);
