//! A scenario file's frequency-domain prediction, as `stopgo analyze` makes it (the runner's
//! `analysis` module): the gain and n* pictures draw exactly what `analyze --json` prints.

use std::path::Path;

use stopgo_analysis::{analyze_population, scenario_omegas};
use stopgo_freq::PlatoonAnalysis;
use stopgo_scenario::format::LoadedScenario;

use super::common::CliError;

/// A scenario's name and analysis.
#[derive(Debug, Clone)]
pub struct ScenarioAnalysis {
    pub name: String,
    pub file: String,
    pub analysis: PlatoonAnalysis,
}

impl ScenarioAnalysis {
    pub fn from_file(path: &Path) -> Result<Self, CliError> {
        let bad = |e: &dyn std::fmt::Display| CliError::BadInput(e.to_string());
        let loaded = LoadedScenario::from_file(path).map_err(|e| bad(&e))?;
        let pop = stopgo_scenario::build_population(&loaded).map_err(|e| bad(&e))?;
        let analysed =
            scenario_omegas(&loaded).and_then(|omegas| analyze_population(&loaded, &pop, &omegas));
        let analysis = analysed.map_err(|e| {
            if e.is_bad_input() {
                CliError::BadInput(e.to_string())
            } else {
                CliError::Failed(e.to_string())
            }
        })?;
        Ok(ScenarioAnalysis {
            name: loaded.scenario.name.clone(),
            file: loaded.file.clone(),
            analysis,
        })
    }
}
