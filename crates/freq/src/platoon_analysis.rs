//! The whole frequency-domain prediction for a platoon: the `analyze --json` document of
//! SPEC §5.
//!
//! The caller lists the followers in platoon order with their vehicle numbers and kinds.
//! Every HDV gets its `|T|`, exact `ω_c` and eq. 25 bound; every CAV its `|T_A|`, `|1 − T_A|`
//! and feasibility. The counts `n_*` are for the *first* CAV and the HDVs that follow it
//! without another CAV in between (the paper's one-CAV platoon); `ω̄` is the maximum `ω_c`
//! over those HDVs, or over all HDVs when there is no CAV. Without a CAV the count fields are
//! `null`. A ring is the caller's to unroll: the list is read as an open chain.

use crate::chain_counts::{cav_rows, check_eta, counts_from_logs, ln_abs_t_row, ChainCounts};
use crate::critical_frequency::critical_frequency;
use crate::eq25_bound::{eq25_bound, Eq25Status};
use crate::feasibility::{eq39_lhs, is_feasible};
use crate::frequency_grid::check_omegas;
use crate::gains_check::check_gains;
use crate::FreqError;
use serde::{Deserialize, Serialize};
use stopgo_model::LinearGains;

/// Human-driven or automated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleKind {
    /// Human-driven vehicle.
    Hdv,
    /// Connected and automated vehicle.
    Cav,
}

/// One follower of the platoon, as the caller linearised it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatoonVehicle {
    /// Vehicle number (SPEC §2), copied to the output.
    pub vehicle: usize,
    /// HDV or CAV.
    pub kind: VehicleKind,
    /// Linearised gains (MODEL.md §4).
    pub gains: LinearGains,
}

/// Per-HDV results. `abs_t` runs over the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HdvAnalysis {
    /// Vehicle number.
    pub vehicle: usize,
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Own-speed gain, 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Time gap in the spacing term, s (0 for human drivers, decision B1).
    pub lambda2_s: f64,
    /// Reaction delay, s.
    pub tau_s: f64,
    /// Acceleration feed-forward (0 for human drivers).
    pub ka: f64,
    /// Exact `sup{ω : |T| > 1}`, rad/s (0 when string stable everywhere).
    pub omega_critical_rad_s: f64,
    /// Eq. 25 — an upper bound on `omega_critical_rad_s`, not the exact value; `null` unless
    /// `omega_eq25_status` is `"ok"`.
    pub omega_eq25_rad_s: Option<f64>,
    /// `"ok"`, `"stable_all_w"` (bound positive everywhere: stable at all ω) or
    /// `"inapplicable"` (`1 − 2Kτ ≤ 0`).
    pub omega_eq25_status: Eq25Status,
    /// Exact intervals where `|T| > 1`, rad/s.
    pub unstable_bands_rad_s: Vec<[f64; 2]>,
    /// `|T_i(jω)|` over the grid.
    pub abs_t: Vec<f64>,
    /// Largest `|T_i|` on the grid.
    pub abs_t_peak: f64,
    /// Grid frequency of `abs_t_peak`, rad/s.
    pub omega_peak_rad_s: f64,
}

/// Per-CAV results. Arrays run over the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CavAnalysis {
    /// Vehicle number.
    pub vehicle: usize,
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Own-speed gain, 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Time gap of the spacing policy, s.
    pub lambda2_s: f64,
    /// Communication delay, s.
    pub tau_s: f64,
    /// Acceleration feed-forward (CACC).
    pub ka: f64,
    /// `|T_A(jω)|`.
    pub abs_t: Vec<f64>,
    /// `|1 − T_A(jω)|`.
    pub abs_one_minus_t: Vec<f64>,
    /// Eq. 39 + eq. 40 (see [`is_feasible`]).
    pub feasible: bool,
    /// `K_A² − k3² − 2k1`, the left side of eq. 39.
    pub eq39_lhs: f64,
}

