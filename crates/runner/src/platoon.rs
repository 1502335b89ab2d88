//! The platoon as a delay-differential system: each follower's position and speed are two
//! components of the state, `x_i' = v_i` (current) and `v_i' = a_i(what driver i sees)`, where
//! what it sees is read from the integrator's history at the driver's delays.
//!
//! How the right-hand side is evaluated, fastest first (`docs/performance.md` has the figures):
//! - Vehicles are grouped into runs of one model type ([`Models`]), and each run is evaluated by
//!   a loop specialised for that type (a [`RunVisitor`]): no dispatch per vehicle.
//! - Within a run the delayed observations are gathered first into contiguous arrays, then the
//!   model is evaluated over them in a second loop that the compiler vectorises (the OV models'
//!   `tanh` is branch-free for that; the IDM with δ = 4 has a form without the test of δ:
//!   [`CarFollowing::accel_mps2_vectorised`]). Runs the model says do not vectorise
//!   ([`CarFollowing::vectorises`]: those that read the predecessor's acceleration, CACC, or
//!   IDM drivers with δ ≠ 4, whose `powf` a vectorised loop would compute for every driver)
//!   are evaluated vehicle by vehicle instead. The model equations stay in `stopgo-model`, one
//!   file per model; this file only feeds them.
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
use stopgo_model::{CarFollowing, CavRun, HdvRun, Observation, OptimalVelocity, RunVisitor};

use crate::leader::Leader;
use crate::population::{Driver, Population};

/// Followers per unit of parallel work: big enough that a unit's work (tens of microseconds)
/// dwarfs the cost of handing it to a thread; platoons up to this size run on one thread.
const UNIT_VEHICLES: usize = 8192;

/// The parameters of a run of consecutive followers with one model type.
#[derive(Debug, Clone)]
enum Models {
    Hdv(HdvRun),
    Cav(CavRun),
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
    pub end_s: f64,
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
    /// fits the caches (10 % faster at 10⁵ vehicles, 15 % slower at 10³).
    prefetch: bool,
}

/// Followers from which the gather loop prefetches (a history of ~2 · 16 rows · 2 · 8 bytes
/// per follower: 16 MB here, the size of this machine's last-level cache share).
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
    /// Its drivers' model evaluates them all in the vectorised loop
    /// ([`CarFollowing::vectorises`]).
    vectorised: bool,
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
    /// Use the AVX2/AVX-512 builds of the inner loops where the CPU has them, reuse
    /// accelerations at repeated stage times, and gather through the flat table
    /// ([`Past::rows`]) where it applies (tests turn each off to compare).
    wide: bool,
    reuse: bool,
    flat: bool,
}

impl Platoon {
    pub fn new(pop: &Population, leader: Option<Leader>, overrides: Vec<Override>) -> Self {
        Self::with_units(pop, leader, overrides, UNIT_VEHICLES)
    }

    /// As [`Platoon::new`], cut into units of about `unit_vehicles` followers.
    fn with_units(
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
            let (d, reads_accel) = match v.driver {
                Driver::Leader => continue,
                Driver::Hdv(m) => (m.input_delays(), m.reads_leader_accel()),
                Driver::Cav(c) => (c.input_delays(), c.reads_leader_accel()),
            };
            reads_pass_accel[i] = reads_accel && d.predecessor_s == 0.0 && i > 0;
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
            // Onto the last run if it has the vehicle's model, else a new run.
            let models = match (segments.last_mut().map(|s| &mut s.models), v.driver) {
                (_, Driver::Leader) => continue,
                (Some(Models::Hdv(run)), Driver::Hdv(m)) => {
                    run.try_push(m).err().map(HdvRun::new).map(Models::Hdv)
                }
                (Some(Models::Cav(run)), Driver::Cav(c)) => {
                    run.try_push(c).err().map(CavRun::new).map(Models::Cav)
                }
                (_, Driver::Hdv(m)) => Some(Models::Hdv(HdvRun::new(m))),
                (_, Driver::Cav(c)) => Some(Models::Cav(CavRun::new(c))),
            };
            if let Some(models) = models {
                segments.push(Segment { start: i, models });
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
                .map(|i| pop.vehicles[(i + n - 1) % n].length_m)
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
            wide: true,
            reuse: true,
            flat: true,
            layout,
            segments,
            units,
            overrides,
        }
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
                            vectorised: seg
                                .models
                                .visit(lo - seg.start..hi - seg.start, Vectorises),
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
            Models::Hdv(run) => run.len(),
            Models::Cav(run) => run.len(),
        }
    }

    /// Runs `visitor` on the run's vehicles `range`, compiled for their model.
    #[inline(always)]
    fn visit<V: RunVisitor>(&self, range: Range<usize>, visitor: V) -> V::Output {
        match self {
            Models::Hdv(run) => run.visit(range, visitor),
            Models::Cav(run) => run.visit(range, visitor),
        }
    }
}

