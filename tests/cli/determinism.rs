//! Determinism matrix: the same scenario gives the same bytes whatever the number
//! of threads, and `--record-every` only thins the records; a sweep gives the same CSV for
//! any thread count and any sharding.
//!
//! The platoon is wide enough (20 000 followers, more than two of the platoon's parallel units
//! of 8192) that rayon really splits the right-hand side between threads.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::{json, Value};
use stopgo_sinks::inspect::inspect_path;

fn stopgo(args: &[&str], threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .expect("run stopgo")
}

fn ok(args: &[&str], threads: &str) -> Output {
    let out = stopgo(args, threads);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stopgo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).expect("JSON")).expect("write");
    p
}

/// Heterogeneous drivers with delays that do not divide the step, a CAV, a braking leader.
fn wide_platoon(hdvs: usize, duration_s: f64) -> Value {
    json!({"format": 1, "name": "determinism", "seed": 11, "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [
            {"type": "sine", "amplitude_mps": 0.05, "omega_rad_s": 0.3},
            {"type": "brake", "decel_mps2": 1.0, "start_s": 0.5, "duration_s": 0.5}]},
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.0, "k2": 1.0,
             "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7.0}},
            {"type": "hdv", "count": hdvs, "model": {"type": "fvdm",
             "alpha_per_s": {"normal": {"mean": 1.0, "sd": 0.1, "min": 0.5}},
             "beta_per_s": {"uniform": {"min": 0.8, "max": 1.2}},
             "tau_s": {"uniform": {"min": 0.1, "max": 0.3}},
             "spacing_m": {"normal": {"mean": 30.0, "sd": 1.0}}}}],
        "time": {"dt_s": 0.05, "duration_s": duration_s}})
}

/// The summary without what depends on the wall clock.
fn summary_without_wall(path: &Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).expect("summary"))
        .expect("summary JSON");
    let obj = v.as_object_mut().expect("object");
    obj.remove("wall_s");
    obj.remove("vehicle_steps_per_s");
    v
}

/// The MCAP log as `stopgo inspect` sees it, without the wall clock.
fn log_without_wall(path: &Path) -> Value {
    let mut log = inspect_path(path).expect("MCAP");
    if let Some(end) = log.run_end.as_mut() {
        end.wall_s = None;
    }
    let mut value = serde_json::to_value(&log).expect("log JSON");
    // The wall time is text in the metadata: its length, and so the file's, varies by a byte.
    if let Some(obj) = value.as_object_mut() {
        obj.remove("file_bytes");
    }
    value
}

/// CSV rows keyed by (t as printed, vehicle).
fn rows_by_time(text: &str) -> BTreeMap<(String, String), String> {
    text.lines()
        .skip(1)
        .map(|l| {
            let mut cells = l.splitn(3, ',');
            let t = cells.next().unwrap_or_default().to_string();
            let v = cells.next().unwrap_or_default().to_string();
            ((t, v), l.to_string())
        })
        .collect()
}

/// Noisy drivers and lagged vehicles across the platoon's parallel units: the noise is
/// drawn per driver and the lag states follow every position and speed, so the bytes do not
/// depend on the threads either.
#[test]
fn imperfect_runs_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = wide_platoon(20_000, 0.5);
    scenario["vehicles"][0]["actuator_lag_s"] = json!(0.4);
    scenario["vehicles"][1]["actuator_lag_s"] = json!(0.2);
    scenario["vehicles"][1]["model"]["noise"] =
        json!({"ou": {"sd_mps2": 0.2, "correlation_s": 1.0}});
    let scenario = write(dir.path(), "imperfect.json", &scenario);
    let csv = |threads: &str| {
        let path = dir.path().join(format!("t{threads}.csv"));
        ok(
            &["run", s(&scenario), "--quiet", "--csv", s(&path)],
            threads,
        );
        std::fs::read(path).expect("csv")
    };
    let one = csv("1");
    assert!(one == csv("2"), "CSV with 2 threads differs from 1 thread");
}

