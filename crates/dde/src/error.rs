//! Construction errors: everything a caller can get wrong is reported, never a panic.

/// Why an [`Integrator`](crate::Integrator) could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DdeError {
    /// The step must be a positive finite number of seconds.
    #[error("step dt_s must be positive and finite, got {0}")]
    BadStep(f64),
    /// The start time must be finite.
    #[error("start time t0_s must be finite, got {0}")]
    BadStart(f64),
    /// A delay is negative, NaN or infinite.
    #[error("delay {index} must be finite and >= 0, got {value} s")]
    BadDelay { index: usize, value: f64 },
    /// The system has no components.
    #[error("the system has no components")]
    Empty,
    /// The history function gave a NaN or infinite value.
    #[error("history at t = {t_s} s is not finite for component {component}")]
    NonFiniteHistory { t_s: f64, component: usize },
    /// The history ring would not fit in memory (or in the address space).
    #[error(
        "history needs {bytes} bytes ({components} components x {rows} grid points x 2 values); \
         a delay of {max_delay_s} s at dt {dt_s} s is too long"
    )]
    HistoryTooLarge {
        bytes: u128,
        components: usize,
        rows: u128,
        max_delay_s: f64,
        dt_s: f64,
    },
    /// A remap names an old component that does not exist.
    #[error("component {index} is to come from old component {old}, but there are {dim}")]
    BadSource {
        index: usize,
        old: usize,
        dim: usize,
    },
    /// A remap gives a source for each of `got` components; the new system has `expected`.
    #[error("a remap gives {got} sources for a system of {expected} components")]
    SourceCount { got: usize, expected: usize },
}
