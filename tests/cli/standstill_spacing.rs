//! docs/format.md §7: a CAV `linear`/`acc`/`cacc` law with k1 > 0 (Kp for the ACC family) whose λ3
//! does not exceed its predecessor's length aims for a negative gap at standstill: bad input, exit
//! 2, for `run`, `analyze` and every run of a `sweep`.

use std::path::Path;

use serde_json::{json, Value};

use crate::common::*;

/// A CAV of 5 m cars with spacing feedback behind the leader, two drivers behind it.
fn platoon(controller: Value) -> Value {
    json!({
        "format": 1, "name": "standstill", "equilibrium_speed_mps": 20.0,
        "leader": {"length_m": 5.0, "perturbation": [{"type": "step", "delta_mps": -2.0, "start_s": 1.0}]},
        "vehicles": [
            {"type": "cav", "count": 1, "length_m": 5.0, "controller": controller},
            {"type": "hdv", "count": 2, "length_m": 5.0,
             "model": {"type": "fvdm", "alpha_per_s": 0.5, "beta_per_s": 0.3}}
        ],
        "time": {"dt_s": 0.1, "duration_s": 5.0}
    })
}

fn linear(k1: f64, lambda3_m: f64) -> Value {
    json!({"type": "linear", "k1": k1, "k2": 1.0, "k3": 0.5, "lambda3_m": lambda3_m})
}

/// stderr of a refused command, after checking the status and the single line.
fn refused(args: &[&str]) -> String {
    let out = stopgo(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?} printed a result");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

fn run_args(path: &Path) -> Vec<&str> {
    vec!["run", path.to_str().expect("utf-8"), "--quiet"]
}

#[test]
fn lambda3_equal_to_the_predecessors_length_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    for controller in [
        linear(0.5, 5.0),
        json!({"type": "acc", "kv": 0.4, "kp": 0.1, "lambda3_m": 5.0}),
        json!({"type": "cacc", "kv": 0.4, "kp": 0.1, "ka": 0.5, "lambda3_m": 5.0}),
    ] {
        let path = write_json(dir.path(), "s.json", &platoon(controller.clone()));
        for command in ["run", "analyze"] {
            let err = refused(&[command, path.to_str().expect("utf-8")]);
            for part in [
                "s.json",
                "vehicles[0].controller.lambda3_m",
                "standstill spacing 5 m",
                "predecessor's length 5 m",
                "this vehicle is 5 m long",
                "negative gap",
            ] {
                assert!(
                    err.contains(part),
                    "{command} {controller}: `{part}` not in {err}"
                );
            }
        }
    }
}

#[test]
fn a_hundredth_of_a_metre_more_runs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_json(dir.path(), "s.json", &platoon(linear(0.5, 5.01)));
    let summary = run_summary(&path, &[]);
    assert_eq!(summary["end"], "completed");
}

#[test]
fn without_spacing_feedback_lambda3_is_not_checked() {
    // k1 = 0, the paper's optimum: λ3 only places the CAV at start (λ2 v* + λ3 = 24.5 m here).
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_json(dir.path(), "s.json", &platoon(linear(0.0, 2.0)));
    let summary = run_summary(&path, &[]);
    assert_eq!(summary["end"], "completed");
}

#[test]
fn the_predecessor_is_the_vehicle_ahead_in_platoon_order() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Behind a 12 m leader, 7 m is too little for the first follower...
    let mut s = platoon(linear(0.5, 7.0));
    s["leader"]["length_m"] = json!(12.0);
    let path = write_json(dir.path(), "truck.json", &s);
    let err = refused(&run_args(&path));
    assert!(err.contains("predecessor's length 12 m"), "{err}");
    // ... and the default λ3 (the predecessor's length + 2 m) fits it.
    s["vehicles"][0]["controller"] = json!({"type": "linear", "k1": 0.5, "k2": 1.0, "k3": 0.5});
    let path = write_json(dir.path(), "default.json", &s);
    assert_eq!(run_summary(&path, &[])["end"], "completed");

    // On a ring vehicle 0 follows the last vehicle, here a 12 m truck.
    let ring = json!({
        "format": 1, "name": "ring", "road": {"type": "ring", "length_m": 400.0},
        "vehicles": [
            {"type": "cav", "count": 1, "length_m": 5.0, "controller": linear(0.2, 7.0)},
            {"type": "hdv", "count": 9, "length_m": 5.0, "model": {"type": "idm"}},
            {"type": "hdv", "count": 1, "length_m": 12.0, "model": {"type": "idm"}}
        ],
        "time": {"dt_s": 0.1, "duration_s": 5.0}
    });
    let path = write_json(dir.path(), "ring.json", &ring);
    let err = refused(&run_args(&path));
    assert!(err.contains("vehicles[0].controller.lambda3_m"), "{err}");
    assert!(err.contains("predecessor's length 12 m"), "{err}");
    let mut fits = ring.clone();
    fits["vehicles"][0]["controller"]["lambda3_m"] = json!(14.0);
    let path = write_json(dir.path(), "ring-fits.json", &fits);
    assert_eq!(run_summary(&path, &[])["end"], "completed");
}

#[test]
fn a_sweep_checks_every_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    write_json(dir.path(), "base.json", &platoon(linear(0.5, 7.0)));
    let out = dir.path().join("out.csv");
    let sweep = |name: &str, axes: Value| {
        let path = write_json(
            dir.path(),
            name,
            &json!({"format": 1, "scenario": "base.json", "axes": axes}),
        );
        stopgo(&[
            "sweep",
            path.to_str().expect("utf-8"),
            "--out",
            out.to_str().expect("utf-8"),
            "--force",
            "--quiet",
        ])
    };
    // λ3 per run: the second run is refused before any run starts.
    let r = sweep(
        "lambda3.json",
        json!([{"pointer": "/vehicles/0/controller/lambda3_m", "values": [7.0, 5.0]}]),
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("run 1"), "{err}");
    assert!(err.contains("vehicles[0].controller.lambda3_m"), "{err}");
    assert!(!out.exists(), "a refused sweep wrote {}", out.display());
    // k1 per run, with λ3 = 5 m: k1 = 0 passes, k1 = 0.1 is refused.
    write_json(dir.path(), "base.json", &platoon(linear(0.0, 5.0)));
    let r = sweep(
        "k1.json",
        json!([{"pointer": "/vehicles/0/controller/k1", "values": [0.0, 0.1]}]),
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("run 1") && err.contains("k1 = 0.1 > 0"),
        "{err}"
    );
    let r = sweep(
        "k1-zero.json",
        json!([{"pointer": "/vehicles/0/controller/k1", "values": [0.0]}]),
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    // The CAVs a penetration axis makes of HDVs are checked against their own predecessors.
    let r = sweep(
        "penetration.json",
        json!([{"penetration": {"values": [0.0, 0.5], "controller": linear(0.2, 5.0)}}]),
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("run 1") && err.contains("penetration.controller.lambda3_m"),
        "{err}"
    );
}
