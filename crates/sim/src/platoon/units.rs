//! The cut of the followers into units of consecutive vehicles, and their evaluation split
//! between rayon's threads. A unit never starts at a vehicle that reads its predecessor's
//! acceleration of the same pass, and each vehicle is computed by the same code from the same
//! inputs whatever the cut, so the result does not depend on the number of threads.

use std::ops::Range;

use super::gather::Scratch;
use super::kernels::Vectorises;
use super::layout::{Layout, Piece, Segment, Stage, UnitOut};
use super::Platoon;

/// Consecutive followers evaluated in order by one thread.
#[derive(Debug, Clone)]
pub(super) struct Unit {
    pub(super) vehicles: Range<usize>,
    pub(super) pieces: Vec<Piece>,
    pub(super) scratch: Scratch,
}

impl Platoon {
    /// Cuts the followers into units of about `unit_vehicles`, each starting where no
    /// vehicle reads its predecessor's acceleration of the same pass, and the units into
    /// pieces of one segment; `perceiving[k]`: follower k reads its sensors.
    pub(super) fn units(
        layout: &Layout,
        segments: &[Segment],
        reads_pass_accel: &[bool],
        unit_vehicles: usize,
        perceiving: &[bool],
    ) -> Vec<Unit> {
        let (offset, n) = (layout.offset, layout.n);
        let mut bounds = vec![offset];
        let mut start = offset;
        for (i, &reads) in reads_pass_accel.iter().enumerate().take(n).skip(offset + 1) {
            if i - start >= unit_vehicles && !reads {
                bounds.push(i);
                start = i;
            }
        }
        bounds.push(n);
        let lag_end = |i: usize| layout.own_lag[i].max(layout.pred_lag[i]) + 1;
        bounds
            .windows(2)
            .filter(|w| w[0] < w[1])
            .map(|w| {
                let vehicles = w[0]..w[1];
                let pieces: Vec<Piece> = segments
                    .iter()
                    .enumerate()
                    .filter_map(|(s, seg)| {
                        let seg_end = seg.start + seg.models.len();
                        let lo = seg.start.max(vehicles.start);
                        let hi = seg_end.min(vehicles.end);
                        (lo < hi).then(|| Piece {
                            segment: s,
                            vehicles: lo..hi,
                            lags: layout.own_lag[lo]..lag_end(hi - 1),
                            bounded: (lo..hi).any(|i| {
                                layout.accel_min[i] > f64::NEG_INFINITY
                                    || layout.accel_max[i] < f64::INFINITY
                            }),
                            one_lag_each: (lo..hi).all(|i| {
                                layout.pred_lag[i] == layout.own_lag[i]
                                    && layout.own_lag[i] == layout.own_lag[lo] + (i - lo)
                            }),
                            zero_delay: (lo..hi).all(|i| {
                                layout.delays_s[layout.own_lag[i]] == 0.0
                                    && layout.delays_s[layout.pred_lag[i]] == 0.0
                            }),
                            vectorised: seg
                                .models
                                .visit(lo - seg.start..hi - seg.start, Vectorises),
                            perceives: (lo..hi)
                                .any(|i| perceiving.get(i - offset).copied().unwrap_or(false)),
                            views: layout.earlier.iter().any(|e| (lo..hi).contains(&e.vehicle)),
                        })
                    })
                    .collect();
                let longest = pieces.iter().map(|p| p.vehicles.len()).max().unwrap_or(0);
                Unit {
                    vehicles,
                    pieces,
                    scratch: Scratch::new(longest),
                }
            })
            .collect()
    }
}

/// Evaluates `units` (consecutive, covering `dy` and `accel`), splitting them between threads.
pub(super) fn eval_units(
    layout: &Layout,
    segments: &[Segment],
    units: &mut [Unit],
    s: Stage<'_>,
    dy: &mut [f64],
    accel: &mut [f64],
) {
    match units {
        [] => {}
        [unit] => {
            let first = unit.vehicles.start;
            let mut out = UnitOut {
                dy,
                accel_mps2: accel,
                first,
            };
            layout.eval_unit(segments, unit, s, &mut out, s.wide);
        }
        _ => {
            let (left, right) = units.split_at_mut(units.len() / 2);
            let cut = right[0].vehicles.start - left[0].vehicles.start;
            let (dy_l, dy_r) = dy.split_at_mut(2 * cut);
            let (a_l, a_r) = accel.split_at_mut(cut);
            rayon::join(
                || eval_units(layout, segments, left, s, dy_l, a_l),
                || eval_units(layout, segments, right, s, dy_r, a_r),
            );
        }
    }
}
