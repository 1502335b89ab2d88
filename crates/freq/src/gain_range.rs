//! Gain axes of the search: `A:B:N` is N evenly spaced values from A to B, both included.

use crate::FreqError;

/// Most values a gain axis may have, and most `(k1, k2, k3)` triples a search may score, as a
/// frequency grid is capped at 10^6 points: each triple keeps 28 bytes of scores and writes
/// about as many of JSON, and `--k1 0:1:100000000` must be refused, not allocated.
pub const MAX_GAIN_GRID_POINTS: usize = 1_000_000;

/// Value `i` of `A:B:N`: `A + (B − A)·i/(N − 1)` (`A` when `N = 1`), the decimal itself when
/// the ends and the step are short decimals (`0.1:0.5:5` gives 0.4, not
/// `0.39999999999999997`; [`stopgo_model::decimal::even_value`]). The one formula of every
/// `A:B:N` (the gain axes here, a sweep's `linspace`).
pub fn even_value(a: f64, b: f64, n: usize, i: usize) -> f64 {
    stopgo_model::decimal::even_value(a, b, n, i)
}

/// [`even_value`] for `i = 0..N` (`[A]` when `N = 1`).
pub fn even_values(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| even_value(a, b, n, i)).collect()
}

/// The number of triples of gain axes of `lens` values, refused (before anything is
/// allocated for them) above [`MAX_GAIN_GRID_POINTS`].
pub fn check_gain_grid(lens: [usize; 3]) -> Result<usize, FreqError> {
    // Saturating: three usize lengths can pass even u128.
    let points = lens
        .iter()
        .fold(1u128, |acc, &n| acc.saturating_mul(n as u128));
    if points > MAX_GAIN_GRID_POINTS as u128 {
        return Err(FreqError::GainGridTooLarge {
            lens,
            points,
            max: MAX_GAIN_GRID_POINTS,
        });
    }
    Ok(points as usize)
}

/// Parse `A:B:N` (e.g. `0:1:21`) into its values. Refuses non-numbers, non-finite ends,
/// `N = 0`, `N = 1` with `A ≠ B`, and `N` above [`MAX_GAIN_GRID_POINTS`] (before allocating).
pub fn parse_gain_range(text: &str) -> Result<Vec<f64>, FreqError> {
    let bad = |reason: &str| FreqError::BadRange {
        text: text.to_string(),
        reason: reason.to_string(),
    };
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [a, b, n] = parts[..] else {
        return Err(bad("expected A:B:N"));
    };
    let a: f64 = a.parse().map_err(|_| bad("A is not a number"))?;
    let b: f64 = b.parse().map_err(|_| bad("B is not a number"))?;
    let n: usize = n.parse().map_err(|_| bad("N is not a whole number >= 1"))?;
    if !(a.is_finite() && b.is_finite()) {
        return Err(bad("A and B must be finite"));
    }
    if n == 0 {
        return Err(bad("N must be >= 1"));
    }
    if n == 1 && a != b {
        return Err(bad("N = 1 needs A = B"));
    }
    if n > MAX_GAIN_GRID_POINTS {
        return Err(bad(&format!(
            "N = {n} is more values than a gain axis may take ({MAX_GAIN_GRID_POINTS})"
        )));
    }
    Ok(even_values(a, b, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_ranges_give_the_decimals_typed() {
        assert_eq!(
            parse_gain_range("0.1:0.5:5").unwrap(),
            [0.1, 0.2, 0.3, 0.4, 0.5]
        );
        // 0 + 1.2·3/4 in f64 is 0.8999999999999999.
        assert_eq!(
            parse_gain_range("0:1.2:5").unwrap(),
            [0.0, 0.3, 0.6, 0.9, 1.2]
        );
        // Thirds stay the f64 quotients.
        assert_eq!(
            parse_gain_range("0:1:4").unwrap(),
            [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]
        );
    }
}
