//! TTC, TET, TIT, DRAC, gaps, spacing bounds and collisions, accumulated sample by sample.

use rayon::prelude::*;
use stopgo_model::decimal::DecimalStep;

use crate::error::{check_len, MetricsError};
use crate::parallel::{PARALLEL_VEHICLES, VEHICLE_CHUNK};
use crate::safety_config::SafetyConfig;
use crate::safety_report::{Collision, SafetyReport, SafetyTotals, VehicleSafety};
use crate::sample::Sample;

/// Streaming safety metrics: O(vehicles) memory, O(vehicles) work per sample, no allocation
/// after [`new`](Self::new).
///
/// Each sample of a follower `i` gives `closing = v_i - v_{i-1}` and its gap, hence TTC
/// ([`time_to_collision_s`](crate::time_to_collision_s)) and DRAC
/// ([`drac_mps2`](crate::drac_mps2)). A sample is *exposed* when `0 <= TTC <= TTC*`; TET adds
/// Δt per exposed sample and TIT adds `(TTC* - TTC) Δt` (docs/model.md §6: sums over the recorded
/// samples, each weighing the sampling interval Δt). The time outside the spacing bounds adds
/// Δt per sample with `h < Δx⁻` or `h > Δx⁺`. A collision is a sample with gap ≤ 0 (TTC = 0,
/// so it is also exposed).
///
/// Counts are kept as integers and Σ(TTC* − TTC) as a plain sum; Δt multiplies them once, in
/// [`finish`](Self::finish).
#[derive(Debug, Clone)]
pub struct SafetyAccumulator {
    config: SafetyConfig,
    // Bounds as ±∞ when absent, so the violation test has no branch on the option.
    spacing_lo_m: f64,
    spacing_hi_m: f64,
    samples: u64,
    vehicles: Vec<VehicleState>,
    // Cold: touched only on a collision, so kept out of the per-vehicle cache line.
    first_collision_s: Vec<f64>,
}

// Exactly one cache line per vehicle.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct VehicleState {
    exposed_samples: u64,
    // Σ (TTC* − TTC) over exposed samples, in s (times Δt at the end).
    tit_sum_s: f64,
    violation_samples: u64,
    // Sentinels: +∞ / −∞ until the first defined value, NaN until the first collision.
    min_ttc_s: f64,
    min_gap_m: f64,
    min_spacing_m: f64,
    max_spacing_m: f64,
    drac_max_mps2: f64,
}

impl VehicleState {
    const EMPTY: Self = Self {
        exposed_samples: 0,
        tit_sum_s: 0.0,
        violation_samples: 0,
        min_ttc_s: f64::INFINITY,
        min_gap_m: f64::INFINITY,
        min_spacing_m: f64::INFINITY,
        max_spacing_m: f64::NEG_INFINITY,
        drac_max_mps2: f64::NEG_INFINITY,
    };

    // Divisions are the expensive part (two per sample: TTC and DRAC, ~10 cycles). Both
    // are needed only when the result can matter: TTC when it may be at or below
    // max(TTC*, the minimum so far), DRAC when it may exceed the maximum so far. A
    // multiplication screens for that first; its 1e-12 relative slack is far wider than the
    // rounding of either side, so the screen never drops a sample the division would have
    // counted, and the result is exactly that of `time_to_collision_s` and `drac_mps2`.
    // In ordinary traffic the screens fail almost always and predictably.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn update(
        &mut self,
        first_collision_s: &mut f64,
        t_s: f64,
        closing_mps: f64,
        spacing_m: f64,
        gap_m: f64,
        threshold_s: f64,
        lo_m: f64,
        hi_m: f64,
    ) {
        const SLACK: f64 = 1e-12;
        if gap_m <= 0.0 {
            // Collision: TTC = 0, exposed whatever TTC*.
            self.exposed_samples += 1;
            self.tit_sum_s += threshold_s;
            self.min_ttc_s = 0.0;
            if first_collision_s.is_nan() {
                *first_collision_s = t_s;
            }
        } else if closing_mps > 0.0 {
            let bound_s = threshold_s.max(self.min_ttc_s);
            if gap_m <= bound_s * closing_mps * (1.0 + SLACK) {
                let ttc = gap_m / closing_mps;
                if ttc <= threshold_s {
                    self.exposed_samples += 1;
                    self.tit_sum_s += threshold_s - ttc;
                }
                self.min_ttc_s = self.min_ttc_s.min(ttc);
            }
            let c2 = closing_mps * closing_mps;
            if c2 >= 2.0 * gap_m * self.drac_max_mps2 * (1.0 - SLACK) {
                self.drac_max_mps2 = self.drac_max_mps2.max(c2 / (2.0 * gap_m));
            }
        }
        self.min_gap_m = self.min_gap_m.min(gap_m);
        self.min_spacing_m = self.min_spacing_m.min(spacing_m);
        self.max_spacing_m = self.max_spacing_m.max(spacing_m);
        self.violation_samples += u64::from(spacing_m < lo_m || spacing_m > hi_m);
    }
}

