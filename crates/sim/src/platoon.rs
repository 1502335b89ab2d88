//! The platoon as a delay-differential system: each follower's position and speed are two
//! components of the state, `x_i' = v_i` (current) and `v_i' = a_i(what driver i sees)`, where
//! what it sees is read from the integrator's history at the driver's delays.
//!
//! How the right-hand side is evaluated, fastest first (`docs/performance.md` has the figures):
//! - Vehicles are grouped into runs of one model type ([`Models`]), and each run is evaluated by
//!   a loop specialised for that type: no dispatch per vehicle.
//! - Within a run the delayed observations are gathered first into contiguous arrays, then the
//!   model is evaluated over them in a second loop that the compiler vectorises (the OV models'
//!   `tanh` is branch-free for that; the IDM with δ = 4 has a form without the test of δ).
//!   Models that read the predecessor's acceleration of the same pass (CACC without
//!   communication delay), and IDM drivers with δ ≠ 4 (whose `powf` a vectorised loop would
//!   compute for every driver), are evaluated vehicle by vehicle instead. The model equations
//!   stay in `stopgo-model`, one file per model; this file only feeds them.
//! - Where every driver of a run reads one lag of its own, the gather goes through the
//!   integrator's flat table ([`Past::rows`]): each driver's four delayed components (its
//!   predecessor's position and speed, its own) in one 256-bit register. Zero delays read the
//!   current stage state directly. Both give the lag views' bits.
//! - The inner loops are also compiled for AVX2 and AVX-512 and the widest the CPU has runs;
//!   without FMA every build rounds alike, so results do not depend on the CPU.
//! - A driver who sees only the past (every input delayed) computes the same acceleration at
//!   every evaluation at one time: RK4's second and third stages, and a step's last stage and
//!   the next step's first. The integrator says when that holds ([`Past::settled`]); the
//!   accelerations of the previous evaluation are then reused, bit for bit, so RK4 evaluates
//!   those drivers' models twice per step instead of four times.
//! - Large platoons are cut into units of consecutive vehicles, evaluated in parallel. A unit
//!   never starts at a vehicle that reads its predecessor's acceleration of the same pass, and
//!   every vehicle is computed by the same code from the same inputs whatever the units, so the
//!   result does not depend on the number of threads.

use std::ops::Range;

use stopgo_dde::{DelaySystem, GatherOptions, LagView, Past, StageKey};
use stopgo_model::{
    ring_predecessor, AccParams, CaccMultiParams, CaccParams, CavController, FvdmParams, HdvModel,
    IdmParams, LinearCavParams, LinearHdvParams, Observation, OptimalVelocity, OvmParams,
};

use crate::leader::Leader;
use crate::population::{Driver, Population};

/// Followers per unit of parallel work: big enough that a unit's work (tens of microseconds)
/// dwarfs the cost of handing it to a thread; platoons up to this size run on one thread.
pub const UNIT_VEHICLES: usize = 8192;

/// The parameters of a run of consecutive followers with one model type.
#[derive(Debug, Clone)]
enum Models {
    Ovm(Vec<OvmParams>),
    Fvdm(Vec<FvdmParams>),
    Idm(Vec<IdmParams>),
    LinearHdv(Vec<LinearHdvParams>),
    LinearCav(Vec<LinearCavParams>),
    Acc(Vec<AccParams>),
    Cacc(Vec<CaccParams>),
    CaccMulti(Vec<CaccMultiParams>),
}

/// A run of followers `start..start + len` with one model type.
#[derive(Debug, Clone)]
struct Segment {
    start: usize,
    models: Models,
}

/// An acceleration override (SPEC §3 `disturbances`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Override {
    pub vehicle: usize,
    pub accel_mps2: f64,
    pub start_s: f64,
    /// `start_s + duration_s`, kept so that the window test needs no addition per step.
    pub end_s: f64,
    pub duration_s: f64,
}

