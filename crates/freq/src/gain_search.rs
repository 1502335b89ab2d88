//! The gain search of the paper's section 4 (Fig. 2): maximise `n* = min(n_stable, n_safe)`
//! of the first CAV over a grid of `(k1, k2, k3)` subject to eq. 39–40.
//!
//! The HDVs do not depend on the CAV's gains, so their cumulative log-magnitudes (and their
//! running maxima) are computed once, only at the window frequencies `ω < ω̄`; each triple
//! then costs one complex evaluation of `T_A` and two binary searches per frequency.
//! Triples are scored in parallel (rayon).
//!
//! - An infeasible triple (eq. 39 or eq. 40 fails, see [`is_feasible`]) is not evaluated and
//!   scores −2 in `n_stable`, `n_safe` and `n_star` alike; so does a triple whose own loop is
//!   unstable at the CAV's delay and actuator lag ([`local_stability()`], docs/model.md §5b: a CAV
//!   with `tau_s > 0` and large gains, or a lag with `K_A ≤ τ_a k1`), counted apart in
//!   `unstable_triples`. With a lag, feasibility is `sup_ω |T_A| ≤ 1` by the exact scan
//!   instead of eq. 39 ([`is_feasible`]).
//! - `best` is the triple with the largest `n_star`; ties go to the largest fractional `n*`
//!   (`min` of the two fractional minima: the continuous margin behind the integer count),
//!   then to the first in index order (`k1` slowest, `k3` fastest). `None` when no triple is
//!   feasible. The integer optimum is rarely unique: `ties_at_best` counts the triples that
//!   reach it, and `best_on_edge` names each axis whose end (other than a lower end at 0, the
//!   bound of the gains themselves) holds the best point: the optimum may lie beyond the grid.

use crate::chain_counts::check_eta;
use crate::critical_frequency::critical_frequency;
use crate::feasibility::is_feasible;
use crate::frequency_grid::check_omegas;
use crate::gain_range::check_gain_grid;
use crate::gains_check::check_gains;
use crate::local_stability::local_stability;
use crate::prefix_count::{count_from_running_max, fractional, running_max};
use crate::transfer_function::{delay_factor, Parts};
use crate::{Complex, FreqError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use stopgo_model::LinearGains;

/// What to search.
#[derive(Debug, Clone, Copy)]
pub struct GainSearchInput<'a> {
    /// The HDVs behind the CAV, in order.
    pub hdvs: &'a [LinearGains],
    /// The CAV: its `lambda2_s`, `tau_s`, `ka` and `actuator_lag_s` are kept, `k1`, `k2`,
    /// `k3` are searched.
    pub cav: LinearGains,
    /// Spacing budget `η`.
    pub eta: f64,
    /// Frequency grid, rad/s.
    pub omega_rad_s: &'a [f64],
    /// Values of `k1`, 1/s².
    pub k1: &'a [f64],
    /// Values of `k2`, 1/s.
    pub k2: &'a [f64],
    /// Values of `k3`, 1/s.
    pub k3: &'a [f64],
}

/// The best triple.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BestGains {
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Own-speed gain, 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Its `n*`.
    pub n_star: i32,
    /// Its `n_stable` minimum.
    pub n_stable: i32,
    /// Its `n_safe` minimum.
    pub n_safe: i32,
    /// Its fractional `n*` (the tie-break).
    pub n_star_frac: f64,
    /// `[i1, i2, i3]` into the axes.
    pub index: [usize; 3],
}

/// The `optimize --json` document (docs/format.md §5, with additions); cubes indexed
/// `[i1][i2][i3]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GainSearchResult {
    /// `k1` axis.
    pub k1: Vec<f64>,
    /// `k2` axis.
    pub k2: Vec<f64>,
    /// `k3` axis.
    pub k3: Vec<f64>,
    /// `min_{ω<ω̄} n_stable` per triple (−2 when infeasible).
    pub n_stable: Vec<Vec<Vec<i32>>>,
    /// `min_{ω<ω̄} n_safe` per triple (−2 when infeasible).
    pub n_safe: Vec<Vec<Vec<i32>>>,
    /// `n*` per triple (−2 when infeasible).
    pub n_star: Vec<Vec<Vec<i32>>>,
    /// Best triple (module docs for the tie rule).
    pub best: Option<BestGains>,
    /// `ω̄` of the HDVs, rad/s.
    pub omega_bar_rad_s: f64,
    /// `η` used.
    pub eta: f64,
    /// The CAV's fixed time gap, s.
    pub lambda2_s: f64,
    /// Triples refused by eq. 39–40.
    pub infeasible_triples: u64,
    /// Feasible triples refused because the CAV's own loop is unstable at its delay.
    pub unstable_triples: u64,
    /// Triples whose `n_star` equals the best's.
    pub ties_at_best: u64,
    /// Of those, the ones with `k1 = 0`.
    pub ties_at_best_k1_zero: u64,
    /// How `best` is chosen among the ties.
    pub tie_break: String,
    /// Axis ends that hold the best point, e.g. `"k2 = 40 (upper end)"` (module docs).
    pub best_on_edge: Vec<String>,
}

