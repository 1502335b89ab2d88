//! Why a sweep was refused or stopped, and so which exit status it gets.

use std::path::PathBuf;

/// A sweep's failure. [`SweepError::is_bad_input`] separates bad input (exit status 2, refused
/// before any run) from failures while running (exit status 1).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The sweep file or its base scenario is malformed: a syntax error, an unknown field, an
    /// axis without values, a pointer that names nothing.
    #[error("{file}: {}{message}", location(.path, .line_col))]
    BadSweep {
        file: String,
        /// Where in the file, e.g. `axes[1].pointer` (empty: the whole file).
        path: String,
        line_col: Option<(usize, usize)>,
        message: String,
    },
    /// One run's scenario is refused (an axis value of the wrong type, a share of CAVs that
    /// leaves no equilibrium, ...).
    #[error("{file}: run {run} ({values}): {message}")]
    BadRun {
        file: String,
        run: usize,
        /// The run's axis values, `pointer = value, ...`.
        values: String,
        message: String,
    },
    /// The output cannot be used as asked (it exists without `--force`, a file to resume
    /// belongs to another sweep, ...).
    #[error("{}: {message}", .path.display())]
    Output { path: PathBuf, message: String },
    /// Shard files that do not join into one sweep.
    #[error("{0}")]
    Merge(String),
    /// Reading or writing a file failed.
    #[error("{}: {source}", .path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A run could not be carried out (not a result such as a collision or a blow-up, which
    /// are rows of the CSV).
    #[error("run {run} failed: {message}")]
    RunFailed { run: usize, message: String },
    /// No worker threads.
    #[error("cannot start {threads} worker threads: {message}")]
    Threads { threads: usize, message: String },
    /// Stopped from outside (Ctrl-C): the output holds every row before the first unfinished
    /// run, and `--resume` continues.
    #[error("interrupted: {written} of {total} rows written{}", resume_hint(.partial))]
    Interrupted {
        written: usize,
        total: usize,
        partial: Option<PathBuf>,
    },
}

impl SweepError {
    /// True for bad input or usage (exit status 2), false for failures of the sweep (1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            SweepError::BadSweep { .. }
                | SweepError::BadRun { .. }
                | SweepError::Output { .. }
                | SweepError::Merge(_)
        )
    }

    pub(crate) fn bad(file: &str, path: impl Into<String>, message: impl Into<String>) -> Self {
        SweepError::BadSweep {
            file: file.to_string(),
            path: path.into(),
            line_col: None,
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SweepError::Io {
            path: path.into(),
            source,
        }
    }
}

fn location(path: &str, line_col: &Option<(usize, usize)>) -> String {
    match (line_col, path.is_empty()) {
        (Some((l, c)), _) => format!("line {l}, column {c}: "),
        (None, true) => String::new(),
        (None, false) => format!("{path}: "),
    }
}

fn resume_hint(partial: &Option<PathBuf>) -> String {
    match partial {
        Some(p) => format!(" to {} (`--resume` continues)", p.display()),
        None => String::new(),
    }
}
