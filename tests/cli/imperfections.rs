//! Imperfect vehicles and drivers (docs/format.md §7): the drivers' acceleration noise, the
//! actuator lag; what they show, that the seed fixes them, and the input they refuse.

use std::path::Path;

use serde_json::{json, Value};

use crate::common::{run_summary, stopgo, write_json};

fn shipped(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    serde_json::from_str(&std::fs::read_to_string(path).expect("shipped scenario")).expect("JSON")
}

fn late_amplitude(summary: &Value) -> f64 {
    summary["late_speed_amplitude_mps"]
        .as_f64()
        .expect("late amplitude")
}

/// Sugiyama et al. (2008): 22 drivers on a 230 m ring, nobody brakes on purpose, and a jam
/// forms anyway. Without noise the uniform flow of the shipped scenario stays uniform to
/// rounding (no disturbance, the exact equilibrium); with it, the stop-and-go wave grows
/// to speeds swinging by more than the mean speed, for every seed tried.
#[test]
fn noise_alone_forms_the_jam_on_sugiyamas_ring() {
    let dir = tempfile::tempdir().expect("tempdir");
    let noisy = shipped("ring-sugiyama-noise.json");
    assert!(noisy.get("disturbances").is_none());
    let mut quiet = noisy.clone();
    quiet["vehicles"][0]["model"]
        .as_object_mut()
        .expect("model")
        .remove("noise");
    let quiet = run_summary(&write_json(dir.path(), "quiet.json", &quiet), &[]);
    assert!(late_amplitude(&quiet) < 1e-9, "{quiet}");
    let v_star = quiet["equilibrium_speed_mps"].as_f64().expect("v*");
    for seed in ["1", "2", "3"] {
        let s = run_summary(
            &write_json(dir.path(), "noisy.json", &noisy),
            &["--seed", seed],
        );
        assert_eq!(s["collided"], false);
        assert!(late_amplitude(&s) > v_star, "seed {seed}: {s}");
    }
}

