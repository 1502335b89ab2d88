//! The simulation loop: [`Simulation::step`] advances the platoon one step (the integrator,
//! then the imperfections, the no-reverse rule, the lane events due, collisions) and says what
//! happened in a [`StepReport`]; [`Simulation::run`] is that step plus handing the reports and
//! frames to observers. It knows nothing of files, MCAP, progress bars or the command line.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use stopgo_dde::{Config, FnHistory, Integrator, Method, StepOutcome};
use stopgo_model::ring_predecessor;

use crate::imperfections::v2v::FallbackChange;
use crate::imperfections::{Imperfections, Relane};
use crate::lane_event::{sources, Lane, LaneChange, LaneEvent};
use crate::leader::Leader;
use crate::observer::{
    Cadence, EndReason, Frame, Observer, ObserverError, RunEnd, RunEvent, RunInfo, VehicleKind,
};
use crate::platoon::earlier::Earlier;
use crate::platoon::{Override, Platoon, UNIT_VEHICLES};
use crate::population::Population;

/// What a collision (gap ≤ 0) does to the run.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum OnCollision {
    /// End the run at that step.
    #[default]
    Stop,
    /// Report it and go on.
    Continue,
}

/// How to run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    pub method: Method,
    pub dt_s: f64,
    /// Steps to take.
    pub steps: u64,
    pub record_every: u64,
    pub on_collision: OnCollision,
    pub scenario_name: String,
    pub seed: u64,
}

/// A run that could not finish.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The integrator refused the system (should have been caught as bad input).
    #[error("cannot start the integration: {0}")]
    Integrator(#[from] stopgo_dde::DdeError),
    /// An observer failed (a full disk, say).
    #[error("{0}")]
    Observer(#[from] ObserverError),
}

/// Something that happened in a step: the one channel for collisions, V2V fallbacks and lane
/// events.
#[derive(Debug, Clone, PartialEq)]
pub enum StepEvent {
    /// A collision or a fallback, as observers get them ([`Observer::event`]).
    Run(RunEvent),
    /// A cut-in or a cut-out ([`Observer::lane_change`]).
    Lane { t_s: f64, change: LaneChange },
}

/// What one [`Simulation::step`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepReport {
    /// Steps taken in the run so far (this one included).
    pub step: u64,
    /// The time reached, s.
    pub t_s: f64,
    /// What happened in the step, in order: fallbacks, lane events, collisions.
    pub events: Vec<StepEvent>,
    /// Why the run stops here, if it does (the end of the run, a collision with
    /// `on_collision: stop`, a non-finite state).
    pub stopped: Option<EndReason>,
}

/// Platoons at least this large have the per-step passes over every vehicle (positions,
/// spacings, the frame's accelerations) split between rayon's threads, in chunks of
/// [`VEHICLE_CHUNK`]: from there the serial passes are a noticeable part of every step.
const PARALLEL_VEHICLES: usize = stopgo_parallel::PARALLEL_FROM;
const VEHICLE_CHUNK: usize = 1 << 12;

/// What [`Simulation::sync`] saw on its way.
#[derive(Debug, Default, Clone, Copy)]
struct Synced {
    /// Some vehicle's speed is below 0.
    reversing: bool,
    /// Some follower's gap is ≤ 0.
    touching: bool,
}

impl Synced {
    fn or(self, other: Self) -> Self {
        Synced {
            reversing: self.reversing | other.reversing,
            touching: self.touching | other.touching,
        }
    }
}

/// Which observers see which steps, asked once before the first step.
struct Audience {
    /// Per observer, in order.
    cadences: Vec<Cadence>,
    /// Some observer sees every step.
    any_every_step: bool,
    /// Some observer that sees every step reads the accelerations.
    every_step_reads_a: bool,
}

