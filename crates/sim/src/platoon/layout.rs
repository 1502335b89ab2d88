//! What every evaluation of the platoon reads and none changes: per vehicle its lags, its
//! predecessor's length and its acceleration bounds; the runs of consecutive followers with
//! one model; the leader's prescribed motion.

use std::ops::Range;

use stopgo_dde::Past;
use stopgo_model::{CavRun, HdvRun, OptimalVelocity, RunVisitor};

use super::earlier::Earlier;
use crate::imperfections::Seeing;
use crate::leader::Leader;

/// The parameters of a run of consecutive followers with one model type.
#[derive(Debug, Clone)]
pub(super) enum Models {
    Hdv(HdvRun),
    Cav(CavRun),
}

impl Models {
    pub(super) fn len(&self) -> usize {
        match self {
            Models::Hdv(run) => run.len(),
            Models::Cav(run) => run.len(),
        }
    }

    /// Runs `visitor` on the run's vehicles `range`, compiled for their model.
    #[inline(always)]
    pub(super) fn visit<V: RunVisitor>(&self, range: Range<usize>, visitor: V) -> V::Output {
        match self {
            Models::Hdv(run) => run.visit(range, visitor),
            Models::Cav(run) => run.visit(range, visitor),
        }
    }
}

/// A run of followers `start..start + len` with one model type.
#[derive(Debug, Clone)]
pub(super) struct Segment {
    pub(super) start: usize,
    pub(super) models: Models,
}

/// What every evaluation reads and none changes.
pub(super) struct Layout {
    pub(super) ov: OptimalVelocity,
    pub(super) leader: Option<Leader>,
    /// Leader's position at t = 0 (open road).
    pub(super) leader_x0_m: f64,
    pub(super) ring_length_m: Option<f64>,
    /// Number of vehicles, the open-road leader included.
    pub(super) n: usize,
    /// 1 on an open road (vehicle 0 is not in the state), 0 on a ring.
    pub(super) offset: usize,
    /// Per vehicle: its predecessor's length (the last vehicle's for vehicle 0 on a ring).
    pub(super) pred_length_m: Vec<f64>,
    pub(super) accel_min: Vec<f64>,
    pub(super) accel_max: Vec<f64>,
    /// Per vehicle: lag ids of its own data and of its predecessors' data. Each vehicle has
    /// its own lags, in vehicle order, so the lags of consecutive vehicles form a range.
    pub(super) own_lag: Vec<usize>,
    pub(super) pred_lag: Vec<usize>,
    pub(super) delays_s: Vec<f64>,
    /// Ask for the history rows a few vehicles ahead: worth it once the history no longer
    /// fits the caches; while it fits, the extra loads only cost.
    pub(super) prefetch: bool,
    /// What followers whose predecessor changed at a lane event saw before
    /// ([`super::earlier`]), by vehicle, each vehicle's in time order.
    pub(super) earlier: Vec<Earlier>,
}

/// Followers from which the gather loop prefetches (a history of ~2 · 16 rows · 2 · 8 bytes
/// per follower: 16 MB here, about where it outgrows a core's share of a last-level cache).
pub(super) const PREFETCH_FROM: usize = 1 << 15;

/// Part of a segment inside one unit.
#[derive(Debug, Clone)]
pub(super) struct Piece {
    pub(super) segment: usize,
    pub(super) vehicles: Range<usize>,
    /// The lags its vehicles read (own and predecessors').
    pub(super) lags: Range<usize>,
    /// Some vehicle has acceleration bounds (eq. 2); without, the clamp is skipped.
    pub(super) bounded: bool,
    /// Each vehicle reads its own and its predecessor's data at one lag, the k-th vehicle
    /// the k-th lag of `lags`: the gather can then use the flat [`Past::rows`].
    pub(super) one_lag_each: bool,
    /// Every delay of the piece is zero: what the drivers see is the current stage state.
    pub(super) zero_delay: bool,
    /// Its drivers' model evaluates them all in the vectorised loop
    /// ([`CarFollowing::vectorises`]).
    pub(super) vectorised: bool,
    /// Some vehicle of it reads its sensors' held values ([`crate::imperfections`]).
    pub(super) perceives: bool,
    /// Some vehicle of it still sees, at some delay, the predecessor it had before a lane
    /// event ([`super::earlier`]): the piece goes vehicle by vehicle.
    pub(super) views: bool,
}

