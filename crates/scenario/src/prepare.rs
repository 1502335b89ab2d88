//! From a loaded scenario to a ready [`Simulation`]: command-line overrides, the checks of
//! docs/format.md §3 that concern time, the leader and disturbances, the trace file, and a memory
//! estimate — everything refused here is bad input, before anything runs.

use std::path::Path;

use stopgo_sim::lane_event::check_events;
use stopgo_sim::{
    LaneEvent, LaneEventError, Leader, Override, Perturbation, Population, RunError, RunSettings,
    Simulation, SummaryObserver, SummarySetup, Trace, Vehicle,
};

use stopgo_metrics::{check_spacing_bounds, MetricsError};

use crate::format::{EventSpec, LoadedScenario, PerturbationSpec, Road, ScenarioError};
use crate::memory::{human_bytes, memory_fits, run_bytes};
use crate::population::build_population;

/// Command-line overrides of the scenario (docs/format.md §4 `stopgo run` flags).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    pub seed: Option<u64>,
    pub dt_s: Option<f64>,
    pub duration_s: Option<f64>,
    pub record_every: Option<u64>,
}

/// A scenario ready to run.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub loaded: LoadedScenario,
    pub population: Population,
    pub leader: Option<Leader>,
    pub overrides: Vec<Override>,
    /// Cut-ins and cut-outs (docs/format.md §7 `events`), checked against the lane.
    pub events: Vec<LaneEvent>,
    pub settings: RunSettings,
}

