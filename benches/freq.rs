//! Benchmarks: the gain search (21³ grid, 60 HDVs, 500 frequencies) and the analysis of
//! 1000 HDVs on 500 frequencies.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use stopgo_freq::{
    analyze_platoon, even_values, gain_search, geomspace, GainSearchInput, LinearGains,
    PlatoonVehicle, VehicleKind,
};

/// A deterministic heterogeneous population near docs/model.md §7's (no RNG needed).
fn hdvs(n: usize) -> Vec<LinearGains> {
    (0..n)
        .map(|i| {
            let u = ((i as f64 + 0.5) * 0.618_033_988_749_895).fract() - 0.5;
            let v = ((i as f64 + 0.5) * 0.414_213_562_373_095).fract() - 0.5;
            let alpha = 0.04 * (1.0 + 0.2 * u);
            LinearGains {
                k1: alpha * (1.2 + 0.2 * v),
                k2: alpha,
                k3: 0.185 * (1.0 + 0.2 * v),
                lambda2_s: 0.0,
                tau_s: 1.0 / (25.0 * alpha),
                ka: 0.0,
                actuator_lag_s: 0.0,
            }
        })
        .collect()
}

const CAV: LinearGains = LinearGains {
    k1: 0.0,
    k2: 1.0,
    k3: 0.5,
    lambda2_s: 1.125,
    tau_s: 0.0,
    ka: 0.0,
    actuator_lag_s: 0.0,
};

fn bench(c: &mut Criterion) {
    let omega = geomspace(0.001, 2.0, 500).unwrap_or_default();
    let population = hdvs(60);
    let axis = even_values(0.0, 1.0, 21);
    let input = GainSearchInput {
        hdvs: &population,
        cav: CAV,
        eta: 2.0,
        omega_rad_s: &omega,
        k1: &axis,
        k2: &axis,
        k3: &axis,
    };
    c.bench_function("optimize_21x21x21_60hdv_500w", |b| {
        b.iter(|| black_box(gain_search(black_box(&input), None).is_ok()))
    });

    let mut platoon = vec![PlatoonVehicle::new(1, VehicleKind::Cav, CAV)];
    platoon.extend(
        hdvs(1000)
            .into_iter()
            .enumerate()
            .map(|(i, g)| PlatoonVehicle::new(i + 2, VehicleKind::Hdv, g)),
    );
    c.bench_function("analyze_1000hdv_500w", |b| {
        b.iter(|| black_box(analyze_platoon(black_box(&platoon), 2.0, &omega).is_ok()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
