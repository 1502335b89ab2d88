//! One time step of a trajectory file, as every reader gives it.

use stopgo_metrics::Sample;

/// One time step of a file, borrowed from its reader until the next call.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryStep<'a> {
    /// Time of the step, s.
    pub t_s: f64,
    /// Lines of the file the step came from.
    pub first_line: u64,
    /// See `first_line`.
    pub last_line: u64,
    /// Vehicle ids, ascending: index `i` of every slice is vehicle `vehicle_ids[i]`.
    pub vehicle_ids: &'a [u64],
    /// Positions, m.
    pub position_m: &'a [f64],
    /// Lengths, m.
    pub length_m: &'a [f64],
    /// Speeds, spacings and gaps, as the accumulators take them.
    pub sample: Sample<'a>,
    /// With a `predecessor` column: the index (into these slices) of the vehicle each one
    /// follows, `None` for the leader and for vehicles not in the file at this step (whose
    /// values are NaN). Empty without the column: vehicle `i` follows `i − 1`.
    pub predecessor: &'a [Option<usize>],
    /// Δt, known from the end of the first step on (`None` only for a one-step file).
    pub sample_interval_s: Option<f64>,
}
