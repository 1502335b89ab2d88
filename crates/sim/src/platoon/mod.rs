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
//!
//! The parts, each in the file named after it: [`layout`] (what every evaluation reads: the
//! vehicles' lags, lengths and bounds, the runs of one model, the leader), [`gather`] (what
//! each driver sees, read from the history, then the model over the gathered arrays),
//! [`kernels`] (the choice of loop per model and the CPU dispatch), [`units`] (the cut into
//! units of parallel work and their evaluation on rayon's threads). This file holds the
//! system itself.

mod actuation;
pub mod earlier;
mod gather;
mod kernels;
mod layout;
mod units;

use stopgo_dde::{DelaySystem, Past, StageKey};
use stopgo_model::{ring_predecessor, CavRun, HdvRun};

use crate::imperfections::v2v::FallbackChange;
use crate::imperfections::Imperfections;
use crate::leader::Leader;
use crate::population::{Driver, Population};
use actuation::Actuation;
use earlier::{Ahead, Earlier};
use layout::{Layout, Models, Segment, Stage, PREFETCH_FROM};
use units::{eval_units, Unit};

/// Followers per unit of parallel work: big enough that a unit's work (tens of microseconds)
/// dwarfs the cost of handing it to a thread; platoons up to this size run on one thread.
pub const UNIT_VEHICLES: usize = 8192;

/// An acceleration override (docs/format.md §3 `disturbances`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Override {
    pub vehicle: usize,
    pub accel_mps2: f64,
    pub start_s: f64,
    /// `start_s + duration_s`, kept so that the window test needs no addition per step.
    pub end_s: f64,
    pub duration_s: f64,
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
    /// Noise and actuator lags: what turns commands into accelerations.
    actuation: Actuation,
    /// The drivers' noise, the V2V links, the sensors.
    imperfections: Imperfections,
    /// The first ghost component and the number of ghosts ([`earlier`]).
    ghost_first: usize,
    ghosts: usize,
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
        Self::build(
            pop,
            leader,
            overrides,
            Imperfections::default(),
            Vec::new(),
            0,
            unit_vehicles,
        )
    }

    /// The one way a platoon is built, at the start of a run and at every lane event: the
    /// vehicles of `pop` in lane order with their `imperfections`, the `earlier` views of
    /// followers whose predecessor changed, reading `ghosts` ghosts (two components each,
    /// after the lag states), cut into units of about `unit_vehicles`.
    pub fn build(
        pop: &Population,
        leader: Option<Leader>,
        overrides: Vec<Override>,
        imperfections: Imperfections,
        earlier: Vec<Earlier>,
        ghosts: usize,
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
                .map(|i| pop.vehicles[ring_predecessor(i, n)].length_m)
                .collect(),
            accel_min: pop.vehicles.iter().map(|v| v.accel_min_mps2).collect(),
            accel_max: pop.vehicles.iter().map(|v| v.accel_max_mps2).collect(),
            own_lag,
            pred_lag,
            delays_s,
            prefetch: n - offset >= PREFETCH_FROM,
            earlier,
        };
        let units = Self::units(
            &layout,
            &segments,
            &reads_pass_accel,
            unit_vehicles,
            imperfections.perceiving(),
        );
        let lags_s: Vec<f64> = pop.vehicles[offset..]
            .iter()
            .map(|v| v.actuator_lag_s)
            .collect();
        let mut actuation = Actuation::new(&lags_s, 2 * (n - offset));
        actuation.set_noisy(imperfections.noisy());
        Platoon {
            accel_mps2: vec![0.0; n - offset],
            accel_key: None,
            fast: FastPaths::ALL,
            ghost_first: 2 * (n - offset) + actuation.states(),
            ghosts,
            actuation,
            imperfections,
            layout,
            segments,
            units,
            overrides,
        }
    }

    /// Moves the time-stepped imperfections (the drivers' noise, the V2V messages, the
    /// sensors) to the next step: called by the loop after each step, before the new point's
    /// derivative is asked for. Fallbacks that start or end at the new point are pushed to
    /// `changes` (by slot).
    pub fn end_step(&mut self, changes: &mut Vec<FallbackChange>) {
        if self.imperfections.advance(changes) {
            // The new point's first evaluation sees new measurements: the previous
            // evaluation at this time (the step's last stage) must not be reused.
            self.accel_key = None;
        }
    }

    /// The imperfections, taken to rebuild the platoon at a lane event (this platoon is left
    /// without).
    pub fn take_imperfections(&mut self) -> Imperfections {
        self.actuation.set_noisy(false);
        std::mem::take(&mut self.imperfections)
    }

    /// The first ghost component (after the lag states).
    pub fn ghost_first(&self) -> usize {
        self.ghost_first
    }

    /// Switches fast paths on or off.
    pub fn set_fast_paths(&mut self, fast: FastPaths) {
        self.fast = fast;
    }

    /// The first vehicle of each unit of parallel work.
    pub fn unit_starts(&self) -> Vec<usize> {
        self.units.iter().map(|u| u.vehicles.start).collect()
    }

    /// State index of vehicle i's position (its speed follows).
    #[inline(always)]
    pub fn component(&self, vehicle: usize) -> usize {
        2 * (vehicle - self.layout.offset)
    }

    /// The vehicle a state component belongs to (its position, speed or lag state).
    pub fn vehicle_of(&self, component: usize) -> usize {
        if component >= self.ghost_first {
            // A ghost: the vehicle that reads it.
            let c = self.ghost_first + 2 * ((component - self.ghost_first) / 2);
            if let Some(e) = self
                .layout
                .earlier
                .iter()
                .find(|e| e.ahead == Ahead::Component(c))
            {
                return e.vehicle;
            }
        }
        let follower = match self.actuation.follower_of_state(component) {
            Some(k) => k,
            None => component / 2,
        };
        follower + self.layout.offset
    }

    /// Position and speed components (`2 · followers`); the lag states follow them.
    pub fn motion_components(&self) -> usize {
        2 * self.followers()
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

    /// The initial state (and history) at time `t_s ≤ 0`: equilibrium motion, every lagged
    /// vehicle's acceleration 0.
    pub fn equilibrium_state(pop: &Population, t_s: f64, y: &mut [f64], dy: &mut [f64]) {
        let offset = usize::from(pop.is_open_road());
        for i in offset..pop.len() {
            let c = 2 * (i - offset);
            y[c] = pop.x0_m[i] + pop.v_star_mps * t_s;
            y[c + 1] = pop.v_star_mps;
            dy[c] = pop.v_star_mps;
            dy[c + 1] = 0.0;
        }
        let lags = 2 * (pop.len() - offset);
        y[lags..].fill(0.0);
        dy[lags..].fill(0.0);
    }

    /// Follower count (state components / 2).
    pub fn followers(&self) -> usize {
        self.layout.n - self.layout.offset
    }
}

