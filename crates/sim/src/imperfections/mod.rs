//! What stands between a vehicle's ideal law and what it does: the drivers' acceleration
//! noise ([`noise`]), the CACCs' V2V links ([`v2v`]), the CAVs' sensors ([`perception`]).
//! (The actuator lag is a state of the integrator, so it lives with the platoon's system:
//! `platoon/actuation.rs`.)
//!
//! One owner, [`Imperfections`], holds them all for a run, and the rest of the core talks to
//! it only: the loop [advances](Imperfections::advance) it once per step, the platoon asks it
//! before and after each evaluation what to measure and send, both gather loops hand it what
//! a vehicle would see and get back what it sees ([`Seeing::observe`]), and a lane event
//! [re-lanes](Imperfections::relane) it. Every random stream is keyed by the run's seed and
//! the vehicle's id, so a vehicle keeps its stream when the lane changes around it, and an
//! entering vehicle gets streams of its own.
//!
//! A new imperfection is a file here, a field of [`Imperfections`] and the line in each of
//! [`Imperfections::new`], [`Imperfections::relane`] and [`Imperfections::advance`] that
//! call it; what it changes in what a vehicle sees goes into [`Seeing::observe`].

pub mod noise;
pub mod perception;
pub mod v2v;

use stopgo_model::Observation;

use crate::population::{Driver, Population};
use noise::DriverNoise;
use perception::{Seen, Sensors};
use v2v::{FallbackChange, Held, LinkedVehicle, V2v};

/// Every imperfection of a run's vehicles, in lane order (follower `k` is the vehicle in slot
/// `k + offset`).
#[derive(Debug, Clone, Default)]
pub struct Imperfections {
    noise: Option<DriverNoise>,
    v2v: Option<V2v>,
    sensors: Option<Sensors>,
}

/// How the lane changed at an event, per follower of the new lane (for the imperfections to
/// follow their vehicles).
#[derive(Debug, Clone)]
pub struct Relane<'a> {
    /// The new lane.
    pub pop: &'a Population,
    /// Slot → vehicle id in the new lane.
    pub ids: &'a [usize],
    /// Per new follower: the old follower it was (None: it enters now).
    pub from: &'a [Option<usize>],
    /// Per new follower: its predecessor is not the one it had.
    pub new_predecessor: &'a [bool],
    /// The event's time (a step boundary), s.
    pub t_s: f64,
}

impl Imperfections {
    /// The imperfections of `pop`'s vehicles at the start, vehicle in slot `s` having id
    /// `ids[s]`: streams seeded by `seed` and the id, advanced every `dt_s`.
    pub fn new(pop: &Population, ids: &[usize], seed: u64, dt_s: f64) -> Self {
        let offset = usize::from(pop.is_open_road());
        let noise: Vec<_> = pop.vehicles[offset..].iter().map(|v| v.noise).collect();
        let noise = noise
            .iter()
            .any(Option::is_some)
            .then(|| DriverNoise::keyed(&noise, &ids[offset..], seed, dt_s));
        let linked = linked_vehicles(pop, ids);
        let v2v =
            (!linked.is_empty()).then(|| V2v::new(pop.len() - offset, offset, &linked, seed, dt_s));
        let perceiving = perceiving_vehicles(pop, ids);
        let sensors = (!perceiving.is_empty())
            .then(|| Sensors::keyed(pop.len() - offset, offset, &perceiving, seed, dt_s));
        Imperfections {
            noise,
            v2v,
            sensors,
        }
        .pruned()
    }

    /// Drops the parts no vehicle has.
    fn pruned(mut self) -> Self {
        self.noise = self.noise.filter(|n| !n.is_empty());
        self.v2v = self.v2v.filter(|v| !v.is_empty());
        self.sensors = self.sensors.filter(|s| !s.is_empty());
        self
    }

