//! Values a user typed as short decimals stay those decimals.
//!
//! `0.1 + 0.3·(1/4)` and `153 · 0.05` are computed in binary, so a linspace from 0.1 to 0.5
//! gives `0.30000000000000004` and a TET of 153 steps of 0.05 s gives `7.650000000000001`:
//! text nobody typed, and `df[df.omega == 0.3]` matches nothing. Here such values are
//! computed in integers on the decimals scaled to whole numbers, and divided by the power of
//! ten once: that division is correctly rounded, so the result is the f64 nearest to the
//! decimal (the one its shortest text reads back to). Where no short decimal is exact (a
//! step of 1/3) the binary formula stays, as accurate as before.

/// Most decimals considered: beyond them a value is not "a short decimal".
const MAX_DECIMALS: u32 = 15;

/// Integers up to here are exact in an f64.
const EXACT_INT: i128 = 1 << 53;

/// `x` as `m / 10^d` with the fewest decimals `d` (its shortest text), when `m` is exact.
fn scaled(x: f64) -> Option<(i128, u32)> {
    if !x.is_finite() {
        return None;
    }
    // Display writes the shortest text that reads back to `x`, without an exponent.
    let text = x.to_string();
    let d = text.split_once('.').map_or(0, |(_, f)| f.len()) as u32;
    if d > MAX_DECIMALS {
        return None;
    }
    let m: i128 = text.replace('.', "").parse().ok()?;
    (m.abs() <= EXACT_INT).then_some((m, d))
}

/// `m / 10^d` as the nearest f64, when `m` is exact in an f64.
fn to_f64(m: i128, d: u32) -> Option<f64> {
    (m.abs() <= EXACT_INT).then(|| m as f64 / 10f64.powi(d as i32))
}

/// Value `i` of `n` evenly spaced values from `a` to `b`, both included (`a` when `n = 1`):
/// `a + (b − a)·i/(n − 1)`, exactly the decimal when the ends and the step are short
/// decimals (`0.1, 0.5, 5` gives 0.1, 0.2, 0.3, 0.4, 0.5), else that formula in f64.
pub fn even_value(a: f64, b: f64, n: usize, i: usize) -> f64 {
    if n <= 1 {
        return a;
    }
    if i == n - 1 {
        return b;
    }
    decimal_even_value(a, b, n, i).unwrap_or_else(|| a + (b - a) * i as f64 / (n - 1) as f64)
}

fn decimal_even_value(a: f64, b: f64, n: usize, i: usize) -> Option<f64> {
    let ((ma, da), (mb, db)) = (scaled(a)?, scaled(b)?);
    let steps = i128::try_from(n - 1).ok()?;
    let mut d = da.max(db);
    let (mut ma, mut mb) = (ma * 10i128.pow(d - da), mb * 10i128.pow(d - db));
    // More decimals until the step is whole on that scale (0 to 1 in 4 steps: 0.25).
    while (mb - ma) % steps != 0 {
        if d == MAX_DECIMALS || ma.abs().max(mb.abs()) > EXACT_INT {
            return None;
        }
        d += 1;
        ma *= 10;
        mb *= 10;
    }
    let step = (mb - ma) / steps;
    to_f64(ma + step * i128::try_from(i).ok()?, d)
}

/// `k · x`, exactly the decimal when `x` is a short decimal (`153 · 0.05` is 7.65, not
/// `7.650000000000001`), else the f64 product: a count of steps times a step.
pub fn decimal_multiple(k: u64, x: f64) -> f64 {
    DecimalStep::new(x).times(k)
}

/// A step read once as a decimal, for many [`decimal_multiple`]s of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecimalStep {
    x: f64,
    scaled: Option<(i128, u32)>,
}

impl DecimalStep {
    /// The step `x`.
    pub fn new(x: f64) -> Self {
        Self {
            x,
            scaled: scaled(x),
        }
    }

    /// `k · x`, as [`decimal_multiple`].
    pub fn times(&self, k: u64) -> f64 {
        self.scaled
            .and_then(|(m, d)| to_f64(m.checked_mul(i128::from(k))?, d))
            .unwrap_or(k as f64 * self.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_ends_give_the_decimals() {
        let v: Vec<f64> = (0..5).map(|i| even_value(0.1, 0.5, 5, i)).collect();
        assert_eq!(v, [0.1, 0.2, 0.3, 0.4, 0.5]);
        let v: Vec<f64> = (0..9).map(|i| even_value(0.05, 0.45, 9, i)).collect();
        assert_eq!(v, [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45]);
        // The step needs more decimals than the ends.
        let v: Vec<f64> = (0..5).map(|i| even_value(0.0, 1.0, 5, i)).collect();
        assert_eq!(v, [0.0, 0.25, 0.5, 0.75, 1.0]);
        let v: Vec<f64> = (0..3).map(|i| even_value(-1.5, 2.5, 3, i)).collect();
        assert_eq!(v, [-1.5, 0.5, 2.5]);
        assert_eq!(even_value(7.0, 9.0, 1, 0), 7.0);
        // The shortest text of each is what was typed.
        assert_eq!(even_value(0.1, 0.5, 5, 3).to_string(), "0.4");
    }

    #[test]
    fn non_decimal_steps_stay_as_accurate() {
        // Thirds: no decimal is exact, the f64 formula stays.
        for i in 0..4 {
            let want = i as f64 / 3.0;
            assert_eq!(even_value(0.0, 1.0, 4, i), 0.0 + 1.0 * i as f64 / 3.0);
            assert!((even_value(0.0, 1.0, 4, i) - want).abs() <= f64::EPSILON);
        }
        // Ends that are not short decimals.
        let pi = std::f64::consts::PI;
        assert_eq!(even_value(0.0, pi, 3, 1), pi / 2.0);
        assert_eq!(even_value(0.0, pi, 3, 2), pi);
    }

    #[test]
    fn counts_times_a_step() {
        assert_eq!(decimal_multiple(153, 0.05), 7.65);
        assert_eq!(decimal_multiple(153, 0.05).to_string(), "7.65");
        // 3 · 0.05 in f64 is 0.15000000000000002.
        assert_eq!(decimal_multiple(3, 0.05), 0.15);
        assert_eq!(decimal_multiple(0, 0.05), 0.0);
        assert_eq!(decimal_multiple(7, 1.0 / 3.0), 7.0 * (1.0 / 3.0));
        for k in 0..5000u64 {
            let text = decimal_multiple(k, 0.1).to_string();
            assert_eq!(text.parse::<f64>().unwrap(), (k as f64) / 10.0, "{k}");
        }
    }
}