#[test]
fn the_seed_fixes_the_noise_and_another_seed_changes_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = shipped("ring-sugiyama-noise.json");
    scenario["time"]["duration_s"] = json!(30.0);
    let path = write_json(dir.path(), "s.json", &scenario);
    let csv = |seed: &str, name: &str| {
        let out_path = dir.path().join(name);
        let out = stopgo(&[
            "run",
            path.to_str().expect("path"),
            "--quiet",
            "--seed",
            seed,
            "--csv",
            out_path.to_str().expect("path"),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read(out_path).expect("csv")
    };
    let a = csv("5", "a.csv");
    assert_eq!(a, csv("5", "b.csv"));
    assert_ne!(a, csv("6", "c.csv"));
}

fn refused(scenario: &Value, field: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write_json(dir.path(), "bad.json", scenario);
    let out = stopgo(&["run", path.to_str().expect("path"), "--quiet"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(field), "{field} not named: {err}");
}

fn ring_with(group: Value) -> Value {
    json!({"format": 1, "name": "bad", "road": {"type": "ring", "length_m": 230.0},
           "vehicles": [group], "time": {"dt_s": 0.1, "duration_s": 1.0}})
}

fn idm(noise: Value) -> Value {
    json!({"type": "idm", "v0_mps": 30.0, "noise": noise})
}

#[test]
fn bad_imperfections_are_refused_naming_the_field() {
    let ou = |sd: f64, theta: f64| json!({"ou": {"sd_mps2": sd, "correlation_s": theta}});
    refused(
        &ring_with(json!({"type": "hdv", "count": 22, "actuator_lag_s": -0.1,
                          "model": {"type": "idm"}})),
        "vehicles[0].actuator_lag_s",
    );
    refused(
        &ring_with(json!({"type": "hdv", "count": 22, "model": idm(ou(0.0, 1.0))})),
        "vehicles[0].model.noise.ou.sd_mps2",
    );
    refused(
        &ring_with(json!({"type": "hdv", "count": 22, "model": idm(ou(0.1, -1.0))})),
        "vehicles[0].model.noise.ou.correlation_s",
    );
    refused(
        &ring_with(json!({"type": "hdv", "count": 22,
                          "model": idm(json!({"brownian": {"sd_mps2": 0.1}}))})),
        "vehicles[0].model.noise",
    );
    refused(
        &ring_with(
            json!({"type": "cav", "count": 22, "controller": {"type": "acc",
                          "noise": ou(0.1, 1.0)}}),
        ),
        "vehicles[0].controller",
    );
}

#[test]
fn the_schema_documents_the_imperfections() {
    let out = stopgo(&["schema"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for field in ["actuator_lag_s", "noise", "sd_mps2", "correlation_s"] {
        assert!(text.contains(field), "{field} missing from the schema");
    }
}

fn open_road_with(group: Value) -> Value {
    json!({"format": 1, "name": "bad", "equilibrium_speed_mps": 20.0,
           "leader": {"perturbation": []},
           "vehicles": [group], "time": {"dt_s": 0.1, "duration_s": 1.0}})
}

fn cacc_with(v2v: Value) -> Value {
    json!({"type": "cav", "count": 3, "v2v": v2v,
           "controller": {"type": "cacc", "kv": 0.6, "kp": 0.2, "ka": 0.8}})
}

#[test]
fn bad_v2v_links_are_refused_naming_the_field() {
    let ge = |p_gb: f64, loss_bad: f64| {
        json!({"rate_hz": 10, "loss": {"gilbert_elliott":
            {"p_good_to_bad": p_gb, "p_bad_to_good": 0.2, "loss_bad": loss_bad}}})
    };
    refused(
        &open_road_with(cacc_with(
            json!({"rate_hz": 10, "loss": {"bernoulli": {"p": 1.5}}}),
        )),
        "vehicles[0].v2v.loss.bernoulli.p",
    );
    refused(
        &open_road_with(cacc_with(ge(-0.1, 1.0))),
        "vehicles[0].v2v.loss.gilbert_elliott.p_good_to_bad",
    );
    refused(
        &open_road_with(cacc_with(ge(0.1, 1.01))),
        "vehicles[0].v2v.loss.gilbert_elliott.loss_bad",
    );
    refused(
        &open_road_with(cacc_with(json!({"rate_hz": 0}))),
        "vehicles[0].v2v.rate_hz",
    );
    refused(
        &open_road_with(cacc_with(json!({"rate_hz": 10, "timeout_s": -1}))),
        "vehicles[0].v2v.timeout_s",
    );
    refused(
        &open_road_with(json!({"type": "cav", "count": 3, "v2v": {"rate_hz": 10},
                               "controller": {"type": "acc", "kv": 0.6, "kp": 0.2}})),
        "vehicles[0].v2v",
    );
    refused(
        &open_road_with(json!({"type": "hdv", "count": 3, "v2v": {"rate_hz": 10},
                               "model": {"type": "idm"}})),
        "vehicles[0].v2v",
    );
}

/// The shipped V2V scenario: bursty loss makes the CACCs fall back to ACC now and then, the
/// summary counts it and the log has an event for every start and end.
#[test]
fn bursty_loss_makes_the_caccs_fall_back_and_the_log_says_when() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = shipped("cacc-v2v-loss.json");
    let path = write_json(dir.path(), "v2v.json", &scenario);
    let log = dir.path().join("run.mcap");
    let out = stopgo(&[
        "run",
        path.to_str().expect("path"),
        "--quiet",
        "--out",
        log.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = run_summary(&path, &[]);
    let fallbacks = summary["v2v_fallbacks"].as_u64().expect("v2v_fallbacks");
    assert!(fallbacks > 0, "{summary}");
    let per_vehicle: u64 = summary["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| v["v2v_fallbacks"].as_u64().expect("per vehicle"))
        .sum();
    assert_eq!(per_vehicle, fallbacks);
    let inspected = stopgo(&["inspect", log.to_str().expect("path"), "--json"]);
    assert!(
        inspected.status.success(),
        "{}",
        String::from_utf8_lossy(&inspected.stderr)
    );
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(text.contains("v2v_fallback_start"), "{text}");
    // Without the link the same platoon is the ideal CACC: no fallbacks reported at all.
    let mut ideal = scenario.clone();
    ideal["vehicles"][0]
        .as_object_mut()
        .expect("group")
        .remove("v2v");
    let ideal = run_summary(&write_json(dir.path(), "ideal.json", &ideal), &[]);
    assert!(ideal.get("v2v_fallbacks").is_none());
}

#[test]
fn the_schema_documents_the_v2v_link() {
    let out = stopgo(&["schema"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for field in [
        "v2v",
        "rate_hz",
        "timeout_s",
        "bernoulli",
        "gilbert_elliott",
        "p_good_to_bad",
        "loss_bad",
    ] {
        assert!(text.contains(field), "{field} missing from the schema");
    }
}

fn radar(filter: Value) -> Value {
    json!({"rate_hz": 10.0, "gap_sd_m": 0.5, "relative_speed_sd_mps": 0.25,
           "speed_sd_mps": 0.05, "filter": filter})
}

fn acc_with(perception: Value) -> Value {
    json!({"type": "cav", "count": 3, "perception": perception,
           "controller": {"type": "acc", "kv": 0.6, "kp": 0.2}})
}

#[test]
fn bad_perception_is_refused_naming_the_field() {
    let mut negative = radar(json!("none"));
    negative["gap_sd_m"] = json!(-0.1);
    refused(
        &open_road_with(acc_with(negative)),
        "vehicles[0].perception.gap_sd_m",
    );
    let mut negative = radar(json!("none"));
    negative["speed_sd_mps"] = json!(-1.0);
    refused(
        &open_road_with(acc_with(negative)),
        "vehicles[0].perception.speed_sd_mps",
    );
    for rate in [0.0, -10.0] {
        let mut r = radar(json!("none"));
        r["rate_hz"] = json!(rate);
        refused(
            &open_road_with(acc_with(r)),
            "vehicles[0].perception.rate_hz",
        );
    }
    for sd in [0.0, -1.0] {
        refused(
            &open_road_with(acc_with(radar(json!({"kalman": {"accel_sd_mps2": sd}})))),
            "vehicles[0].perception.filter.kalman.accel_sd_mps2",
        );
    }
    let mut exact = radar(json!({"kalman": {"accel_sd_mps2": 1.0}}));
    exact["relative_speed_sd_mps"] = json!(0.0);
    refused(
        &open_road_with(acc_with(exact)),
        "vehicles[0].perception.relative_speed_sd_mps",
    );
    refused(
        &open_road_with(acc_with(radar(json!("median")))),
        "vehicles[0].perception.filter",
    );
    refused(
        &open_road_with(
            json!({"type": "hdv", "count": 3, "perception": radar(json!("none")),
                               "model": {"type": "idm"}}),
        ),
        "vehicles[0].perception",
    );
}

#[test]
fn the_schema_documents_the_sensors() {
    let out = stopgo(&["schema"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for field in [
        "perception",
        "gap_sd_m",
        "relative_speed_sd_mps",
        "speed_sd_mps",
        "kalman",
        "accel_sd_mps2",
    ] {
        assert!(text.contains(field), "{field} missing from the schema");
    }
}

fn csv_of(scenario: &Value, dir: &Path, name: &str) -> Vec<u8> {
    let path = write_json(dir, &format!("{name}.json"), scenario);
    let out_path = dir.join(format!("{name}.csv"));
    let out = stopgo(&[
        "run",
        path.to_str().expect("path"),
        "--quiet",
        "--csv",
        out_path.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(out_path).expect("csv")
}

/// An exact sensor updated at every step boundary is what Euler's one evaluation per step
/// reads anyway: the same bytes as no sensor. RK4's inner stages read the value held from the
/// boundary instead of the current one, so there it differs (the hold is real).
#[test]
fn an_exact_sensor_at_the_step_rate_is_the_ideal_run_under_euler() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut scenario = shipped("cav-perception.json");
    scenario["time"]["duration_s"] = json!(40.0);
    let dt = scenario["time"]["dt_s"].as_f64().expect("dt");
    let mut ideal = scenario.clone();
    ideal["vehicles"][0]
        .as_object_mut()
        .expect("group")
        .remove("perception");
    scenario["vehicles"][0]["perception"] = json!({"rate_hz": 1.0 / dt});
    for (method, same) in [("euler", true), ("rk4", false)] {
        let (mut a, mut b) = (scenario.clone(), ideal.clone());
        a["time"]["method"] = json!(method);
        b["time"]["method"] = json!(method);
        let (a, b) = (
            csv_of(&a, dir.path(), &format!("exact-{method}")),
            csv_of(&b, dir.path(), &format!("ideal-{method}")),
        );
        assert_eq!(a == b, same, "{method}");
    }
}

/// Root mean square of vehicle `id`'s acceleration over t < `until_s`, from the CSV.
fn rms_accel(csv: &[u8], id: &str, until_s: f64) -> f64 {
    let text = String::from_utf8_lossy(csv);
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect("column");
    let (t, vehicle, a) = (col("t"), col("vehicle"), col("a"));
    let (mut sum, mut n) = (0.0, 0usize);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let time: f64 = f[t].parse().expect("t");
        if f[vehicle] == id && time < until_s {
            let x: f64 = f[a].parse().expect("a");
            sum += x * x;
            n += 1;
        }
    }
    (sum / n as f64).sqrt()
}

/// The shipped radar scenario with a leader at constant speed: every acceleration of the
/// first CAV is the sensors' noise fed through its ACC law a = kv·dv + kp·(h − λ2·v − λ3).
/// Unfiltered, an update's noise alone moves the command by a normal of sd
/// √((kv·σ_r)² + (kp·σ_g)² + (kp·λ2·σ_v)²) = √(0.15² + 0.1² + 0.01²) = 0.1806 m/s², and the
/// vehicle's response to earlier noise only adds to it (independent of the new noise). Over
/// 3000 updates the rms's relative sd is about 1.3 %: the lower bound is four of those. The
/// Kalman filter cuts it; the exact sensor leaves the equilibrium as it is without sensors
/// (its rounding residue, about 10⁻¹⁴ m/s², is in the ideal run too).
#[test]
fn the_kalman_filter_cuts_the_noise_the_radar_feeds_into_the_law() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut filtered = shipped("cav-perception.json");
    filtered["leader"]["perturbation"] = json!([]);
    filtered["time"]["duration_s"] = json!(300.0);
    let mut raw = filtered.clone();
    raw["vehicles"][0]["perception"]["filter"] = json!("none");
    let mut exact = filtered.clone();
    exact["vehicles"][0]["perception"] = json!({"rate_hz": 10.0});
    let rms = |s: &Value, name: &str| rms_accel(&csv_of(s, dir.path(), name), "1", 300.0);
    let (f, r, e) = (
        rms(&filtered, "filtered"),
        rms(&raw, "raw"),
        rms(&exact, "exact"),
    );
    let command_sd = (0.15f64.powi(2) + 0.1f64.powi(2) + 0.01f64.powi(2)).sqrt();
    assert!(e < 1e-12, "exact sensor {e}");
    assert!(
        (0.95 * command_sd..2.0 * command_sd).contains(&r),
        "unfiltered {r} vs {command_sd}"
    );
    assert!(f < 0.7 * r, "filtered {f} vs unfiltered {r}");
}
