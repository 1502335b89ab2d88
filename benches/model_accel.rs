//! Cost of one acceleration evaluation (the runner's inner loop calls it at every RK4 stage it
//! does not reuse: twice a step for a driver whose every input is delayed, else four times).
//! Each iteration evaluates 1024 vehicles with distinct spacings, so the throughput line reads
//! directly as evaluations per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use stopgo_model::{
    CarFollowing, CavController, FvdmParams, HdvModel, IdmParams, LinearCavParams, Observation,
    OptimalVelocity,
};

const N: usize = 1024;

fn observations() -> Vec<Observation> {
    (0..N)
        .map(|i| {
            let x = i as f64 / N as f64;
            Observation::new(25.0 + 10.0 * x, 5.0, 19.0 + 2.0 * x, 0.5 - x, 0.1 * x)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let ov = OptimalVelocity::default();
    let obs = observations();
    let fvdm: Vec<FvdmParams> = (0..N)
        .map(|i| FvdmParams {
            alpha_per_s: 0.04 + 1e-5 * i as f64,
            beta_per_s: 0.185,
            tau_s: 1.0,
            shift_mps: 0.1,
        })
        .collect();
    let idm = IdmParams {
        v0_mps: 30.0,
        time_headway_s: 1.0,
        a_mps2: 1.0,
        b_mps2: 1.5,
        s0_m: 2.0,
        delta: 4.0,
        tau_s: 1.0,
        leader_length_m: 5.0,
    };
    let cav = LinearCavParams {
        k1: 0.0,
        k2: 1.0,
        k3: 0.5,
        lambda2_s: 1.125,
        lambda3_m: 7.0,
        v_star_mps: 20.1168,
        comm_delay_s: 0.0,
    };
    let hdv_enum: Vec<HdvModel> = fvdm.iter().map(|p| HdvModel::Fvdm(*p)).collect();
    // Per-vehicle arrays, as the runner keeps them (one group per variant).
    let idm: Vec<IdmParams> = vec![idm; N];
    let cav: Vec<CavController> = vec![CavController::Linear(cav); N];

    let mut g = c.benchmark_group("accel_1024");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("fvdm", |b| {
        b.iter(|| {
            fvdm.iter()
                .zip(&obs)
                .map(|(p, o)| p.accel_mps2(&ov, *o))
                .sum::<f64>()
        })
    });
    g.bench_function("fvdm_via_enum", |b| {
        b.iter(|| {
            hdv_enum
                .iter()
                .zip(&obs)
                .map(|(m, o)| m.accel_mps2(&ov, *o))
                .sum::<f64>()
        })
    });
    g.bench_function("idm", |b| {
        b.iter(|| {
            idm.iter()
                .zip(&obs)
                .map(|(p, o)| p.accel_mps2(&ov, *o))
                .sum::<f64>()
        })
    });
    g.bench_function("cav_linear", |b| {
        b.iter(|| {
            cav.iter()
                .zip(&obs)
                .map(|(c, o)| c.accel_mps2(&ov, *o))
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
