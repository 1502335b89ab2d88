//! The run's summary end to end: computed on every integration step whatever
//! `record_every` (docs/model.md §6, docs/format.md §7), and equal to an independent recount of the
//! every-step trajectory: `stopgo metrics` on the CSV, and the CSV's own columns.

use std::path::Path;

use serde_json::{json, Value};

use crate::common::*;

/// A CAV and four delayed FVDM drivers behind a leader that brakes at 5 s for 3 s; spacing
/// bounds and TTC* = 4 s.
fn platoon(perturbation: Value, on_collision: &str, duration_s: f64) -> Value {
    json!({
        "format": 1, "name": "every-step", "seed": 3, "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": perturbation},
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5}},
            {"type": "hdv", "count": 4, "model": {"type": "fvdm",
                "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}},
                "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}},
                "tau_s": {"c_over_alpha": 0.04},
                "spacing_m": {"normal": {"mean": 30.125, "sd": 3.0}}}}
        ],
        "safety": {"ttc_threshold_s": 4.0, "spacing_min_m": 26.0, "spacing_max_m": 33.0},
        "on_collision": on_collision,
        "time": {"dt_s": 0.1, "duration_s": duration_s}
    })
}

/// Brakes hard enough to collide; the run stops there.
fn colliding() -> Value {
    platoon(
        json!([{"type": "brake", "decel_mps2": 6.0, "start_s": 5.0, "duration_s": 3.0}]),
        "stop",
        60.0,
    )
}

/// A sine (the amplitudes are its DFT bin) and a milder brake: close calls, no collision.
fn close_calls() -> Value {
    platoon(
        json!([{"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.3},
               {"type": "brake", "decel_mps2": 2.3, "start_s": 5.0, "duration_s": 3.0}]),
        "continue",
        // 613 steps: neither 7 nor 20 divides them.
        61.3,
    )
}

fn without_wall(mut v: Value) -> Value {
    let o = v.as_object_mut().expect("summary object");
    o.remove("wall_s");
    o.remove("vehicle_steps_per_s");
    v
}

/// The summary with `--record-every every`, and the CSV written alongside.
fn run(dir: &Path, scenario: &Path, every: u64) -> (Value, String) {
    let csv = dir.join(format!("every{every}.csv"));
    let sum = dir.join(format!("every{every}.json"));
    let out = stopgo(&[
        "run",
        scenario.to_str().expect("utf-8"),
        "--quiet",
        "--record-every",
        &every.to_string(),
        "--csv",
        csv.to_str().expect("utf-8"),
        "--summary",
        sum.to_str().expect("utf-8"),
    ]);
    assert!(
        out.status.success(),
        "stopgo run: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = serde_json::from_str(&std::fs::read_to_string(&sum).expect("summary"))
        .expect("summary JSON");
    (summary, csv.to_str().expect("utf-8").to_string())
}

/// One CSV row: t, vehicle, x, v, spacing, gap (NaN where empty).
struct Row {
    t: f64,
    vehicle: usize,
    x: f64,
    spacing: f64,
    gap: f64,
}

fn rows(csv: &str) -> Vec<Row> {
    let text = std::fs::read_to_string(csv).expect("csv");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,vehicle,kind,x,v,a,spacing,gap"),
        "header"
    );
    let num = |c: &str| {
        if c.is_empty() {
            f64::NAN
        } else {
            c.parse::<f64>().expect("number")
        }
    };
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            Row {
                t: num(c[0]),
                vehicle: c[1].parse().expect("id"),
                x: num(c[3]),
                spacing: num(c[6]),
                gap: num(c[7]),
            }
        })
        .collect()
}

