//! The penetration axis: a share of the HDVs turned into CAVs — how many CAVs does a platoon
//! need (Wu et al. find that 6 % stabilise their platoon)?
//!
//! ```json
//! {"penetration": {"values": [0, 0.05, 0.1, 0.2],    // shares 0..1 (or "linspace": [a, b, n])
//!                  "group": 1,                        // only this hdv group (default: all HDVs)
//!                  "placement": "even",               // or "seeded"
//!                  "seed": 7,                         // seeded placement (default: the scenario's seed)
//!                  "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5},
//!                  "accel_bounds_mps2": [-8, 3]}}     // of the new CAVs (default: none)
//! ```
//!
//! **Which HDVs.** The scope is the HDVs of `group` (or all HDVs), front to back, N of them;
//! `n = round(share · N)` of them (nearest whole number, halves up) become CAVs:
//! - `even`: scope positions `⌊k N / n⌋`, k = 0..n−1 — each new CAV leads a sub-platoon of
//!   about N/n HDVs, the first at the front of the scope (the layout of the n* question);
//! - `seeded`: the first n of a random permutation of the scope, so a larger share keeps the
//!   CAVs of a smaller one. The permutation is Fisher–Yates on `ChaCha8Rng::seed_from_u64(seed)`
//!   stream 1 (the population uses stream 0), each index drawn as `next_u64` mod m with
//!   rejection of the top partial block.
//!
//! **The same drivers.** The scenario's population is drawn first, exactly as without the axis;
//! then the chosen vehicles get a CAV controller (its distributions, if any, drawn after the
//! permutation from the same stream, vehicle by vehicle) and keep their length. Every other
//! driver keeps their own sampled parameters, so shares differ only by the CAVs. The
//! equilibrium is then re-established: on an open road each new CAV starts at its own
//! equilibrium spacing at v*, on a ring the common speed is solved again; a scenario's
//! `position_noise_m` offsets are kept.

use rand::{RngCore, SeedableRng};
use schemars::JsonSchema;
use serde::Deserialize;
use stopgo_model::{
    ring_equilibrium, ring_predecessor, CavControllerSpec, ChaCha8Rng, ModelError, ParamError,
    RingError, SampleContext, SteadyStates,
};

use stopgo_scenario::format::{GroupKind, Road};
use stopgo_scenario::prepare::Prepared;
use stopgo_sim::observer::VehicleKind;
use stopgo_sim::population::{Driver, Population};

/// Where the new CAVs go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Evenly spaced, the first at the front of the scope.
    #[default]
    Even,
    /// Random, reproducible from a seed.
    Seeded,
}

/// The settings of a penetration axis (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Penetration {
    /// Scenario group whose HDVs are converted (None: every HDV).
    pub group: Option<usize>,
    pub placement: Placement,
    /// Seed of a `seeded` placement (None: the scenario's seed).
    pub seed: Option<u64>,
    pub controller: CavControllerSpec,
    /// `[a_min, a_max]` of the new CAVs, m/s² (None: unbounded).
    pub accel_bounds_mps2: Option<[f64; 2]>,
}

/// How many of `hdvs` HDVs a share turns into CAVs: the nearest whole number, halves up.
pub fn cav_count(share: f64, hdvs: usize) -> usize {
    ((share * hdvs as f64).round().max(0.0) as usize).min(hdvs)
}

/// Scope positions of `n` evenly placed CAVs among `hdvs`: `⌊k·hdvs/n⌋`.
pub fn even_positions(n: usize, hdvs: usize) -> Vec<usize> {
    (0..n).map(|k| k * hdvs / n).collect()
}

/// The generator of a seeded placement: stream 1 of `ChaCha8Rng::seed_from_u64(seed)`.
pub fn placement_rng(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    rng
}

/// A uniform integer in `0..m` (`m ≥ 1`): `next_u64` mod m, redrawn in the top partial block so
/// every value is equally likely (and the result is the same on every platform).
fn below(rng: &mut ChaCha8Rng, m: u64) -> u64 {
    let limit = (u64::MAX / m) * m;
    loop {
        let x = rng.next_u64();
        if x < limit {
            return x % m;
        }
    }
}

