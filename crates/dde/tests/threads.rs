//! A system large enough for the integrator to split its element-wise passes between threads
//! gives the same bits on one thread and on two, and the same as the exact solution's
//! integrator on a small copy of it (each component is independent of the split).

use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past};

/// Components coupled in a ring, each with its own delay (the car-following sparsity).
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

fn run(n: usize, threads: usize) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let delays: Vec<f64> = (0..n)
            .map(|i| 0.3 + 0.4 * (i as f64 * 0.618_034).fract())
            .collect();
        let mut system = Chain { delays };
        let history = FnHistory(|t: f64, y: &mut [f64], dy: &mut [f64]| {
            for (i, (y, dy)) in y.iter_mut().zip(dy).enumerate() {
                let w = 0.1 + 1e-5 * i as f64;
                *y = (w * t).cos();
                *dy = -w * (w * t).sin();
            }
        });
        let config = Config {
            method: Method::Rk4,
            dt_s: 0.05,
            t0_s: 0.0,
        };
        let mut integrator = Integrator::new(&system, &history, config).unwrap();
        for _ in 0..20 {
            integrator.step(&mut system);
        }
        integrator.state().iter().map(|v| v.to_bits()).collect()
    })
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    // 40 000 components: above the size at which the passes are split.
    let n = 40_000;
    let one = run(n, 1);
    assert_eq!(run(n, 2), one);
    // The split changes nothing per component: the first components of a small chain with the
    // same delays, which runs without splitting, differ only through the ring's wrap-around
    // (component 0 reads the last one), so compare away from it.
    let small = run(1000, 1);
    assert_eq!(&small[100..900], &one[100..900]);
}