/// The `analyze --json` document (SPEC §5, with additions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlatoonAnalysis {
    /// The grid, rad/s.
    pub omega_rad_s: Vec<f64>,
    /// Spacing budget `η` used for `n_safe`.
    pub eta: f64,
    /// Every HDV, in platoon order.
    pub hdv: Vec<HdvAnalysis>,
    /// Every CAV, in platoon order.
    pub cav: Vec<CavAnalysis>,
    /// Vehicle number of the CAV the counts are for.
    pub chain_cav: Option<usize>,
    /// Vehicle numbers of the HDVs counted behind it, in order.
    pub chain_hdvs: Vec<usize>,
    /// `max_i ω_c,i` (decision E1), rad/s.
    pub omega_bar_rad_s: f64,
    /// `n_stable(ω)` at every grid frequency (first-violation rule).
    pub n_stable: Option<Vec<i32>>,
    /// `n_safe(ω)` at every grid frequency.
    pub n_safe: Option<Vec<i32>>,
    /// `min(n_stable(ω), n_safe(ω))` at every grid frequency.
    pub n_star_by_omega: Option<Vec<i32>>,
    /// Minimum of `n_stable` over grid frequencies `ω < ω̄`.
    pub n_stable_min: Option<i32>,
    /// Minimum of `n_safe` over `ω < ω̄`.
    pub n_safe_min: Option<i32>,
    /// `min(n_stable_min, n_safe_min)`.
    pub n_star: Option<i32>,
    /// Minimum over `ω < ω̄` of the fractional `n_stable` (tie-break between equal counts).
    pub n_stable_frac_min: Option<f64>,
    /// Minimum over `ω < ω̄` of the fractional `n_safe`.
    pub n_safe_frac_min: Option<f64>,
    /// Frequency limiting `n_stable`, rad/s.
    pub omega_limit_stable_rad_s: Option<f64>,
    /// Frequency limiting `n_safe`, rad/s.
    pub omega_limit_safe_rad_s: Option<f64>,
    /// The most unfavourable frequency (limits `n_star`), rad/s.
    pub omega_limit_rad_s: Option<f64>,
}

/// Analyse a platoon on a frequency grid (module docs).
impl PlatoonAnalysis {
    /// Takes the chain's counts (replacing any there were).
    pub fn set_counts(&mut self, c: ChainCounts) {
        self.omega_bar_rad_s = c.omega_bar_rad_s;
        self.n_stable_min = Some(c.n_stable_min);
        self.n_safe_min = Some(c.n_safe_min);
        self.n_star = Some(c.n_star);
        self.n_stable_frac_min = Some(c.n_stable_frac_min);
        self.n_safe_frac_min = Some(c.n_safe_frac_min);
        self.omega_limit_stable_rad_s = c.omega_limit_stable_rad_s;
        self.omega_limit_safe_rad_s = c.omega_limit_safe_rad_s;
        self.omega_limit_rad_s = c.omega_limit_rad_s;
        self.n_stable = Some(c.n_stable);
        self.n_safe = Some(c.n_safe);
        self.n_star_by_omega = Some(c.n_star_by_omega);
    }
}

