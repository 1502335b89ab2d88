//! The time-domain amplification after the transient: how much of a disturbance is still
//! moving through the platoon once the start-up has passed.
//!
//! The window is the last third of the run, `[t_end − T/3, t_end]` for a run of duration T
//! ([`late_window_start_s`]). In it, every follower's speed range `max v − min v` is taken;
//! the late amplification is the largest half-range over the followers divided by the
//! disturbance's size (a sine's amplitude, a brake's speed dip, a step's jump, a cut-in's speed
//! difference). For a steady sine that is the amplitude ratio of the slowest-settling vehicle;
//! for a brake, a stop or a cut-in it is the wave still running after the transient relative
//! to the disturbance — near 0 when the platoon has settled, 1 or more when the wave lives on.
//! A run that ends before the window (a collision) has none.

use stopgo_sim::observer::{Cadence, Frame, FrameFields, Observer, ObserverError};

/// Where the window of a run of `duration_s` begins.
pub fn late_window_start_s(duration_s: f64) -> f64 {
    duration_s * (2.0 / 3.0)
}

/// The late amplification of speed samples: `(t, speeds of the followers)` in time order,
/// with the window starting at `window_start_s` and the disturbance of size `size_mps`. None
/// without a sample in the window.
pub fn late_amplification<'a>(
    samples: impl IntoIterator<Item = (f64, &'a [f64])>,
    window_start_s: f64,
    size_mps: f64,
) -> Option<f64> {
    let mut acc = LateAmplitude::new(window_start_s);
    for (t, v) in samples {
        acc.add(t, v);
    }
    acc.amplification(size_mps)
}

/// Speed ranges in the window, accumulated one time step at a time.
#[derive(Debug, Clone)]
pub struct LateAmplitude {
    window_start_s: f64,
    lo: Vec<f64>,
    hi: Vec<f64>,
    samples: usize,
}

impl LateAmplitude {
    pub fn new(window_start_s: f64) -> Self {
        LateAmplitude {
            window_start_s,
            lo: Vec::new(),
            hi: Vec::new(),
            samples: 0,
        }
    }

    /// The followers' speeds at `t_s` (a vehicle not on the lane yet is not finite: skipped).
    pub fn add(&mut self, t_s: f64, v_mps: &[f64]) {
        if t_s < self.window_start_s {
            return;
        }
        if self.lo.len() < v_mps.len() {
            self.lo.resize(v_mps.len(), f64::INFINITY);
            self.hi.resize(v_mps.len(), f64::NEG_INFINITY);
        }
        for (i, &v) in v_mps.iter().enumerate() {
            if v.is_finite() {
                self.lo[i] = self.lo[i].min(v);
                self.hi[i] = self.hi[i].max(v);
            }
        }
        self.samples += 1;
    }

    /// The largest half-range over the followers divided by `size_mps`.
    pub fn amplification(&self, size_mps: f64) -> Option<f64> {
        if self.samples == 0 || size_mps.is_nan() || size_mps <= 0.0 {
            return None;
        }
        let half = self
            .lo
            .iter()
            .zip(&self.hi)
            .filter(|(l, h)| l.is_finite() && h.is_finite())
            .map(|(l, h)| 0.5 * (h - l))
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))?;
        Some(half / size_mps)
    }
}

/// The observer that measures it during a run: every step, every vehicle but the first
/// (the leader on an open road).
pub struct LateAmplificationObserver {
    pub acc: LateAmplitude,
    /// The run reached the end of its duration.
    pub t_last_s: f64,
}

impl LateAmplificationObserver {
    pub fn new(window_start_s: f64) -> Self {
        LateAmplificationObserver {
            acc: LateAmplitude::new(window_start_s),
            t_last_s: f64::NEG_INFINITY,
        }
    }
}

impl Observer for LateAmplificationObserver {
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        self.t_last_s = frame.t_s;
        if let Some(followers) = frame.v_mps.get(1..) {
            self.acc.add(frame.t_s, followers);
        }
        Ok(())
    }
    fn cadence(&self) -> Cadence {
        Cadence::EveryStep
    }
    fn reads(&self) -> FrameFields {
        FrameFields {
            x: false,
            v: true,
            a: false,
            spacing: false,
            gap: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ring wave decaying as e^{−σt}: v = v* + A e^{−σt} sin(ωt). Over the last third of
    /// T the half-range is bounded by A e^{−σ·2T/3} and, for a window holding full periods,
    /// close to it (a decaying sine's peak in the window's first period): the measure sees
    /// the wave's late size, not its start.
    #[test]
    fn a_decaying_wave_is_measured_by_its_late_size() {
        let (a, sigma, w, t_end) = (2.0, 0.02, 0.5, 300.0);
        let dt = 0.01;
        let n = (t_end / dt) as usize;
        let samples: Vec<(f64, [f64; 1])> = (0..=n)
            .map(|k| {
                let t = k as f64 * dt;
                (t, [20.0 + a * (-sigma * t).exp() * (w * t).sin()])
            })
            .collect();
        let start = late_window_start_s(t_end);
        assert_eq!(start, 200.0);
        let amp = late_amplification(samples.iter().map(|(t, v)| (*t, &v[..])), start, a).unwrap();
        let bound = (-sigma * start).exp();
        assert!(amp <= bound * (1.0 + 1e-12), "{amp} > {bound}");
        // The first period of the window holds the largest extremes: within the decay over
        // one period of the bound.
        let period = 2.0 * std::f64::consts::PI / w;
        assert!(amp >= bound * (-sigma * period).exp(), "{amp} vs {bound}");
        // The whole run's half-range (the transient) is of the wave's start: far above.
        let whole = late_amplification(samples.iter().map(|(t, v)| (*t, &v[..])), 0.0, a).unwrap();
        assert!(whole > 0.8 && amp < 0.02, "{whole} {amp}");
    }

    #[test]
    fn a_steady_sine_gives_its_amplitude_ratio_and_an_empty_window_none() {
        let samples: Vec<(f64, [f64; 2])> = (0..=30000)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, [0.8 * (0.3 * t).sin(), 1.2 * (0.3 * t + 1.0).sin()])
            })
            .collect();
        let amp =
            late_amplification(samples.iter().map(|(t, v)| (*t, &v[..])), 200.0, 1.0).unwrap();
        assert!((amp - 1.2).abs() < 1e-4, "{amp}");
        assert_eq!(
            late_amplification(samples.iter().map(|(t, v)| (*t, &v[..])), 400.0, 1.0),
            None
        );
    }
}
