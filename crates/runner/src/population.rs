//! The vehicles of a scenario: sampled parameters, the equilibrium they share, and where each
//! starts (SPEC §3 order: group by group, vehicle by vehicle; the same file and seed give the
//! same vehicles everywhere).

use rand_distr::{Distribution, Normal};
use stopgo_model::{
    population_rng, ring_equilibrium, CavController, ChaCha8Rng, HdvModel, OptimalVelocity,
    SampleContext, SteadyStates,
};

use serde_json::Value;

use crate::observer::VehicleKind;
use crate::prepare::{human_bytes, memory_fits, BYTES_PER_VEHICLE};
use crate::scenario::{GroupModel, Initial, LoadedScenario, Road, ScenarioError};

/// What drives a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Driver {
    /// The open-road leader: its motion is prescribed.
    Leader,
    Hdv(HdvModel),
    Cav(CavController),
}

/// One vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vehicle {
    pub kind: VehicleKind,
    pub length_m: f64,
    pub driver: Driver,
    /// Acceleration bounds of eq. 2 (±∞ when none).
    pub accel_min_mps2: f64,
    pub accel_max_mps2: f64,
    /// Index of the scenario group (None for the leader).
    pub group: Option<usize>,
}

/// The scenario's vehicles in their initial equilibrium.
#[derive(Debug, Clone)]
pub struct Population {
    pub vehicles: Vec<Vehicle>,
    pub ov: OptimalVelocity,
    /// The common equilibrium speed at t = 0, m/s.
    pub v_star_mps: f64,
    /// Ring length, or None on an open road.
    pub ring_length_m: Option<f64>,
    /// Equilibrium spacing of each vehicle (NaN for the open-road leader), m.
    pub spacings_m: Vec<f64>,
    /// Initial positions (vehicle 0 at 0, the others behind), m.
    pub x0_m: Vec<f64>,
}

