//! `stopgo design` end to end: each cell of a small design is `stopgo run --seeds` of that
//! candidate on that disturbance (a scenario written here by hand, not by the design's
//! code); the outputs are byte-identical for 1 and 2 threads, merged shards and a resumed
//! file give the unsharded design; bad input is refused.

use std::path::Path;
use std::process::Output;

use serde_json::{json, Value};

use crate::common::*;

/// A CAV and two drivers with sampled sensitivities, short runs.
fn scenario() -> Value {
    json!({"format": 1, "name": "design-small", "equilibrium_speed_mps": 20.1168,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.01, "omega_rad_s": 0.2197}]},
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.0, "k2": 1.0,
             "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7.0}},
            {"type": "hdv", "count": 2, "model": {"type": "fvdm", "alpha_per_s": 0.04,
             "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}},
             "tau_s": {"c_over_alpha": 0.04}, "spacing_m": 30.125}}],
        "time": {"dt_s": 0.05, "duration_s": 60.0, "method": "rk4"},
        "safety": {"ttc_threshold_s": 3.0},
        "analysis": {"eta": 2.0, "omega_rad_s": {"geomspace": [0.001, 2.0, 200]}}})
}

/// Two disturbances: the hard brake and a mild one.
fn battery() -> Value {
    json!({"format": 1, "disturbances": [
        {"name": "brake", "duration_s": 40.0, "checks": "hard brake",
         "event": {"type": "brake", "decel_mps2": 3.0, "start_s": 5.0, "duration_s": 3.0,
                   "recover_mps2": 1.0}},
        {"name": "mild", "duration_s": 30.0,
         "event": {"type": "brake", "decel_mps2": 1.0, "start_s": 5.0, "duration_s": 1.0,
                   "recover_mps2": 1.0}}]})
}

const GRID: [&str; 8] = [
    "--k1",
    "0:0.4:2",
    "--k2",
    "1:1:1",
    "--k3",
    "0.5:0.5:1",
    "--seeds",
    "0:3",
];

fn ok(args: &[&str]) -> Output {
    let out = stopgo(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stopgo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

struct Setup {
    dir: tempfile::TempDir,
    scenario: String,
    battery: String,
}

fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_json_str(dir.path(), "s.json", &scenario());
    let battery = write_json_str(dir.path(), "b.json", &battery());
    Setup {
        dir,
        scenario,
        battery,
    }
}

fn design_args<'a>(s: &'a Setup, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "design",
        s.scenario.as_str(),
        "--battery",
        s.battery.as_str(),
        "--min-n-star",
        "0",
        "--quiet",
    ];
    a.extend_from_slice(&GRID);
    a.extend_from_slice(extra);
    a
}