impl Prepared {
    /// Applies the overrides and checks the scenario.
    pub fn new(mut loaded: LoadedScenario, o: &Overrides) -> Result<Self, ScenarioError> {
        {
            let s = &mut loaded.scenario;
            if let Some(seed) = o.seed {
                s.seed = seed;
            }
            if let Some(dt) = o.dt_s {
                s.time.dt_s = dt;
            }
            if let Some(d) = o.duration_s {
                s.time.duration_s = d;
            }
            if let Some(k) = o.record_every {
                s.time.record_every = k;
            }
        }
        let s = &loaded.scenario;
        if s.format != 1 {
            return Err(loaded.error(
                "format",
                format!("this stopgo reads format 1, the file says {}", s.format),
            ));
        }
        if s.name.trim().is_empty() {
            return Err(loaded.error("name", "must not be empty"));
        }
        let dt = s.time.dt_s;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(loaded.error(
                "time.dt_s",
                format!("the step must be a positive number of seconds, got {dt}"),
            ));
        }
        let duration = s.time.duration_s;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(loaded.error(
                "time.duration_s",
                format!("must be a positive number of seconds, got {duration}"),
            ));
        }
        if s.time.record_every == 0 {
            return Err(loaded.error("time.record_every", "must be at least 1"));
        }
        // Whole steps only: the run ends at the last grid point not after the duration.
        let ratio = duration / dt;
        let steps = (ratio + 1e-9 * ratio.max(1.0)).floor();
        if steps < 1.0 {
            return Err(loaded.error(
                "time.duration_s",
                format!("{duration} s is shorter than one step of {dt} s"),
            ));
        }
        if steps > 1e13 {
            return Err(loaded.error(
                "time.duration_s",
                format!("{steps:.3e} steps is more than any run can take"),
            ));
        }
        let steps = steps as u64;
        check_update_rates(&loaded, dt)?;
        let s = &loaded.scenario;
        let safety = &s.safety;
        if !(safety.ttc_threshold_s.is_finite() && safety.ttc_threshold_s > 0.0) {
            return Err(loaded.error(
                "safety.ttc_threshold_s",
                format!("must be a positive time, got {}", safety.ttc_threshold_s),
            ));
        }
        match check_spacing_bounds(safety.spacing_min_m, safety.spacing_max_m) {
            Ok(()) => {}
            Err(MetricsError::SpacingBounds { min_m, max_m }) => {
                return Err(loaded.error(
                    "safety.spacing_min_m",
                    format!("{min_m} m is above spacing_max_m = {max_m} m"),
                ))
            }
            Err(MetricsError::NotFinite { name, value }) => {
                return Err(loaded.error(
                    format!("safety.{name}"),
                    format!("must be a finite spacing, got {value}"),
                ))
            }
            Err(e) => return Err(loaded.error("safety", e.to_string())),
        }
        if !(s.analysis.eta.is_finite() && s.analysis.eta > 0.0) {
            return Err(loaded.error(
                "analysis.eta",
                format!("must be positive, got {}", s.analysis.eta),
            ));
        }
        if matches!(s.road, Road::Ring { .. }) && s.leader.is_some() {
            return Err(loaded.error("leader", "a ring has no leader: every vehicle follows another (disturb one with \"disturbances\")"));
        }

        let population = build_population(&loaded)?;
        let leader = if population.is_open_road() {
            Some(leader_of(&loaded, &population, steps)?)
        } else {
            None
        };

        let n = population.len();
        let mut overrides = Vec::new();
        for (k, d) in s.disturbances.iter().enumerate() {
            let here = |f: &str| format!("disturbances[{k}].{f}");
            if d.vehicle >= n {
                return Err(loaded.error(
                    here("vehicle"),
                    format!(
                        "there is no vehicle {} (vehicles are 0..{})",
                        d.vehicle,
                        n - 1
                    ),
                ));
            }
            if population.is_open_road() && d.vehicle == 0 {
                return Err(loaded.error(
                    here("vehicle"),
                    "vehicle 0 is the open-road leader: change its speed with leader.perturbation",
                ));
            }
            if !d.accel_mps2.is_finite() {
                return Err(loaded.error(here("accel_mps2"), "must be a finite acceleration"));
            }
            if !(d.start_s.is_finite() && d.start_s >= 0.0) {
                return Err(loaded.error(
                    here("start_s"),
                    format!("must be a time ≥ 0, got {}", d.start_s),
                ));
            }
            if !(d.duration_s.is_finite() && d.duration_s >= 0.0) {
                return Err(loaded.error(
                    here("duration_s"),
                    format!("must be a duration ≥ 0, got {}", d.duration_s),
                ));
            }
            overrides.push(Override {
                vehicle: d.vehicle,
                accel_mps2: d.accel_mps2,
                start_s: d.start_s,
                end_s: d.start_s + d.duration_s,
                duration_s: d.duration_s,
            });
        }

        let events = lane_events(&loaded, &population, steps as f64 * dt)?;

        // Memory: the history ring is the only allocation that grows with the delays.
        let max_delay_s = population.max_delay_s();
        let followers = n - usize::from(population.is_open_road());
        // Per state component, then scaled: `history_bytes` itself overflows for a huge
        // τ/dt times many vehicles.
        let history =
            stopgo_dde::history_bytes(1, max_delay_s, dt).saturating_mul(2 * followers as u128);
        let need = run_bytes(n, history);
        if let Err(avail) = memory_fits(need) {
            return Err(loaded.error(
                "time.dt_s",
                format!(
                    "this run needs about {} of memory ({} vehicles, history of {:.3} s at dt {:?} s), \
                     more than the {avail} available",
                    human_bytes(need),
                    n,
                    max_delay_s,
                    dt,
                ),
            ));
        }

        let settings = RunSettings {
            method: s.time.method.into(),
            dt_s: dt,
            steps,
            record_every: s.time.record_every,
            on_collision: s.on_collision,
            scenario_name: s.name.clone(),
            seed: s.seed,
        };
        Ok(Prepared {
            loaded,
            population,
            leader,
            overrides,
            events,
            settings,
        })
    }

    /// The simulation, ready to run.
    pub fn simulation(&self) -> Result<Simulation, RunError> {
        let mut sim = Simulation::new(
            &self.population,
            self.leader.clone(),
            self.overrides.clone(),
            self.settings.clone(),
        )?;
        if !self.events.is_empty() {
            sim.set_lane_events(
                &self.population,
                self.overrides.clone(),
                self.events.clone(),
            );
        }
        Ok(sim)
    }

    /// Planned end time, s.
    pub fn t_end_s(&self) -> f64 {
        self.settings.steps as f64 * self.settings.dt_s
    }

    /// What the run's summary needs to know of the scenario.
    pub fn summary_setup(&self) -> SummarySetup<'_> {
        let safety = &self.loaded.scenario.safety;
        SummarySetup {
            population: &self.population,
            leader: self.leader.as_ref(),
            overrides: &self.overrides,
            settings: &self.settings,
            ttc_threshold_s: safety.ttc_threshold_s,
            spacing_min_m: safety.spacing_min_m,
            spacing_max_m: safety.spacing_max_m,
            events: &self.events,
        }
    }

    /// The run's summary observer (docs/format.md §4's JSON).
    pub fn summary_observer(&self) -> Result<SummaryObserver, stopgo_metrics::MetricsError> {
        SummaryObserver::new(&self.summary_setup())
    }
}

