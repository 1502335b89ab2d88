//! V2V faults of a CACC platoon (docs/format.md §7): a CACC that has lost its messages drives by
//! its ACC law, its fallbacks are counted as the loss pattern says, and a link without faults
//! keeps the feed-forward.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::{Frame, Observer, ObserverError, RunEvent};
use stopgo_sim::summary::Summary;

/// Six CAVs behind a leader that brakes at t = 5 s, with `controller` and `v2v` (JSON, or
/// empty for none).
fn scenario(controller: &str, v2v: &str) -> Prepared {
    let v2v = if v2v.is_empty() {
        String::new()
    } else {
        format!(r#", "v2v": {v2v}"#)
    };
    let text = format!(
        r#"{{"format": 1, "name": "v2v", "equilibrium_speed_mps": 20.0,
          "leader": {{"perturbation": [{{"type": "brake", "decel_mps2": 3.0, "start_s": 5.0,
            "duration_s": 2.0, "recover_mps2": 1.0}}]}},
          "vehicles": [{{"type": "cav", "count": 6, "controller": {controller},
            "comm_delay_s": 0.2{v2v}}}],
          "time": {{"dt_s": 0.05, "duration_s": 30.0, "method": "rk4"}}}}"#
    );
    let loaded = LoadedScenario::from_text(&text, "v2v.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

const CACC: &str = r#"{"type": "cacc", "kv": 0.6, "kp": 0.2, "lambda2_s": 0.8, "ka": 0.8}"#;
const ACC: &str = r#"{"type": "acc", "kv": 0.6, "kp": 0.2, "lambda2_s": 0.8}"#;
const CACC_MULTI: &str = r#"{"type": "cacc_multi", "kv": 0.6, "kp": 0.2, "lambda2_s": 0.8, "ka": 0.8, "predecessors": 3}"#;

#[derive(Default)]
struct Recorder {
    t_s: Vec<f64>,
    x_m: Vec<Vec<f64>>,
    events: Vec<RunEvent>,
}

impl Observer for Recorder {
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        self.t_s.push(f.t_s);
        self.x_m.push(f.x_m.to_vec());
        Ok(())
    }
    fn event(&mut self, e: &RunEvent) -> Result<(), ObserverError> {
        self.events.push(e.clone());
        Ok(())
    }
}

fn run(p: &Prepared) -> (Recorder, Summary) {
    let mut rec = Recorder::default();
    let mut summary = p.summary_observer().unwrap();
    p.simulation()
        .unwrap()
        .run(&mut [&mut rec, &mut summary], &AtomicBool::new(false))
        .unwrap();
    (rec, summary.into_summary().unwrap())
}

fn max_position_difference(a: &Recorder, b: &Recorder) -> f64 {
    a.x_m
        .iter()
        .zip(&b.x_m)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(a, b)| (a - b).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_cacc_without_messages_drives_by_its_acc_law() {
    // Every message lost, timeout 0: the fallback starts at the first step boundary, and
    // before it the held message is the history's (acceleration 0). So the whole run is the
    // ACC law with the same gains; the ideal CACC is not.
    let (acc, _) = run(&scenario(ACC, ""));
    let (lost, summary) = run(&scenario(
        CACC,
        r#"{"rate_hz": 10, "loss": {"bernoulli": {"p": 1.0}}, "timeout_s": 0}"#,
    ));
    let (ideal, ideal_summary) = run(&scenario(CACC, ""));
    assert!(max_position_difference(&acc, &lost) < 1e-9);
    assert!(max_position_difference(&acc, &ideal) > 0.1);
    assert!(ideal_summary.v2v_fallbacks.is_none());
    // One fallback per CAV, from t = dt to the end.
    assert_eq!(summary.v2v_fallbacks, Some(6));
    let t_end = 30.0;
    let each = t_end - 0.05;
    assert!((summary.v2v_fallback_s.unwrap() - 6.0 * each).abs() < 1e-9);
    for v in &summary.vehicles {
        assert_eq!(v.v2v_fallbacks, Some(1));
        assert!((v.v2v_fallback_s.unwrap() - each).abs() < 1e-9);
    }
    assert_eq!(
        lost.events
            .iter()
            .filter(
                |e| matches!(e, RunEvent::Fallback { started: true, t_s, .. }
                if (t_s - 0.05).abs() < 1e-12)
            )
            .count(),
        6
    );
    // The same for cacc_multi: without messages both feed-forwards go.
    let (lost_multi, _) = run(&scenario(
        CACC_MULTI,
        r#"{"rate_hz": 10, "loss": {"bernoulli": {"p": 1.0}}, "timeout_s": 0}"#,
    ));
    assert!(max_position_difference(&acc, &lost_multi) < 1e-9);
}

#[test]
fn a_link_without_loss_keeps_the_feed_forward_and_never_falls_back() {
    // Messages every step and no loss: the CACC reads its predecessor's acceleration held
    // from one boundary to the next (a step older than the ideal's at most): close to the
    // ideal CACC, far from the ACC.
    let (acc, _) = run(&scenario(ACC, ""));
    let (ideal, _) = run(&scenario(CACC, ""));
    let (linked, summary) = run(&scenario(CACC, r#"{"rate_hz": 20, "timeout_s": 0.2}"#));
    assert_eq!(summary.v2v_fallbacks, Some(0));
    assert_eq!(summary.v2v_fallback_s, Some(0.0));
    let to_ideal = max_position_difference(&ideal, &linked);
    let to_acc = max_position_difference(&acc, &linked);
    assert!(to_ideal < 0.1 * to_acc, "{to_ideal} vs {to_acc}");
}

#[test]
fn fallbacks_follow_the_bursts_and_end_when_messages_return() {
    // Gilbert–Elliott bursts at 10 Hz, timeout 0.25 s: a fallback starts after three
    // consecutive losses (0.3 s without a message) and ends at the next received message.
    // Every start has its end (or the run's end), they alternate per vehicle.
    let (rec, summary) = run(&scenario(
        CACC,
        r#"{"rate_hz": 10, "timeout_s": 0.25, "loss": {"gilbert_elliott":
            {"p_good_to_bad": 0.05, "p_bad_to_good": 0.2}}}"#,
    ));
    let starts = rec
        .events
        .iter()
        .filter(|e| matches!(e, RunEvent::Fallback { started: true, .. }))
        .count() as u64;
    assert!(starts > 0);
    assert_eq!(summary.v2v_fallbacks, Some(starts));
    for vehicle in 1..=6 {
        let mut on = false;
        for e in &rec.events {
            if let RunEvent::Fallback {
                vehicle: v,
                started,
                ..
            } = *e
            {
                if v == vehicle {
                    assert_ne!(on, started);
                    on = started;
                }
            }
        }
    }
    let total = summary.v2v_fallback_s.unwrap();
    assert!(total > 0.0 && total < 6.0 * 30.0);
    assert!(rec.t_s.len() > 1);
}
