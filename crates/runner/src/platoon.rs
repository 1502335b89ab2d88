//! The platoon as a delay-differential system: each follower's position and speed are two
//! components of the state, `x_i' = v_i` (current) and `v_i' = a_i(what driver i sees)`, where
//! what it sees is read from the integrator's history at the driver's delays.
//!
//! Vehicles are grouped into runs of one model type, and each run is evaluated by a loop
//! specialised for that type: no dispatch per vehicle in the inner loop.

use stopgo_dde::{DelaySystem, LagView, Past};
use stopgo_model::{
    AccParams, CaccMultiParams, CaccParams, CavController, FvdmParams, HdvModel, IdmParams,
    LinearCavParams, LinearHdvParams, Observation, OptimalVelocity, OvmParams,
};

use crate::leader::Leader;
use crate::population::{Driver, Population};

/// A run of consecutive followers with one model type.
#[derive(Debug, Clone)]
enum Segment {
    Ovm(usize, Vec<OvmParams>),
    Fvdm(usize, Vec<FvdmParams>),
    Idm(usize, Vec<IdmParams>),
    LinearHdv(usize, Vec<LinearHdvParams>),
    LinearCav(usize, Vec<LinearCavParams>),
    Acc(usize, Vec<AccParams>),
    Cacc(usize, Vec<CaccParams>),
    CaccMulti(usize, Vec<CaccMultiParams>),
}

/// An acceleration override (SPEC §3 `disturbances`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Override {
    pub vehicle: usize,
    pub accel_mps2: f64,
    pub start_s: f64,
    pub end_s: f64,
}

/// The followers of a [`Population`] as a [`DelaySystem`].
pub struct Platoon {
    ov: OptimalVelocity,
    leader: Option<Leader>,
    /// Leader's position at t = 0 (open road).
    leader_x0_m: f64,
    ring_length_m: Option<f64>,
    /// Number of vehicles, the open-road leader included.
    n: usize,
    /// 1 on an open road (vehicle 0 is not in the state), 0 on a ring.
    offset: usize,
    lengths_m: Vec<f64>,
    accel_min: Vec<f64>,
    accel_max: Vec<f64>,
    /// Per vehicle: lag ids of its own data and of its predecessors' data.
    own_lag: Vec<usize>,
    pred_lag: Vec<usize>,
    delays_s: Vec<f64>,
    segments: Vec<Segment>,
    overrides: Vec<Override>,
}

