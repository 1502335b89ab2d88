//! Cost of calibration: one simulation of a 600 s follower at 10 Hz (the objective's unit of
//! work), and the whole IDM-with-delay fit of such a follower (one start, as the speed
//! comparison with scipy's differential evolution runs it). The follower is an IDM driver
//! with a 0.6 s delay behind a leader whose speed swings between about 8 and 22 m/s.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use stopgo_calibrate::follower::simulated_track;
use stopgo_calibrate::objective::objective_value;
use stopgo_calibrate::{fit_follower, FitSettings, FollowerRecord, ModelKind, Objective, Space};

const DT_S: f64 = 0.1;
const SAMPLES: usize = 6000;

fn record() -> FollowerRecord {
    let v: Vec<f64> = (0..SAMPLES)
        .map(|k| {
            let t = k as f64 * DT_S;
            15.0 + 5.0 * (0.05 * t).sin() + 2.0 * (0.31 * t).sin()
        })
        .collect();
    let mut x = vec![40.0];
    for k in 1..SAMPLES {
        x.push(x[k - 1] + 0.5 * (v[k - 1] + v[k]) * DT_S);
    }
    let mut r = FollowerRecord {
        source: "bench".into(),
        vehicle: "1".into(),
        leader: "0".into(),
        t0_s: 0.0,
        dt_s: DT_S,
        leader_x_m: x,
        leader_v_mps: v,
        leader_length_m: 5.0,
        spacing_m: vec![30.0; SAMPLES],
        speed_mps: vec![15.0; SAMPLES],
    };
    let truth = [30.0, 1.3, 1.2, 1.8, 2.5, 4.0, 0.6];
    let driver = ModelKind::Idm.driver(&truth, 5.0);
    let (s, sp) = simulated_track(&driver, &r, 1).expect("the truth does not collide");
    r.spacing_m = s;
    r.speed_mps = sp;
    r
}

fn bench(c: &mut Criterion) {
    let r = record();
    let driver = ModelKind::Idm.driver(&[28.0, 1.2, 1.0, 2.0, 2.0, 4.0, 0.5], 5.0);
    c.bench_function("calibrate/idm_objective_600s", |b| {
        b.iter(|| black_box(objective_value(&driver, &r, 1, Objective::Spacing)))
    });
    let space = Space::new(ModelKind::Idm, &[], &[]).expect("default space");
    let mut settings = FitSettings::new(space);
    settings.starts = 1;
    let mut group = c.benchmark_group("calibrate");
    group.sample_size(10);
    group.bench_function("idm_delay_fit_600s_one_start", |b| {
        b.iter(|| black_box(fit_follower(&r, &settings, 0)))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
