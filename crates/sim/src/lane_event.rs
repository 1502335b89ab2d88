//! Vehicles entering and leaving the lane during a run (SPEC §7 `events`): who is in the lane
//! in which order, and how the population changes at an event. The state of the delay system
//! stays in lane order (follower k follows k − 1, as its fast paths need); a map from lane slot
//! to vehicle id keeps every vehicle's id for the outputs.

use stopgo_dde::Source;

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
