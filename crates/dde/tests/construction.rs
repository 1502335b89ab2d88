//! Bad construction is a typed error, never a panic; events and blow-ups are reported.

use stopgo_dde::{Config, DdeError, DelaySystem, FnHistory, Integrator, Method, Past, StepOutcome};

struct Sys {
    delays: Vec<f64>,
    dim: usize,
    growth: f64,
    stop_above: f64,
}

impl DelaySystem for Sys {
    type Event = &'static str;
    fn dim(&self) -> usize {
        self.dim
    }
    fn delays_s(&self) -> &[f64] {
        &self.delays
    }
    fn rhs(&mut self, _t: f64, y: &[f64], _past: &Past<'_>, dy: &mut [f64]) {
        for (d, y) in dy.iter_mut().zip(y) {
            *d = self.growth * y * y;
        }
    }
    fn event(&mut self, _t: f64, y: &[f64]) -> Option<&'static str> {
        (y[0] > self.stop_above).then_some("threshold")
    }
}

fn sys(delays: Vec<f64>) -> Sys {
    Sys {
        delays,
        dim: 1,
        growth: 0.0,
        stop_above: f64::INFINITY,
    }
}

fn ones() -> FnHistory<impl Fn(f64, &mut [f64], &mut [f64])> {
    FnHistory(|_t: f64, y: &mut [f64], dy: &mut [f64]| {
        y.fill(1.0);
        dy.fill(0.0);
    })
}

fn cfg(dt_s: f64) -> Config {
    Config {
        method: Method::Rk4,
        dt_s,
        t0_s: 0.0,
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let e = |s: Sys, c: Config| Integrator::new(&s, &ones(), c).err();
    assert_eq!(
        e(sys(vec![-0.1]), cfg(0.1)),
        Some(DdeError::BadDelay {
            index: 0,
            value: -0.1
        })
    );
    assert!(matches!(
        e(sys(vec![0.5, f64::NAN]), cfg(0.1)),
        Some(DdeError::BadDelay { index: 1, .. })
    ));
    assert!(matches!(
        e(sys(vec![f64::INFINITY]), cfg(0.1)),
        Some(DdeError::BadDelay { .. })
    ));
    assert_eq!(e(sys(vec![1.0]), cfg(0.0)), Some(DdeError::BadStep(0.0)));
    assert_eq!(e(sys(vec![1.0]), cfg(-0.1)), Some(DdeError::BadStep(-0.1)));
    assert!(matches!(
        e(sys(vec![1.0]), cfg(f64::NAN)),
        Some(DdeError::BadStep(_))
    ));
    let bad_start = Config {
        t0_s: f64::NAN,
        ..cfg(0.1)
    };
    assert!(matches!(
        e(sys(vec![1.0]), bad_start),
        Some(DdeError::BadStart(_))
    ));
    assert_eq!(
        e(
            Sys {
                dim: 0,
                ..sys(vec![])
            },
            cfg(0.1)
        ),
        Some(DdeError::Empty)
    );
    // A delay a billion steps long would need terabytes: refused with the size.
    assert!(matches!(
        e(
            Sys {
                dim: 1000,
                ..sys(vec![1e9])
            },
            cfg(0.1)
        ),
        Some(DdeError::HistoryTooLarge { .. })
    ));
    let nan_history = FnHistory(|t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = if t < -0.15 { f64::NAN } else { 1.0 };
        dy[0] = 0.0;
    });
    assert!(matches!(
        Integrator::new(&sys(vec![0.5]), &nan_history, cfg(0.1)).err(),
        Some(DdeError::NonFiniteHistory { component: 0, .. })
    ));
}

#[test]
fn history_is_sized_from_the_longest_delay() {
    // τ = 0.7 at dt 0.05: 14 rows back + 2 = 16 rows.
    let i = Integrator::new(&sys(vec![0.3, 0.7]), &ones(), cfg(0.05)).unwrap();
    assert_eq!(i.history_rows(), 16);
    assert_eq!(stopgo_dde::history_bytes(1000, 0.7, 0.05), 16 * 1000 * 16);
    // τ = 1.8 at dt 0.1: 18 + 2 = 20 rows, exactly (not rounded up to 32).
    let i = Integrator::new(&sys(vec![1.8, 0.0]), &ones(), cfg(0.1)).unwrap();
    assert_eq!(i.history_rows(), 20);
    assert_eq!(stopgo_dde::history_bytes(1000, 1.8, 0.1), 20 * 1000 * 16);
    // No delay at all: the current point and the one before it (the extrapolated cubic).
    let i = Integrator::new(&sys(vec![0.0]), &ones(), cfg(0.1)).unwrap();
    assert_eq!(i.history_rows(), 2);
}

#[test]
fn events_and_blow_ups_are_reported() {
    // y' = y², y(0) = 1: y = 1/(1 − t) blows up at t = 1.
    let mut s = Sys {
        growth: 1.0,
        stop_above: 10.0,
        ..sys(vec![0.2])
    };
    let mut i = Integrator::new(&s, &ones(), cfg(0.01)).unwrap();
    let stop = loop {
        match i.step(&mut s) {
            StepOutcome::Advanced { .. } => continue,
            other => break other,
        }
    };
    match stop {
        StepOutcome::Event { t_s, event } => {
            assert_eq!(event, "threshold");
            assert!(
                (t_s - 0.9).abs() < 0.02,
                "y crosses 10 at t = 0.9, got {t_s}"
            );
        }
        other => panic!("{other:?}"),
    }
    let mut s = Sys {
        growth: 1.0,
        ..sys(vec![0.2])
    };
    let mut i = Integrator::new(&s, &ones(), cfg(0.01)).unwrap();
    let stop = (0..1000)
        .map(|_| i.step(&mut s))
        .find(|o| !matches!(o, StepOutcome::Advanced { .. }));
    assert!(
        matches!(stop, Some(StepOutcome::NonFinite { component: 0, .. })),
        "{stop:?}"
    );
}

#[test]
fn asking_for_the_derivative_costs_nothing_extra() {
    let mut s = Sys {
        growth: -1.0,
        ..sys(vec![0.2])
    };
    let mut i = Integrator::new(&s, &ones(), cfg(0.1)).unwrap();
    for _ in 0..10 {
        let d = i.derivative(&mut s)[0];
        let y = i.state()[0];
        assert!((d + y * y).abs() < 1e-15);
        i.step(&mut s);
    }
    assert_eq!(i.stats().rhs_evals, 40);
}

#[test]
fn a_bad_history_is_reported_at_its_latest_time_whatever_the_size() {
    // Non-finite before t = −0.25 in the last component: the grid points −0.3, −0.4, … are
    // bad, and the one nearest t0 is named, also when the rows are filled on several threads
    // (40 000 components).
    for dim in [3, 40_000] {
        let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
            y.fill(1.0);
            dy.fill(0.0);
            if t < -0.25 {
                y[dim - 1] = f64::NAN;
            }
        });
        let system = Sys {
            dim,
            ..sys(vec![1.0])
        };
        match Integrator::new(&system, &history, cfg(0.1)).err() {
            Some(DdeError::NonFiniteHistory { t_s, component }) => {
                assert!((t_s + 0.3).abs() < 1e-12, "dim {dim}: t = {t_s}");
                assert_eq!(component, dim - 1);
            }
            other => panic!("dim {dim}: {other:?}"),
        }
    }
}
