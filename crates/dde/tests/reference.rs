//! The exact DDE problems of `reference/dde_exact.json` (docs/model.md §8), for every method
//! where it makes sense, and measured convergence orders.

use serde_json::Value;
use stopgo_dde::{Config, DelaySystem, FnHistory, Integrator, Method, Past, StepOutcome};

fn reference() -> Value {
    stopgo_testdata::reference("dde_exact.json")
}

fn problem(name: &str) -> Value {
    reference()["problems"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == name)
        .cloned()
        .unwrap_or_else(|| panic!("problem {name} in reference"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// y'(t) = a y(t) + b y(t − τ).
struct Linear {
    a: f64,
    b: f64,
    delays: [f64; 1],
}

impl DelaySystem for Linear {
    type Event = ();
    fn dim(&self) -> usize {
        1
    }
    fn delays_s(&self) -> &[f64] {
        &self.delays
    }
    fn rhs(&mut self, _t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        dy[0] = self.a * y[0] + self.b * past.lag(0).value(0);
    }
}

/// Integrates from 0 and returns the solution at every multiple of `every_s` up to `t_end_s`
/// (both multiples of dt), plus the work counters.
fn solve<S: DelaySystem<Event = ()>, H: stopgo_dde::InitialHistory>(
    system: &mut S,
    history: &H,
    method: Method,
    dt_s: f64,
    every_s: f64,
    t_end_s: f64,
    component: usize,
) -> (Vec<f64>, stopgo_dde::Stats) {
    let mut integrator = Integrator::new(
        system,
        history,
        Config {
            method,
            dt_s,
            t0_s: 0.0,
        },
    )
    .unwrap();
    let steps = (t_end_s / dt_s).round() as u64;
    let every = (every_s / dt_s).round() as u64;
    let mut out = vec![integrator.state()[component]];
    for n in 1..=steps {
        match integrator.step(system) {
            StepOutcome::Advanced { .. } => {}
            other => panic!("unexpected {other:?}"),
        }
        if n % every == 0 {
            out.push(integrator.state()[component]);
        }
    }
    (out, integrator.stats())
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn constant_one() -> FnHistory<impl Fn(f64, &mut [f64], &mut [f64])> {
    FnHistory(|_t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = 1.0;
        dy[0] = 0.0;
    })
}

fn order(e_coarse: f64, e_fine: f64) -> f64 {
    (e_coarse / e_fine).log2()
}

#[test]
fn neg_delay_on_grid_matches_exact_values_and_is_fourth_order() {
    let p = problem("neg_delay_tau1");
    let exact = floats(&p["y_exact"]);
    let mut errors = Vec::new();
    for (dt, ref_err) in [
        (0.1, 1.3888888900082108e-07),
        (0.05, 8.680555552142977e-09),
        (0.025, 5.42534656089444e-10),
    ] {
        let mut sys = Linear {
            a: 0.0,
            b: -1.0,
            delays: [1.0],
        };
        let (y, stats) = solve(&mut sys, &constant_one(), Method::Rk4, dt, 0.1, 5.0, 0);
        let err = max_err(&y, &exact);
        // Same method, same interpolant as the reference implementation: its error is the
        // yardstick (a tenth more for rounding differences).
        assert!(
            err <= ref_err * 1.1,
            "dt {dt}: error {err:e} vs reference {ref_err:e}"
        );
        let steps = (5.0 / dt).round() as u64;
        assert_eq!(
            stats,
            stopgo_dde::Stats {
                steps,
                rhs_evals: 4 * steps
            }
        );
        eprintln!("dt {dt}: max error {err:.3e} (reference {ref_err:.3e})");
        errors.push(err);
    }
    for w in errors.windows(2) {
        let p = order(w[0], w[1]);
        assert!(p >= 3.8, "RK4 order on the grid {p}");
    }
    // Exact rationals at t = 1..5 (0, −1/2, −1/6, 5/24, 19/120) at dt = 0.025.
    let mut sys = Linear {
        a: 0.0,
        b: -1.0,
        delays: [1.0],
    };
    let (y, _) = solve(&mut sys, &constant_one(), Method::Rk4, 0.025, 1.0, 5.0, 0);
    let want = [1.0, 0.0, -0.5, -1.0 / 6.0, 5.0 / 24.0, 19.0 / 120.0];
    assert!(max_err(&y, &want) < 1e-9, "{y:?}");
}

#[test]
fn neg_delay_off_grid_is_second_order() {
    let p = problem("neg_delay_tau0.37");
    let exact = floats(&p["y_exact"]);
    let refs = [
        (0.1, 5.36000000000425e-05),
        (0.05, 3.355555555578649e-05),
        (0.025, 8.340972222076193e-06),
        (0.0125, 2.08333333229227e-06),
    ];
    let mut errors = Vec::new();
    for (dt, ref_err) in refs {
        let mut sys = Linear {
            a: 0.0,
            b: -1.0,
            delays: [0.37],
        };
        let (y, _) = solve(&mut sys, &constant_one(), Method::Rk4, dt, 0.1, 5.0, 0);
        let err = max_err(&y, &exact);
        assert!(
            err <= ref_err * 1.1,
            "dt {dt}: error {err:e} vs reference {ref_err:e}"
        );
        eprintln!("dt {dt}: max error {err:.3e} (reference {ref_err:.3e})");
        errors.push(err);
    }
    // Breaking points at multiples of 0.37 fall inside steps: the kinks limit a fixed-step
    // method to order 2. Over the last two halvings the measured order is 2.0.
    let p1 = order(errors[1], errors[2]);
    let p2 = order(errors[2], errors[3]);
    assert!(p1 >= 1.9 && p2 >= 1.9, "orders {p1} {p2}");
}

#[test]
fn smooth_exponential_off_grid_is_fourth_order() {
    let p = problem("smooth_exponential");
    let (a, b, tau, lam) = (
        p["a"].as_f64().unwrap(),
        p["b"].as_f64().unwrap(),
        p["tau"].as_f64().unwrap(),
        p["lam"].as_f64().unwrap(),
    );
    let exact = floats(&p["y_exact"]);
    let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = (lam * t).exp();
        dy[0] = lam * y[0];
    });
    let mut errors = Vec::new();
    for (dt, ref_err) in [
        (0.1, 1.5079458187683414e-07),
        (0.05, 9.122713917619762e-09),
        (0.025, 5.576702988285831e-10),
    ] {
        let mut sys = Linear {
            a,
            b,
            delays: [tau],
        };
        let (y, _) = solve(&mut sys, &history, Method::Rk4, dt, 0.5, 10.0, 0);
        let err = max_err(&y, &exact);
        assert!(
            err <= ref_err * 1.1,
            "dt {dt}: error {err:e} vs reference {ref_err:e}"
        );
        eprintln!("dt {dt}: max error {err:.3e} (reference {ref_err:.3e})");
        errors.push(err);
    }
    // The history is the solution, so there are no kinks: 4th order though τ is off the grid.
    for w in errors.windows(2) {
        assert!(order(w[0], w[1]) >= 3.8, "{errors:?}");
    }
}

/// Linearised delayed FVDM follower behind a sinusoidal leader known in closed form.
struct LinearFollower {
    k1: f64,
    alpha: f64,
    beta: f64,
    omega: f64,
    amplitude: f64,
    delays: [f64; 1],
}

impl DelaySystem for LinearFollower {
    type Event = ();
    fn dim(&self) -> usize {
        2
    }
    fn delays_s(&self) -> &[f64] {
        &self.delays
    }
    fn rhs(&mut self, t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let td = t - self.delays[0];
        let xi0 = self.amplitude * (self.omega * td).sin();
        let u0 = self.amplitude * self.omega * (self.omega * td).cos();
        let me = past.lag(0);
        let (xi1, u1) = (me.value(0), me.value(1));
        dy[0] = y[1];
        dy[1] = self.k1 * (xi0 - xi1) - self.alpha * u1 + self.beta * (u0 - u1);
    }
}

#[test]
fn linear_fvdm_follower_stays_on_its_exact_steady_state() {
    let p = problem("fvdm_linear_sinusoid_steady_state");
    let f = |k: &str| p[k].as_f64().unwrap();
    let (k1, alpha, beta, tau, omega, amp) =
        (f("k1"), f("alpha"), f("beta"), f("tau"), f("omega"), f("B"));
    let (abs_t, arg_t) = (f("absT"), f("argT"));
    let xi_exact = floats(&p["xi1_exact"]);
    let u_exact = floats(&p["u1_exact"]);
    let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
        let ph = omega * t + arg_t;
        y[0] = amp * abs_t * ph.sin();
        y[1] = amp * abs_t * omega * ph.cos();
        dy[0] = y[1];
        dy[1] = -amp * abs_t * omega * omega * ph.sin();
    });
    let mut errors = Vec::new();
    for (dt, ref_err) in [
        (0.1, 6.367898430781338e-10),
        (0.05, 4.67071936682828e-11),
        (0.025, 2.2278984213031094e-12),
    ] {
        let mut sys = LinearFollower {
            k1,
            alpha,
            beta,
            omega,
            amplitude: amp,
            delays: [tau],
        };
        let (xi, _) = solve(&mut sys, &history, Method::Rk4, dt, 5.0, 100.0, 0);
        let mut sys = LinearFollower {
            k1,
            alpha,
            beta,
            omega,
            amplitude: amp,
            delays: [tau],
        };
        let (u, _) = solve(&mut sys, &history, Method::Rk4, dt, 5.0, 100.0, 1);
        let err = max_err(&xi, &xi_exact).max(max_err(&u, &u_exact));
        // Errors this small are near rounding at the finest step: allow 1e-12 absolute.
        assert!(
            err <= ref_err * 1.1 + 1e-12,
            "dt {dt}: error {err:e} vs reference {ref_err:e}"
        );
        eprintln!("dt {dt}: max error {err:.3e} (reference {ref_err:.3e})");
        errors.push(err);
    }
    assert!(order(errors[0], errors[1]) >= 3.5, "{errors:?}");
}