/// The most sensor updates or V2V messages in one step. Several in a step are already
/// pointless (the law reads the last at the step's boundary); far more is a slip such as
/// `1e308`, whose updates one step could never finish.
pub const MAX_UPDATES_PER_STEP: f64 = 1000.0;

/// Every group's sensor and V2V rates against the step: at most [`MAX_UPDATES_PER_STEP`].
fn check_update_rates(loaded: &LoadedScenario, dt_s: f64) -> Result<(), ScenarioError> {
    for (g, group) in loaded.scenario.vehicles.iter().enumerate() {
        let rates = [
            ("perception", group.perception.as_ref().map(|p| p.rate_hz)),
            ("v2v", group.v2v.as_ref().map(|l| l.rate_hz)),
        ];
        for (field, rate_hz) in rates {
            let Some(rate_hz) = rate_hz.filter(|r| r * dt_s > MAX_UPDATES_PER_STEP) else {
                continue;
            };
            return Err(loaded.error(
                format!("vehicles[{g}].{field}.rate_hz"),
                format!(
                    "{rate_hz:e} Hz is more than {MAX_UPDATES_PER_STEP} updates in a step of \
                     {dt_s} s; at most {:.0} Hz",
                    MAX_UPDATES_PER_STEP / dt_s
                ),
            ));
        }
    }
    Ok(())
}

