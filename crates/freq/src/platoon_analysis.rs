//! The whole frequency-domain prediction for a platoon: the `analyze --json` document of
//! docs/format.md §5.
//!
//! The caller lists the followers in platoon order with their vehicle numbers and kinds.
//! Every HDV gets its `|T|`, exact `ω_c` and eq. 25 bound; every CAV its `|T_A|`, `|1 − T_A|`
//! and feasibility; every vehicle the stability of its own loop (docs/model.md §5b).
//!
//! A *chain* is a CAV and the HDVs that follow it up to the next CAV or the end; every CAV
//! with at least one HDV behind it has one, in `chains`. The top-level counts `n_*` are those
//! of the *first* CAV's chain (the paper's one-CAV platoon), kept at every grid frequency;
//! `ω̄` is the maximum `ω_c` over that chain's HDVs, or over all HDVs when there is no chain.
//! Without a chain (no CAV, or a CAV followed directly by another) the count fields are
//! `null`. A chain with a locally unstable vehicle has
//! no steady state for its `|T|` to describe: its counts are `null` and `counts_null_reason`
//! says which vehicle and why. A ring is the caller's to unroll: the list is read as an open
//! chain.

use crate::chain_counts::{check_eta, counts_from_logs, log_rows, ChainCounts, ChainLogs};
use crate::critical_frequency::critical_frequency;
use crate::eq25_bound::{eq25_bound, Eq25Status};
use crate::feasibility::{eq39_lhs, is_feasible};
use crate::frequency_grid::check_omegas;
use crate::gains_check::check_gains;
use crate::local_stability::{local_stability, LocalStability};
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
    /// Vehicle number (docs/format.md §2), copied to the output.
    pub vehicle: usize,
    /// HDV or CAV.
    pub kind: VehicleKind,
    /// Linearised gains (docs/model.md §4); `gains.tau_s` is the age of the vehicle's own inputs.
    pub gains: LinearGains,
    /// Age of the predecessor's data, s: `gains.tau_s` for a human driver; a CAV whose V2V
    /// data is older than its own sensors' (`comm_delay_s`) has `gains.tau_s = 0` and this.
    pub predecessor_delay_s: f64,
}

impl PlatoonVehicle {
    /// A follower with one delay on every input.
    pub fn new(vehicle: usize, kind: VehicleKind, gains: LinearGains) -> Self {
        Self {
            vehicle,
            kind,
            gains,
            predecessor_delay_s: gains.tau_s,
        }
    }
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
    /// The driver's own loop with its reaction delay (docs/model.md §5b).
    pub local_stability: LocalStability,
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
    /// Delay of the CAV's own inputs, s (0 when only its V2V data is late).
    pub tau_s: f64,
    /// Age of the predecessor's data (communication delay), s.
    pub predecessor_delay_s: f64,
    /// Acceleration feed-forward (CACC).
    pub ka: f64,
    /// The CAV's own loop (docs/model.md §5b): its gains with the delay of its own inputs.
    pub local_stability: LocalStability,
    /// `|T_A(jω)|`.
    pub abs_t: Vec<f64>,
    /// `|1 − T_A(jω)|`.
    pub abs_one_minus_t: Vec<f64>,
    /// Eq. 39 + eq. 40 (see [`is_feasible`]).
    pub feasible: bool,
    /// `K_A² − k3² − 2k1`, the left side of eq. 39.
    pub eq39_lhs: f64,
}

/// The counts of one chain (docs/format.md §7 `chains`): `null` when a vehicle of the chain is
/// locally unstable (`counts_null_reason`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainAnalysis {
    /// Vehicle number of the chain's CAV.
    pub cav: usize,
    /// Vehicle numbers of the HDVs behind it, in order.
    pub hdvs: Vec<usize>,
    /// `max ω_c` over the chain's HDVs, rad/s.
    pub omega_bar_rad_s: f64,
    /// `min_{ω<ω̄} n_stable`.
    pub n_stable_min: Option<i32>,
    /// `min_{ω<ω̄} n_safe` (eq. 36).
    pub n_safe_min: Option<i32>,
    /// `min(n_stable_min, n_safe_min)`.
    pub n_star: Option<i32>,
    /// `min_{ω<ω̄} n_safe_spacing` (the order-true spacing count, docs/model.md §5b).
    pub n_safe_spacing_min: Option<i32>,
    /// Why the counts are `null`, if they are.
    pub counts_null_reason: Option<String>,
}