/// What every evaluation reads and none changes.
struct Layout {
    ov: OptimalVelocity,
    leader: Option<Leader>,
    /// Leader's position at t = 0 (open road).
    leader_x0_m: f64,
    ring_length_m: Option<f64>,
    /// Number of vehicles, the open-road leader included.
    n: usize,
    /// 1 on an open road (vehicle 0 is not in the state), 0 on a ring.
    offset: usize,
    /// Per vehicle: its predecessor's length (the last vehicle's for vehicle 0 on a ring).
    pred_length_m: Vec<f64>,
    accel_min: Vec<f64>,
    accel_max: Vec<f64>,
    /// Per vehicle: lag ids of its own data and of its predecessors' data. Each vehicle has
    /// its own lags, in vehicle order, so the lags of consecutive vehicles form a range.
    own_lag: Vec<usize>,
    pred_lag: Vec<usize>,
    delays_s: Vec<f64>,
    /// Ask for the history rows a few vehicles ahead: worth it once the history no longer
    /// fits the caches; while it fits, the extra loads only cost.
    prefetch: bool,
}

/// Followers from which the gather loop prefetches (a history of ~2 · 16 rows · 2 · 8 bytes
/// per follower: 16 MB here, about where it outgrows a core's share of a last-level cache).
const PREFETCH_FROM: usize = 1 << 15;

/// Part of a segment inside one unit.
#[derive(Debug, Clone)]
struct Piece {
    segment: usize,
    vehicles: Range<usize>,
    /// The lags its vehicles read (own and predecessors').
    lags: Range<usize>,
    /// Some vehicle has acceleration bounds (eq. 2); without, the clamp is skipped.
    bounded: bool,
    /// Each vehicle reads its own and its predecessor's data at one lag, the k-th vehicle
    /// the k-th lag of `lags`: the gather can then use the flat [`Past::rows`].
    one_lag_each: bool,
    /// Every delay of the piece is zero: what the drivers see is the current stage state.
    zero_delay: bool,
    /// An IDM piece whose drivers all have δ = 4: evaluated by the vectorised loop.
    idm_delta4: bool,
}

/// Per-unit work space for the gathered delayed states (one slot per vehicle of the longest
/// piece: its predecessor's position and speed and its own, as it sees them), allocated once.
#[derive(Debug, Clone, Default)]
struct Scratch {
    pred_x_m: Vec<f64>,
    pred_v_mps: Vec<f64>,
    x_m: Vec<f64>,
    v_mps: Vec<f64>,
}

impl Scratch {
    fn new(len: usize) -> Self {
        Scratch {
            pred_x_m: vec![0.0; len],
            pred_v_mps: vec![0.0; len],
            x_m: vec![0.0; len],
            v_mps: vec![0.0; len],
        }
    }
}

/// Consecutive followers evaluated in order by one thread.
#[derive(Debug, Clone)]
struct Unit {
    vehicles: Range<usize>,
    pieces: Vec<Piece>,
    scratch: Scratch,
}

/// The followers of a [`Population`] as a [`DelaySystem`].
pub struct Platoon {
    layout: Layout,
    segments: Vec<Segment>,
    units: Vec<Unit>,
    overrides: Vec<Override>,
    /// Per follower: the acceleration of the last evaluation (clamped to the bounds, before
    /// the no-reverse rule and overrides), and that evaluation's time.
    accel_mps2: Vec<f64>,
    accel_key: Option<StageKey>,
    fast: FastPaths,
}

/// The platoon's fast paths, each of which must give the plain evaluation's bits (tests turn
/// each off to compare; a run has them all on).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FastPaths {
    /// Use the AVX2/AVX-512 builds of the inner loops where the CPU has them.
    pub simd: bool,
    /// Reuse the accelerations of drivers who see only the past at a repeated stage time.
    pub reuse_settled: bool,
    /// Gather through the integrator's flat table ([`Past::rows`]) where it applies.
    pub flat_gather: bool,
}

impl FastPaths {
    /// Every fast path on: what a run uses.
    pub const ALL: FastPaths = FastPaths {
        simd: true,
        reuse_settled: true,
        flat_gather: true,
    };
    /// The plain evaluation, the reference the fast paths are checked against.
    pub const NONE: FastPaths = FastPaths {
        simd: false,
        reuse_settled: false,
        flat_gather: false,
    };
}

impl Default for FastPaths {
    fn default() -> Self {
        FastPaths::ALL
    }
}