/// Scope positions of `n` seeded CAVs among `hdvs`, ascending: the first `n` of a Fisher–Yates
/// permutation (so they are nested in `n`).
pub fn seeded_positions(n: usize, hdvs: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut order: Vec<usize> = (0..hdvs).collect();
    for i in (1..hdvs).rev() {
        let j = below(rng, i as u64 + 1) as usize;
        order.swap(i, j);
    }
    let mut chosen = order[..n].to_vec();
    chosen.sort_unstable();
    chosen
}

/// Why a penetration axis could not convert a run's HDVs. Always bad input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PenetrationError {
    #[error("group {group}: the scenario has {groups} groups (0..{})", .groups.saturating_sub(1))]
    NoSuchGroup { group: usize, groups: usize },
    #[error("group {group} is a cav group: only HDVs are turned into CAVs")]
    NotHdvGroup { group: usize },
    #[error("penetration.controller.{}: {}", .0.field, .0)]
    Controller(ParamError),
    #[error("penetration.controller: no controller was drawn")]
    NoController,
    #[error("no equilibrium on the ring with these CAVs: {0}")]
    NoRingEquilibrium(RingError),
    #[error("vehicle {vehicle} (a new CAV) has no equilibrium at v* = {v_star_mps} m/s: {source}")]
    NoEquilibrium {
        vehicle: usize,
        v_star_mps: f64,
        source: ModelError,
    },
    #[error(
        "with the new CAVs vehicle {vehicle} starts overlapping vehicle {ahead} (gap {gap_m:.3} m)"
    )]
    Overlap {
        vehicle: usize,
        ahead: usize,
        gap_m: f64,
    },
}

impl Penetration {
    /// Turns `share` of the scope's HDVs of `prepared` into CAVs; the number converted.
    /// Errors are bad input (a group that is not an hdv group, no equilibrium left, ...).
    pub fn apply(&self, share: f64, prepared: &mut Prepared) -> Result<usize, PenetrationError> {
        let scenario = &prepared.loaded.scenario;
        if let Some(g) = self.group {
            match scenario.vehicles.get(g) {
                None => {
                    return Err(PenetrationError::NoSuchGroup {
                        group: g,
                        groups: scenario.vehicles.len(),
                    })
                }
                Some(group) if group.kind != GroupKind::Hdv => {
                    return Err(PenetrationError::NotHdvGroup { group: g })
                }
                Some(_) => {}
            }
        }
        let pop = &mut prepared.population;
        let scope: Vec<usize> = pop
            .vehicles
            .iter()
            .enumerate()
            .filter(|(_, v)| {
                v.kind == VehicleKind::Hdv && self.group.is_none_or(|g| v.group == Some(g))
            })
            .map(|(i, _)| i)
            .collect();
        let n = cav_count(share, scope.len());
        if n == 0 {
            return Ok(0);
        }
        let mut rng = placement_rng(self.seed.unwrap_or(scenario.seed));
        let positions = match self.placement {
            Placement::Even => even_positions(n, scope.len()),
            Placement::Seeded => seeded_positions(n, scope.len(), &mut rng),
        };
        // The v* the scenario's own CAVs are built with (an open road without one was
        // refused by Population::build: its v* is the leader's).
        let v_ref = Population::reference_speed_mps(
            scenario.equilibrium_speed_mps,
            pop.ring_length_m,
            pop.len(),
            &pop.ov,
        )
        .unwrap_or(pop.v_star_mps);
        let (lo, hi) = self
            .accel_bounds_mps2
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |[a, b]| (a, b));
        let replaced: Vec<usize> = positions.iter().map(|&p| scope[p]).collect();
        for &i in &replaced {
            let ahead = ring_predecessor(i, pop.len());
            let ctx = SampleContext {
                ov: pop.ov,
                v_star_mps: v_ref,
                length_m: pop.vehicles[i].length_m,
                first_leader_length_m: pop.vehicles[ahead].length_m,
            };
            let controller = self
                .controller
                .sample(1, &mut rng, &ctx)
                .map_err(PenetrationError::Controller)?
                .pop()
                .ok_or(PenetrationError::NoController)?;
            let v = &mut pop.vehicles[i];
            v.kind = VehicleKind::Cav;
            v.driver = Driver::Cav(controller);
            v.accel_min_mps2 = lo;
            v.accel_max_mps2 = hi;
        }
        reequilibrate(pop, &replaced, matches!(scenario.road, Road::Ring { .. }))?;
        Ok(n)
    }
}

