//! `n_stable(ω)`, `n_safe(ω)` and their minima for one CAV and the ordered HDVs behind it
//! (MODEL.md §5, eqs. 34 and 36 read with the first-violation rule).
//!
//! ```text
//! S_m(ω) = ln|T_A(jω)|   + Σ_{i≤m} ln|T_i(jω)|            m = 0..N
//! G_m(ω) = ln|1−T_A(jω)| + Σ_{i≤m} ln|T_i(jω)| − ln η
//! ```
//!
//! Counts are given at *every* grid frequency (as the reference data does); the minima run
//! only over the window `ω < ω̄`, `ω̄ = max_i ω_c,i` (decision E1), where some HDV amplifies.
//! Above `ω̄` every HDV attenuates, so there the count is `N` or `−1` (the CAV alone fails).
//! When no grid point lies below `ω̄` (e.g. every HDV string stable, `ω̄ = 0`), nothing in the
//! window limits the CAV: the minima are `N` and the limiting frequencies `None`.

use crate::critical_frequency::critical_frequency;
use crate::frequency_grid::check_omegas;
use crate::gains_check::check_gains;
use crate::prefix_count::prefix_count;
use crate::transfer_function::Parts;
use crate::FreqError;
use serde::{Deserialize, Serialize};
use stopgo_model::LinearGains;

/// Counts over a frequency grid (module docs). Arrays run over the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainCounts {
    /// `ω_c,i` of each HDV, in chain order, rad/s.
    pub omega_critical_rad_s: Vec<f64>,
    /// `ω̄ = max_i ω_c,i` (0 without HDVs), rad/s.
    pub omega_bar_rad_s: f64,
    /// `n_stable(ω)`.
    pub n_stable: Vec<i32>,
    /// `n_safe(ω)` (the paper's `n_s/e`).
    pub n_safe: Vec<i32>,
    /// `min(n_stable(ω), n_safe(ω))`.
    pub n_star_by_omega: Vec<i32>,
    /// Fractional `n_stable(ω)`: where `S` crosses 0 between the last good and first bad m.
    pub n_stable_frac: Vec<f64>,
    /// Fractional `n_safe(ω)`.
    pub n_safe_frac: Vec<f64>,
    /// `min_{m ≤ n+1} |S_m|`: distance of each `n_stable(ω)` from a tie.
    pub margin_stable: Vec<f64>,
    /// The same for `G`.
    pub margin_safe: Vec<f64>,
    /// `min_{ω<ω̄} n_stable(ω)`.
    pub n_stable_min: i32,
    /// `min_{ω<ω̄} n_safe(ω)`.
    pub n_safe_min: i32,
    /// `min(n_stable_min, n_safe_min)`, the paper's `n*`.
    pub n_star: i32,
    /// `min_{ω<ω̄}` of the fractional `n_stable`.
    pub n_stable_frac_min: f64,
    /// `min_{ω<ω̄}` of the fractional `n_safe`.
    pub n_safe_frac_min: f64,
    /// Grid frequency where the fractional `n_stable` is least (first on ties).
    pub omega_limit_stable_rad_s: Option<f64>,
    /// Grid frequency where the fractional `n_safe` is least.
    pub omega_limit_safe_rad_s: Option<f64>,
    /// Grid frequency where `min(frac stable, frac safe)` is least: the most unfavourable one.
    pub omega_limit_rad_s: Option<f64>,
}

/// Counts for `cav` followed by `hdvs` (in order) on `omega_rad_s`, with the spacing budget
/// `eta` (`η = Δ/β`, allowed spacing deviation over disturbance amplitude).
pub fn chain_counts(
    cav: &LinearGains,
    hdvs: &[LinearGains],
    eta: f64,
    omega_rad_s: &[f64],
) -> Result<ChainCounts, FreqError> {
    check_gains(cav)?;
    check_eta(eta)?;
    check_omegas(omega_rad_s)?;
    let mut omega_c = Vec::with_capacity(hdvs.len());
    let mut ln_t = Vec::with_capacity(hdvs.len());
    for g in hdvs {
        omega_c.push(critical_frequency(g)?.omega_critical_rad_s);
        ln_t.push(ln_abs_t_row(g, omega_rad_s));
    }
    let (ln_ta, ln_1mta) = cav_rows(cav, omega_rad_s);
    Ok(counts_from_logs(
        omega_rad_s,
        &ln_ta,
        &ln_1mta,
        &ln_t,
        omega_c,
        eta,
    ))
}

