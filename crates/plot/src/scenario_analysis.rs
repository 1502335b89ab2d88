//! A scenario file's frequency-domain prediction, as `stopgo analyze` makes it (the runner's
//! `analysis` module): the gain and n* pictures draw exactly what `analyze --json` prints.

use std::path::Path;

use stopgo_analysis::{analyze_population, scenario_omegas};
use stopgo_freq::PlatoonAnalysis;
use stopgo_scenario::format::LoadedScenario;

use crate::PlotError;

/// A scenario's name and analysis.
#[derive(Debug, Clone)]
pub struct ScenarioAnalysis {
    pub name: String,
    pub file: String,
    pub analysis: PlatoonAnalysis,
}

impl ScenarioAnalysis {
    pub fn from_file(path: &Path) -> Result<Self, PlotError> {
        let loaded = LoadedScenario::from_file(path)?;
        let pop = stopgo_scenario::build_population(&loaded)?;
        let omegas = scenario_omegas(&loaded)?;
        let analysis = analyze_population(&loaded, &pop, &omegas)?;
        Ok(ScenarioAnalysis {
            name: loaded.scenario.name.clone(),
            file: loaded.file.clone(),
            analysis,
        })
    }
}