impl Audience {
    fn of(observers: &[&mut dyn Observer]) -> Self {
        let cadences: Vec<Cadence> = observers.iter().map(|o| o.cadence()).collect();
        let every_step =
            |(o, c): (&&mut dyn Observer, &Cadence)| *c == Cadence::EveryStep && o.reads().a;
        Audience {
            any_every_step: cadences.contains(&Cadence::EveryStep),
            every_step_reads_a: observers.iter().zip(&cadences).any(every_step),
            cadences,
        }
    }
}

/// A prepared run.
pub struct Simulation {
    platoon: Platoon,
    integrator: Integrator,
    settings: RunSettings,
    kinds: Vec<VehicleKind>,
    lengths_m: Vec<f64>,
    ring_length_m: Option<f64>,
    n: usize,
    offset: usize,
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    spacing: Vec<f64>,
    gap: Vec<f64>,
    colliding: Vec<bool>,
    /// Some entry of `colliding` is set.
    any_colliding: bool,
    /// V2V fallbacks of the current step, reported as events.
    fallbacks: Vec<FallbackChange>,
    /// Cut-ins and cut-outs, if the run has any.
    lane: Option<Box<Lane>>,
    /// Steps taken by the integrators before the current one (each event starts a new one).
    steps_before: u64,
    /// Steps taken by [`Simulation::step`].
    taken: u64,
}

impl Simulation {
    /// Sets the population up in equilibrium (history = equilibrium motion).
    pub fn new(
        pop: &Population,
        leader: Option<Leader>,
        overrides: Vec<Override>,
        settings: RunSettings,
    ) -> Result<Self, RunError> {
        let ids: Vec<usize> = (0..pop.len()).collect();
        let imperfections = Imperfections::new(pop, &ids, settings.seed, settings.dt_s);
        let platoon = build_platoon(pop, leader, overrides, imperfections, Vec::new(), 0);
        let history = FnHistory(|t: f64, y: &mut [f64], dy: &mut [f64]| {
            Platoon::equilibrium_state(pop, t, y, dy)
        });
        let integrator = Integrator::new(
            &platoon,
            &history,
            Config {
                method: settings.method,
                dt_s: settings.dt_s,
                t0_s: 0.0,
            },
        )?;
        let n = pop.len();
        Ok(Simulation {
            platoon,
            integrator,
            settings,
            kinds: pop.vehicles.iter().map(|v| v.kind).collect(),
            lengths_m: pop.vehicles.iter().map(|v| v.length_m).collect(),
            ring_length_m: pop.ring_length_m,
            n,
            offset: usize::from(pop.is_open_road()),
            x: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            spacing: vec![f64::NAN; n],
            gap: vec![f64::NAN; n],
            colliding: vec![false; n],
            any_colliding: false,
            fallbacks: Vec::new(),
            lane: None,
            steps_before: 0,
            taken: 0,
        })
    }

    /// Adds cut-ins and cut-outs (docs/format.md §7 `events`, in time order, checked with
    /// [`check_events`](crate::lane_event::check_events)) to a run built from `pop` with
    /// `overrides`. Each applies at the first step boundary at or after its time; every
    /// vehicle keeps its imperfections through it, an entering one brings its own.
    pub fn set_lane_events(
        &mut self,
        pop: &Population,
        overrides: Vec<Override>,
        events: Vec<LaneEvent>,
    ) {
        self.lane = (!events.is_empty()).then(|| Box::new(Lane::new(pop, overrides, events)));
    }