impl Population {
    /// Samples the vehicles with the scenario's seed and places them.
    pub fn build(loaded: &LoadedScenario) -> Result<Self, ScenarioError> {
        let s = &loaded.scenario;
        let ov = s.optimal_velocity;
        ov.validate()
            .map_err(|e| loaded.error(format!("optimal_velocity.{}", e.field), e.to_string()))?;
        let open = matches!(s.road, Road::Open);
        if s.vehicles.is_empty() {
            return Err(loaded.error("vehicles", "at least one group of vehicles is needed"));
        }
        for (i, g) in s.vehicles.iter().enumerate() {
            if g.count == 0 {
                return Err(loaded.error(format!("vehicles[{i}].count"), "must be at least 1"));
            }
            if !(g.length_m.is_finite() && g.length_m > 0.0) {
                return Err(loaded.error(
                    format!("vehicles[{i}].length_m"),
                    format!("must be a positive length, got {}", g.length_m),
                ));
            }
            if let Some([lo, hi]) = g.accel_bounds_mps2 {
                if !(lo.is_finite() && hi.is_finite() && lo <= 0.0 && hi >= 0.0 && lo < hi) {
                    return Err(loaded.error(
                        format!("vehicles[{i}].accel_bounds_mps2"),
                        format!("must be [a_min, a_max] with a_min ≤ 0 ≤ a_max, a_min < a_max; got [{lo}, {hi}]"),
                    ));
                }
            }
        }
        let total = s
            .vehicles
            .iter()
            .try_fold(0usize, |n, g| n.checked_add(g.count))
            .ok_or_else(|| {
                loaded.error(
                    "vehicles",
                    "the counts add up to more vehicles than can be counted",
                )
            })?;
        // Every vehicle costs memory from here on: refuse a count that cannot fit before
        // allocating anything per vehicle (a typo such as 10^12 must not abort the program).
        let need = (total as u128 + 1).saturating_mul(BYTES_PER_VEHICLE);
        if let Err(avail) = memory_fits(need) {
            let biggest = s
                .vehicles
                .iter()
                .enumerate()
                .max_by_key(|(_, g)| g.count)
                .map_or(0, |(i, _)| i);
            return Err(loaded.error(
                format!("vehicles[{biggest}].count"),
                format!(
                    "{total} vehicles need about {} of memory (about {} each, before any \
                     delay history), more than the {avail} available",
                    human_bytes(need),
                    human_bytes(BYTES_PER_VEHICLE)
                ),
            ));
        }
        let leader_len = s.leader.as_ref().map_or(5.0, |l| l.length_m);

        let ring_length_m = match s.road {
            Road::Ring { length_m } => Some(length_m),
            Road::Open => None,
        };
        let Some(v_ref) =
            Self::reference_speed_mps(s.equilibrium_speed_mps, ring_length_m, total, &ov)
        else {
            return Err(loaded.error(
                "equilibrium_speed_mps",
                "required on an open road (the leader's speed v*)",
            ));
        };
        if !(v_ref.is_finite() && v_ref >= 0.0) {
            return Err(loaded.error(
                "equilibrium_speed_mps",
                format!("must be a speed ≥ 0, got {v_ref}"),
            ));
        }

        let mut rng: ChaCha8Rng = population_rng(s.seed);
        let mut vehicles = Vec::with_capacity(total + usize::from(open));
        if open {
            vehicles.push(Vehicle {
                kind: VehicleKind::Leader,
                length_m: leader_len,
                driver: Driver::Leader,
                accel_min_mps2: f64::NEG_INFINITY,
                accel_max_mps2: f64::INFINITY,
                group: None,
            });
        }
        let last_len = s.vehicles.last().map_or(5.0, |g| g.length_m);
        for (gi, (g, model)) in s.vehicles.iter().zip(&loaded.groups).enumerate() {
            let first_leader_length_m = match vehicles.last() {
                Some(v) => v.length_m,
                None => last_len, // ring: vehicle 0 follows the last
            };
            let ctx = SampleContext {
                ov,
                v_star_mps: v_ref,
                length_m: g.length_m,
                first_leader_length_m,
            };
            let (lo, hi) = g
                .accel_bounds_mps2
                .map_or((f64::NEG_INFINITY, f64::INFINITY), |[a, b]| (a, b));
            let push = |vehicles: &mut Vec<Vehicle>, kind, driver| {
                vehicles.push(Vehicle {
                    kind,
                    length_m: g.length_m,
                    driver,
                    accel_min_mps2: lo,
                    accel_max_mps2: hi,
                    group: Some(gi),
                })
            };
            match model {
                GroupModel::Hdv(spec) => {
                    let drawn = spec.sample(g.count, &mut rng, &ctx).map_err(|e| {
                        // Without a `spacing_m` in the file, h* = V⁻¹(v*): what is out of range
                        // is then the speed, and the path must name a field the file has.
                        let given = g
                            .model
                            .as_ref()
                            .and_then(Value::as_object)
                            .is_some_and(|m| m.contains_key(e.field));
                        if e.field == "spacing_m" && !given {
                            let why = e.to_string();
                            let why = why.strip_prefix("spacing_m: ").unwrap_or(&why);
                            loaded.error(
                                "equilibrium_speed_mps",
                                format!(
                                    "vehicles[{gi}] gives no spacing_m, so h* = V⁻¹(v*): {why}"
                                ),
                            )
                        } else {
                            loaded.error(format!("vehicles[{gi}].model.{}", e.field), e.to_string())
                        }
                    })?;
                    for m in drawn {
                        push(&mut vehicles, VehicleKind::Hdv, Driver::Hdv(m));
                    }
                }
                GroupModel::Cav(spec) => {
                    let drawn = spec.sample(g.count, &mut rng, &ctx).map_err(|e| {
                        loaded.error(
                            format!("vehicles[{gi}].controller.{}", e.field),
                            e.to_string(),
                        )
                    })?;
                    for c in drawn {
                        push(&mut vehicles, VehicleKind::Cav, Driver::Cav(c));
                    }
                }
            }
        }

        let n = vehicles.len();
        let where_of = |i: usize| match vehicles[i].group {
            Some(g) => format!("vehicles[{g}]"),
            None => "leader".to_string(),
        };
        let (v_star_mps, spacings_m) = match s.road {
            Road::Open => {
                let mut h = vec![f64::NAN; n];
                for i in 1..n {
                    h[i] = spacing_at(&vehicles[i].driver, &ov, v_ref).map_err(|m| {
                        loaded.error(
                            where_of(i),
                            format!("vehicle {i} has no equilibrium at v* = {v_ref} m/s: {m}"),
                        )
                    })?;
                }
                (v_ref, h)
            }
            Road::Ring { length_m } => {
                if !(length_m.is_finite() && length_m > 0.0) {
                    return Err(loaded.error(
                        "road.length_m",
                        format!("must be a positive length, got {length_m}"),
                    ));
                }
                let bodies: f64 = vehicles.iter().map(|v| v.length_m).sum();
                if bodies >= length_m {
                    return Err(loaded.error(
                        "road.length_m",
                        format!("a ring of {length_m} m is too short for {n} vehicles {bodies} m long in all"),
                    ));
                }
                let states: Vec<SteadyStates> = vehicles
                    .iter()
                    .map(|v| match v.driver {
                        Driver::Hdv(m) => m.steady_states(&ov),
                        Driver::Cav(c) => c.steady_states(&ov),
                        Driver::Leader => unreachable!("a ring has no leader"),
                    })
                    .collect();
                let eq = ring_equilibrium(&states, length_m).map_err(|e| {
                    loaded.error("road.length_m", format!("no equilibrium on this ring: {e}"))
                })?;
                (eq.speed_mps, eq.spacings_m)
            }
        };

        // Positions: vehicle 0 at 0, each follower one equilibrium spacing behind.
        let mut x0_m = vec![0.0; n];
        for i in 1..n {
            x0_m[i] = x0_m[i - 1] - spacings_m[i];
        }
        let Initial::Equilibrium { position_noise_m } = s.initial;
        if let Some(sd) = position_noise_m {
            let normal = Normal::new(0.0, sd).map_err(|_| {
                loaded.error(
                    "initial.position_noise_m",
                    format!("must be a standard deviation ≥ 0, got {sd}"),
                )
            })?;
            // Drawn after the population, vehicle by vehicle (followers only on an open road).
            for x in x0_m.iter_mut().skip(usize::from(open)) {
                *x += normal.sample(&mut rng);
            }
        }
        // Nobody may start overlapping the vehicle ahead, nor beyond what a double holds
        // (huge spacings add up to an infinite position, and the overlap test passes on ∞).
        for i in 0..n {
            if !x0_m[i].is_finite() {
                return Err(loaded.error(
                    where_of(i),
                    format!(
                        "vehicle {i} would start at x = {} m: the spacings ahead of it are too large",
                        x0_m[i]
                    ),
                ));
            }
            let (ahead, wrap) = match (i, ring_length_m) {
                (0, None) => continue,
                (0, Some(l)) => (n - 1, l),
                _ => (i - 1, 0.0),
            };
            let gap = x0_m[ahead] + wrap - x0_m[i] - vehicles[ahead].length_m;
            if gap.is_nan() || gap <= 0.0 {
                return Err(loaded.error(
                    where_of(i),
                    format!(
                        "vehicle {i} starts overlapping vehicle {ahead} (gap {gap:.3} m): \
                         its equilibrium spacing must exceed the length of the vehicle ahead"
                    ),
                ));
            }
        }
        Ok(Population {
            vehicles,
            ov,
            v_star_mps,
            ring_length_m,
            spacings_m,
            x0_m,
        })
    }

