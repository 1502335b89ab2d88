//! Vehicles entering and leaving the lane during a run (docs/format.md §7 `events`): who is in the
//! lane in which order, and how the population changes at an event. The state of the delay system
//! stays in lane order (follower k follows k − 1, as its fast paths need); the [`Lane`] keeps
//! the by-id bookkeeping: the map from lane slot to vehicle id, the outputs by id, and what
//! each follower whose predecessor changed saw before (its reaction time spans the event).

use stopgo_dde::Source;

use crate::observer::{Frame, VehicleKind};
use crate::platoon::earlier::{Ahead, Earlier};
use crate::platoon::Override;
use crate::population::{Population, Vehicle};

/// A change to the lane.
#[derive(Debug, Clone, PartialEq)]
pub enum LaneEvent {
    /// `vehicle` enters in front of vehicle `ahead_of` (an id) at bumper-to-bumper gap
    /// `gap_m` to it, at `speed_mps`; it takes the next free id.
    CutIn {
        t_s: f64,
        ahead_of: usize,
        gap_m: f64,
        speed_mps: f64,
        vehicle: Box<Vehicle>,
    },
    /// Vehicle `vehicle` (an id) leaves the lane.
    CutOut { t_s: f64, vehicle: usize },
}

impl LaneEvent {
    pub fn t_s(&self) -> f64 {
        match self {
            LaneEvent::CutIn { t_s, .. } | LaneEvent::CutOut { t_s, .. } => *t_s,
        }
    }
}

/// Why an event cannot apply to the lane as it is at its time.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LaneEventError {
    #[error("events[{event}]: vehicle {vehicle} is not in the lane at t = {t_s} s")]
    Absent {
        event: usize,
        vehicle: usize,
        t_s: f64,
    },
    #[error("events[{event}]: vehicle {vehicle} is the leader, whose motion is prescribed")]
    Leader { event: usize, vehicle: usize },
    #[error("events[{event}]: events must be in time order")]
    Order { event: usize },
    #[error("events: cut-ins and cut-outs need an open road (a leader)")]
    Ring,
}

/// Checks `events` against the initial lane of `n` vehicles (ids 0..n, vehicle 0 the
/// open-road leader): time order, and every vehicle named there at its time. What depends on
/// the motion (the entering vehicle overlapping the one ahead) is only known when the run gets
/// there, and shows as a collision at that time.
pub fn check_events(events: &[LaneEvent], n: usize, open_road: bool) -> Result<(), LaneEventError> {
    if !events.is_empty() && !open_road {
        return Err(LaneEventError::Ring);
    }
    let mut lane: Vec<usize> = (0..n).collect();
    let mut next_id = n;
    let mut last_t = f64::NEG_INFINITY;
    for (k, e) in events.iter().enumerate() {
        if e.t_s() < last_t {
            return Err(LaneEventError::Order { event: k });
        }
        last_t = e.t_s();
        let (LaneEvent::CutIn {
            ahead_of: id, t_s, ..
        }
        | LaneEvent::CutOut { vehicle: id, t_s }) = *e;
        let slot = lane
            .iter()
            .position(|&v| v == id)
            .ok_or(LaneEventError::Absent {
                event: k,
                vehicle: id,
                t_s,
            })?;
        if slot == 0 {
            return Err(LaneEventError::Leader {
                event: k,
                vehicle: id,
            });
        }
        match e {
            LaneEvent::CutIn { .. } => {
                lane.insert(slot, next_id);
                next_id += 1;
            }
            LaneEvent::CutOut { .. } => {
                lane.remove(slot);
            }
        }
    }
    Ok(())
}

/// Ids that ever drive in a run of `n` initial vehicles with `events`.
pub fn total_ids(n: usize, events: &[LaneEvent]) -> usize {
    n + events
        .iter()
        .filter(|e| matches!(e, LaneEvent::CutIn { .. }))
        .count()
}

/// The lane after one event: the population in the new lane order, the new slot → id map, and
/// for each new slot the old slot it comes from (None for the entering vehicle).
pub(crate) struct Relaned {
    pub(crate) pop: Population,
    pub(crate) ids: Vec<usize>,
    pub(crate) from: Vec<Option<usize>>,
}

