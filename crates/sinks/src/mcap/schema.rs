//! Topic names, schema names and the protobuf schemas of the log (docs/format.md §5, §7).
//!
//! Every channel is `protobuf`: its schema is a serialized `FileDescriptorSet` holding the
//! message and everything it uses, which is what Foxglove and the official readers
//! (`mcap-protobuf-support`) decode with. `/scene`, `/tf` and `/events` carry Foxglove's own
//! messages, with the descriptors the `foxglove` crate ships. `/platoon/state` and `/metrics`
//! carry stopgo's messages, described here ([`stopgo_descriptors`]); a value that may be
//! undefined (the open-road leader's spacing and gap, a TTC when not closing, a minimum before
//! any sample) is a proto3 `optional` field, absent when undefined.

use foxglove::messages::{FrameTransform, Log, SceneUpdate};
use foxglove::Encode;
use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::{
    DescriptorProto, EnumDescriptorProto, EnumValueDescriptorProto, FieldDescriptorProto,
    FileDescriptorProto, FileDescriptorSet, OneofDescriptorProto,
};

/// One message per recorded step: every vehicle's state.
pub const STATE_TOPIC: &str = "/platoon/state";
/// The 3D scene: one cube per vehicle and the road.
pub const SCENE_TOPIC: &str = "/scene";
/// Collisions, TTC below threshold, spacing-bound violations, start and end of the run.
pub const EVENTS_TOPIC: &str = "/events";
/// Running safety and wave metrics.
pub const METRICS_TOPIC: &str = "/metrics";
/// Where the frame `platoon` is in `world`, so the 3D panel can follow the platoon.
pub const TF_TOPIC: &str = "/tf";

pub const STATE_SCHEMA: &str = "stopgo.PlatoonState";
pub const SCENE_SCHEMA: &str = "foxglove.SceneUpdate";
pub const LOG_SCHEMA: &str = "foxglove.Log";
pub const METRICS_SCHEMA: &str = "stopgo.Metrics";
pub const TF_SCHEMA: &str = "foxglove.FrameTransform";

/// The fixed frame of the scene.
pub const WORLD_FRAME: &str = "world";
/// A frame at the middle of the platoon (open road) or the centre of the ring.
pub const PLATOON_FRAME: &str = "platoon";

/// MCAP schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "protobuf";
/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "protobuf";

/// Name of the metadata record that describes the scenario (`json`, `name`, `seed`,
/// `stopgo_version`).
pub const SCENARIO_METADATA: &str = "scenario";
/// Name of the metadata record written when the run ends (`reason`, `interrupted`, `steps`, …).
pub const RUN_END_METADATA: &str = "run_end";
/// Name of the attachment holding the scenario file.
pub const SCENARIO_ATTACHMENT: &str = "scenario.json";

/// One channel of the log: what an MCAP writer (or a live server) announces before the
/// messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema_encoding: &'static str,
    /// A serialized `google.protobuf.FileDescriptorSet`.
    pub schema_data: Vec<u8>,
    pub message_encoding: &'static str,
}

/// Every channel, in channel-slot order (the order the writer numbers them).
pub fn channels() -> Vec<ChannelSpec> {
    let (state, metrics) = stopgo_descriptors();
    let foxglove =
        |schema: Option<foxglove::Schema>| schema.map(|s| s.data.into_owned()).unwrap_or_default();
    let spec = |topic, schema_name, schema_data| ChannelSpec {
        topic,
        schema_name,
        schema_encoding: SCHEMA_ENCODING,
        schema_data,
        message_encoding: MESSAGE_ENCODING,
    };
    vec![
        spec(STATE_TOPIC, STATE_SCHEMA, state),
        spec(
            SCENE_TOPIC,
            SCENE_SCHEMA,
            foxglove(SceneUpdate::get_schema()),
        ),
        spec(TF_TOPIC, TF_SCHEMA, foxglove(FrameTransform::get_schema())),
        spec(EVENTS_TOPIC, LOG_SCHEMA, foxglove(Log::get_schema())),
        spec(METRICS_TOPIC, METRICS_SCHEMA, metrics),
    ]
}

/// `foxglove.Log` levels.
pub mod level {
    pub const INFO: u32 = 2;
    pub const WARNING: u32 = 3;
    pub const ERROR: u32 = 4;
}

