//! Gain axes of the search: `A:B:N` is N evenly spaced values from A to B, both included.

use crate::FreqError;

/// `A + (B − A)·i/(N − 1)` for `i = 0..N` (`[A]` when `N = 1`).
pub fn even_values(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let last = (n - 1) as f64;
    (0..n).map(|i| a + (b - a) * i as f64 / last).collect()
}

/// Parse `A:B:N` (e.g. `0:1:21`) into its values. Refuses non-numbers, non-finite ends,
/// `N = 0`, and `N = 1` with `A ≠ B`.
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
    Ok(even_values(a, b, n))
}
