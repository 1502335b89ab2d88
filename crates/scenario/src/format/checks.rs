//! The checks of a vehicle form that serde cannot make: values in range (the actuator lag,
//! the drivers' noise), and the imperfections only some laws can have (a V2V link, sensors).

use stopgo_sim::OuNoise;

use crate::imperfections::{Perception, PerceptionFilter, V2vLink};

use super::vehicles::{GroupKind, GroupModel, VehicleGroup};
use super::ScenarioError;

/// A vehicle form's `actuator_lag_s`, if given: a time ≥ 0.
pub(crate) fn check_actuator_lag(
    lag: Option<f64>,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    match lag {
        Some(lag) if !(lag.is_finite() && lag >= 0.0) => Err(ScenarioError::at(
            file,
            format!("{here}.actuator_lag_s"),
            format!("must be a time ≥ 0 s, got {lag}"),
        )),
        _ => Ok(()),
    }
}

/// The drivers' noise (`model.noise`, at `here`): σ > 0 and θ > 0, finite.
pub(crate) fn check_noise(n: &OuNoise, here: &str, file: &str) -> Result<(), ScenarioError> {
    for (field, value, unit) in [
        ("sd_mps2", n.sd_mps2, "an acceleration"),
        ("correlation_s", n.correlation_s, "a time"),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(ScenarioError::at(
                file,
                format!("{here}.ou.{field}"),
                format!("must be {unit} > 0, got {value}"),
            ));
        }
    }
    Ok(())
}

/// A group's imperfections, after its law is read: its V2V link and its sensors.
pub(crate) fn check_imperfections(
    g: &VehicleGroup,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    if let (Some(link), Some(model)) = (&g.v2v, &g.law) {
        check_v2v(link, model, &format!("{here}.v2v"), file)?;
    }
    if let Some(p) = &g.perception {
        check_perception(p, g.kind, &format!("{here}.perception"), file)?;
    }
    Ok(())
}

/// A group's `perception`, checked: on a CAV only, rate > 0, sds ≥ 0, a Kalman filter's
/// acceleration sd > 0 with both measured sds > 0 (it weighs one against the other).
fn check_perception(
    p: &Perception,
    kind: GroupKind,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    let fail = |path: String, message: String| ScenarioError::at(file, path, message);
    if kind != GroupKind::Cav {
        return Err(fail(
            here.to_string(),
            "only a cav group has sensors; a human's perception is its model's delay".into(),
        ));
    }
    if !(p.rate_hz.is_finite() && p.rate_hz > 0.0) {
        return Err(fail(
            format!("{here}.rate_hz"),
            format!("must be a rate > 0 Hz, got {}", p.rate_hz),
        ));
    }
    for (field, sd, unit) in [
        ("gap_sd_m", p.gap_sd_m, "m"),
        ("relative_speed_sd_mps", p.relative_speed_sd_mps, "m/s"),
        ("speed_sd_mps", p.speed_sd_mps, "m/s"),
    ] {
        if !(sd.is_finite() && sd >= 0.0) {
            return Err(fail(
                format!("{here}.{field}"),
                format!("must be a standard deviation ≥ 0 {unit}, got {sd}"),
            ));
        }
    }
    if let PerceptionFilter::Kalman { accel_sd_mps2 } = p.filter {
        if !(accel_sd_mps2.is_finite() && accel_sd_mps2 > 0.0) {
            return Err(fail(
                format!("{here}.filter.kalman.accel_sd_mps2"),
                format!("must be a standard deviation > 0 m/s², got {accel_sd_mps2}"),
            ));
        }
        for (field, sd) in [
            ("gap_sd_m", p.gap_sd_m),
            ("relative_speed_sd_mps", p.relative_speed_sd_mps),
        ] {
            if sd == 0.0 {
                return Err(fail(
                    format!("{here}.{field}"),
                    "must be > 0 with a Kalman filter (an exact measurement needs none)".into(),
                ));
            }
        }
    }
    Ok(())
}

/// A group's `v2v`, checked: on a CACC only, rate > 0, timeout ≥ 0, probabilities in [0, 1].
fn check_v2v(
    link: &V2vLink,
    model: &GroupModel,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    let fail = |path: String, message: String| ScenarioError::at(file, path, message);
    if !model.receives_v2v() {
        let names = stopgo_model::CavControllerSpec::names_receiving_v2v().join(" or ");
        return Err(fail(
            here.to_string(),
            format!("only a cav group with a {names} controller has a V2V link"),
        ));
    }
    if !(link.rate_hz.is_finite() && link.rate_hz > 0.0) {
        return Err(fail(
            format!("{here}.rate_hz"),
            format!("must be a rate > 0 Hz, got {}", link.rate_hz),
        ));
    }
    if let Some(t) = link.timeout_s {
        if !(t.is_finite() && t >= 0.0) {
            return Err(fail(
                format!("{here}.timeout_s"),
                format!("must be a time ≥ 0 s, got {t}"),
            ));
        }
    }
    for (field, p) in link.loss.iter().flat_map(|l| l.probabilities()) {
        if !(0.0..=1.0).contains(&p) {
            return Err(fail(
                format!("{here}.loss.{field}"),
                format!("must be a probability in [0, 1], got {p}"),
            ));
        }
    }
    Ok(())
}
