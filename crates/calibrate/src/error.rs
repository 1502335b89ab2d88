//! What can go wrong: bad input (a file, a flag) or a fit that could not run.

/// An error of reading a record or of setting up a fit. Every variant is bad input (the
/// binary exits 2) except [`CalibrateError::Io`].
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// A file could not be read (not the user's fault as such).
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// A file's content is wrong at a line (1-based; 0 when the whole file is meant).
    #[error("{file}{}: {message}", line_suffix(*line))]
    BadFile {
        file: String,
        line: u64,
        message: String,
    },
    /// A flag's value is wrong (unknown parameter, bounds outside the domain, …).
    #[error("{flag}: {message}")]
    BadFlag { flag: String, message: String },
    /// A follower's record cannot be fitted (too short, no leader, …).
    #[error("{file}: vehicle {vehicle}: {message}")]
    BadRecord {
        file: String,
        vehicle: String,
        message: String,
    },
}

fn line_suffix(line: u64) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}")
    }
}

impl CalibrateError {
    /// Whether the user can fix it by changing the input (exit 2), rather than a failed run.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, CalibrateError::Io { .. })
    }

    pub(crate) fn file(file: &str, line: u64, message: impl Into<String>) -> Self {
        CalibrateError::BadFile {
            file: file.to_string(),
            line,
            message: message.into(),
        }
    }

    pub(crate) fn flag(flag: &str, message: impl Into<String>) -> Self {
        CalibrateError::BadFlag {
            flag: flag.to_string(),
            message: message.into(),
        }
    }
}
