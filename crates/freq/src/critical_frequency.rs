//! The exact critical frequency `ω_c = sup{ω : |T(jω)| > 1}` and the unstable bands.
//!
//! `F(ω)` of [`stability_margin`] is scanned on `[0, ω_max]`, `ω_max` from
//! [`scan_upper_bound_rad_s`] (beyond it `F > 0`). The start grid has at least 512 cells
//! and at least 64 per period `2π/τ` of the delay terms, so the oscillation of `F` is well
//! resolved; then each cell is *certified* with `M`, a bound on `sup|F''|` over the interval:
//!
//! - same sign at both ends and `min |F(ends)| > M h²/8`: `F` keeps its sign inside (the
//!   linear interpolant is within `M h²/8` of `F`), so no band hides in the cell;
//! - opposite signs and `|ΔF| > M h²`: `F'` stays within `M h` of the secant slope, so `F`
//!   is monotone and the cell holds exactly one root, refined by Brent to 1e-12;
//! - otherwise the cell is halved, down to widths of `ω_max · 2^-40` (a band narrower than
//!   that is a tangency, without effect on any grid the analysis uses).
//!
//! So no band is missed, whatever `τ`, and each edge is exact to 1e-12 rad/s.

use crate::gains_check::check_gains;
use crate::stability_margin::{curvature_bound, scan_upper_bound_rad_s, stability_margin};
use crate::FreqError;
use serde::{Deserialize, Serialize};
use stopgo_model::root_finding::brent;
use stopgo_model::LinearGains;

/// Where `|T(jω)| > 1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CriticalFrequency {
    /// `sup{ω : |T(jω)| > 1}`, rad/s; 0 for a follower string stable at every frequency.
    pub omega_critical_rad_s: f64,
    /// The maximal open intervals `(lo, hi)` where `|T| > 1` (`F < 0`), ascending, rad/s.
    pub unstable_bands_rad_s: Vec<[f64; 2]>,
    /// `F(0) < 0`: slow waves grow (`V' > α/2 + β` for the FVDM), whatever the delay.
    pub unstable_at_low_frequency: bool,
}

const MIN_CELLS: usize = 512;
const CELLS_PER_PERIOD: f64 = 64.0;
/// Cap on the start grid for absurd delays; certification still guarantees correctness.
const MAX_CELLS: usize = 1 << 20;
const MAX_DEPTH: u32 = 40;
const ROOT_TOL_RAD_S: f64 = 1e-12;

/// The exact critical frequency and unstable bands of one follower (module docs).
pub fn critical_frequency(g: &LinearGains) -> Result<CriticalFrequency, FreqError> {
    check_gains(g)?;
    let f = |w: f64| stability_margin(g, w);
    let f0 = f(0.0);
    let omega_max = scan_upper_bound_rad_s(g).ok_or(FreqError::UnboundedInstability(g.ka))?;
    let mut result = CriticalFrequency {
        omega_critical_rad_s: 0.0,
        unstable_bands_rad_s: Vec::new(),
        unstable_at_low_frequency: f0 < 0.0,
    };
    if omega_max <= 0.0 {
        // The quadratic lower bound is positive for every ω > 0: nothing to scan.
        return Ok(result);
    }
    let periods = omega_max * g.tau_s / std::f64::consts::TAU;
    let cells = ((periods * CELLS_PER_PERIOD).ceil() as usize).clamp(MIN_CELLS, MAX_CELLS);
    let scanner = Scanner {
        f: &f,
        curvature: curvature_bound(g, omega_max),
    };
    let mut roots = Vec::new();
    let h = omega_max / cells as f64;
    let mut x0 = 0.0;
    let mut f_x0 = f0;
    for i in 1..=cells {
        let x1 = if i == cells { omega_max } else { h * i as f64 };
        let f_x1 = f(x1);
        scanner.cell(x0, f_x0, x1, f_x1, 0, &mut roots);
        x0 = x1;
        f_x0 = f_x1;
    }
    // Each root is a change between F < 0 and F ≥ 0, in ascending order.
    let mut start = if f0 < 0.0 { Some(0.0) } else { None };
    for r in roots {
        match start.take() {
            Some(lo) => result.unstable_bands_rad_s.push([lo, r]),
            None => start = Some(r),
        }
    }
    if let Some(lo) = start {
        // F(ω_max) ≥ 0 by construction; only rounding could leave a band open.
        result.unstable_bands_rad_s.push([lo, omega_max]);
    }
    if let Some(last) = result.unstable_bands_rad_s.last() {
        result.omega_critical_rad_s = last[1];
    }
    Ok(result)
}

struct Scanner<'a, F: Fn(f64) -> f64> {
    f: &'a F,
    curvature: f64,
}

impl<F: Fn(f64) -> f64> Scanner<'_, F> {
    fn cell(&self, x0: f64, f0: f64, x1: f64, f1: f64, depth: u32, roots: &mut Vec<f64>) {
        let h = x1 - x0;
        let neg0 = f0 < 0.0;
        let neg1 = f1 < 0.0;
        let last = depth >= MAX_DEPTH;
        if neg0 != neg1 {
            if last || (f1 - f0).abs() > self.curvature * h * h {
                roots.push(brent(self.f, x0, x1, f0, f1, ROOT_TOL_RAD_S));
                return;
            }
        } else {
            let slack = self.curvature * h * h / 8.0;
            let certain = if neg0 {
                f0.max(f1) < -slack
            } else {
                f0.min(f1) > slack
            };
            if last || certain {
                return;
            }
        }
        let xm = 0.5 * (x0 + x1);
        let fm = (self.f)(xm);
        self.cell(x0, f0, xm, fm, depth + 1, roots);
        self.cell(xm, fm, x1, f1, depth + 1, roots);
    }
}