/// Field numbers of `stopgo.PlatoonState`.
pub(crate) mod state_field {
    pub(crate) const T: u32 = 1;
    pub(crate) const VEHICLES: u32 = 2;
}

/// Field numbers of `stopgo.VehicleState`.
pub(crate) mod vehicle_field {
    pub(crate) const ID: u32 = 1;
    pub(crate) const KIND: u32 = 2;
    pub(crate) const X: u32 = 3;
    pub(crate) const V: u32 = 4;
    pub(crate) const A: u32 = 5;
    pub(crate) const SPACING: u32 = 6;
    pub(crate) const GAP: u32 = 7;
    pub(crate) const TTC: u32 = 8;
    pub(crate) const PREDECESSOR: u32 = 9;
}

/// Field numbers of `stopgo.Metrics`.
pub(crate) mod metrics_field {
    pub(crate) const T: u32 = 1;
    pub(crate) const TTC_THRESHOLD_S: u32 = 2;
    pub(crate) const TET_S: u32 = 3;
    pub(crate) const TIT_S2: u32 = 4;
    pub(crate) const MIN_TTC_S: u32 = 5;
    pub(crate) const MIN_GAP_M: u32 = 6;
    pub(crate) const COLLIDED: u32 = 7;
    pub(crate) const MAX_SPEED_AMPLITUDE_MPS: u32 = 8;
    pub(crate) const WORST_AMPLIFICATION: u32 = 9;
    pub(crate) const WORST_AMPLIFICATION_VEHICLE: u32 = 10;
}

/// `stopgo.VehicleKind` values.
pub(crate) mod kind_value {
    pub(crate) const LEADER: u64 = 0;
    pub(crate) const HDV: u64 = 1;
    pub(crate) const CAV: u64 = 2;
}

/// A field of a stopgo message; `optional` ones get their synthetic oneof (proto3 presence).
fn field(
    name: &str,
    number: u32,
    kind: Type,
    label: Label,
    optional: Option<i32>,
    type_name: Option<&str>,
) -> FieldDescriptorProto {
    FieldDescriptorProto {
        name: Some(name.into()),
        number: Some(number as i32),
        label: Some(label as i32),
        r#type: Some(kind as i32),
        type_name: type_name.map(Into::into),
        json_name: Some(name.into()),
        oneof_index: optional,
        proto3_optional: optional.map(|_| true),
        ..FieldDescriptorProto::default()
    }
}

/// A message whose fields are `(name, number, type, optional)`, plain or repeated messages.
fn message(
    name: &str,
    fields: &[(&str, u32, Type, bool)],
    extra: Vec<FieldDescriptorProto>,
) -> DescriptorProto {
    let mut oneofs = Vec::new();
    let mut out: Vec<FieldDescriptorProto> = fields
        .iter()
        .map(|&(field_name, number, kind, optional)| {
            let oneof = optional.then(|| {
                oneofs.push(OneofDescriptorProto {
                    name: Some(format!("_{field_name}")),
                    options: None,
                });
                oneofs.len() as i32 - 1
            });
            let type_name = (kind == Type::Enum).then_some(".stopgo.VehicleKind");
            field(field_name, number, kind, Label::Optional, oneof, type_name)
        })
        .collect();
    out.extend(extra);
    out.sort_by_key(|f| f.number);
    DescriptorProto {
        name: Some(name.into()),
        field: out,
        oneof_decl: oneofs,
        ..DescriptorProto::default()
    }
}