pub fn analyze_platoon(
    vehicles: &[PlatoonVehicle],
    eta: f64,
    omega_rad_s: &[f64],
) -> Result<PlatoonAnalysis, FreqError> {
    check_eta(eta)?;
    check_omegas(omega_rad_s)?;
    let mut hdv = Vec::new();
    let mut cav = Vec::new();
    // Index into `hdv` of the chain's HDVs, and the chain's CAV gains.
    let mut chain_cav: Option<(usize, LinearGains)> = None;
    let mut chain_open = false;
    let mut chain_hdv_index = Vec::new();
    // `ln|T_i|` rows of every HDV, kept for the counts (the same numbers the gain search uses).
    let mut ln_rows = Vec::new();
    for v in vehicles {
        let g = &v.gains;
        check_gains(g).map_err(|e| e.for_vehicle(v.vehicle))?;
        match v.kind {
            VehicleKind::Hdv => {
                if chain_open {
                    chain_hdv_index.push(hdv.len());
                }
                let (h, ln_row) = analyze_hdv(v.vehicle, g, omega_rad_s)?;
                hdv.push(h);
                ln_rows.push(ln_row);
            }
            VehicleKind::Cav => {
                if chain_cav.is_none() {
                    chain_cav = Some((v.vehicle, *g));
                    chain_open = true;
                } else {
                    chain_open = false;
                }
                cav.push(analyze_cav(v.vehicle, g, omega_rad_s));
            }
        }
    }
    let mut out = PlatoonAnalysis {
        omega_rad_s: omega_rad_s.to_vec(),
        eta,
        chain_cav: chain_cav.map(|(n, _)| n),
        chain_hdvs: chain_hdv_index.iter().map(|&i| hdv[i].vehicle).collect(),
        omega_bar_rad_s: hdv
            .iter()
            .fold(0.0_f64, |a, h| a.max(h.omega_critical_rad_s)),
        n_stable: None,
        n_safe: None,
        n_star_by_omega: None,
        n_stable_min: None,
        n_safe_min: None,
        n_star: None,
        n_stable_frac_min: None,
        n_safe_frac_min: None,
        omega_limit_stable_rad_s: None,
        omega_limit_safe_rad_s: None,
        omega_limit_rad_s: None,
        hdv: Vec::new(),
        cav: Vec::new(),
    };
    if let Some((_, g)) = chain_cav {
        let ln_t: Vec<Vec<f64>> = chain_hdv_index
            .iter()
            .map(|&i| std::mem::take(&mut ln_rows[i]))
            .collect();
        let omega_c = chain_hdv_index
            .iter()
            .map(|&i| hdv[i].omega_critical_rad_s)
            .collect();
        let (ln_ta, ln_1mta) = cav_rows(&g, omega_rad_s);
        out.set_counts(counts_from_logs(
            omega_rad_s,
            &ln_ta,
            &ln_1mta,
            &ln_t,
            omega_c,
            eta,
        ));
    }
    out.hdv = hdv;
    out.cav = cav;
    Ok(out)
}

fn analyze_hdv(
    vehicle: usize,
    g: &LinearGains,
    omega_rad_s: &[f64],
) -> Result<(HdvAnalysis, Vec<f64>), FreqError> {
    let crit = critical_frequency(g).map_err(|e| e.for_vehicle(vehicle))?;
    let bound = eq25_bound(g);
    let ln_row = ln_abs_t_row(g, omega_rad_s);
    let abs_t: Vec<f64> = ln_row.iter().map(|l| l.exp()).collect();
    let (mut abs_t_peak, mut omega_peak_rad_s) = (f64::NEG_INFINITY, omega_rad_s[0]);
    for (&a, &w) in abs_t.iter().zip(omega_rad_s) {
        if a > abs_t_peak {
            abs_t_peak = a;
            omega_peak_rad_s = w;
        }
    }
    let h = HdvAnalysis {
        vehicle,
        k1: g.k1,
        k2: g.k2,
        k3: g.k3,
        lambda2_s: g.lambda2_s,
        tau_s: g.tau_s,
        ka: g.ka,
        omega_critical_rad_s: crit.omega_critical_rad_s,
        omega_eq25_rad_s: bound.omega_rad_s,
        omega_eq25_status: bound.status,
        unstable_bands_rad_s: crit.unstable_bands_rad_s,
        abs_t,
        abs_t_peak,
        omega_peak_rad_s,
    };
    Ok((h, ln_row))
}

fn analyze_cav(vehicle: usize, g: &LinearGains, omega_rad_s: &[f64]) -> CavAnalysis {
    let (ln_ta, ln_1mta) = cav_rows(g, omega_rad_s);
    CavAnalysis {
        vehicle,
        k1: g.k1,
        k2: g.k2,
        k3: g.k3,
        lambda2_s: g.lambda2_s,
        tau_s: g.tau_s,
        ka: g.ka,
        abs_t: ln_ta.into_iter().map(f64::exp).collect(),
        abs_one_minus_t: ln_1mta.into_iter().map(f64::exp).collect(),
        feasible: is_feasible(g),
        eq39_lhs: eq39_lhs(g),
    }
}
