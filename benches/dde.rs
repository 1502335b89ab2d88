//! The integrator's own cost: 1000 components, each with its own delay in [0.3, 0.7] s,
//! dt 0.05 s, RK4; each component reads itself and its neighbour at its delay (the sparsity of
//! car-following). Throughput is in component-steps.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past};

struct Chain {
    delays: Vec<f64>,
}

impl DelaySystem for Chain {
    type Event = ();
    fn dim(&self) -> usize {
        self.delays.len()
    }
    fn delays_s(&self) -> &[f64] {
        &self.delays
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let n = dy.len();
        for (i, d) in dy.iter_mut().enumerate() {
            let p = past.lag(i);
            let lead = if i == 0 { n - 1 } else { i - 1 };
            *d = -0.5 * p.value(i) + 0.3 * p.value(lead);
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("dde");
    let steps = 200u64;
    for n in [1000usize] {
        for method in [Method::Euler, Method::Rk4] {
            // Delays spread evenly over [0.3, 0.7] s, off the 0.05 s grid for most components.
            let delays: Vec<f64> = (0..n)
                .map(|i| 0.3 + 0.4 * (i as f64 * 0.618_034).fract())
                .collect();
            let history = FnHistory(|t: f64, y: &mut [f64], dy: &mut [f64]| {
                y.fill((0.1 * t).cos());
                dy.fill(-0.1 * (0.1 * t).sin());
            });
            group.throughput(Throughput::Elements(n as u64 * steps));
            group.bench_with_input(
                BenchmarkId::new(format!("{method:?}").to_lowercase(), n),
                &n,
                |b, _| {
                    let mut system = Chain {
                        delays: delays.clone(),
                    };
                    let config = Config {
                        method,
                        dt_s: 0.05,
                        t0_s: 0.0,
                    };
                    let mut integrator = Integrator::new(&system, &history, config).unwrap();
                    b.iter(|| {
                        for _ in 0..steps {
                            integrator.step(&mut system);
                        }
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