    /// Applies the events due at `t` (the current step boundary), pushing each to `events`;
    /// true if any was.
    fn apply_due_events(&mut self, t: f64, events: &mut Vec<StepEvent>) -> Result<bool, RunError> {
        let mut applied = false;
        // Within a millionth of a step: the boundary a time on the grid falls on.
        let (dt, seed) = (self.settings.dt_s, self.settings.seed);
        let due = t + 1e-6 * dt;
        while let Some(lane) = self.lane.as_deref_mut() {
            let Some(event) = lane.take_due(due) else {
                break;
            };
            let old_ghost_first = self.platoon.ghost_first();
            let Some(r) = lane.apply(&event, &self.x, t, dt, old_ghost_first) else {
                continue;
            };
            let offset = self.offset;
            let followers_from: Vec<Option<usize>> = r.relaned.from[offset..]
                .iter()
                .map(|f| f.map(|o| o - offset))
                .collect();
            let mut imperfections = self.platoon.take_imperfections();
            imperfections.relane(
                &Relane {
                    pop: &r.relaned.pop,
                    ids: &r.relaned.ids,
                    from: &followers_from,
                    new_predecessor: &r.new_predecessor,
                    t_s: t,
                },
                seed,
                dt,
            );
            let platoon = build_platoon(
                &r.relaned.pop,
                self.platoon.leader().cloned(),
                r.overrides,
                imperfections,
                r.earlier,
                r.ghosts,
            );
            let mut sources = sources(&lane.pop, &r.relaned, offset);
            sources.extend(r.ghost_sources);
            // The entering vehicle's past: its own constant-speed motion up to now.
            let (x_in, v_in, c_in) = match (r.entering, &event) {
                (Some(slot), LaneEvent::CutIn { speed_mps, .. }) => {
                    (r.relaned.pop.x0_m[slot], *speed_mps, 2 * (slot - offset))
                }
                _ => (0.0, 0.0, usize::MAX),
            };
            let fill = |c: usize, t_s: f64| {
                if c == c_in {
                    (x_in + v_in * (t_s - t), v_in)
                } else if c == c_in.wrapping_add(1) {
                    (v_in, 0.0)
                } else {
                    (0.0, 0.0)
                }
            };
            let integrator = self.integrator.remap(&platoon, &sources, fill)?;
            self.steps_before += self.integrator.steps();
            self.integrator = integrator;
            self.platoon = platoon;
            let new = &r.relaned;
            let n = new.pop.len();
            self.kinds = new.pop.vehicles.iter().map(|v| v.kind).collect();
            self.lengths_m = new.pop.vehicles.iter().map(|v| v.length_m).collect();
            self.n = n;
            self.x.resize(n, 0.0);
            self.v.resize(n, 0.0);
            self.a.resize(n, 0.0);
            self.spacing.resize(n, f64::NAN);
            self.gap.resize(n, f64::NAN);
            let colliding = &self.colliding;
            self.colliding = new
                .from
                .iter()
                .map(|f| f.is_some_and(|k| colliding[k]))
                .collect();
            events.push(StepEvent::Lane {
                t_s: t,
                change: r.change,
            });
            lane.commit(r.relaned);
            applied = true;
        }
        Ok(applied)
    }

    /// The work counters of the integrator (steps, right-hand-side evaluations).
    pub fn stats(&self) -> stopgo_dde::Stats {
        self.integrator.stats()
    }