impl Platoon {
    pub fn new(pop: &Population, leader: Option<Leader>, overrides: Vec<Override>) -> Self {
        Self::with_units(pop, leader, overrides, UNIT_VEHICLES)
    }

    /// As [`Platoon::new`], cut into units of about `unit_vehicles` followers (tests cut
    /// small platoons to check that the cut does not change the results).
    pub fn with_units(
        pop: &Population,
        leader: Option<Leader>,
        overrides: Vec<Override>,
        unit_vehicles: usize,
    ) -> Self {
        let n = pop.len();
        let offset = usize::from(pop.is_open_road());
        let mut delays_s = Vec::new();
        let mut own_lag = vec![0; n];
        let mut pred_lag = vec![0; n];
        // Whether vehicle i reads its predecessor's acceleration computed earlier in the same
        // pass (a CACC without communication delay; not vehicle 0 on a ring, which reads the
        // last vehicle's from the history): a unit must not start there.
        let mut reads_pass_accel = vec![false; n];
        for (i, v) in pop.vehicles.iter().enumerate() {
            let d = match v.driver {
                Driver::Leader => continue,
                Driver::Hdv(m) => m.input_delays(),
                Driver::Cav(c) => {
                    reads_pass_accel[i] =
                        matches!(c, CavController::Cacc(_) | CavController::CaccMulti(_))
                            && c.input_delays().predecessor_s == 0.0
                            && i > 0;
                    c.input_delays()
                }
            };
            delays_s.push(d.own_s);
            own_lag[i] = delays_s.len() - 1;
            pred_lag[i] = if d.predecessor_s == d.own_s {
                own_lag[i]
            } else {
                delays_s.push(d.predecessor_s);
                delays_s.len() - 1
            };
        }
        let mut segments: Vec<Segment> = Vec::new();
        for (i, v) in pop.vehicles.iter().enumerate().skip(offset) {
            macro_rules! push {
                ($variant:ident, $p:expr) => {
                    match segments.last_mut() {
                        Some(Segment {
                            models: Models::$variant(ps),
                            ..
                        }) => ps.push($p),
                        _ => segments.push(Segment {
                            start: i,
                            models: Models::$variant(vec![$p]),
                        }),
                    }
                };
            }
            match v.driver {
                Driver::Leader => {}
                Driver::Hdv(HdvModel::Ovm(p)) => push!(Ovm, p),
                Driver::Hdv(HdvModel::Fvdm(p)) => push!(Fvdm, p),
                Driver::Hdv(HdvModel::Idm(p)) => push!(Idm, p),
                Driver::Hdv(HdvModel::Linear(p)) => push!(LinearHdv, p),
                Driver::Cav(CavController::Linear(p)) => push!(LinearCav, p),
                Driver::Cav(CavController::Acc(p)) => push!(Acc, p),
                Driver::Cav(CavController::Cacc(p)) => push!(Cacc, p),
                Driver::Cav(CavController::CaccMulti(p)) => push!(CaccMulti, p),
            }
        }
        let layout = Layout {
            ov: pop.ov,
            leader,
            leader_x0_m: pop.x0_m[0],
            ring_length_m: pop.ring_length_m,
            n,
            offset,
            pred_length_m: (0..n)
                .map(|i| pop.vehicles[ring_predecessor(i, n)].length_m)
                .collect(),
            accel_min: pop.vehicles.iter().map(|v| v.accel_min_mps2).collect(),
            accel_max: pop.vehicles.iter().map(|v| v.accel_max_mps2).collect(),
            own_lag,
            pred_lag,
            delays_s,
            prefetch: n - offset >= PREFETCH_FROM,
        };
        let units = Self::units(&layout, &segments, &reads_pass_accel, unit_vehicles);
        Platoon {
            accel_mps2: vec![0.0; n - offset],
            accel_key: None,
            fast: FastPaths::ALL,
            layout,
            segments,
            units,
            overrides,
        }
    }

    /// Switches fast paths on or off.
    pub fn set_fast_paths(&mut self, fast: FastPaths) {
        self.fast = fast;
    }