    /// The imperfections after a lane event: a vehicle that stays keeps its streams and
    /// state, one that leaves takes them along, one that enters gets fresh ones (keyed by its
    /// id), a CACC whose predecessor changed re-links, a filter whose target changed restarts.
    pub fn relane(&mut self, lane: &Relane<'_>, seed: u64, dt_s: f64) {
        let offset = usize::from(lane.pop.is_open_road());
        let followers = &lane.pop.vehicles[offset..];
        let noise: Vec<_> = followers.iter().map(|v| v.noise).collect();
        let ids = &lane.ids[offset..];
        self.noise = match self.noise.take() {
            Some(mut n) => {
                n.relane(lane.from, &noise, ids, seed, dt_s);
                Some(n)
            }
            None if noise.iter().any(Option::is_some) => {
                let mut n = DriverNoise::keyed(&[], &[], seed, dt_s);
                n.relane(lane.from, &noise, ids, seed, dt_s);
                Some(n)
            }
            None => None,
        };
        let linked = linked_vehicles(lane.pop, lane.ids);
        let mut v2v = self.v2v.take().unwrap_or_else(|| {
            V2v::new(0, offset, &[], seed, dt_s).at_step(steps_at(lane.t_s, dt_s))
        });
        v2v.relane(lane, &linked, seed);
        self.v2v = Some(v2v);
        let perceiving = perceiving_vehicles(lane.pop, lane.ids);
        let mut sensors = self.sensors.take().unwrap_or_else(|| {
            Sensors::keyed(0, offset, &[], seed, dt_s).at_step(steps_at(lane.t_s, dt_s))
        });
        sensors.relane(lane, &perceiving, seed);
        self.sensors = Some(sensors);
        *self = std::mem::take(self).pruned();
    }

    /// Moves every time-stepped part to the next step boundary (the drivers' noise, the V2V
    /// messages, the sensors); fallbacks that start or end there are pushed to `changes`.
    /// True when the sensors measure at the new boundary (what a driver sees there is then
    /// not what it saw at the end of the step).
    pub fn advance(&mut self, changes: &mut Vec<FallbackChange>) -> bool {
        if let Some(noise) = &mut self.noise {
            noise.advance();
        }
        if let Some(v2v) = &mut self.v2v {
            v2v.advance(changes);
        }
        self.sensors.as_mut().is_some_and(Sensors::advance)
    }

    /// Some driver is noisy.
    pub fn noisy(&self) -> bool {
        self.noise.is_some()
    }

    /// Per follower: whether its law reads its sensors (empty: nobody's does).
    pub fn perceiving(&self) -> &[bool] {
        self.sensors.as_ref().map_or(&[][..], |p| p.perceiving())
    }

    /// Whether the next evaluation must measure first, and then `truth(vehicle)`, what the
    /// law of the vehicle in that slot would read, for every sensor due.
    pub(crate) fn measure(&mut self, truth: impl FnMut(usize) -> Seen) {
        if let Some(p) = self.sensors.as_mut().filter(|p| p.sample_due()) {
            p.record(truth);
        }
    }

    /// Whether the messages of this boundary are still to be recorded.
    pub(crate) fn sends_due(&self) -> bool {
        self.v2v.as_ref().is_some_and(V2v::sample_due)
    }

    /// Records the messages due at this boundary, through `values(slot, n)` = (the
    /// acceleration of that vehicle's predecessor, the speed of the vehicle n ahead).
    pub(crate) fn send(&mut self, values: impl FnMut(usize, usize) -> (f64, f64)) {
        if let Some(v2v) = self.v2v.as_mut().filter(|v| v.sample_due()) {
            v2v.record(values);
        }
    }

    /// What the gather loops read in this step.
    pub(crate) fn seeing(&self) -> Seeing<'_> {
        let (linked, held) = self
            .v2v
            .as_ref()
            .map_or((&[][..], &[][..]), |v| (v.linked(), v.held()));
        Seeing {
            noise_mps2: self.noise.as_ref().map_or(&[][..], |n| n.values_mps2()),
            linked,
            held,
            perceiving: self.perceiving(),
            seen: self.sensors.as_ref().map_or(&[][..], |p| p.seen()),
        }
    }
}

