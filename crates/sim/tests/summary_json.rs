//! The summary's own JSON writer against serde_json's.

use std::sync::atomic::AtomicBool;

use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
use stopgo_sim::summary::{Summary, SummaryObserver};

fn summary_of(text: &str) -> Summary {
    let loaded =
        LoadedScenario::from_text(text, "t.json", std::path::Path::new(".")).expect("scenario");
    let prepared = Prepared::new(loaded, &Overrides::default()).expect("prepared");
    let mut observer = SummaryObserver::new(&prepared.summary_setup()).expect("observer");
    prepared
        .simulation()
        .expect("simulation")
        .run(&mut [&mut observer], &AtomicBool::new(false))
        .expect("run");
    observer.into_summary().expect("finished")
}

#[test]
fn the_parallel_json_is_serde_jsons_byte_for_byte() {
    // A brake on a ring with a collision-free mix of models: Some and None fields, a
    // string with characters to escape in the scenario's name.
    let mut summary = summary_of(
        r#"{"format": 1, "name": "a \"quoted\" name\nand a line", "road": {"type": "ring", "length_m": 700.0},
          "vehicles": [{"type": "hdv", "count": 20, "model": {"type": "fvdm", "alpha_per_s": 0.6,
            "beta_per_s": 0.9, "tau_s": 0.3}}],
          "disturbances": [{"vehicle": 3, "start_s": 1.0, "duration_s": 2.0, "accel_mps2": -2.0}],
          "time": {"dt_s": 0.1, "duration_s": 10.0}}"#,
    );
    let rows = summary.vehicles.clone();
    // 0, 1, 20 vehicles, and more than one parallel chunk (1024) with a partial last one.
    for n in [0, 1, 20, 2500] {
        summary.vehicles = rows.iter().cycle().take(n).cloned().collect();
        let serde = serde_json::to_string_pretty(&summary).expect("serde");
        let ours = summary.to_json_pretty().expect("ours");
        assert_eq!(ours, serde, "{n} vehicles");
        assert_eq!(summary.vehicles.len(), n, "the vehicles are put back");
    }
}