/// The stated tie-break of [`GainSearchResult::tie_break`].
pub const TIE_BREAK: &str =
    "largest fractional n* (min of the fractional n_stable and n_safe minima), then the first \
     in index order (k1 slowest, k3 fastest)";

/// Score of one triple: its counts, or why it was not evaluated (the cubes hold −2 then).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Score {
    Counted {
        n_stable: i32,
        n_safe: i32,
        n_star_frac: f64,
    },
    /// Eq. 39–40 fail.
    Infeasible,
    /// The CAV's own loop is unstable at its delay.
    Unstable,
}

impl Score {
    fn n_stable(&self) -> i32 {
        match self {
            Score::Counted { n_stable, .. } => *n_stable,
            _ => -2,
        }
    }

    fn n_safe(&self) -> i32 {
        match self {
            Score::Counted { n_safe, .. } => *n_safe,
            _ => -2,
        }
    }

    fn n_star(&self) -> i32 {
        self.n_stable().min(self.n_safe())
    }
}

/// The HDV side, computed once: per window frequency, `cumulative[m] = Σ_{i≤m} ln|T_i|` and
/// its running maximum, rows of `stride = N + 1`.
struct Prepared {
    omega_rad_s: Vec<f64>,
    delay: Vec<Complex>,
    cumulative: Vec<f64>,
    running: Vec<f64>,
    stride: usize,
    ln_eta: f64,
    big_n: i32,
}

impl Prepared {
    fn new(input: &GainSearchInput, omega_bar: f64) -> Self {
        let omega_rad_s: Vec<f64> = input
            .omega_rad_s
            .iter()
            .copied()
            .filter(|&w| w < omega_bar)
            .collect();
        let stride = input.hdvs.len() + 1;
        let mut cumulative = Vec::with_capacity(omega_rad_s.len() * stride);
        let mut running = Vec::with_capacity(omega_rad_s.len() * stride);
        for &w in &omega_rad_s {
            let mut row = Vec::with_capacity(stride);
            row.push(0.0);
            let mut acc = 0.0;
            for g in input.hdvs {
                acc += Parts::new(g, w).ln_abs_t();
                row.push(acc);
            }
            running.extend(running_max(&row));
            cumulative.extend(row);
        }
        Self {
            delay: omega_rad_s
                .iter()
                .map(|&w| delay_factor(input.cav.tau_s, w))
                .collect(),
            omega_rad_s,
            cumulative,
            running,
            stride,
            ln_eta: input.eta.ln(),
            big_n: input.hdvs.len() as i32,
        }
    }

    fn score(&self, g: &LinearGains) -> Score {
        if !is_feasible(g) {
            return Score::Infeasible;
        }
        // Without delay or lag the loop s² + K s + k1 is stable once K > 0 (eq. 40), so only
        // a delayed or lagged CAV needs the crossing analysis.
        if (g.tau_s > 0.0 || g.actuator_lag_s > 0.0) && !local_stability(g).stable {
            return Score::Unstable;
        }
        let mut n_stable = self.big_n;
        let mut n_safe = self.big_n;
        let mut frac = self.big_n as f64;
        for (j, (&w, &delay)) in self.omega_rad_s.iter().zip(&self.delay).enumerate() {
            let p = Parts::with_delay(g, w, delay);
            let a = p.ln_abs_t();
            let b = p.ln_abs_one_minus_t() - self.ln_eta;
            let rows = j * self.stride..(j + 1) * self.stride;
            let run = &self.running[rows.clone()];
            let cum = &self.cumulative[rows];
            let ns = count_from_running_max(a, run);
            let ng = count_from_running_max(b, run);
            n_stable = n_stable.min(ns);
            n_safe = n_safe.min(ng);
            frac = frac.min(fractional(a, cum, ns)).min(fractional(b, cum, ng));
        }
        Score::Counted {
            n_stable,
            n_safe,
            n_star_frac: frac,
        }
    }
}