/// Applies `event` to the lane `pop` (slot → id `ids`); `x_m[slot]` are the current
/// positions; `next_id` is the entering vehicle's id. None if the event names a vehicle not in
/// the lane or the leader (refused before the run by [`check_events`]).
pub(crate) fn relane(
    pop: &Population,
    ids: &[usize],
    x_m: &[f64],
    event: &LaneEvent,
    next_id: usize,
) -> Option<Relaned> {
    let mut from: Vec<Option<usize>> = (0..ids.len()).map(Some).collect();
    let mut new_ids = ids.to_vec();
    let mut pop = pop.clone();
    match event {
        LaneEvent::CutOut { vehicle, .. } => {
            let slot = ids.iter().position(|v| v == vehicle).filter(|&s| s > 0)?;
            from.remove(slot);
            new_ids.remove(slot);
            pop.vehicles.remove(slot);
            pop.x0_m.remove(slot);
            pop.spacings_m.remove(slot);
        }
        LaneEvent::CutIn {
            ahead_of,
            gap_m,
            vehicle,
            ..
        } => {
            let slot = ids.iter().position(|v| v == ahead_of).filter(|&s| s > 0)?;
            from.insert(slot, None);
            new_ids.insert(slot, next_id);
            pop.vehicles.insert(slot, **vehicle);
            pop.x0_m.insert(slot, x_m[slot] + gap_m + vehicle.length_m);
            pop.spacings_m.insert(slot, f64::NAN);
        }
    }
    Some(Relaned {
        pop,
        ids: new_ids,
        from,
    })
}

/// Where each component of the new state comes from: positions and speeds of kept followers,
/// then the lag states (one per lagged follower, in lane order, as `Actuation` lays them out).
/// `offset` is 1 on an open road (the leader has no state).
pub(crate) fn sources(old: &Population, new: &Relaned, offset: usize) -> Vec<Source> {
    let lag_states = |pop: &Population| -> Vec<Option<usize>> {
        let first = 2 * (pop.len() - offset);
        let mut next = first;
        pop.vehicles[offset..]
            .iter()
            .map(|v| {
                (v.actuator_lag_s > 0.0).then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect()
    };
    let old_lags = lag_states(old);
    let new_lags = lag_states(&new.pop);
    let followers = new.pop.len() - offset;
    let mut sources = vec![Source::New; 2 * followers + new_lags.iter().flatten().count()];
    for (k, from) in new.from[offset..].iter().enumerate() {
        let Some(old_slot) = *from else { continue };
        let old_k = old_slot - offset;
        sources[2 * k] = Source::Kept(2 * old_k);
        sources[2 * k + 1] = Source::Kept(2 * old_k + 1);
        if let (Some(s), Some(o)) = (new_lags[k], old_lags[old_k]) {
            sources[s] = Source::Kept(o);
        }
    }
    sources
}

/// What changed in the lane at a step (for the observers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LaneChange {
    /// Vehicle `vehicle` (a new id) entered in front of `ahead_of`.
    CutIn { vehicle: usize, ahead_of: usize },
    /// Vehicle `vehicle` left.
    CutOut { vehicle: usize },
}

/// A follower that still sees, at some delay, the vehicle it followed before an event: by id.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EarlierById {
    follower: usize,
    ahead: usize,
    /// Delayed times before this read `ahead`, s.
    before_s: f64,
    /// After this time nobody reads it, s.
    until_s: f64,
}

/// The lane of a run with cut-ins and cut-outs: the population in lane order, which vehicle
/// is in which slot, and the outputs by id.
pub(crate) struct Lane {
    pub(crate) pop: Population,
    /// Slot → vehicle id.
    pub(crate) ids: Vec<usize>,
    events: Vec<LaneEvent>,
    /// The next event to apply.
    next: usize,
    /// The id the next entering vehicle takes.
    next_id: usize,
    /// The scenario's overrides, by vehicle id.
    overrides: Vec<Override>,
    pub(crate) kinds: Vec<VehicleKind>,
    pub(crate) lengths_m: Vec<f64>,
    earlier: Vec<EarlierById>,
    /// The ids of the ghosts of the current platoon, in component order.
    ghost_ids: Vec<usize>,
    /// The frame by id (NaN for vehicles not in the lane).
    x: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    spacing: Vec<f64>,
    gap: Vec<f64>,
    predecessor: Vec<Option<usize>>,
}

