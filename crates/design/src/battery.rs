//! The battery: the disturbances every candidate must survive, each a variant of the
//! scenario built with the scenario's own leader perturbations and lane events.
//!
//! The file format (`--battery FILE`, JSON):
//!
//! ```json
//! {"format": 1,
//!  "disturbances": [
//!    {"name": "brake", "duration_s": 120, "checks": "the gap a CAV keeps when its leader brakes hard",
//!     "event": {"type": "brake", "decel_mps2": 3, "start_s": 10, "duration_s": 3, "recover_mps2": 1}}]}
//! ```
//!
//! `event` is one of
//! - `sine`: `amplitude_mps`, `omega_rad_s` (null: the chain's ω̄ from the frequency domain),
//!   `start_s`, `end_s` — the leader's speed `v* + A sin(ω (t − start))`;
//! - `brake`: `decel_mps2`, `start_s`, `duration_s`, `recover_mps2` — the leader brakes for
//!   `duration_s`, then recovers to v*;
//! - `stop`: `decel_mps2`, `start_s`, `hold_s`, `recover_mps2` — the leader brakes to
//!   standstill, stands for `hold_s` and starts again to v* (two brake perturbations: the
//!   first ends at v = 0 and recovers at v*/hold, the second starts there with that rate as
//!   its deceleration for `hold_s`, so the two cancel while the leader stands);
//! - `step`: `delta_mps`, `start_s` — the leader's speed jumps to `v* + delta` and stays;
//! - `cut_in`: `t_s`, `time_gap_s`, `speed_delta_mps` — at `t_s` a vehicle enters ahead of
//!   every CAV at a gap of `time_gap_s` times its speed `v* + speed_delta_mps`, driven by the
//!   scenario's first HDV model (the leader keeps v*);
//! - `perturbation`: `perturbation` — any list of the scenario's leader perturbations.
//!
//! Each disturbance replaces the leader's perturbations (and adds its cut-ins to the
//! scenario's events); `duration_s` replaces the scenario's duration.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use stopgo_scenario::format::PerturbationSpec;

use crate::error::DesignError;

/// The battery file: its format number and disturbances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Battery {
    pub format: u32,
    pub disturbances: Vec<Disturbance>,
}

/// One disturbance: its name (a CSV column value), how long it runs, what it checks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub name: String,
    pub duration_s: f64,
    #[serde(default)]
    pub checks: String,
    pub event: DisturbanceEvent,
}

/// What happens (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceEvent {
    Sine {
        amplitude_mps: f64,
        #[serde(default)]
        omega_rad_s: Option<f64>,
        #[serde(default)]
        start_s: f64,
        #[serde(default)]
        end_s: Option<f64>,
    },
    Brake {
        decel_mps2: f64,
        start_s: f64,
        duration_s: f64,
        recover_mps2: f64,
    },
    Stop {
        decel_mps2: f64,
        start_s: f64,
        hold_s: f64,
        recover_mps2: f64,
    },
    Step {
        delta_mps: f64,
        start_s: f64,
    },
    CutIn {
        t_s: f64,
        time_gap_s: f64,
        speed_delta_mps: f64,
    },
    Perturbation {
        perturbation: Vec<PerturbationSpec>,
    },
}