    /// Number of vehicles, the open-road leader included.
    /// The reference speed of decision A1 (the v* every driver's equilibrium and a CAV's
    /// sampled settings are built at): the scenario's `equilibrium_speed_mps`; on a ring of
    /// `vehicles` without one, V(L/N), the speed of identical unshifted drivers spread evenly.
    /// `None` on an open road without one (the leader's speed is required there).
    pub fn reference_speed_mps(
        equilibrium_speed_mps: Option<f64>,
        ring_length_m: Option<f64>,
        vehicles: usize,
        ov: &OptimalVelocity,
    ) -> Option<f64> {
        match (equilibrium_speed_mps, ring_length_m) {
            (Some(v), _) => Some(v),
            (None, Some(length_m)) => Some(ov.v(length_m / vehicles as f64).max(0.0)),
            (None, None) => None,
        }
    }

    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// True when there are no vehicles (never, for a built population).
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Whether vehicle 0 is an open-road leader.
    pub fn is_open_road(&self) -> bool {
        self.ring_length_m.is_none()
    }
}

fn spacing_at(driver: &Driver, ov: &OptimalVelocity, v: f64) -> Result<f64, String> {
    match driver {
        Driver::Hdv(m) => m.equilibrium_spacing_m(ov, v).map_err(|e| e.to_string()),
        Driver::Cav(c) => c.equilibrium_spacing_m(ov, v).map_err(|e| e.to_string()),
        Driver::Leader => Ok(f64::NAN),
    }
}