/// The `analyze --json` document (docs/format.md §5, with additions).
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
    /// `n_safe_spacing(ω)` at every grid frequency: the order-true spacing count of
    /// docs/model.md §5b (each vehicle's own spacing deviation within `η`).
    pub n_safe_spacing: Option<Vec<i32>>,
    /// Minimum of `n_safe_spacing` over `ω < ω̄`.
    pub n_safe_spacing_min: Option<i32>,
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
    /// Why the first chain's counts are `null` while it exists (a locally unstable vehicle).
    pub counts_null_reason: Option<String>,
    /// Every CAV with HDVs behind it, in platoon order.
    pub chains: Vec<ChainAnalysis>,
    /// Vehicle numbers of every locally unstable follower, in platoon order.
    pub locally_unstable: Vec<usize>,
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
        self.n_safe_spacing_min = Some(c.n_safe_spacing_min);
        self.n_safe_spacing = Some(c.n_safe_spacing);
    }
}

/// Why a chain's counts mean nothing: its first locally unstable vehicle.
fn instability_reason(vehicle: usize, kind: VehicleKind, tau_s: f64, s: &LocalStability) -> String {
    let what = match kind {
        VehicleKind::Hdv => "its reaction delay",
        VehicleKind::Cav => "the delay of its own inputs",
    };
    match s.critical_delay_s {
        Some(c) if c > 0.0 => format!(
            "vehicle {vehicle} ({}) is locally unstable: {what} {tau_s} s is not below its \
             critical delay {c:.4} s, so no |T| of this chain describes a steady state",
            kind_name(kind)
        ),
        _ => format!(
            "vehicle {vehicle} ({}) is locally unstable even without delay, so no |T| of this \
             chain describes a steady state",
            kind_name(kind)
        ),
    }
}

fn kind_name(kind: VehicleKind) -> &'static str {
    match kind {
        VehicleKind::Hdv => "hdv",
        VehicleKind::Cav => "cav",
    }
}

/// Per-vehicle results kept for the chains.
struct Rows {
    vehicle: usize,
    kind: VehicleKind,
    tau_s: f64,
    stability: LocalStability,
    omega_critical_rad_s: f64,
    ln_t: Vec<f64>,
    ln_1mt: Vec<f64>,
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
    let mut rows = Vec::with_capacity(vehicles.len());
    for v in vehicles {
        let g = &v.gains;
        check_gains(g).map_err(|e| e.for_vehicle(v.vehicle))?;
        let (ln_t, ln_1mt) = log_rows(g, v.predecessor_delay_s, omega_rad_s);
        let stability = local_stability(g);
        let omega_critical_rad_s = match v.kind {
            VehicleKind::Hdv => {
                let h = analyze_hdv(v, &ln_t, stability, omega_rad_s)?;
                let w = h.omega_critical_rad_s;
                hdv.push(h);
                w
            }
            VehicleKind::Cav => {
                cav.push(analyze_cav(v, &ln_t, &ln_1mt, stability));
                0.0
            }
        };
        rows.push(Rows {
            vehicle: v.vehicle,
            kind: v.kind,
            tau_s: g.tau_s,
            stability,
            omega_critical_rad_s,
            ln_t,
            ln_1mt,
        });
    }
    let mut out = PlatoonAnalysis {
        omega_rad_s: omega_rad_s.to_vec(),
        eta,
        chain_cav: None,
        chain_hdvs: Vec::new(),
        omega_bar_rad_s: hdv
            .iter()
            .fold(0.0_f64, |a, h| a.max(h.omega_critical_rad_s)),
        n_stable: None,
        n_safe: None,
        n_star_by_omega: None,
        n_stable_min: None,
        n_safe_min: None,
        n_safe_spacing: None,
        n_safe_spacing_min: None,
        n_star: None,
        n_stable_frac_min: None,
        n_safe_frac_min: None,
        omega_limit_stable_rad_s: None,
        omega_limit_safe_rad_s: None,
        omega_limit_rad_s: None,
        counts_null_reason: None,
        chains: Vec::new(),
        locally_unstable: rows
            .iter()
            .filter(|r| !r.stability.stable)
            .map(|r| r.vehicle)
            .collect(),
        hdv,
        cav,
    };
    let mut first = true;
    for (at, r) in rows.iter().enumerate() {
        if r.kind != VehicleKind::Cav {
            continue;
        }
        let behind: Vec<&Rows> = rows[at + 1..]
            .iter()
            .take_while(|h| h.kind == VehicleKind::Hdv)
            .collect();
        // The paper's chain is the first CAV's, even when no HDV follows it.
        if first {
            out.chain_cav = Some(r.vehicle);
            out.chain_hdvs = behind.iter().map(|h| h.vehicle).collect();
        }
        let counts = if behind.is_empty() {
            None
        } else {
            Some(chain_of(r, &behind, omega_rad_s, eta))
        };
        let reason = std::iter::once(r)
            .chain(behind.iter().copied())
            .find(|v| !v.stability.stable)
            .map(|v| instability_reason(v.vehicle, v.kind, v.tau_s, &v.stability));
        if let Some(c) = &counts {
            let valid = reason.is_none();
            out.chains.push(ChainAnalysis {
                cav: r.vehicle,
                hdvs: behind.iter().map(|h| h.vehicle).collect(),
                omega_bar_rad_s: c.omega_bar_rad_s,
                n_stable_min: valid.then_some(c.n_stable_min),
                n_safe_min: valid.then_some(c.n_safe_min),
                n_star: valid.then_some(c.n_star),
                n_safe_spacing_min: valid.then_some(c.n_safe_spacing_min),
                counts_null_reason: reason.clone(),
            });
        }
        if first {
            match (counts, reason) {
                (Some(c), None) => out.set_counts(c),
                (Some(c), Some(why)) => {
                    out.omega_bar_rad_s = c.omega_bar_rad_s;
                    out.counts_null_reason = Some(why);
                }
                (None, _) => {
                    out.counts_null_reason = Some(format!(
                        "the first CAV (vehicle {}) has no HDV behind it: its chain is empty",
                        r.vehicle
                    ));
                }
            }
        }
        first = false;
    }
    Ok(out)
}

