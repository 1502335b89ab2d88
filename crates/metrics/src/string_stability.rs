//! The empirical string-stability verdict of a platoon.

use serde::{Deserialize, Serialize};

/// Relative slack of the verdict: amplification up to `1 + 1e-3` still counts as "not
/// amplified". It absorbs the sampling of peaks in the peak-to-peak measure (a sampled sine
/// misses its crest by about `(ωΔt)²/8`, 5e-5 at ω = 0.2 rad/s, Δt = 0.05 s) and the
/// model's own nonlinearity at small amplitudes (docs/model.md §8: ~3e-5), while a string-unstable
/// HDV (|T| ≈ 1.3–1.6) is far outside it.
pub const DEFAULT_STABILITY_TOLERANCE: f64 = 1e-3;

/// Does the disturbance grow along the platoon?
///
/// **Definition.** The platoon is *string stable* when no vehicle behind the reference
/// vehicle (index > reference, normally the leader, 0) has an amplification above
/// `1 + tolerance`: `max_i A_i / A_ref ≤ 1 + tol`. This is the empirical counterpart of
/// docs/model.md §5, where a CAV and the HDVs behind it are string stable up to `n` when the
/// cumulative gain `Π|T_j(jω)|` stays ≤ 1 at every position `m ≤ n` (`S_m ≤ 0`): the paper
/// asks that the wave reaching any vehicle be no larger than the one the leader made, not
/// that each vehicle damp its own predecessor (a CAV may absorb what the HDVs behind it
/// amplify). Per-vehicle amplifications are reported beside it, so the stricter pairwise
/// test (each `A_i ≤ A_{i−1}`) can be read off too.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StringStability {
    /// Largest amplification behind the reference vehicle; `None` when there is none (no
    /// vehicle behind it, or the reference did not move).
    pub max_amplification: Option<f64>,
    /// The vehicle with it.
    pub worst_vehicle: Option<usize>,
    /// The first vehicle behind the reference with amplification above `1 + tolerance`.
    pub first_amplifying_vehicle: Option<usize>,
    /// The verdict; `None` when `max_amplification` is.
    pub string_stable: Option<bool>,
    /// The tolerance used.
    pub tolerance: f64,
}

impl StringStability {
    /// The verdict from per-vehicle amplifications (index = vehicle).
    pub fn from_amplifications(
        amplification: &[Option<f64>],
        reference: usize,
        tolerance: f64,
    ) -> Self {
        Self::over(amplification, reference + 1, tolerance)
    }

    /// The verdict over the vehicles from index `first` on (a ring counts them all).
    pub(crate) fn over(amplification: &[Option<f64>], first: usize, tolerance: f64) -> Self {
        let counted = amplification.iter().enumerate().skip(first);
        let mut worst: Option<(usize, f64)> = None;
        let mut first_amplifying = None;
        for (vehicle, a) in counted.filter_map(|(i, a)| a.map(|a| (i, a))) {
            if worst.is_none_or(|(_, w)| a > w) {
                worst = Some((vehicle, a));
            }
            if first_amplifying.is_none() && a > 1.0 + tolerance {
                first_amplifying = Some(vehicle);
            }
        }
        Self {
            max_amplification: worst.map(|w| w.1),
            worst_vehicle: worst.map(|w| w.0),
            first_amplifying_vehicle: first_amplifying,
            string_stable: worst.map(|_| first_amplifying.is_none()),
            tolerance,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts() {
        // A CAV (0.8) that absorbs, HDVs that amplify but stay below the leader's wave.
        let s = StringStability::from_amplifications(
            &[Some(1.0), Some(0.8), Some(0.95), Some(0.99)],
            0,
            1e-3,
        );
        assert_eq!(s.string_stable, Some(true));
        assert_eq!(s.max_amplification, Some(0.99));
        assert_eq!(s.worst_vehicle, Some(3));
        // 1.0005 is within the tolerance, 1.2 is not.
        let s = StringStability::from_amplifications(&[Some(1.0), Some(1.0005)], 0, 1e-3);
        assert_eq!(s.string_stable, Some(true));
        let s = StringStability::from_amplifications(
            &[Some(1.0), Some(0.9), Some(1.2), Some(1.5)],
            0,
            1e-3,
        );
        assert_eq!(s.string_stable, Some(false));
        assert_eq!(s.first_amplifying_vehicle, Some(2));
        assert_eq!(s.worst_vehicle, Some(3));
        // Unknown amplification: no verdict.
        let s = StringStability::from_amplifications(&[None, None], 0, 1e-3);
        assert_eq!(s.string_stable, None);
        let s = StringStability::from_amplifications(&[Some(1.0)], 0, 1e-3);
        assert_eq!(s.string_stable, None);
        // A reference in the middle: only the vehicles behind it count.
        let s = StringStability::from_amplifications(&[Some(9.0), Some(1.0), Some(0.5)], 1, 1e-3);
        assert_eq!(s.string_stable, Some(true));
    }
}