    /// Runs to the end, a collision stop, a non-finite state or `cancel`; observers see every
    /// recorded step (every step, for those of [`Cadence::EveryStep`]) and are always finished.
    pub fn run(
        &mut self,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> Result<RunEnd, RunError> {
        let wall = Instant::now();
        let (kinds, lengths_m) = match &self.lane {
            Some(lane) => (&lane.kinds, &lane.lengths_m),
            None => (&self.kinds, &self.lengths_m),
        };
        let info = RunInfo {
            scenario_name: &self.settings.scenario_name,
            seed: self.settings.seed,
            dt_s: self.settings.dt_s,
            steps: self.settings.steps,
            record_every: self.settings.record_every,
            kinds,
            lengths_m,
            ring_length_m: self.ring_length_m,
        };
        let mut result = Ok(());
        for o in observers.iter_mut() {
            result = result.and(o.start(&info));
        }
        // The loop runs on a thread of rayon's pool: a large platoon's parallel passes (a dozen
        // per step) are then forks of the running worker, not jobs handed to the pool and
        // waited for from outside at the cost of a wake-up each, which would eat much of what
        // the second thread gains. On a worker already, it runs in place.
        let end = match result {
            Ok(()) => rayon::scope(|_| self.run_steps(observers, cancel)),
            Err(e) => Err(RunError::from(e)),
        };
        let end = end.and_then(|reason| {
            let mut flushed = Ok(());
            for o in observers.iter_mut() {
                flushed = flushed.and(o.flush());
            }
            flushed.map(|()| reason).map_err(RunError::from)
        });
        let (reason, err) = match end {
            Ok(reason) => (reason, None),
            // An observer (or the rebuild at an event) failed: finish the others with what was
            // simulated and why it stopped (not "interrupted": nobody stopped it), then report.
            Err(e) => (
                EndReason::OutputFailed {
                    message: e.to_string(),
                },
                Some(e),
            ),
        };
        let run_end = RunEnd {
            reason,
            steps: self.steps_before + self.integrator.steps(),
            t_end_s: self.integrator.t_s(),
            wall_s: wall.elapsed().as_secs_f64(),
        };
        let mut finish = Ok(());
        for o in observers.iter_mut() {
            finish = finish.and(o.finish(&run_end));
        }
        match (err, finish) {
            (Some(e), _) => Err(e),
            (None, Err(e)) => Err(RunError::Observer(e)),
            (None, Ok(())) => Ok(run_end),
        }
    }

    fn run_steps(
        &mut self,
        observers: &mut [&mut dyn Observer],
        cancel: &AtomicBool,
    ) -> Result<EndReason, RunError> {
        let steps = self.settings.steps;
        let every = self.settings.record_every.max(1);
        let audience = Audience::of(observers);
        self.sync(0.0);
        self.record(observers, &audience, true)?;
        if steps == 0 {
            return Ok(EndReason::Completed);
        }
        loop {
            if cancel.load(Ordering::Relaxed) {
                return Ok(EndReason::Interrupted);
            }
            let report = self.step()?;
            if let Some(reason @ EndReason::NonFinite { .. }) = report.stopped {
                return Ok(reason);
            }
            for event in &report.events {
                for o in observers.iter_mut() {
                    match event {
                        StepEvent::Run(e) => o.event(e)?,
                        StepEvent::Lane { t_s, change } => o.lane_change(*t_s, change)?,
                    }
                }
            }
            let step = report.step;
            let recorded = step % every == 0;
            if recorded || audience.any_every_step {
                self.record(observers, &audience, recorded)?;
            }
            if step % 64 == 0 || step == steps {
                for o in observers.iter_mut() {
                    o.progress(step, steps);
                }
            }
            if let Some(reason) = report.stopped {
                return Ok(reason);
            }
        }
    }

    /// Takes one step: the integrator's, then the imperfections' (noise, messages, sensors),
    /// the no-reverse rule, the lane events due at the new time, the collision check. Past
    /// the last step it takes none and says the run is completed.
    ///
    /// # Errors
    /// The integrator refusing the platoon rebuilt at a lane event.
    pub fn step(&mut self) -> Result<StepReport, RunError> {
        let steps = self.settings.steps;
        if self.taken >= steps {
            return Ok(StepReport {
                step: self.taken,
                t_s: self.integrator.t_s(),
                events: Vec::new(),
                stopped: Some(EndReason::Completed),
            });
        }
        self.taken += 1;
        let mut events = Vec::new();
        match self.integrator.step(&mut self.platoon) {
            StepOutcome::Advanced { .. } | StepOutcome::Event { .. } => {}
            StepOutcome::NonFinite { t_s, component } => {
                let slot = self.platoon.vehicle_of(component);
                return Ok(StepReport {
                    step: self.taken,
                    t_s,
                    events,
                    stopped: Some(EndReason::NonFinite {
                        t_s,
                        vehicle: self.id_of(slot),
                    }),
                });
            }
        }
        self.platoon.end_step(&mut self.fallbacks);
        let t = self.integrator.t_s();
        for change in std::mem::take(&mut self.fallbacks) {
            events.push(StepEvent::Run(RunEvent::Fallback {
                t_s: t,
                vehicle: self.id_of(change.vehicle),
                started: change.started,
            }));
        }
        let mut synced = self.sync(t);
        // A step can overshoot standstill by a little: vehicles do not reverse.
        if synced.reversing {
            let motion = self.platoon.motion_components();
            self.integrator.project(|y| {
                for v in y[..motion].iter_mut().skip(1).step_by(2) {
                    *v = v.max(0.0);
                }
            });
            synced = self.sync(t);
        }
        if self.lane.is_some() && self.apply_due_events(t, &mut events)? {
            synced = self.sync(t);
        }
        let collided = self.collisions(t, synced.touching, &mut events);
        let stopped = if collided && self.settings.on_collision == OnCollision::Stop {
            Some(EndReason::Collision)
        } else if self.taken == steps {
            Some(EndReason::Completed)
        } else {
            None
        };
        Ok(StepReport {
            step: self.taken,
            t_s: t,
            events,
            stopped,
        })
    }

    /// The id of the vehicle in `slot`.
    fn id_of(&self, slot: usize) -> usize {
        match &self.lane {
            Some(lane) => lane.ids.get(slot).copied().unwrap_or(slot),
            None => slot,
        }
    }

    /// Positions and speeds of every vehicle at `t`, spacing and gap of every follower; in
    /// parallel chunks for a large platoon (each value is computed alike in any chunk).
    fn sync(&mut self, t: f64) -> Synced {
        let y = self.integrator.state();
        if let Some((x0, v0, _)) = self.platoon.leader_position_m(t) {
            self.x[0] = x0;
            self.v[0] = v0;
        }
        let (off, x0) = (self.offset, self.x[0]);
        let lengths_m = &self.lengths_m;
        // Vehicles `lo..lo + x.len()` (all ≥ off). Vehicle i follows i − 1: a chunk's first
        // follows the last of the chunk before (or the leader); the ring's vehicle 0 is done
        // below. Folds, not `any`: without the early exit the scans vectorise.
        let pass = |lo: usize, x: &mut [f64], v: &mut [f64], h: &mut [f64], g: &mut [f64]| {
            let ys = &y[2 * (lo - off)..2 * (lo - off + x.len())];
            let mut synced = Synced::default();
            for ((x, v), xv) in x.iter_mut().zip(v.iter_mut()).zip(ys.chunks_exact(2)) {
                *x = xv[0];
                *v = xv[1];
                synced.reversing |= xv[1] < 0.0;
            }
            let first = usize::from(lo == 0);
            if first >= x.len() {
                return synced;
            }
            let ahead = if first == 1 {
                x[0]
            } else if lo > off {
                y[2 * (lo - 1 - off)]
            } else {
                x0
            };
            h[first] = ahead - x[first];
            g[first] = h[first] - lengths_m[lo + first - 1];
            synced.touching |= g[first] <= 0.0;
            let rows = h[first + 1..]
                .iter_mut()
                .zip(&mut g[first + 1..])
                .zip(x[first..].windows(2))
                .zip(&lengths_m[lo + first..]);
            for (((h, g), x), &length) in rows {
                *h = x[0] - x[1];
                *g = *h - length;
                synced.touching |= *g <= 0.0;
            }
            synced
        };
        let n = self.n;
        let (x, v, h, g) = (
            &mut self.x[off..],
            &mut self.v[off..],
            &mut self.spacing[off..],
            &mut self.gap[off..],
        );
        let mut synced = if n < PARALLEL_VEHICLES {
            pass(off, x, v, h, g)
        } else {
            x.par_chunks_mut(VEHICLE_CHUNK)
                .zip(v.par_chunks_mut(VEHICLE_CHUNK))
                .zip(h.par_chunks_mut(VEHICLE_CHUNK))
                .zip(g.par_chunks_mut(VEHICLE_CHUNK))
                .enumerate()
                .map(|(k, (((x, v), h), g))| pass(off + k * VEHICLE_CHUNK, x, v, h, g))
                .reduce(Synced::default, Synced::or)
        };
        // … and on a ring vehicle 0 follows the last one, a lap ahead.
        if off == 0 {
            let last = n - 1;
            self.spacing[0] = self.x[last] + self.ring_length_m.unwrap_or(0.0) - self.x[0];
            self.gap[0] = self.spacing[0] - self.lengths_m[last];
            synced.touching |= self.gap[0] <= 0.0;
        }
        synced
    }

    /// Pushes collision onsets to `events`; true if any follower's gap is ≤ 0 now
    /// (`touching`, from [`sync`](Self::sync)).
    fn collisions(&mut self, t: f64, touching: bool, events: &mut Vec<StepEvent>) -> bool {
        if !touching && !self.any_colliding {
            return false;
        }
        let mut any = false;
        for i in self.offset..self.n {
            let hit = self.gap[i] <= 0.0;
            if hit && !self.colliding[i] {
                let mut leader = ring_predecessor(i, self.n);
                let mut follower = i;
                if let Some(lane) = &self.lane {
                    (follower, leader) = (lane.ids[i], lane.ids[leader]);
                }
                events.push(StepEvent::Run(RunEvent::Collision {
                    t_s: t,
                    follower,
                    leader,
                    gap_m: self.gap[i],
                }));
            }
            self.colliding[i] = hit;
            any |= hit;
        }
        self.any_colliding = any;
        any
    }

    /// The frame of the current step to every observer at a `recorded` step, else to the
    /// [`Cadence::EveryStep`] ones only; the accelerations only where somebody reads them.
    fn record(
        &mut self,
        observers: &mut [&mut dyn Observer],
        audience: &Audience,
        recorded: bool,
    ) -> Result<(), ObserverError> {
        let t = self.integrator.t_s();
        let accelerations = recorded || audience.every_step_reads_a;
        if accelerations {
            if let Some((_, _, a0)) = self.platoon.leader_position_m(t) {
                self.a[0] = a0;
            }
            let d = self.integrator.derivative(&mut self.platoon);
            let copy = |a: &mut [f64], d: &[f64]| {
                for (a, d) in a.iter_mut().zip(d.chunks_exact(2)) {
                    *a = d[1];
                }
            };
            let a = &mut self.a[self.offset..];
            if self.n < PARALLEL_VEHICLES {
                copy(a, d);
            } else {
                a.par_chunks_mut(VEHICLE_CHUNK)
                    .zip(d.par_chunks(2 * VEHICLE_CHUNK))
                    .for_each(|(a, d)| copy(a, d));
            }
        }
        let step = self.steps_before + self.integrator.steps();
        let frame = match self.lane.as_deref_mut() {
            None => Frame {
                step,
                t_s: t,
                x_m: &self.x,
                v_mps: &self.v,
                a_mps2: if accelerations { &self.a } else { &[] },
                spacing_m: &self.spacing,
                gap_m: &self.gap,
                predecessor: &[],
            },
            Some(lane) => lane.frame(
                step,
                t,
                &self.x,
                &self.v,
                accelerations.then_some(&self.a[..]),
                &self.spacing,
                &self.gap,
            ),
        };
        for (o, &cadence) in observers.iter_mut().zip(&audience.cadences) {
            if recorded || cadence == Cadence::EveryStep {
                o.record(&frame)?;
            }
        }
        Ok(())
    }
}

/// The one way the core builds a platoon, at the start and at every lane event.
fn build_platoon(
    pop: &Population,
    leader: Option<Leader>,
    overrides: Vec<Override>,
    imperfections: Imperfections,
    earlier: Vec<Earlier>,
    ghosts: usize,
) -> Platoon {
    Platoon::build(
        pop,
        leader,
        overrides,
        imperfections,
        earlier,
        ghosts,
        UNIT_VEHICLES,
    )
}
