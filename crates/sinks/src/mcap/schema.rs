//! Topic names, schema names and the JSON Schemas of the log (SPEC §5).
//!
//! Foxglove reads a `jsonschema` channel with its own small parser (mcap-support's
//! `parseJsonSchema`), which accepts only: objects with `properties`, properties typed
//! `boolean`/`string`/`number`/`integer`/`object`/`array`, arrays of those, and enums written as
//! `oneOf` of numeric `const`s. It rejects type unions (`["number", "null"]`) and resolves no
//! `$ref`. So every schema here is written inline in that subset, and a value that may be
//! undefined (the open-road leader's spacing, a TTC when not closing) is declared `number` and
//! written as JSON `null`: Foxglove's plots skip nulls, and the description says so.

use serde_json::{json, Value};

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
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

/// Name of the metadata record that describes the scenario (`json`, `name`, `seed`,
/// `stopgo_version`).
pub const SCENARIO_METADATA: &str = "scenario";
/// Name of the metadata record written when the run ends (`reason`, `interrupted`, `steps`, …).
pub const RUN_END_METADATA: &str = "run_end";
/// Name of the attachment holding the scenario file.
pub const SCENARIO_ATTACHMENT: &str = "scenario.json";

/// What a channel is, for any output of the log (the MCAP file, the live view): its topic,
/// its schema (name, encoding, bytes) and the encoding of its messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSpec {
    pub topic: &'static str,
    pub schema_name: &'static str,
    pub schema_encoding: &'static str,
    pub schema_data: Vec<u8>,
    pub message_encoding: &'static str,
}

/// Every channel, in channel-slot order (the slot is the index).
pub fn channels() -> Vec<ChannelSpec> {
    [
        (STATE_TOPIC, STATE_SCHEMA, platoon_state()),
        (SCENE_TOPIC, SCENE_SCHEMA, scene_update()),
        (TF_TOPIC, TF_SCHEMA, frame_transform()),
        (EVENTS_TOPIC, LOG_SCHEMA, log()),
        (METRICS_TOPIC, METRICS_SCHEMA, metrics()),
    ]
    .into_iter()
    .map(|(topic, schema_name, schema)| ChannelSpec {
        topic,
        schema_name,
        schema_encoding: SCHEMA_ENCODING,
        schema_data: schema.to_string().into_bytes(),
        message_encoding: MESSAGE_ENCODING,
    })
    .collect()
}

fn number(description: &str) -> Value {
    json!({"type": "number", "description": description})
}

fn integer(description: &str) -> Value {
    json!({"type": "integer", "description": description})
}

fn string(description: &str) -> Value {
    json!({"type": "string", "description": description})
}

fn boolean(description: &str) -> Value {
    json!({"type": "boolean", "description": description})
}

fn object(title: &str, properties: Value, required: &[&str]) -> Value {
    json!({"title": title, "type": "object", "properties": properties, "required": required})
}

fn array_of(items: Value, description: &str) -> Value {
    json!({"type": "array", "items": items, "description": description})
}

/// `stopgo.PlatoonState`: `{"t", "vehicles": [{"id", "kind", "x", "v", "a", "spacing", "gap",
/// "ttc"}]}`.
pub fn platoon_state() -> Value {
    let vehicle = object(
        "stopgo.VehicleState",
        json!({
            "id": integer("Vehicle index: 0 is the leader (open road) or the first vehicle (ring)"),
            "kind": string("leader, hdv or cav"),
            "x": number("Position of the front along the road, m"),
            "v": number("Speed, m/s"),
            "a": number("Acceleration, m/s^2"),
            "spacing": number(
                "Front-to-front spacing x[i-1] - x[i], m; null for the leader of an open road",
            ),
            "gap": number(
                "Bumper-to-bumper gap: spacing minus the predecessor's length, m; null for the \
                 leader of an open road",
            ),
            "ttc": number(
                "Time to collision gap / (v[i] - v[i-1]) when closing, 0 when touching, s; null \
                 when not closing",
            ),
        }),
        &["id", "kind", "x", "v", "a", "spacing", "gap", "ttc"],
    );
    let mut root = object(
        STATE_SCHEMA,
        json!({
            "t": number("Simulation time, s"),
            "vehicles": array_of(vehicle, "Every vehicle, vehicle 0 first"),
        }),
        &["t", "vehicles"],
    );
    root["description"] = json!(
        "The platoon at one recorded step (stopgo SPEC 5). SI units. Fields typed number may be \
         null where the quantity is undefined."
    );
    root
}

fn time(description: &str) -> Value {
    json!({
        "title": "time",
        "type": "object",
        "description": description,
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "required": ["sec", "nsec"],
    })
}

fn duration(description: &str) -> Value {
    json!({
        "title": "duration",
        "type": "object",
        "description": description,
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "required": ["sec", "nsec"],
    })
}

fn xyz(title: &str) -> Value {
    object(
        title,
        json!({"x": number("x"), "y": number("y"), "z": number("z")}),
        &["x", "y", "z"],
    )
}