/// The summary of `scenario` is the same with record_every 1, 7 and 20, and equals the
/// recount of its every-step CSV. `metrics_amplitude` tells `stopgo metrics` how the run
/// measures amplitudes.
fn check(scenario: &Value, metrics_amplitude: &[&str]) -> Value {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_json(dir.path(), "s.json", scenario);
    let (summary, csv) = run(dir.path(), &path, 1);
    let steps = summary["steps"].as_u64().expect("steps");
    // Neither 7 nor 20 divides the step count: the last step (a collision stop's) is
    // recorded by neither, so a summary of the recorded frames would miss it.
    assert!(steps % 7 != 0 && steps % 20 != 0, "steps {steps}");
    let reference = without_wall(summary.clone());
    for every in [7, 20] {
        let (thinned, _) = run(dir.path(), &path, every);
        assert_eq!(without_wall(thinned), reference, "record_every {every}");
    }

    // The CSV's own columns: every step, five followers behind the leader.
    let rows = rows(&csv);
    let n = 6;
    assert_eq!(rows.len() as u64, n * (steps + 1));
    let followers = || rows.iter().filter(|r| r.vehicle > 0);
    // Gaps from positions (lengths 5 m), independent of the summary's arithmetic.
    let min_gap_from_x = rows
        .chunks(n as usize)
        .flat_map(|step| step.windows(2).map(|p| p[0].x - p[1].x - 5.0))
        .fold(f64::INFINITY, f64::min);
    let min_gap = summary["min_gap_m"].as_f64().expect("min gap");
    assert!(
        (min_gap - min_gap_from_x).abs() < 1e-9,
        "{min_gap} against {min_gap_from_x}"
    );
    // Thinning the file would change the result: the recount has something to tell apart.
    let min_gap_every_20 = rows
        .chunks(n as usize)
        .step_by(20)
        .flatten()
        .filter(|r| r.vehicle > 0)
        .map(|r| r.gap)
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_gap_every_20 > min_gap,
        "{min_gap_every_20} vs {min_gap}"
    );
    for v in summary["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle"].as_u64().expect("id") as usize;
        let mine = || followers().filter(|r| r.vehicle == id);
        let lo = mine().map(|r| r.spacing).fold(f64::INFINITY, f64::min);
        let hi = mine().map(|r| r.spacing).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(v["min_spacing_m"].as_f64(), Some(lo), "vehicle {id}");
        assert_eq!(v["max_spacing_m"].as_f64(), Some(hi), "vehicle {id}");
    }
    // Collision onsets: each step where a follower's gap reaches ≤ 0 from > 0.
    let mut onsets: Vec<(f64, usize)> = Vec::new();
    for id in 1..n as usize {
        let mut touching = false;
        for r in followers().filter(|r| r.vehicle == id) {
            if r.gap <= 0.0 && !touching {
                onsets.push((r.t, id));
            }
            touching = r.gap <= 0.0;
        }
    }
    onsets.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let collisions: Vec<(f64, usize)> = summary["collisions"]
        .as_array()
        .expect("collisions")
        .iter()
        .map(|c| {
            (
                c["t_s"].as_f64().expect("t"),
                c["follower"].as_u64().expect("follower") as usize,
            )
        })
        .collect();
    assert_eq!(collisions, onsets);
    assert_eq!(summary["collided"], !onsets.is_empty());

    // `stopgo metrics` on the same file: the same safety accumulators fed from the file.
    let mut args = vec![
        "metrics",
        &csv,
        "--json",
        "--ttc-threshold",
        "4",
        "--spacing-min",
        "26",
        "--spacing-max",
        "33",
    ];
    args.extend_from_slice(metrics_amplitude);
    let recount = json_of(&stopgo(&args));
    for key in ["tet_s", "tit_s2", "min_ttc_s", "min_gap_m", "collided"] {
        assert_eq!(recount[key], summary[key], "{key}");
    }
    let theirs = recount["vehicles"].as_array().expect("vehicles");
    for v in summary["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle"].as_u64().expect("id");
        let t = theirs
            .iter()
            .find(|t| t["vehicle"] == id)
            .expect("same vehicle");
        for key in [
            "tet_s",
            "tit_s2",
            "min_ttc_s",
            "min_gap_m",
            "drac_max_mps2",
            "spacing_violations_s",
            "speed_amplitude_mps",
            "amplification",
        ] {
            assert_eq!(v[key], t[key], "vehicle {id}: {key}");
        }
    }
    summary
}

#[test]
fn a_collision_is_summarised_alike_whatever_record_every_and_as_its_csv_recounts() {
    let summary = check(&colliding(), &["--amplitude-start", "5"]);
    assert_eq!(summary["end"], "collision");
    assert_eq!(summary["amplitude_method"], "peak_to_peak");
    assert!(summary["min_gap_m"].as_f64().expect("min gap") <= 0.0);
    assert!(summary["tet_s"].as_f64().expect("TET") > 0.0);
}

#[test]
fn close_calls_are_summarised_alike_whatever_record_every_and_as_their_csv_recounts() {
    let summary = check(&close_calls(), &["--omega", "0.3"]);
    assert_eq!(summary["end"], "completed");
    assert_eq!(summary["collided"], false);
    assert_eq!(summary["amplitude_method"], "dft");
    assert!(summary["tet_s"].as_f64().expect("TET") > 0.0);
    let violations: f64 = summary["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| v["spacing_violations_s"].as_f64().expect("violations"))
        .sum();
    assert!(violations > 0.0);
}
