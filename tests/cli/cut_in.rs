//! Cut-ins and cut-outs (docs/format.md §7 `events`): where the entering vehicle lands,
//! who follows whom afterwards, the follower's reaction, the input refused.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{json, Value};

use crate::common::{decode_protobuf, stopgo, write_json};

fn shipped() -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/cut-in.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("shipped")).expect("JSON")
}

/// One CSV row: vehicle → (x, v, a, gap, predecessor), per time (to 0.01 s, the grid of
/// the shipped scenario being 0.05 s).
type Rows = BTreeMap<String, BTreeMap<u64, (f64, f64, f64, f64, Option<u64>)>>;

/// Runs `scenario` (written to `dir/s.json`) quietly with `outputs` (flags and file names in
/// `dir`), which must succeed.
fn run_ok(dir: &Path, scenario: &Value, outputs: &[&str]) {
    let path = write_json(dir, "s.json", scenario);
    let files: Vec<String> = outputs
        .iter()
        .map(|o| match o.starts_with("--") {
            true => o.to_string(),
            false => dir.join(o).to_str().expect("path").to_owned(),
        })
        .collect();
    let mut args = vec!["run", path.to_str().expect("path"), "--quiet"];
    args.extend(files.iter().map(String::as_str));
    let out = stopgo(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_csv(dir: &Path, scenario: &Value) -> Rows {
    run_ok(dir, scenario, &["--csv", "t.csv"]);
    rows_of(&std::fs::read_to_string(dir.join("t.csv")).expect("csv"))
}

/// The rows of a run's CSV with the predecessor column.
fn rows_of(text: &str) -> Rows {
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,vehicle,kind,x,v,a,spacing,gap,predecessor")
    );
    let mut rows = Rows::new();
    for line in lines {
        let c: Vec<&str> = line.split(',').collect();
        let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
        rows.entry(format!("{:.2}", num(c[0]))).or_default().insert(
            c[1].parse().expect("id"),
            (
                num(c[3]),
                num(c[4]),
                num(c[5]),
                num(c[7]),
                c[8].parse().ok(),
            ),
        );
    }
    rows
}

fn at<'a>(rows: &'a Rows, t: &str) -> &'a BTreeMap<u64, (f64, f64, f64, f64, Option<u64>)> {
    rows.get(t).unwrap_or_else(|| panic!("no rows at t = {t}"))
}

#[test]
fn a_cut_in_lands_at_its_gap_and_speed_and_the_follower_brakes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let rows = run_csv(dir.path(), &shipped());
    // Eight followers (ids 1..=8) and the leader; the entering vehicle takes id 9.
    assert!(!at(&rows, "29.95").contains_key(&9));
    let now = at(&rows, "30.00");
    let (x9, v9, _, _, p9) = now[&9];
    let (x5, _, _, gap5, p5) = now[&5];
    assert_eq!(v9, 18.0);
    assert_eq!(p9, Some(4));
    assert_eq!(p5, Some(9));
    assert!((gap5 - 8.0).abs() < 1e-9, "gap {gap5}");
    assert!((x9 - 5.0 - x5 - 8.0).abs() < 1e-9);
    // Before, vehicle 5 cruised (a ≈ 0); it reacts a reaction time (τ = 0.4 s) later: until
    // 30.40 s it still sees vehicle 4 as it was, then the vehicle at 8 m closing at 2 m/s.
    let (_, _, a_before, _, p_before) = at(&rows, "29.95")[&5];
    assert_eq!(p_before, Some(4));
    assert!(a_before.abs() < 1e-9);
    for t in ["30.00", "30.05", "30.20", "30.35"] {
        let (_, _, a, _, _) = at(&rows, t)[&5];
        assert!(a.abs() < 1e-9, "t = {t}: a = {a}");
    }
    let (_, _, a_after, _, _) = at(&rows, "30.40")[&5];
    assert!(a_after < -2.0, "a = {a_after}");
}

#[test]
fn a_cut_out_hands_the_follower_to_the_one_ahead() {
    let dir = tempfile::tempdir().expect("tempdir");
    let rows = run_csv(dir.path(), &shipped());
    assert_eq!(at(&rows, "89.95")[&4].4, Some(3));
    assert_eq!(at(&rows, "90.00")[&4].4, Some(2));
    for (t, vehicles) in &rows {
        if t.parse::<f64>().expect("t") >= 90.0 {
            assert!(!vehicles.contains_key(&3), "vehicle 3 at t = {t}");
        }
    }
    // The gap it leaves: the two spacings ahead of 4 and of 3 (less vehicle 3's length).
    let gap = at(&rows, "90.00")[&4].3;
    let (g3, g4) = (at(&rows, "89.95")[&3].3, at(&rows, "89.95")[&4].3);
    assert!(
        (gap - (g3 + g4 + 5.0)).abs() < 2.0 * 20.0 * 0.05,
        "{gap} {g3} {g4}"
    );
}

