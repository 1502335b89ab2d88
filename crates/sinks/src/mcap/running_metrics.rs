//! The `/metrics` messages: safety and wave metrics so far, at every recorded step.
//!
//! TET, TIT, minimum TTC and gap, collisions and time outside the spacing bounds come from
//! stopgo-metrics' [`MetricSet`] (docs/model.md §6), fed the same samples as the state
//! messages. The wave measure is the running one of docs/format.md §5's fallback: each vehicle's
//! half peak-to-peak speed since t = 0, and the worst amplification is the largest follower's over
//! vehicle 0's (the leader on an open road, the first vehicle on a ring). It is not the DFT
//! amplitude of the summary: a running DFT over whole periods is undefined before the first
//! period ends, and this is a live gauge, not the final verdict.

use stopgo_metrics::{MetricSet, MetricSetConfig, MetricsError, SafetyConfig, Sample};

use super::proto_buf::ProtoBuf;
use super::schema::metrics_field as field;

pub(crate) struct RunningMetrics {
    metrics: MetricSet,
    ttc_threshold_s: f64,
}

impl RunningMetrics {
    pub(crate) fn new(config: SafetyConfig, n_vehicles: usize) -> Result<Self, MetricsError> {
        // Speed ranges since the first sample; no DFT (see the module's head).
        let set = MetricSetConfig::safety(config).with_speed_range_from(f64::NEG_INFINITY);
        Ok(Self {
            metrics: MetricSet::new(set, n_vehicles)?,
            ttc_threshold_s: config.ttc_threshold_s,
        })
    }

    /// One frame; `predecessor` as in [`Frame`](stopgo_sim::observer::Frame) (empty: vehicle
    /// `i` follows `i − 1`).
    pub(crate) fn observe(
        &mut self,
        t_s: f64,
        sample: &Sample<'_>,
        predecessor: &[Option<usize>],
    ) -> Result<(), MetricsError> {
        self.metrics.observe(t_s, sample, predecessor)
    }

    /// `(largest half range of any vehicle, worst follower amplification and its vehicle)`.
    pub(crate) fn waves(&self) -> (Option<f64>, Option<(f64, usize)>) {
        self.metrics.speed_ranges().map_or((None, None), |r| {
            (r.largest_half_range_mps(), r.worst_amplification())
        })
    }

    /// The `/metrics` message (`stopgo.Metrics`) at `t_s`.
    pub(crate) fn write(&self, buf: &mut ProtoBuf, t_s: f64) {
        let totals = self.metrics.totals();
        let (largest, worst) = self.waves();
        let nan = f64::NAN;
        buf.double(field::T, t_s);
        buf.double(field::TTC_THRESHOLD_S, self.ttc_threshold_s);
        buf.double(field::TET_S, totals.tet_s);
        buf.double(field::TIT_S2, totals.tit_s2);
        buf.opt_double(field::MIN_TTC_S, totals.min_ttc_s.unwrap_or(nan));
        buf.opt_double(field::MIN_GAP_M, totals.min_gap_m.unwrap_or(nan));
        buf.varint(field::COLLIDED, u64::from(totals.collided));
        buf.opt_double(field::MAX_SPEED_AMPLITUDE_MPS, largest.unwrap_or(nan));
        if let Some((amplification, vehicle)) = worst {
            buf.opt_double(field::WORST_AMPLIFICATION, amplification);
            buf.varint(field::WORST_AMPLIFICATION_VEHICLE, vehicle as u64);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mcap::schema::METRICS_SCHEMA;

    const NAN: f64 = f64::NAN;

    /// Leader speeds {20, 19, 21, 20} (half range 1), follower {20, 21, 17, 20} (half range 2):
    /// amplification 2. The follower closes only at t = 0.1 (21 against 19 m/s) on a 10 m gap:
    /// TTC 5 s ≤ TTC* = 6 s, so TET = 0.1 s and TIT = (6 − 5) · 0.1 = 0.1 s².
    #[test]
    fn hand_worked() {
        let config = SafetyConfig::new(6.0, 0.1).unwrap();
        let mut m = RunningMetrics::new(config, 2).unwrap();
        let rows = [
            ([20.0, 20.0], 30.0),
            ([19.0, 21.0], 10.0),
            ([21.0, 17.0], 40.0),
            ([20.0, 20.0], 40.0),
        ];
        for (k, (v, gap)) in rows.iter().enumerate() {
            let s = Sample {
                speed_mps: v,
                spacing_m: &[NAN, gap + 5.0],
                gap_m: &[NAN, *gap],
            };
            m.observe(0.1 * k as f64, &s, &[]).unwrap();
        }
        let (largest, worst) = m.waves();
        assert_eq!(largest, Some(2.0));
        assert_eq!(worst, Some((2.0, 1)));
        let mut buf = ProtoBuf::default();
        m.write(&mut buf, 0.3);
        let j = crate::mcap::schema::test_decode(METRICS_SCHEMA, &buf.bytes);
        assert_eq!(j["tet_s"], 0.1);
        assert_eq!(j["tit_s2"], 0.1);
        assert_eq!(j["min_ttc_s"], 5.0);
        assert_eq!(j["worst_amplification"], 2.0);
        assert_eq!(j["worst_amplification_vehicle"], 1);
        assert_eq!(j["collided"], false);
    }

    #[test]
    fn still_leader_has_no_amplification() {
        let mut m = RunningMetrics::new(SafetyConfig::new(3.0, 1.0).unwrap(), 2).unwrap();
        // The follower only falls back: it never closes in, so TTC stays undefined.
        for v in [[10.0, 10.0], [10.0, 9.0]] {
            let s = Sample {
                speed_mps: &v,
                spacing_m: &[NAN, 30.0],
                gap_m: &[NAN, 25.0],
            };
            m.observe(0.0, &s, &[]).unwrap();
        }
        assert_eq!(m.waves(), (Some(0.5), None));
        let mut buf = ProtoBuf::default();
        m.write(&mut buf, 1.0);
        let j = crate::mcap::schema::test_decode(METRICS_SCHEMA, &buf.bytes);
        assert!(j["worst_amplification"].is_null());
        assert!(j["min_ttc_s"].is_null());
    }
}
