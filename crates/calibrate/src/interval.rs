//! 95 % intervals of the fitted parameters and the verdict on which ones the data pin.
//!
//! The interval is the first-order block bootstrap: with `J` the sensitivity of the simulated
//! series to the parameters at the optimum (central differences) and `r` the residuals, a
//! bootstrap over contiguous time blocks of the least-squares fit has, to first order, the
//! covariance `A⁻¹ M A⁻¹` with `A = JᵀJ` and `M = Σ_b g_b g_bᵀ`, `g_b = Σ_{t∈b} J_t r_t` (the
//! blocks keep the residuals' correlation in time, which a white-noise formula would ignore).
//! A floor on the residual (a measurement is never better than [`NOISE_FLOOR`]) keeps a
//! noise-free record from claiming infinitely narrow intervals.
//!
//! A parameter is *not identified* when its interval covers a large part of its search range
//! or is wider than the value itself: the objective is nearly flat along it (v0 in a record
//! that never reaches free flow), often because another parameter makes up for it (the
//! strongest such correlation is named).

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

use crate::follower::simulated_track;
use crate::objective::Objective;
use crate::record::FollowerRecord;
use crate::space::Space;

/// The smallest residual, m or m/s, the intervals assume (centimetre-level positioning).
pub const NOISE_FLOOR: f64 = 0.01;

/// z of a two-sided 95 % normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// One parameter's interval and verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamInterval {
    /// The interval, clipped to the search range.
    pub lo: f64,
    pub hi: f64,
    /// Half its width before clipping (infinite when the data say nothing about it).
    pub half_width: f64,
    /// Why it is not identified; `None` when it is.
    pub not_identified: Option<String>,
}

/// The intervals of the free parameters at `free_values` (the optimum), from simulations of
/// `record` with contiguous blocks of `block_s` seconds.
pub fn intervals(
    space: &Space,
    record: &FollowerRecord,
    free_values: &[f64],
    objective: Objective,
    substeps: usize,
    block_s: f64,
) -> Vec<ParamInterval> {
    let dim = free_values.len();
    let series = |free: &[f64]| -> Option<Vec<f64>> {
        let driver = space.driver(free, record.leader_length_m);
        let (spacing, speed) = simulated_track(&driver, record, substeps)?;
        Some(match objective {
            Objective::Speed => speed,
            Objective::Spacing | Objective::Mixed => spacing,
        })
    };
    let observed = match objective {
        Objective::Speed => &record.speed_mps,
        Objective::Spacing | Objective::Mixed => &record.spacing_m,
    };
    let flat = |reason: &str| -> Vec<ParamInterval> {
        (0..dim)
            .map(|j| ParamInterval {
                lo: space.lo[j],
                hi: space.hi[j],
                half_width: f64::INFINITY,
                not_identified: Some(reason.to_string()),
            })
            .collect()
    };
    let Some(base) = series(free_values) else {
        return flat("the best fit collides with its leader: no interval");
    };
    let n = base.len();
    // Sensitivities by central differences (one-sided at a bound or where a side collides).
    let mut jac: Vec<Vec<f64>> = Vec::with_capacity(dim);
    for j in 0..dim {
        let range = space.hi[j] - space.lo[j];
        let h = 1e-4 * range;
        let shifted = |delta: f64| -> Option<(Vec<f64>, f64)> {
            let mut x = free_values.to_vec();
            x[j] = (x[j] + delta).clamp(space.lo[j], space.hi[j]);
            let moved = x[j] - free_values[j];
            if moved == 0.0 {
                return None;
            }
            series(&x).map(|s| (s, moved))
        };
        let column = match (shifted(h), shifted(-h)) {
            (Some((up, du)), Some((down, dd))) => {
                (0..n).map(|t| (up[t] - down[t]) / (du - dd)).collect()
            }
            (Some((s, d)), None) | (None, Some((s, d))) => {
                (0..n).map(|t| (s[t] - base[t]) / d).collect()
            }
            (None, None) => vec![0.0; n],
        };
        jac.push(column);
    }
    let residual: Vec<f64> = (0..n).map(|t| observed[t] - base[t]).collect();
    let mut a = vec![vec![0.0; dim]; dim];
    for i in 0..dim {
        for k in 0..=i {
            let s: f64 = (0..n).map(|t| jac[i][t] * jac[k][t]).sum();
            a[i][k] = s;
            a[k][i] = s;
        }
    }
    let block = ((block_s / record.dt_s).round() as usize).clamp(1, n);
    let mut meat = vec![vec![0.0; dim]; dim];
    for start in (0..n).step_by(block) {
        let end = (start + block).min(n);
        let g: Vec<f64> = (0..dim)
            .map(|i| (start..end).map(|t| jac[i][t] * residual[t]).sum())
            .collect();
        for i in 0..dim {
            for k in 0..dim {
                meat[i][k] += g[i] * g[k];
            }
        }
    }
    for i in 0..dim {
        for k in 0..dim {
            meat[i][k] += NOISE_FLOOR * NOISE_FLOOR * a[i][k];
        }
    }
    let Some(a_inv) = invert_scaled(&a) else {
        return flat("the simulated series does not change along some parameter (singular)");
    };
    let cov = sandwich(&a_inv, &meat);
    (0..dim)
        .map(|j| {
            let var = cov[j][j];
            let half = if var.is_finite() && var >= 0.0 {
                Z95 * var.sqrt()
            } else {
                f64::INFINITY
            };
            let (lo, hi) = (space.lo[j], space.hi[j]);
            let range = hi - lo;
            let value = free_values[j];
            let wide = 2.0 * half > 0.5 * range;
            let loose = half > (0.5 * value.abs()).max(0.05 * range);
            let not_identified = (wide || loose).then(|| {
                let mut why = format!(
                    "its 95 % interval ±{half:.3e} covers {:.0} % of its range [{lo}, {hi}]: the objective is nearly flat along it",
                    (100.0 * 2.0 * half / range).min(100.0)
                );
                if let Some((k, r)) = strongest_correlation(&cov, j) {
                    if r.abs() > 0.9 {
                        why.push_str(&format!(
                            " (it trades off against {}, correlation {r:.2})",
                            space.free_names()[k]
                        ));
                    }
                }
                why
            });
            ParamInterval {
                lo: (value - half).max(lo),
                hi: (value + half).min(hi),
                half_width: half,
                not_identified,
            }
        })
        .collect()
}