fn leader_of(
    loaded: &LoadedScenario,
    pop: &Population,
    steps: u64,
) -> Result<Leader, ScenarioError> {
    let spec = loaded.scenario.leader.clone().unwrap_or_default();
    if !(spec.length_m.is_finite() && spec.length_m > 0.0) {
        return Err(loaded.error(
            "leader.length_m",
            format!("must be a positive length, got {}", spec.length_m),
        ));
    }
    let mut perturbations = Vec::new();
    let mut trace = None;
    for (k, p) in spec.perturbation.iter().enumerate() {
        let here = |f: &str| format!("leader.perturbation[{k}].{f}");
        let check = |f: &str, v: f64, ok: bool, what: &str| -> Result<(), ScenarioError> {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(loaded.error(here(f), format!("{what}, got {v}")))
            }
        };
        match p {
            PerturbationSpec::Sine {
                amplitude_mps,
                omega_rad_s,
                start_s,
                end_s,
            } => {
                check(
                    "amplitude_mps",
                    *amplitude_mps,
                    true,
                    "must be a finite speed",
                )?;
                check(
                    "omega_rad_s",
                    *omega_rad_s,
                    *omega_rad_s > 0.0,
                    "must be a positive frequency",
                )?;
                check("start_s", *start_s, *start_s >= 0.0, "must be a time ≥ 0")?;
                if let Some(e) = end_s {
                    check("end_s", *e, *e > *start_s, "must be after start_s")?;
                }
                perturbations.push(Perturbation::Sine {
                    amplitude_mps: *amplitude_mps,
                    omega_rad_s: *omega_rad_s,
                    start_s: *start_s,
                    end_s: *end_s,
                });
            }
            PerturbationSpec::Brake {
                decel_mps2,
                start_s,
                duration_s,
                recover_mps2,
            } => {
                check(
                    "decel_mps2",
                    *decel_mps2,
                    *decel_mps2 > 0.0,
                    "must be a positive deceleration",
                )?;
                check("start_s", *start_s, *start_s >= 0.0, "must be a time ≥ 0")?;
                check(
                    "duration_s",
                    *duration_s,
                    *duration_s >= 0.0,
                    "must be a duration ≥ 0",
                )?;
                check(
                    "recover_mps2",
                    *recover_mps2,
                    *recover_mps2 > 0.0,
                    "must be a positive acceleration",
                )?;
                perturbations.push(Perturbation::Brake {
                    decel_mps2: *decel_mps2,
                    start_s: *start_s,
                    duration_s: *duration_s,
                    recover_mps2: *recover_mps2,
                });
            }
            PerturbationSpec::Step { delta_mps, start_s } => {
                check(
                    "delta_mps",
                    *delta_mps,
                    true,
                    "must be a finite speed change",
                )?;
                check("start_s", *start_s, *start_s >= 0.0, "must be a time ≥ 0")?;
                perturbations.push(Perturbation::Step {
                    delta_mps: *delta_mps,
                    start_s: *start_s,
                });
            }
            PerturbationSpec::Trace { csv } => {
                if trace.is_some() {
                    return Err(loaded.error(here("csv"), "only one trace can drive the leader"));
                }
                let path = loaded.base_dir.join(csv);
                trace =
                    Some(read_trace(&path).map_err(|m| {
                        loaded.error(here("csv"), format!("{}: {m}", path.display()))
                    })?);
            }
        }
    }
    let leader = Leader {
        v_star_mps: pop.v_star_mps,
        length_m: spec.length_m,
        perturbations,
        trace,
    };
    // The leader must not drive backwards: check its speed on the grid.
    let dt = loaded.scenario.time.dt_s;
    let stride = (steps / 200_000).max(1);
    let mut k = 0;
    while k <= steps {
        let t = k as f64 * dt;
        let state = leader.state(t);
        if !(state.x_m.is_finite() && state.v_mps.is_finite() && state.a_mps2.is_finite()) {
            return Err(loaded.error(
                "leader.perturbation",
                format!(
                    "the leader's motion is not a finite number at t = {t} s (an extreme value?)"
                ),
            ));
        }
        let v = state.v_mps;
        if v < -1e-12 {
            return Err(loaded.error(
                "leader.perturbation",
                format!("the leader's speed would be {v:.3} m/s at t = {t} s: a leader does not reverse (make the perturbation smaller)"),
            ));
        }
        k += stride;
    }
    Ok(leader)
}

/// A leader trace: CSV with a header naming columns `t` and `v` (any order, others ignored).
fn read_trace(path: &Path) -> Result<Trace, String> {
    // A FIFO would block and a device never end: a trace is a file, read whole.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        return Err("cannot read the trace: not a regular file".into());
    }
    let text = crate::format::read_text_file(path, crate::format::MAX_SCENARIO_BYTES)
        .map_err(|e| format!("the trace: {e}"))?;
    // A byte-order mark and quoted cells, as spreadsheets export them.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or("the trace is empty")?;
    let cols: Vec<&str> = header.split(',').map(unquote).collect();
    let ti = cols
        .iter()
        .position(|c| *c == "t")
        .ok_or("the trace needs a column `t` (s)")?;
    let vi = cols
        .iter()
        .position(|c| *c == "v")
        .ok_or("the trace needs a column `v` (m/s)")?;
    let (mut ts, mut vs) = (Vec::new(), Vec::new());
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(unquote).collect();
        let cell = |i: usize| -> Result<f64, String> {
            cells
                .get(i)
                .ok_or_else(|| format!("line {}: missing column", line + 1))?
                .parse::<f64>()
                .map_err(|_| format!("line {}: `{}` is not a number", line + 1, cells[i]))
        };
        ts.push(cell(ti)?);
        vs.push(cell(vi)?);
    }
    Trace::new(ts, vs).map_err(|e| e.to_string())
}

