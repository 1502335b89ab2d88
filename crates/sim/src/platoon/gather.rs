//! What each driver sees, read from the integrator's history at its delays (through the flat
//! table where every driver of a piece reads one lag of its own), and the model evaluated
//! over the gathered arrays, or vehicle by vehicle where a driver reads its predecessor's
//! acceleration of the same pass.

use std::ops::Range;

use stopgo_dde::{GatherOptions, LagView, Past};
use stopgo_model::{ring_predecessor, CarFollowing, Observation};

use super::layout::{Layout, Piece, Stage, UnitOut};
use crate::imperfections::perception::Seen;

/// Per-unit work space for the gathered delayed states (one slot per vehicle of the longest
/// piece: its predecessor's position and speed and its own, as it sees them), allocated once.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    pub(super) pred_x_m: Vec<f64>,
    pub(super) pred_v_mps: Vec<f64>,
    pub(super) x_m: Vec<f64>,
    pub(super) v_mps: Vec<f64>,
}

impl Scratch {
    pub(super) fn new(len: usize) -> Self {
        Scratch {
            pred_x_m: vec![0.0; len],
            pred_v_mps: vec![0.0; len],
            x_m: vec![0.0; len],
            v_mps: vec![0.0; len],
        }
    }
}

impl Layout {
    /// What vehicle i sees, `[x_j, v_j, x_i, v_i]` (its predecessor j's position and speed,
    /// unwrapped on a ring, then its own), through the views of its own lag and its
    /// predecessor's lag `pl`; the leader's exact motion on an open road.
    #[inline(always)]
    pub(super) fn delayed_states(
        &self,
        i: usize,
        t: f64,
        own: &LagView<'_>,
        pred: &LagView<'_>,
        one_lag: bool,
        pl: usize,
    ) -> [f64; 4] {
        let c = 2 * (i - self.offset);
        if one_lag && i > self.offset {
            // The predecessor's components sit just before the vehicle's, at the same lag.
            return own.values::<4>(c - 2);
        }
        let [xi, vi] = own.values::<2>(c);
        let (xj, vj) = if i > self.offset {
            let cj = c - 2;
            (pred.value(cj), pred.value(cj + 1))
        } else if self.offset == 1 {
            let (x, v, _) = self.leader_seen(t - self.delays_s[pl]);
            (x, v)
        } else {
            // Vehicle 0 on a ring follows the last one, a lap ahead.
            let cj = 2 * (self.n - 1);
            let wrap = self.ring_length_m.unwrap_or(0.0);
            (pred.value(cj) + wrap, pred.value(cj + 1))
        };
        [xj, vj, xi, vi]
    }

    /// Speed of the vehicle `n` ahead of `i` (clamped at the leader on an open road).
    pub(super) fn speed_ahead(
        &self,
        i: usize,
        n: usize,
        t: f64,
        pred: &LagView<'_>,
        pl: usize,
    ) -> f64 {
        let k = if self.offset == 1 {
            i.saturating_sub(n)
        } else {
            (i + self.n * n.div_ceil(self.n.max(1)) - n) % self.n
        };
        if self.offset == 1 && k == 0 {
            self.leader_seen(t - self.delays_s[pl]).1
        } else {
            pred.value(2 * (k - self.offset) + 1)
        }
    }

    /// What vehicle i's law reads at t without sensors (its gap, relative speed and speed at
    /// its input delays), computed as [`Layout::eval_piece_in_order`] computes it.
    pub(super) fn true_seen(&self, i: usize, t: f64, past: &Past<'_>) -> Seen {
        let (ol, pl) = (self.own_lag[i], self.pred_lag[i]);
        let own = past.lag(ol);
        let pred = if pl == ol { own } else { past.lag(pl) };
        let [mut xj, mut vj, xi, vi] = self.delayed_states(i, t, &own, &pred, pl == ol, pl);
        let mut length_m = self.pred_length_m[i];
        if !self.earlier.is_empty() {
            if let Some(e) = self.earlier_seen(i, t, self.delays_s[pl], &pred) {
                (xj, vj, length_m) = (e.x_m, e.v_mps, e.length_m);
            }
        }
        Seen {
            spacing_m: xj - xi,
            gap_m: xj - xi - length_m,
            dv_mps: vj - vi,
            speed_mps: vi,
        }
    }

