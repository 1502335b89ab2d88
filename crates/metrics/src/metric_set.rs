//! The metrics stopgo measures, fed as one: what the run summary, the log's running metrics
//! and `stopgo metrics` all build, so that a new metric is added in one place.

use serde::{Deserialize, Serialize};

use crate::amplitude_accumulator::AmplitudeAccumulator;
use crate::amplitude_config::AmplitudeConfig;
use crate::amplitude_report::{AmplitudeReport, VehicleAmplitude};
use crate::error::MetricsError;
use crate::safety_accumulator::SafetyAccumulator;
use crate::safety_config::SafetyConfig;
use crate::safety_report::{SafetyReport, SafetyTotals, VehicleSafety};
use crate::sample::Sample;
use crate::speed_range::SpeedRanges;

/// What amplifications are relative to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Road {
    /// An open road: the reference vehicle's amplitude (the leader's unless the amplitude
    /// settings say otherwise).
    Open,
    /// A ring, which has no leader: the amplitude its disturbance alone imposes, m/s
    /// ([`ring_reference_mps`](crate::ring_reference_mps)); `None`: unknown, and so are the
    /// amplifications and the verdict.
    Ring {
        /// The reference amplitude, m/s.
        reference_mps: Option<f64>,
    },
}

/// Which metrics a [`MetricSet`] measures, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSetConfig {
    /// TTC*, Δt and spacing bounds: TET, TIT, TTC, DRAC, gaps, collisions.
    pub safety: SafetyConfig,
    /// Speed amplitudes, amplifications and the string-stability verdict; `None`: not
    /// measured (a live gauge has no window yet).
    pub amplitude: Option<AmplitudeConfig>,
    /// Each vehicle's speed range over the samples at `t ≥` this, s; `None`: not tracked.
    pub speed_range_from_s: Option<f64>,
    /// What amplifications are relative to.
    pub road: Road,
}

impl MetricSetConfig {
    /// Safety metrics alone, on an open road.
    pub fn safety(safety: SafetyConfig) -> Self {
        Self {
            safety,
            amplitude: None,
            speed_range_from_s: None,
            road: Road::Open,
        }
    }

    /// With speed amplitudes measured as `amplitude` says.
    pub fn with_amplitude(mut self, amplitude: AmplitudeConfig) -> Self {
        self.amplitude = Some(amplitude);
        self
    }

    /// With each vehicle's speed range tracked from `from_s` on (`f64::NEG_INFINITY`: all).
    pub fn with_speed_range_from(mut self, from_s: f64) -> Self {
        self.speed_range_from_s = Some(from_s);
        self
    }

    /// On `road`.
    pub fn on(mut self, road: Road) -> Self {
        self.road = road;
        self
    }
}

/// Every metric of a platoon, streamed: one [`observe`](Self::observe) a sample feeds each
/// accumulator the configuration asks for, and one [`report`](Self::report) holds all they
/// found.
#[derive(Debug, Clone)]
pub struct MetricSet {
    road: Road,
    safety: SafetyAccumulator,
    amplitude: Option<AmplitudeAccumulator>,
    speed_ranges: Option<SpeedRanges>,
}

impl MetricSet {
    /// For `n_vehicles` vehicles.
    pub fn new(config: MetricSetConfig, n_vehicles: usize) -> Result<Self, MetricsError> {
        Ok(Self {
            road: config.road,
            safety: SafetyAccumulator::new(config.safety, n_vehicles)?,
            amplitude: config
                .amplitude
                .map(|a| AmplitudeAccumulator::new(a, n_vehicles))
                .transpose()?,
            speed_ranges: config
                .speed_range_from_s
                .map(|from_s| SpeedRanges::new(from_s, n_vehicles)),
        })
    }

    /// Takes the sample at `t_s`. `predecessor` names, per vehicle, the index of the one it
    /// follows (a lane that changes, see [`SafetyAccumulator::observe_following`]); empty:
    /// vehicle `i` follows `i − 1` ([`SafetyAccumulator::observe`]).
    pub fn observe(
        &mut self,
        t_s: f64,
        sample: &Sample<'_>,
        predecessor: &[Option<usize>],
    ) -> Result<(), MetricsError> {
        if predecessor.is_empty() {
            self.safety.observe(t_s, sample)?;
        } else {
            self.safety.observe_following(t_s, sample, predecessor)?;
        }
        if let Some(a) = &mut self.amplitude {
            a.observe(t_s, sample.speed_mps)?;
        }
        if let Some(r) = &mut self.speed_ranges {
            r.observe(t_s, sample.speed_mps)?;
        }
        Ok(())
    }

    /// Platoon safety totals so far: O(vehicles), no allocation.
    pub fn totals(&self) -> SafetyTotals {
        self.safety.totals()
    }

    /// The speed ranges so far, when tracked.
    pub fn speed_ranges(&self) -> Option<&SpeedRanges> {
        self.speed_ranges.as_ref()
    }

    /// Everything so far, without consuming the set.
    pub fn report(&self) -> MetricReport {
        let mut amplitude = self.amplitude.as_ref().map(AmplitudeAccumulator::report);
        if let (Some(a), Road::Ring { reference_mps }) = (amplitude.as_mut(), self.road) {
            a.relative_to_ring(reference_mps);
        }
        MetricReport {
            safety: self.safety.report(),
            amplitude,
            largest_half_range_mps: self
                .speed_ranges
                .as_ref()
                .and_then(SpeedRanges::largest_half_range_mps),
        }
    }