fn quaternion() -> Value {
    object(
        "foxglove.Quaternion",
        json!({"x": number("x"), "y": number("y"), "z": number("z"), "w": number("w")}),
        &["x", "y", "z", "w"],
    )
}

fn pose() -> Value {
    object(
        "foxglove.Pose",
        json!({"position": xyz("foxglove.Vector3"), "orientation": quaternion()}),
        &["position", "orientation"],
    )
}

fn color() -> Value {
    object(
        "foxglove.Color",
        json!({
            "r": number("Red, 0 to 1"),
            "g": number("Green, 0 to 1"),
            "b": number("Blue, 0 to 1"),
            "a": number("Alpha, 0 to 1"),
        }),
        &["r", "g", "b", "a"],
    )
}

fn enumeration(title: &str, values: &[(&str, u32)]) -> Value {
    let one_of: Vec<Value> = values
        .iter()
        .map(|(name, value)| json!({"title": name, "const": value}))
        .collect();
    json!({"title": title, "oneOf": one_of})
}

/// `foxglove.SceneUpdate`, inline, with every field Foxglove's published schema requires.
pub fn scene_update() -> Value {
    let point3 = || xyz("foxglove.Point3");
    let arrow = object(
        "foxglove.ArrowPrimitive",
        json!({
            "pose": pose(),
            "shaft_length": number("Length of the shaft"),
            "shaft_diameter": number("Diameter of the shaft"),
            "head_length": number("Length of the head"),
            "head_diameter": number("Diameter of the head"),
            "color": color(),
        }),
        &[
            "pose",
            "shaft_length",
            "shaft_diameter",
            "head_length",
            "head_diameter",
            "color",
        ],
    );
    let cube = object(
        "foxglove.CubePrimitive",
        json!({"pose": pose(), "size": xyz("foxglove.Vector3"), "color": color()}),
        &["pose", "size", "color"],
    );
    let sphere = object(
        "foxglove.SpherePrimitive",
        json!({"pose": pose(), "size": xyz("foxglove.Vector3"), "color": color()}),
        &["pose", "size", "color"],
    );
    let cylinder = object(
        "foxglove.CylinderPrimitive",
        json!({
            "pose": pose(),
            "size": xyz("foxglove.Vector3"),
            "bottom_scale": number("Bottom face diameter over the bounding box's"),
            "top_scale": number("Top face diameter over the bounding box's"),
            "color": color(),
        }),
        &["pose", "size", "bottom_scale", "top_scale", "color"],
    );
    let line = object(
        "foxglove.LinePrimitive",
        json!({
            "type": enumeration(
                "foxglove.LineType",
                &[("LINE_STRIP", 0), ("LINE_LOOP", 1), ("LINE_LIST", 2)],
            ),
            "pose": pose(),
            "thickness": number("Line thickness"),
            "scale_invariant": boolean("Thickness in screen pixels (true) or world units (false)"),
            "points": array_of(point3(), "Points along the line"),
            "color": color(),
            "colors": array_of(color(), "Per-point colours (empty: use color)"),
            "indices": array_of(json!({"type": "integer", "minimum": 0}), "Indices into points"),
        }),
        &[
            "type",
            "pose",
            "thickness",
            "scale_invariant",
            "points",
            "color",
            "colors",
            "indices",
        ],
    );
    let triangles = object(
        "foxglove.TriangleListPrimitive",
        json!({
            "pose": pose(),
            "points": array_of(point3(), "Vertices, taken three by three"),
            "color": color(),
            "colors": array_of(color(), "Per-vertex colours"),
            "indices": array_of(json!({"type": "integer", "minimum": 0}), "Indices into points"),
        }),
        &["pose", "points", "color", "colors", "indices"],
    );
    let text = object(
        "foxglove.TextPrimitive",
        json!({
            "pose": pose(),
            "billboard": boolean("Always face the camera"),
            "font_size": number("Font size"),
            "scale_invariant": boolean("Font size in screen pixels"),
            "color": color(),
            "text": string("Text"),
        }),
        &[
            "pose",
            "billboard",
            "font_size",
            "scale_invariant",
            "color",
            "text",
        ],
    );
    let model = object(
        "foxglove.ModelPrimitive",
        json!({
            "pose": pose(),
            "scale": xyz("foxglove.Vector3"),
            "color": color(),
            "override_color": boolean("Use color instead of the model's materials"),
            "url": string("URL of the model file"),
            "media_type": string("Media type of embedded data"),
            "data": {"type": "string", "contentEncoding": "base64", "description": "Embedded model"},
        }),
        &[
            "pose",
            "scale",
            "color",
            "override_color",
            "url",
            "media_type",
            "data",
        ],
    );
    let key_value = object(
        "foxglove.KeyValuePair",
        json!({"key": string("Key"), "value": string("Value")}),
        &["key", "value"],
    );
    let entity = object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time("Timestamp of the entity"),
            "frame_id": string("Frame of reference"),
            "id": string("Identifier: replaces any prior entity with the same id"),
            "lifetime": duration("Time after which the entity is removed; zero: never"),
            "frame_locked": boolean("Follow frame_id as it moves"),
            "metadata": array_of(key_value, "Additional metadata"),
            "arrows": array_of(arrow, "Arrow primitives"),
            "cubes": array_of(cube, "Cube primitives"),
            "spheres": array_of(sphere, "Sphere primitives"),
            "cylinders": array_of(cylinder, "Cylinder primitives"),
            "lines": array_of(line, "Line primitives"),
            "triangles": array_of(triangles, "Triangle list primitives"),
            "texts": array_of(text, "Text primitives"),
            "models": array_of(model, "Model primitives"),
        }),
        &[
            "timestamp",
            "frame_id",
            "id",
            "lifetime",
            "frame_locked",
            "metadata",
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
        ],
    );
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        json!({
            "timestamp": time("Only matching entities earlier than this are deleted"),
            "type": enumeration("foxglove.SceneEntityDeletionType", &[("MATCHING_ID", 0), ("ALL", 1)]),
            "id": string("Identifier to match when type is MATCHING_ID"),
        }),
        &["timestamp", "type", "id"],
    );
    let mut root = object(
        SCENE_SCHEMA,
        json!({
            "deletions": array_of(deletion, "Scene entities to delete"),
            "entities": array_of(entity, "Scene entities to add or replace"),
        }),
        &["deletions", "entities"],
    );
    root["description"] = json!("An update to the entities displayed in a 3D scene");
    root
}

