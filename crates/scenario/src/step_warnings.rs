//! Steps too coarse for what the scenario asks: not errors (the run is well defined), but what
//! the step loses is worth a warning before a user trusts the numbers.
//!
//! Thresholds (docs/decisions.md): a step longer than the shortest positive input delay (the
//! delay is then rounded or interpolated within one step); fewer than
//! [`MIN_STEPS_PER_EVENT`] steps per disturbance, brake pulse or forcing period (its shape is
//! lost); a disturbance or brake shorter than one step (it may fall inside a step); fewer than
//! [`MIN_STEPS`] steps in the whole run.

use crate::format::PerturbationSpec;
use crate::prepare::Prepared;

/// Steps per disturbance, brake pulse or forcing period below which its shape is lost (a sine
/// sampled 10 times a period is within 5 % of its amplitude at worst).
pub const MIN_STEPS_PER_EVENT: f64 = 10.0;
/// Steps per run below which the run says little.
pub const MIN_STEPS: u64 = 10;

/// What a step of `dt_s` loses in this scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepWarning {
    #[error(
        "dt = {dt_s} s is longer than the shortest reaction/communication delay, {delay_s} s \
         (vehicle {vehicle}): the delay is rounded or interpolated within one step"
    )]
    LongerThanDelay {
        dt_s: f64,
        delay_s: f64,
        vehicle: usize,
    },
    #[error(
        "dt = {dt_s} s is longer than {what} ({duration_s} s): it may fall inside one step and \
         be missed or cut short"
    )]
    LongerThanEvent {
        what: String,
        dt_s: f64,
        duration_s: f64,
    },
    #[error(
        "dt = {dt_s} s gives {steps_per:.1} steps per {what} ({duration_s} s), fewer than \
         {MIN_STEPS_PER_EVENT}: its shape is lost"
    )]
    CoarseEvent {
        what: String,
        dt_s: f64,
        duration_s: f64,
        steps_per: f64,
    },
    #[error("dt = {dt_s} s is longer than {what} ({scale_s} s): {consequence}")]
    LongerThanTimeScale {
        what: String,
        dt_s: f64,
        scale_s: f64,
        consequence: &'static str,
    },
    #[error(
        "dt = {dt_s} s over {duration_s} s is {steps} steps, fewer than {MIN_STEPS}: the run \
         says little"
    )]
    FewSteps {
        dt_s: f64,
        duration_s: f64,
        steps: u64,
    },
}

/// A time scale of the scenario that the step must resolve.
struct Event {
    what: String,
    duration_s: f64,
}

fn events(p: &Prepared) -> Vec<Event> {
    let s = &p.loaded.scenario;
    let mut events = Vec::new();
    for (i, d) in s.disturbances.iter().enumerate() {
        events.push(Event {
            what: format!("disturbances[{i}].duration_s"),
            duration_s: d.duration_s,
        });
    }
    let perturbations = s.leader.as_ref().map(|l| l.perturbation.as_slice());
    for (i, pert) in perturbations.unwrap_or_default().iter().enumerate() {
        match pert {
            PerturbationSpec::Sine { omega_rad_s, .. } => events.push(Event {
                what: format!("the forcing period 2π/ω of leader.perturbation[{i}]"),
                duration_s: std::f64::consts::TAU / omega_rad_s,
            }),
            PerturbationSpec::Brake { duration_s, .. } => events.push(Event {
                what: format!("leader.perturbation[{i}].duration_s"),
                duration_s: *duration_s,
            }),
            PerturbationSpec::Step { .. } | PerturbationSpec::Trace { .. } => {}
        }
    }
    events
}

