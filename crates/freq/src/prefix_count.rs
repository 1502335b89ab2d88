//! The first-violation rule of docs/model.md §5 (replacing the sign-change product of eq. 34/36).
//!
//! For one frequency, with `S_m = offset + cumulative[m]` (`cumulative[0] = 0`,
//! `cumulative[m] = Σ_{i≤m} ln|T_i|`, `m = 0..N`): the count is the largest `n` with
//! `S_m ≤ 0` for every `m ≤ n`, `−1` if `S_0 > 0`, `N` if no `S_m` is positive. A string-stable
//! HDV can pull `S` back below 0 after a violation; the rule ignores that, because the
//! vehicles behind the first violation already see an amplified wave.

/// The count at one frequency, with two continuous companions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrefixCount {
    /// The first-violation count (module docs).
    pub n: i32,
    /// `n + (−S_n)/(S_{n+1} − S_n)`: where the line through `S_n`, `S_{n+1}` crosses 0
    /// (`n` itself when `n` is `−1` or `N`). A tie-break between equal counts.
    pub n_frac: f64,
    /// `min_{m ≤ n+1} |S_m|` (up to the first violation): how far the decision is from a tie.
    pub margin: f64,
}

/// The count of the module docs, by a linear walk.
pub fn prefix_count(offset: f64, cumulative: &[f64]) -> PrefixCount {
    let big_n = cumulative.len().saturating_sub(1);
    let mut margin = f64::INFINITY;
    for (m, &c) in cumulative.iter().enumerate() {
        let s = offset + c;
        margin = margin.min(s.abs());
        if s > 0.0 {
            let n = m as i32 - 1;
            let n_frac = if m == 0 {
                -1.0
            } else {
                let prev = offset + cumulative[m - 1];
                n as f64 + (-prev) / (s - prev)
            };
            return PrefixCount { n, n_frac, margin };
        }
    }
    PrefixCount {
        n: big_n as i32,
        n_frac: big_n as f64,
        margin,
    }
}

/// The same count by binary search on the running maximum of `cumulative`: the first `m`
/// with `offset + cumulative[m] > 0` is the first `m` with `max_{k≤m} cumulative[k] > −offset`,
/// and the running maximum is non-decreasing. `O(log N)` per frequency for the gain search.
///
/// (`offset + c > 0` and `c > −offset` agree exactly in floating point: a rounded sum has the
/// sign of the exact one, so both paths give identical counts.)
pub(crate) fn count_from_running_max(offset: f64, running_max: &[f64]) -> i32 {
    let limit = -offset;
    running_max.partition_point(|&p| p <= limit) as i32 - 1
}

/// `running_max[m] = max_{k≤m} cumulative[k]`.
pub(crate) fn running_max(cumulative: &[f64]) -> Vec<f64> {
    let mut best = f64::NEG_INFINITY;
    cumulative
        .iter()
        .map(|&c| {
            best = best.max(c);
            best
        })
        .collect()
}

/// `n_frac` of [`PrefixCount`] for a known count `n`.
pub(crate) fn fractional(offset: f64, cumulative: &[f64], n: i32) -> f64 {
    let big_n = cumulative.len() as i32 - 1;
    if n < 0 || n >= big_n {
        return n as f64;
    }
    let i = n as usize;
    let prev = offset + cumulative[i];
    let next = offset + cumulative[i + 1];
    n as f64 + (-prev) / (next - prev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn walk_stops_at_the_first_violation() {
        // S = -1, -0.5, +0.2, -0.3: counted n = 1, although S_3 <= 0 again.
        let c = [0.0, 0.5, 1.2, 0.7];
        let p = prefix_count(-1.0, &c);
        assert_eq!(p.n, 1);
        assert!((p.n_frac - (1.0 + 0.5 / 0.7)).abs() < 1e-15);
        assert!((p.margin - 0.2).abs() < 1e-15);
        assert_eq!(prefix_count(0.1, &c).n, -1);
        assert_eq!(prefix_count(-2.0, &c).n, 3);
    }

    proptest! {
        #[test]
        fn binary_search_agrees_with_walk(
            offset in -3.0f64..1.0,
            steps in proptest::collection::vec(-1.0f64..1.0, 0..40),
        ) {
            let mut c = vec![0.0];
            for s in steps {
                let last = *c.last().unwrap_or(&0.0);
                c.push(last + s);
            }
            let walk = prefix_count(offset, &c);
            let fast = count_from_running_max(offset, &running_max(&c));
            prop_assert_eq!(walk.n, fast);
            prop_assert_eq!(walk.n_frac, fractional(offset, &c, fast));
        }
    }
}
