//! One candidate on one disturbance over the seeds: its runs reduced to what decides safety.

use serde::Serialize;
use stopgo_ensemble::{wilson95, CollisionProbability};

use crate::run_row::RunRow;

/// When a candidate is safe (defaults in docs/design.md; flags of `stopgo design`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Thresholds {
    /// The least bumper-to-bumper gap any run may reach, m.
    pub min_gap_m: f64,
    /// The largest deceleration rate to avoid a crash (DRAC) any run may need, m/s².
    pub max_drac_mps2: f64,
    /// The longest time exposed to a TTC below the scenario's threshold in one run, s.
    pub max_tet_s: f64,
}

impl Default for Thresholds {
    fn default() -> Self {
        Thresholds {
            min_gap_m: 2.0,
            max_drac_mps2: 3.35,
            max_tet_s: 10.0,
        }
    }
}

/// One candidate's results on one disturbance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    pub disturbance: String,
    pub runs: usize,
    pub collided_runs: usize,
    pub collision_probability: CollisionProbability,
    /// The least min gap over the runs, m (null without a follower gap).
    pub min_gap_m: Option<f64>,
    /// The 5th percentile of the runs' min gaps, m.
    pub min_gap_p5_m: Option<f64>,
    pub max_drac_mps2: Option<f64>,
    /// The longest TET of a run, s.
    pub max_tet_s: f64,
    /// The largest late amplification over the runs that reached the late window.
    pub late_amplification: Option<f64>,
    /// The first collision (smallest seed), s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_collision_t_s: Option<f64>,
    /// Thresholds broken: `collision`, `min_gap`, `drac`, `tet`.
    pub violations: Vec<&'static str>,
    pub safe: bool,
}

/// The p-quantile of `x` (sorted in place): linear between order statistics, as the
/// ensemble's spreads are.
pub fn quantile(x: &mut [f64], p: f64) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    x.sort_by(f64::total_cmp);
    let h = (x.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    Some(match x.get(lo + 1) {
        Some(&next) => x[lo] + (h - lo as f64) * (next - x[lo]),
        None => x[lo],
    })
}

fn max_of(x: impl Iterator<Item = f64>) -> Option<f64> {
    x.fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

impl Cell {
    /// The cell of `rows` (one candidate, one disturbance, any order of seeds).
    pub fn of(disturbance: &str, rows: &[&RunRow], t: &Thresholds) -> Cell {
        let runs = rows.len();
        let collided_runs = rows.iter().filter(|r| r.collided).count();
        let mut gaps: Vec<f64> = rows.iter().filter_map(|r| r.min_gap_m).collect();
        let min_gap_m = max_of(gaps.iter().map(|g| -g)).map(|g| -g);
        let min_gap_p5_m = quantile(&mut gaps, 0.05);
        let max_drac_mps2 = max_of(rows.iter().filter_map(|r| r.max_drac_mps2));
        let max_tet_s = max_of(rows.iter().map(|r| r.tet_s)).unwrap_or(0.0);
        let late_amplification = max_of(rows.iter().filter_map(|r| r.late_amplification));
        let first_collision_t_s = rows
            .iter()
            .filter(|r| r.collided)
            .min_by_key(|r| r.seed)
            .map(|r| r.t_end_s);
        let mut violations = Vec::new();
        if collided_runs > 0 {
            violations.push("collision");
        }
        if min_gap_m.is_some_and(|g| g < t.min_gap_m) {
            violations.push("min_gap");
        }
        if max_drac_mps2.is_some_and(|d| d > t.max_drac_mps2) {
            violations.push("drac");
        }
        if max_tet_s > t.max_tet_s {
            violations.push("tet");
        }
        Cell {
            disturbance: disturbance.to_string(),
            runs,
            collided_runs,
            collision_probability: CollisionProbability {
                estimate: if runs == 0 {
                    0.0
                } else {
                    collided_runs as f64 / runs as f64
                },
                wilson95: wilson95(collided_runs, runs).unwrap_or([0.0, 1.0]),
            },
            min_gap_m,
            min_gap_p5_m,
            max_drac_mps2,
            max_tet_s,
            late_amplification,
            first_collision_t_s,
            safe: violations.is_empty() && runs > 0,
            violations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: u64, collided: bool, gap: f64, drac: f64, tet: f64) -> RunRow {
        RunRow {
            run: seed as usize,
            candidate: 0,
            disturbance: 0,
            seed,
            collided,
            min_gap_m: Some(gap),
            max_drac_mps2: Some(drac),
            tet_s: tet,
            late_amplification: Some(0.1),
            end: if collided { "collision" } else { "completed" }.into(),
            t_end_s: if collided { 20.0 + seed as f64 } else { 100.0 },
            vehicle_steps: 10,
        }
    }

    #[test]
    fn a_cell_names_every_threshold_it_breaks() {
        let t = Thresholds::default();
        let rows: Vec<RunRow> = (0..20)
            .map(|s| row(s, false, 5.0 + s as f64, 1.0, 0.0))
            .collect();
        let refs: Vec<&RunRow> = rows.iter().collect();
        let c = Cell::of("brake", &refs, &t);
        assert!(c.safe && c.violations.is_empty());
        assert_eq!(c.min_gap_m, Some(5.0));
        // Definition 7: h = 19 · 0.05 = 0.95 between the two least gaps 5 and 6.
        assert!((c.min_gap_p5_m.unwrap() - 5.95).abs() < 1e-12);
        assert_eq!(c.collision_probability.wilson95[0], 0.0);

        let mut rows = rows;
        rows[3] = row(3, true, -0.1, 9.0, 12.0);
        rows[7] = row(7, true, -0.2, 2.0, 0.0);
        let refs: Vec<&RunRow> = rows.iter().collect();
        let c = Cell::of("brake", &refs, &t);
        assert!(!c.safe);
        assert_eq!(c.violations, ["collision", "min_gap", "drac", "tet"]);
        assert_eq!(c.collided_runs, 2);
        assert_eq!(c.first_collision_t_s, Some(23.0));
        assert_eq!(c.collision_probability.wilson95, wilson95(2, 20).unwrap());
    }
}
