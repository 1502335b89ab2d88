//! Reaction time across a lane change: a follower whose predecessor changes at t_cut reads,
//! until t_cut + τ, what it saw τ ago of the vehicle it followed then, and the new one from
//! t_cut + τ on. Checked against a hand calculation with the linear HDV law
//! `a = k1 (s − h*) − (k1 λ2 + k2)(v − v*) + k3 Δv` (λ2 = 0): in equilibrium it commands 0
//! until t_cut + τ, then what the new predecessor's position and speed at t_cut give.
//! Also: the imperfections' streams follow their vehicles by id through lane events.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::EndReason;
use stopgo_sim::observer::{Frame, Observer, ObserverError};
use stopgo_sim::StepEvent;

const DT_S: f64 = 0.05;
const TAU_S: f64 = 0.4;
const T_CUT_S: f64 = 10.0;
const K1: f64 = 0.1;
const K3: f64 = 0.5;
const SPACING_M: f64 = 30.0;
const V_STAR: f64 = 20.0;

/// Four linear HDVs (τ = 0.4 s, h* = 30 m) behind a leader at 20 m/s, with `events`.
fn prepared(events: &str) -> Prepared {
    let text = format!(
        r#"{{"format": 1, "name": "reaction", "equilibrium_speed_mps": {V_STAR},
          "leader": {{"length_m": 5.0}},
          "vehicles": [{{"type": "hdv", "count": 4, "length_m": 5.0,
            "model": {{"type": "linear", "k1": {K1}, "k2": 0.5, "k3": {K3},
                       "tau_s": {TAU_S}, "spacing_m": {SPACING_M}}}}}],
          "events": {events},
          "time": {{"dt_s": {DT_S}, "duration_s": 12.0, "method": "rk4"}}}}"#
    );
    let loaded = LoadedScenario::from_text(&text, "reaction.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

/// One vehicle's (x, v, a) at a recorded step.
type State = (f64, f64, f64);

/// Per recorded step: (t, per id: (x, v, a)).
#[derive(Default)]
struct Recorder {
    rows: Vec<(f64, Vec<State>)>,
}

impl Observer for Recorder {
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let row = (0..f.x_m.len())
            .map(|i| (f.x_m[i], f.v_mps[i], f.a_mps2[i]))
            .collect();
        self.rows.push((f.t_s, row));
        Ok(())
    }
}

fn run(p: &Prepared) -> Recorder {
    let mut rec = Recorder::default();
    p.simulation()
        .unwrap()
        .run(&mut [&mut rec], &AtomicBool::new(false))
        .unwrap();
    rec
}

/// The row at step `k` after the cut (t = t_cut + k·dt).
fn after_cut(rec: &Recorder, k: usize) -> &(f64, Vec<(f64, f64, f64)>) {
    let cut = (T_CUT_S / DT_S).round() as usize;
    let row = &rec.rows[cut + k];
    assert!((row.0 - (T_CUT_S + k as f64 * DT_S)).abs() < 1e-9);
    row
}

#[test]
fn after_a_cut_in_the_follower_holds_its_command_until_t_cut_plus_tau() {
    // Vehicle 5 enters 10 m ahead of vehicle 2 at 18 m/s: spacing 10 + 5 = 15 m, Δv = −2.
    let rec = run(&prepared(
        r#"[{"type": "cut_in", "t_s": 10.0, "ahead_of": 2, "gap_m": 10.0, "speed_mps": 18.0,
             "vehicle": {"type": "hdv", "length_m": 5.0, "model": {"type": "linear",
               "k1": 0.1, "k2": 0.5, "k3": 0.5, "tau_s": 0.4, "spacing_m": 30.0}}}]"#,
    ));
    let steps_tau = (TAU_S / DT_S).round() as usize;
    for k in 0..steps_tau {
        let (t, row) = after_cut(&rec, k);
        let (_, v2, a2) = row[2];
        assert!(
            a2.abs() < 1e-9,
            "t = {t}: vehicle 2 reacts already (a = {a2})"
        );
        assert!((v2 - V_STAR).abs() < 1e-9, "t = {t}: v = {v2}");
    }
    // At t_cut + τ it sees the entering vehicle as it was at t_cut.
    let want = K1 * ((10.0 + 5.0) - SPACING_M) + K3 * (18.0 - V_STAR);
    let (t, row) = after_cut(&rec, steps_tau);
    let a2 = row[2].2;
    assert!((a2 - want).abs() < 1e-6, "t = {t}: a = {a2}, want {want}");
    assert!((want + 2.5).abs() < 1e-12);
}

#[test]
fn after_a_cut_out_the_follower_holds_its_command_until_t_cut_plus_tau() {
    // Vehicle 2 leaves: vehicle 3 then follows vehicle 1, 60 m ahead at the same speed.
    let rec = run(&prepared(
        r#"[{"type": "cut_out", "t_s": 10.0, "vehicle": 2}]"#,
    ));
    let steps_tau = (TAU_S / DT_S).round() as usize;
    for k in 0..steps_tau {
        let (t, row) = after_cut(&rec, k);
        let a3 = row[3].2;
        assert!(
            a3.abs() < 1e-9,
            "t = {t}: vehicle 3 reacts already (a = {a3})"
        );
    }
    let want = K1 * (2.0 * SPACING_M - SPACING_M);
    let (t, row) = after_cut(&rec, steps_tau);
    let a3 = row[3].2;
    assert!((a3 - want).abs() < 1e-6, "t = {t}: a = {a3}, want {want}");
}

