//! Ranges: the extent of the data an axis or a colour scale covers (finite, padded, robust
//! to a few extremes), and the finite runs a line with missing values is drawn in.

use crate::error::ScaleEnd;
use crate::PlotError;

/// The `p`-th and `100 − p`-th percentiles of the finite values (nearest rank), or `None`
/// without any.
/// without any.
pub fn robust_range(values: &mut Vec<f64>, p: f64) -> Option<(f64, f64)> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let last = values.len() - 1;
    let rank = |q: f64| values[((q / 100.0 * last as f64).round() as usize).min(last)];
    Some((rank(p), rank(100.0 - p)))
}

/// Percentile at each end of the default speed colour scale: a few extreme samples (a
/// leader's swing, a start-up transient) must not flatten the rest into one colour.
pub const SPEED_PERCENTILE: f64 = 1.0;

/// A linear axis range around the data, with `pad` of the span on each side; a flat or empty
/// range becomes a unit range around its value.
pub fn padded_range(min: f64, max: f64, pad: f64) -> (f64, f64) {
    if !(min.is_finite() && max.is_finite()) || min > max {
        return (0.0, 1.0);
    }
    let span = max - min;
    if span <= 1e-12 * (1.0 + min.abs().max(max.abs())) {
        let half = 0.5 * (1.0_f64).max(min.abs() * 0.1);
        return (min - half, max + half);
    }
    (min - pad * span, max + pad * span)
}

/// The speed range of a colour scale: the data's, or what the settings fix.
pub fn colour_range(
    data: Option<(f64, f64)>,
    min_mps: Option<f64>,
    max_mps: Option<f64>,
) -> Result<(f64, f64), PlotError> {
    for (end, v) in [(ScaleEnd::Low, min_mps), (ScaleEnd::High, max_mps)] {
        if let Some(speed_mps) = v.filter(|v| !v.is_finite()) {
            return Err(PlotError::SpeedNotFinite { end, speed_mps });
        }
    }
    let (lo, hi) = data.unwrap_or((0.0, 1.0));
    let (lo, hi) = (min_mps.unwrap_or(lo), max_mps.unwrap_or(hi));
    if lo > hi {
        return Err(PlotError::SpeedRange {
            lo_mps: lo,
            hi_mps: hi,
        });
    }
    Ok((lo, hi))
}

/// The smallest and largest finite values.
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Splits a line at missing values: each run of consecutive finite points is one piece.
pub fn split_at_gaps(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            current.push((x, y));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_range_drops_the_extremes() {
        // 98 samples at 20 m/s, one at 0 and one at 40: the 1st–99th percentiles are 20.
        let mut v = vec![20.0; 98];
        v.extend([0.0, 40.0, f64::NAN]);
        assert_eq!(robust_range(&mut v, 1.0), Some((20.0, 20.0)));
        let mut ramp: Vec<f64> = (0..=100).map(f64::from).collect();
        assert_eq!(robust_range(&mut ramp, 1.0), Some((1.0, 99.0)));
        assert_eq!(robust_range(&mut vec![f64::NAN], 1.0), None);
    }

    #[test]
    fn lines_split_at_missing_points() {
        let nan = f64::NAN;
        let p = [
            (1.0, 1.0),
            (2.0, 2.0),
            (3.0, nan),
            (4.0, 4.0),
            (5.0, nan),
            (6.0, nan),
        ];
        assert_eq!(
            split_at_gaps(&p),
            vec![vec![(1.0, 1.0), (2.0, 2.0)], vec![(4.0, 4.0)]]
        );
        assert!(split_at_gaps(&[(1.0, nan)]).is_empty());
    }

    #[test]
    fn colour_range_from_data_or_flags() {
        assert_eq!(
            colour_range(Some((1.0, 8.0)), None, None).unwrap(),
            (1.0, 8.0)
        );
        assert_eq!(
            colour_range(Some((1.0, 8.0)), Some(0.0), None).unwrap(),
            (0.0, 8.0)
        );
        assert!(colour_range(Some((1.0, 8.0)), Some(9.0), None).is_err());
        assert!(colour_range(None, Some(f64::NAN), None).is_err());
    }

    #[test]
    fn ranges() {
        assert_eq!(padded_range(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(padded_range(5.0, 5.0, 0.1), (4.5, 5.5));
        assert_eq!(padded_range(f64::NAN, 1.0, 0.1), (0.0, 1.0));
        assert_eq!(
            finite_range([3.0, f64::NAN, -1.0, f64::INFINITY]),
            Some((-1.0, 3.0))
        );
        assert_eq!(finite_range([f64::NAN]), None);
    }
}