fn finite_or_none(value: f64) -> Option<f64> {
    value.is_finite().then_some(value)
}

impl SafetyAccumulator {
    /// An accumulator for `n_vehicles` vehicles (vehicle 0 included).
    pub fn new(config: SafetyConfig, n_vehicles: usize) -> Result<Self, MetricsError> {
        config.validate()?;
        Ok(Self {
            config,
            spacing_lo_m: config.spacing_min_m.unwrap_or(f64::NEG_INFINITY),
            spacing_hi_m: config.spacing_max_m.unwrap_or(f64::INFINITY),
            samples: 0,
            vehicles: vec![VehicleState::EMPTY; n_vehicles],
            first_collision_s: vec![f64::NAN; n_vehicles],
        })
    }

    /// The settings.
    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }

    /// Samples observed so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Takes one recorded step at time `t_s`. Fails only when a slice of `sample` does not
    /// have one value per vehicle (nothing is recorded then).
    pub fn observe(&mut self, t_s: f64, sample: &Sample<'_>) -> Result<(), MetricsError> {
        let n = self.vehicles.len();
        check_len("speed", sample.speed_mps.len(), n)?;
        check_len("spacing", sample.spacing_m.len(), n)?;
        check_len("gap", sample.gap_m.len(), n)?;
        self.samples += 1;
        let Some(last) = n.checked_sub(1) else {
            return Ok(());
        };
        let (thr, lo, hi) = (
            self.config.ttc_threshold_s,
            self.spacing_lo_m,
            self.spacing_hi_m,
        );
        let v = sample.speed_mps;
        // Vehicle 0 follows the last vehicle on a ring; on an open road its gap is NaN and
        // nothing below counts it (NaN compares false, min/max ignore it).
        self.vehicles[0].update(
            &mut self.first_collision_s[0],
            t_s,
            v[0] - v[last],
            sample.spacing_m[0],
            sample.gap_m[0],
            thr,
            lo,
            hi,
        );
        // Followers 1..n, each on its own: in parallel chunks for a large platoon, with the
        // same result whatever the split.
        let followers = |states: &mut [VehicleState], collisions: &mut [f64], first: usize| {
            let end = first + states.len();
            // Zipped iterators: no bounds checks in the loop.
            let rows = states
                .iter_mut()
                .zip(collisions)
                .zip(v[first - 1..end].windows(2))
                .zip(&sample.spacing_m[first..end])
                .zip(&sample.gap_m[first..end]);
            for ((((state, collision), pair), &spacing_m), &gap_m) in rows {
                state.update(
                    collision,
                    t_s,
                    pair[1] - pair[0],
                    spacing_m,
                    gap_m,
                    thr,
                    lo,
                    hi,
                );
            }
        };
        let (states, collisions) = (&mut self.vehicles[1..], &mut self.first_collision_s[1..]);
        if n < PARALLEL_VEHICLES {
            followers(states, collisions, 1);
        } else {
            states
                .par_chunks_mut(VEHICLE_CHUNK)
                .zip(collisions.par_chunks_mut(VEHICLE_CHUNK))
                .enumerate()
                .for_each(|(k, (s, c))| followers(s, c, 1 + k * VEHICLE_CHUNK));
        }
        Ok(())
    }

    /// As [`observe`](Self::observe), for a lane whose order changes (cut-ins and cut-outs):
    /// vehicle `i` follows `predecessor[i]` (None: the leader, or not in the lane, whose NaN
    /// gap counts for nothing).
    pub fn observe_following(
        &mut self,
        t_s: f64,
        sample: &Sample<'_>,
        predecessor: &[Option<usize>],
    ) -> Result<(), MetricsError> {
        let n = self.vehicles.len();
        check_len("speed", sample.speed_mps.len(), n)?;
        check_len("spacing", sample.spacing_m.len(), n)?;
        check_len("gap", sample.gap_m.len(), n)?;
        check_len("predecessor", predecessor.len(), n)?;
        self.samples += 1;
        let (thr, lo, hi) = (
            self.config.ttc_threshold_s,
            self.spacing_lo_m,
            self.spacing_hi_m,
        );
        let v = sample.speed_mps;
        for (i, p) in predecessor.iter().enumerate() {
            let Some(&ahead) = p.as_ref().filter(|&&p| p < n) else {
                continue;
            };
            self.vehicles[i].update(
                &mut self.first_collision_s[i],
                t_s,
                v[i] - v[ahead],
                sample.spacing_m[i],
                sample.gap_m[i],
                thr,
                lo,
                hi,
            );
        }
        Ok(())
    }

    /// Platoon totals so far: O(vehicles), no allocation.
    pub fn totals(&self) -> SafetyTotals {
        let dt = self.config.sample_interval_s;
        let step = DecimalStep::new(dt);
        let mut totals = SafetyTotals {
            tet_s: 0.0,
            tit_s2: 0.0,
            min_ttc_s: None,
            min_gap_m: None,
            collided: false,
        };
        let (mut min_ttc, mut min_gap) = (f64::INFINITY, f64::INFINITY);
        // Counts of samples, then one product: a sum of k·Δt terms carries float noise
        // (stopgo_model::decimal).
        let mut exposed_samples = 0u64;
        for s in &self.vehicles {
            exposed_samples += s.exposed_samples;
            totals.tit_s2 += s.tit_sum_s * dt;
            min_ttc = min_ttc.min(s.min_ttc_s);
            min_gap = min_gap.min(s.min_gap_m);
        }
        totals.tet_s = step.times(exposed_samples);
        totals.collided = self.first_collision_s.iter().any(|t| !t.is_nan());
        totals.min_ttc_s = finite_or_none(min_ttc);
        totals.min_gap_m = finite_or_none(min_gap);
        totals
    }

    /// The report so far, without consuming the accumulator.
    pub fn report(&self) -> SafetyReport {
        let dt = self.config.sample_interval_s;
        let step = DecimalStep::new(dt);
        let thr = self.config.ttc_threshold_s;
        let vehicles: Vec<VehicleSafety> = self
            .vehicles
            .iter()
            .zip(&self.first_collision_s)
            .enumerate()
            .map(|(vehicle, (s, &collision_s))| VehicleSafety {
                vehicle,
                tet_s: step.times(s.exposed_samples),
                tit_s2: s.tit_sum_s * dt,
                min_ttc_s: finite_or_none(s.min_ttc_s),
                min_gap_m: finite_or_none(s.min_gap_m),
                min_spacing_m: finite_or_none(s.min_spacing_m),
                max_spacing_m: finite_or_none(s.max_spacing_m),
                drac_max_mps2: finite_or_none(s.drac_max_mps2),
                spacing_violations_s: step.times(s.violation_samples),
                first_collision_s: (!collision_s.is_nan()).then_some(collision_s),
            })
            .collect();
        let first_collision = vehicles
            .iter()
            .filter_map(|v| v.first_collision_s.map(|t_s| (v.vehicle, t_s)))
            // min_by keeps the first of equal times, i.e. the lowest index.
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(vehicle, t_s)| Collision { vehicle, t_s });
        let fold_min =
            |f: fn(&VehicleSafety) -> Option<f64>| vehicles.iter().filter_map(f).reduce(f64::min);
        SafetyReport {
            ttc_threshold_s: thr,
            sample_interval_s: dt,
            samples: self.samples,
            spacing_min_m: self.config.spacing_min_m,
            spacing_max_m: self.config.spacing_max_m,
            // Counted in samples, then multiplied (see `totals`).
            tet_s: step.times(self.vehicles.iter().map(|s| s.exposed_samples).sum()),
            tit_s2: vehicles.iter().map(|v| v.tit_s2).sum(),
            min_ttc_s: fold_min(|v| v.min_ttc_s),
            min_gap_m: fold_min(|v| v.min_gap_m),
            drac_max_mps2: vehicles
                .iter()
                .filter_map(|v| v.drac_max_mps2)
                .reduce(f64::max),
            spacing_violations_s: step
                .times(self.vehicles.iter().map(|s| s.violation_samples).sum()),
            collided: first_collision.is_some(),
            first_collision,
            vehicles,
        }
    }

    /// The final report.
    pub fn finish(self) -> SafetyReport {
        self.report()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAN: f64 = f64::NAN;

    /// t, speeds, spacings, gaps.
    type Step = (f64, [f64; 2], [f64; 2], [f64; 2]);

    fn run(config: SafetyConfig, steps: &[Step]) -> SafetyReport {
        let mut acc = SafetyAccumulator::new(config, 2).unwrap();
        for (t, v, h, g) in steps {
            let sample = Sample {
                speed_mps: v,
                spacing_m: h,
                gap_m: g,
            };
            acc.observe(*t, &sample).unwrap();
        }
        acc.finish()
    }

    /// 153 exposed samples of Δt = 0.05 s are 7.65 s, the decimal: not the f64 sum of 153
    /// times 0.05 (7.649999999999981), nor 153.0 × 0.05 rounded anew at each step. A
    /// follower 20 m behind, closing at 10 m/s (TTC 2 s < TTC* = 3 s) for 153 samples and
    /// outside the bounds for all of them.
    #[test]
    fn tet_of_153_steps_of_005_is_765() {
        let config = SafetyConfig::new(3.0, 0.05)
            .unwrap()
            .with_spacing_bounds(Some(30.0), None)
            .unwrap();
        let steps: Vec<Step> = (0..153)
            .map(|k| (k as f64 * 0.05, [10.0, 20.0], [NAN, 25.0], [NAN, 20.0]))
            .collect();
        let r = run(config, &steps);
        assert_eq!(r.vehicles[1].tet_s.to_string(), "7.65");
        assert_eq!(r.tet_s.to_string(), "7.65");
        assert_eq!(r.spacing_violations_s.to_string(), "7.65");
        let mut acc = SafetyAccumulator::new(config, 2).unwrap();
        for (t, v, h, g) in &steps {
            let sample = Sample {
                speed_mps: v,
                spacing_m: h,
                gap_m: g,
            };
            acc.observe(*t, &sample).unwrap();
        }
        assert_eq!(acc.totals().tet_s.to_string(), "7.65");
        // Three samples: 0.15, where 3.0 × 0.05 is 0.15000000000000002.
        let r = run(config, &steps[..3]);
        assert_eq!(r.tet_s.to_string(), "0.15");
    }

    /// Two vehicles, Δt = 0.5 s, TTC* = 3 s, bounds 7 ≤ h ≤ 14 m, length 5 m (h = gap + 5).
    ///
    /// | t   | v0 | v1 | gap | closing | TTC | exposed | TTC*−TTC | DRAC = c²/2g | h  | outside |
    /// |-----|----|----|-----|---------|-----|---------|----------|--------------|----|---------|
    /// | 0.0 | 10 | 12 | 10  | 2       | 5   | no      |          | 4/20 = 0.2   | 15 | yes     |
    /// | 0.5 | 10 | 14 | 8   | 4       | 2   | yes     | 1        | 16/16 = 1    | 13 | no      |
    /// | 1.0 | 10 | 10 | 6   | 0       | —   | no      |          | —            | 11 | no      |
    /// | 1.5 | 10 | 16 | 3   | 6       | 0.5 | yes     | 2.5      | 36/6 = 6     | 8  | no      |
    /// | 2.0 | 10 | 8  | −1  | −2      | 0   | yes     | 3        | —            | 4  | yes     |
    ///
    /// TET = 3 × 0.5 = 1.5 s; TIT = (1 + 2.5 + 3) × 0.5 = 3.25 s²; min TTC 0 (the collision);
    /// min gap −1 m; DRAC max 6 m/s²; 2 samples outside: 1.0 s; first collision at 2.0 s.
    #[test]
    fn hand_worked_two_vehicles() {
        let config = SafetyConfig::new(3.0, 0.5)
            .unwrap()
            .with_spacing_bounds(Some(7.0), Some(14.0))
            .unwrap();
        let steps = [
            (0.0, [10.0, 12.0], [NAN, 15.0], [NAN, 10.0]),
            (0.5, [10.0, 14.0], [NAN, 13.0], [NAN, 8.0]),
            (1.0, [10.0, 10.0], [NAN, 11.0], [NAN, 6.0]),
            (1.5, [10.0, 16.0], [NAN, 8.0], [NAN, 3.0]),
            (2.0, [10.0, 8.0], [NAN, 4.0], [NAN, -1.0]),
        ];
        let r = run(config, &steps);
        let f = &r.vehicles[1];
        assert_eq!(f.tet_s, 1.5);
        assert_eq!(f.tit_s2, 3.25);
        assert_eq!(f.min_ttc_s, Some(0.0));
        assert_eq!(f.min_gap_m, Some(-1.0));
        assert_eq!(f.min_spacing_m, Some(4.0));
        assert_eq!(f.max_spacing_m, Some(15.0));
        assert_eq!(f.drac_max_mps2, Some(6.0));
        assert_eq!(f.spacing_violations_s, 1.0);
        assert_eq!(f.first_collision_s, Some(2.0));
        // The leader of an open road has nothing to measure.
        let l = &r.vehicles[0];
        assert_eq!((l.tet_s, l.tit_s2, l.spacing_violations_s), (0.0, 0.0, 0.0));
        assert_eq!(
            (l.min_ttc_s, l.min_gap_m, l.drac_max_mps2),
            (None, None, None)
        );
        assert_eq!((l.min_spacing_m, l.first_collision_s), (None, None));
        // Platoon totals are the follower's.
        assert_eq!((r.tet_s, r.tit_s2, r.min_ttc_s), (1.5, 3.25, Some(0.0)));
        assert_eq!((r.min_gap_m, r.drac_max_mps2), (Some(-1.0), Some(6.0)));
        assert_eq!(r.spacing_violations_s, 1.0);
        assert!(r.collided);
        assert_eq!(
            r.first_collision,
            Some(Collision {
                vehicle: 1,
                t_s: 2.0
            })
        );
        assert_eq!(r.samples, 5);
        let totals = {
            let mut acc = SafetyAccumulator::new(config, 2).unwrap();
            for (t, v, h, g) in &steps {
                let s = Sample {
                    speed_mps: v,
                    spacing_m: h,
                    gap_m: g,
                };
                acc.observe(*t, &s).unwrap();
            }
            acc.totals()
        };
        assert_eq!(totals.tet_s, 1.5);
        assert_eq!(totals.tit_s2, 3.25);
        assert!(totals.collided);
    }

    /// A follower that never closes: TTC is undefined throughout, so min TTC is `None`
    /// (JSON null), TET = TIT = 0, and DRAC is `None`.
    #[test]
    fn never_closing_gives_no_ttc() {
        let config = SafetyConfig::new(3.0, 0.1).unwrap();
        let r = run(
            config,
            &[
                (0.0, [20.0, 20.0], [NAN, 30.0], [NAN, 25.0]),
                (0.1, [20.0, 19.0], [NAN, 30.1], [NAN, 25.1]),
            ],
        );
        assert_eq!(r.min_ttc_s, None);
        assert_eq!(r.drac_max_mps2, None);
        assert_eq!((r.tet_s, r.tit_s2), (0.0, 0.0));
        assert_eq!(r.min_gap_m, Some(25.0));
        assert!(!r.collided);
        let json = serde_json::to_value(&r).unwrap();
        assert!(json["min_ttc_s"].is_null());
        assert!(json["vehicles"][0]["min_gap_m"].is_null());
    }

    /// On a ring vehicle 0 follows the last one: closing speed v0 − v_last.
    /// v = [12, 10], vehicle 0's gap 8 m: TTC = 8 / 2 = 4 s > 3 s, DRAC = 4 / 16 = 0.25 m/s².
    /// Vehicle 1: gap 20 m, closing 10 − 12 = −2: undefined.
    #[test]
    fn ring_wraps_vehicle_zero() {
        let config = SafetyConfig::new(5.0, 1.0).unwrap();
        let r = run(config, &[(0.0, [12.0, 10.0], [13.0, 25.0], [8.0, 20.0])]);
        assert_eq!(r.vehicles[0].min_ttc_s, Some(4.0));
        assert_eq!(r.vehicles[0].drac_max_mps2, Some(0.25));
        // TTC* = 5: exposed, TIT = (5 − 4) × 1 s.
        assert_eq!(r.vehicles[0].tet_s, 1.0);
        assert_eq!(r.vehicles[0].tit_s2, 1.0);
        assert_eq!(r.vehicles[1].min_ttc_s, None);
    }

    #[test]
    fn only_one_bound() {
        // Δx⁻ = 10 only: spacings 9 (below), 50 (fine: no upper bound).
        let config = SafetyConfig::new(3.0, 0.25)
            .unwrap()
            .with_spacing_bounds(Some(10.0), None)
            .unwrap();
        let r = run(
            config,
            &[
                (0.0, [1.0, 1.0], [NAN, 9.0], [NAN, 4.0]),
                (0.25, [1.0, 1.0], [NAN, 50.0], [NAN, 45.0]),
            ],
        );
        assert_eq!(r.spacing_violations_s, 0.25);
    }

    #[test]
    fn bad_config_and_bad_samples_are_errors() {
        assert!(SafetyConfig::new(-1.0, 0.1).is_err());
        assert!(SafetyConfig::new(3.0, 0.0).is_err());
        assert!(SafetyConfig::new(f64::NAN, 0.1).is_err());
        assert!(SafetyConfig::new(3.0, 0.1)
            .unwrap()
            .with_spacing_bounds(Some(10.0), Some(5.0))
            .is_err());
        let mut acc = SafetyAccumulator::new(SafetyConfig::new(3.0, 0.1).unwrap(), 3).unwrap();
        let short = Sample {
            speed_mps: &[1.0, 2.0],
            spacing_m: &[NAN, 1.0, 1.0],
            gap_m: &[NAN, 1.0, 1.0],
        };
        assert_eq!(
            acc.observe(0.0, &short),
            Err(MetricsError::LengthMismatch {
                field: "speed",
                got: 2,
                expected: 3
            })
        );
        assert_eq!(acc.samples(), 0);
        // No vehicles at all is not an error: nothing to measure.
        let mut empty = SafetyAccumulator::new(SafetyConfig::new(3.0, 0.1).unwrap(), 0).unwrap();
        let none = Sample {
            speed_mps: &[],
            spacing_m: &[],
            gap_m: &[],
        };
        empty.observe(0.0, &none).unwrap();
        assert_eq!(empty.finish().min_ttc_s, None);
    }

    /// A platoon above `PARALLEL_VEHICLES` is observed in parallel chunks: every vehicle
    /// must come out as it would alone behind its predecessor (a 2-vehicle accumulator fed the
    /// same pair), whatever the chunk it fell in; on a ring vehicle 0 follows the last one.
    #[test]
    fn a_large_platoon_observed_in_parallel_is_each_pair_observed_alone() {
        let n = PARALLEL_VEHICLES + 3 * VEHICLE_CHUNK + 17;
        let config = SafetyConfig::new(3.0, 0.1)
            .unwrap()
            .with_spacing_bounds(Some(7.0), Some(30.0))
            .unwrap();
        // Speeds, spacings and gaps that vary by vehicle and sample: closing and opening
        // pairs, gaps from −1 m (a collision) to 40 m, every branch of the update.
        let value = |k: usize, i: usize, scale: f64| {
            let x = ((i as f64) * 0.754_877 + (k as f64) * 0.569_84).sin();
            scale * x
        };
        let samples: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..4)
            .map(|k| {
                let v: Vec<f64> = (0..n).map(|i| 20.0 + value(k, i, 3.0)).collect();
                let g: Vec<f64> = (0..n).map(|i| 19.5 + value(k, i + 7, 20.5)).collect();
                let h: Vec<f64> = g.iter().map(|g| g + 5.0).collect();
                (v, h, g)
            })
            .collect();
        let mut big = SafetyAccumulator::new(config, n).unwrap();
        for (k, (v, h, g)) in samples.iter().enumerate() {
            let sample = Sample {
                speed_mps: v,
                spacing_m: h,
                gap_m: g,
            };
            big.observe(k as f64 * 0.1, &sample).unwrap();
        }
        let big = big.finish();
        assert!(big.collided && big.tet_s > 0.0 && big.spacing_violations_s > 0.0);
        for i in (0..n)
            .step_by(97)
            .chain([1, VEHICLE_CHUNK, VEHICLE_CHUNK + 1, n - 1])
        {
            let pred = stopgo_model::ring_predecessor(i, n);
            let mut pair = SafetyAccumulator::new(config, 2).unwrap();
            for (k, (v, h, g)) in samples.iter().enumerate() {
                let sample = Sample {
                    speed_mps: &[v[pred], v[i]],
                    spacing_m: &[NAN, h[i]],
                    gap_m: &[NAN, g[i]],
                };
                pair.observe(k as f64 * 0.1, &sample).unwrap();
            }
            let alone = VehicleSafety {
                vehicle: i,
                ..pair.finish().vehicles[1].clone()
            };
            assert_eq!(big.vehicles[i], alone, "vehicle {i}");
        }
    }
}