#[test]
fn lower_order_methods_converge_at_their_order() {
    // Smooth problem, delay on the grid: Euler 1, Heun 2.
    let lam: f64 = -0.5;
    let (a, tau) = (-1.0, 0.5);
    let b = (lam - a) * (lam * tau).exp();
    let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = (lam * t).exp();
        dy[0] = lam * y[0];
    });
    let exact = (lam * 5.0).exp();
    for (method, want) in [
        (Method::Euler, 1.0),
        (Method::Heun, 2.0),
        (Method::Rk4, 4.0),
    ] {
        let errs: Vec<f64> = [0.05, 0.025, 0.0125]
            .iter()
            .map(|&dt| {
                let mut sys = Linear {
                    a,
                    b,
                    delays: [tau],
                };
                let (y, _) = solve(&mut sys, &history, method, dt, 5.0, 5.0, 0);
                (y[1] - exact).abs()
            })
            .collect();
        for w in errs.windows(2) {
            let p = order(w[0], w[1]);
            eprintln!("{method:?}: order {p:.3}");
            assert!(
                (p - want).abs() < 0.15,
                "{method:?}: order {p}, errors {errs:?}"
            );
        }
    }
}

#[test]
fn lag_shorter_than_step_converges() {
    // y' = a y + b y(t − τ) with τ = 0.03 below every step used: the delayed time falls inside
    // the step. The exact solution exp(λt) is smooth, so the order shows the method's.
    let lam: f64 = -0.5;
    let (a, tau) = (-1.0, 0.03);
    let b = (lam - a) * (lam * tau).exp();
    let history = FnHistory(move |t: f64, y: &mut [f64], dy: &mut [f64]| {
        y[0] = (lam * t).exp();
        dy[0] = lam * y[0];
    });
    let exact = (lam * 5.0).exp();
    let errs: Vec<f64> = [0.2, 0.1, 0.05]
        .iter()
        .map(|&dt| {
            let mut sys = Linear {
                a,
                b,
                delays: [tau],
            };
            let (y, stats) = solve(&mut sys, &history, Method::Rk4, dt, 5.0, 5.0, 0);
            // One extra first-stage evaluation per step after the first.
            assert_eq!(stats.rhs_evals, 5 * stats.steps - 1);
            (y[1] - exact).abs()
        })
        .collect();
    for w in errs.windows(2) {
        let p = order(w[0], w[1]);
        eprintln!("lag 0.03 < dt: order {p:.3}, errors {errs:?}");
        assert!(p >= 3.5, "order {p}, errors {errs:?}");
    }
}

#[test]
fn zero_delay_is_an_ode() {
    // y' = −y(t − 0): plain exponential decay, RK4 error at dt 0.1 is ~1e-7 relative.
    let mut sys = Linear {
        a: 0.0,
        b: -1.0,
        delays: [0.0],
    };
    let (y, stats) = solve(&mut sys, &constant_one(), Method::Rk4, 0.1, 1.0, 2.0, 0);
    assert!((y[2] - (-2.0f64).exp()).abs() < 1e-6, "{y:?}");
    assert_eq!(stats.rhs_evals, 80);
}