fn strongest_correlation(cov: &[Vec<f64>], j: usize) -> Option<(usize, f64)> {
    (0..cov.len())
        .filter(|&k| k != j)
        .map(|k| (k, cov[j][k] / (cov[j][j] * cov[k][k]).sqrt()))
        .filter(|(_, r)| r.is_finite())
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

fn sandwich(a_inv: &[Vec<f64>], meat: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let d = a_inv.len();
    let mut left = vec![vec![0.0; d]; d];
    for i in 0..d {
        for k in 0..d {
            left[i][k] = (0..d).map(|m| a_inv[i][m] * meat[m][k]).sum();
        }
    }
    let mut out = vec![vec![0.0; d]; d];
    for i in 0..d {
        for k in 0..d {
            out[i][k] = (0..d).map(|m| left[i][m] * a_inv[m][k]).sum();
        }
    }
    out
}

/// The inverse of a symmetric positive semi-definite matrix, scaled to unit diagonal first
/// (parameters of very different units), by Gauss–Jordan with partial pivoting; `None` when
/// it is singular to working precision.
fn invert_scaled(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let d = a.len();
    let scale: Vec<f64> = (0..d).map(|i| a[i][i].sqrt()).collect();
    if scale.iter().any(|&s| !(s > 0.0 && s.is_finite())) {
        return None;
    }
    let mut m: Vec<Vec<f64>> = (0..d)
        .map(|i| {
            let mut row: Vec<f64> = (0..d).map(|k| a[i][k] / (scale[i] * scale[k])).collect();
            row.extend((0..d).map(|k| if k == i { 1.0 } else { 0.0 }));
            row
        })
        .collect();
    for col in 0..d {
        let pivot = (col..d).max_by(|&x, &y| m[x][col].abs().total_cmp(&m[y][col].abs()))?;
        if m[pivot][col].abs() < 1e-13 {
            return None;
        }
        m.swap(col, pivot);
        let p = m[col][col];
        for v in m[col].iter_mut() {
            *v /= p;
        }
        for row in 0..d {
            if row != col {
                let factor = m[row][col];
                if factor != 0.0 {
                    for k in 0..2 * d {
                        m[row][k] -= factor * m[col][k];
                    }
                }
            }
        }
    }
    Some(
        (0..d)
            .map(|i| {
                (0..d)
                    .map(|k| m[i][d + k] / (scale[i] * scale[k]))
                    .collect()
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverts_a_badly_scaled_matrix() {
        let a = vec![vec![4e6, 2.0], vec![2.0, 3e-4]];
        let inv = invert_scaled(&a).unwrap();
        for i in 0..2 {
            for k in 0..2 {
                let p: f64 = (0..2).map(|m| a[i][m] * inv[m][k]).sum();
                assert!((p - if i == k { 1.0 } else { 0.0 }).abs() < 1e-9);
            }
        }
        assert!(invert_scaled(&[vec![1.0, 1.0], vec![1.0, 1.0]]).is_none());
    }
}