/// Every warning for the step of `prepared` (its `dt_s` after overrides).
pub fn step_warnings(prepared: &Prepared) -> Vec<StepWarning> {
    let dt_s = prepared.settings.dt_s;
    let mut warnings = Vec::new();
    let shortest = prepared
        .population
        .vehicles
        .iter()
        .enumerate()
        .flat_map(|(i, v)| {
            let d = v.driver.input_delays();
            [(d.own_s, i), (d.predecessor_s, i)]
        })
        .filter(|(d, _)| *d > 0.0)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((delay_s, vehicle)) = shortest {
        if dt_s > delay_s {
            warnings.push(StepWarning::LongerThanDelay {
                dt_s,
                delay_s,
                vehicle,
            });
        }
    }
    for e in events(prepared) {
        if !(e.duration_s.is_finite() && e.duration_s > 0.0) {
            continue;
        }
        let steps_per = e.duration_s / dt_s;
        if dt_s > e.duration_s {
            warnings.push(StepWarning::LongerThanEvent {
                what: e.what,
                dt_s,
                duration_s: e.duration_s,
            });
        } else if steps_per < MIN_STEPS_PER_EVENT {
            warnings.push(StepWarning::CoarseEvent {
                what: e.what,
                dt_s,
                duration_s: e.duration_s,
                steps_per,
            });
        }
    }
    for (g, group) in prepared.loaded.scenario.vehicles.iter().enumerate() {
        if let Some(lag_s) = group.actuator_lag_s.filter(|&l| l > 0.0 && dt_s > l) {
            warnings.push(StepWarning::LongerThanTimeScale {
                what: format!("the actuator lag vehicles[{g}].actuator_lag_s"),
                dt_s,
                scale_s: lag_s,
                consequence: "the lag's response is not resolved (Euler is unstable from \
                              dt = 2 τ_a, RK4 from 2.79 τ_a)",
            });
        }
        if let Some(link) = group.v2v.filter(|l| dt_s > 1.0 / l.rate_hz) {
            warnings.push(StepWarning::LongerThanTimeScale {
                what: format!("the V2V message period vehicles[{g}].v2v.rate_hz"),
                dt_s,
                scale_s: 1.0 / link.rate_hz,
                consequence: "messages are sent at step boundaries, one per step at most: \
                              the link runs at 1/dt",
            });
        }
        if let Some(p) = group.perception.filter(|p| dt_s > 1.0 / p.rate_hz) {
            warnings.push(StepWarning::LongerThanTimeScale {
                what: format!("the sensors' update period vehicles[{g}].perception.rate_hz"),
                dt_s,
                scale_s: 1.0 / p.rate_hz,
                consequence: "measurements are taken at step boundaries, one per step at \
                              most: the sensors run at 1/dt",
            });
        }
        if let Some(noise) = group.noise {
            if dt_s > noise.correlation_s {
                warnings.push(StepWarning::LongerThanTimeScale {
                    what: format!("the noise's correlation time vehicles[{g}].model.noise"),
                    dt_s,
                    scale_s: noise.correlation_s,
                    consequence: "the noise, held for a step, is nearly white at this step \
                                  and its effect depends on dt",
                });
            }
        }
    }
    let steps = prepared.settings.steps;
    if steps < MIN_STEPS {
        warnings.push(StepWarning::FewSteps {
            dt_s,
            duration_s: prepared.loaded.scenario.time.duration_s,
            steps,
        });
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::LoadedScenario;
    use crate::prepare::Overrides;
    use std::path::Path;

    /// Two FVDM drivers with delay `tau_s`, a sine of ω = 0.3 rad/s (period 20.94 s) and a
    /// disturbance of 1 s.
    fn prepared(tau_s: f64, dt_s: f64, duration_s: f64) -> Prepared {
        let text = format!(
            r#"{{"format": 1, "name": "two", "equilibrium_speed_mps": 20.0,
              "leader": {{"perturbation": [{{"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.3}}]}},
              "disturbances": [{{"vehicle": 1, "accel_mps2": -1.0, "start_s": 5.0, "duration_s": 1.0}}],
              "vehicles": [{{"type": "hdv", "count": 2, "model": {{"type": "fvdm",
                  "alpha_per_s": 0.04, "beta_per_s": 0.185, "tau_s": {tau_s}}}}}],
              "time": {{"dt_s": {dt_s}, "duration_s": {duration_s}}}}}"#
        );
        let loaded = LoadedScenario::from_text(&text, "two.json", Path::new(".")).unwrap();
        Prepared::new(loaded, &Overrides::default()).unwrap()
    }

    #[test]
    fn a_step_longer_than_the_lag_or_the_noise_correlation_is_named() {
        let text = r#"{"format": 1, "name": "lagged", "road": {"type": "ring", "length_m": 230},
          "vehicles": [{"type": "hdv", "count": 22, "actuator_lag_s": 0.2, "model": {"type": "idm",
              "noise": {"ou": {"sd_mps2": 0.1, "correlation_s": 0.25}}}}],
          "time": {"dt_s": 0.3, "duration_s": 100}}"#;
        let loaded = LoadedScenario::from_text(text, "l.json", Path::new(".")).unwrap();
        let w = step_warnings(&Prepared::new(loaded, &Overrides::default()).unwrap());
        let text: Vec<String> = w.iter().map(ToString::to_string).collect();
        assert!(
            text.iter()
                .any(|t| t.contains("vehicles[0].actuator_lag_s")),
            "{text:?}"
        );
        assert!(
            text.iter().any(|t| t.contains("vehicles[0].model.noise")),
            "{text:?}"
        );
        let fine = r#"{"format": 1, "name": "lagged", "road": {"type": "ring", "length_m": 230},
          "vehicles": [{"type": "hdv", "count": 22, "actuator_lag_s": 0.2, "model": {"type": "idm",
              "noise": {"ou": {"sd_mps2": 0.1, "correlation_s": 0.25}}}}],
          "time": {"dt_s": 0.1, "duration_s": 100}}"#;
        let loaded = LoadedScenario::from_text(fine, "l.json", Path::new(".")).unwrap();
        assert_eq!(
            step_warnings(&Prepared::new(loaded, &Overrides::default()).unwrap()),
            vec![]
        );
    }

    #[test]
    fn a_v2v_rate_above_the_step_rate_is_named() {
        let text = |dt: f64| {
            format!(
                r#"{{"format": 1, "name": "v2v", "equilibrium_speed_mps": 20,
                  "leader": {{"perturbation": []}},
                  "vehicles": [{{"type": "cav", "count": 3, "v2v": {{"rate_hz": 10}},
                    "controller": {{"type": "cacc", "kv": 0.6, "kp": 0.2, "ka": 0.8}}}}],
                  "time": {{"dt_s": {dt}, "duration_s": 100}}}}"#
            )
        };
        let warnings = |dt: f64| {
            let loaded = LoadedScenario::from_text(&text(dt), "v.json", Path::new(".")).unwrap();
            step_warnings(&Prepared::new(loaded, &Overrides::default()).unwrap())
        };
        let coarse: Vec<String> = warnings(0.2).iter().map(ToString::to_string).collect();
        assert!(
            coarse.iter().any(|t| t.contains("vehicles[0].v2v.rate_hz")),
            "{coarse:?}"
        );
        assert_eq!(warnings(0.1), vec![]);
    }

    #[test]
    fn a_sensor_rate_above_the_step_rate_is_named() {
        let text = |dt: f64| {
            format!(
                r#"{{"format": 1, "name": "radar", "equilibrium_speed_mps": 20,
                  "leader": {{"perturbation": []}},
                  "vehicles": [{{"type": "cav", "count": 3, "perception": {{"rate_hz": 20}},
                    "controller": {{"type": "acc", "kv": 0.6, "kp": 0.2}}}}],
                  "time": {{"dt_s": {dt}, "duration_s": 100}}}}"#
            )
        };
        let warnings = |dt: f64| {
            let loaded = LoadedScenario::from_text(&text(dt), "r.json", Path::new(".")).unwrap();
            step_warnings(&Prepared::new(loaded, &Overrides::default()).unwrap())
        };
        let coarse: Vec<String> = warnings(0.1).iter().map(ToString::to_string).collect();
        assert!(
            coarse
                .iter()
                .any(|t| t.contains("vehicles[0].perception.rate_hz")),
            "{coarse:?}"
        );
        assert_eq!(warnings(0.05), vec![]);
    }

    #[test]
    fn a_fine_step_gives_no_warning() {
        assert_eq!(step_warnings(&prepared(0.5, 0.05, 100.0)), vec![]);
    }

    #[test]
    fn a_step_longer_than_the_delay_is_named_with_the_delay() {
        let w = step_warnings(&prepared(0.5, 0.6, 100.0));
        assert!(w.contains(&StepWarning::LongerThanDelay {
            dt_s: 0.6,
            delay_s: 0.5,
            vehicle: 1
        }));
        // 1 s / 0.6 s = 1.7 steps per disturbance: coarse, not missed.
        assert!(w
            .iter()
            .any(|w| matches!(w, StepWarning::CoarseEvent { steps_per, .. } if (steps_per - 1.0 / 0.6).abs() < 1e-12)));
    }

    #[test]
    fn a_huge_step_misses_the_disturbance_and_the_forcing_and_takes_few_steps() {
        let w = step_warnings(&prepared(0.5, 100.0, 300.0));
        let text: Vec<String> = w.iter().map(ToString::to_string).collect();
        assert!(
            text.iter()
                .any(|t| t.contains("disturbances[0]") && t.contains("inside one step")),
            "{text:?}"
        );
        assert!(
            text.iter().any(|t| t.contains("forcing period")),
            "{text:?}"
        );
        assert!(w.contains(&StepWarning::FewSteps {
            dt_s: 100.0,
            duration_s: 300.0,
            steps: 3
        }));
    }

    #[test]
    fn ten_steps_per_period_is_enough() {
        // Period 2π/0.3 = 20.94 s: dt = 2.0 s gives 10.47 steps; dt = 2.2 s gives 9.5.
        let coarse = |dt: f64| {
            step_warnings(&prepared(5.0, dt, 1000.0)).iter().any(
                |w| matches!(w, StepWarning::CoarseEvent { what, .. } if what.contains("forcing")),
            )
        };
        assert!(!coarse(2.0));
        assert!(coarse(2.2));
    }
}
