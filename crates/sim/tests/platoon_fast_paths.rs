//! The platoon's fast paths against the plain one: reusing accelerations at repeated stage times,
//! the AVX2/AVX-512 builds, and units on threads must all give the plain evaluation's
//! bits, on a platoon that exercises every model, every kind of delay and the leader.

use std::path::Path;

use stopgo_dde::{Config, FnHistory, Integrator, Method};

use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
use stopgo_sim::platoon::{FastPaths, Platoon, UNIT_VEHICLES};

/// Every model; FVDM delays longer than, shorter than and between the step and 1.5 steps;
/// CACCs without communication delay (they read the predecessor's acceleration of the same
/// pass); a braking leader and an acceleration override.
const MIXED: &str = r#"{
  "format": 1, "name": "mixed", "equilibrium_speed_mps": 20.0,
  "leader": {"perturbation": [
    {"type": "brake", "decel_mps2": 2.0, "start_s": 1.0, "duration_s": 2.0, "recover_mps2": 1.0},
    {"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.7}]},
  "disturbances": [{"vehicle": 9, "accel_mps2": -1.5, "start_s": 2.0, "duration_s": 1.0}],
  "vehicles": [
    {"type": "hdv", "count": 4, "model": {"type": "fvdm", "alpha_per_s": [0.5, 0.4, 0.6, 0.5],
      "beta_per_s": 0.3, "tau_s": [1.0, 0.05, 0.13, 0.1]}},
    {"type": "cav", "count": 2, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.2, "ka": 0.3}},
    {"type": "cav", "count": 2, "controller": {"type": "acc", "kv": 0.5, "kp": 0.2,
      "comm_delay_s": 0.3}},
    {"type": "hdv", "count": 2, "model": {"type": "idm", "tau_s": 0.5}},
    {"type": "hdv", "count": 1, "model": {"type": "idm", "delta": 3.0}},
    {"type": "cav", "count": 2, "controller": {"type": "cacc_multi", "kv": 0.5, "kp": 0.2,
      "ka": 0.2, "predecessors": 2, "comm_delay_s": 0.2}},
    {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.1, "k2": 0.5, "k3": 0.5,
      "lambda2_s": 1.125, "lambda3_m": 7.0}},
    {"type": "hdv", "count": 2, "model": {"type": "ovm", "alpha_per_s": 0.5, "tau_s": 0.3}},
    {"type": "hdv", "count": 1, "model": {"type": "linear", "k1": 0.05, "k2": 0.04, "k3": 0.19,
      "tau_s": 1.0, "spacing_m": 30.0}},
    {"type": "cav", "count": 3, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.2, "ka": 0.3},
      "accel_bounds_mps2": [-3.0, 0.05]}
  ],
  "time": {"dt_s": 0.1, "duration_s": 8.0}
}"#;

fn prepared(json: &str) -> Prepared {
    let loaded = LoadedScenario::from_text(json, "test.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

/// Every state of `steps` steps of `method`, as bits, with the platoon set up by `setup`.
fn run(
    p: &Prepared,
    method: Method,
    unit_vehicles: usize,
    setup: impl Fn(&mut Platoon),
) -> Vec<u64> {
    let mut platoon = Platoon::with_units(
        &p.population,
        p.leader.clone(),
        p.overrides.clone(),
        unit_vehicles,
    );
    setup(&mut platoon);
    let pop = &p.population;
    let history =
        FnHistory(|t, y: &mut [f64], dy: &mut [f64]| Platoon::equilibrium_state(pop, t, y, dy));
    let config = Config {
        method,
        dt_s: p.settings.dt_s,
        t0_s: 0.0,
    };
    let mut integrator = Integrator::new(&platoon, &history, config).unwrap();
    let mut bits = Vec::new();
    for _ in 0..p.settings.steps {
        integrator.step(&mut platoon);
        bits.extend(integrator.state().iter().map(|v| v.to_bits()));
    }
    bits
}

/// `count` FVDM drivers 30.125 m apart on a ring, delays uniform from 0.05 s (shorter
/// than the step) to `tau_max_s`, a little position noise.
fn fvdm_ring(count: usize, tau_max_s: f64, duration_s: f64) -> String {
    format!(
        r#"{{"format": 1, "name": "ring", "road": {{"type": "ring", "length_m": {}}},
          "vehicles": [{{"type": "hdv", "count": {count}, "model": {{"type": "fvdm",
            "alpha_per_s": {{"normal": {{"mean": 0.5, "sd": 0.05}}}}, "beta_per_s": 0.2,
            "tau_s": {{"uniform": {{"min": 0.05, "max": {tau_max_s}}}}}}}}}],
          "initial": {{"type": "equilibrium", "position_noise_m": 0.5}},
          "time": {{"dt_s": 0.1, "duration_s": {duration_s}}}}}"#,
        30.125 * count as f64
    )
}

