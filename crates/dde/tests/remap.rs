//! An integrator rebuilt for a changed system (`Integrator::remap`) continues the kept
//! components' solution and starts the new ones from their filled history.

use stopgo_dde::{Config, DdeError, DelaySystem, FnHistory, Integrator, Method, Past, Source};

/// `y_c' = −y_c(t − 1)` for every component: with a constant history 1 up to t0 the exact
/// solution is the method of steps' `1 − s + (s − 1)²/2 − (s − 2)³/6` (s = t − t0, each term
/// from where it is positive), piecewise polynomial of degree ≤ 3, on which RK4 is exact to
/// rounding.
struct Decay {
    dim: usize,
}

impl DelaySystem for Decay {
    type Event = ();
    fn dim(&self) -> usize {
        self.dim
    }
    fn delays_s(&self) -> &[f64] {
        &[1.0]
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let lag = past.lag(0);
        for (c, d) in dy.iter_mut().enumerate() {
            *d = -lag.value(c);
        }
    }
}

fn exact(s: f64) -> f64 {
    let p = |x: f64| x.max(0.0);
    1.0 - s + p(s - 1.0).powi(2) / 2.0 - p(s - 2.0).powi(3) / 6.0
}

fn start(dim: usize) -> Integrator {
    let ones = FnHistory(|_t: f64, y: &mut [f64], dy: &mut [f64]| {
        y.fill(1.0);
        dy.fill(0.0);
    });
    let config = Config {
        method: Method::Rk4,
        dt_s: 0.05,
        t0_s: 0.0,
    };
    Integrator::new(&Decay { dim }, &ones, config).unwrap()
}

#[test]
fn kept_components_continue_and_new_ones_start_from_their_history() {
    let mut old = start(2);
    let mut sys = Decay { dim: 2 };
    // Past the longest delay, so that no read reaches back to the first start's kink.
    for _ in 0..30 {
        old.step(&mut sys);
    }
    let t_switch = old.t_s();
    // New order: a new component first, then old component 1; old component 0 leaves.
    let mut new_sys = Decay { dim: 2 };
    let mut new = old
        .remap(&new_sys, &[Source::New, Source::Kept(1)], |_, _| (1.0, 0.0))
        .unwrap();
    assert_eq!(new.t_s(), t_switch);
    assert_eq!(new.state()[1], old.state()[1]);
    for _ in 0..30 {
        new.step(&mut new_sys);
        old.step(&mut sys);
        let t = new.t_s();
        // The new component: the exact solution from its own start .
        assert!(
            (new.state()[0] - exact(t - t_switch)).abs() < 1e-12,
            "t = {t}"
        );
        // The kept one: the old solution, continued; so also the exact one from 0.
        assert!((new.state()[1] - exact(t)).abs() < 1e-12, "t = {t}");
        assert!((new.state()[1] - old.state()[1]).abs() < 1e-12, "t = {t}");
    }
}

#[test]
fn bad_sources_are_typed_errors() {
    let old = start(1);
    let sys = Decay { dim: 1 };
    let fill = |_: usize, _: f64| (0.0, 0.0);
    assert_eq!(
        old.remap(&sys, &[Source::Kept(3)], fill).err(),
        Some(DdeError::BadSource {
            index: 0,
            old: 3,
            dim: 1
        })
    );
    assert_eq!(
        old.remap(&sys, &[Source::New, Source::New], fill).err(),
        Some(DdeError::SourceCount {
            got: 2,
            expected: 1
        })
    );
}
