//! The vehicles: a group of `vehicles` and a cut-in's entering vehicle (`events[k].vehicle`)
//! share one form ([`vehicle_form!`]: everything but a group's `count` and its imperfections),
//! and each holds the law its vehicles follow ([`GroupModel`]), read once from the file's
//! `model` or `controller` when the scenario is loaded.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use stopgo_model::{CavControllerSpec, HdvModelSpec};

// The imperfections' types, as the simulation core defines them.
use stopgo_sim::OuNoise;

use crate::imperfections::{Perception, V2vLink};

use super::defaults::five;

/// Human-driven or automated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GroupKind {
    Hdv,
    Cav,
}

/// The law a group's vehicles follow: an HDV's driver model or a CAV's controller, read once
/// from the file's `model` or `controller` when the scenario is loaded.
#[derive(Debug, Clone, PartialEq)]
pub enum GroupModel {
    Hdv(HdvModelSpec),
    Cav(CavControllerSpec),
}

impl GroupModel {
    /// Whether its vehicles read what only a V2V link delivers: whether the group may have one.
    pub fn receives_v2v(&self) -> bool {
        match self {
            GroupModel::Hdv(m) => m.receives_v2v(),
            GroupModel::Cav(c) => c.receives_v2v(),
        }
    }
}

/// Declares a struct of the vehicle form: `type`, then the fields in the first braces, the
/// fields every vehicle has (length, `model` or `controller`, bounds, delays), then those in
/// the second braces, and the law read from `model` or `controller` with its drivers' noise.
macro_rules! vehicle_form {
    (
        $(#[$meta:meta])*
        pub struct $name:ident { $($head:tt)* } { $($tail:tt)* }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            #[serde(rename = "type")]
            pub kind: GroupKind,
            $($head)*
            #[serde(default = "five")]
            pub length_m: f64,
            /// HDV groups: the driver model, optionally with its acceleration noise (`noise`).
            #[serde(default, rename = "model", skip_serializing_if = "Option::is_none")]
            #[schemars(with = "Option<HdvModelWithNoise>")]
            pub(crate) model_json: Option<Value>,
            /// CAV groups: the controller.
            #[serde(default, rename = "controller", skip_serializing_if = "Option::is_none")]
            #[schemars(with = "Option<CavControllerSpec>")]
            pub(crate) controller_json: Option<Value>,
            /// `[a_min, a_max]` of eq. 2, m/s²; null: unbounded.
            #[serde(default)]
            pub accel_bounds_mps2: Option<[f64; 2]>,
            /// CAV groups: age of the predecessor data, s (may also be given in the controller).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub comm_delay_s: Option<f64>,
            /// First-order lag between the law's command and the vehicle's acceleration,
            /// `τ_a ȧ = u − a`, s (≥ 0; default 0, none). Any group: a CAV's actuator, or a human's
            /// car. The frequency domain includes it (docs/model.md §5b).
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub actuator_lag_s: Option<f64>,
            $($tail)*
            /// The law, read from `model` or `controller` when the scenario is loaded (which
            /// then drops the JSON it was read from).
            #[serde(skip)]
            pub law: Option<GroupModel>,
            /// HDVs: the drivers' acceleration noise (`model.noise`), read with the law.
            #[serde(skip)]
            pub noise: Option<OuNoise>,
        }

        impl $name {
            /// What its law is read from (the JSON taken out: it is read once) and where it goes.
            pub(crate) fn law_parts(&mut self) -> LawParts<'_> {
                LawParts {
                    kind: self.kind,
                    model_json: self.model_json.take(),
                    controller_json: self.controller_json.take(),
                    comm_delay_s: self.comm_delay_s,
                    actuator_lag_s: self.actuator_lag_s,
                    law: &mut self.law,
                    noise: &mut self.noise,
                }
            }
        }
    };
}

vehicle_form! {
    /// A group of consecutive vehicles sharing a model (parameters may vary per vehicle).
    pub struct VehicleGroup {
        pub count: usize,
    } {
        /// `cacc`/`cacc_multi` groups: the V2V link's message rate, loss and timeout (default:
        /// every message arrives, continuously). The latency is the controller's
        /// `comm_delay_s`. docs/imperfections.md has the models.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub v2v: Option<V2vLink>,
        /// CAV groups: what the CAV measures (gap, relative speed, own speed): an update rate,
        /// white Gaussian noise per measurement and an optional constant-velocity Kalman filter
        /// (default: exact, continuous). docs/imperfections.md has the models.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub perception: Option<Perception>,
    }
}

vehicle_form! {
    /// The vehicle of a cut-in: the fields of a [`VehicleGroup`] but `count`.
    pub struct EventVehicle {} {
        /// `cacc`/`cacc_multi`: the V2V link, as a group's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub v2v: Option<V2vLink>,
        /// CAV: the sensors, as a group's.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub perception: Option<Perception>,
    }
}

impl EventVehicle {
    /// As a group of one vehicle.
    pub fn group(&self) -> VehicleGroup {
        VehicleGroup {
            kind: self.kind,
            count: 1,
            length_m: self.length_m,
            model_json: self.model_json.clone(),
            controller_json: self.controller_json.clone(),
            accel_bounds_mps2: self.accel_bounds_mps2,
            comm_delay_s: self.comm_delay_s,
            actuator_lag_s: self.actuator_lag_s,
            v2v: self.v2v,
            perception: self.perception,
            law: self.law.clone(),
            noise: self.noise,
        }
    }
}

/// The parts of a vehicle form its law is read from, and where the law goes.
pub(crate) struct LawParts<'a> {
    pub kind: GroupKind,
    pub model_json: Option<Value>,
    pub controller_json: Option<Value>,
    pub comm_delay_s: Option<f64>,
    pub actuator_lag_s: Option<f64>,
    pub law: &'a mut Option<GroupModel>,
    pub noise: &'a mut Option<OuNoise>,
}

/// A human driver's acceleration noise (docs/format.md §7), added to the model's acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseSpec {
    /// An Ornstein–Uhlenbeck process: stationary sd `sd_mps2`, autocorrelation
    /// `e^{−|Δt|/correlation_s}`; one seeded stream per driver, held within a step.
    Ou(crate::imperfections::OuNoise),
}

impl NoiseSpec {
    /// The process the simulation runs.
    pub fn ou(&self) -> stopgo_sim::OuNoise {
        match self {
            NoiseSpec::Ou(n) => (*n).into(),
        }
    }
}

/// The schema of an HDV group's `model`: each model's, with the optional `noise` beside its
/// fields (the file's form; it is parsed in two parts, the noise apart from the model). Not
/// `#[serde(flatten)]`: that would drop each model's `additionalProperties: false`.
struct HdvModelWithNoise;

impl JsonSchema for HdvModelWithNoise {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "HdvModelWithNoise".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut schema = HdvModelSpec::json_schema(generator);
        let noise = serde_json::to_value(generator.subschema_for::<Option<NoiseSpec>>())
            .unwrap_or(Value::Bool(true));
        let mut noise = noise;
        if let Some(obj) = noise.as_object_mut() {
            obj.insert(
                "description".into(),
                "Acceleration noise of each driver of the group (default: none).".into(),
            );
        }
        let variants = schema
            .as_object_mut()
            .and_then(|o| o.get_mut("oneOf"))
            .and_then(Value::as_array_mut);
        for variant in variants.into_iter().flatten() {
            if let Some(props) = variant.get_mut("properties").and_then(Value::as_object_mut) {
                props.insert("noise".into(), noise.clone());
            }
        }
        schema
    }
}