fn plain(p: &mut Platoon) {
    p.set_fast_paths(FastPaths::NONE);
}

#[test]
fn reused_accelerations_are_the_recomputed_ones() {
    let p = prepared(MIXED);
    for method in [Method::Euler, Method::Heun, Method::Rk4] {
        let fast = run(&p, method, UNIT_VEHICLES, |_| {});
        let slow = run(&p, method, UNIT_VEHICLES, |pl| {
            pl.set_fast_paths(FastPaths {
                reuse_settled: false,
                ..FastPaths::ALL
            })
        });
        assert_eq!(fast, slow, "{method:?}");
    }
    // The platoon moved: the leader braked and every follower reacted.
    let bits = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
    let last = &bits[bits.len() - 2 * (p.population.len() - 1)..];
    assert!(last
        .iter()
        .skip(1)
        .step_by(2)
        .all(|&v| (f64::from_bits(v) - 20.0).abs() > 1e-6));
}

#[test]
fn wide_and_baseline_builds_agree_bit_for_bit() {
    let p = prepared(MIXED);
    let wide = run(&p, Method::Rk4, UNIT_VEHICLES, |pl| {
        pl.set_fast_paths(FastPaths {
            reuse_settled: false,
            ..FastPaths::ALL
        })
    });
    let baseline = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
    assert_eq!(wide, baseline);
}

#[test]
fn the_flat_gather_gives_the_bits_of_the_lag_views() {
    // FVDM drivers with their own delays, some shorter than the step: after the first
    // τmax/dt steps every piece but the first vehicle's goes through `Past::rows`.
    let ring = fvdm_ring(101, 1.4, 6.0);
    // IDM drivers (δ = 4: the vectorised loop) without delay: they read the current stage
    // state; and with a delay.
    let idm = |tau: f64| {
        format!(
            r#"{{"format": 1, "name": "idm", "equilibrium_speed_mps": 20.0,
              "leader": {{"perturbation": [{{"type": "sine", "amplitude_mps": 1.0,
                "omega_rad_s": 0.2}}]}},
              "vehicles": [{{"type": "hdv", "count": 60, "model": {{"type": "idm",
                "time_headway_s": {{"uniform": {{"min": 0.9, "max": 1.5}}}},
                "tau_s": {tau}}}}}],
              "time": {{"dt_s": 0.1, "duration_s": 6.0}}}}"#
        )
    };
    let (idm0, idm1) = (idm(0.0), idm(0.4));
    for json in [&ring, MIXED, &idm0, &idm1] {
        let p = prepared(json);
        for method in [Method::Euler, Method::Rk4] {
            let views = run(&p, method, UNIT_VEHICLES, |pl| {
                pl.set_fast_paths(FastPaths {
                    flat_gather: false,
                    ..FastPaths::ALL
                })
            });
            for wide in [false, true] {
                let flat = run(&p, method, UNIT_VEHICLES, |pl| {
                    pl.set_fast_paths(FastPaths {
                        simd: wide,
                        ..FastPaths::ALL
                    })
                });
                assert_eq!(flat, views, "{method:?}, wide {wide}");
            }
        }
    }
}

