//! Axes inside the penetration axis (`/penetration/controller/k2`) crossed with the share
//! and with any other axis: every run's new CAVs carry that run's gain.

use std::path::Path;

use stopgo_sim::Driver;
use stopgo_sweep::SweepFile;

const SWEEP: &str = r#"{"format": 1,
  "scenario": {"format": 1, "name": "pen", "equilibrium_speed_mps": 20.0,
    "vehicles": [{"type": "hdv", "count": 6, "model": {"type": "fvdm", "alpha_per_s": 0.5,
      "beta_per_s": 0.2, "tau_s": 0.5}}],
    "time": {"dt_s": 0.1, "duration_s": 5}},
  "axes": [{"penetration": {"values": [0.34, 0.5],
              "controller": {"type": "linear", "k1": 0.1, "k2": 1, "k3": 0.5}}},
           {"pointer": "/penetration/controller/k2", "values": [0.25, 0.75]},
           {"pointer": "/seed", "range": [0, 2]}]}"#;

#[test]
fn a_gain_axis_inside_the_penetration_axis_sets_every_new_cav() {
    let sweep = SweepFile::from_text(SWEEP, "pen.json", Path::new(".")).unwrap();
    assert_eq!(sweep.run_count(), 8);
    for run in 0..8 {
        let (share_i, k2_i) = (run / 4, (run / 2) % 2);
        let k2 = [0.25, 0.75][k2_i];
        let setup = sweep.setup(run).unwrap();
        let cavs: Vec<String> = setup
            .prepared
            .population
            .vehicles
            .iter()
            .filter_map(|v| match &v.driver {
                Driver::Cav(c) => Some(format!("{c:?}")),
                _ => None,
            })
            .collect();
        // round(0.34 · 6) = 2 and 0.5 · 6 = 3 CAVs.
        assert_eq!(cavs.len(), [2, 3][share_i], "run {run}");
        assert_eq!(setup.penetration_cavs, Some([2, 3][share_i]));
        for c in &cavs {
            assert!(c.contains(&format!("k2: {k2:?}")), "run {run}: {c}");
        }
    }
}

#[test]
fn an_axis_inside_a_missing_penetration_axis_is_refused() {
    let text = SWEEP.replace(
        r#"{"penetration": {"values": [0.34, 0.5],
              "controller": {"type": "linear", "k1": 0.1, "k2": 1, "k3": 0.5}}},"#,
        "",
    );
    let e = SweepFile::from_text(&text, "pen.json", Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(e.contains("there is none"), "{e}");
    // A field the controller does not have: the pointer may add it (as it may add a key to
    // a scenario object), and the run's check refuses the controller, before any run.
    let text = SWEEP.replace("/penetration/controller/k2", "/penetration/controller/k9");
    let sweep = SweepFile::from_text(&text, "pen.json", Path::new(".")).unwrap();
    let e = sweep.setup(0).unwrap_err().to_string();
    assert!(e.contains("penetration.controller"), "{e}");
}
