//! Why the MCAP log could not be written.

use stopgo_metrics::MetricsError;

/// A failure of the MCAP sink.
#[derive(Debug, thiserror::Error)]
pub enum McapSinkError {
    /// The MCAP library refused a record.
    #[error("MCAP writer: {0}")]
    Mcap(::mcap::McapError),
    /// Writing the file failed.
    #[error("writing the MCAP log: {0}")]
    Io(#[from] std::io::Error),
    /// The safety settings are not valid.
    #[error("MCAP log metrics: {0}")]
    Metrics(#[from] MetricsError),
    /// An option of [`McapOptions`](super::McapOptions) is out of range.
    #[error("MCAP option {name}: {reason}")]
    Option { name: &'static str, reason: String },
    /// The run's description does not hold together (e.g. one length per vehicle missing).
    #[error("MCAP log: {0}")]
    RunInfo(String),
    /// A frame whose slices do not have one value per vehicle.
    #[error("MCAP log: frame at step {step} has {got} values of {field} for {expected} vehicles")]
    FrameShape {
        step: u64,
        field: &'static str,
        got: usize,
        expected: usize,
    },
    /// The observer methods were called out of order.
    #[error("MCAP log: {0}")]
    Order(&'static str),
    /// An earlier failure of the log, repeated.
    #[error("{0}")]
    Failed(String),
    /// The writer thread died without saying why (a panic).
    #[error("MCAP log: the writer thread panicked")]
    WriterPanicked,
}

impl From<::mcap::McapError> for McapSinkError {
    /// I/O errors are taken out of the MCAP error, whose message does not show them.
    fn from(e: ::mcap::McapError) -> Self {
        match e {
            ::mcap::McapError::Io(io) => McapSinkError::Io(io),
            other => McapSinkError::Mcap(other),
        }
    }
}
