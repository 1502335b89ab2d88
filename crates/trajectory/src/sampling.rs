//! Uniform sampling: every reader refuses a file whose steps are not one Δt apart.

use crate::trajectory_error::TrajectoryError;

/// Relative tolerance on each sampling interval: looser than the rounding of printed times
/// (1e-12 relative even at t ~ 10⁵ s with Δt = 0.01 s), far tighter than any real jitter.
pub const SAMPLING_TOLERANCE: f64 = 1e-6;

/// Checks that `t_s` (on `line`) comes after `previous_t_s` by the sampling interval: the
/// first difference sets it (`interval_s`), every later one must match it to
/// [`SAMPLING_TOLERANCE`].
pub(crate) fn check_interval(
    interval_s: &mut Option<f64>,
    previous_t_s: f64,
    t_s: f64,
    line: u64,
) -> Result<(), TrajectoryError> {
    if t_s < previous_t_s {
        return Err(TrajectoryError::UnsortedTime {
            line,
            t_s,
            previous_t_s,
        });
    }
    let interval = t_s - previous_t_s;
    match *interval_s {
        None => *interval_s = Some(interval),
        Some(expected_s) => {
            if (interval - expected_s).abs() > SAMPLING_TOLERANCE * expected_s {
                return Err(TrajectoryError::NonUniformSampling {
                    line,
                    t_s,
                    interval_s: interval,
                    expected_s,
                });
            }
        }
    }
    Ok(())
}