/// The platoon to build after an event, and how the state maps onto it.
pub(crate) struct Rebuilt {
    pub(crate) relaned: Relaned,
    /// Per new follower: its predecessor is not the one it had.
    pub(crate) new_predecessor: Vec<bool>,
    /// The scenario's overrides, by slot.
    pub(crate) overrides: Vec<Override>,
    /// The earlier views, by slot, with ghost components counted from `ghost_first`.
    pub(crate) earlier: Vec<Earlier>,
    pub(crate) ghosts: usize,
    /// Where each ghost's two components come from in the old state.
    pub(crate) ghost_sources: Vec<Source>,
    /// The entering vehicle's slot, if one entered.
    pub(crate) entering: Option<usize>,
    pub(crate) change: LaneChange,
}

impl Lane {
    pub(crate) fn new(pop: &Population, overrides: Vec<Override>, events: Vec<LaneEvent>) -> Self {
        let total = total_ids(pop.len(), &events);
        let mut kinds: Vec<VehicleKind> = pop.vehicles.iter().map(|v| v.kind).collect();
        let mut lengths_m: Vec<f64> = pop.vehicles.iter().map(|v| v.length_m).collect();
        for e in &events {
            if let LaneEvent::CutIn { vehicle, .. } = e {
                kinds.push(vehicle.kind);
                lengths_m.push(vehicle.length_m);
            }
        }
        Lane {
            pop: pop.clone(),
            ids: (0..pop.len()).collect(),
            events,
            next: 0,
            next_id: pop.len(),
            overrides,
            kinds,
            lengths_m,
            earlier: Vec::new(),
            ghost_ids: Vec::new(),
            x: vec![f64::NAN; total],
            v: vec![f64::NAN; total],
            a: vec![f64::NAN; total],
            spacing: vec![f64::NAN; total],
            gap: vec![f64::NAN; total],
            predecessor: vec![None; total],
        }
    }

    /// The next event, if it is due by `due_s`; it is then taken.
    pub(crate) fn take_due(&mut self, due_s: f64) -> Option<LaneEvent> {
        let e = self
            .events
            .get(self.next)
            .filter(|e| e.t_s() <= due_s)?
            .clone();
        self.next += 1;
        Some(e)
    }

