//! An observer that fails mid-run (a full disk under the CSV): the run is an error, and the
//! other observers are finished with `OutputFailed`, not `Interrupted` — nobody stopped it.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::{EndReason, Frame, Observer, ObserverError, RunEnd};

/// Fails on its `fail_at`-th frame.
struct Failing {
    frames: u64,
    fail_at: u64,
}

impl Observer for Failing {
    fn record(&mut self, _frame: &Frame<'_>) -> Result<(), ObserverError> {
        self.frames += 1;
        if self.frames == self.fail_at {
            return Err(ObserverError::from(std::io::Error::other(
                "No space left on device",
            )));
        }
        Ok(())
    }
}

/// Keeps the end it is finished with.
#[derive(Default)]
struct Ending(Option<RunEnd>);

impl Observer for Ending {
    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        self.0 = Some(end.clone());
        Ok(())
    }
}

#[test]
fn a_failing_observer_ends_the_others_with_output_failed() {
    let text = r#"{"format": 1, "name": "fail", "equilibrium_speed_mps": 20.0,
      "vehicles": [{"type": "hdv", "count": 3, "model": {"type": "fvdm",
          "alpha_per_s": 0.5, "beta_per_s": 0.2, "tau_s": 0.5}}],
      "time": {"dt_s": 0.1, "duration_s": 100.0}}"#;
    let loaded = LoadedScenario::from_text(text, "fail.json", Path::new(".")).unwrap();
    let prepared = Prepared::new(loaded, &Overrides::default()).unwrap();
    let mut summary = prepared.summary_observer().unwrap();
    let mut failing = Failing {
        frames: 0,
        fail_at: 50,
    };
    let mut ending = Ending::default();
    let result = prepared.simulation().unwrap().run(
        &mut [&mut summary, &mut failing, &mut ending],
        &AtomicBool::new(false),
    );
    let err = result.expect_err("the run failed");
    assert!(err.to_string().contains("No space left"), "{err}");
    let end = ending.0.expect("the other observers are finished");
    assert_eq!(
        end.reason,
        EndReason::OutputFailed {
            message: "No space left on device".into()
        }
    );
    // Frame 50 is t = 4.9 s: the run stopped there, well before its 1000 steps.
    assert_eq!(end.steps, 49);
    let s = summary.into_summary().expect("the summary is finished too");
    assert_eq!(s.end, "output_failed");
    assert_eq!(s.t_end_s, end.t_end_s);
}