#[test]
fn threads_and_units_do_not_change_results() {
    let p = prepared(MIXED);
    let one = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
    for unit in [1, 2, 3, 5] {
        let platoon = Platoon::with_units(&p.population, None, Vec::new(), unit);
        let starts = platoon.unit_starts();
        assert!(starts.len() > 1);
        // No unit starts at a CACC without communication delay (vehicles 5, 6, 18–20):
        // each reads its predecessor's acceleration of the same pass.
        for start in starts {
            assert!(![5, 6, 18, 19, 20].contains(&start), "unit at {start}");
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let cut = pool.install(|| run(&p, Method::Rk4, unit, |_| {}));
            assert_eq!(cut, one, "units of {unit} on {threads} threads");
        }
    }
}

#[test]
fn a_ring_reuses_and_cuts_the_same_way() {
    let p = prepared(&fvdm_ring(40, 0.4, 5.0));
    let one = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    assert_eq!(pool.install(|| run(&p, Method::Rk4, 7, |_| {})), one);
}

/// A ring of IDM drivers and one CACC without communication delay, the CACC listed first
/// or second: the same traffic, each vehicle one place further round. Listed first, the
/// CACC follows the ring's last vehicle, whose acceleration of the pass is not computed
/// yet: it reads the extrapolated cubic of its speed instead, listed second the
/// predecessor's exact acceleration of the same pass. So the two runs differ by the
/// extrapolation alone, which falls with the step's third power: far below 1e-5 m/s at
/// dt 0.1 s. An extrapolation from the derivative of a past grid point instead of the
/// current one would leave the runs millimetres per second apart.
#[test]
fn a_cacc_first_on_a_ring_reads_its_predecessors_acceleration() {
    fn ring(cacc_first: bool, dt_s: f64) -> String {
        let cacc = r#"{"type": "cav", "count": 1, "length_m": 5.0, "controller": {"type": "cacc",
            "kv": 0.5, "kp": 0.2, "ka": 0.6, "lambda1": 1.0, "lambda2_s": 1.2, "lambda3_m": 7.0}}"#;
        let idm = |count: usize| {
            format!(
                r#"{{"type": "hdv", "count": {count}, "length_m": 5.0, "model": {{"type": "idm",
                "v0_mps": 30.0, "time_headway_s": 1.0, "a_mps2": 1.0, "b_mps2": 1.5,
                "s0_m": 2.0, "delta": 4.0}}}}"#
            )
        };
        let (vehicles, braking) = if cacc_first {
            (format!("{cacc}, {}", idm(21)), 5)
        } else {
            (format!("{}, {cacc}, {}", idm(1), idm(20)), 6)
        };
        format!(
            r#"{{"format": 1, "name": "ring", "road": {{"type": "ring", "length_m": 230.0}},
              "equilibrium_speed_mps": 3.0, "vehicles": [{vehicles}],
              "disturbances": [{{"vehicle": {braking}, "accel_mps2": -2.0, "start_s": 5.0,
                "duration_s": 1.0}}],
              "time": {{"dt_s": {dt_s}, "duration_s": 30.0}}}}"#
        )
    }
    let n = 22;
    let worst = |dt_s: f64| {
        let [first, second] = [true, false].map(|cacc_first| {
            let p = prepared(&ring(cacc_first, dt_s));
            run(&p, Method::Rk4, 8192, |_| {})
        });
        assert_eq!(first.len(), second.len());
        let speed = |state: &[u64], k: usize| f64::from_bits(state[2 * k + 1]);
        let start = &first[..2 * n];
        let mut worst: f64 = 0.0;
        let mut swing: f64 = 0.0;
        for (a, b) in first.chunks(2 * n).zip(second.chunks(2 * n)) {
            for k in 0..n {
                worst = worst.max((speed(a, k) - speed(b, (k + 1) % n)).abs());
                swing = swing.max((speed(a, k) - speed(start, k)).abs());
            }
        }
        // The wave is there to be followed: speeds swing by more than a metre per second.
        assert!(swing > 1.0, "swing {swing}");
        worst
    };
    let (coarse, fine) = (worst(0.1), worst(0.05));
    assert!(coarse < 1e-5, "{coarse} m/s apart at dt 0.1 s");
    assert!(
        coarse / fine > 6.0,
        "{coarse} -> {fine} m/s: not third order"
    );
}