impl Battery {
    /// The default battery (docs/design.md): five disturbances of the paper's platoons.
    pub fn default_battery() -> Battery {
        let d = |name: &str, duration_s: f64, checks: &str, event: DisturbanceEvent| Disturbance {
            name: name.into(),
            duration_s,
            checks: checks.into(),
            event,
        };
        Battery {
            format: 1,
            disturbances: vec![
                d(
                    "sine",
                    300.0,
                    "the paper's oscillating leader at the chain's critical frequency, 100 times \
                     the paper's amplitude: is the small-signal damping still there when the \
                     model is far from linear",
                    DisturbanceEvent::Sine {
                        amplitude_mps: 1.0,
                        omega_rad_s: None,
                        start_s: 0.0,
                        end_s: None,
                    },
                ),
                d(
                    "brake",
                    120.0,
                    "an ordinary hard brake of the leader (−3 m/s² for 3 s, back at 1 m/s²): \
                     does each CAV keep a gap while the traffic ahead slows",
                    DisturbanceEvent::Brake {
                        decel_mps2: 3.0,
                        start_s: 10.0,
                        duration_s: 3.0,
                        recover_mps2: 1.0,
                    },
                ),
                d(
                    "stop",
                    150.0,
                    "an emergency stop to standstill (−5 m/s²), 20 s standing, restart at \
                     1 m/s²: can the platoon stop behind a stopped leader and start again",
                    DisturbanceEvent::Stop {
                        decel_mps2: 5.0,
                        start_s: 10.0,
                        hold_s: 20.0,
                        recover_mps2: 1.0,
                    },
                ),
                d(
                    "step",
                    200.0,
                    "the leader's speed drops by 5 m/s and stays: does the platoon settle at \
                     the new equilibrium (a CAV tuned to the old v* drifts)",
                    DisturbanceEvent::Step {
                        delta_mps: -5.0,
                        start_s: 10.0,
                    },
                ),
                d(
                    "cut_in",
                    120.0,
                    "a vehicle cuts in 0.5 s ahead of each CAV, 3 m/s slower: does the CAV \
                     open the gap without a collision or a hard brake",
                    DisturbanceEvent::CutIn {
                        t_s: 10.0,
                        time_gap_s: 0.5,
                        speed_delta_mps: -3.0,
                    },
                ),
            ],
        }
    }

    /// Reads a battery file's text; `file` names it in errors.
    pub fn from_text(text: &str, file: &str) -> Result<Battery, DesignError> {
        let bad = |message: String| DesignError::Battery {
            file: file.to_string(),
            message,
        };
        let mut de = serde_json::Deserializer::from_str(text);
        let battery: Battery = serde_path_to_error_free(&mut de).map_err(bad)?;
        battery.check().map_err(bad)?;
        Ok(battery)
    }

    /// Checks what serde cannot: the format, names, durations, numbers.
    pub fn check(&self) -> Result<(), String> {
        if self.format != 1 {
            return Err(format!(
                "format {} is not known: write \"format\": 1",
                self.format
            ));
        }
        if self.disturbances.is_empty() {
            return Err("`disturbances` is empty: a battery needs at least one".into());
        }
        for (i, d) in self.disturbances.iter().enumerate() {
            let at = format!("disturbances[{i}] ({})", d.name);
            if d.name.is_empty()
                || !d
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(format!(
                    "{at}: a name is letters, digits, `_` and `-` (it is a CSV value)"
                ));
            }
            if self.disturbances[..i].iter().any(|o| o.name == d.name) {
                return Err(format!("{at}: the name is used twice"));
            }
            if !(d.duration_s.is_finite() && d.duration_s > 0.0) {
                return Err(format!(
                    "{at}: duration_s must be positive, got {}",
                    d.duration_s
                ));
            }
            let positive = |what: &str, x: f64| {
                if x.is_finite() && x > 0.0 {
                    Ok(())
                } else {
                    Err(format!("{at}: {what} must be positive, got {x}"))
                }
            };
            let finite = |what: &str, x: f64| {
                if x.is_finite() && x >= 0.0 {
                    Ok(())
                } else {
                    Err(format!("{at}: {what} must be a number ≥ 0, got {x}"))
                }
            };
            match &d.event {
                DisturbanceEvent::Sine {
                    amplitude_mps,
                    omega_rad_s,
                    start_s,
                    ..
                } => {
                    positive("amplitude_mps", *amplitude_mps)?;
                    if let Some(w) = omega_rad_s {
                        positive("omega_rad_s", *w)?;
                    }
                    finite("start_s", *start_s)?;
                }
                DisturbanceEvent::Brake {
                    decel_mps2,
                    start_s,
                    duration_s,
                    recover_mps2,
                } => {
                    positive("decel_mps2", *decel_mps2)?;
                    finite("start_s", *start_s)?;
                    positive("duration_s", *duration_s)?;
                    positive("recover_mps2", *recover_mps2)?;
                }
                DisturbanceEvent::Stop {
                    decel_mps2,
                    start_s,
                    hold_s,
                    recover_mps2,
                } => {
                    positive("decel_mps2", *decel_mps2)?;
                    finite("start_s", *start_s)?;
                    positive("hold_s", *hold_s)?;
                    positive("recover_mps2", *recover_mps2)?;
                }
                DisturbanceEvent::Step { delta_mps, start_s } => {
                    if !delta_mps.is_finite() || *delta_mps == 0.0 {
                        return Err(format!("{at}: delta_mps must be a non-zero number"));
                    }
                    finite("start_s", *start_s)?;
                }
                DisturbanceEvent::CutIn {
                    t_s,
                    time_gap_s,
                    speed_delta_mps,
                } => {
                    finite("t_s", *t_s)?;
                    positive("time_gap_s", *time_gap_s)?;
                    if !speed_delta_mps.is_finite() {
                        return Err(format!("{at}: speed_delta_mps must be a number"));
                    }
                }
                DisturbanceEvent::Perturbation { perturbation } => {
                    if perturbation.is_empty() {
                        return Err(format!("{at}: `perturbation` is empty"));
                    }
                }
            }
        }
        Ok(())
    }

    /// Pretty JSON with a final newline (`stopgo design --print-battery`).
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }
}