#[test]
fn without_events_there_is_no_predecessor_column() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = shipped();
    s.as_object_mut().expect("object").remove("events");
    run_ok(dir.path(), &s, &["--csv", "t.csv"]);
    let text = std::fs::read_to_string(dir.path().join("t.csv")).expect("csv");
    assert!(text.starts_with("t,vehicle,kind,x,v,a,spacing,gap\n"));
}

fn refused(events: Value, field: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = shipped();
    s["events"] = events;
    let path = write_json(dir.path(), "s.json", &s);
    let out = stopgo(&["run", path.to_str().unwrap(), "--quiet"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(field), "{field} not in: {err}");
}

#[test]
fn bad_events_are_refused_naming_the_field() {
    let s = shipped();
    let cut_in = s["events"][0].clone();
    let with = |k: &str, v: Value| {
        let mut e = cut_in.clone();
        e[k] = v;
        e
    };
    refused(json!([with("ahead_of", json!(42))]), "events[0].ahead_of");
    refused(json!([with("ahead_of", json!(0))]), "events[0].ahead_of");
    refused(json!([with("gap_m", json!(0.0))]), "events[0].gap_m");
    refused(json!([with("gap_m", json!(-3.0))]), "events[0].gap_m");
    refused(
        json!([{"type": "cut_out", "t_s": 10.0, "vehicle": 5}, with("t_s", json!(20.0))]),
        "events[1].ahead_of",
    );
    refused(
        json!([with("t_s", json!(50.0)), {"type": "cut_out", "t_s": 40.0, "vehicle": 2}]),
        "events[1].t_s",
    );
    refused(
        json!([{"type": "cut_out", "t_s": 10.0, "vehicle": 0}]),
        "events[0].vehicle",
    );
    refused(json!([with("t_s", json!(1000.0))]), "events[0].t_s");
}

/// Every message of a log, decoded with its channel's schema, as JSON (zeros kept).
fn decoded_log(bytes: &[u8]) -> Vec<(String, f64, Value)> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).expect("an MCAP file") {
        let m = m.expect("a message");
        let schema = m.channel.schema.as_ref().expect("a schema");
        let value = decode_protobuf(&schema.data, &schema.name, &m.data);
        out.push((m.channel.topic.clone(), m.log_time as f64 * 1e-9, value));
    }
    out
}

/// The log of a run with a cut-in and a cut-out follows the lane: `/platoon/state` lists the
/// vehicles in it with the id each follows, and `/scene` draws a cube for each of them.
#[test]
fn the_mcap_log_follows_the_lane_through_a_cut_in_and_a_cut_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    run_ok(
        dir.path(),
        &shipped(),
        &["--out", "run.mcap", "--csv", "t.csv"],
    );
    let messages = decoded_log(&std::fs::read(dir.path().join("run.mcap")).expect("log"));
    // Who follows whom, and the cubes, at a time before, between and after the events
    // (the cut-in at 30 s, the cut-out of vehicle 3 at 90 s).
    let lane_at = |t: f64| -> BTreeMap<u64, Option<u64>> {
        let (_, _, state) = messages
            .iter()
            .find(|(topic, time, _)| topic == "/platoon/state" && (time - t).abs() < 1e-6)
            .unwrap_or_else(|| panic!("no state at {t}"));
        state["vehicles"]
            .as_array()
            .expect("vehicles")
            .iter()
            .map(|v| {
                (
                    v["id"].as_u64().expect("id"),
                    v.get("predecessor").and_then(Value::as_u64),
                )
            })
            .collect()
    };
    let cubes_at = |t: f64| -> usize {
        let (_, _, scene) = messages
            .iter()
            .find(|(topic, time, _)| topic == "/scene" && (time - t).abs() < 1e-6)
            .unwrap_or_else(|| panic!("no scene at {t}"));
        scene["entities"]
            .as_array()
            .expect("entities")
            .iter()
            .map(|e| e["cubes"].as_array().map_or(0, Vec::len))
            .sum()
    };
    let chain = |pairs: &[(u64, Option<u64>)]| pairs.iter().copied().collect::<BTreeMap<_, _>>();
    let before: Vec<(u64, Option<u64>)> = (0..9u64).map(|i| (i, i.checked_sub(1))).collect();
    assert_eq!(lane_at(20.0), chain(&before));
    assert_eq!(cubes_at(20.0), 9);
    let mut between = before.clone();
    between[5].1 = Some(9);
    between.push((9, Some(4)));
    assert_eq!(lane_at(60.0), chain(&between));
    assert_eq!(cubes_at(60.0), 10);
    let after: Vec<(u64, Option<u64>)> = between
        .iter()
        .filter(|(id, _)| *id != 3)
        .map(|&(id, p)| (id, if id == 4 { Some(2) } else { p }))
        .collect();
    assert_eq!(lane_at(120.0), chain(&after));
    assert_eq!(cubes_at(120.0), 9);
    // The state's numbers are the CSV's: vehicle 5 closes on the vehicle that cut in.
    let rows = rows_of(&std::fs::read_to_string(dir.path().join("t.csv")).expect("csv"));
    let (_, _, state) = messages
        .iter()
        .find(|(topic, time, _)| topic == "/platoon/state" && (time - 31.0).abs() < 1e-6)
        .expect("state at 31 s");
    let v5 = state["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .find(|v| v["id"] == 5)
        .expect("vehicle 5");
    let csv = at(&rows, "31.00")[&5];
    assert_eq!(v5["x"].as_f64(), Some(csv.0));
    assert_eq!(v5["gap"].as_f64(), Some(csv.3));
}

