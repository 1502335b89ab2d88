//! The spread of a metric over the runs of an ensemble: minimum, quartiles, maximum, mean.

use serde::Serialize;

/// Order statistics and mean of `n` values. Quartiles interpolate linearly between order
/// statistics (Hyndman & Fan's definition 7, the default of R and NumPy): the p-quantile of
/// sorted x₀ … x₍ₙ₋₁₎ is x_⌊h⌋ + (h − ⌊h⌋)(x_⌊h⌋₊₁ − x_⌊h⌋) with h = (n − 1)p.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// How many runs had a value (a run without one, e.g. no amplitude to measure, is left out).
    pub n: usize,
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
    pub mean: f64,
}

impl Spread {
    /// The spread of `values` (any order); None when there are none.
    pub fn of(values: &[f64]) -> Option<Spread> {
        if values.is_empty() {
            return None;
        }
        let mut x = values.to_vec();
        x.sort_by(f64::total_cmp);
        let quantile = |p: f64| {
            let h = (x.len() - 1) as f64 * p;
            let lo = h.floor() as usize;
            match x.get(lo + 1) {
                Some(&next) => x[lo] + (h - lo as f64) * (next - x[lo]),
                None => x[lo],
            }
        };
        // Summed in the given order (run order): the same bits for any thread count.
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        Some(Spread {
            n: x.len(),
            min: x[0],
            q1: quantile(0.25),
            median: quantile(0.5),
            q3: quantile(0.75),
            max: x[x.len() - 1],
            mean,
        })
    }

    /// The spread of the values that are present.
    pub fn of_present(values: impl Iterator<Item = Option<f64>>) -> Option<Spread> {
        let v: Vec<f64> = values.flatten().collect();
        Spread::of(&v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Definition 7 by hand: for 1..=5, h = 1, 2, 3 fall on order statistics; for 1..=4 they
    /// fall between (NumPy's `percentile` gives 1.75, 2.5, 3.25).
    #[test]
    fn quartiles_of_small_samples() {
        let s = Spread::of(&[5.0, 1.0, 4.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            (s.n, s.min, s.q1, s.median, s.q3, s.max),
            (5, 1.0, 2.0, 3.0, 4.0, 5.0)
        );
        assert_eq!(s.mean, 3.0);
        let s = Spread::of(&[4.0, 3.0, 2.0, 1.0]).unwrap();
        assert_eq!((s.q1, s.median, s.q3), (1.75, 2.5, 3.25));
        assert_eq!(s.mean, 2.5);
        let s = Spread::of(&[7.5]).unwrap();
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max, s.mean),
            (7.5, 7.5, 7.5, 7.5, 7.5, 7.5)
        );
        // Integers (n*): 0, 1, 1, 2, 9 — h = 1, 2, 3.
        let s = Spread::of(&[2.0, 9.0, 1.0, 0.0, 1.0]).unwrap();
        assert_eq!((s.q1, s.median, s.q3, s.mean), (1.0, 1.0, 2.0, 2.6));
    }

    #[test]
    fn absent_values_are_left_out() {
        assert_eq!(Spread::of(&[]), None);
        assert_eq!(Spread::of_present([None, None].into_iter()), None);
        let s = Spread::of_present([Some(2.0), None, Some(4.0)].into_iter()).unwrap();
        assert_eq!((s.n, s.median, s.mean), (2, 3.0, 3.0));
    }
}