impl Platoon {
    pub fn new(pop: &Population, leader: Option<Leader>, overrides: Vec<Override>) -> Self {
        let n = pop.len();
        let offset = usize::from(pop.is_open_road());
        // Lag 0 is "now" (zero delay), shared; every other delay gets its own lag.
        let mut delays_s = vec![0.0];
        let mut lag_of = |d: f64| -> usize {
            if d == 0.0 {
                0
            } else {
                delays_s.push(d);
                delays_s.len() - 1
            }
        };
        let mut own_lag = vec![0; n];
        let mut pred_lag = vec![0; n];
        for (i, v) in pop.vehicles.iter().enumerate() {
            let d = match v.driver {
                Driver::Leader => continue,
                Driver::Hdv(m) => m.input_delays(),
                Driver::Cav(c) => c.input_delays(),
            };
            own_lag[i] = lag_of(d.own_s);
            pred_lag[i] = if d.predecessor_s == d.own_s {
                own_lag[i]
            } else {
                lag_of(d.predecessor_s)
            };
        }
        let mut segments: Vec<Segment> = Vec::new();
        for (i, v) in pop.vehicles.iter().enumerate().skip(offset) {
            macro_rules! push {
                ($variant:ident, $p:expr) => {
                    match segments.last_mut() {
                        Some(Segment::$variant(_, ps)) => ps.push($p),
                        _ => segments.push(Segment::$variant(i, vec![$p])),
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
        Platoon {
            ov: pop.ov,
            leader,
            leader_x0_m: pop.x0_m[0],
            ring_length_m: pop.ring_length_m,
            n,
            offset,
            lengths_m: pop.vehicles.iter().map(|v| v.length_m).collect(),
            accel_min: pop.vehicles.iter().map(|v| v.accel_min_mps2).collect(),
            accel_max: pop.vehicles.iter().map(|v| v.accel_max_mps2).collect(),
            own_lag,
            pred_lag,
            delays_s,
            segments,
            overrides,
        }
    }

    /// State index of vehicle i's position (its speed follows).
    #[inline(always)]
    pub fn component(&self, vehicle: usize) -> usize {
        2 * (vehicle - self.offset)
    }

    /// The vehicle a state component belongs to.
    pub fn vehicle_of(&self, component: usize) -> usize {
        component / 2 + self.offset
    }

    /// The open-road leader, if any.
    pub fn leader(&self) -> Option<&Leader> {
        self.leader.as_ref()
    }

    /// Leader position at t (absolute).
    pub fn leader_position_m(&self, t_s: f64) -> Option<(f64, f64, f64)> {
        self.leader.as_ref().map(|l| {
            let s = l.state(t_s);
            (self.leader_x0_m + s.x_m, s.v_mps, s.a_mps2)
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
        self.n - self.offset
    }

    /// Evaluates one segment with a specialised loop.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn eval_segment<P, F, const NEEDS_ACCEL: bool, const MULTI: bool>(
        &self,
        start: usize,
        params: &[P],
        t: f64,
        y: &[f64],
        past: &Past<'_>,
        dy: &mut [f64],
        accel: F,
        predecessors: impl Fn(&P) -> usize,
    ) where
        F: Fn(&P, Observation, f64) -> f64,
    {
        for (k, p) in params.iter().enumerate() {
            let i = start + k;
            let c = 2 * (i - self.offset);
            let own = past.lag(self.own_lag[i]);
            let (xi, vi) = (own.value(c), own.value(c + 1));
            let pl = self.pred_lag[i];
            let pred: LagView<'_> = if pl == self.own_lag[i] {
                own
            } else {
                past.lag(pl)
            };
            let j = if i == 0 { self.n - 1 } else { i - 1 };
            let (xj, vj, aj) = if self.offset == 1 && j == 0 {
                self.leader_seen(t - self.delays_s[pl])
            } else {
                let cj = 2 * (j - self.offset);
                let wrap = if i == 0 {
                    self.ring_length_m.unwrap_or(0.0)
                } else {
                    0.0
                };
                let aj = if !NEEDS_ACCEL {
                    0.0
                } else if pl == 0 && j < i {
                    dy[cj + 1] // computed earlier in this pass: the predecessor's current accel
                } else {
                    pred.derivative(cj + 1)
                };
                (pred.value(cj) + wrap, pred.value(cj + 1), aj)
            };
            let spacing = xj - xi;
            let obs = Observation {
                spacing_m: spacing,
                gap_m: spacing - self.lengths_m[j],
                speed_mps: vi,
                dv_mps: vj - vi,
                leader_accel_mps2: aj,
            };
            let far = if MULTI {
                self.speed_ahead(i, predecessors(p), t, &pred, pl)
            } else {
                0.0
            };
            let a = accel(p, obs, far)
                .max(self.accel_min[i])
                .min(self.accel_max[i]);
            dy[c] = y[c + 1];
            // Vehicles do not reverse: at standstill only acceleration is possible.
            dy[c + 1] = if y[c + 1] <= 0.0 { a.max(0.0) } else { a };
        }
    }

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
        &self.delays_s
    }

    fn rhs(&mut self, t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let ov = self.ov;
        for seg in &self.segments {
            match seg {
                Segment::Ovm(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &OvmParams, o, _| p.accel_mps2(&ov, o),
                    one::<_>,
                ),
                Segment::Fvdm(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &FvdmParams, o, _| p.accel_mps2(&ov, o),
                    one::<_>,
                ),
                Segment::Idm(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &IdmParams, o, _| p.accel_mps2(o),
                    one::<_>,
                ),
                Segment::LinearHdv(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &LinearHdvParams, o, _| p.accel_mps2(o),
                    one::<_>,
                ),
                Segment::LinearCav(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &LinearCavParams, o, _| p.accel_mps2(o),
                    one::<_>,
                ),
                Segment::Acc(s, ps) => self.eval_segment::<_, _, false, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &AccParams, o, _| p.accel_mps2(o),
                    one::<_>,
                ),
                Segment::Cacc(s, ps) => self.eval_segment::<_, _, true, false>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &CaccParams, o, _| p.accel_mps2(o),
                    one::<_>,
                ),
                Segment::CaccMulti(s, ps) => self.eval_segment::<_, _, true, true>(
                    *s,
                    ps,
                    t,
                    y,
                    past,
                    dy,
                    |p: &CaccMultiParams, o, far| p.accel_mps2(o, far),
                    |p: &CaccMultiParams| p.predecessors as usize,
                ),
            }
        }
        for o in &self.overrides {
            if t >= o.start_s && t < o.end_s {
                let c = 2 * (o.vehicle - self.offset);
                dy[c + 1] = if y[c + 1] <= 0.0 {
                    o.accel_mps2.max(0.0)
                } else {
                    o.accel_mps2
                };
            }
        }
    }
}