    /// The final report.
    pub fn finish(self) -> MetricReport {
        self.report()
    }
}

/// What a [`MetricSet`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricReport {
    /// Safety metrics, per vehicle and for the platoon.
    pub safety: SafetyReport,
    /// Amplitudes and the verdict, when measured.
    pub amplitude: Option<AmplitudeReport>,
    /// The largest half peak-to-peak speed of any vehicle over the tracked stretch, m/s.
    pub largest_half_range_mps: Option<f64>,
}

impl MetricReport {
    /// Vehicle `i`'s metrics (`None` for an index out of range).
    pub fn vehicle(&self, i: usize) -> Option<VehicleMetrics> {
        let safety = self.safety.vehicles.get(i)?;
        let amplitude = self.amplitude.as_ref().and_then(|a| a.vehicles.get(i));
        Some(VehicleMetrics::of(safety, amplitude))
    }
}

/// One vehicle's headline metrics, safety and waves together.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleMetrics {
    /// TET, s.
    pub tet_s: f64,
    /// TIT, s².
    pub tit_s2: f64,
    /// Smallest TTC, s.
    pub min_ttc_s: Option<f64>,
    /// Smallest gap, m (`None` for a vehicle without a predecessor).
    pub min_gap_m: Option<f64>,
    /// Largest DRAC, m/s².
    pub drac_max_mps2: Option<f64>,
    /// Time outside the spacing bounds, s.
    pub spacing_violations_s: f64,
    /// Speed amplitude, m/s.
    pub speed_amplitude_mps: Option<f64>,
    /// Over the reference amplitude (the leader's, or a ring's).
    pub amplification: Option<f64>,
}

impl VehicleMetrics {
    /// From one vehicle's lines of the safety and amplitude reports.
    pub fn of(safety: &VehicleSafety, amplitude: Option<&VehicleAmplitude>) -> Self {
        Self {
            tet_s: safety.tet_s,
            tit_s2: safety.tit_s2,
            min_ttc_s: safety.min_ttc_s,
            min_gap_m: safety.min_gap_m,
            drac_max_mps2: safety.drac_max_mps2,
            spacing_violations_s: safety.spacing_violations_s,
            speed_amplitude_mps: amplitude.and_then(|a| a.speed_amplitude_mps),
            amplification: amplitude.and_then(|a| a.amplification),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dft_window::DftWindow;

    const NAN: f64 = f64::NAN;

    /// The set reports what its accumulators, fed alone, report.
    #[test]
    fn one_observe_feeds_every_accumulator() {
        let safety = SafetyConfig::new(4.0, 0.5).unwrap();
        let window = DftWindow::last_periods(std::f64::consts::PI / 2.0, 8.0, 1).unwrap();
        let amplitude = AmplitudeConfig::dft(window, 0.5);
        let config = MetricSetConfig::safety(safety)
            .with_amplitude(amplitude)
            .with_speed_range_from(2.0);
        let mut set = MetricSet::new(config, 2).unwrap();
        let mut alone = (
            SafetyAccumulator::new(safety, 2).unwrap(),
            AmplitudeAccumulator::new(amplitude, 2).unwrap(),
        );
        for k in 0..=16 {
            let t = 0.5 * k as f64;
            let speed = [10.0 + (t * 1.5).sin(), 10.0 + 1.5 * (t * 1.5 - 0.3).sin()];
            let spacing = [NAN, 20.0 - 0.1 * t];
            let gap = [NAN, 15.0 - 0.1 * t];
            let s = Sample {
                speed_mps: &speed,
                spacing_m: &spacing,
                gap_m: &gap,
            };
            set.observe(t, &s, &[]).unwrap();
            alone.0.observe(t, &s).unwrap();
            alone.1.observe(t, &speed).unwrap();
        }
        assert_eq!(set.totals(), alone.0.totals());
        let report = set.finish();
        assert_eq!(report.safety, alone.0.finish());
        assert_eq!(report.amplitude, Some(alone.1.finish()));
        assert!(report.largest_half_range_mps.is_some_and(|a| a > 1.0));
        let v = report.vehicle(1).unwrap();
        assert_eq!(v.tet_s, report.safety.vehicles[1].tet_s);
        assert!(report.vehicle(2).is_none());
    }

    /// On a ring the amplifications are over the reference amplitude, vehicle 0 included.
    #[test]
    fn a_ring_is_relative_to_its_reference() {
        let safety = SafetyConfig::new(3.0, 1.0).unwrap();
        let config = MetricSetConfig::safety(safety)
            .with_amplitude(AmplitudeConfig::peak_to_peak(0.0, 1.0))
            .on(Road::Ring {
                reference_mps: Some(2.0),
            });
        let mut set = MetricSet::new(config, 2).unwrap();
        for v in [[10.0, 10.0], [9.0, 7.0], [10.0, 10.0]] {
            let s = Sample {
                speed_mps: &v,
                spacing_m: &[50.0, 50.0],
                gap_m: &[45.0, 45.0],
            };
            set.observe(0.0, &s, &[]).unwrap();
        }
        let a = set.finish().amplitude.unwrap();
        assert_eq!(a.vehicles[0].amplification, Some(0.25));
        assert_eq!(a.vehicles[1].amplification, Some(0.75));
    }
}
