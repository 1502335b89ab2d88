//! Each vehicle's speed range from a given time on: half of it is the peak-to-peak
//! amplitude, and a running one is a live gauge of the waves.

use crate::error::{check_len, MetricsError};
use crate::parallel::for_vehicle_chunks;

/// The smallest and largest speed of one vehicle so far (±∞ before any sample).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SpeedRange {
    pub(crate) min_mps: f64,
    pub(crate) max_mps: f64,
}

impl SpeedRange {
    pub(crate) const EMPTY: Self = Self {
        min_mps: f64::INFINITY,
        max_mps: f64::NEG_INFINITY,
    };

    /// Widens the range to hold `v`.
    pub(crate) fn observe(&mut self, v: f64) {
        self.min_mps = self.min_mps.min(v);
        self.max_mps = self.max_mps.max(v);
    }

    /// Half of `max − min`: not finite before a sample.
    pub(crate) fn half_mps(&self) -> f64 {
        0.5 * (self.max_mps - self.min_mps)
    }

    /// Widens every vehicle's range by its speed, in parallel for a large platoon.
    pub(crate) fn observe_all(ranges: &mut [Self], speed_mps: &[f64]) {
        for_vehicle_chunks(ranges, speed_mps, |ranges, speed_mps| {
            for (r, &v) in ranges.iter_mut().zip(speed_mps) {
                r.observe(v);
            }
        });
    }
}

/// Each vehicle's half peak-to-peak speed over the samples at `t ≥ from_s`, exactly (no
/// half-step slack: unlike [`AmplitudeMethod::PeakToPeak`](crate::AmplitudeMethod), it
/// gauges a stretch of the run, not a disturbance that starts at a grid point).
#[derive(Debug, Clone)]
pub struct SpeedRanges {
    from_s: f64,
    ranges: Vec<SpeedRange>,
}

impl SpeedRanges {
    /// For `n_vehicles`, from `from_s` on (`f64::NEG_INFINITY`: every sample).
    pub fn new(from_s: f64, n_vehicles: usize) -> Self {
        Self {
            from_s,
            ranges: vec![SpeedRange::EMPTY; n_vehicles],
        }
    }

    /// Takes the speeds (one per vehicle) at `t_s`; earlier samples are ignored. Fails only
    /// on a slice of the wrong length.
    pub fn observe(&mut self, t_s: f64, speed_mps: &[f64]) -> Result<(), MetricsError> {
        check_len("speed", speed_mps.len(), self.ranges.len())?;
        if t_s >= self.from_s {
            SpeedRange::observe_all(&mut self.ranges, speed_mps);
        }
        Ok(())
    }

    /// Half peak-to-peak speed of `vehicle` so far, m/s (`None` before any sample).
    pub fn half_range_mps(&self, vehicle: usize) -> Option<f64> {
        self.ranges
            .get(vehicle)
            .map(SpeedRange::half_mps)
            .filter(|a| a.is_finite())
    }

    /// The largest half range of any vehicle, m/s.
    pub fn largest_half_range_mps(&self) -> Option<f64> {
        (0..self.ranges.len())
            .filter_map(|i| self.half_range_mps(i))
            .reduce(f64::max)
    }

    /// The largest half range of a vehicle behind vehicle 0 over vehicle 0's, and that
    /// vehicle (ties: the first); `None` while vehicle 0 has not moved.
    pub fn worst_amplification(&self) -> Option<(f64, usize)> {
        let reference = self.half_range_mps(0).filter(|&r| r > 0.0)?;
        // A fold, not a `StringStability`: a live gauge asks this at every recorded step,
        // and a verdict would allocate.
        (1..self.ranges.len())
            .filter_map(|i| self.half_range_mps(i).map(|a| (a / reference, i)))
            .filter(|(r, _)| r.is_finite())
            .fold(None, |best, (r, i)| match best {
                Some((b, _)) if b >= r => best,
                _ => Some((r, i)),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Speeds {20, 19, 21} and {20, 23, 17} from t = 1 s: half ranges 1 and 3 over the
    /// samples at t ≥ 1 (the 100 m/s at t = 0 is before), amplification 3 at vehicle 1.
    #[test]
    fn ranges_from_a_time_on() {
        let mut r = SpeedRanges::new(1.0, 2);
        assert_eq!(r.largest_half_range_mps(), None);
        assert_eq!(r.worst_amplification(), None);
        r.observe(0.0, &[100.0, 0.0]).unwrap();
        for (k, v) in [[20.0, 20.0], [19.0, 23.0], [21.0, 17.0]]
            .iter()
            .enumerate()
        {
            r.observe(1.0 + k as f64, v).unwrap();
        }
        assert_eq!(r.half_range_mps(0), Some(1.0));
        assert_eq!(r.half_range_mps(1), Some(3.0));
        assert_eq!(r.half_range_mps(2), None);
        assert_eq!(r.largest_half_range_mps(), Some(3.0));
        assert_eq!(r.worst_amplification(), Some((3.0, 1)));
        assert!(matches!(
            r.observe(4.0, &[1.0]),
            Err(MetricsError::LengthMismatch { .. })
        ));
    }

    /// Two followers with the same amplification: the first is the worst.
    #[test]
    fn ties_go_to_the_first() {
        let mut r = SpeedRanges::new(f64::NEG_INFINITY, 3);
        r.observe(0.0, &[10.0, 10.0, 10.0]).unwrap();
        r.observe(1.0, &[11.0, 12.0, 12.0]).unwrap();
        assert_eq!(r.worst_amplification(), Some((2.0, 1)));
    }
}
