//! Nelder–Mead simplex search (Nelder & Mead 1965, the standard coefficients) inside a box:
//! every point is clipped to it. The local polish after the global search.

// Numeric loops index several arrays in step: indices read clearer than zipped iterators.
#![allow(clippy::needless_range_loop)]

/// Settings of a polish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NmSettings {
    /// The initial simplex's edge as a fraction of each range.
    pub initial_step: f64,
    /// Stop when the simplex's values differ by less than this …
    pub f_tol: f64,
    /// … and its points by less than this fraction of each range.
    pub x_tol: f64,
    /// Largest number of evaluations.
    pub max_evaluations: u64,
}

impl Default for NmSettings {
    fn default() -> Self {
        Self {
            initial_step: 0.05,
            f_tol: 1e-14,
            x_tol: 1e-9,
            max_evaluations: 4000,
        }
    }
}

/// Minimises `f` from `x0` inside `lo..=hi`; returns the best point, its value, evaluations.
/// A simplex clipped against a bound can collapse into it: the search restarts from its best
/// point with a fresh simplex until a restart gains nothing.
pub fn polish<F: Fn(&[f64]) -> f64>(
    f: F,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    settings: &NmSettings,
) -> (Vec<f64>, f64, u64) {
    let (mut x, mut value, mut evals) = simplex_search(&f, x0, lo, hi, settings);
    for _ in 0..8 {
        if evals >= settings.max_evaluations {
            break;
        }
        let (x2, v2, e2) = simplex_search(&f, &x, lo, hi, settings);
        evals += e2;
        let gained = value - v2;
        if v2 < value {
            x = x2;
            value = v2;
        }
        if gained <= settings.f_tol {
            break;
        }
    }
    (x, value, evals)
}

fn simplex_search<F: Fn(&[f64]) -> f64>(
    f: F,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    settings: &NmSettings,
) -> (Vec<f64>, f64, u64) {
    let dim = x0.len();
    let clip = |x: &mut [f64]| {
        for i in 0..dim {
            x[i] = x[i].clamp(lo[i], hi[i]);
        }
    };
    let evals = std::cell::Cell::new(0u64);
    let eval = |x: &[f64]| {
        evals.set(evals.get() + 1);
        f(x)
    };
    let mut simplex: Vec<Vec<f64>> = Vec::with_capacity(dim + 1);
    simplex.push(x0.to_vec());
    for i in 0..dim {
        let mut p = x0.to_vec();
        let step = settings.initial_step * (hi[i] - lo[i]);
        // Step inwards where the start sits near the upper bound.
        p[i] = if p[i] + step <= hi[i] {
            p[i] + step
        } else {
            p[i] - step
        };
        clip(&mut p);
        simplex.push(p);
    }
    let mut values: Vec<f64> = simplex.iter().map(|p| eval(p)).collect();
    loop {
        let mut order: Vec<usize> = (0..=dim).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        simplex = order.iter().map(|&i| simplex[i].clone()).collect();
        values = order.iter().map(|&i| values[i]).collect();
        let spread_f = values[dim] - values[0];
        let spread_x = (0..dim)
            .map(|d| {
                let range = hi[d] - lo[d];
                simplex
                    .iter()
                    .map(|p| (p[d] - simplex[0][d]).abs() / range)
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        if (spread_f <= settings.f_tol && spread_x <= settings.x_tol)
            || evals.get() >= settings.max_evaluations
        {
            break;
        }
        let centroid: Vec<f64> = (0..dim)
            .map(|d| simplex[..dim].iter().map(|p| p[d]).sum::<f64>() / dim as f64)
            .collect();
        let towards = |t: f64| -> Vec<f64> {
            let mut p: Vec<f64> = (0..dim)
                .map(|d| centroid[d] + t * (simplex[dim][d] - centroid[d]))
                .collect();
            clip(&mut p);
            p
        };
        let reflected = towards(-1.0);
        let fr = eval(&reflected);
        if fr < values[0] {
            let expanded = towards(-2.0);
            let fe = eval(&expanded);
            if fe < fr {
                simplex[dim] = expanded;
                values[dim] = fe;
            } else {
                simplex[dim] = reflected;
                values[dim] = fr;
            }
            continue;
        }
        if fr < values[dim - 1] {
            simplex[dim] = reflected;
            values[dim] = fr;
            continue;
        }
        let (contracted, fc) = if fr < values[dim] {
            let c = towards(-0.5);
            let fc = eval(&c);
            (c, fc)
        } else {
            let c = towards(0.5);
            let fc = eval(&c);
            (c, fc)
        };
        if fc < values[dim].min(fr) {
            simplex[dim] = contracted;
            values[dim] = fc;
            continue;
        }
        // Shrink towards the best point.
        for i in 1..=dim {
            for d in 0..dim {
                simplex[i][d] = simplex[0][d] + 0.5 * (simplex[i][d] - simplex[0][d]);
            }
            values[i] = eval(&simplex[i]);
        }
    }
    (simplex[0].clone(), values[0], evals.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_the_rosenbrock_minimum_from_a_nearby_start() {
        let f = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let (x, v, _) = polish(
            f,
            &[0.5, 0.5],
            &[-2.0; 2],
            &[2.0; 2],
            &NmSettings::default(),
        );
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6,
            "{x:?}"
        );
        assert!(v < 1e-12);
    }

    #[test]
    fn a_minimum_outside_the_box_ends_on_its_edge() {
        let f = |x: &[f64]| (x[0] - 3.0).powi(2) + (x[1] + 0.5).powi(2);
        let (x, _, _) = polish(
            f,
            &[0.0, 0.0],
            &[-1.0; 2],
            &[1.0; 2],
            &NmSettings::default(),
        );
        assert!(
            (x[0] - 1.0).abs() < 1e-8 && (x[1] + 0.5).abs() < 1e-6,
            "{x:?}"
        );
    }
}