    /// The first vehicle of each unit of parallel work.
    pub fn unit_starts(&self) -> Vec<usize> {
        self.units.iter().map(|u| u.vehicles.start).collect()
    }

    /// Cuts the followers into units of about `unit_vehicles`, each starting where no
    /// vehicle reads its predecessor's acceleration of the same pass, and the units into
    /// pieces of one segment.
    fn units(
        layout: &Layout,
        segments: &[Segment],
        reads_pass_accel: &[bool],
        unit_vehicles: usize,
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
                            idm_delta4: match &seg.models {
                                Models::Idm(ps) => ps[lo - seg.start..hi - seg.start]
                                    .iter()
                                    .all(|p| p.delta == 4.0),
                                _ => false,
                            },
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

    /// State index of vehicle i's position (its speed follows).
    #[inline(always)]
    pub fn component(&self, vehicle: usize) -> usize {
        2 * (vehicle - self.layout.offset)
    }

    /// The vehicle a state component belongs to.
    pub fn vehicle_of(&self, component: usize) -> usize {
        component / 2 + self.layout.offset
    }

    /// The open-road leader, if any.
    pub fn leader(&self) -> Option<&Leader> {
        self.layout.leader.as_ref()
    }

    /// Leader position at t (absolute).
    pub fn leader_position_m(&self, t_s: f64) -> Option<(f64, f64, f64)> {
        self.layout.leader.as_ref().map(|l| {
            let s = l.state(t_s);
            (self.layout.leader_x0_m + s.x_m, s.v_mps, s.a_mps2)
        })
    }

    /// The initial state (and history) at time `t_s ≤ 0`: equilibrium motion.
    pub fn equilibrium_state(pop: &Population, t_s: f64, y: &mut [f64], dy: &mut [f64]) {
        let offset = usize::from(pop.is_open_road());
        for i in offset..pop.len() {
            let c = 2 * (i - offset);
            y[c] = pop.x0_m[i] + pop.v_star_mps * t_s;
            y[c + 1] = pop.v_star_mps;
            dy[c] = pop.v_star_mps;
            dy[c + 1] = 0.0;
        }
    }

    /// Follower count (state components / 2).
    pub fn followers(&self) -> usize {
        self.layout.n - self.layout.offset
    }
}

impl Models {
    fn len(&self) -> usize {
        match self {
            Models::Ovm(p) => p.len(),
            Models::Fvdm(p) => p.len(),
            Models::Idm(p) => p.len(),
            Models::LinearHdv(p) => p.len(),
            Models::LinearCav(p) => p.len(),
            Models::Acc(p) => p.len(),
            Models::Cacc(p) => p.len(),
            Models::CaccMulti(p) => p.len(),
        }
    }
}

/// What one evaluation of a unit writes: its followers' derivatives and accelerations.
struct UnitOut<'a> {
    /// `dy` of the unit's followers (components `2·(first − offset)` on).
    dy: &'a mut [f64],
    /// Accelerations of the unit's followers.
    accel_mps2: &'a mut [f64],
    /// Index of the unit's first follower.
    first: usize,
}

/// The inputs of one right-hand-side evaluation.
#[derive(Clone, Copy)]
struct Stage<'a> {
    t: f64,
    y: &'a [f64],
    past: &'a Past<'a>,
    /// The previous evaluation was at this stage's time: settled pieces reuse its accelerations.
    same_time: bool,
    /// Use the AVX2 build where the CPU has it.
    wide: bool,
    /// Gather through the flat table where it applies.
    flat: bool,
}

impl Layout {
    /// The leader as seen at `t_s`: absolute position, speed, acceleration.
    #[inline]
    fn leader_seen(&self, t_s: f64) -> (f64, f64, f64) {
        match &self.leader {
            Some(l) => {
                let s = l.state(t_s);
                (self.leader_x0_m + s.x_m, s.v_mps, s.a_mps2)
            }
            None => (0.0, 0.0, 0.0),
        }
    }

