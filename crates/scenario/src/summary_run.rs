//! A run whose one output is its summary (docs/format.md §5), as `stopgo run` computes it: what a
//! sweep and a seed ensemble do for each of their runs.

use std::sync::atomic::AtomicBool;

use stopgo_metrics::MetricsError;
use stopgo_sim::observer::{EndReason, Observer, RunEnd};
use stopgo_sim::{RunError, Summary};

use crate::prepare::Prepared;

/// A finished run: its summary and how it ended.
#[derive(Debug, Clone)]
pub struct SummarisedRun {
    pub summary: Summary,
    pub end: RunEnd,
}

/// Why a run gave no summary.
#[derive(Debug, thiserror::Error)]
pub enum SummaryRunError {
    /// The summary's settings are refused (bad input).
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    /// The simulation cannot be set up (bad input).
    #[error(transparent)]
    Setup(RunError),
    /// The run failed.
    #[error(transparent)]
    Run(RunError),
    /// An observer failed (the summary writes nothing; kept apart should a sink come).
    #[error("the run failed writing an output: {0}")]
    OutputFailed(String),
    #[error("the run produced no summary")]
    NoSummary,
}

impl SummaryRunError {
    /// True for errors of the input (exit status 2), false for failures of the run (1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SummaryRunError::Metrics(_) | SummaryRunError::Setup(_)
        )
    }
}

impl Prepared {
    /// Simulates with the summary as the only observer. `Ok(None)` when `cancel` stopped the
    /// run midway; a collision or a blow-up is a summary (its `end` says which).
    pub fn run_summary(
        &self,
        cancel: &AtomicBool,
    ) -> Result<Option<SummarisedRun>, SummaryRunError> {
        let mut summary = self.summary_observer()?;
        let mut sim = self.simulation().map_err(SummaryRunError::Setup)?;
        let end = {
            let mut observers: [&mut dyn Observer; 1] = [&mut summary];
            sim.run(&mut observers, cancel)
                .map_err(SummaryRunError::Run)?
        };
        match &end.reason {
            EndReason::Interrupted => return Ok(None),
            EndReason::OutputFailed { message } => {
                return Err(SummaryRunError::OutputFailed(message.clone()))
            }
            _ => {}
        }
        let summary = summary.into_summary().ok_or(SummaryRunError::NoSummary)?;
        Ok(Some(SummarisedRun { summary, end }))
    }
}