/// Whether a piece goes through the vectorised loop ([`CarFollowing::vectorises`]).
struct Vectorises;

impl RunVisitor for Vectorises {
    type Output = bool;

    fn visit<M: CarFollowing>(self, run: &[M]) -> bool {
        M::vectorises(run)
    }
}

/// One evaluation of a piece: its drivers' model chooses the loop.
struct EvalPiece<'a, 'o> {
    layout: &'a Layout,
    piece: &'a Piece,
    s: Stage<'a>,
    scratch: &'a mut Scratch,
    out: &'a mut UnitOut<'o>,
}

impl RunVisitor for EvalPiece<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn visit<M: CarFollowing>(self, ps: &[M]) {
        let EvalPiece {
            layout,
            piece,
            s,
            scratch,
            out,
        } = self;
        let ov = layout.ov;
        if piece.vectorised && s.flat {
            layout.eval_piece(ps, piece, s, scratch, out, |p: &M, o| {
                p.accel_mps2_vectorised(&ov, o)
            })
        } else {
            layout.eval_piece_in_order(
                ps,
                piece.vehicles.clone(),
                piece.bounded,
                s,
                out,
                |p: &M, o| p.accel_mps2(&ov, o),
            )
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
    /// Gather through the flat table where it applies, and evaluate the pieces that vectorise
    /// in one loop; off (tests), every piece goes vehicle by vehicle through the lag views.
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
        // Two builds of the loop: a test inside it costs the small platoons 5 %.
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
                speed_n_ahead_mps: pred_v_mps[k],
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
    /// acceleration (computed earlier in this pass when the data are current) or speeds
    /// further ahead, and those that do not vectorise.
    #[inline(always)]
    fn eval_piece_in_order<M: CarFollowing>(
        &self,
        params: &[M],
        vehicles: Range<usize>,
        bounded: bool,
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
            let [xj, vj, xi, vi] = self.delayed_states(i, s.t, &own, &pred, pl == ol, pl);
            let aj = if !M::READS_LEADER_ACCEL {
                0.0
            } else if i == self.offset && self.offset == 1 {
                self.leader_seen(s.t - self.delays_s[pl]).2
            } else if self.delays_s[pl] == 0.0 && i > 0 {
                // Computed earlier in this pass: the predecessor's current acceleration (its
                // unit is this one, see `Platoon::units`).
                out.dy[2 * (i - 1 - out.first) + 1]
            } else {
                let j = if i == 0 { self.n - 1 } else { i - 1 };
                pred.derivative(2 * (j - self.offset) + 1)
            };
            let n = p.predecessors();
            let obs = Observation {
                spacing_m: xj - xi,
                gap_m: xj - xi - self.pred_length_m[i],
                speed_mps: vi,
                dv_mps: vj - vi,
                leader_accel_mps2: aj,
                speed_n_ahead_mps: if n > 1 {
                    self.speed_ahead(i, n as usize, s.t, &pred, pl)
                } else {
                    vj
                },
            };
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
    /// CPU has is chosen at run time: wider vectors for the cubics and the model (AVX2 saves
    /// 20 % of a run against the baseline's SSE2, AVX-512 10 % more). FMA is not enabled (and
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
        for piece in &unit.pieces {
            let v = piece.vehicles.clone();
            if s.same_time && s.past.all_settled(piece.lags.clone()) {
                self.reuse_piece(v, s.y, out);
                continue;
            }
            let seg = &segments[piece.segment];
            let eval = EvalPiece {
                layout: self,
                piece,
                s,
                scratch: &mut unit.scratch,
                out: &mut *out,
            };
            seg.models
                .visit(v.start - seg.start..v.end - seg.start, eval);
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
            same_time: self.reuse && self.accel_key == Some(key),
            wide: self.wide,
            flat: self.flat,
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

#[cfg(test)]
mod tests {
    //! The fast paths against the plain one: reusing accelerations at repeated stage times,
    //! the AVX2/AVX-512 builds, and units on threads must all give the plain evaluation's
    //! bits, on a platoon that exercises every model, every kind of delay and the leader.

    use std::path::Path;

    use stopgo_dde::{Config, FnHistory, Integrator, Method};

    use super::*;
    use crate::prepare::{Overrides, Prepared};
    use crate::scenario::LoadedScenario;

    /// Every model; FVDM delays longer than, shorter than and between the step and 1.5 steps;
    /// CACCs without communication delay (they read the predecessor's acceleration of the same
    /// pass); a braking leader and an acceleration override.
    const MIXED: &str = r#"{
      "format": 1, "name": "mixed", "equilibrium_speed_mps": 20.0,
      "leader": {"perturbation": [
        {"type": "brake", "decel_mps2": 2.0, "start_s": 1.0, "duration_s": 2.0, "recover_mps2": 1.0},
        {"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.7}]},
      "disturbances": [{"vehicle": 9, "accel_mps2": -1.5, "start_s": 2.0, "duration_s": 1.0}],
      "vehicles": [
        {"type": "hdv", "count": 4, "model": {"type": "fvdm", "alpha_per_s": [0.5, 0.4, 0.6, 0.5],
          "beta_per_s": 0.3, "tau_s": [1.0, 0.05, 0.13, 0.1]}},
        {"type": "cav", "count": 2, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.2, "ka": 0.3}},
        {"type": "cav", "count": 2, "controller": {"type": "acc", "kv": 0.5, "kp": 0.2,
          "comm_delay_s": 0.3}},
        {"type": "hdv", "count": 2, "model": {"type": "idm", "tau_s": 0.5}},
        {"type": "hdv", "count": 1, "model": {"type": "idm", "delta": 3.0}},
        {"type": "cav", "count": 2, "controller": {"type": "cacc_multi", "kv": 0.5, "kp": 0.2,
          "ka": 0.2, "predecessors": 2, "comm_delay_s": 0.2}},
        {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.1, "k2": 0.5, "k3": 0.5,
          "lambda2_s": 1.125, "lambda3_m": 2.0}},
        {"type": "hdv", "count": 2, "model": {"type": "ovm", "alpha_per_s": 0.5, "tau_s": 0.3}},
        {"type": "hdv", "count": 1, "model": {"type": "linear", "k1": 0.05, "k2": 0.04, "k3": 0.19,
          "tau_s": 1.0, "spacing_m": 30.0}},
        {"type": "cav", "count": 3, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.2, "ka": 0.3},
          "accel_bounds_mps2": [-3.0, 0.05]}
      ],
      "time": {"dt_s": 0.1, "duration_s": 8.0}
    }"#;

    fn prepared(json: &str) -> Prepared {
        let loaded = LoadedScenario::from_text(json, "test.json", Path::new(".")).unwrap();
        Prepared::new(loaded, &Overrides::default()).unwrap()
    }

    /// Every state of `steps` steps of `method`, as bits, with the platoon set up by `setup`.
    fn run(
        p: &Prepared,
        method: Method,
        unit_vehicles: usize,
        setup: impl Fn(&mut Platoon),
    ) -> Vec<u64> {
        let mut platoon = Platoon::with_units(
            &p.population,
            p.leader.clone(),
            p.overrides.clone(),
            unit_vehicles,
        );
        setup(&mut platoon);
        let pop = &p.population;
        let history =
            FnHistory(|t, y: &mut [f64], dy: &mut [f64]| Platoon::equilibrium_state(pop, t, y, dy));
        let config = Config {
            method,
            dt_s: p.settings.dt_s,
            t0_s: 0.0,
        };
        let mut integrator = Integrator::new(&platoon, &history, config).unwrap();
        let mut bits = Vec::new();
        for _ in 0..p.settings.steps {
            integrator.step(&mut platoon);
            bits.extend(integrator.state().iter().map(|v| v.to_bits()));
        }
        bits
    }

    /// `count` FVDM drivers 30.125 m apart on a ring, delays uniform from 0.05 s (shorter
    /// than the step) to `tau_max_s`, a little position noise.
    fn fvdm_ring(count: usize, tau_max_s: f64, duration_s: f64) -> String {
        format!(
            r#"{{"format": 1, "name": "ring", "road": {{"type": "ring", "length_m": {}}},
              "vehicles": [{{"type": "hdv", "count": {count}, "model": {{"type": "fvdm",
                "alpha_per_s": {{"normal": {{"mean": 0.5, "sd": 0.05}}}}, "beta_per_s": 0.2,
                "tau_s": {{"uniform": {{"min": 0.05, "max": {tau_max_s}}}}}}}}}],
              "initial": {{"type": "equilibrium", "position_noise_m": 0.5}},
              "time": {{"dt_s": 0.1, "duration_s": {duration_s}}}}}"#,
            30.125 * count as f64
        )
    }

    fn plain(p: &mut Platoon) {
        p.reuse = false;
        p.wide = false;
        p.flat = false;
    }

    #[test]
    fn reused_accelerations_are_the_recomputed_ones() {
        let p = prepared(MIXED);
        for method in [Method::Euler, Method::Heun, Method::Rk4] {
            let fast = run(&p, method, UNIT_VEHICLES, |_| {});
            let slow = run(&p, method, UNIT_VEHICLES, |pl| pl.reuse = false);
            assert_eq!(fast, slow, "{method:?}");
        }
        // The platoon moved: the leader braked and every follower reacted.
        let bits = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
        let last = &bits[bits.len() - 2 * (p.population.len() - 1)..];
        assert!(last
            .iter()
            .skip(1)
            .step_by(2)
            .all(|&v| (f64::from_bits(v) - 20.0).abs() > 1e-6));
    }

    #[test]
    fn wide_and_baseline_builds_agree_bit_for_bit() {
        let p = prepared(MIXED);
        let wide = run(&p, Method::Rk4, UNIT_VEHICLES, |pl| pl.reuse = false);
        let baseline = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
        assert_eq!(wide, baseline);
    }

    #[test]
    fn the_flat_gather_gives_the_bits_of_the_lag_views() {
        // FVDM drivers with their own delays, some shorter than the step: after the first
        // τmax/dt steps every piece but the first vehicle's goes through `Past::rows`.
        let ring = fvdm_ring(101, 1.4, 6.0);
        // IDM drivers (δ = 4: the vectorised loop) without delay: they read the current stage
        // state; and with a delay.
        let idm = |tau: f64| {
            format!(
                r#"{{"format": 1, "name": "idm", "equilibrium_speed_mps": 20.0,
                  "leader": {{"perturbation": [{{"type": "sine", "amplitude_mps": 1.0,
                    "omega_rad_s": 0.2}}]}},
                  "vehicles": [{{"type": "hdv", "count": 60, "model": {{"type": "idm",
                    "time_headway_s": {{"uniform": {{"min": 0.9, "max": 1.5}}}},
                    "tau_s": {tau}}}}}],
                  "time": {{"dt_s": 0.1, "duration_s": 6.0}}}}"#
            )
        };
        let (idm0, idm1) = (idm(0.0), idm(0.4));
        for json in [&ring, MIXED, &idm0, &idm1] {
            let p = prepared(json);
            for method in [Method::Euler, Method::Rk4] {
                let views = run(&p, method, UNIT_VEHICLES, |pl| pl.flat = false);
                for wide in [false, true] {
                    let flat = run(&p, method, UNIT_VEHICLES, |pl| pl.wide = wide);
                    assert_eq!(flat, views, "{method:?}, wide {wide}");
                }
            }
        }
    }

    #[test]
    fn threads_and_units_do_not_change_results() {
        let p = prepared(MIXED);
        let one = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
        for unit in [1, 2, 3, 5] {
            let platoon = Platoon::with_units(&p.population, None, Vec::new(), unit);
            assert!(platoon.units.len() > 1);
            // No unit starts at a CACC without communication delay (vehicles 5, 6, 18–20):
            // each reads its predecessor's acceleration of the same pass.
            for u in &platoon.units {
                assert!(![5, 6, 18, 19, 20].contains(&u.vehicles.start), "{u:?}");
            }
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let cut = pool.install(|| run(&p, Method::Rk4, unit, |_| {}));
                assert_eq!(cut, one, "units of {unit} on {threads} threads");
            }
        }
    }

    #[test]
    fn a_ring_reuses_and_cuts_the_same_way() {
        let p = prepared(&fvdm_ring(40, 0.4, 5.0));
        let one = run(&p, Method::Rk4, UNIT_VEHICLES, plain);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        assert_eq!(pool.install(|| run(&p, Method::Rk4, 7, |_| {})), one);
    }

    /// A ring of IDM drivers and one CACC without communication delay, the CACC listed first
    /// or second: the same traffic, each vehicle one place further round. Listed first, the
    /// CACC follows the ring's last vehicle, whose acceleration of the pass is not computed
    /// yet: it reads the extrapolated cubic of its speed instead, listed second the
    /// predecessor's exact acceleration of the same pass. So the two runs differ by the
    /// extrapolation alone, which falls with the step's third power: 5.0e-7 m/s at dt 0.1 s,
    /// 5.9e-8 at 0.05. (Until 2026-12-17 the extrapolation read the derivative of the wrong
    /// grid point, and the runs differed by 4.6 mm/s.)
    #[test]
    fn a_cacc_first_on_a_ring_reads_its_predecessors_acceleration() {
        fn ring(cacc_first: bool, dt_s: f64) -> String {
            let cacc = r#"{"type": "cav", "count": 1, "length_m": 5.0, "controller": {"type": "cacc",
                "kv": 0.5, "kp": 0.2, "ka": 0.6, "lambda1": 1.0, "lambda2_s": 1.2, "lambda3_m": 2.0}}"#;
            let idm = |count: usize| {
                format!(
                    r#"{{"type": "hdv", "count": {count}, "length_m": 5.0, "model": {{"type": "idm",
                    "v0_mps": 30.0, "time_headway_s": 1.0, "a_mps2": 1.0, "b_mps2": 1.5,
                    "s0_m": 2.0, "delta": 4.0}}}}"#
                )
            };
            let (vehicles, braking) = if cacc_first {
                (format!("{cacc}, {}", idm(21)), 5)
            } else {
                (format!("{}, {cacc}, {}", idm(1), idm(20)), 6)
            };
            format!(
                r#"{{"format": 1, "name": "ring", "road": {{"type": "ring", "length_m": 230.0}},
                  "equilibrium_speed_mps": 3.0, "vehicles": [{vehicles}],
                  "disturbances": [{{"vehicle": {braking}, "accel_mps2": -2.0, "start_s": 5.0,
                    "duration_s": 1.0}}],
                  "time": {{"dt_s": {dt_s}, "duration_s": 30.0}}}}"#
            )
        }
        let n = 22;
        let worst = |dt_s: f64| {
            let [first, second] = [true, false].map(|cacc_first| {
                let p = prepared(&ring(cacc_first, dt_s));
                run(&p, Method::Rk4, 8192, |_| {})
            });
            assert_eq!(first.len(), second.len());
            let speed = |state: &[u64], k: usize| f64::from_bits(state[2 * k + 1]);
            let start = &first[..2 * n];
            let mut worst: f64 = 0.0;
            let mut swing: f64 = 0.0;
            for (a, b) in first.chunks(2 * n).zip(second.chunks(2 * n)) {
                for k in 0..n {
                    worst = worst.max((speed(a, k) - speed(b, (k + 1) % n)).abs());
                    swing = swing.max((speed(a, k) - speed(start, k)).abs());
                }
            }
            // The wave is there to be followed: speeds swing by more than a metre per second.
            assert!(swing > 1.0, "swing {swing}");
            worst
        };
        let (coarse, fine) = (worst(0.1), worst(0.05));
        assert!(coarse < 1e-5, "{coarse} m/s apart at dt 0.1 s");
        assert!(
            coarse / fine > 6.0,
            "{coarse} -> {fine} m/s: not third order"
        );
    }
}