/// Deserialises with the JSON path of the first error in the message.
fn serde_path_to_error_free(
    de: &mut serde_json::Deserializer<serde_json::de::StrRead<'_>>,
) -> Result<Battery, String> {
    let value: Value = Value::deserialize(&mut *de).map_err(|e| e.to_string())?;
    de.end().map_err(|e| e.to_string())?;
    serde_json::from_value::<Battery>(value).map_err(|e| e.to_string())
}

/// What the disturbance does to a scenario, given its v* and the chain's ω̄.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceEdit {
    /// The leader's perturbations (they replace the scenario's).
    pub perturbation: Vec<Value>,
    /// Cut-ins: (time, gap in seconds at the entering speed, entering speed offset).
    pub cut_in: Option<(f64, f64, f64)>,
    /// The size of the disturbance, m/s: what the late amplification is measured against.
    pub size_mps: f64,
}

impl Disturbance {
    /// The leader perturbations and cut-ins of this disturbance for a scenario with
    /// equilibrium speed `v_star_mps` and a chain whose critical frequency is `omega_bar`.
    pub fn edit(&self, v_star_mps: f64, omega_bar_rad_s: f64) -> DisturbanceEdit {
        let none = |perturbation: Vec<Value>, size_mps: f64| DisturbanceEdit {
            perturbation,
            cut_in: None,
            size_mps,
        };
        match &self.event {
            DisturbanceEvent::Sine {
                amplitude_mps,
                omega_rad_s,
                start_s,
                end_s,
            } => none(
                vec![json!({"type": "sine", "amplitude_mps": amplitude_mps,
                    "omega_rad_s": omega_rad_s.unwrap_or(omega_bar_rad_s),
                    "start_s": start_s, "end_s": end_s})],
                *amplitude_mps,
            ),
            DisturbanceEvent::Brake {
                decel_mps2,
                start_s,
                duration_s,
                recover_mps2,
            } => none(
                vec![
                    json!({"type": "brake", "decel_mps2": decel_mps2, "start_s": start_s,
                    "duration_s": duration_s, "recover_mps2": recover_mps2}),
                ],
                decel_mps2 * duration_s,
            ),
            DisturbanceEvent::Stop {
                decel_mps2,
                start_s,
                hold_s,
                recover_mps2,
            } => {
                let to_rest_s = v_star_mps / decel_mps2;
                let hold_rate = v_star_mps / hold_s;
                none(
                    vec![
                        json!({"type": "brake", "decel_mps2": decel_mps2, "start_s": start_s,
                            "duration_s": to_rest_s, "recover_mps2": hold_rate}),
                        json!({"type": "brake", "decel_mps2": hold_rate,
                            "start_s": start_s + to_rest_s, "duration_s": hold_s,
                            "recover_mps2": recover_mps2}),
                    ],
                    v_star_mps,
                )
            }
            DisturbanceEvent::Step { delta_mps, start_s } => none(
                vec![json!({"type": "step", "delta_mps": delta_mps, "start_s": start_s})],
                delta_mps.abs(),
            ),
            DisturbanceEvent::CutIn {
                t_s,
                time_gap_s,
                speed_delta_mps,
            } => DisturbanceEdit {
                perturbation: Vec::new(),
                cut_in: Some((*t_s, *time_gap_s, *speed_delta_mps)),
                size_mps: speed_delta_mps.abs(),
            },
            DisturbanceEvent::Perturbation { perturbation } => {
                let size = perturbation
                    .iter()
                    .map(|p| match p {
                        PerturbationSpec::Sine { amplitude_mps, .. } => amplitude_mps.abs(),
                        PerturbationSpec::Brake {
                            decel_mps2,
                            duration_s,
                            ..
                        } => (decel_mps2 * duration_s).abs(),
                        PerturbationSpec::Step { delta_mps, .. } => delta_mps.abs(),
                        PerturbationSpec::Trace { .. } => 0.0,
                    })
                    .fold(0.0, f64::max);
                none(
                    perturbation
                        .iter()
                        .map(|p| serde_json::to_value(p).unwrap_or(Value::Null))
                        .collect(),
                    size,
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_battery_round_trips_through_its_file_format() {
        let b = Battery::default_battery();
        assert!(b.check().is_ok());
        let text = b.to_json_pretty();
        assert_eq!(Battery::from_text(&text, "b.json").unwrap(), b);
        assert_eq!(b.disturbances.len(), 5);
    }

    #[test]
    fn bad_batteries_are_refused_with_the_reason() {
        for (text, says) in [
            (r#"{"format": 2, "disturbances": []}"#, "format 2"),
            (r#"{"format": 1, "disturbances": []}"#, "empty"),
            (
                r#"{"format": 1, "disturbances": [{"name": "a b", "duration_s": 1,
                   "event": {"type": "step", "delta_mps": 1, "start_s": 0}}]}"#,
                "CSV value",
            ),
            (
                r#"{"format": 1, "disturbances": [{"name": "a", "duration_s": 0,
                   "event": {"type": "step", "delta_mps": 1, "start_s": 0}}]}"#,
                "duration_s must be positive",
            ),
            (
                r#"{"format": 1, "disturbances": [{"name": "a", "duration_s": 1,
                   "event": {"type": "brake", "decel_mps2": -3, "start_s": 0,
                   "duration_s": 3, "recover_mps2": 1}}]}"#,
                "decel_mps2 must be positive",
            ),
            (
                r#"{"format": 1, "disturbances": [{"name": "a", "duration_s": 1, "x": 1,
                   "event": {"type": "step", "delta_mps": 1, "start_s": 0}}]}"#,
                "unknown field",
            ),
        ] {
            let e = Battery::from_text(text, "b.json").unwrap_err().to_string();
            assert!(e.contains(says), "{text}: {e}");
        }
    }

    /// The two brakes of a stop: the leader's speed v* + Σ Δv is 0 through the hold and back
    /// at v* after the restart, with the deceleration and the restart rate asked for.
    #[test]
    fn a_stop_holds_the_leader_at_standstill_then_restarts_it() {
        let b = Battery::default_battery();
        let stop = b.disturbances.iter().find(|d| d.name == "stop").unwrap();
        let v_star = 20.0;
        let edit = stop.edit(v_star, 0.2);
        let perturbations: Vec<PerturbationSpec> = edit
            .perturbation
            .iter()
            .map(|v| serde_json::from_value(v.clone()).unwrap())
            .collect();
        let leader = stopgo_sim::Leader {
            v_star_mps: v_star,
            length_m: 5.0,
            perturbations: perturbations
                .iter()
                .map(|p| match *p {
                    PerturbationSpec::Brake {
                        decel_mps2,
                        start_s,
                        duration_s,
                        recover_mps2,
                    } => stopgo_sim::leader::Perturbation::Brake {
                        decel_mps2,
                        start_s,
                        duration_s,
                        recover_mps2,
                    },
                    _ => unreachable!(),
                })
                .collect(),
            trace: None,
        };
        // −5 m/s² from t = 10 s: standstill at 14 s, held 20 s, back at v* 20 s later.
        for (t, v, a) in [
            (12.0, 10.0, -5.0),
            (15.0, 0.0, 0.0),
            (33.9, 0.0, 0.0),
            (44.0, 10.0, 1.0),
            (60.0, 20.0, 0.0),
        ] {
            let s = leader.state(t);
            assert!((s.v_mps - v).abs() < 1e-9, "t = {t}: v = {}", s.v_mps);
            assert!((s.a_mps2 - a).abs() < 1e-9, "t = {t}: a = {}", s.a_mps2);
        }
        assert_eq!(edit.size_mps, v_star);
    }
}
