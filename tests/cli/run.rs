//! `stopgo run` end to end: shipped scenarios, determinism, bad input, output files.

use serde_json::{json, Value};
use std::path::Path;

use crate::common::*;

fn small() -> Value {
    json!({
        "format": 1, "name": "small", "seed": 3, "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.3}]},
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5}},
            {"type": "hdv", "count": 4, "model": {"type": "fvdm",
                "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}},
                "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}},
                "tau_s": {"c_over_alpha": 0.04},
                "spacing_m": {"normal": {"mean": 30.125, "sd": 3.0}}}}
        ],
        "time": {"dt_s": 0.1, "duration_s": 60.0}
    })
}

#[test]
fn every_shipped_scenario_runs() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let summary = run_summary(&path, &[]);
        assert!(summary["steps"].as_u64().unwrap() > 0, "{}", path.display());
        assert!(
            summary["end"] == "completed" || summary["end"] == "collision",
            "{}: {}",
            path.display(),
            summary["end"]
        );
        count += 1;
    }
    assert!(count >= 6, "only {count} scenarios found");
}

#[test]
fn same_file_same_bytes_and_seed_matters() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_json(dir.path(), "s.json", &small());
    let csv = |name: &str, extra: &[&str], threads: &str| -> Vec<u8> {
        let out = dir.path().join(name);
        let mut args = vec![
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--csv",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_stopgo"))
            .args(&args)
            .env("RAYON_NUM_THREADS", threads)
            .status()
            .unwrap();
        assert!(status.success());
        std::fs::read(out).unwrap()
    };
    let a = csv("a.csv", &[], "1");
    let b = csv("b.csv", &[], "2");
    let c = csv("c.csv", &["--seed", "4"], "1");
    assert_eq!(a, b, "RAYON_NUM_THREADS or a rerun changed the trajectory");
    assert_ne!(a, c, "--seed must change the sampled drivers");
    let text = String::from_utf8(a).unwrap();
    assert!(text.starts_with("t,vehicle,kind,x,v,a,spacing,gap\n"));
    // 601 recorded steps × 6 vehicles + header.
    assert_eq!(text.lines().count(), 601 * 6 + 1);
    let row1: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row1[..3], ["0.0", "0", "leader"]);
    assert_eq!(
        row1[6..],
        ["", ""],
        "the open-road leader has no spacing or gap"
    );
}

#[test]
fn outputs_are_kept_unless_forced_and_are_whole() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_json(dir.path(), "s.json", &small());
    let out = dir.path().join("sum.json");
    std::fs::write(&out, "keep me").unwrap();
    let o = stopgo(&[
        "run",
        scenario.to_str().unwrap(),
        "--quiet",
        "--summary",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("already exists"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    let o = stopgo(&[
        "run",
        scenario.to_str().unwrap(),
        "--quiet",
        "--force",
        "--summary",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["scenario"], "small");
    // Nothing but the outputs is left in the folder (no temporary files).
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// A bad scenario: exit 2, the file and the field named, no output file.
fn refused(edit: impl Fn(&mut Value), field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut s = small();
    edit(&mut s);
    let scenario = write_json(dir.path(), "bad.json", &s);
    let csv = dir.path().join("out.csv");
    let o = stopgo(&[
        "run",
        scenario.to_str().unwrap(),
        "--quiet",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{field}: {err}");
    assert!(err.contains("bad.json"), "message names the file: {err}");
    assert!(err.contains(field), "message names {field}: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one message: {err}");
    assert!(!csv.exists(), "no output on bad input");
}

#[test]
fn bad_input_is_refused_with_the_field() {
    refused(|s| s["time"]["dt_s"] = json!(-0.1), "time.dt_s");
    refused(|s| s["time"]["dt_s"] = json!("fast"), "time.dt_s");
    refused(|s| s["tiem"] = json!({}), "tiem");
    refused(
        |s| s["vehicles"][1]["model"]["alpha_per_s"] = json!([0.04, 0.04]),
        "alpha_per_s",
    );
    refused(
        |s| s["vehicles"][1]["model"]["tau_s"] = json!(-1.0),
        "tau_s",
    );
    refused(
        |s| s["vehicles"][1]["model"]["alpah_per_s"] = json!(0.04),
        "alpah_per_s",
    );
    refused(
        |s| s["vehicles"][1]["model"]["spacing_m"] = json!(4.0),
        "spacing_m",
    );
    refused(
        |s| s["vehicles"][1]["count"] = json!(0),
        "vehicles[1].count",
    );
    refused(
        |s| {
            s["road"] = json!({"type": "ring", "length_m": 20.0});
            s.as_object_mut().unwrap().remove("leader");
        },
        "road.length_m",
    );
    refused(
        |s| s["leader"]["perturbation"] = json!([{"type": "trace", "csv": "missing.csv"}]),
        "leader.perturbation[0].csv",
    );
    refused(
        |s| s["leader"]["perturbation"][0]["omega_rad_s"] = json!(0.0),
        "omega_rad_s",
    );
    refused(
        |s| {
            s.as_object_mut().unwrap().remove("equilibrium_speed_mps");
        },
        "equilibrium_speed_mps",
    );
    refused(
        |s| {
            s["disturbances"] =
                json!([{"vehicle": 9, "accel_mps2": -1.0, "start_s": 1.0, "duration_s": 1.0}])
        },
        "disturbances[0].vehicle",
    );
}

#[test]
fn syntax_errors_give_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.json");
    std::fs::write(&path, "{\n  \"format\": 1,\n  \"name\": \"x\",,\n}").unwrap();
    let o = stopgo(&["run", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("broken.json") && err.contains("line 3"),
        "{err}"
    );
}

#[test]
fn a_collision_is_a_result_not_a_failure() {
    // FVDM drivers far too close for their curve: they close in and touch.
    let dir = tempfile::tempdir().unwrap();
    let mut s = small();
    s["leader"]["perturbation"] =
        json!([{"type": "brake", "decel_mps2": 6.0, "start_s": 5.0, "duration_s": 3.0}]);
    let scenario = write_json(dir.path(), "c.json", &s);
    let summary = run_summary(&scenario, &[]);
    assert_eq!(summary["collided"], true);
    assert_eq!(summary["end"], "collision");
    let c = &summary["collisions"][0];
    assert!(c["t_s"].as_f64().unwrap() > 5.0);
    assert_eq!(
        c["leader"].as_u64().unwrap() + 1,
        c["follower"].as_u64().unwrap()
    );
}

/// `--log-compression` chooses the chunks' compression, which the reader reports back; the
/// messages are the same whichever it is.
#[test]
fn log_compression_sets_the_chunks_compression() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/platoon-brake.json");
    let mut counts = Vec::new();
    for (flag, expected) in [
        ("zstd", json!(["zstd"])),
        ("lz4", json!(["lz4"])),
        ("none", json!([""])),
    ] {
        let log = dir.path().join(format!("{flag}.mcap"));
        let out = stopgo(&[
            "run",
            scenario.to_str().expect("path"),
            "--quiet",
            "--out",
            log.to_str().expect("path"),
            "--log-compression",
            flag,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let inspected = json_of(&stopgo(&["inspect", log.to_str().expect("path"), "--json"]));
        assert_eq!(inspected["compression"], expected, "{flag}: {inspected}");
        counts.push(inspected["messages"].clone());
    }
    assert!(counts.windows(2).all(|w| w[0] == w[1]), "{counts:?}");
    let out = stopgo(&[
        "run",
        scenario.to_str().expect("path"),
        "--log-compression",
        "gzip",
    ]);
    assert_eq!(out.status.code(), Some(2));
}