/// Cut-ins and cut-outs combine with V2V links: a CACC whose predecessor changes re-links.
#[test]
fn v2v_links_combine_with_events() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = shipped();
    s["vehicles"] = json!([{"type": "cav", "count": 8, "controller": {"type": "cacc",
        "kv": 0.5, "kp": 0.2, "ka": 0.5}, "v2v": {"rate_hz": 10}}]);
    let rows = run_csv(dir.path(), &s);
    assert_eq!(at(&rows, "30.00")[&5].4, Some(9));
    assert_eq!(at(&rows, "90.00")[&4].4, Some(2));
}

/// `stopgo metrics` on the run's own CSV follows its predecessor column: every vehicle's
/// safety numbers equal the run's summary, which followed the lane as it changed.
#[test]
fn metrics_on_the_csv_follows_the_predecessor_column_as_the_summary_does() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = shipped();
    // A TTC* the cut-in's closing crosses, so exposure is not zero everywhere.
    scenario["safety"]["ttc_threshold_s"] = json!(8.0);
    run_ok(
        dir.path(),
        &scenario,
        &["--csv", "t.csv", "--summary", "s.out.json"],
    );
    let (csv, summary) = (dir.path().join("t.csv"), dir.path().join("s.out.json"));
    let out = stopgo(&[
        "metrics",
        csv.to_str().unwrap(),
        "--ttc-threshold",
        "8",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let metrics: Value = serde_json::from_slice(&out.stdout).expect("metrics JSON");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(summary).expect("summary")).expect("JSON");
    assert!(summary["tet_s"].as_f64().expect("tet") > 1.0, "{summary}");
    let close = |a: &Value, b: &Value, what: &str| match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1.0),
            "{what}: summary {x}, metrics {y}"
        ),
        _ => assert_eq!(a, b, "{what}"),
    };
    for key in ["tet_s", "tit_s2", "min_ttc_s", "min_gap_m", "collided"] {
        close(&summary[key], &metrics[key], key);
    }
    let rows = metrics["vehicles"].as_array().expect("vehicles");
    // Eight drivers, the one that cut in (id 9), and the leader.
    assert_eq!(rows.len(), 10);
    for s in summary["vehicles"].as_array().expect("vehicles") {
        let id = &s["vehicle"];
        let m = rows
            .iter()
            .find(|m| &m["vehicle"] == id)
            .expect("vehicle in metrics");
        for key in ["tet_s", "tit_s2", "min_ttc_s", "min_gap_m", "drac_max_mps2"] {
            close(&s[key], &m[key], &format!("vehicle {id} {key}"));
        }
    }
    // The follower of the cut-in (vehicle 5) closes on it: exposure there, none before.
    let v5 = rows.iter().find(|m| m["vehicle"] == 5).expect("vehicle 5");
    assert!(v5["tet_s"].as_f64().expect("tet") > 0.0, "{v5}");
}

/// A predecessor that has no row at that time is named with its line.
#[test]
fn metrics_names_a_predecessor_missing_from_its_step() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = dir.path().join("t.csv");
    std::fs::write(
        &csv,
        "t,vehicle,x,v,predecessor\n0,0,100,20,\n0,1,80,20,0\n0.1,0,102,20,\n0.1,1,82,20,7\n",
    )
    .expect("write");
    let out = stopgo(&["metrics", csv.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line 5") && err.contains("vehicle 7"), "{err}");
}
