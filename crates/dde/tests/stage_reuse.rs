//! The promise of `Past::stage_key` and `Past::settled`: two evaluations at the same key read a
//! settled lag identically (bit for bit), so a system may reuse what it computed from it; and
//! which lags are settled at which stage, for every method.

use std::collections::HashMap;

use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past, StageKey};

/// Delays: zero, shorter than the step, the step itself, a hair above it (snapped to the
/// grid), and three longer ones off the grid.
const DELAYS: [f64; 7] = [0.0, 0.04, 0.1, 0.1 + 1e-13, 0.13, 0.25, 1.0];
const DT: f64 = 0.1;

/// Per lag: (settled, value bits, derivative bits).
type Lags = Vec<(bool, u64, u64)>;
/// One evaluation: its key and its lags.
type Record = (StageKey, Lags);

/// A damped delayed oscillator in two components, every lag feeding back (so the values move).
struct Logger {
    records: Vec<Record>,
}

impl DelaySystem for Logger {
    type Event = ();
    fn dim(&self) -> usize {
        2
    }
    fn delays_s(&self) -> &[f64] {
        &DELAYS
    }
    fn rhs(&mut self, _t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let mut lags = Vec::new();
        let mut pull = 0.0;
        for k in 0..DELAYS.len() {
            let view = past.lag(k);
            let [x, v] = view.values::<2>(0);
            assert_eq!(x.to_bits(), view.value(0).to_bits());
            pull += 0.1 * x + 0.05 * v;
            lags.push((past.settled(k), x.to_bits(), view.derivative(1).to_bits()));
        }
        assert_eq!(
            past.all_settled(4..7),
            lags[4..].iter().all(|l| l.0),
            "all_settled agrees with settled"
        );
        self.records.push((past.stage_key(), lags));
        dy[0] = y[1];
        dy[1] = -pull;
    }
}

fn records(method: Method, steps: usize) -> Vec<Record> {
    let mut system = Logger {
        records: Vec::new(),
    };
    let history = FnHistory(|t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = (0.7 * t).sin();
        y[1] = 0.7 * (0.7 * t).cos();
        dy[0] = y[1];
        dy[1] = -0.49 * y[0];
    });
    let config = Config {
        method,
        dt_s: DT,
        t0_s: 0.0,
    };
    let mut integrator = Integrator::new(&system, &history, config).unwrap();
    for _ in 0..steps {
        integrator.step(&mut system);
    }
    system.records
}

#[test]
fn settled_lags_read_the_same_bits_at_the_same_stage_time() {
    for method in [Method::Euler, Method::Heun, Method::Rk4] {
        let records = records(method, 40);
        let mut by_key: HashMap<StageKey, Vec<&Lags>> = HashMap::new();
        for (key, lags) in &records {
            by_key.entry(*key).or_default().push(lags);
        }
        let mut compared = 0;
        for evaluations in by_key.values() {
            for pair in evaluations.windows(2) {
                for (a, b) in pair[0].iter().zip(pair[1]) {
                    if a.0 && b.0 {
                        assert_eq!((a.1, a.2), (b.1, b.2), "{method:?}");
                        compared += 1;
                    }
                }
            }
        }
        // Repeated keys: RK4's middle stages and every step boundary (RK4, Heun); the first
        // stage's second pass (a lag is shorter than the step) for all three.
        assert!(compared > 0, "{method:?}");
    }
}

#[test]
fn which_lags_are_settled() {
    // RK4 calls per step: stage 1 (twice from step 1 on: a lag is shorter than the step, so
    // the first stage is evaluated again with its own derivative), stages 2, 3 and 4.
    let records = records(Method::Rk4, 10);
    let mut stages = vec![1, 2, 3, 4];
    for _ in 1..10 {
        stages.extend([1, 1, 2, 3, 4]);
    }
    assert_eq!(records.len(), stages.len());
    for (i, ((key, lags), &stage)) in records.iter().zip(&stages).enumerate() {
        let middle = stage == 2 || stage == 3;
        for (k, &tau) in DELAYS.iter().enumerate() {
            // Zero delay reads the stage state: never. A step or less (τ = dt + 1e-13 snaps to
            // τ = dt): at the middle stages only. Longer than a step: at every stage.
            let want = tau > 0.0 && (middle || k >= 4);
            assert_eq!(lags[k].0, want, "τ = {tau} at stage {stage} (call {i})");
        }
        // Keys: stages 2 and 3 share one; stage 4 shares the next step's first stage's.
        let next = records.get(i + 1).map(|r| r.0);
        match stage {
            2 | 4 => assert_eq!(next, records.get(i + 1).map(|_| *key)),
            3 => assert_ne!(next, Some(*key)),
            _ => {}
        }
    }
}
