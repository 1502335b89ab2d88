//! The vehicles of a scenario: sampled parameters, the equilibrium they share, and where each
//! starts (docs/format.md §3 order: group by group, vehicle by vehicle; the same file and seed give
//! the same vehicles everywhere).

use rand_distr::{Distribution, Normal};
use stopgo_model::{
    population_rng, ring_equilibrium, ChaCha8Rng, Location, SampleContext, SteadyStates,
};

use stopgo_sim::{Driver, Population, Vehicle, VehicleKind};

use crate::format::{GroupModel, Initial, LoadedScenario, Road, ScenarioError, TOO_MANY_VEHICLES};
use crate::memory::{human_bytes, memory_fits, run_bytes, BYTES_PER_VEHICLE};

/// Samples the vehicles with the scenario's seed and places them.
pub fn build_population(loaded: &LoadedScenario) -> Result<Population, ScenarioError> {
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
        .vehicle_count()
        .ok_or_else(|| loaded.error("vehicles", TOO_MANY_VEHICLES))?;
    // Every vehicle costs memory from here on: refuse a count that cannot fit before
    // allocating anything per vehicle (a typo such as 10^12 must not abort the program).
    let need = run_bytes(total.saturating_add(1), 0);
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
        Population::reference_speed_mps(s.equilibrium_speed_mps, ring_length_m, total, &ov)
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
            actuator_lag_s: 0.0,
            noise: None,
            v2v: None,
            perception: None,
        });
    }
    let last_len = s.vehicles.last().map_or(5.0, |g| g.length_m);
    for (gi, g) in s.vehicles.iter().enumerate() {
        let Some(model) = &g.law else {
            return Err(loaded.error(
                format!("vehicles[{gi}]"),
                "the group's model was never read (a scenario is loaded before it is built)",
            ));
        };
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
                actuator_lag_s: g.actuator_lag_s.unwrap_or(0.0),
                noise: g.noise,
                v2v: g.v2v.map(Into::into),
                perception: g.perception.map(Into::into),
            })
        };
        match model {
            GroupModel::Hdv(spec) => {
                let drawn = spec.sample(g.count, &mut rng, &ctx).map_err(|e| {
                    // Without a `spacing_m` in the file, h* = V⁻¹(v*): what is out of range
                    // is then the speed, and the path must name a field the file has.
                    if e.field == "spacing_m" && e.location == Location::Default {
                        let why = e.to_string();
                        let why = why.strip_prefix("spacing_m: ").unwrap_or(&why);
                        loaded.error(
                            "equilibrium_speed_mps",
                            format!("vehicles[{gi}] gives no spacing_m, so h* = V⁻¹(v*): {why}"),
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
                h[i] = vehicles[i]
                    .driver
                    .equilibrium_spacing_m(&ov, v_ref)
                    .map_err(|m| {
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
                .map(|v| v.driver.steady_states(&ov))
                .collect();
            let eq = ring_equilibrium(&states, length_m).map_err(|e| {
                loaded.error("road.length_m", format!("no equilibrium on this ring: {e}"))
            })?;
            (eq.speed_mps, eq.spacings_m)
        }
    };

    // Positions: vehicle 0 at 0, each follower one equilibrium spacing behind.
    let mut x0_m = Population::nominal_positions_m(&spacings_m);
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
    let population = Population {
        vehicles,
        ov,
        v_star_mps,
        ring_length_m,
        spacings_m,
        x0_m,
    };
    // Nobody may start overlapping the vehicle ahead, nor beyond what a double holds
    // (huge spacings add up to an infinite position, and the overlap test passes on ∞).
    let where_of = |i: usize| match population.vehicles[i].group {
        Some(g) => format!("vehicles[{g}]"),
        None => "leader".to_string(),
    };
    for (i, x0_m) in population.x0_m.iter().enumerate() {
        if !x0_m.is_finite() {
            return Err(loaded.error(
                where_of(i),
                format!(
                    "vehicle {i} would start at x = {x0_m} m: the spacings ahead of it are too large"
                ),
            ));
        }
        if let Some(o) = population.overlap_at(i) {
            return Err(loaded.error(
                where_of(i),
                format!(
                    "vehicle {i} starts overlapping vehicle {} (gap {:.3} m): \
                         its equilibrium spacing must exceed the length of the vehicle ahead",
                    o.ahead, o.gap_m
                ),
            ));
        }
    }
    Ok(population)
}
