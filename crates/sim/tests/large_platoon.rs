//! A platoon large enough for the simulation's per-step passes to run in parallel chunks
//! (2^15 vehicles and more): every frame must be what the state says, on any number of
//! threads, with a collision and a stop to standstill at a chunk's edge.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};
use stopgo_sim::observer::{Frame, Observer, ObserverError, RunEvent, RunInfo};

/// More vehicles than the parallel threshold (2^15), in chunks of 4096.
const N: usize = 33_000;
const CHUNK: usize = 4096;

/// The last vehicle of the first chunk of followers (on an open road they start at 1).
fn braking(open_road: bool) -> usize {
    CHUNK - 1 + usize::from(open_road)
}

/// N FVDM drivers on a ring or behind a leader; the last of the first chunk brakes hard to a
/// stop, so that its follower, the first of the second chunk, runs into it.
fn prepared(open_road: bool) -> Prepared {
    let road = if open_road {
        r#""leader": {"perturbation": []}, "equilibrium_speed_mps": 20.0"#.to_string()
    } else {
        format!(
            r#""road": {{"type": "ring", "length_m": {}}}"#,
            N as f64 * 30.0
        )
    };
    let text = format!(
        r#"{{"format": 1, "name": "large", {road},
          "vehicles": [{{"type": "hdv", "count": {N}, "model": {{"type": "fvdm",
            "alpha_per_s": 0.6, "beta_per_s": 0.1, "tau_s": 0.6}}}}],
          "disturbances": [{{"vehicle": {v}, "start_s": 0.5, "duration_s": 2.0, "accel_mps2": -40.0}}],
          "on_collision": "continue",
          "time": {{"dt_s": 0.1, "duration_s": 4.0, "method": "euler"}}}}"#,
        v = braking(open_road),
    );
    let loaded = LoadedScenario::from_text(&text, "large.json", Path::new(".")).unwrap();
    Prepared::new(loaded, &Overrides::default()).unwrap()
}

#[derive(Default)]
struct Recorder {
    lengths_m: Vec<f64>,
    ring_length_m: Option<f64>,
    frames: Vec<[Vec<f64>; 5]>,
    events: Vec<RunEvent>,
}

impl Observer for Recorder {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        self.lengths_m = info.lengths_m.to_vec();
        self.ring_length_m = info.ring_length_m;
        Ok(())
    }
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        let slices = [f.x_m, f.v_mps, f.a_mps2, f.spacing_m, f.gap_m];
        self.frames.push(slices.map(<[f64]>::to_vec));
        Ok(())
    }
    fn event(&mut self, e: &RunEvent) -> Result<(), ObserverError> {
        self.events.push(e.clone());
        Ok(())
    }
}

fn run(p: &Prepared, threads: usize) -> Recorder {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut rec = Recorder::default();
    pool.install(|| {
        p.simulation()
            .unwrap()
            .run(&mut [&mut rec], &AtomicBool::new(false))
            .unwrap()
    });
    rec
}

#[test]
fn frames_of_a_large_platoon_are_what_the_state_says_on_any_number_of_threads() {
    for open_road in [false, true] {
        let p = prepared(open_road);
        let one = run(&p, 1);
        // Each frame's spacings and gaps, recomputed here from its positions.
        let off = usize::from(open_road);
        for [x, v, _, h, g] in &one.frames {
            for i in 1..x.len() {
                let spacing = x[i - 1] - x[i];
                assert_eq!(h[i].to_bits(), spacing.to_bits(), "spacing of {i}");
                let gap = spacing - one.lengths_m[i - 1];
                assert_eq!(g[i].to_bits(), gap.to_bits(), "gap of {i}");
            }
            if off == 0 {
                let spacing = x[N - 1] + one.ring_length_m.unwrap() - x[0];
                assert_eq!(h[0].to_bits(), spacing.to_bits());
            } else {
                assert!(h[0].is_nan() && g[0].is_nan());
            }
            assert!(v.iter().all(|&v| v >= 0.0), "nobody reverses");
        }
        // The braking driver stops, and its follower (the next chunk's first) hits it.
        let braking = braking(open_road);
        let slowest = one
            .frames
            .iter()
            .map(|f| f[1][braking])
            .fold(f64::INFINITY, f64::min);
        assert_eq!(slowest, 0.0, "vehicle {braking} stopped");
        assert!(
            matches!(one.events.first(), Some(RunEvent::Collision { follower, leader, .. })
                if *follower == braking + 1 && *leader == braking),
            "{:?}",
            one.events.first()
        );
        let two = run(&p, 2);
        // Bits, not `==`: the open road's vehicle 0 has NaN spacing.
        let bits = |r: &Recorder| -> Vec<u64> {
            r.frames
                .iter()
                .flatten()
                .flatten()
                .map(|v| v.to_bits())
                .collect()
        };
        assert!(bits(&one) == bits(&two), "frames differ on two threads");
        assert_eq!(one.events, two.events);
    }
}
