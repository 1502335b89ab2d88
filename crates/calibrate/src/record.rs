//! One follower's measured record: its leader's motion (the input) and its own spacing and
//! speed (what the fit must reproduce), on a uniform time grid.

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::error::CalibrateError;

/// The fewest samples a record may have: below, a delay of a second or two and a handful of
/// parameters leave nothing to fit.
pub const MIN_SAMPLES: usize = 50;

/// Relative tolerance on each sampling interval (printed times are rounded).
const SAMPLING_TOLERANCE: f64 = 1e-4;

/// A follower and its leader, sampled every `dt_s` from `t0_s`.
///
/// Positions are of the front bumper in one frame (any origin); `spacing = x_leader −
/// x_follower` is front to front and `gap = spacing − leader_length_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerRecord {
    /// Where it came from (a file name), for messages.
    pub source: String,
    /// The follower's name.
    pub vehicle: String,
    /// Its leader's name.
    pub leader: String,
    /// Time of the first sample, s.
    pub t0_s: f64,
    /// Sampling interval, s.
    pub dt_s: f64,
    /// The leader's position, m.
    pub leader_x_m: Vec<f64>,
    /// The leader's speed, m/s.
    pub leader_v_mps: Vec<f64>,
    /// The leader's length, m (0 when the file gives net gaps in a frame without lengths).
    pub leader_length_m: f64,
    /// The measured spacing, front to front, m.
    pub spacing_m: Vec<f64>,
    /// The follower's measured speed, m/s.
    pub speed_mps: Vec<f64>,
}

impl FollowerRecord {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.spacing_m.len()
    }

    /// Whether it has no sample.
    pub fn is_empty(&self) -> bool {
        self.spacing_m.is_empty()
    }

    /// Duration covered, s.
    pub fn duration_s(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.dt_s
    }

    /// The samples `range` as a record of their own (a stretch for in- or out-of-sample).
    pub fn slice(&self, range: std::ops::Range<usize>) -> FollowerRecord {
        FollowerRecord {
            source: self.source.clone(),
            vehicle: self.vehicle.clone(),
            leader: self.leader.clone(),
            t0_s: self.t0_s + range.start as f64 * self.dt_s,
            dt_s: self.dt_s,
            leader_x_m: self.leader_x_m[range.clone()].to_vec(),
            leader_v_mps: self.leader_v_mps[range.clone()].to_vec(),
            leader_length_m: self.leader_length_m,
            spacing_m: self.spacing_m[range.clone()].to_vec(),
            speed_mps: self.speed_mps[range].to_vec(),
        }
    }

    /// The first and the second half.
    pub fn halves(&self) -> (FollowerRecord, FollowerRecord) {
        let mid = self.len() / 2;
        (self.slice(0..mid), self.slice(mid..self.len()))
    }

    /// Checks what a fit needs: as many samples in every series, at least [`MIN_SAMPLES`],
    /// every value finite, every gap > 0, a positive interval.
    pub fn check(&self) -> Result<(), CalibrateError> {
        let bad = |message: String| CalibrateError::BadRecord {
            file: self.source.clone(),
            vehicle: self.vehicle.clone(),
            message,
        };
        let n = self.len();
        if [
            self.leader_x_m.len(),
            self.leader_v_mps.len(),
            self.speed_mps.len(),
        ]
        .iter()
        .any(|&m| m != n)
        {
            return Err(bad("its series differ in length".into()));
        }
        if n < MIN_SAMPLES {
            return Err(bad(format!(
                "{n} samples: too short to fit (at least {MIN_SAMPLES} are needed)"
            )));
        }
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Err(bad(format!("sampling interval {} s is not > 0", self.dt_s)));
        }
        if !self.leader_length_m.is_finite() || self.leader_length_m < 0.0 {
            return Err(bad(format!(
                "leader length {} m is not ≥ 0",
                self.leader_length_m
            )));
        }
        for k in 0..n {
            let t = self.t0_s + k as f64 * self.dt_s;
            let values = [
                self.leader_x_m[k],
                self.leader_v_mps[k],
                self.spacing_m[k],
                self.speed_mps[k],
            ];
            if values.iter().any(|v| !v.is_finite()) {
                return Err(bad(format!("a value is not finite at t = {t} s")));
            }
            let gap = self.spacing_m[k] - self.leader_length_m;
            if gap <= 0.0 {
                return Err(bad(format!("gap {gap} m ≤ 0 at t = {t} s")));
            }
        }
        Ok(())
    }
}

/// The uniform interval of `times`, or the line (index into `lines`) where a step breaks it:
/// time running backwards, standing still or jumping.
pub(crate) fn uniform_interval(
    file: &str,
    times: &[f64],
    lines: &[u64],
) -> Result<f64, CalibrateError> {
    if times.len() < 2 {
        return Err(CalibrateError::file(
            file,
            0,
            format!(
                "{} time steps: too short to fit (at least {MIN_SAMPLES} are needed)",
                times.len()
            ),
        ));
    }
    let dt = times[1] - times[0];
    for k in 1..times.len() {
        let step = times[k] - times[k - 1];
        let line = lines.get(k).copied().unwrap_or(0);
        if step.is_nan() || step <= 0.0 {
            return Err(CalibrateError::file(
                file,
                line,
                format!(
                    "time {} s does not come after {} s (time must increase)",
                    times[k],
                    times[k - 1]
                ),
            ));
        }
        if (step - dt).abs() > SAMPLING_TOLERANCE * dt {
            return Err(CalibrateError::file(
                file,
                line,
                format!(
                    "sampling interval {step} s differs from the first one, {dt} s (resample to a uniform grid first)"
                ),
            ));
        }
    }
    Ok(dt)
}