    /// What vehicle i sees, `[x_j, v_j, x_i, v_i]` (its predecessor j's position and speed,
    /// unwrapped on a ring, then its own), through the views of its own lag and its
    /// predecessor's lag `pl`; the leader's exact motion on an open road.
    #[inline(always)]
    fn delayed_states(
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
    fn speed_ahead(&self, i: usize, n: usize, t: f64, pred: &LagView<'_>, pl: usize) -> f64 {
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

    /// `dy` for vehicle `i` from its acceleration: `x' = v`, `v' = a`, except that a vehicle
    /// at standstill does not reverse.
    #[inline(always)]
    fn write(&self, i: usize, y: &[f64], out: &mut UnitOut<'_>, a: f64) {
        let v = y[2 * (i - self.offset) + 1];
        let local = 2 * (i - out.first);
        out.dy[local] = v;
        out.dy[local + 1] = if v <= 0.0 { a.max(0.0) } else { a };
    }

    /// Evaluates the piece `vehicles` of one segment (parameters `params`): gathers what each
    /// driver sees, then evaluates the model over the gathered arrays.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn eval_piece<P>(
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
    fn eval_piece_with<P, const PREFETCH: bool>(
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
            }
        };
        if bounded {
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
        self.reuse_piece(vehicles, s.y, out);
    }

    /// Evaluates a piece vehicle by vehicle, for models that read the predecessor's
    /// acceleration (computed earlier in this pass when the data are current).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn eval_piece_in_order<P, const NEEDS_ACCEL: bool, const MULTI: bool>(
        &self,
        params: &[P],
        vehicles: Range<usize>,
        bounded: bool,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
        accel: impl Fn(&P, Observation, f64) -> f64,
        predecessors: impl Fn(&P) -> usize,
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
            let [xj, vj, xi, vi] = self.delayed_states(i, s.t, &own, &pred, pl == ol, pl);
            let aj = if !NEEDS_ACCEL {
                0.0
            } else if i == self.offset && self.offset == 1 {
                self.leader_seen(s.t - self.delays_s[pl]).2
            } else if self.delays_s[pl] == 0.0 && i > 0 {
                // Computed earlier in this pass: the predecessor's current acceleration (its
                // unit is this one, see `Platoon::units`).
                out.dy[2 * (i - 1 - out.first) + 1]
            } else {
                let j = ring_predecessor(i, self.n);
                pred.derivative(2 * (j - self.offset) + 1)
            };
            let obs = Observation {
                spacing_m: xj - xi,
                gap_m: xj - xi - self.pred_length_m[i],
                speed_mps: vi,
                dv_mps: vj - vi,
                leader_accel_mps2: aj,
            };
            let far = if MULTI {
                self.speed_ahead(i, predecessors(p), s.t, &pred, pl)
            } else {
                0.0
            };
            let mut a = accel(p, obs, far);
            if bounded {
                a = a.max(lo[k]).min(hi[k]);
            }
            out.accel_mps2[i - out.first] = a;
            if NEEDS_ACCEL {
                // The next vehicle may read it.
                self.write(i, s.y, out, a);
            }
        }
        if !NEEDS_ACCEL {
            self.reuse_piece(vehicles, s.y, out);
        }
    }

    /// Writes `dy` from the accelerations held for `vehicles` (just computed, or those of the
    /// previous evaluation at the same time), as [`Layout::write`] does.
    #[inline(always)]
    fn reuse_piece(&self, vehicles: Range<usize>, y: &[f64], out: &mut UnitOut<'_>) {
        let c = 2 * (vehicles.start - self.offset)..2 * (vehicles.end - self.offset);
        let local = vehicles.start - out.first..vehicles.end - out.first;
        let dy = &mut out.dy[2 * local.start..2 * local.end];
        let accel = &out.accel_mps2[local];
        for ((dy, y), &a) in dy.chunks_exact_mut(2).zip(y[c].chunks_exact(2)).zip(accel) {
            let v = y[1];
            dy[0] = v;
            dy[1] = if v <= 0.0 { a.max(0.0) } else { a };
        }
    }

    /// Evaluates every piece of a unit, in order.
    ///
    /// On x86-64 the same code is also compiled for AVX2 and for AVX-512 and the widest the
    /// CPU has is chosen at run time: wider vectors for the cubics and the model (more drivers
    /// per instruction than the baseline's SSE2). FMA is not enabled (and
    /// Rust never fuses on its own), so every operation rounds as in the baseline build and all
    /// three give the same bits (the test `wide_and_baseline_builds_agree_bit_for_bit`).
    fn eval_unit(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
        wide: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if wide {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has AVX-512F, just checked.
                unsafe { self.eval_unit_avx512(segments, unit, s, out) };
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, just checked.
                unsafe { self.eval_unit_avx2(segments, unit, s, out) };
                return;
            }
        }
        let _ = wide;
        self.eval_unit_body(segments, unit, s, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn eval_unit_avx2(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        self.eval_unit_body(segments, unit, s, out);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn eval_unit_avx512(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        self.eval_unit_body(segments, unit, s, out);
    }

    #[inline(always)]
    fn eval_unit_body(
        &self,
        segments: &[Segment],
        unit: &mut Unit,
        s: Stage<'_>,
        out: &mut UnitOut<'_>,
    ) {
        let ov = self.ov;
        for piece in &unit.pieces {
            let v = piece.vehicles.clone();
            if s.same_time && s.past.all_settled(piece.lags.clone()) {
                self.reuse_piece(v, s.y, out);
                continue;
            }
            let seg = &segments[piece.segment];
            let local = v.start - seg.start..v.end - seg.start;
            let sc = &mut unit.scratch;
            match &seg.models {
                Models::Ovm(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &OvmParams, o| {
                        p.accel_mps2(&ov, o)
                    })
                }
                Models::Fvdm(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &FvdmParams, o| {
                        p.accel_mps2(&ov, o)
                    })
                }
                // All δ = 4: the vectorised loop, without the test of δ.
                Models::Idm(ps) if piece.idm_delta4 && s.flat => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &IdmParams, o| {
                        p.accel_mps2_delta4(o)
                    })
                }
                // Vehicle by vehicle: in a vectorised loop the compiler computes the `powf` of
                // δ ≠ 4 for every driver, also where δ = 4 skips it, and `powf` dominates.
                Models::Idm(ps) => self.eval_piece_in_order::<_, false, false>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &IdmParams, o, _| p.accel_mps2(o),
                    one,
                ),
                Models::LinearHdv(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &LinearHdvParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::LinearCav(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &LinearCavParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::Acc(ps) => {
                    self.eval_piece(&ps[local], piece, s, sc, out, |p: &AccParams, o| {
                        p.accel_mps2(o)
                    })
                }
                Models::Cacc(ps) => self.eval_piece_in_order::<_, true, false>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &CaccParams, o, _| p.accel_mps2(o),
                    one,
                ),
                Models::CaccMulti(ps) => self.eval_piece_in_order::<_, true, true>(
                    &ps[local],
                    v,
                    piece.bounded,
                    s,
                    out,
                    |p: &CaccMultiParams, o, far| p.accel_mps2(o, far),
                    |p: &CaccMultiParams| p.predecessors as usize,
                ),
            }
        }
    }
}

/// Evaluates `units` (consecutive, covering `dy` and `accel`), splitting them between threads.
fn eval_units(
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

/// Predecessor count of single-predecessor models.
fn one<P>(_: &P) -> usize {
    1
}

impl DelaySystem for Platoon {
    type Event = ();

    fn dim(&self) -> usize {
        2 * self.followers()
    }

    fn delays_s(&self) -> &[f64] {
        &self.layout.delays_s
    }

    fn rhs(&mut self, t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let key = past.stage_key();
        let stage = Stage {
            t,
            y,
            past,
            same_time: self.fast.reuse_settled && self.accel_key == Some(key),
            wide: self.fast.simd,
            flat: self.fast.flat_gather,
        };
        self.accel_key = Some(key);
        eval_units(
            &self.layout,
            &self.segments,
            &mut self.units,
            stage,
            dy,
            &mut self.accel_mps2,
        );
        let offset = self.layout.offset;
        for o in &self.overrides {
            if t >= o.start_s && t < o.end_s {
                let c = 2 * (o.vehicle - offset);
                dy[c + 1] = if y[c + 1] <= 0.0 {
                    o.accel_mps2.max(0.0)
                } else {
                    o.accel_mps2
                };
            }
        }
    }
}
