//! Amplification on a ring, where no vehicle is a leader.
//!
//! On a ring every vehicle of a wave swings alike, so amplitudes relative to any one of them
//! (the disturbed one included) read ≈ 1 whatever the wave does. The reference is instead the
//! dip the disturbance alone imposes on the vehicle it acts on, half of |accel| · duration: a
//! wave that grows beyond it amplifies, one that dies damps. Every vehicle counts, vehicle 0
//! included. The run's summary and `stopgo metrics` on a ring's file both use this rule.

use crate::amplitude_report::AmplitudeReport;
use crate::string_stability::StringStability;

/// The reference amplitude of a ring disturbed by an acceleration `accel_mps2` held for
/// `duration_s`: half the speed it takes away, m/s; `None` when that is 0 (no disturbance)
/// or not finite.
pub fn ring_reference_mps(accel_mps2: f64, duration_s: f64) -> Option<f64> {
    Some(0.5 * (accel_mps2 * duration_s).abs()).filter(|r| r.is_finite() && *r > 0.0)
}

impl StringStability {
    /// The verdict on a ring from per-vehicle amplifications over the ring's reference
    /// ([`ring_reference_mps`]): as [`from_amplifications`](Self::from_amplifications), but
    /// every vehicle counts, the first one too.
    pub fn on_ring(amplification: &[Option<f64>], tolerance: f64) -> Self {
        Self::over(amplification, 0, tolerance)
    }
}

impl AmplitudeReport {
    /// Makes amplifications and the verdict those of a ring with reference amplitude
    /// `reference_mps` ([`ring_reference_mps`]); `None` (an undisturbed ring, or a file whose
    /// disturbance is not known) leaves every amplification and the verdict unknown.
    pub fn relative_to_ring(&mut self, reference_mps: Option<f64>) {
        let reference_mps = reference_mps.filter(|r| r.is_finite() && *r > 0.0);
        for v in &mut self.vehicles {
            v.amplification = match (v.speed_amplitude_mps, reference_mps) {
                (Some(x), Some(r)) => Some(x / r),
                _ => None,
            };
        }
        let amplifications: Vec<Option<f64>> =
            self.vehicles.iter().map(|v| v.amplification).collect();
        self.string_stability =
            StringStability::on_ring(&amplifications, self.string_stability.tolerance);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_is_half_the_speed_taken_away() {
        assert_eq!(ring_reference_mps(-2.0, 1.0), Some(1.0));
        assert_eq!(ring_reference_mps(3.0, 0.5), Some(0.75));
        assert_eq!(ring_reference_mps(0.0, 1.0), None);
        assert_eq!(ring_reference_mps(f64::NAN, 1.0), None);
    }

    #[test]
    fn every_vehicle_counts_on_a_ring() {
        // Vehicle 0 alone amplifies: on an open road it would be the reference and ignored.
        let s = StringStability::on_ring(&[Some(1.5), Some(0.9), Some(1.0)], 1e-3);
        assert_eq!(s.string_stable, Some(false));
        assert_eq!(s.worst_vehicle, Some(0));
        assert_eq!(s.first_amplifying_vehicle, Some(0));
        assert_eq!(s.max_amplification, Some(1.5));
        let s = StringStability::on_ring(&[Some(0.5), Some(0.9), Some(0.7)], 1e-3);
        assert_eq!(s.string_stable, Some(true));
        assert_eq!(s.worst_vehicle, Some(1));
        // One vehicle is enough for a verdict (it is measured against the disturbance).
        assert_eq!(
            StringStability::on_ring(&[Some(0.5)], 1e-3).string_stable,
            Some(true)
        );
        assert_eq!(
            StringStability::on_ring(&[None, None], 1e-3).string_stable,
            None
        );
    }
}
