//! The robust n*: the n that holds for at least 95 % of the sampled populations. One seed's n*
//! is one draw; a design needs the count of HDVs a CAV keeps string stable for nearly every
//! population, stated with how sure the seeds make it.

use serde::Serialize;

use crate::wilson::wilson95;

/// The share of populations an n must hold for.
pub const ROBUST_SHARE: f64 = 0.95;

/// The robust n of a set of per-seed n*.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NStarRobust {
    /// The largest n with n*(seed) ≥ n for at least 95 % of the seeds (0 when no n ≥ 1 is).
    pub n: i32,
    /// Seeds whose n* is at least `n`.
    pub holding: usize,
    pub seeds: usize,
    /// holding / seeds.
    pub share: f64,
    /// Wilson score 95 % interval of that share.
    pub wilson95: [f64; 2],
}

/// The robust n of `n_stars` (one per seed; None — no n* for that population — holds for no
/// n ≥ 1). None when there are no seeds.
pub fn n_star_robust(n_stars: &[Option<i32>]) -> Option<NStarRobust> {
    let seeds = n_stars.len();
    if seeds == 0 {
        return None;
    }
    let holding_at = |n: i32| n_stars.iter().filter(|s| s.is_some_and(|s| s >= n)).count();
    let top = n_stars.iter().flatten().copied().max().unwrap_or(0).max(0);
    let n = (1..=top)
        .rev()
        .find(|&n| holding_at(n) as f64 >= ROBUST_SHARE * seeds as f64)
        .unwrap_or(0);
    let holding = if n == 0 { seeds } else { holding_at(n) };
    Some(NStarRobust {
        n,
        holding,
        seeds,
        share: holding as f64 / seeds as f64,
        wilson95: wilson95(holding, seeds).unwrap_or([0.0, 1.0]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robust_n_holds_for_95_percent_of_the_seeds() {
        // 20 seeds: 19 with n* ≥ 2 (95 %), 18 with n* ≥ 3.
        let mut s: Vec<Option<i32>> = vec![Some(3); 18];
        s.push(Some(2));
        s.push(Some(1));
        let r = n_star_robust(&s).unwrap();
        assert_eq!((r.n, r.holding, r.seeds), (2, 19, 20));
        assert_eq!(r.wilson95, wilson95(19, 20).unwrap());
        // One more seed with n* = 1 and 2 holds for 19 of 21 < 95 %: n = 1.
        s.push(Some(1));
        assert_eq!(n_star_robust(&s).unwrap().n, 1);
        // A seed without n* holds for nothing.
        let r = n_star_robust(&[Some(2), None]).unwrap();
        assert_eq!((r.n, r.holding), (0, 2));
        assert_eq!(n_star_robust(&[]), None);
    }
}
