//! Deceleration rate to avoid the crash (docs/model.md §6).

/// DRAC in m/s²: the constant deceleration the follower needs to match its predecessor's
/// speed exactly when the gap closes, `closing² / (2 gap)`.
///
/// Defined only when the gap is positive and the follower is closing
/// (`closing_speed_mps = v_i - v_{i-1} > 0`); `None` otherwise. At `gap <= 0` the collision has
/// happened and is reported as such, not as an infinite deceleration.
///
/// ```
/// use stopgo_metrics::drac_mps2;
/// assert_eq!(drac_mps2(8.0, 4.0), Some(1.0));
/// assert_eq!(drac_mps2(8.0, 0.0), None);
/// ```
pub fn drac_mps2(gap_m: f64, closing_speed_mps: f64) -> Option<f64> {
    if gap_m > 0.0 && closing_speed_mps > 0.0 {
        Some(closing_speed_mps * closing_speed_mps / (2.0 * gap_m))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_cases() {
        // Closing at 6 m/s with 3 m left: 36 / 6 = 6 m/s².
        assert_eq!(drac_mps2(3.0, 6.0), Some(6.0));
        // Closing at 2 m/s with 10 m: 4 / 20 = 0.2 m/s².
        assert_eq!(drac_mps2(10.0, 2.0), Some(0.2));
        assert_eq!(drac_mps2(10.0, -2.0), None);
        assert_eq!(drac_mps2(0.0, 2.0), None);
        assert_eq!(drac_mps2(f64::NAN, 2.0), None);
    }
}
