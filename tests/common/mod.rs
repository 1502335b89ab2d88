//! Helpers shared by the end-to-end tests: run the binary, read the reference data.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

/// `shared/reference/<name>` beside the repository.
pub fn reference(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/reference")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("reference JSON")
}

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
