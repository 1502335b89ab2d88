//! Speed amplitude of each vehicle, accumulated sample by sample.

use crate::amplitude_config::{AmplitudeConfig, AmplitudeMethod};
use crate::amplitude_report::{AmplitudeKind, AmplitudeReport, VehicleAmplitude};
use crate::error::{check_len, MetricsError};
use crate::parallel::for_vehicle_chunks;
use crate::phasor::Phasor;
use crate::speed_range::SpeedRange;
use crate::string_stability::StringStability;

/// Streaming wave amplitudes: O(vehicles) memory, a few flops per vehicle per sample, no
/// allocation and no trigonometric call per vehicle after [`new`](Self::new).
///
/// **DFT (sine forcing).** Over the samples in the [`DftWindow`](crate::DftWindow) the
/// accumulator fits `v_i(t) ≈ c_i + a_i cos ωt + b_i sin ωt` by least squares and reports
/// `A_i = hypot(a_i, b_i)` and `φ_i = atan2(a_i, b_i)` (`v_i − c_i ≈ A_i sin(ωt + φ_i)`).
/// When the window is whole periods with an integer number of samples per period (the
/// reference data, and any run whose `2π/(ωΔt)` is an integer), the cosine and sine columns
/// are orthogonal to each other and to the constant, with squared norm `M/2`, and the fit
/// *is* the exact DFT bin `a = (2/M) Σ u cos ωt`, `b = (2/M) Σ u sin ωt`. When the window is
/// not whole periods (samples per period not an integer, e.g. Δt = 0.05 s and ω = 0.2 rad/s,
/// 628.3 samples per period), the plain DFT bin would leak the mean speed (≈ 20 m/s against
/// amplitudes of 0.01 m/s) and the negative-frequency image into the result, an error of up
/// to about `1/(2π·periods)` of the amplitude plus `2 v̄/M`; the least-squares fit stays exact
/// for a sinusoid plus a constant whatever the window, and costs the same: three running
/// sums per vehicle (`Σu`, `Σu cos`, `Σu sin`) and six shared ones (the Gram matrix).
/// `u = v − v(first sample in the window)` keeps the sums small; the fitted constant absorbs
/// the shift. `cos ωt, sin ωt` come from a rotating phasor, re-anchored to an exact `sin_cos`
/// every 1024 samples. The amplitude is `None` when fewer than three samples, or less than one
/// period minus one sample, fell in the window (a run that stopped early).
///
/// **Peak to peak (any other disturbance).** Half of `max v − min v` over the samples at
/// `t ≥ start_s − Δt/2`.
///
/// Amplification is each amplitude over the reference vehicle's (vehicle 0 unless
/// configured); the verdict is [`StringStability`].
#[derive(Debug, Clone)]
pub struct AmplitudeAccumulator {
    config: AmplitudeConfig,
    n_vehicles: usize,
    // Half-open acceptance interval in time, shifted by Δt/2 (see DftWindow).
    lo_s: f64,
    hi_s: f64,
    samples: u64,
    first_sample_s: f64,
    last_sample_s: f64,
    state: State,
}

#[derive(Debug, Clone)]
enum State {
    Dft {
        phasor: Phasor,
        gram: Gram,
        sums: Vec<DftSums>,
    },
    PeakToPeak {
        ranges: Vec<SpeedRange>,
    },
}

/// Σ over the window of the products of `[1, cos ωt, sin ωt]` (Σ1 is the sample count).
#[derive(Debug, Clone, Copy, Default)]
struct Gram {
    c: f64,
    s: f64,
    cc: f64,
    ss: f64,
    cs: f64,
}

#[derive(Debug, Clone, Copy)]
struct DftSums {
    reference_mps: f64,
    u: f64,
    uc: f64,
    us: f64,
}

