//! The list of runs: which value of each axis a run takes.
//!
//! `product`: every combination, numbered like a mixed-radix number whose last digit is the
//! last axis (the last axis varies fastest). `zip`: the k-th value of every axis, all axes the
//! same length. Runs are numbered from 0.

use schemars::JsonSchema;
use serde::Deserialize;

/// Most runs a sweep may have. Every run is checked before the first starts, and the checks
/// of a shard's runs are kept until they run (16 bytes a run); a bigger study is several
/// sweep files. At a typical run's cost this is already days of CPU time.
pub const MAX_RUNS: usize = 10_000_000;

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Combine {
    /// Every combination, last axis fastest.
    #[default]
    Product,
    /// The k-th value of every axis together.
    Zip,
}

/// The runs of a sweep with axes of the given lengths.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunList {
    lens: Vec<usize>,
    combine: Combine,
    count: usize,
}

impl RunList {
    /// The runs of axes with `lens` values each (no axes: one run of the base scenario).
    pub fn new(lens: &[usize], combine: Combine) -> Result<Self, String> {
        if let Some(k) = lens.iter().position(|&n| n == 0) {
            return Err(format!("axes[{k}] has no values"));
        }
        let count = match combine {
            Combine::Product => lens
                .iter()
                .try_fold(1usize, |acc, &n| acc.checked_mul(n))
                .ok_or("the product of the axes has more runs than can be counted")?,
            Combine::Zip => {
                let first = lens.first().copied().unwrap_or(1);
                if let Some(k) = lens.iter().position(|&n| n != first) {
                    return Err(format!(
                        "\"zip\" needs axes of one length: axes[0] has {first} values, axes[{k}] has {}",
                        lens[k]
                    ));
                }
                first
            }
        };
        if count > MAX_RUNS {
            return Err(format!(
                "{count} runs is more than a sweep may have ({MAX_RUNS}): split it into several sweep files"
            ));
        }
        Ok(RunList {
            lens: lens.to_vec(),
            combine,
            count,
        })
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Never true: a sweep has at least one run.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// For each axis, the index of the value run `run` takes (`run < len()`).
    pub fn value_indices(&self, run: usize) -> Vec<usize> {
        match self.combine {
            Combine::Zip => vec![run; self.lens.len()],
            Combine::Product => {
                let mut rest = run;
                let mut out = vec![0; self.lens.len()];
                for (slot, &n) in out.iter_mut().zip(&self.lens).rev() {
                    *slot = rest % n;
                    rest /= n;
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_counts_like_nested_loops_last_axis_fastest() {
        let list = RunList::new(&[2, 3, 4], Combine::Product).unwrap();
        assert_eq!(list.len(), 24);
        let mut run = 0;
        for a in 0..2 {
            for b in 0..3 {
                for c in 0..4 {
                    assert_eq!(list.value_indices(run), [a, b, c]);
                    run += 1;
                }
            }
        }
    }

    #[test]
    fn zip_pairs_and_refuses_unequal_lengths() {
        let list = RunList::new(&[3, 3], Combine::Zip).unwrap();
        assert_eq!(list.len(), 3);
        assert_eq!(list.value_indices(2), [2, 2]);
        assert!(RunList::new(&[3, 2], Combine::Zip).is_err());
        assert!(RunList::new(&[3, 0], Combine::Product).is_err());
        assert_eq!(RunList::new(&[], Combine::Product).unwrap().len(), 1);
        assert!(RunList::new(&[usize::MAX, 2], Combine::Product).is_err());
        assert_eq!(
            RunList::new(&[MAX_RUNS], Combine::Zip).unwrap().len(),
            MAX_RUNS
        );
        let huge = RunList::new(&[10_000_000, 10_000_000], Combine::Product).unwrap_err();
        assert!(huge.contains("100000000000000 runs"), "{huge}");
    }
}
