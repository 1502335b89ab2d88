//! `A:B`, the seeds A, A + 1, …, B − 1 of an ensemble.

use std::fmt;
use std::str::FromStr;

/// The most seeds one ensemble takes: its rows stay in memory until the summary is written,
/// and more runs than this are a job for `stopgo sweep` and its shards.
pub const MAX_SEEDS: u64 = 1_000_000;

/// Seeds `start..end` (end excluded), never empty, at most [`MAX_SEEDS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SeedRange {
    start: u64,
    end: u64,
}

/// Why a seed range is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SeedRangeError {
    #[error("\"{0}\" is not A:B (the seeds A to B − 1, e.g. 1:41)")]
    Syntax(String),
    #[error("\"{0}\" is not a seed: seeds are whole numbers from 0 to 18446744073709551615")]
    NotASeed(String),
    #[error("{start}:{end} holds no seed: B must be above A (B is excluded)")]
    Empty { start: u64, end: u64 },
    #[error("{start}:{end} is {count} seeds; one ensemble takes at most {MAX_SEEDS}")]
    TooMany { start: u64, end: u64, count: u64 },
}

impl SeedRange {
    /// Seeds `start..end`.
    pub fn new(start: u64, end: u64) -> Result<Self, SeedRangeError> {
        if end <= start {
            return Err(SeedRangeError::Empty { start, end });
        }
        let count = end - start;
        if count > MAX_SEEDS {
            return Err(SeedRangeError::TooMany { start, end, count });
        }
        Ok(SeedRange { start, end })
    }

    pub fn start(&self) -> u64 {
        self.start
    }

    /// The first seed not in the range.
    pub fn end(&self) -> u64 {
        self.end
    }

    /// Number of seeds (at least 1).
    pub fn len(&self) -> usize {
        // At most MAX_SEEDS, which fits any usize of 32 bits or more.
        (self.end - self.start) as usize
    }

    /// Never true: an empty range is refused.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The `k`-th seed (`k < len()`).
    pub fn seed(&self, k: usize) -> u64 {
        self.start + k as u64
    }

    /// Every seed, in order.
    pub fn seeds(&self) -> impl Iterator<Item = u64> {
        self.start..self.end
    }
}

impl FromStr for SeedRange {
    type Err = SeedRangeError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (a, b) = s
            .split_once(':')
            .ok_or_else(|| SeedRangeError::Syntax(s.to_string()))?;
        let seed = |t: &str| {
            let t = t.trim();
            // `u64::from_str` takes a leading `+`; a seed is written plainly.
            if t.is_empty() || !t.bytes().all(|c| c.is_ascii_digit()) {
                return Err(SeedRangeError::NotASeed(t.to_string()));
            }
            t.parse::<u64>()
                .map_err(|_| SeedRangeError::NotASeed(t.to_string()))
        };
        SeedRange::new(seed(a)?, seed(b)?)
    }
}

impl fmt::Display for SeedRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.start, self.end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_range_excludes_its_end() {
        let r: SeedRange = "1:41".parse().unwrap();
        assert_eq!(r.len(), 40);
        assert_eq!(r.seed(0), 1);
        assert_eq!(r.seeds().last(), Some(40));
        let one: SeedRange = "7:8".parse().unwrap();
        assert_eq!(one.seeds().collect::<Vec<_>>(), vec![7]);
        let top: SeedRange = format!("{}:{}", u64::MAX - 2, u64::MAX).parse().unwrap();
        assert_eq!(
            top.seeds().collect::<Vec<_>>(),
            vec![u64::MAX - 2, u64::MAX - 1]
        );
    }

    #[test]
    fn bad_ranges_are_refused() {
        let err = |s: &str| s.parse::<SeedRange>().unwrap_err();
        assert!(matches!(
            err("5:5"),
            SeedRangeError::Empty { start: 5, end: 5 }
        ));
        assert!(matches!(err("9:3"), SeedRangeError::Empty { .. }));
        assert!(matches!(err("12"), SeedRangeError::Syntax(_)));
        for s in [
            "1.5:3",
            "1:3.0",
            "-1:3",
            "+1:3",
            "a:b",
            ":3",
            "1:",
            "1:2:3",
            "1:99999999999999999999",
        ] {
            assert!(matches!(err(s), SeedRangeError::NotASeed(_)), "{s}");
        }
        assert_eq!(
            err("0:1000001"),
            SeedRangeError::TooMany {
                start: 0,
                end: 1_000_001,
                count: 1_000_001
            }
        );
        assert!("0:1000000".parse::<SeedRange>().is_ok());
    }
}
