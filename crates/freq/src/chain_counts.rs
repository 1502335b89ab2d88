//! `n_stable(ω)`, `n_safe(ω)` and their minima for one CAV and the ordered HDVs behind it
//! (docs/model.md §5, eqs. 34 and 36 read with the first-violation rule).
//!
//! ```text
//! S_m(ω) = ln|T_A(jω)|   + Σ_{i≤m} ln|T_i(jω)|            m = 0..N
//! G_m(ω) = ln|1−T_A(jω)| + Σ_{i≤m} ln|T_i(jω)| − ln η
//! ```
//!
//! and the order-true spacing count of docs/model.md §5b (`n_safe_spacing`): in the order leader,
//! CAV, HDV 1..N, vehicle m's spacing deviates from equilibrium by
//!
//! ```text
//! D_0(ω) = ln|1−T_A|,   D_m(ω) = ln|T_A| + Σ_{i<m} ln|T_i| + ln|1−T_m| − ln η     (m ≥ 1)
//! ```
//!
//! over the leader's position amplitude (with `− ln η` on `D_0` too), and `n_safe_spacing(ω)`
//! is the largest `n` with `D_m ≤ 0` for every `m ≤ n` (`−1` when the CAV's own spacing fails).
//! Eq. 36's `n_safe` bounds another platoon's spacing (the CAV's, with the HDVs ahead of it).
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
use crate::transfer_function::{delay_factor, Parts};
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
    /// `n_safe_spacing(ω)`: the order-true spacing count (module docs).
    pub n_safe_spacing: Vec<i32>,
    /// `min_{ω<ω̄} n_safe_spacing(ω)`.
    pub n_safe_spacing_min: i32,
    /// Grid frequency where `n_safe_spacing` is least (first on ties).
    pub omega_limit_spacing_rad_s: Option<f64>,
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
    let mut ln_1mt = Vec::with_capacity(hdvs.len());
    for g in hdvs {
        omega_c.push(critical_frequency(g)?.omega_critical_rad_s);
        let (t, one_minus_t) = log_rows(g, g.tau_s, omega_rad_s);
        ln_t.push(t);
        ln_1mt.push(one_minus_t);
    }
    let (ln_ta, ln_1mta) = log_rows(cav, cav.tau_s, omega_rad_s);
    let logs = ChainLogs {
        ln_ta: &ln_ta,
        ln_1mta: &ln_1mta,
        ln_t: ln_t.iter().map(Vec::as_slice).collect(),
        ln_1mt: ln_1mt.iter().map(Vec::as_slice).collect(),
    };
    Ok(counts_from_logs(omega_rad_s, &logs, omega_c, eta))
}

/// Log-magnitudes of a chain over a grid, for [`counts_from_logs`]: the CAV's `ln|T_A|` and
/// `ln|1 − T_A|`, and per HDV (`[i][j]`: HDV `i`, frequency `j`) `ln|T_i|` and `ln|1 − T_i|`,
/// borrowed from wherever the rows are kept.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChainLogs<'a> {
    /// `ln|T_A(jω)|`.
    pub ln_ta: &'a [f64],
    /// `ln|1 − T_A(jω)|`.
    pub ln_1mta: &'a [f64],
    /// `ln|T_i(jω)|`.
    pub ln_t: Vec<&'a [f64]>,
    /// `ln|1 − T_i(jω)|`.
    pub ln_1mt: Vec<&'a [f64]>,
}

pub(crate) fn check_eta(eta: f64) -> Result<(), FreqError> {
    if eta.is_finite() && eta > 0.0 {
        Ok(())
    } else {
        Err(FreqError::BadEta(eta))
    }
}

/// `ln|T|` and `ln|1 − T|` over the grid of a follower whose own inputs are `g.tau_s` old and
/// whose predecessor's are `predecessor_delay_s` old (equal for a single delay).
pub(crate) fn log_rows(
    g: &LinearGains,
    predecessor_delay_s: f64,
    omega_rad_s: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    omega_rad_s
        .iter()
        .map(|&w| {
            let p = if predecessor_delay_s == g.tau_s {
                Parts::new(g, w)
            } else {
                Parts::with_delays(
                    g,
                    w,
                    delay_factor(g.tau_s, w),
                    delay_factor(predecessor_delay_s, w),
                )
            };
            (p.ln_abs_t(), p.ln_abs_one_minus_t())
        })
        .unzip()
}

/// The counts from precomputed log-magnitudes ([`ChainLogs`]), for a caller whose magnitudes
/// come from elsewhere.
pub fn counts_from_logs(
    omega_rad_s: &[f64],
    logs: &ChainLogs<'_>,
    omega_critical_rad_s: Vec<f64>,
    eta: f64,
) -> ChainCounts {
    let ChainLogs {
        ln_ta,
        ln_1mta,
        ln_t,
        ln_1mt,
    } = logs;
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
        n_safe_spacing: Vec::with_capacity(len),
        n_safe_spacing_min: big_n,
        omega_limit_spacing_rad_s: None,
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
        let spacing = spacing_count(ln_ta[j], ln_1mta[j], ln_t, ln_1mt, j, ln_eta);
        out.n_safe_spacing.push(spacing);
        if w < omega_bar {
            if out.omega_limit_spacing_rad_s.is_none() || spacing < out.n_safe_spacing_min {
                out.n_safe_spacing_min = spacing;
                out.omega_limit_spacing_rad_s = Some(w);
            }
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

/// `n_safe_spacing` at frequency `j` (module docs): a walk that stops at the first vehicle
/// whose own spacing deviation exceeds the budget.
fn spacing_count(
    ln_ta: f64,
    ln_1mta: f64,
    ln_t: &[&[f64]],
    ln_1mt: &[&[f64]],
    j: usize,
    ln_eta: f64,
) -> i32 {
    if ln_1mta > ln_eta {
        return -1;
    }
    // ln|X_{m−1}| over the leader's amplitude: the CAV's position, then each HDV's.
    let mut ahead = ln_ta;
    for (m, (t, one_minus_t)) in ln_t.iter().zip(ln_1mt).enumerate() {
        if ahead + one_minus_t[j] > ln_eta {
            return m as i32;
        }
        ahead += t[j];
    }
    ln_t.len() as i32
}
