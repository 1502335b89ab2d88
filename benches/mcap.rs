//! The MCAP log's cost (`stopgo run --out`): the 1000-vehicle IDM platoon of
//! `benches/scenarios/idm-platoon-1000.json` (300 s at dt 0.1 s, 3001 recorded frames), run
//! bare and with the log written to a file beside it (zstd chunks compressed on the pool, the
//! default; the same compressed on the writer's thread; lz4). Throughput is in vehicle-steps
//! (followers × steps), as in `benches/run.rs`; the log's budget is set against the bare run.
//!
//! `cargo bench --bench mcap`, or e.g. `cargo bench --bench mcap -- mcap/every_step`.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::Observer;
use stopgo_sinks::mcap::{LogCompression, McapOptions, McapSink};

fn scenario_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenarios/idm-platoon-1000.json")
}

fn prepared(record_every: u64) -> Prepared {
    let loaded = LoadedScenario::from_file(&scenario_path()).expect("bench scenario");
    let overrides = Overrides {
        record_every: Some(record_every),
        ..Overrides::default()
    };
    Prepared::new(loaded, &overrides).expect("prepared")
}

/// One run, with the log written to `out` when given.
fn run(p: &Prepared, log: Option<(&Path, &McapOptions)>) -> u64 {
    let mut sim = p.simulation().expect("simulation");
    let cancel = AtomicBool::new(false);
    let end = match log {
        None => sim.run(&mut [], &cancel).expect("run"),
        Some((out, options)) => {
            let file = std::io::BufWriter::new(std::fs::File::create(out).expect("log file"));
            let mut sink = McapSink::create(file, options.clone()).expect("sink");
            let observers: &mut [&mut dyn Observer] = &mut [&mut sink];
            sim.run(observers, &cancel).expect("run")
        }
    };
    end.steps
}

fn bench_log(c: &mut Criterion) {
    let text = std::fs::read_to_string(scenario_path()).expect("bench scenario");
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("run.mcap");
    let every_step = prepared(1);
    let followers = every_step.population.len() as u64 - 1;
    let vehicle_steps = followers * every_step.settings.steps;
    let options = McapOptions {
        scenario_text: text,
        stopgo_version: "bench".into(),
        ..McapOptions::default()
    };
    let no_scene = McapOptions {
        scene_min_interval_s: 1e9,
        ..options.clone()
    };
    let lz4 = McapOptions {
        compression: LogCompression::Lz4,
        ..options.clone()
    };
    let one_thread = McapOptions {
        compression_threads: 0,
        ..options.clone()
    };
    let every_tenth = prepared(10);

    let mut g = c.benchmark_group("mcap");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8))
        .throughput(Throughput::Elements(vehicle_steps));
    g.bench_function("bare", |b| b.iter(|| run(&every_step, None)));
    g.bench_function("every_step", |b| {
        b.iter(|| run(&every_step, Some((&out, &options))))
    });
    g.bench_function("every_step_compressed_on_writer", |b| {
        b.iter(|| run(&every_step, Some((&out, &one_thread))))
    });
    g.bench_function("every_step_lz4", |b| {
        b.iter(|| run(&every_step, Some((&out, &lz4))))
    });
    g.bench_function("every_step_no_scene", |b| {
        b.iter(|| run(&every_step, Some((&out, &no_scene))))
    });
    g.bench_function("every_tenth_step", |b| {
        b.iter(|| run(&every_tenth, Some((&out, &options))))
    });
    g.finish();
}

criterion_group!(benches, bench_log);
criterion_main!(benches);