fn path_str(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

/// Every cell is `stopgo run --seeds 0:3` of the scenario with that candidate's gains, the
/// disturbance's leader and duration.
#[test]
fn each_cell_is_the_ensemble_run_of_its_candidate() {
    let s = setup();
    let design = json_of(&ok(&design_args(&s, &["--json"])));
    let candidates = design["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 2, "{design:#}");
    let disturbances = battery()["disturbances"].as_array().unwrap().clone();
    for c in candidates {
        for (d, cell) in disturbances.iter().zip(c["battery"].as_array().unwrap()) {
            let mut sc = scenario();
            sc["vehicles"][0]["controller"]["k1"] = c["k1"].clone();
            sc["vehicles"][0]["controller"]["k2"] = c["k2"].clone();
            sc["vehicles"][0]["controller"]["k3"] = c["k3"].clone();
            let e = &d["event"];
            sc["leader"]["perturbation"] = json!([{"type": "brake",
                "decel_mps2": e["decel_mps2"], "start_s": e["start_s"],
                "duration_s": e["duration_s"], "recover_mps2": e["recover_mps2"]}]);
            sc["time"]["duration_s"] = d["duration_s"].clone();
            let path = write_json_str(s.dir.path(), "one.json", &sc);
            let ens = json_of(&ok(&["run", &path, "--seeds", "0:3", "--quiet"]));
            let runs = ens["runs"].as_array().unwrap();
            assert_eq!(cell["runs"], json!(runs.len()));
            assert_eq!(cell["collided_runs"], ens["collided_runs"], "{cell:#}");
            assert_eq!(
                cell["collision_probability"], ens["collision_probability"],
                "{cell:#}"
            );
            let least = runs
                .iter()
                .filter_map(|r| r["min_gap_m"].as_f64())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(cell["min_gap_m"].as_f64(), Some(least), "{cell:#}");
            let tet = runs
                .iter()
                .filter_map(|r| r["tet_s"].as_f64())
                .fold(0.0, f64::max);
            assert_eq!(cell["max_tet_s"].as_f64(), Some(tet), "{cell:#}");
        }
    }
    // The paper's optimum (k1 = 0) loses the gap under the hard brake in every seed; the
    // closed form of a k1 = 0 CAV says why: its gap shrinks by k2/(k2 + k3) of the leader's
    // lost distance, here 54 m · 2/3 = 36 m against a 24.6 m gap.
    let k1_zero = candidates.iter().find(|c| c["k1"] == json!(0.0)).unwrap();
    assert_eq!(k1_zero["battery"][0]["collided_runs"], json!(3));
    assert_eq!(k1_zero["safe"], json!(false));
}

/// 1 and 2 threads: the same JSON and CSV, byte for byte.
#[test]
fn the_design_does_not_depend_on_the_thread_count() {
    let s = setup();
    let (a, b) = (
        path_str(s.dir.path(), "a.csv"),
        path_str(s.dir.path(), "b.csv"),
    );
    let one = ok(&design_args(&s, &["--json", "--threads", "1", "--out", &a]));
    let two = ok(&design_args(&s, &["--json", "--threads", "2", "--out", &b]));
    assert_eq!(one.stdout, two.stdout);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

/// Three shards merged: the unsharded CSV and JSON; a cut partial file resumed: the same.
#[test]
fn shards_merged_and_a_resumed_file_give_the_unsharded_design() {
    let s = setup();
    let d = s.dir.path();
    let whole = path_str(d, "whole.csv");
    let full = ok(&design_args(&s, &["--json", "--out", &whole]));
    let whole_text = std::fs::read_to_string(&whole).unwrap();
    // 2 candidates × 2 disturbances × 3 seeds, and the header.
    assert_eq!(whole_text.lines().count(), 13);
    let mut parts = Vec::new();
    for k in 0..3 {
        let p = path_str(d, &format!("part-{k}.csv"));
        let shard = format!("{k}/3");
        let out = ok(&design_args(&s, &["--shard", &shard, "--out", &p]));
        assert!(out.stdout.is_empty());
        parts.push(p);
    }
    let merged = path_str(d, "merged.csv");
    let mut args = design_args(&s, &["--json", "--out", &merged, "--merge"]);
    args.extend(parts.iter().map(String::as_str));
    let joined = ok(&args);
    assert_eq!(std::fs::read_to_string(&merged).unwrap(), whole_text);
    assert_eq!(joined.stdout, full.stdout);
    // A missing shard is refused.
    let mut args = design_args(&s, &["--merge", &parts[0], &parts[1]]);
    args.push("--json");
    let out = stopgo(&args);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing"));

    // Interrupted after five rows and half a sixth: --resume finishes it.
    let target = path_str(d, "resumed.csv");
    let mut cut: String = whole_text
        .lines()
        .take(6)
        .map(|l| format!("{l}\n"))
        .collect();
    cut.push_str("5,0,0.0");
    std::fs::write(format!("{target}.partial"), cut).unwrap();
    let resumed = ok(&design_args(&s, &["--json", "--out", &target, "--resume"]));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), whole_text);
    assert_eq!(resumed.stdout, full.stdout);
}

#[test]
fn bad_batteries_and_flags_are_bad_input() {
    let s = setup();
    let d = s.dir.path();
    let broken = write_json_str(d, "broken.json", &json!({"format": 1, "disturbances": []}));
    for args in [
        ["design", s.scenario.as_str(), "--battery", broken.as_str()],
        ["design", s.scenario.as_str(), "--penetration", "1.5"],
        ["design", s.scenario.as_str(), "--k1", "1:0"],
        ["design", s.scenario.as_str(), "--out", "x.txt"],
    ] {
        let out = stopgo(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty());
    }
    // The default battery prints as a file that reads back.
    let out = ok(&["design", s.scenario.as_str(), "--print-battery"]);
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(printed["disturbances"].as_array().unwrap().len(), 5);
}