/// What the imperfections change in one step, as the gather loops read it: per follower
/// (empty slices: nobody has that imperfection).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Seeing<'a> {
    /// The drivers' noise, m/s².
    pub(crate) noise_mps2: &'a [f64],
    /// Whether its CACC reads V2V through a link, and what it reads.
    linked: &'a [bool],
    held: &'a [Held],
    /// Whether its law reads its sensors, and what.
    perceiving: &'a [bool],
    seen: &'a [Seen],
}

impl Seeing<'_> {
    /// Whether follower `k` sees anything else than the truth (only then need the vectorised
    /// loop ask [`Seeing::observe`]).
    #[inline(always)]
    pub(crate) fn perceives(&self, k: usize) -> bool {
        self.perceiving.get(k).copied().unwrap_or(false)
    }

    /// What follower `k`, whose law reads `predecessors` vehicles ahead (and its predecessor's
    /// acceleration if `reads_accel`), sees where it would see `truth` (its predecessor's
    /// speed being `pred_speed_mps`): a V2V link replaces what the messages carry by the held
    /// values (the predecessor's speed in a fallback), the sensors replace the measured ones.
    #[inline(always)]
    pub(crate) fn observe(
        &self,
        k: usize,
        truth: Observation,
        pred_speed_mps: f64,
        predecessors: u32,
        reads_accel: bool,
    ) -> Observation {
        let mut obs = truth;
        if reads_accel {
            if let Some(true) = self.linked.get(k) {
                let h = self.held[k];
                obs.leader_accel_mps2 = h.accel_mps2;
                if predecessors > 1 {
                    obs.speed_n_ahead_mps = if h.speed_n_ahead_mps.is_nan() {
                        pred_speed_mps
                    } else {
                        h.speed_n_ahead_mps
                    };
                }
            }
        }
        if let Some(true) = self.perceiving.get(k) {
            let seen = perceived(self.seen[k]);
            obs = Observation {
                leader_accel_mps2: obs.leader_accel_mps2,
                speed_n_ahead_mps: if predecessors > 1 {
                    obs.speed_n_ahead_mps
                } else {
                    seen.speed_n_ahead_mps
                },
                ..seen
            };
        }
        obs
    }
}

/// What a perceiving vehicle's law reads: its sensors' held values (the speed ahead of a
/// one-predecessor law is the predecessor's, own speed plus relative speed).
#[inline(always)]
fn perceived(seen: Seen) -> Observation {
    Observation {
        spacing_m: seen.spacing_m,
        gap_m: seen.gap_m,
        speed_mps: seen.speed_mps,
        dv_mps: seen.dv_mps,
        leader_accel_mps2: 0.0,
        speed_n_ahead_mps: seen.speed_mps + seen.dv_mps,
    }
}

/// Step boundaries from 0 to `t_s` (an event's time is one).
fn steps_at(t_s: f64, dt_s: f64) -> u64 {
    (t_s / dt_s).round() as u64
}

/// The CACCs with a V2V link, by slot (their channels keyed by id).
fn linked_vehicles(pop: &Population, ids: &[usize]) -> Vec<LinkedVehicle> {
    pop.vehicles
        .iter()
        .enumerate()
        .filter_map(|(i, v)| match (v.driver, v.v2v) {
            (Driver::Cav(c), Some(link)) => Some(LinkedVehicle {
                vehicle: i,
                id: ids[i],
                link,
                comm_delay_s: c.comm_delay_s(),
                ahead: c.predecessors() as usize,
                v_star_mps: pop.v_star_mps,
            }),
            _ => None,
        })
        .collect()
}

/// The CAVs with sensors: (slot, id, sensors, the delay of their predecessor data).
fn perceiving_vehicles(pop: &Population, ids: &[usize]) -> Vec<perception::Perceiving> {
    pop.vehicles
        .iter()
        .enumerate()
        .filter_map(|(i, v)| match (v.driver, v.perception) {
            (Driver::Cav(c), Some(p)) => Some(perception::Perceiving {
                vehicle: i,
                id: ids[i],
                perception: p,
                predecessor_delay_s: c.input_delays().predecessor_s,
            }),
            _ => None,
        })
        .collect()
}