/// A CACC platoon with bursty V2V loss: the channels are seeded per receiver and change at
/// step boundaries only, so neither the bytes nor the fallbacks depend on the threads.
#[test]
fn v2v_runs_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = wide_platoon(20_000, 0.5);
    scenario["vehicles"][0]["count"] = json!(3);
    scenario["vehicles"][0]["controller"] =
        json!({"type": "cacc", "kv": 0.6, "kp": 0.2, "ka": 0.8, "comm_delay_s": 0.1});
    scenario["vehicles"][0]["v2v"] = json!({"rate_hz": 10, "timeout_s": 0.1,
        "loss": {"gilbert_elliott": {"p_good_to_bad": 0.3, "p_bad_to_good": 0.3}}});
    let scenario = write(dir.path(), "v2v.json", &scenario);
    let csv = |threads: &str| {
        let path = dir.path().join(format!("t{threads}.csv"));
        ok(
            &["run", s(&scenario), "--quiet", "--csv", s(&path)],
            threads,
        );
        std::fs::read(path).expect("csv")
    };
    let one = csv("1");
    assert!(one == csv("2"), "CSV with 2 threads differs from 1 thread");
}

/// Noisy, filtered sensors on CAVs at both ends of a platoon wider than one parallel unit:
/// each sensor has its own seeded stream and measures at step boundaries only.
#[test]
fn perception_runs_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = wide_platoon(20_000, 0.5);
    let radar = json!({"rate_hz": 10, "gap_sd_m": 0.3, "relative_speed_sd_mps": 0.1,
        "speed_sd_mps": 0.05, "filter": {"kalman": {"accel_sd_mps2": 1.0}}});
    scenario["vehicles"][0]["count"] = json!(3);
    scenario["vehicles"][0]["perception"] = radar.clone();
    let mut tail = scenario["vehicles"][0].clone();
    tail["perception"]["filter"] = json!("none");
    scenario["vehicles"]
        .as_array_mut()
        .expect("groups")
        .push(tail);
    let scenario = write(dir.path(), "perception.json", &scenario);
    let csv = |threads: &str| {
        let path = dir.path().join(format!("t{threads}.csv"));
        ok(
            &["run", s(&scenario), "--quiet", "--csv", s(&path)],
            threads,
        );
        std::fs::read(path).expect("csv")
    };
    let one = csv("1");
    assert!(one == csv("2"), "CSV with 2 threads differs from 1 thread");
}

#[test]
fn runs_are_byte_identical_across_thread_counts_and_record_every_only_thins() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "wide.json", &wide_platoon(20_000, 1.0));
    let mut reference: Option<(Vec<u8>, Value, Value)> = None;
    for threads in ["1", "2", "3"] {
        let csv = dir.path().join(format!("t{threads}.csv"));
        let sum = dir.path().join(format!("t{threads}.json"));
        let mcap = dir.path().join(format!("t{threads}.mcap"));
        ok(
            &[
                "run",
                s(&scenario),
                "--quiet",
                "--csv",
                s(&csv),
                "--summary",
                s(&sum),
                "--out",
                s(&mcap),
            ],
            threads,
        );
        let got = (
            std::fs::read(&csv).expect("csv"),
            summary_without_wall(&sum),
            log_without_wall(&mcap),
        );
        match &reference {
            None => reference = Some(got),
            Some(r) => {
                assert!(
                    r.0 == got.0,
                    "CSV with {threads} threads differs from 1 thread"
                );
                assert_eq!(r.1, got.1, "summary with {threads} threads");
                assert_eq!(r.2, got.2, "MCAP log with {threads} threads");
            }
        }
    }
    let (every_step, ..) = reference.expect("runs");
    let every_step = String::from_utf8(every_step).expect("UTF-8");
    assert_eq!(every_step.lines().count(), 1 + 21 * 20_002);

    // Recording every 5th step keeps exactly the rows at t = 0, 5 dt, 10 dt, ... unchanged.
    let csv5 = dir.path().join("every5.csv");
    ok(
        &[
            "run",
            s(&scenario),
            "--quiet",
            "--record-every",
            "5",
            "--csv",
            s(&csv5),
        ],
        "2",
    );
    let thinned = std::fs::read_to_string(&csv5).expect("csv");
    assert_eq!(thinned.lines().count(), 1 + 5 * 20_002);
    let all = rows_by_time(&every_step);
    let some = rows_by_time(&thinned);
    for (key, row) in &some {
        assert_eq!(
            all.get(key),
            Some(row),
            "row {key:?} changed with --record-every 5"
        );
    }
    let times: std::collections::BTreeSet<&String> = some.keys().map(|(t, _)| t).collect();
    assert_eq!(times.len(), 5);
}

