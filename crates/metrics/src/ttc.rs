//! Time to collision (Minderhoud & Bovy 2001; docs/model.md §6).

/// Time to collision of a follower, in seconds.
///
/// `gap_m` is bumper to bumper (`x_{i-1} - x_i - length_{i-1}`) and `closing_speed_mps` is
/// `v_i - v_{i-1}` (positive when the follower is faster than its predecessor):
///
/// - `Some(0.0)` when `gap_m <= 0` (the vehicles touch or overlap: a collision);
/// - `Some(gap / closing)` when the gap is positive and the follower is closing;
/// - `None` otherwise (not closing, or no gap at all, e.g. `NaN` for a vehicle without a
///   predecessor): TTC is undefined, not infinite.
///
/// ```
/// use stopgo_metrics::time_to_collision_s;
/// assert_eq!(time_to_collision_s(10.0, 2.0), Some(5.0));
/// assert_eq!(time_to_collision_s(10.0, -1.0), None);
/// assert_eq!(time_to_collision_s(-0.5, -1.0), Some(0.0));
/// ```
pub fn time_to_collision_s(gap_m: f64, closing_speed_mps: f64) -> Option<f64> {
    if gap_m <= 0.0 {
        Some(0.0)
    } else if gap_m > 0.0 && closing_speed_mps > 0.0 {
        Some(gap_m / closing_speed_mps)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_cases() {
        // 12 m gap closed at 4 m/s: 3 s.
        assert_eq!(time_to_collision_s(12.0, 4.0), Some(3.0));
        // Same speed: never collides, undefined (not a large number).
        assert_eq!(time_to_collision_s(12.0, 0.0), None);
        // Opening: undefined.
        assert_eq!(time_to_collision_s(12.0, -3.0), None);
        // Touching or overlapping: 0 whatever the speeds.
        assert_eq!(time_to_collision_s(0.0, -3.0), Some(0.0));
        assert_eq!(time_to_collision_s(-1.0, 2.0), Some(0.0));
        // No predecessor.
        assert_eq!(time_to_collision_s(f64::NAN, 2.0), None);
    }
}