/// Drivers with noise, CACCs on a lossy link and a filtered ACC behind a swinging leader.
fn imperfect(events: &str) -> Prepared {
    let text = format!(
        r#"{{"format": 1, "name": "imperfect", "equilibrium_speed_mps": 25.0, "seed": 9,
          "leader": {{"length_m": 5.0, "perturbation": [
            {{"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.5, "start_s": 2.0}}]}},
          "vehicles": [
            {{"type": "hdv", "count": 2, "model": {{"type": "idm", "tau_s": 0.4,
              "noise": {{"ou": {{"sd_mps2": 0.2, "correlation_s": 1.0}}}}}}}},
            {{"type": "cav", "count": 1, "controller": {{"type": "acc", "kv": 0.6, "kp": 0.2,
              "lambda2_s": 1.0}}, "perception": {{"rate_hz": 10.0, "gap_sd_m": 0.5,
              "relative_speed_sd_mps": 0.25, "filter": {{"kalman": {{"accel_sd_mps2": 2.0}}}}}}}},
            {{"type": "cav", "count": 3, "controller": {{"type": "cacc", "kv": 0.6, "kp": 0.2,
              "lambda2_s": 0.6, "ka": 0.8, "comm_delay_s": 0.1}},
              "v2v": {{"rate_hz": 10.0, "timeout_s": 0.3, "loss": {{"bernoulli": {{"p": 0.3}}}}}}}},
            {{"type": "hdv", "count": 2, "model": {{"type": "idm", "tau_s": 0.4,
              "noise": {{"ou": {{"sd_mps2": 0.2, "correlation_s": 1.0}}}}}}}}],
          "events": {events},
          "time": {{"dt_s": 0.05, "duration_s": 20.0, "method": "rk4"}}}}"#
    );
    let loaded = LoadedScenario::from_text(&text, "imperfect.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

#[test]
fn a_vehicle_leaving_at_the_back_changes_nobody_ahead() {
    // The last vehicle (id 8) leaves at t = 6 s: everyone ahead keeps its noise, channel and
    // sensor streams (keyed by id), so their motion is the run's without the event, up to the
    // restart of the integrator at the event (its history's derivative at the event's point
    // is the left one), a far smaller change than a stream handed to another vehicle (noise
    // of 0.2 m/s² moves a position by tenths of a metre over the 14 s after the event).
    let plain = run(&imperfect("[]"));
    let cut = run(&imperfect(
        r#"[{"type": "cut_out", "t_s": 6.0, "vehicle": 8}]"#,
    ));
    assert_eq!(plain.rows.len(), cut.rows.len());
    let mut worst = 0.0f64;
    for ((t, a), (_, b)) in plain.rows.iter().zip(&cut.rows) {
        for id in 0..8 {
            worst = worst.max((a[id].0 - b[id].0).abs());
        }
        if *t >= 6.0 {
            assert!(b[8].0.is_nan(), "vehicle 8 still in the lane at {t}");
        }
    }
    assert!(worst < 1e-3, "positions differ by {worst} m");
}

#[test]
fn an_imperfect_platoon_takes_a_cut_in_and_a_cut_out_step_by_step() {
    // A CACC enters ahead of a CACC (which re-links), a CACC leaves (its follower re-links),
    // a noisy driver enters: the run goes to its end, reporting each lane event once.
    let p = imperfect(
        r#"[{"type": "cut_in", "t_s": 5.0, "ahead_of": 5, "gap_m": 12.0, "speed_mps": 24.0,
             "vehicle": {"type": "cav", "controller": {"type": "cacc", "kv": 0.6, "kp": 0.2,
               "lambda2_s": 0.6, "ka": 0.8, "comm_delay_s": 0.1},
               "v2v": {"rate_hz": 10.0, "timeout_s": 0.3, "loss": {"bernoulli": {"p": 0.3}}}}},
            {"type": "cut_out", "t_s": 10.0, "vehicle": 4},
            {"type": "cut_in", "t_s": 15.0, "ahead_of": 7, "gap_m": 12.0, "speed_mps": 24.0,
             "vehicle": {"type": "hdv", "model": {"type": "idm", "tau_s": 0.4,
               "noise": {"ou": {"sd_mps2": 0.2, "correlation_s": 1.0}}}}}]"#,
    );
    let mut sim = p.simulation().unwrap();
    let mut lane_events = Vec::new();
    let last;
    loop {
        let report = sim.step().unwrap();
        for e in &report.events {
            if let StepEvent::Lane { t_s, change } = e {
                lane_events.push((*t_s, *change));
            }
        }
        if let Some(reason) = report.stopped {
            last = Some((reason, report.step, report.t_s));
            break;
        }
    }
    let (reason, steps, t_end) = last.unwrap();
    assert_eq!(reason, EndReason::Completed);
    assert_eq!(steps, 400);
    assert!((t_end - 20.0).abs() < 1e-9);
    let times: Vec<f64> = lane_events.iter().map(|e| e.0).collect();
    assert_eq!(times.len(), 3, "{lane_events:?}");
    for (t, want) in times.iter().zip([5.0, 10.0, 15.0]) {
        assert!((t - want).abs() < 1e-9, "{t} vs {want}");
    }
    // Past the end the step takes none.
    let again = sim.step().unwrap();
    assert_eq!(again.step, 400);
    assert_eq!(again.stopped, Some(EndReason::Completed));
}