#[test]
fn sweeps_are_byte_identical_across_threads_shards_and_their_merge() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = write(
        dir.path(),
        "sweep.json",
        &json!({"format": 1, "scenario": wide_platoon(6, 30.0),
                "axes": [{"pointer": "/seed", "range": [0, 5]},
                         {"pointer": "/leader/perturbation/0/omega_rad_s",
                          "values": [0.2, 0.4]}]}),
    );
    let csv_of = |name: &str, extra: &[&str], threads: &str| -> String {
        let out = dir.path().join(name);
        let mut args = vec!["sweep", s(&sweep), "--out", s(&out), "--quiet"];
        args.extend_from_slice(extra);
        ok(&args, threads);
        std::fs::read_to_string(&out).expect("csv")
    };
    let reference = csv_of("t1.csv", &["--threads", "1"], "1");
    assert_eq!(reference.lines().count(), 11);
    for threads in ["2", "3"] {
        let got = csv_of(&format!("t{threads}.csv"), &["--threads", threads], threads);
        assert!(got == reference, "--threads {threads} differs");
    }
    for shards in [2usize, 3] {
        let mut parts = Vec::new();
        for k in 0..shards {
            let name = format!("s{k}of{shards}.csv");
            let spec = format!("{k}/{shards}");
            csv_of(&name, &["--shard", &spec, "--threads", "2"], "2");
            parts.push(dir.path().join(name));
        }
        let merged = dir.path().join(format!("merged{shards}.csv"));
        let mut args = vec!["sweep", s(&sweep), "--merge"];
        args.extend(parts.iter().rev().map(|p| s(p)));
        args.extend(["--out", s(&merged)]);
        ok(&args, "1");
        let got = std::fs::read_to_string(&merged).expect("merged");
        assert!(
            got == reference,
            "{shards} shards merged differ from the whole sweep"
        );
    }
}

/// Cut-ins and cut-outs rebuild the system at their step: the same bytes on 1 and 2 threads.
#[test]
fn runs_with_cut_ins_are_byte_identical_across_thread_counts() {
    let dir = tempfile::tempdir().expect("tempdir");
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cut-in.json");
    let csv = |threads: &str| {
        let path = dir.path().join(format!("c{threads}.csv"));
        ok(&["run", s(&shipped), "--quiet", "--csv", s(&path)], threads);
        std::fs::read(path).expect("csv")
    };
    let one = csv("1");
    assert!(one == csv("2"), "CSV with 2 threads differs from 1 thread");
}

/// The shipped scenario with cut-ins and a cut-out among noisy drivers, a Kalman-filtered ACC
/// and CACCs on a lossy link runs to its end, and its CSV has the same bytes on 1 and 2
/// threads.
#[test]
fn the_imperfect_cut_in_scenario_gives_the_same_csv_on_one_and_two_threads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cut-in-imperfect.json");
    let mut csvs = Vec::new();
    for threads in ["1", "2"] {
        let csv = dir.path().join(format!("t{threads}.csv"));
        let summary = dir.path().join(format!("s{threads}.json"));
        ok(
            &[
                "run",
                s(&scenario),
                "--csv",
                s(&csv),
                "--summary",
                s(&summary),
                "--quiet",
            ],
            threads,
        );
        let summary = summary_without_wall(&summary);
        assert_eq!(summary["end"], "completed", "{summary}");
        csvs.push(std::fs::read(&csv).expect("csv"));
    }
    assert!(
        csvs[0] == csvs[1],
        "the CSV differs between 1 and 2 threads"
    );
    // The three entering vehicles (ids 10, 11, 12) drive, vehicle 5 leaves.
    let text = String::from_utf8(csvs.swap_remove(0)).expect("UTF-8");
    let last_t = text
        .lines()
        .last()
        .and_then(|l| l.split(',').next())
        .expect("a row");
    let at_end: Vec<&str> = text
        .lines()
        .filter(|l| l.split(',').next() == Some(last_t))
        .map(|l| l.split(',').nth(1).expect("vehicle"))
        .collect();
    for id in ["10", "11", "12"] {
        assert!(
            at_end.contains(&id),
            "vehicle {id} not in the lane at the end"
        );
    }
    assert!(!at_end.contains(&"5"));
}
