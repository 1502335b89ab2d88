//! Frequency grids: an explicit list, or `{"geomspace": [lo, hi, n]}` as in the scenario's
//! `analysis.omega_rad_s`.

use crate::FreqError;
use serde::{Deserialize, Serialize};

/// A frequency grid as written in a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FrequencyGrid {
    /// Explicit frequencies, rad/s.
    List(Vec<f64>),
    /// `n` log-spaced frequencies from `lo` to `hi` inclusive.
    Geomspace {
        /// `[lo_rad_s, hi_rad_s, n]`.
        geomspace: [f64; 3],
    },
}

impl Default for FrequencyGrid {
    /// docs/format.md §3: geomspace(0.001, 2, 500).
    fn default() -> Self {
        FrequencyGrid::Geomspace {
            geomspace: [0.001, 2.0, 500.0],
        }
    }
}

impl FrequencyGrid {
    /// The frequencies, checked by [`check_omegas`].
    pub fn omegas_rad_s(&self) -> Result<Vec<f64>, FreqError> {
        let w = match self {
            FrequencyGrid::List(w) => w.clone(),
            FrequencyGrid::Geomspace {
                geomspace: [lo, hi, n],
            } => {
                let count = *n;
                if !(count.fract() == 0.0 && (1.0..=1e9).contains(&count)) {
                    return Err(FreqError::BadGeomspace {
                        lo: *lo,
                        hi: *hi,
                        n: *n,
                    });
                }
                geomspace(*lo, *hi, count as usize)?
            }
        };
        check_omegas(&w)?;
        Ok(w)
    }
}

/// `n` frequencies evenly spaced in log from `lo_rad_s` to `hi_rad_s`, endpoints exact (like
/// `numpy.geomspace`: `10^(log10 lo + i·step)`, then the ends set to `lo` and `hi`).
pub fn geomspace(lo_rad_s: f64, hi_rad_s: f64, n: usize) -> Result<Vec<f64>, FreqError> {
    let ok = lo_rad_s.is_finite() && hi_rad_s.is_finite() && lo_rad_s > 0.0 && hi_rad_s > 0.0;
    if !ok || n == 0 {
        return Err(FreqError::BadGeomspace {
            lo: lo_rad_s,
            hi: hi_rad_s,
            n: n as f64,
        });
    }
    if n == 1 {
        return Ok(vec![lo_rad_s]);
    }
    let a = lo_rad_s.log10();
    let step = (hi_rad_s.log10() - a) / (n - 1) as f64;
    let mut w: Vec<f64> = (0..n).map(|i| 10f64.powf(i as f64 * step + a)).collect();
    w[0] = lo_rad_s;
    w[n - 1] = hi_rad_s;
    Ok(w)
}

/// A grid must be non-empty, every frequency finite and `> 0` (a zero frequency is no wave,
/// and `T(0)` is `0/0` for a follower without spacing gain). Order is free.
pub fn check_omegas(omega_rad_s: &[f64]) -> Result<(), FreqError> {
    if omega_rad_s.is_empty() {
        return Err(FreqError::EmptyGrid);
    }
    for (index, &value) in omega_rad_s.iter().enumerate() {
        if !(value.is_finite() && value > 0.0) {
            return Err(FreqError::BadFrequency { index, value });
        }
    }
    Ok(())
}