/// A cell without padding and one pair of surrounding double quotes.
fn unquote(cell: &str) -> &str {
    let c = cell.trim();
    c.strip_prefix('"')
        .and_then(|c| c.strip_suffix('"'))
        .map_or(c, str::trim)
}

/// The scenario's `events`, checked (times within the run and in order, gaps and speeds, every
/// vehicle named there at its time, never the leader) and with each entering vehicle built as
/// a group of one would be.
fn lane_events(
    loaded: &LoadedScenario,
    population: &Population,
    t_end_s: f64,
) -> Result<Vec<LaneEvent>, ScenarioError> {
    let s = &loaded.scenario;
    let mut events = Vec::with_capacity(s.events.len());
    for (k, e) in s.events.iter().enumerate() {
        let here = |f: &str| format!("events[{k}].{f}");
        let t_s = e.t_s();
        if !(t_s.is_finite() && t_s > 0.0 && t_s <= t_end_s) {
            return Err(loaded.error(
                here("t_s"),
                format!("must be a time in (0, {t_end_s}] s (the run), got {t_s}"),
            ));
        }
        events.push(match e {
            EventSpec::CutIn {
                ahead_of,
                gap_m,
                speed_mps,
                vehicle,
                ..
            } => {
                if !(gap_m.is_finite() && *gap_m > 0.0) {
                    return Err(loaded.error(
                        here("gap_m"),
                        format!("must be a gap > 0 m (the vehicles would overlap), got {gap_m}"),
                    ));
                }
                if !(speed_mps.is_finite() && *speed_mps >= 0.0) {
                    return Err(loaded.error(
                        here("speed_mps"),
                        format!("must be a speed ≥ 0, got {speed_mps}"),
                    ));
                }
                let mut one = loaded.clone();
                one.scenario.vehicles = vec![vehicle.group()];
                one.scenario.events.clear();
                let built = build_population(&one).map_err(|mut e| {
                    e.path = e
                        .path
                        .replacen("vehicles[0]", &format!("events[{k}].vehicle"), 1);
                    e
                })?;
                let Some(&v) = built.vehicles.last() else {
                    return Err(loaded.error(here("vehicle"), "no vehicle"));
                };
                LaneEvent::CutIn {
                    t_s,
                    ahead_of: *ahead_of,
                    gap_m: *gap_m,
                    speed_mps: *speed_mps,
                    vehicle: Box::new(Vehicle { group: None, ..v }),
                }
            }
            EventSpec::CutOut { vehicle, .. } => LaneEvent::CutOut {
                t_s,
                vehicle: *vehicle,
            },
        });
    }
    check_events(&events, population.len(), population.is_open_road()).map_err(|e| {
        let path = match e {
            LaneEventError::Absent { event, .. } | LaneEventError::Leader { event, .. } => {
                match s.events.get(event) {
                    Some(EventSpec::CutIn { .. }) => format!("events[{event}].ahead_of"),
                    _ => format!("events[{event}].vehicle"),
                }
            }
            LaneEventError::Order { event } => format!("events[{event}].t_s"),
            LaneEventError::Ring => "events".to_string(),
        };
        let message = e.to_string();
        let message = message
            .split_once(": ")
            .map_or(message.as_str(), |(_, m)| m);
        loaded.error(path, message)
    })?;
    Ok(events)
}