    /// Evaluates the piece `vehicles` of one segment (parameters `params`): gathers what each
    /// driver sees, then evaluates the model over the gathered arrays.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn eval_piece<P>(
        &self,
        params: &[P],
        piece: &Piece,
        s: Stage<'_>,
        scratch: &mut Scratch,
        out: &mut UnitOut<'_>,
        accel: impl Fn(&P, Observation) -> f64 + Copy,
    ) {
        // Two builds of the loop: a test inside it would slow the small platoons' hot loop.
        if self.prefetch {
            self.eval_piece_with::<P, true>(params, piece, s, scratch, out, accel);
        } else {
            self.eval_piece_with::<P, false>(params, piece, s, scratch, out, accel);
        }
    }

    #[inline(always)]
    pub(super) fn eval_piece_with<P, const PREFETCH: bool>(
        &self,
        params: &[P],
        piece: &Piece,
        s: Stage<'_>,
        scratch: &mut Scratch,
        out: &mut UnitOut<'_>,
        accel: impl Fn(&P, Observation) -> f64,
    ) {
        let (vehicles, bounded) = (piece.vehicles.clone(), piece.bounded);
        let m = vehicles.len();
        let Scratch {
            pred_x_m,
            pred_v_mps,
            x_m,
            v_mps,
        } = scratch;
        let (pred_x_m, pred_v_mps, x_m, v_mps) = (
            &mut pred_x_m[..m],
            &mut pred_v_mps[..m],
            &mut x_m[..m],
            &mut v_mps[..m],
        );
        let first = vehicles.start;
        let (own_lag, pred_lag) = (
            &self.own_lag[vehicles.clone()],
            &self.pred_lag[vehicles.clone()],
        );
        const AHEAD: usize = 8;
        // Where every vehicle reads one lag and its predecessor's components sit just before
        // its own (all but the first follower, who reads the leader or the ring's last
        // vehicle), the flat table gathers them in one pass; the general loop does the rest.
        let skip = usize::from(first == self.offset);
        let flat = s.flat && piece.one_lag_each && skip < m;
        let rows = match flat {
            true => s.past.rows(piece.lags.start + skip..piece.lags.end),
            false => None,
        };
        let general = match rows {
            // Zero delays read the current stage state, as the lag views do.
            None if flat && piece.zero_delay => {
                let c = 2 * (first - self.offset);
                for (k, y) in s.y[c..c + 2 * m].chunks_exact(2).enumerate().skip(skip) {
                    pred_x_m[k] = s.y[c + 2 * k - 2];
                    pred_v_mps[k] = s.y[c + 2 * k - 1];
                    (x_m[k], v_mps[k]) = (y[0], y[1]);
                }
                0..skip
            }
            Some(rows) => {
                let opts = GatherOptions {
                    simd: s.wide,
                    prefetch: PREFETCH,
                };
                let c = 2 * (first + skip - self.offset) - 2;
                rows.gather4(
                    c,
                    2,
                    [
                        &mut pred_x_m[skip..],
                        &mut pred_v_mps[skip..],
                        &mut x_m[skip..],
                        &mut v_mps[skip..],
                    ],
                    opts,
                );
                0..skip
            }
            None => 0..m,
        };
        for k in general {
            let i = first + k;
            let c = 2 * (i - self.offset);
            if PREFETCH && k + AHEAD < m {
                s.past.lag(own_lag[k + AHEAD]).prefetch(c + 2 * AHEAD - 2);
            }
            let (ol, pl) = (own_lag[k], pred_lag[k]);
            let own = s.past.lag(ol);
            let pred = if pl == ol { own } else { s.past.lag(pl) };
            let [xj, vj, xi, vi] = self.delayed_states(i, s.t, &own, &pred, pl == ol, pl);
            (pred_x_m[k], pred_v_mps[k], x_m[k], v_mps[k]) = (xj, vj, xi, vi);
        }
        // The model over contiguous arrays: this loop vectorises.
        let accel_out = &mut out.accel_mps2[vehicles.start - out.first..][..m];
        let pred_length_m = &self.pred_length_m[vehicles.clone()];
        let seen = |k: usize| {
            let spacing_m = pred_x_m[k] - x_m[k];
            Observation {
                spacing_m,
                gap_m: spacing_m - pred_length_m[k],
                speed_mps: v_mps[k],
                dv_mps: pred_v_mps[k] - v_mps[k],
                leader_accel_mps2: 0.0,
                speed_n_ahead_mps: pred_v_mps[k],
            }
        };
        if piece.perceives {
            // Perceiving vehicles read their sensors' held values instead (a loop of its own:
            // the test would slow the others').
            let f = first - self.offset;
            let (lo, hi) = (
                &self.accel_min[vehicles.clone()],
                &self.accel_max[vehicles.clone()],
            );
            for k in 0..m {
                let obs = match s.seeing.perceives(f + k) {
                    true => s.seeing.observe(f + k, seen(k), pred_v_mps[k], 1, false),
                    false => seen(k),
                };
                let a = accel(&params[k], obs);
                accel_out[k] = if bounded { a.max(lo[k]).min(hi[k]) } else { a };
            }
        } else if bounded {
            let (lo, hi) = (
                &self.accel_min[vehicles.clone()],
                &self.accel_max[vehicles.clone()],
            );
            for k in 0..m {
                accel_out[k] = accel(&params[k], seen(k)).max(lo[k]).min(hi[k]);
            }
        } else {
            for k in 0..m {
                accel_out[k] = accel(&params[k], seen(k));
            }
        }
        self.reuse_piece(vehicles, &s, out);
    }

    /// Evaluates a piece vehicle by vehicle, for models that read the predecessor's
    /// acceleration (computed earlier in this pass when the data are current) or speeds
    /// further ahead, and those that do not vectorise.
    // The two switches are passed apart so that each inlined call site keeps its branches
    // constant; a struct of them would read no better.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn eval_piece_in_order<M: CarFollowing>(
        &self,
        params: &[M],
        vehicles: Range<usize>,
        bounded: bool,
        views: bool,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
        accel: impl Fn(&M, Observation) -> f64,
    ) {
        let (m, first) = (vehicles.len(), vehicles.start);
        let (own_lag, pred_lag) = (
            &self.own_lag[vehicles.clone()],
            &self.pred_lag[vehicles.clone()],
        );
        let (lo, hi) = (
            &self.accel_min[vehicles.clone()],
            &self.accel_max[vehicles.clone()],
        );
        let params = &params[..m];
        for k in 0..m {
            let (p, i) = (&params[k], first + k);
            let (ol, pl) = (own_lag[k], pred_lag[k]);
            let own = s.past.lag(ol);
            let pred = if pl == ol { own } else { s.past.lag(pl) };
            let [mut xj, mut vj, xi, vi] = self.delayed_states(i, s.t, &own, &pred, pl == ol, pl);
            let mut length_m = self.pred_length_m[i];
            let mut earlier = None;
            if views {
                if let Some(e) = self.earlier_seen(i, s.t, self.delays_s[pl], &pred) {
                    (xj, vj, length_m, earlier) = (e.x_m, e.v_mps, e.length_m, Some(e.ahead));
                }
            }
            let aj = if !M::READS_LEADER_ACCEL {
                0.0
            } else if let Some(ahead) = earlier {
                self.earlier_accel(ahead, s.t, self.delays_s[pl], &pred)
            } else if i == self.offset && self.offset == 1 {
                self.leader_seen(s.t - self.delays_s[pl]).2
            } else if self.delays_s[pl] == 0.0 && i > 0 {
                // Computed earlier in this pass: the predecessor's current acceleration (its
                // unit is this one, see `Platoon::units`), after its noise and lag.
                let k = i - 1 - self.offset;
                if s.actuation.rewrites(k) {
                    let command = out.accel_mps2[i - 1 - out.first];
                    s.actuation
                        .actual_accel_mps2(self, k, command, s.seeing.noise_mps2, s.y)
                } else {
                    out.dy[2 * (i - 1 - out.first) + 1]
                }
            } else {
                let j = ring_predecessor(i, self.n);
                pred.derivative(2 * (j - self.offset) + 1)
            };
            let n = p.predecessors();
            let truth = Observation {
                spacing_m: xj - xi,
                gap_m: xj - xi - length_m,
                speed_mps: vi,
                dv_mps: vj - vi,
                leader_accel_mps2: aj,
                speed_n_ahead_mps: if n > 1 {
                    self.speed_ahead(i, n as usize, s.t, &pred, pl)
                } else {
                    vj
                },
            };
            // What the imperfections make of it (V2V's held values, the sensors').
            let obs = s
                .seeing
                .observe(i - self.offset, truth, vj, n, M::READS_LEADER_ACCEL);
            let mut a = accel(p, obs);
            if bounded {
                a = a.max(lo[k]).min(hi[k]);
            }
            out.accel_mps2[i - out.first] = a;
            if M::READS_LEADER_ACCEL {
                // The next vehicle may read it.
                self.write(i, s.y, out, a);
            }
        }
        if !M::READS_LEADER_ACCEL {
            self.reuse_piece(vehicles, &s, out);
        }
    }
}