impl DelaySystem for Platoon {
    type Event = ();

    fn dim(&self) -> usize {
        self.ghost_first + 2 * self.ghosts
    }

    fn delays_s(&self) -> &[f64] {
        &self.layout.delays_s
    }

    fn rhs(&mut self, t: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]) {
        let key = past.stage_key();
        let layout = &self.layout;
        // The first evaluation at a sensor update: what the sensors read, before any law.
        self.imperfections.measure(|i| layout.true_seen(i, t, past));
        let seeing = self.imperfections.seeing();
        let noise_mps2 = seeing.noise_mps2;
        let stage = Stage {
            t,
            y,
            past,
            same_time: self.fast.reuse_settled && self.accel_key == Some(key),
            wide: self.fast.simd,
            flat: self.fast.flat_gather,
            actuation: &self.actuation,
            seeing,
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
        if !self.actuation.is_ideal() {
            self.actuation
                .apply(&self.layout, y, dy, &self.accel_mps2, noise_mps2);
        }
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
        for g in 0..self.ghosts {
            // A ghost coasts: nobody reads it after the event that made it.
            let c = self.ghost_first + 2 * g;
            dy[c] = y[c + 1];
            dy[c + 1] = 0.0;
        }
        if self.imperfections.sends_due() {
            // The first evaluation at a step boundary: what the senders' messages carry.
            let layout = &self.layout;
            self.imperfections.send(|i, n| {
                let (j, k) = (ring_predecessor(i, layout.n), ahead_of(layout, i, n));
                let accel = if layout.offset == 1 && j == 0 {
                    layout.leader_seen(t).2
                } else {
                    dy[2 * (j - offset) + 1]
                };
                let speed = if layout.offset == 1 && k == 0 {
                    layout.leader_seen(t).1
                } else {
                    y[2 * (k - offset) + 1]
                };
                (accel, speed)
            });
        }
    }
}

/// The vehicle `n` ahead of `i` (the leader at most, on an open road).
fn ahead_of(layout: &Layout, i: usize, n: usize) -> usize {
    if layout.offset == 1 {
        i.saturating_sub(n)
    } else {
        (i + layout.n * n.div_ceil(layout.n.max(1)) - n) % layout.n
    }
}
