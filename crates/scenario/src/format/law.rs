//! A vehicle form's law, read once from the file's `model` (an HDV's driver model, with its
//! drivers' `noise` beside the model's fields) or `controller` (a CAV's, with the group's
//! `comm_delay_s` written into it), keeping the JSON path of every error: serde's tagged enums
//! lose it, so the tag is read here and the field at fault found.

use serde_json::Value;
use stopgo_model::{CavControllerSpec, HdvModelSpec};

use super::checks::{check_actuator_lag, check_noise};
use super::messages::{field_in_message, kind_of, plain_expectation};
use super::vehicles::{GroupKind, GroupModel, LawParts, NoiseSpec};
use super::ScenarioError;

/// Reads the law of the vehicle form whose `parts` these are into `parts.law` (and an HDV's
/// drivers' noise into `parts.noise`), checked; `here` names the form in messages.
pub(crate) fn read_law(parts: LawParts<'_>, here: &str, file: &str) -> Result<(), ScenarioError> {
    let LawParts {
        kind,
        model_json,
        controller_json,
        comm_delay_s,
        actuator_lag_s,
        law,
        noise,
    } = parts;
    let err = |path: String, message: &str| ScenarioError::at(file, path, message);
    check_actuator_lag(actuator_lag_s, here, file)?;
    let model = match (kind, model_json, controller_json) {
        (GroupKind::Hdv, Some(mut m), None) => {
            if let Some(n) = m.as_object_mut().and_then(|o| o.remove("noise")) {
                *noise = Some(read_noise(&n, &format!("{here}.model.noise"), file)?);
            }
            GroupModel::Hdv(tagged::<HdvModelSpec>(&m, &format!("{here}.model"), file)?)
        }
        (GroupKind::Cav, None, Some(mut c)) => {
            if let Some(d) = comm_delay_s {
                match c.as_object_mut() {
                    Some(obj) if obj.contains_key("comm_delay_s") => {
                        return Err(err(
                            format!("{here}.comm_delay_s"),
                            "given both here and in the controller: keep one",
                        ))
                    }
                    Some(obj) => {
                        obj.insert("comm_delay_s".into(), Value::from(d));
                    }
                    None => {}
                }
            }
            GroupModel::Cav(tagged::<CavControllerSpec>(
                &c,
                &format!("{here}.controller"),
                file,
            )?)
        }
        (GroupKind::Hdv, None, _) => {
            return Err(err(here.into(), "an hdv group needs a \"model\""))
        }
        (GroupKind::Hdv, Some(_), Some(_)) => {
            return Err(err(
                format!("{here}.controller"),
                "an hdv group has a \"model\", not a \"controller\"",
            ))
        }
        (GroupKind::Cav, _, None) => {
            return Err(err(here.into(), "a cav group needs a \"controller\""))
        }
        (GroupKind::Cav, Some(_), Some(_)) => {
            return Err(err(
                format!("{here}.model"),
                "a cav group has a \"controller\", not a \"model\"",
            ))
        }
    };
    if kind == GroupKind::Hdv && comm_delay_s.is_some() {
        return Err(err(
            format!("{here}.comm_delay_s"),
            "only CAVs communicate; a human's delay is the model's tau_s",
        ));
    }
    *law = Some(model);
    Ok(())
}

/// A group's `model.noise`, read and checked.
fn read_noise(v: &Value, here: &str, file: &str) -> Result<stopgo_sim::OuNoise, ScenarioError> {
    let spec: NoiseSpec = serde_path_to_error::deserialize(v).map_err(|e| {
        let inner = e.path().to_string();
        let path = if inner == "." {
            here.to_string()
        } else {
            format!("{here}.{inner}")
        };
        ScenarioError::at(file, path, plain_expectation(&e.into_inner().to_string()))
    })?;
    let n = spec.ou();
    check_noise(&n, here, file)?;
    Ok(n)
}

/// Deserialises an internally tagged value with the path of the error kept: serde's tagged
/// enums buffer their content and lose the path, so the tag is read here and the variant
/// deserialised through a tagged wrapper with path tracking.
fn tagged<T: serde::de::DeserializeOwned>(
    v: &Value,
    here: &str,
    file: &str,
) -> Result<T, ScenarioError> {
    let fail = |path: String, message: String| ScenarioError::at(file, path, message);
    let Some(obj) = v.as_object() else {
        return Err(fail(
            here.to_string(),
            format!("expected an object with a \"type\", got {}", kind_of(v)),
        ));
    };
    if !obj.contains_key("type") {
        return Err(fail(format!("{here}.type"), "missing field `type`".into()));
    }
    // Deserialise the object with the tag removed into the variant through the enum: the
    // enum's error then names the field, and path_to_error gives its path within the object.
    match serde_path_to_error::deserialize::<_, T>(v) {
        Ok(t) => Ok(t),
        Err(e) => {
            let inner = e.path().to_string();
            let message = plain_expectation(&e.into_inner().to_string());
            // Tagged enums report field errors without a path: find the field named in the
            // message to say where it is.
            let field = field_in_message(&message)
                .filter(|f| obj.contains_key(f))
                .or_else(|| culprit_field::<T>(obj, &message));
            let path = match (inner.as_str(), field) {
                (".", Some(f)) => format!("{here}.{f}"),
                (".", None) => here.to_string(),
                (p, _) => format!("{here}.{p}"),
            };
            Err(fail(path, message))
        }
    }
}

/// The field of a tagged object whose value gives `message` (a wrong type such as
/// `"alpha_per_s": "fast"`, whose message names no field): each field is tried alone beside
/// the tag. A field of the right type fails only for the fields left out ("missing field"),
/// so the one that fails with the same message is the culprit. Only run on an error.
fn culprit_field<T: serde::de::DeserializeOwned>(
    obj: &serde_json::Map<String, Value>,
    message: &str,
) -> Option<String> {
    let tag = obj.get("type")?;
    obj.iter()
        .filter(|(k, _)| k.as_str() != "type")
        .find(|(k, v)| {
            let mut alone = serde_json::Map::new();
            alone.insert("type".into(), tag.clone());
            alone.insert((*k).clone(), (*v).clone());
            serde_json::from_value::<T>(Value::Object(alone))
                .err()
                .is_some_and(|e| plain_expectation(&e.to_string()) == message)
        })
        .map(|(k, _)| k.clone())
}
