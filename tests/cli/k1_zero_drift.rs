//! The paper's optimum k1 = 0 has no gap regulation (docs/model.md §3): behind a permanent leader
//! step Δ the CAV settles at v* + Δ k3/(k2 + k3) and its gap drifts at Δ k2/(k2 + k3) until it
//! collides (Δ < 0) or falls ever further behind (Δ > 0). `scenarios/cav-k1-zero-step.json` run
//! against the closed form of that linear ODE.

use std::path::Path;

use serde_json::Value;

use crate::common::*;

/// The shipped scenario with the leader's step set to `delta_mps`, run; its summary.
fn run_step(dir: &Path, delta_mps: f64) -> Value {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cav-k1-zero-step.json");
    let mut s: Value =
        serde_json::from_str(&std::fs::read_to_string(shipped).expect("shipped")).expect("JSON");
    s["leader"]["perturbation"][0]["delta_mps"] = delta_mps.into();
    run_summary(&write_json(dir, "step.json", &s), &[])
}

/// Closed form for the scenario's CAV: (k1, k2, k3) = (0, 1, 0.5), λ2 = 1.125 s, λ3 = 7 m,
/// v* = 20.1168 m/s, 5 m cars, step at 10 s. The speed error e = v − v* obeys
/// ė = −k2 e + k3 (Δ − e), so e = Δ k3/K (1 − exp(−K s)) with K = k2 + k3 and s the time since
/// the step, and the spacing is h0 + Δ (k2/K s + k3/K² (1 − exp(−K s))).
struct Drift {
    delta_mps: f64,
}

impl Drift {
    const K2: f64 = 1.0;
    const K3: f64 = 0.5;
    const H0_M: f64 = 1.125 * 20.1168 + 7.0;
    const LENGTH_M: f64 = 5.0;
    const STEP_S: f64 = 10.0;

    fn spacing_m(&self, t_s: f64) -> f64 {
        let k = Self::K2 + Self::K3;
        let s = (t_s - Self::STEP_S).max(0.0);
        Self::H0_M
            + self.delta_mps * (Self::K2 / k * s + Self::K3 / (k * k) * (1.0 - (-k * s).exp()))
    }

    /// When the spacing, monotone after the step, crosses `bound_m`: bisection.
    fn crossing_s(&self, bound_m: f64) -> f64 {
        let before = |t: f64| (self.spacing_m(t) - bound_m) * (Self::H0_M - bound_m) > 0.0;
        let (mut lo, mut hi) = (Self::STEP_S, 1e4);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if before(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The step sits on a grid point: RK4's last stage of the step before it already sees the new
/// speed, so the CAV reacts up to one step early (an O(dt) error of any fixed-step method at
/// a discontinuity): the gap may be off by the distance Δ covers in a step, times k3/K.
const DT_S: f64 = 0.05;

#[test]
fn a_slower_leader_is_hit_when_the_closed_form_says() {
    let dir = tempfile::tempdir().expect("tempdir");
    for delta_mps in [-0.5, -2.0] {
        let summary = run_step(dir.path(), delta_mps);
        let expected = Drift { delta_mps }.crossing_s(Drift::LENGTH_M);
        let t_end = summary["t_end_s"].as_f64().expect("t_end_s");
        assert_eq!(summary["end"], "collision", "Δ = {delta_mps}");
        assert_eq!(summary["collisions"][0]["follower"], 1);
        // The first step at which the gap is negative.
        assert!(
            t_end > expected - DT_S && t_end <= expected + DT_S + 1e-9,
            "Δ = {delta_mps}: collided at {t_end} s, closed form {expected} s"
        );
        // The bounds counted the approach (spacing under 7 m) and did nothing about it.
        let inside_s = Drift { delta_mps }.crossing_s(7.0);
        let counted = summary["vehicles"][0]["spacing_violations_s"]
            .as_f64()
            .expect("counted");
        assert!(
            (counted - (t_end - inside_s)).abs() <= 2.0 * DT_S,
            "Δ = {delta_mps}: {counted} s below 7 m, closed form {}",
            t_end - inside_s
        );
    }
}

#[test]
fn a_faster_leader_is_left_ever_further_behind() {
    let dir = tempfile::tempdir().expect("tempdir");
    let delta_mps = 2.0;
    let summary = run_step(dir.path(), delta_mps);
    assert_eq!(summary["end"], "completed");
    let drift = Drift { delta_mps };
    let expected = drift.spacing_m(600.0);
    let far = summary["vehicles"][0]["max_spacing_m"]
        .as_f64()
        .expect("max_spacing_m");
    let tolerance = delta_mps * DT_S * Drift::K3 / (Drift::K2 + Drift::K3);
    assert!(
        (far - expected).abs() <= tolerance,
        "spacing at 600 s {far} m, closed form {expected} m"
    );
    // Outside the 60 m bound from the closed-form crossing to the end: counted, not acted on.
    let counted = summary["vehicles"][0]["spacing_violations_s"]
        .as_f64()
        .expect("counted");
    let expected_s = 600.0 - drift.crossing_s(60.0);
    assert!(
        (counted - expected_s).abs() <= 2.0 * DT_S,
        "{counted} s above 60 m, closed form {expected_s}"
    );
}