/// What one evaluation of a unit writes: its followers' derivatives and accelerations.
pub(super) struct UnitOut<'a> {
    /// `dy` of the unit's followers (components `2·(first − offset)` on).
    pub(super) dy: &'a mut [f64],
    /// Accelerations of the unit's followers.
    pub(super) accel_mps2: &'a mut [f64],
    /// Index of the unit's first follower.
    pub(super) first: usize,
}

/// The inputs of one right-hand-side evaluation.
#[derive(Clone, Copy)]
pub(super) struct Stage<'a> {
    pub(super) t: f64,
    pub(super) y: &'a [f64],
    pub(super) past: &'a Past<'a>,
    /// The previous evaluation was at this stage's time: settled pieces reuse its accelerations.
    pub(super) same_time: bool,
    /// Use the AVX2 build where the CPU has it.
    pub(super) wide: bool,
    /// Gather through the flat table where it applies, and evaluate the pieces that vectorise
    /// in one loop; off (tests), every piece goes vehicle by vehicle through the lag views.
    pub(super) flat: bool,
    /// What turns commands into accelerations, for a CACC that reads a predecessor's
    /// acceleration of this pass.
    pub(super) actuation: &'a super::actuation::Actuation,
    /// What the imperfections change in this step ([`crate::imperfections`]).
    pub(super) seeing: Seeing<'a>,
}

impl Layout {
    /// The leader as seen at `t_s`: absolute position, speed, acceleration.
    #[inline]
    pub(super) fn leader_seen(&self, t_s: f64) -> (f64, f64, f64) {
        match &self.leader {
            Some(l) => {
                let s = l.state(t_s);
                (self.leader_x0_m + s.x_m, s.v_mps, s.a_mps2)
            }
            None => (0.0, 0.0, 0.0),
        }
    }

    /// `dy` for vehicle `i` from its acceleration: `x' = v`, `v' = a`, except that a vehicle
    /// at standstill does not reverse.
    #[inline(always)]
    pub(super) fn write(&self, i: usize, y: &[f64], out: &mut UnitOut<'_>, a: f64) {
        let v = y[2 * (i - self.offset) + 1];
        let local = 2 * (i - out.first);
        out.dy[local] = v;
        out.dy[local + 1] = if v <= 0.0 { a.max(0.0) } else { a };
    }

    /// Writes `dy` from the accelerations held for `vehicles` (just computed, or those of the
    /// previous evaluation at the same time), as [`Layout::write`] does; with the drivers'
    /// noise of this step added (then the bounds again) when the run has any, in the same
    /// pass.
    #[inline(always)]
    pub(super) fn reuse_piece(&self, vehicles: Range<usize>, s: &Stage<'_>, out: &mut UnitOut<'_>) {
        let c = 2 * (vehicles.start - self.offset)..2 * (vehicles.end - self.offset);
        let local = vehicles.start - out.first..vehicles.end - out.first;
        let dy = &mut out.dy[2 * local.start..2 * local.end];
        let accel = &out.accel_mps2[local];
        let rows = dy
            .chunks_exact_mut(2)
            .zip(s.y[c].chunks_exact(2))
            .zip(accel);
        if s.seeing.noise_mps2.is_empty() {
            for ((dy, y), &a) in rows {
                let v = y[1];
                dy[0] = v;
                dy[1] = if v <= 0.0 { a.max(0.0) } else { a };
            }
            return;
        }
        let followers = vehicles.start - self.offset..vehicles.end - self.offset;
        let noise = &s.seeing.noise_mps2[followers];
        let (lo, hi) = (&self.accel_min[vehicles.clone()], &self.accel_max[vehicles]);
        for ((((dy, y), &a), &xi), (&lo, &hi)) in rows.zip(noise).zip(lo.iter().zip(hi)) {
            let v = y[1];
            let a = (a + xi).max(lo).min(hi);
            dy[0] = v;
            dy[1] = if v <= 0.0 { a.max(0.0) } else { a };
        }
    }
}
