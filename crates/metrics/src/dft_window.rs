//! Which samples the amplitude DFT sums over.

use std::f64::consts::TAU;

use crate::error::{finite, positive, MetricsError};

/// The DFT window: forcing frequency ω and a time interval `[start_s, end_s)`.
///
/// A sample at time `t` on a grid of step Δt is in the window when
/// `start_s − Δt/2 ≤ t < end_s − Δt/2`, i.e. the samples `k` with
/// `round(start/Δt) ≤ k < round(end/Δt)` on the grid `t = kΔt`: the half-open window of
/// `reference/td_hdv_het_delay_w0.2.json` (`[T_end − n·P, T_end)`: the sample at
/// `T_end` itself is out), made robust to the rounding of `t`. With an integer number of
/// samples per period the window holds exactly `n·P/Δt` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DftWindow {
    /// Forcing frequency, rad/s.
    pub omega_rad_s: f64,
    /// First time of the window.
    pub start_s: f64,
    /// End of the window (excluded).
    pub end_s: f64,
}

impl DftWindow {
    /// A window from `start_s` to `end_s`; it must hold at least one period.
    pub fn new(omega_rad_s: f64, start_s: f64, end_s: f64) -> Result<Self, MetricsError> {
        positive("omega_rad_s", omega_rad_s)?;
        finite("window start_s", start_s)?;
        finite("window end_s", end_s)?;
        let window = Self {
            omega_rad_s,
            start_s,
            end_s,
        };
        // Relative slack: `last_periods` computes start = end − nP, which rounds.
        if end_s - start_s < window.period_s() * (1.0 - 1e-9) {
            return Err(MetricsError::Window {
                start_s,
                end_s,
                reason: "shorter than one forcing period",
            });
        }
        Ok(window)
    }

    /// The last `n_periods` whole periods before `end_s`: `[end_s − n·2π/ω, end_s)`.
    pub fn last_periods(
        omega_rad_s: f64,
        end_s: f64,
        n_periods: u32,
    ) -> Result<Self, MetricsError> {
        positive("omega_rad_s", omega_rad_s)?;
        if n_periods == 0 {
            return Err(MetricsError::Window {
                start_s: end_s,
                end_s,
                reason: "needs at least one period",
            });
        }
        let start_s = end_s - f64::from(n_periods) * TAU / omega_rad_s;
        Self::new(omega_rad_s, start_s, end_s)
    }

    /// The default window of a run forced from `forcing_start_s` to `end_s`: the last quarter
    /// of the whole periods that fit, at least one — e.g. 10 of 40 periods, as in the
    /// reference data. Early periods carry the onset transient; a quarter leaves three
    /// quarters of the run for it to decay. Fails when not even one period fits.
    pub fn last_quarter(
        omega_rad_s: f64,
        forcing_start_s: f64,
        end_s: f64,
    ) -> Result<Self, MetricsError> {
        positive("omega_rad_s", omega_rad_s)?;
        finite("forcing start_s", forcing_start_s)?;
        finite("end_s", end_s)?;
        let period_s = TAU / omega_rad_s;
        // 1e-9: a run of exactly 40 periods computes as 39.999999999 periods.
        let whole = ((end_s - forcing_start_s) / period_s + 1e-9).floor();
        if whole < 1.0 {
            return Err(MetricsError::Window {
                start_s: forcing_start_s,
                end_s,
                reason: "the run is shorter than one forcing period",
            });
        }
        let n_periods = ((whole / 4.0).floor()).clamp(1.0, f64::from(u32::MAX)) as u32;
        Self::last_periods(omega_rad_s, end_s, n_periods)
    }

    /// One forcing period 2π/ω, s.
    pub fn period_s(&self) -> f64 {
        TAU / self.omega_rad_s
    }

    /// Whole periods in the window (rounded to the nearest).
    pub fn periods(&self) -> f64 {
        ((self.end_s - self.start_s) / self.period_s()).round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_window() {
        // The reference: ω = 0.2, T_end = 40 periods; 10 periods measured.
        let p = TAU / 0.2;
        let w = DftWindow::last_quarter(0.2, 0.0, 40.0 * p).unwrap();
        assert_eq!(w.periods(), 10.0);
        assert!((w.start_s - 30.0 * p).abs() < 1e-9);
        assert_eq!(w.end_s, 40.0 * p);
        // 5 whole periods of a 5.5-period run: a quarter rounds down to 1.
        let w = DftWindow::last_quarter(0.2, 0.0, 5.5 * p).unwrap();
        assert_eq!(w.periods(), 1.0);
        assert!(DftWindow::last_quarter(0.2, 0.0, 0.9 * p).is_err());
        assert!(DftWindow::last_periods(0.2, 10.0, 0).is_err());
        assert!(DftWindow::new(0.2, 0.0, 0.5 * p).is_err());
        assert!(DftWindow::new(-0.2, 0.0, 100.0).is_err());
    }
}