/// `foxglove.FrameTransform`: the pose of a child frame in its parent.
pub fn frame_transform() -> Value {
    let mut root = object(
        TF_SCHEMA,
        json!({
            "timestamp": time("Timestamp of the transform"),
            "parent_frame_id": string("Name of the parent frame"),
            "child_frame_id": string("Name of the child frame"),
            "translation": xyz("foxglove.Vector3"),
            "rotation": quaternion(),
        }),
        &[
            "timestamp",
            "parent_frame_id",
            "child_frame_id",
            "translation",
            "rotation",
        ],
    );
    root["description"] = json!("A transform between two reference frames in 3D space");
    root
}

/// Foxglove log levels (`foxglove.LogLevel`).
pub mod level {
    pub const INFO: u32 = 2;
    pub const WARNING: u32 = 3;
    pub const ERROR: u32 = 4;
}

/// `foxglove.Log`, with stopgo's own fields beside Foxglove's (`event`, `vehicle`, `t`,
/// `value`), so a reader need not parse the text.
pub fn log() -> Value {
    let mut root = object(
        LOG_SCHEMA,
        json!({
            "timestamp": time("Timestamp of the log message"),
            "level": enumeration(
                "foxglove.LogLevel",
                &[("UNKNOWN", 0), ("DEBUG", 1), ("INFO", 2), ("WARNING", 3), ("ERROR", 4), ("FATAL", 5)],
            ),
            "message": string("Log message"),
            "name": string("What happened: collision, ttc_below_threshold, spacing_below_min, spacing_above_max, run"),
            "file": string("Unused (empty)"),
            "line": {"type": "integer", "minimum": 0, "description": "Unused (0)"},
            "event": string("Same as name"),
            "vehicle": integer("The vehicle concerned (the follower); null for run events"),
            "t": number("Simulation time, s"),
            "value": number("TTC (s), spacing (m) or gap (m) at the onset; null for run events"),
        }),
        &["timestamp", "level", "message", "name", "file", "line"],
    );
    root["description"] = json!("A log message");
    root
}

/// `stopgo.Metrics`: running platoon metrics at one recorded step.
pub fn metrics() -> Value {
    let mut root = object(
        METRICS_SCHEMA,
        json!({
            "t": number("Simulation time, s"),
            "ttc_threshold_s": number("TTC* of TET and TIT, s"),
            "tet_s": number("Time exposed to TTC <= TTC*, summed over vehicles, s"),
            "tit_s2": number("Time integrated TTC* - TTC over exposed samples, s^2"),
            "min_ttc_s": number("Smallest TTC so far, s; null while nobody has closed in"),
            "min_gap_m": number("Smallest gap so far, m"),
            "collided": boolean("Whether any gap has reached 0"),
            "max_speed_amplitude_mps": number("Largest half peak-to-peak speed of any vehicle so far, m/s"),
            "worst_amplification": number(
                "Largest half peak-to-peak speed of a follower over vehicle 0's, so far; null \
                 while vehicle 0's speed has not varied",
            ),
            "worst_amplification_vehicle": integer("The follower with the worst amplification"),
        }),
        &[
            "t",
            "ttc_threshold_s",
            "tet_s",
            "tit_s2",
            "min_ttc_s",
            "min_gap_m",
            "collided",
            "max_speed_amplitude_mps",
            "worst_amplification",
            "worst_amplification_vehicle",
        ],
    );
    root["description"] =
        json!("Running safety and wave metrics (stopgo MODEL.md 6); null where undefined.");
    root
}
