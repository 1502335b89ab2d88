//! Why a command failed, and so which exit status it gets: 2 for bad input or usage, 1 for a
//! run that failed. The libraries' errors come in whole through `From` (each knows whether it
//! is the input's fault); the binary's own findings (a flag, a combination of flags, writing
//! stdout) are its two string variants; [`Context`] puts a file or flag name before a
//! library's message.

use std::fmt::Display;

use stopgo_analysis::AnalysisError;
use stopgo_design::DesignError;
use stopgo_ensemble::EnsembleError;
use stopgo_plot::{PlotError, ScaleEnd, SweepColumn};
use stopgo_scenario::ScenarioError;
use stopgo_sim::observer::ObserverError;
use stopgo_sim::RunError;
use stopgo_sinks::inspect::InspectError;
use stopgo_sinks::live::LiveError;
use stopgo_sweep::SweepError;
use stopgo_trajectory::TrajectoryError;

type Source = Box<dyn std::error::Error + Send + Sync>;

/// Why a command failed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input or usage the binary finds itself: exit status 2.
    #[error("{0}")]
    BadInput(String),
    /// A failure the binary finds itself (an interrupted run, a full disk): exit status 1.
    #[error("{0}")]
    Failed(String),
    /// A library's bad input, named by its file or flag: exit status 2.
    #[error("{what}: {source}")]
    BadInputIn { what: String, source: Source },
    /// A library's failure, named by its file or output: exit status 1.
    #[error("{what}: {source}")]
    FailedIn { what: String, source: Source },
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    #[error(transparent)]
    Run(Box<RunError>),
    #[error(transparent)]
    Analysis(Box<AnalysisError>),
    #[error(transparent)]
    Ensemble(Box<EnsembleError>),
    #[error(transparent)]
    Sweep(Box<SweepError>),
    #[error(transparent)]
    Observer(Box<ObserverError>),
    #[error(transparent)]
    Design(Box<DesignError>),
    /// An output that failed while the run wrote it (the error names the file).
    #[error("run failed writing {0}")]
    Output(Box<RunError>),
    /// A batch of runs interrupted before any of it was written.
    #[error("{0}: nothing written")]
    NothingWritten(Box<EnsembleError>),
    /// The live view's server did not start.
    #[error(
        "{0} (another `stopgo run --live` or program on that port? give another: --live \
         HOST:PORT, or port 0 for a free one)"
    )]
    Live(Box<LiveError>),
    /// A trajectory file the reader refuses, or cannot read.
    #[error("{file}: {}", trajectory_message(.source))]
    Trajectory {
        file: String,
        source: TrajectoryError,
    },
    /// An MCAP log that cannot be inspected.
    #[error("{}", inspect_message(.file, .source))]
    Inspect { file: String, source: InspectError },
    /// A picture that could not be made; its settings named as the user gave them.
    #[error("{}", plot_message(.0))]
    Plot(Box<PlotError>),
    #[error("cannot write JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// The libraries' errors, boxed: a command's `Result` stays small.
macro_rules! from_boxed {
    ($($variant:ident($error:ty)),* $(,)?) => {
        $(impl From<$error> for CliError {
            fn from(e: $error) -> Self {
                CliError::$variant(Box::new(e))
            }
        })*
    };
}

from_boxed!(
    Scenario(ScenarioError),
    Run(RunError),
    Analysis(AnalysisError),
    Ensemble(EnsembleError),
    Sweep(SweepError),
    Observer(ObserverError),
    Design(DesignError),
    Plot(PlotError),
    Live(LiveError),
);

impl CliError {
    pub fn exit_code(&self) -> i32 {
        let bad_input = match self {
            CliError::BadInput(_)
            | CliError::BadInputIn { .. }
            | CliError::Scenario(_)
            | CliError::Run(_) => true,
            CliError::Failed(_)
            | CliError::FailedIn { .. }
            | CliError::Observer(_)
            | CliError::Output(_)
            | CliError::NothingWritten(_)
            | CliError::Live(_)
            | CliError::Json(_) => false,
            CliError::Analysis(e) => e.is_bad_input(),
            CliError::Ensemble(e) => e.is_bad_input(),
            CliError::Sweep(e) => e.is_bad_input(),
            CliError::Design(e) => e.is_bad_input(),
            CliError::Plot(e) => e.is_bad_input(),
            CliError::Trajectory { source, .. } => source.is_bad_input(),
            CliError::Inspect { .. } => true,
        };
        if bad_input {
            2
        } else {
            1
        }
    }
}