impl AmplitudeAccumulator {
    /// An accumulator for `n_vehicles` vehicles.
    pub fn new(config: AmplitudeConfig, n_vehicles: usize) -> Result<Self, MetricsError> {
        config.validate(n_vehicles)?;
        let half_dt = 0.5 * config.sample_interval_s;
        let (lo_s, hi_s, state) = match config.method {
            AmplitudeMethod::Dft(w) => (
                w.start_s - half_dt,
                w.end_s - half_dt,
                State::Dft {
                    phasor: Phasor::new(w.omega_rad_s, config.sample_interval_s),
                    gram: Gram::default(),
                    sums: vec![
                        DftSums {
                            reference_mps: 0.0,
                            u: 0.0,
                            uc: 0.0,
                            us: 0.0,
                        };
                        n_vehicles
                    ],
                },
            ),
            AmplitudeMethod::PeakToPeak { start_s } => (
                start_s - half_dt,
                f64::INFINITY,
                State::PeakToPeak {
                    ranges: vec![SpeedRange::EMPTY; n_vehicles],
                },
            ),
        };
        Ok(Self {
            config,
            n_vehicles,
            lo_s,
            hi_s,
            samples: 0,
            first_sample_s: f64::NAN,
            last_sample_s: f64::NAN,
            state,
        })
    }

    /// The settings.
    pub fn config(&self) -> &AmplitudeConfig {
        &self.config
    }

    /// Takes the speeds (one per vehicle) of the recorded step at `t_s`; samples outside the
    /// window are ignored. Fails only on a slice of the wrong length.
    pub fn observe(&mut self, t_s: f64, speed_mps: &[f64]) -> Result<(), MetricsError> {
        check_len("speed", speed_mps.len(), self.n_vehicles)?;
        if !(t_s >= self.lo_s && t_s < self.hi_s) {
            return Ok(());
        }
        let first = self.samples == 0;
        if first {
            self.first_sample_s = t_s;
        }
        self.samples += 1;
        self.last_sample_s = t_s;
        match &mut self.state {
            State::Dft { phasor, gram, sums } => {
                let (c, s) = phasor.next(t_s);
                gram.c += c;
                gram.s += s;
                gram.cc += c * c;
                gram.ss += s * s;
                gram.cs += c * s;
                for_vehicle_chunks(sums, speed_mps, |sums, speed_mps| {
                    for (acc, &v) in sums.iter_mut().zip(speed_mps) {
                        if first {
                            acc.reference_mps = v;
                        }
                        let u = v - acc.reference_mps;
                        acc.u += u;
                        acc.uc += u * c;
                        acc.us += u * s;
                    }
                });
            }
            State::PeakToPeak { ranges } => SpeedRange::observe_all(ranges, speed_mps),
        }
        Ok(())
    }

    /// Samples that fell in the window so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The report so far, without consuming the accumulator.
    pub fn report(&self) -> AmplitudeReport {
        let dt = self.config.sample_interval_s;
        let m = self.samples as f64;
        let (method, omega_rad_s, window_start_s, window_end_s) = match self.config.method {
            AmplitudeMethod::Dft(w) => (
                AmplitudeKind::Dft,
                Some(w.omega_rad_s),
                w.start_s,
                Some(w.end_s),
            ),
            AmplitudeMethod::PeakToPeak { start_s } => {
                (AmplitudeKind::PeakToPeak, None, start_s, None)
            }
        };
        let fits: Vec<(Option<f64>, Option<f64>)> = match &self.state {
            State::Dft { gram, sums, .. } => {
                // At least one period minus a sample, and enough samples to fit 3 unknowns.
                let period_s = omega_rad_s.map_or(f64::INFINITY, |w| std::f64::consts::TAU / w);
                let enough = self.samples >= 3 && m * dt >= period_s - dt * (1.0 + 1e-9);
                sums.iter()
                    .map(|s| match fit_sinusoid(gram, m, s) {
                        Some((amp, phase)) if enough => (Some(amp), Some(phase)),
                        _ => (None, None),
                    })
                    .collect()
            }
            State::PeakToPeak { ranges } => ranges
                .iter()
                .map(|r| {
                    let amp = r.half_mps();
                    ((self.samples > 0 && amp.is_finite()).then_some(amp), None)
                })
                .collect(),
        };
        let reference = fits.get(self.config.reference_vehicle).and_then(|f| f.0);
        let vehicles: Vec<VehicleAmplitude> = fits
            .iter()
            .enumerate()
            .map(|(vehicle, &(amp, phase))| VehicleAmplitude {
                vehicle,
                speed_amplitude_mps: amp,
                phase_rad: phase,
                amplification: match (amp, reference) {
                    (Some(a), Some(r)) if r > 0.0 => Some(a / r),
                    _ => None,
                },
            })
            .collect();
        let amplification: Vec<Option<f64>> = vehicles.iter().map(|v| v.amplification).collect();
        AmplitudeReport {
            method,
            omega_rad_s,
            window_start_s,
            window_end_s,
            samples: self.samples,
            first_sample_s: (self.samples > 0).then_some(self.first_sample_s),
            last_sample_s: (self.samples > 0).then_some(self.last_sample_s),
            reference_vehicle: self.config.reference_vehicle,
            string_stability: StringStability::from_amplifications(
                &amplification,
                self.config.reference_vehicle,
                self.config.stability_tolerance,
            ),
            vehicles,
        }
    }

