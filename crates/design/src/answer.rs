//! The answer of a design: what the frequency domain picks, the safe candidate with the best
//! frequency-domain margin, or — when no candidate is safe — the constraint that binds and
//! the candidate that came closest.
//!
//! - `frequency_best`: the triple `stopgo optimize` picks on the same grid (the largest n*,
//!   ties to the largest fractional n*), with its battery verdict;
//! - `safe_best`: among the safe candidates at the smallest CAV share that has any, the one
//!   with the largest n*, then fractional n*, then the first in grid order (k1 slowest);
//! - otherwise `least_unsafe`: the candidate with the fewest disturbances with a collision,
//!   then the fewest collided runs, then the largest least gap; and `binding_constraint`:
//!   `gain_range` when it lies on an end of a gain axis (the safe gains may lie beyond),
//!   else `cav_share` when it is at the largest share asked for (more CAVs may do), else
//!   `policy_spacing` (no gains in the range keep the gap the spacing policy λ2, λ3 gives:
//!   a longer time headway or standstill gap is needed).

use serde::Serialize;

use crate::candidate::GainGrid;
use crate::design::CandidateResult;

/// A candidate named in the answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pick {
    pub candidate: usize,
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penetration: Option<f64>,
    pub n_star: i32,
    pub n_star_frac: f64,
    pub string_stable: bool,
    pub safe: bool,
    /// The disturbances it fails, with the thresholds broken.
    pub fails: Vec<(String, Vec<&'static str>)>,
}

/// Why no candidate is safe.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Binding {
    /// `gain_range`, `cav_share` or `policy_spacing`.
    pub constraint: &'static str,
    pub reason: String,
}

/// The answer (module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Answer {
    pub frequency_best: Option<Pick>,
    pub safe_best: Option<Pick>,
    pub safe_candidates: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub binding_constraint: Option<Binding>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub least_unsafe: Option<Pick>,
}

fn pick(r: &CandidateResult) -> Pick {
    let c = &r.candidate;
    Pick {
        candidate: c.id,
        k1: c.k1,
        k2: c.k2,
        k3: c.k3,
        penetration: c.penetration,
        n_star: c.frequency.n_star,
        n_star_frac: c.frequency.n_star_frac,
        string_stable: c.frequency.string_stable,
        safe: r.safe,
        fails: r
            .battery
            .iter()
            .filter(|b| !b.safe)
            .map(|b| (b.disturbance.clone(), b.violations.clone()))
            .collect(),
    }
}

/// Whether `x` is an end of `axis` that bounds the search (a lower end at 0 bounds the gains
/// themselves, not the grid).
fn on_edge(x: f64, axis: &[f64]) -> bool {
    if axis.len() < 2 {
        return false;
    }
    let (lo, hi) = (axis[0], axis[axis.len() - 1]);
    x == hi || (x == lo && lo != 0.0)
}

/// The answer of `candidates` from `grid` at `shares`.
pub fn answer(candidates: &[CandidateResult], grid: &GainGrid, shares: &[f64]) -> Answer {
    let frequency_best = candidates
        .iter()
        .find(|r| r.candidate.frequency_best)
        .map(pick);
    let safe: Vec<&CandidateResult> = candidates
        .iter()
        .filter(|r| r.safe && r.candidate.screened_in)
        .collect();
    let least_share = safe
        .iter()
        .filter_map(|r| r.candidate.penetration)
        .fold(None, |m: Option<f64>, p| Some(m.map_or(p, |m| m.min(p))));
    let safe_best = safe
        .iter()
        .filter(|r| r.candidate.penetration == least_share)
        .fold(None, |best: Option<&&CandidateResult>, r| match best {
            Some(b)
                if (
                    b.candidate.frequency.n_star,
                    b.candidate.frequency.n_star_frac,
                ) >= (
                    r.candidate.frequency.n_star,
                    r.candidate.frequency.n_star_frac,
                ) =>
            {
                Some(b)
            }
            _ => Some(r),
        })
        .map(|r| pick(r));
    if safe_best.is_some() {
        return Answer {
            frequency_best,
            safe_best,
            safe_candidates: safe.len(),
            binding_constraint: None,
            least_unsafe: None,
        };
    }
    let score = |r: &CandidateResult| {
        let collided_disturbances = r.battery.iter().filter(|b| b.collided_runs > 0).count();
        let collided: usize = r.battery.iter().map(|b| b.collided_runs).sum();
        let gap = r
            .battery
            .iter()
            .filter_map(|b| b.min_gap_m)
            .fold(f64::INFINITY, f64::min);
        (collided_disturbances, collided, -gap)
    };
    let least = candidates
        .iter()
        .fold(None, |best: Option<&CandidateResult>, r| match best {
            Some(b) if score(b).partial_cmp(&score(r)) != Some(std::cmp::Ordering::Greater) => {
                Some(b)
            }
            _ => Some(r),
        });
    let binding = least.map(|r| {
        let c = &r.candidate;
        let edges: Vec<String> = [
            ("k1", c.k1, &grid.k1),
            ("k2", c.k2, &grid.k2),
            ("k3", c.k3, &grid.k3),
        ]
        .into_iter()
        .filter(|(_, x, axis)| on_edge(*x, axis))
        .map(|(n, x, _)| format!("{n} = {x}"))
        .collect();
        let top_share = shares
            .iter()
            .copied()
            .fold(None, |m: Option<f64>, p| Some(m.map_or(p, |m| m.max(p))));
        if !edges.is_empty() {
            Binding {
                constraint: "gain_range",
                reason: format!(
                    "the least unsafe candidate lies on the end of the gain range ({}): widen it",
                    edges.join(", ")
                ),
            }
        } else if c.penetration.is_some() && c.penetration == top_share && top_share < Some(1.0) {
            Binding {
                constraint: "cav_share",
                reason: format!(
                    "the least unsafe candidate has the largest CAV share asked for ({}): more \
                     CAVs may be needed",
                    c.penetration.unwrap_or(0.0)
                ),
            }
        } else {
            Binding {
                constraint: "policy_spacing",
                reason: "no gains inside the range and no CAV share asked for keep every run \
                         safe: the spacing policy (λ2, λ3) leaves too small a gap"
                    .into(),
            }
        }
    });
    Answer {
        frequency_best,
        safe_best: None,
        safe_candidates: 0,
        binding_constraint: binding,
        least_unsafe: least.map(pick),
    }
}