/// Run the search (module docs). `progress`, when given, is called with
/// `(triples done, triples in all)` from worker threads as rows of the grid complete.
/// A refused HDV is named in [`FreqError::Vehicle`] by its 1-based position behind the CAV.
pub fn gain_search(
    input: &GainSearchInput,
    progress: Option<&(dyn Fn(u64, u64) + Sync)>,
) -> Result<GainSearchResult, FreqError> {
    check_gains(&input.cav)?;
    check_eta(input.eta)?;
    check_omegas(input.omega_rad_s)?;
    for (name, axis) in [("k1", input.k1), ("k2", input.k2), ("k3", input.k3)] {
        if axis.is_empty() {
            return Err(FreqError::BadRange {
                text: name.to_string(),
                reason: "no values".to_string(),
            });
        }
        if let Some(&value) = axis.iter().find(|v| !v.is_finite()) {
            return Err(FreqError::NonFinite { field: name, value });
        }
    }
    // Before anything per triple is allocated.
    let total = check_gain_grid([input.k1.len(), input.k2.len(), input.k3.len()])? as u64;
    let mut omega_bar = 0.0_f64;
    for (i, g) in input.hdvs.iter().enumerate() {
        let c = critical_frequency(g).map_err(|e| e.for_vehicle(i + 1))?;
        omega_bar = omega_bar.max(c.omega_critical_rad_s);
    }
    let prepared = Prepared::new(input, omega_bar);
    let (n1, n2, n3) = (input.k1.len(), input.k2.len(), input.k3.len());
    let done = AtomicU64::new(0);
    let rows: Vec<Vec<Score>> = (0..n1 * n2)
        .into_par_iter()
        .map(|row| {
            let (i1, i2) = (row / n2, row % n2);
            let scores = input
                .k3
                .iter()
                .map(|&k3| {
                    prepared.score(&LinearGains {
                        k1: input.k1[i1],
                        k2: input.k2[i2],
                        k3,
                        ..input.cav
                    })
                })
                .collect();
            if let Some(report) = progress {
                let now = done.fetch_add(n3 as u64, Ordering::Relaxed) + n3 as u64;
                report(now, total);
            }
            scores
        })
        .collect();

    let mut best: Option<BestGains> = None;
    let (mut infeasible, mut unstable) = (0_u64, 0_u64);
    let cube = |pick: &dyn Fn(&Score) -> i32| -> Vec<Vec<Vec<i32>>> {
        (0..n1)
            .map(|i1| {
                (0..n2)
                    .map(|i2| rows[i1 * n2 + i2].iter().map(pick).collect())
                    .collect()
            })
            .collect()
    };
    for (row, scores) in rows.iter().enumerate() {
        let (i1, i2) = (row / n2, row % n2);
        for (i3, s) in scores.iter().enumerate() {
            let (n_stable, n_safe, n_star_frac) = match *s {
                Score::Counted {
                    n_stable,
                    n_safe,
                    n_star_frac,
                } => (n_stable, n_safe, n_star_frac),
                Score::Infeasible => {
                    infeasible += 1;
                    continue;
                }
                Score::Unstable => {
                    unstable += 1;
                    continue;
                }
            };
            let n_star = n_stable.min(n_safe);
            let better = match &best {
                None => true,
                Some(b) => n_star > b.n_star || (n_star == b.n_star && n_star_frac > b.n_star_frac),
            };
            if better {
                best = Some(BestGains {
                    k1: input.k1[i1],
                    k2: input.k2[i2],
                    k3: input.k3[i3],
                    n_star,
                    n_stable,
                    n_safe,
                    n_star_frac,
                    index: [i1, i2, i3],
                });
            }
        }
    }
    let (mut ties, mut ties_k1_zero) = (0_u64, 0_u64);
    if let Some(b) = &best {
        for (row, scores) in rows.iter().enumerate() {
            for s in scores {
                if matches!(s, Score::Counted { .. }) && s.n_star() == b.n_star {
                    ties += 1;
                    ties_k1_zero += u64::from(input.k1[row / n2] == 0.0);
                }
            }
        }
    }
    let best_on_edge = best.map_or_else(Vec::new, |b| {
        [("k1", input.k1), ("k2", input.k2), ("k3", input.k3)]
            .iter()
            .zip(b.index)
            .filter_map(|(&(name, axis), i)| edge(name, axis, i))
            .collect()
    });
    Ok(GainSearchResult {
        k1: input.k1.to_vec(),
        k2: input.k2.to_vec(),
        k3: input.k3.to_vec(),
        n_stable: cube(&Score::n_stable),
        n_safe: cube(&Score::n_safe),
        n_star: cube(&Score::n_star),
        best,
        omega_bar_rad_s: omega_bar,
        eta: input.eta,
        lambda2_s: input.cav.lambda2_s,
        infeasible_triples: infeasible,
        unstable_triples: unstable,
        ties_at_best: ties,
        ties_at_best_k1_zero: ties_k1_zero,
        tie_break: TIE_BREAK.to_string(),
        best_on_edge,
    })
}

/// `"k2 = 40 (upper end)"` when index `i` is an end of a searched axis (more than one value)
/// that is not a lower end at 0.
fn edge(name: &str, axis: &[f64], i: usize) -> Option<String> {
    let (lo, hi) = axis
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    let x = axis[i];
    if axis.len() < 2 || lo == hi {
        return None;
    }
    if x == hi {
        Some(format!("{name} = {x} (upper end)"))
    } else if x == lo && x != 0.0 {
        Some(format!("{name} = {x} (lower end)"))
    } else {
        None
    }
}