    /// The final report.
    pub fn finish(self) -> AmplitudeReport {
        self.report()
    }
}

/// Least squares for `u ≈ c + a cos + b sin` from the sums: eliminate `c` (the Schur
/// complement of the constant), then solve the 2×2 system. Returns `(hypot(a, b), atan2(a, b))`.
fn fit_sinusoid(g: &Gram, m: f64, s: &DftSums) -> Option<(f64, f64)> {
    if m < 3.0 {
        return None;
    }
    let ccc = g.cc - g.c * g.c / m;
    let css = g.ss - g.s * g.s / m;
    let ccs = g.cs - g.c * g.s / m;
    let ruc = s.uc - g.c * s.u / m;
    let rus = s.us - g.s * s.u / m;
    let det = ccc * css - ccs * ccs;
    // A full period gives det ≈ M²/4; anything near 0 is a window far too short to tell
    // cosine from sine from constant.
    if det.is_nan() || det <= 1e-9 * m * m {
        return None;
    }
    let a = (ruc * css - rus * ccs) / det;
    let b = (rus * ccc - ruc * ccs) / det;
    let amp = a.hypot(b);
    amp.is_finite().then(|| (amp, a.atan2(b)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dft_window::DftWindow;
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    /// ω = π/2 rad/s, Δt = 1 s: 4 samples per period, 2 periods `[0, 8)`.
    /// Leader v = 20 + 0.5 sin ωt + 0.2 cos ωt: samples t = 0..7 are
    /// 20.2, 20.5, 19.8, 19.5, 20.2, 20.5, 19.8, 19.5.
    /// a = (2/8) Σ u cos = (2/8)(0.2 + 0.2 + 0.2 + 0.2) = 0.2 (cos = 1, 0, −1, 0, …),
    /// b = (2/8) Σ u sin = 0.5, A = hypot(0.2, 0.5) = 0.538516…, φ = atan2(0.2, 0.5) = 0.380506….
    /// Follower v = 20 − 0.3 cos ωt: A = 0.3, φ = atan2(−0.3, 0) = −π/2; amplification
    /// 0.3 / 0.538516 = 0.557086….
    #[test]
    fn hand_worked_dft() {
        let w = DftWindow::new(FRAC_PI_2, 0.0, 8.0).unwrap();
        let mut acc = AmplitudeAccumulator::new(AmplitudeConfig::dft(w, 1.0), 2).unwrap();
        let leader = [20.2, 20.5, 19.8, 19.5, 20.2, 20.5, 19.8, 19.5, 99.0];
        let follower = [19.7, 20.0, 20.3, 20.0, 19.7, 20.0, 20.3, 20.0, -99.0];
        for k in 0..9 {
            // t = 8 is outside [0, 8): the 99s must not count.
            acc.observe(k as f64, &[leader[k], follower[k]]).unwrap();
        }
        let r = acc.finish();
        assert_eq!(r.samples, 8);
        let (l, f) = (r.vehicles[0], r.vehicles[1]);
        let tol = 1e-14;
        assert!((l.speed_amplitude_mps.unwrap() - 0.2f64.hypot(0.5)).abs() < tol);
        assert!((l.phase_rad.unwrap() - 0.2f64.atan2(0.5)).abs() < tol);
        assert!((f.speed_amplitude_mps.unwrap() - 0.3).abs() < tol);
        assert!((f.phase_rad.unwrap() + FRAC_PI_2).abs() < 1e-13);
        assert!((f.amplification.unwrap() - 0.3 / 0.2f64.hypot(0.5)).abs() < tol);
        assert_eq!(l.amplification, Some(1.0));
        assert_eq!(r.string_stability.string_stable, Some(true));
        assert_eq!(r.method, AmplitudeKind::Dft);
    }

    /// Not whole periods: Δt = 0.05 s, ω = 0.2 rad/s (628.3 samples per period), the window
    /// the last 3 periods of 10. A pure sinusoid on a 20 m/s mean still gives its amplitude
    /// and phase to rounding, where the plain DFT bin (computed alongside) is off by far more.
    #[test]
    fn window_not_whole_periods_is_still_exact_for_a_sinusoid() {
        let (omega, dt) = (0.2, 0.05);
        let end = 10.0 * TAU / omega;
        let w = DftWindow::last_periods(omega, end, 3).unwrap();
        let mut acc = AmplitudeAccumulator::new(AmplitudeConfig::dft(w, dt), 1).unwrap();
        let (amp, phase, mean) = (0.01, 0.7, 20.1168);
        let (mut a_dft, mut b_dft, mut m) = (0.0, 0.0, 0.0);
        let steps = (end / dt).floor() as usize;
        for k in 0..=steps {
            let t = k as f64 * dt;
            let v = mean + amp * (omega * t + phase).sin();
            acc.observe(t, &[v]).unwrap();
            if t >= w.start_s - dt / 2.0 && t < w.end_s - dt / 2.0 {
                a_dft += v * (omega * t).cos();
                b_dft += v * (omega * t).sin();
                m += 1.0;
            }
        }
        let r = acc.finish();
        let got = r.vehicles[0];
        assert!((got.speed_amplitude_mps.unwrap() - amp).abs() < 1e-12 * amp.max(1.0));
        assert!((got.phase_rad.unwrap() - phase).abs() < 1e-9);
        let plain = (2.0 / m) * f64::hypot(a_dft, b_dft);
        assert!((plain - amp).abs() > 1e-5, "plain DFT {plain}");
    }

    /// Peak to peak from t = 1 s: leader 10, [9, 11, 10.5] → 1.0; follower 10, [8, 12.5, 9]
    /// → 2.25; amplification 2.25 (the first sample, at t = 0 < 1 − Δt/2, is ignored).
    #[test]
    fn hand_worked_peak_to_peak() {
        let cfg = AmplitudeConfig::peak_to_peak(1.0, 1.0);
        let mut acc = AmplitudeAccumulator::new(cfg, 2).unwrap();
        let rows = [[0.0, 30.0], [9.0, 8.0], [11.0, 12.5], [10.5, 9.0]];
        for (k, v) in rows.iter().enumerate() {
            acc.observe(k as f64, v).unwrap();
        }
        let r = acc.finish();
        assert_eq!(r.vehicles[0].speed_amplitude_mps, Some(1.0));
        assert_eq!(r.vehicles[1].speed_amplitude_mps, Some(2.25));
        assert_eq!(r.vehicles[1].amplification, Some(2.25));
        assert_eq!(r.vehicles[1].phase_rad, None);
        assert_eq!(r.string_stability.string_stable, Some(false));
        assert_eq!(r.string_stability.first_amplifying_vehicle, Some(1));
        assert_eq!(r.samples, 3);
    }

    /// A run that ends before its window: no amplitude, no amplification, no verdict.
    #[test]
    fn empty_or_short_window_gives_none() {
        let w = DftWindow::new(1.0, 100.0, 100.0 + TAU).unwrap();
        let mut acc = AmplitudeAccumulator::new(AmplitudeConfig::dft(w, 0.1), 2).unwrap();
        for k in 0..500 {
            acc.observe(k as f64 * 0.1, &[1.0, 2.0]).unwrap();
        }
        let r = acc.report();
        assert_eq!(r.samples, 0);
        assert_eq!(r.vehicles[0].speed_amplitude_mps, None);
        assert_eq!(r.string_stability.string_stable, None);
        // Half a period seen (stopped by a collision, say): still none.
        for k in 1000..1031 {
            let t = k as f64 * 0.1;
            acc.observe(t, &[t.sin(), t.cos()]).unwrap();
        }
        assert_eq!(acc.finish().vehicles[1].speed_amplitude_mps, None);
        // A still leader: amplitude 0, amplification undefined.
        let mut acc =
            AmplitudeAccumulator::new(AmplitudeConfig::peak_to_peak(0.0, 1.0), 2).unwrap();
        acc.observe(0.0, &[5.0, 5.0]).unwrap();
        acc.observe(1.0, &[5.0, 6.0]).unwrap();
        let r = acc.finish();
        assert_eq!(r.vehicles[0].speed_amplitude_mps, Some(0.0));
        assert_eq!(r.vehicles[1].amplification, None);
    }

    #[test]
    fn bad_configs() {
        let w = DftWindow::new(1.0, 0.0, 10.0).unwrap();
        // ω Δt = π: the Nyquist frequency, sine and cosine cannot be told apart.
        assert!(matches!(
            AmplitudeAccumulator::new(AmplitudeConfig::dft(w, PI), 1),
            Err(MetricsError::Nyquist { .. })
        ));
        assert!(AmplitudeAccumulator::new(AmplitudeConfig::dft(w, 0.0), 1).is_err());
        assert!(matches!(
            AmplitudeAccumulator::new(AmplitudeConfig::dft(w, 0.1).with_reference_vehicle(3), 2),
            Err(MetricsError::ReferenceVehicle { .. })
        ));
        let mut acc = AmplitudeAccumulator::new(AmplitudeConfig::dft(w, 0.1), 2).unwrap();
        assert!(acc.observe(0.0, &[1.0]).is_err());
    }

    /// Above `PARALLEL_VEHICLES` the speeds are taken in parallel chunks: each vehicle's
    /// amplitude must be the one it has observed alone, by either method.
    #[test]
    fn a_large_platoon_observed_in_parallel_is_each_vehicle_observed_alone() {
        use crate::parallel::{PARALLEL_VEHICLES, VEHICLE_CHUNK};
        let n = PARALLEL_VEHICLES + VEHICLE_CHUNK + 5;
        let (omega, dt) = (FRAC_PI_2, 1.0);
        let w = DftWindow::new(omega, 0.0, 8.0).unwrap();
        for config in [
            AmplitudeConfig::dft(w, dt),
            AmplitudeConfig::peak_to_peak(2.0, dt),
        ] {
            let speed = |k: usize, i: usize| {
                let t = k as f64 * dt;
                20.0 + (i % 11) as f64 * 0.01 * (omega * t + i as f64).sin()
            };
            let mut big = AmplitudeAccumulator::new(config, n).unwrap();
            for k in 0..10 {
                let v: Vec<f64> = (0..n).map(|i| speed(k, i)).collect();
                big.observe(k as f64 * dt, &v).unwrap();
            }
            let big = big.finish();
            for i in (0..n).step_by(101).chain([VEHICLE_CHUNK, n - 1]) {
                let mut alone = AmplitudeAccumulator::new(config, 1).unwrap();
                for k in 0..10 {
                    alone.observe(k as f64 * dt, &[speed(k, i)]).unwrap();
                }
                let alone = alone.finish().vehicles[0];
                let b = big.vehicles[i];
                assert_eq!(
                    b.speed_amplitude_mps, alone.speed_amplitude_mps,
                    "vehicle {i}"
                );
                assert_eq!(b.phase_rad, alone.phase_rad, "vehicle {i}");
            }
        }
    }
}
