//! The battery's disturbances, as the design builds them, against closed forms.
//!
//! A k1 = 0 CAV right behind the leader obeys `u' = −(k2 + k3) u + k3 u_L` for its speed
//! offset u = v − v* and the leader's u_L. Integrating over a disturbance that ends with both
//! back at v*, `0 = −(k2 + k3) ∫u + k3 ∫u_L`, so the gap `h' = u_L − u` changes for good by
//! `Δh = ∫u_L · k2 / (k2 + k3)`: nothing (no k1) brings the lost distance back. For a brake
//! of depth d·D recovering at r, `∫u_L = −½ d D (D + d D / r)`.
//! After a step of the leader by δ the CAV settles at `u = δ k3 / (k2 + k3)`, not δ: the k2
//! term pulls it back toward the old v*, and the gap shrinks at `δ k2 / (k2 + k3)` forever.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use stopgo_design::battery::{Disturbance, DisturbanceEvent};
use stopgo_design::candidate::{Candidate, Frequency};
use stopgo_design::variant::Variant;
use stopgo_scenario::LoadedScenario;
use stopgo_sim::observer::{Frame, Observer, ObserverError};

const V_STAR: f64 = 20.1168;

/// A CAV (k1 = 0, k2 = 1, k3 = 0.5) behind the leader and one driver far behind it.
fn scenario() -> LoadedScenario {
    let text = r#"{"format": 1, "name": "closed", "equilibrium_speed_mps": 20.1168,
      "vehicles": [
        {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1,
         "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7.0}},
        {"type": "hdv", "count": 1, "model": {"type": "fvdm", "alpha_per_s": 0.04,
         "beta_per_s": 0.185, "tau_s": 0.5, "spacing_m": 30.125}}],
      "time": {"dt_s": 0.01, "duration_s": 10, "method": "rk4"}}"#;
    LoadedScenario::from_text(text, "closed.json", Path::new(".")).unwrap()
}

fn candidate(k2: f64, k3: f64) -> Candidate {
    Candidate {
        id: 0,
        k1: 0.0,
        k2,
        k3,
        penetration: None,
        cav_vehicles: vec![1],
        hdvs_per_cav: 1,
        frequency: Frequency {
            string_stable: true,
            n_star: 1,
            n_stable: 1,
            n_safe: 1,
            n_star_frac: 1.0,
            required_n_star: 0,
        },
        screened_in: true,
        frequency_best: true,
    }
}

/// The CAV's gap and speed at every step.
#[derive(Default)]
struct CavTrace {
    t: Vec<f64>,
    gap: Vec<f64>,
    v: Vec<f64>,
}

impl Observer for CavTrace {
    fn record(&mut self, f: &Frame<'_>) -> Result<(), ObserverError> {
        self.t.push(f.t_s);
        self.gap.push(f.gap_m[1]);
        self.v.push(f.v_mps[1]);
        Ok(())
    }
}

fn run(c: &Candidate, d: &Disturbance) -> CavTrace {
    let loaded = scenario();
    let doc: serde_json::Value = serde_json::from_str(&loaded.text).unwrap();
    let variant = Variant::new(&loaded, &doc, c, d, V_STAR, 0.2).unwrap();
    let p = variant.prepare(1).unwrap();
    let mut trace = CavTrace::default();
    let mut sim = p.simulation().unwrap();
    sim.run(&mut [&mut trace], &AtomicBool::new(false)).unwrap();
    trace
}

#[test]
fn a_k1_zero_cav_loses_k2_over_k2_plus_k3_of_the_leaders_lost_distance() {
    for (decel, dur, rec, k2, k3) in [
        (1.0, 2.0, 1.0, 1.0, 0.5),
        (2.0, 1.0, 0.5, 0.5, 1.0),
        (0.5, 3.0, 1.0, 1.0, 0.0),
    ] {
        let d = Disturbance {
            name: "brake".into(),
            duration_s: 80.0,
            checks: String::new(),
            event: DisturbanceEvent::Brake {
                decel_mps2: decel,
                start_s: 5.0,
                duration_s: dur,
                recover_mps2: rec,
            },
        };
        let tr = run(&candidate(k2, k3), &d);
        assert!((tr.t.last().unwrap() - 80.0).abs() < 1e-9);
        let depth = decel * dur;
        let lost = 0.5 * depth * (dur + depth / rec);
        let expected = -lost * k2 / (k2 + k3);
        let got = tr.gap.last().unwrap() - tr.gap[0];
        assert!(
            (got - expected).abs() < 1e-4,
            "brake {decel}×{dur}, k2 {k2}, k3 {k3}: Δgap {got} vs {expected}"
        );
        // Back at v* at the end.
        assert!((tr.v.last().unwrap() - V_STAR).abs() < 1e-6);
    }
}

#[test]
fn after_a_step_a_k1_zero_cav_settles_short_of_the_new_speed() {
    let (k2, k3, delta) = (1.0, 0.5, -0.5);
    let d = Disturbance {
        name: "step".into(),
        duration_s: 30.0,
        checks: String::new(),
        event: DisturbanceEvent::Step {
            delta_mps: delta,
            start_s: 1.0,
        },
    };
    let tr = run(&candidate(k2, k3), &d);
    let n = tr.v.len();
    let v_end = tr.v[n - 1];
    assert!(
        (v_end - (V_STAR + delta * k3 / (k2 + k3))).abs() < 1e-6,
        "{v_end}"
    );
    // The gap's slope over the last 5 s: δ k2/(k2 + k3) per second.
    let i = tr.t.iter().position(|&t| t >= 25.0).unwrap();
    let slope = (tr.gap[n - 1] - tr.gap[i]) / (tr.t[n - 1] - tr.t[i]);
    assert!((slope - delta * k2 / (k2 + k3)).abs() < 1e-6, "{slope}");
}