/// The equilibrium after `replaced` got new controllers: spacings (and on a ring the common
/// speed) again, positions with the scenario's noise offsets kept, no overlap.
fn reequilibrate(
    pop: &mut Population,
    replaced: &[usize],
    ring: bool,
) -> Result<(), PenetrationError> {
    // Offsets drawn by `initial.position_noise_m` (zero without): x0 minus the nominal places.
    let noise: Vec<f64> = Population::nominal_positions_m(&pop.spacings_m)
        .iter()
        .zip(&pop.x0_m)
        .map(|(nom, x)| x - nom)
        .collect();
    if ring {
        let length_m = pop.ring_length_m.unwrap_or(0.0);
        let states: Vec<SteadyStates> = pop
            .vehicles
            .iter()
            .map(|v| v.driver.steady_states(&pop.ov))
            .collect();
        let eq =
            ring_equilibrium(&states, length_m).map_err(PenetrationError::NoRingEquilibrium)?;
        pop.v_star_mps = eq.speed_mps;
        pop.spacings_m = eq.spacings_m;
    } else {
        for &i in replaced {
            let Driver::Cav(c) = pop.vehicles[i].driver else {
                continue;
            };
            pop.spacings_m[i] =
                c.equilibrium_spacing_m(&pop.ov, pop.v_star_mps)
                    .map_err(|source| PenetrationError::NoEquilibrium {
                        vehicle: i,
                        v_star_mps: pop.v_star_mps,
                        source,
                    })?;
        }
    }
    pop.x0_m = Population::nominal_positions_m(&pop.spacings_m)
        .iter()
        .zip(&noise)
        .map(|(x, e)| x + e)
        .collect();
    match pop.first_overlap() {
        Some(o) => Err(PenetrationError::Overlap {
            vehicle: o.vehicle,
            ahead: o.ahead,
            gap_m: o.gap_m,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_round_to_the_nearest_whole_number() {
        assert_eq!(cav_count(0.0, 20), 0);
        assert_eq!(cav_count(0.05, 20), 1);
        assert_eq!(cav_count(0.06, 20), 1); // 1.2
        assert_eq!(cav_count(0.075, 20), 2); // 1.5: halves up
        assert_eq!(cav_count(1.0, 20), 20);
    }

    #[test]
    fn even_positions_lead_equal_sub_platoons() {
        assert_eq!(even_positions(1, 20), [0]);
        assert_eq!(even_positions(4, 20), [0, 5, 10, 15]);
        assert_eq!(even_positions(3, 10), [0, 3, 6]);
        assert_eq!(even_positions(5, 5), [0, 1, 2, 3, 4]);
    }

    #[test]
    fn seeded_positions_are_distinct_nested_and_reproducible() {
        let all = seeded_positions(20, 20, &mut placement_rng(3));
        assert_eq!(all, (0..20).collect::<Vec<_>>());
        let mut previous: Vec<usize> = Vec::new();
        for n in 0..=20 {
            let p = seeded_positions(n, 20, &mut placement_rng(3));
            assert_eq!(p.len(), n);
            assert!(p.windows(2).all(|w| w[0] < w[1]));
            assert!(
                previous.iter().all(|x| p.contains(x)),
                "n = {n}: not nested"
            );
            previous = p;
        }
        assert_ne!(
            seeded_positions(5, 20, &mut placement_rng(3)),
            seeded_positions(5, 20, &mut placement_rng(4))
        );
    }

    #[test]
    fn seeded_positions_are_uniform() {
        // Each of 10 slots is picked by 3 of 10 CAVs... with probability 3/10: over 4000 seeds
        // each slot's count is Binomial(4000, 0.3): mean 1200, sd 29; 6 sd is 174.
        let mut hits = [0u32; 10];
        for seed in 0..4000 {
            for p in seeded_positions(3, 10, &mut placement_rng(seed)) {
                hits[p] += 1;
            }
        }
        for (slot, &h) in hits.iter().enumerate() {
            assert!((1026..=1374).contains(&h), "slot {slot}: {h}");
        }
    }
}