/// The counts of the CAV `cav` and the HDVs `behind` it.
fn chain_of(cav: &Rows, behind: &[&Rows], omega_rad_s: &[f64], eta: f64) -> ChainCounts {
    let logs = ChainLogs {
        ln_ta: &cav.ln_t,
        ln_1mta: &cav.ln_1mt,
        ln_t: behind.iter().map(|h| h.ln_t.as_slice()).collect(),
        ln_1mt: behind.iter().map(|h| h.ln_1mt.as_slice()).collect(),
    };
    let omega_c = behind.iter().map(|h| h.omega_critical_rad_s).collect();
    counts_from_logs(omega_rad_s, &logs, omega_c, eta)
}

fn analyze_hdv(
    v: &PlatoonVehicle,
    ln_row: &[f64],
    local_stability: LocalStability,
    omega_rad_s: &[f64],
) -> Result<HdvAnalysis, FreqError> {
    let g = &v.gains;
    let crit = critical_frequency(g).map_err(|e| e.for_vehicle(v.vehicle))?;
    let bound = eq25_bound(g);
    let abs_t: Vec<f64> = ln_row.iter().map(|l| l.exp()).collect();
    let (mut abs_t_peak, mut omega_peak_rad_s) = (f64::NEG_INFINITY, omega_rad_s[0]);
    for (&a, &w) in abs_t.iter().zip(omega_rad_s) {
        if a > abs_t_peak {
            abs_t_peak = a;
            omega_peak_rad_s = w;
        }
    }
    Ok(HdvAnalysis {
        vehicle: v.vehicle,
        k1: g.k1,
        k2: g.k2,
        k3: g.k3,
        lambda2_s: g.lambda2_s,
        tau_s: g.tau_s,
        ka: g.ka,
        local_stability,
        omega_critical_rad_s: crit.omega_critical_rad_s,
        omega_eq25_rad_s: bound.omega_rad_s,
        omega_eq25_status: bound.status,
        unstable_bands_rad_s: crit.unstable_bands_rad_s,
        abs_t,
        abs_t_peak,
        omega_peak_rad_s,
    })
}

fn analyze_cav(
    v: &PlatoonVehicle,
    ln_ta: &[f64],
    ln_1mta: &[f64],
    local_stability: LocalStability,
) -> CavAnalysis {
    let g = &v.gains;
    CavAnalysis {
        vehicle: v.vehicle,
        k1: g.k1,
        k2: g.k2,
        k3: g.k3,
        lambda2_s: g.lambda2_s,
        tau_s: g.tau_s,
        predecessor_delay_s: v.predecessor_delay_s,
        ka: g.ka,
        local_stability,
        abs_t: ln_ta.iter().map(|l| l.exp()).collect(),
        abs_one_minus_t: ln_1mta.iter().map(|l| l.exp()).collect(),
        feasible: is_feasible(g),
        eq39_lhs: eq39_lhs(g),
    }
}