pub(crate) fn check_eta(eta: f64) -> Result<(), FreqError> {
    if eta.is_finite() && eta > 0.0 {
        Ok(())
    } else {
        Err(FreqError::BadEta(eta))
    }
}

/// `ln|T(jω)|` over the grid.
pub(crate) fn ln_abs_t_row(g: &LinearGains, omega_rad_s: &[f64]) -> Vec<f64> {
    omega_rad_s
        .iter()
        .map(|&w| Parts::new(g, w).ln_abs_t())
        .collect()
}

/// `ln|T_A|` and `ln|1 − T_A|` over the grid.
pub(crate) fn cav_rows(cav: &LinearGains, omega_rad_s: &[f64]) -> (Vec<f64>, Vec<f64>) {
    omega_rad_s
        .iter()
        .map(|&w| {
            let p = Parts::new(cav, w);
            (p.ln_abs_t(), p.ln_abs_one_minus_t())
        })
        .unzip()
}

/// The counts from precomputed log-magnitudes (`ln_t[i][j]`: HDV `i`, frequency `j`;
/// `ln_ta`, `ln_1mta`: the CAV's `ln|T_A|` and `ln|1 − T_A|`), for a caller whose magnitudes
/// come from elsewhere (a CAV whose own and V2V delays differ).
pub fn counts_from_logs(
    omega_rad_s: &[f64],
    ln_ta: &[f64],
    ln_1mta: &[f64],
    ln_t: &[Vec<f64>],
    omega_critical_rad_s: Vec<f64>,
    eta: f64,
) -> ChainCounts {
    let big_n = ln_t.len() as i32;
    let omega_bar = omega_critical_rad_s.iter().fold(0.0_f64, |a, &b| a.max(b));
    let ln_eta = eta.ln();
    let len = omega_rad_s.len();
    let mut out = ChainCounts {
        omega_critical_rad_s,
        omega_bar_rad_s: omega_bar,
        n_stable: Vec::with_capacity(len),
        n_safe: Vec::with_capacity(len),
        n_star_by_omega: Vec::with_capacity(len),
        n_stable_frac: Vec::with_capacity(len),
        n_safe_frac: Vec::with_capacity(len),
        margin_stable: Vec::with_capacity(len),
        margin_safe: Vec::with_capacity(len),
        n_stable_min: big_n,
        n_safe_min: big_n,
        n_star: big_n,
        n_stable_frac_min: big_n as f64,
        n_safe_frac_min: big_n as f64,
        omega_limit_stable_rad_s: None,
        omega_limit_safe_rad_s: None,
        omega_limit_rad_s: None,
    };
    let mut cumulative = vec![0.0; ln_t.len() + 1];
    let mut worst_star = f64::INFINITY;
    for (j, &w) in omega_rad_s.iter().enumerate() {
        for (i, row) in ln_t.iter().enumerate() {
            cumulative[i + 1] = cumulative[i] + row[j];
        }
        let s = prefix_count(ln_ta[j], &cumulative);
        let g = prefix_count(ln_1mta[j] - ln_eta, &cumulative);
        out.n_stable.push(s.n);
        out.n_safe.push(g.n);
        out.n_star_by_omega.push(s.n.min(g.n));
        out.n_stable_frac.push(s.n_frac);
        out.n_safe_frac.push(g.n_frac);
        out.margin_stable.push(s.margin);
        out.margin_safe.push(g.margin);
        if w < omega_bar {
            out.n_stable_min = out.n_stable_min.min(s.n);
            out.n_safe_min = out.n_safe_min.min(g.n);
            if out.omega_limit_stable_rad_s.is_none() || s.n_frac < out.n_stable_frac_min {
                out.n_stable_frac_min = s.n_frac;
                out.omega_limit_stable_rad_s = Some(w);
            }
            if out.omega_limit_safe_rad_s.is_none() || g.n_frac < out.n_safe_frac_min {
                out.n_safe_frac_min = g.n_frac;
                out.omega_limit_safe_rad_s = Some(w);
            }
            let star = s.n_frac.min(g.n_frac);
            if star < worst_star {
                worst_star = star;
                out.omega_limit_rad_s = Some(w);
            }
        }
    }
    out.n_star = out.n_stable_min.min(out.n_safe_min);
    out
}
