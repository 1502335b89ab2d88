//! Helpers shared by the end-to-end tests: run the binary, read the reference data.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};

pub use stopgo_testdata::reference;

/// Runs `stopgo ARGS` and returns its output.
pub fn stopgo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .output()
        .expect("run stopgo")
}

/// Writes `value` as a scenario file in `dir` and returns its path.
pub fn write_json(dir: &Path, name: &str, value: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(value).unwrap()).unwrap();
    path
}

/// [`write_json`], the path as text (for argument lists).
pub fn write_json_str(dir: &Path, name: &str, value: &Value) -> String {
    write_json(dir, name, value)
        .to_str()
        .expect("utf-8")
        .to_string()
}

/// stdout as JSON, asserting success.
pub fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "status {:?}, stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// The reference's stored drivers (`alpha`, `beta`, `tau`, `h_eq` each) as one FVDM model
/// with per-vehicle lists.
pub fn fvdm_model(drivers: &[Value]) -> Value {
    let list = |k: &str| drivers.iter().map(|h| h[k].clone()).collect::<Vec<_>>();
    json!({"type": "fvdm", "alpha_per_s": list("alpha"), "beta_per_s": list("beta"),
           "tau_s": list("tau"), "spacing_m": list("h_eq")})
}

/// The same drivers as an HDV group.
pub fn fvdm_group(drivers: &[Value]) -> Value {
    json!({"type": "hdv", "count": drivers.len(), "model": fvdm_model(drivers)})
}

/// Runs a scenario and returns the summary JSON (stdout), asserting success.
pub fn run_summary(scenario: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["run", scenario.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let out = stopgo(&args);
    assert!(
        out.status.success(),
        "stopgo run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("summary JSON on stdout")
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// A protobuf message decoded with its schema (a serialized FileDescriptorSet and the
/// message's full name, as a log channel carries them), as JSON with zeros kept (t = 0 is a
/// default value, which proto3's JSON would leave out).
pub fn decode_protobuf(schema_data: &[u8], schema_name: &str, bytes: &[u8]) -> Value {
    use prost_reflect::{DescriptorPool, DynamicMessage, SerializeOptions};
    let pool = DescriptorPool::decode(schema_data).expect("a FileDescriptorSet");
    let descriptor = pool
        .get_message_by_name(schema_name)
        .expect("the schema's message");
    let message = DynamicMessage::decode(descriptor, bytes).expect("a message of the schema");
    let options = SerializeOptions::new().skip_default_fields(false);
    message
        .serialize_with_options(serde_json::value::Serializer, &options)
        .expect("JSON")
}
