//! What the whole-run benches share: their scenarios (`benches/scenarios/*.json`), edited as
//! JSON, and the throughput unit (vehicle-steps: followers × steps).

use std::path::{Path, PathBuf};

use serde_json::Value;
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};

pub fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/scenarios")
}

/// A bench scenario with `edit` applied to its JSON.
pub fn prepared(name: &str, edit: impl FnOnce(&mut Value)) -> Prepared {
    let path = scenarios_dir().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).expect("bench scenario");
    let mut value: Value = serde_json::from_str(&text).expect("bench scenario JSON");
    edit(&mut value);
    let loaded = LoadedScenario::from_value(value, text, name, &scenarios_dir()).expect("valid");
    Prepared::new(loaded, &Overrides::default()).expect("prepared")
}

/// Followers × steps of a full run.
pub fn vehicle_steps(p: &Prepared) -> u64 {
    let followers = p.population.len() - usize::from(p.population.is_open_road());
    followers as u64 * p.settings.steps
}