    /// Applies `event` at `t_s` (the lane's positions by slot `x_m`; `old_ghost_first` the
    /// first ghost component of the current platoon, `dt_s` the step): the lane after it and
    /// what the platoon is rebuilt from; None if it names a vehicle not in the lane.
    pub(crate) fn apply(
        &mut self,
        event: &LaneEvent,
        x_m: &[f64],
        t_s: f64,
        dt_s: f64,
        old_ghost_first: usize,
    ) -> Option<Rebuilt> {
        let relaned = relane(&self.pop, &self.ids, x_m, event, self.next_id)?;
        let offset = usize::from(self.pop.is_open_road());
        let entering = relaned.from.iter().position(Option::is_none);
        let change = match *event {
            LaneEvent::CutIn { ahead_of, .. } => LaneChange::CutIn {
                vehicle: self.next_id,
                ahead_of,
            },
            LaneEvent::CutOut { vehicle, .. } => LaneChange::CutOut { vehicle },
        };
        if entering.is_some() {
            self.next_id += 1;
        }
        let (new_ids, new_pop) = (&relaned.ids, &relaned.pop);
        // Who each follower followed, and follows now.
        let mut new_predecessor = vec![false; new_ids.len() - offset];
        self.earlier
            .retain(|e| e.until_s >= t_s && new_ids.contains(&e.follower));
        for (slot, from) in relaned.from.iter().enumerate().skip(offset.max(1)) {
            let now = new_ids[slot - 1];
            let before = from.and_then(|o| o.checked_sub(1)).map(|o| self.ids[o]);
            if before == Some(now) {
                continue;
            }
            new_predecessor[slot - offset] = true;
            if let Some(ahead) = before {
                let delay_s = new_pop.vehicles[slot].driver.input_delays().predecessor_s;
                self.earlier.push(EarlierById {
                    follower: new_ids[slot],
                    ahead,
                    // Within a millionth of a step: a delay on the grid reads the event's
                    // point as the new predecessor's.
                    before_s: t_s - 1e-6 * dt_s,
                    until_s: t_s + delay_s + dt_s,
                });
            }
        }
        // The views by slot; a vehicle that left is read from a ghost.
        let followers = new_ids.len() - offset;
        let lag_states = new_pop.vehicles[offset..]
            .iter()
            .filter(|v| v.actuator_lag_s > 0.0)
            .count();
        let ghost_first = 2 * followers + lag_states;
        let mut ghost_ids: Vec<usize> = Vec::new();
        let mut earlier: Vec<Earlier> = Vec::new();
        for e in &self.earlier {
            let Some(vehicle) = new_ids.iter().position(|&id| id == e.follower) else {
                continue;
            };
            let ahead = match new_ids.iter().position(|&id| id == e.ahead) {
                Some(0) if offset == 1 => Ahead::Leader,
                Some(q) => Ahead::Component(2 * (q - offset)),
                None => {
                    let g = match ghost_ids.iter().position(|&id| id == e.ahead) {
                        Some(g) => g,
                        None => {
                            ghost_ids.push(e.ahead);
                            ghost_ids.len() - 1
                        }
                    };
                    Ahead::Component(ghost_first + 2 * g)
                }
            };
            earlier.push(Earlier {
                vehicle,
                before_s: e.before_s,
                ahead,
                length_m: self.lengths_m[e.ahead],
            });
        }
        earlier.sort_by(|a, b| {
            (a.vehicle, a.before_s)
                .partial_cmp(&(b.vehicle, b.before_s))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        // A ghost's past: the vehicle's own components if it was in the lane, else its ghost's.
        let mut ghost_sources = Vec::with_capacity(2 * ghost_ids.len());
        for id in &ghost_ids {
            let c = match self.ids.iter().position(|v| v == id) {
                Some(q) => 2 * (q - offset),
                None => {
                    let g = self.ghost_ids.iter().position(|v| v == id)?;
                    old_ghost_first + 2 * g
                }
            };
            ghost_sources.extend([Source::Kept(c), Source::Kept(c + 1)]);
        }
        let overrides = self
            .overrides
            .iter()
            .filter_map(|o| {
                let slot = new_ids.iter().position(|&id| id == o.vehicle)?;
                Some(Override {
                    vehicle: slot,
                    ..*o
                })
            })
            .collect();
        let ghosts = ghost_ids.len();
        self.ghost_ids = ghost_ids;
        Some(Rebuilt {
            relaned,
            new_predecessor,
            overrides,
            earlier,
            ghosts,
            ghost_sources,
            entering,
            change,
        })
    }

    /// The lane after `rebuilt` was applied.
    pub(crate) fn commit(&mut self, relaned: Relaned) {
        self.pop = relaned.pop;
        self.ids = relaned.ids;
    }

    /// The frame by id from the frame by slot.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn frame<'a>(
        &'a mut self,
        step: u64,
        t_s: f64,
        x: &[f64],
        v: &[f64],
        a: Option<&[f64]>,
        spacing: &[f64],
        gap: &[f64],
    ) -> Frame<'a> {
        for out in [
            &mut self.x,
            &mut self.v,
            &mut self.a,
            &mut self.spacing,
            &mut self.gap,
        ] {
            out.fill(f64::NAN);
        }
        self.predecessor.fill(None);
        for (slot, &id) in self.ids.iter().enumerate() {
            self.x[id] = x[slot];
            self.v[id] = v[slot];
            if let Some(a) = a {
                self.a[id] = a[slot];
            }
            self.spacing[id] = spacing[slot];
            self.gap[id] = gap[slot];
            self.predecessor[id] = slot.checked_sub(1).map(|s| self.ids[s]);
        }
        Frame {
            step,
            t_s,
            x_m: &self.x,
            v_mps: &self.v,
            a_mps2: if a.is_some() { &self.a } else { &[] },
            spacing_m: &self.spacing,
            gap_m: &self.gap,
            predecessor: &self.predecessor,
        }
    }
}
