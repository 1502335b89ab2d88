//! Synthetic followers made by stopgo itself: a scenario run through the simulation core,
//! its leader and first follower sampled into a record.

use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stopgo_calibrate::FollowerRecord;
use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
use stopgo_sim::observer::Frame;
use stopgo_sim::{Observer, ObserverError};

#[derive(Default)]
struct Frames {
    t: Vec<f64>,
    x: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
    length: f64,
}

impl Observer for Frames {
    fn start(&mut self, info: &stopgo_sim::observer::RunInfo<'_>) -> Result<(), ObserverError> {
        self.length = info.lengths_m[0];
        Ok(())
    }
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        self.t.push(frame.t_s);
        self.x.push([frame.x_m[0], frame.x_m[1]]);
        self.v.push([frame.v_mps[0], frame.v_mps[1]]);
        Ok(())
    }
}

/// Runs `scenario` (JSON text: a leader and one follower) and returns the follower's record,
/// with white noise of `gap_noise_m` (standard deviation) on the measured spacing.
pub fn synthetic_record(scenario: &str, gap_noise_m: f64, noise_seed: u64) -> FollowerRecord {
    let loaded = LoadedScenario::from_text(scenario, "synthetic.json", std::path::Path::new("."))
        .expect("scenario");
    let prepared = Prepared::new(loaded, &Overrides::default()).expect("prepared");
    let mut frames = Frames::default();
    prepared
        .simulation()
        .expect("simulation")
        .run(&mut [&mut frames], &AtomicBool::new(false))
        .expect("run");
    let mut rng = ChaCha8Rng::seed_from_u64(noise_seed);
    let noise = Normal::new(0.0, gap_noise_m.max(1e-300)).unwrap();
    let spacing: Vec<f64> = frames
        .x
        .iter()
        .map(|x| {
            let e = if gap_noise_m > 0.0 {
                noise.sample(&mut rng)
            } else {
                0.0
            };
            x[0] - x[1] + e
        })
        .collect();
    FollowerRecord {
        source: "synthetic".into(),
        vehicle: "1".into(),
        leader: "0".into(),
        t0_s: frames.t[0],
        dt_s: frames.t[1] - frames.t[0],
        leader_x_m: frames.x.iter().map(|x| x[0]).collect(),
        leader_v_mps: frames.v.iter().map(|v| v[0]).collect(),
        leader_length_m: frames.length,
        spacing_m: spacing,
        speed_mps: frames.v.iter().map(|v| v[1]).collect(),
    }
}

/// A scenario of one follower of `model` (JSON object text) behind a leader at `v_star_mps`
/// that drives `perturbation` (JSON list text), sampled every 0.1 s for `duration_s`.
pub fn scenario(model: &str, v_star_mps: f64, perturbation: &str, duration_s: f64) -> String {
    format!(
        r#"{{"format": 1, "name": "truth", "equilibrium_speed_mps": {v_star_mps},
  "leader": {{"perturbation": {perturbation}}},
  "vehicles": [{{"type": "hdv", "count": 1, "model": {model}}}],
  "time": {{"dt_s": 0.05, "duration_s": {duration_s}, "record_every": 2}}}}"#
    )
}

/// A leader that brakes five times, hard and gently, and accelerates back: its speed is
/// piecewise linear, as the calibration's leader is between samples, so with the generator's
/// step (half a sample: `SUBSTEPS`) the fit simulates exactly what stopgo did. Every
/// parameter of a car-following model matters somewhere.
pub const RICH_LEADER: &str = r#"[
  {"type": "brake", "decel_mps2": 3.0, "start_s": 10.0, "duration_s": 2.0, "recover_mps2": 1.0},
  {"type": "brake", "decel_mps2": 1.0, "start_s": 40.0, "duration_s": 6.0, "recover_mps2": 0.5},
  {"type": "brake", "decel_mps2": 4.0, "start_s": 80.0, "duration_s": 2.5, "recover_mps2": 2.0},
  {"type": "brake", "decel_mps2": 0.5, "start_s": 120.0, "duration_s": 8.0, "recover_mps2": 0.3},
  {"type": "brake", "decel_mps2": 2.0, "start_s": 160.0, "duration_s": 4.0, "recover_mps2": 1.5}
]"#;

/// Integration steps per sample that match the generator's (dt 0.05 s, sampled every 0.1 s).
pub const SUBSTEPS: usize = 2;
