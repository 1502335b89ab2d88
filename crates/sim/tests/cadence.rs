//! Which steps an observer sees: the recorded ones, or every integration step
//! ([`Cadence::EveryStep`], the summary's), inline and on a thread of its own; and the summary
//! is the same whatever `record_every`.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::background::Background;
use stopgo_sim::observer::{Cadence, Frame, FrameFields, Observer, ObserverError};
use stopgo_sim::summary::Summary;

/// 40 FVDM drivers on a short ring, crowded enough to collide mid-run and to ring up TET/TIT.
fn prepared(duration_s: f64, record_every: u64) -> Prepared {
    let text = r#"{"format": 1, "name": "cadence", "road": {"type": "ring", "length_m": 500.0},
      "vehicles": [{"type": "hdv", "count": 40, "model": {"type": "fvdm",
          "alpha_per_s": {"normal": {"mean": 0.6, "sd": 0.1}}, "beta_per_s": 0.1,
          "tau_s": {"uniform": {"min": 0.5, "max": 1.2}}}}],
      "initial": {"type": "equilibrium", "position_noise_m": 1.0},
      "safety": {"ttc_threshold_s": 4.0, "spacing_min_m": 11.0, "spacing_max_m": 14.0},
      "on_collision": "continue",
      "time": {"dt_s": 0.1, "duration_s": 120.0}}"#;
    let loaded = LoadedScenario::from_text(text, "cadence.json", Path::new(".")).unwrap();
    let overrides = Overrides {
        duration_s: Some(duration_s),
        record_every: Some(record_every),
        ..Overrides::default()
    };
    Prepared::new(loaded, &overrides).unwrap()
}

/// Notes the step, the accelerations' length and vehicle 3's speed of every frame it is given.
struct Seen {
    cadence: Cadence,
    reads_a: bool,
    steps: Vec<u64>,
    a_len: Vec<usize>,
    a3: Vec<f64>,
    v3: Vec<f64>,
}

impl Seen {
    fn new(cadence: Cadence, reads_a: bool) -> Self {
        Seen {
            cadence,
            reads_a,
            steps: Vec::new(),
            a_len: Vec::new(),
            a3: Vec::new(),
            v3: Vec::new(),
        }
    }
}

impl Observer for Seen {
    fn cadence(&self) -> Cadence {
        self.cadence
    }
    fn reads(&self) -> FrameFields {
        FrameFields {
            a: self.reads_a,
            ..FrameFields::ALL
        }
    }
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        self.steps.push(f.step);
        self.a_len.push(f.a_mps2.len());
        self.a3.push(f.a_mps2.get(3).copied().unwrap_or(f64::NAN));
        self.v3.push(f.v_mps[3]);
        Ok(())
    }
}

#[test]
fn every_step_observers_see_every_step_and_the_others_the_recorded_ones() {
    // 30 steps, recording every 7th: frames at 0, 7, 14, 21, 28.
    let p = prepared(3.0, 7);
    let cancel = AtomicBool::new(false);
    let mut recorded = Seen::new(Cadence::Recorded, true);
    let mut every = Seen::new(Cadence::EveryStep, false);
    let mut every_bg = Background::spawn(Seen::new(Cadence::EveryStep, false)).unwrap();
    let end = p
        .simulation()
        .unwrap()
        .run(&mut [&mut recorded, &mut every, &mut every_bg], &cancel)
        .unwrap();
    assert_eq!(end.steps, 30);
    let every_bg = every_bg.into_inner().unwrap();
    assert_eq!(recorded.steps, [0, 7, 14, 21, 28]);
    let all: Vec<u64> = (0..=30).collect();
    assert_eq!(every.steps, all);
    assert_eq!(every_bg.steps, all);
    assert_eq!(every_bg.v3, every.v3);
    // Nobody that sees the unrecorded steps reads accelerations: not computed there.
    assert!(recorded.a_len.iter().all(|&n| n == 40));
    for (k, &n) in every.a_len.iter().enumerate() {
        assert_eq!(n, if k % 7 == 0 { 40 } else { 0 }, "step {k}");
    }
    for (j, &k) in recorded.steps.iter().enumerate() {
        assert_eq!(recorded.v3[j], every.v3[k as usize]);
    }

    // An every-step observer that reads them gets them at every step, each of its own step.
    let mut again = Seen::new(Cadence::Recorded, true);
    let mut every_a = Seen::new(Cadence::EveryStep, true);
    p.simulation()
        .unwrap()
        .run(&mut [&mut again, &mut every_a], &cancel)
        .unwrap();
    assert_eq!(every_a.steps, all);
    assert!(every_a.a_len.iter().all(|&n| n == 40));
    assert_eq!(again.a3, recorded.a3);
    for (j, &k) in again.steps.iter().enumerate() {
        assert_eq!(again.a3[j], every_a.a3[k as usize]);
    }
    assert!(every_a.a3.windows(2).any(|w| w[0] != w[1]));
}

fn without_wall(s: &Summary) -> serde_json::Value {
    let mut v = serde_json::to_value(s).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("vehicle_steps_per_s");
    v
}

fn summary(p: &Prepared, background: bool) -> Summary {
    let cancel = AtomicBool::new(false);
    let mut sim = p.simulation().unwrap();
    if background {
        let mut s = Background::spawn(p.summary_observer().unwrap()).unwrap();
        sim.run(&mut [&mut s], &cancel).unwrap();
        s.into_inner().unwrap().into_summary().unwrap()
    } else {
        let mut s = p.summary_observer().unwrap();
        sim.run(&mut [&mut s], &cancel).unwrap();
        s.into_summary().unwrap()
    }
}

#[test]
fn the_summary_is_the_same_whatever_record_every() {
    // 1203 steps: not a multiple of 7 or 20, so the last steps are recorded by neither.
    let every_step = summary(&prepared(120.3, 1), false);
    assert_eq!(every_step.steps, 1203);
    assert!(every_step.tet_s > 0.0 && every_step.tit_s2 > 0.0);
    assert!(!every_step.collisions.is_empty());
    assert!(every_step
        .vehicles
        .iter()
        .any(|v| v.spacing_violations_s > 0.0));
    let reference = without_wall(&every_step);
    for every in [7, 20] {
        for background in [false, true] {
            let got = summary(&prepared(120.3, every), background);
            assert_eq!(
                without_wall(&got),
                reference,
                "record_every {every}, background {background}"
            );
        }
    }
}
