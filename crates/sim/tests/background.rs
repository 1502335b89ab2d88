//! An observer on a thread of its own sees what it would see inline: the same summary, the
//! same failure.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::background::Background;
use stopgo_sim::observer::{Frame, Observer, ObserverError, RunEnd, RunEvent};
use stopgo_sim::summary::Summary;

/// 40 FVDM drivers on a short ring, crowded enough to collide (events mid-run) and to ring
/// up TET/TIT, so every part of the summary is exercised.
fn prepared() -> Prepared {
    let text = r#"{"format": 1, "name": "bg", "road": {"type": "ring", "length_m": 500.0},
      "vehicles": [{"type": "hdv", "count": 40, "model": {"type": "fvdm",
          "alpha_per_s": {"normal": {"mean": 0.6, "sd": 0.1}}, "beta_per_s": 0.1,
          "tau_s": {"uniform": {"min": 0.5, "max": 1.2}}}}],
      "initial": {"type": "equilibrium", "position_noise_m": 1.0},
      "on_collision": "continue",
      "time": {"dt_s": 0.1, "duration_s": 120.0}}"#;
    let loaded = LoadedScenario::from_text(text, "bg.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

fn without_wall(s: &Summary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("vehicle_steps_per_s");
    v
}

#[test]
fn a_summary_in_the_background_equals_the_inline_one() {
    let p = prepared();
    let cancel = AtomicBool::new(false);
    let mut inline = p.summary_observer().unwrap();
    p.simulation()
        .unwrap()
        .run(&mut [&mut inline], &cancel)
        .unwrap();
    let inline = inline.into_summary().unwrap();

    let mut bg = Background::spawn(p.summary_observer().unwrap()).unwrap();
    p.simulation()
        .unwrap()
        .run(&mut [&mut bg], &cancel)
        .unwrap();
    let bg = bg.into_inner().unwrap().into_summary().unwrap();

    assert!(inline.tet_s > 0.0, "the case must exercise TET");
    assert!(
        !inline.collisions.is_empty(),
        "the case must exercise events"
    );
    assert_eq!(without_wall(&inline), without_wall(&bg));
}

/// Counts what it sees; fails at its `fail_at`-th frame.
#[derive(Default)]
struct Counting {
    frames: u64,
    events: u64,
    fail_at: Option<u64>,
    finished: bool,
}

impl Observer for Counting {
    fn record(&mut self, _frame: &Frame<'_>) -> Result<(), ObserverError> {
        self.frames += 1;
        if Some(self.frames) == self.fail_at {
            return Err(ObserverError::from(std::io::Error::other(
                "No space left on device",
            )));
        }
        Ok(())
    }
    fn event(&mut self, _event: &RunEvent) -> Result<(), ObserverError> {
        self.events += 1;
        Ok(())
    }
    fn finish(&mut self, _end: &RunEnd) -> Result<(), ObserverError> {
        self.finished = true;
        Ok(())
    }
}

#[test]
fn every_frame_and_event_arrives_and_a_failure_fails_the_run() {
    let p = prepared();
    let cancel = AtomicBool::new(false);
    let mut inline = Counting::default();
    let end = p
        .simulation()
        .unwrap()
        .run(&mut [&mut inline], &cancel)
        .unwrap();
    let mut bg = Background::spawn(Counting::default()).unwrap();
    p.simulation()
        .unwrap()
        .run(&mut [&mut bg], &cancel)
        .unwrap();
    let bg = bg.into_inner().unwrap();
    assert_eq!(bg.frames, end.steps + 1);
    assert_eq!(
        (bg.frames, bg.events, bg.finished),
        (inline.frames, inline.events, true)
    );

    let failing = Counting {
        fail_at: Some(100),
        ..Counting::default()
    };
    let mut bg = Background::spawn(failing).unwrap();
    let result = p.simulation().unwrap().run(&mut [&mut bg], &cancel);
    let err = result.expect_err("the observer's failure fails the run");
    assert!(err.to_string().contains("No space left on device"), "{err}");
    let back = bg.into_inner().unwrap();
    assert!(back.finished, "the observer is finished all the same");
    assert!(
        back.frames < end.steps,
        "the run stopped soon after the failure"
    );
}
