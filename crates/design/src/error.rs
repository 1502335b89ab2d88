//! Why a design could not be made.

use stopgo_analysis::AnalysisError;
use stopgo_scenario::{ScenarioError, SummaryRunError};

#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// The battery file is refused.
    #[error("{file}: {message}")]
    Battery { file: String, message: String },
    /// The scenario (or a disturbance's variant of it) is refused.
    #[error("{0}")]
    Scenario(String),
    /// The frequency-domain screen cannot be made.
    #[error(transparent)]
    Analysis(Box<AnalysisError>),
    /// A flag's value is refused.
    #[error("{0}")]
    Usage(String),
    /// One run failed.
    #[error("candidate {candidate}, {disturbance}, seed {seed}: {source}")]
    Run {
        candidate: usize,
        disturbance: String,
        seed: u64,
        source: Box<SummaryRunError>,
    },
    /// A design CSV that cannot be read back.
    #[error("{file}: {message}")]
    Rows { file: String, message: String },
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    /// Stopped from outside (Ctrl-C) before every run was done.
    #[error("interrupted after {done} of {total} runs")]
    Interrupted { done: usize, total: usize },
}

impl DesignError {
    /// True for errors of the input (exit status 2), false for failures of a run (1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            DesignError::Battery { .. }
            | DesignError::Scenario(_)
            | DesignError::Usage(_)
            | DesignError::Rows { .. } => true,
            DesignError::Analysis(e) => e.is_bad_input(),
            DesignError::Run { source, .. } => source.is_bad_input(),
            DesignError::Threads { .. } | DesignError::Interrupted { .. } => false,
        }
    }
}

impl From<AnalysisError> for DesignError {
    fn from(e: AnalysisError) -> Self {
        DesignError::Analysis(Box::new(e))
    }
}

impl From<ScenarioError> for DesignError {
    fn from(e: ScenarioError) -> Self {
        DesignError::Scenario(e.to_string())
    }
}