/// A library error with the name of what it is about in front: `--omega: …`, `run.csv: …`.
pub trait Context<T> {
    /// The input's fault: exit status 2.
    fn bad_input_in(self, what: impl Display) -> Result<T, CliError>;
    /// The run's failure: exit status 1.
    fn failed_in(self, what: impl Display) -> Result<T, CliError>;
}

impl<T, E: std::error::Error + Send + Sync + 'static> Context<T> for Result<T, E> {
    fn bad_input_in(self, what: impl Display) -> Result<T, CliError> {
        self.map_err(|e| CliError::BadInputIn {
            what: what.to_string(),
            source: Box::new(e),
        })
    }

    fn failed_in(self, what: impl Display) -> Result<T, CliError> {
        self.map_err(|e| CliError::FailedIn {
            what: what.to_string(),
            source: Box::new(e),
        })
    }
}

impl CliError {
    /// A trajectory reader's error about `file`.
    pub fn trajectory(file: &str, source: TrajectoryError) -> CliError {
        CliError::Trajectory {
            file: file.to_string(),
            source,
        }
    }
}

fn trajectory_message(e: &TrajectoryError) -> String {
    match e {
        TrajectoryError::Io(io) => format!("cannot read: {io}"),
        other => other.to_string(),
    }
}

fn inspect_message(file: &str, e: &InspectError) -> String {
    match e {
        // The path is in the message already.
        InspectError::Read { .. } => e.to_string(),
        other => format!("{file}: {other}"),
    }
}

/// A picture's error as `stopgo plot` words it: a setting by the flag that gave it.
fn plot_message(e: &PlotError) -> String {
    let flag = |end: &ScaleEnd| match end {
        ScaleEnd::Low => "--speed-min",
        ScaleEnd::High => "--speed-max",
    };
    match e {
        PlotError::Window { from_s, to_s } => {
            format!("--from {from_s} s and --to {to_s} s: the window must have --from < --to")
        }
        PlotError::EmptyWindow { file, from_s, to_s } => {
            format!("{file}: no time step between --from {from_s} s and --to {to_s} s")
        }
        PlotError::RingLength { length_m } => {
            format!("--ring-length {length_m}: must be a positive length in metres")
        }
        PlotError::SpeedNotFinite { end, speed_mps } => {
            format!("{} {speed_mps}: must be a finite speed in m/s", flag(end))
        }
        PlotError::SpeedRange { lo_mps, hi_mps } => {
            format!("speed range {lo_mps}..{hi_mps} m/s: --speed-min must not exceed --speed-max")
        }
        PlotError::Column {
            file,
            which,
            message,
        } => {
            let flag = match which {
                SweepColumn::X => "--x",
                SweepColumn::Y => "--y",
                SweepColumn::Group => "--group",
            };
            format!("{file}: {flag}: {message}")
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_status_follows_whose_fault_it_is() {
        assert_eq!(CliError::BadInput("x".into()).exit_code(), 2);
        assert_eq!(CliError::Failed("x".into()).exit_code(), 1);
        let io = || std::io::Error::other("disk full");
        let e = Err::<(), _>(io()).failed_in("out.csv").unwrap_err();
        assert_eq!(
            (e.exit_code(), e.to_string().as_str()),
            (1, "out.csv: disk full")
        );
        let e = Err::<(), _>(io()).bad_input_in("--omega").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let e = CliError::from(PlotError::Font);
        assert_eq!(e.exit_code(), 1);
        let e = CliError::from(PlotError::RingLength { length_m: -1.0 });
        assert_eq!(
            (e.exit_code(), e.to_string().as_str()),
            (2, "--ring-length -1: must be a positive length in metres")
        );
    }
}