/// The serialized `FileDescriptorSet`s of `stopgo.PlatoonState` and `stopgo.Metrics`: one
/// file, `stopgo.proto` (package `stopgo`, proto3), holding both.
///
/// ```text
/// enum VehicleKind { leader = 0; hdv = 1; cav = 2; }  // as in the CSV's `kind`
/// message VehicleState {
///   uint32 id = 1; VehicleKind kind = 2;
///   double x = 3; double v = 4; double a = 5;            // m, m/s, m/s²
///   optional double spacing = 6; optional double gap = 7; // m; absent for an open road's leader
///   optional double ttc = 8;                              // s; absent when not closing
///   optional uint32 predecessor = 9;  // the id followed, in runs with cut-ins or cut-outs
/// }
/// message PlatoonState { double t = 1; repeated VehicleState vehicles = 2; }
/// message Metrics {
///   double t = 1; double ttc_threshold_s = 2; double tet_s = 3; double tit_s2 = 4;
///   optional double min_ttc_s = 5; optional double min_gap_m = 6; bool collided = 7;
///   optional double max_speed_amplitude_mps = 8; optional double worst_amplification = 9;
///   optional uint32 worst_amplification_vehicle = 10;
/// }
/// ```
pub fn stopgo_descriptors() -> (Vec<u8>, Vec<u8>) {
    use metrics_field as m;
    use vehicle_field as v;
    let kind = EnumDescriptorProto {
        name: Some("VehicleKind".into()),
        value: [("leader", 0), ("hdv", 1), ("cav", 2)]
            .into_iter()
            .map(|(name, number)| EnumValueDescriptorProto {
                name: Some(name.into()),
                number: Some(number),
                options: None,
            })
            .collect(),
        ..EnumDescriptorProto::default()
    };
    let vehicle = message(
        "VehicleState",
        &[
            ("id", v::ID, Type::Uint32, false),
            ("kind", v::KIND, Type::Enum, false),
            ("x", v::X, Type::Double, false),
            ("v", v::V, Type::Double, false),
            ("a", v::A, Type::Double, false),
            ("spacing", v::SPACING, Type::Double, true),
            ("gap", v::GAP, Type::Double, true),
            ("ttc", v::TTC, Type::Double, true),
            ("predecessor", v::PREDECESSOR, Type::Uint32, true),
        ],
        Vec::new(),
    );
    let state = message(
        "PlatoonState",
        &[("t", state_field::T, Type::Double, false)],
        vec![field(
            "vehicles",
            state_field::VEHICLES,
            Type::Message,
            Label::Repeated,
            None,
            Some(".stopgo.VehicleState"),
        )],
    );
    let metrics = message(
        "Metrics",
        &[
            ("t", m::T, Type::Double, false),
            ("ttc_threshold_s", m::TTC_THRESHOLD_S, Type::Double, false),
            ("tet_s", m::TET_S, Type::Double, false),
            ("tit_s2", m::TIT_S2, Type::Double, false),
            ("min_ttc_s", m::MIN_TTC_S, Type::Double, true),
            ("min_gap_m", m::MIN_GAP_M, Type::Double, true),
            ("collided", m::COLLIDED, Type::Bool, false),
            (
                "max_speed_amplitude_mps",
                m::MAX_SPEED_AMPLITUDE_MPS,
                Type::Double,
                true,
            ),
            (
                "worst_amplification",
                m::WORST_AMPLIFICATION,
                Type::Double,
                true,
            ),
            (
                "worst_amplification_vehicle",
                m::WORST_AMPLIFICATION_VEHICLE,
                Type::Uint32,
                true,
            ),
        ],
        Vec::new(),
    );
    let file = FileDescriptorProto {
        name: Some("stopgo.proto".into()),
        package: Some("stopgo".into()),
        message_type: vec![vehicle, state, metrics],
        enum_type: vec![kind],
        syntax: Some("proto3".into()),
        ..FileDescriptorProto::default()
    };
    let set = FileDescriptorSet { file: vec![file] }.encode_to_vec();
    (set.clone(), set)
}

/// Decodes `bytes` as the message `name` with the schema of its channel, in JSON with the
/// proto field names and without defaults left out; panics on bytes the schema does not
/// accept or on fields it does not know.
#[cfg(test)]
pub(crate) fn test_decode(name: &str, bytes: &[u8]) -> serde_json::Value {
    let spec = channels()
        .into_iter()
        .find(|c| c.schema_name == name)
        .expect("a channel of that schema");
    let pool = prost_reflect::DescriptorPool::decode(spec.schema_data.as_slice())
        .expect("a FileDescriptorSet");
    let desc = pool
        .get_message_by_name(name)
        .expect("the message in its schema");
    let msg = prost_reflect::DynamicMessage::decode(desc, bytes).expect("bytes the schema accepts");
    assert_eq!(
        msg.unknown_fields().count(),
        0,
        "fields the schema does not know"
    );
    let options = prost_reflect::SerializeOptions::new()
        .use_proto_field_name(true)
        .skip_default_fields(false)
        .use_enum_numbers(true);
    msg.serialize_with_options(serde_json::value::Serializer, &options)
        .expect("JSON of a message")
}
