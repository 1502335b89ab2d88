//! Why an ensemble could not be made.

use stopgo_analysis::AnalysisError;
use stopgo_scenario::{ScenarioError, SummaryRunError};

#[derive(Debug, thiserror::Error)]
pub enum EnsembleError {
    /// The scenario is refused (with the first seed: whatever does not depend on the seed).
    #[error(transparent)]
    Scenario(ScenarioError),
    /// The scenario is refused with this seed's sampled population.
    #[error("seed {seed}: {source}")]
    SeedScenario { seed: u64, source: ScenarioError },
    /// This seed's run failed or could not start.
    #[error("seed {seed}: {source}")]
    Run { seed: u64, source: SummaryRunError },
    /// The frequency-domain analysis refused the scenario or its grid.
    #[error(transparent)]
    Analysis(AnalysisError),
    /// The frequency-domain analysis refused this seed's population.
    #[error("seed {seed}: {source}")]
    SeedAnalysis { seed: u64, source: AnalysisError },
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    /// Stopped from outside (Ctrl-C) before every seed was done.
    #[error("interrupted after {done} of {total} seeds")]
    Interrupted { done: usize, total: usize },
}

impl EnsembleError {
    /// True for errors of the input (exit status 2), false for failures of a run (1).
    pub fn is_bad_input(&self) -> bool {
        match self {
            EnsembleError::Scenario(_) | EnsembleError::SeedScenario { .. } => true,
            EnsembleError::Run { source, .. } => source.is_bad_input(),
            EnsembleError::Analysis(e) | EnsembleError::SeedAnalysis { source: e, .. } => {
                e.is_bad_input()
            }
            EnsembleError::Threads { .. } | EnsembleError::Interrupted { .. } => false,
        }
    }
}

/// The pool of `threads` workers (None: one per core), and its size.
pub(crate) fn pool(threads: Option<usize>) -> Result<(rayon::ThreadPool, usize), EnsembleError> {
    stopgo_parallel::thread_pool(threads, "stopgo-ensemble").map_err(|e| EnsembleError::Threads {
        threads: stopgo_parallel::thread_pool::threads_or_cores(threads),
        message: e.to_string(),
    })
}
