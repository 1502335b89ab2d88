//! Flags as flags: a negative or malformed number is one message naming the flag,
//! exit 2, whether given as `--flag -1` or `--flag=-1`, in every command.

use std::path::Path;

use crate::common::*;

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
        .display()
        .to_string()
}

/// `args` is refused with exit 2 and one line `stopgo: <flag> ...` holding `words`.
fn refused(args: &[&str], flag: &str, words: &str) {
    let out = stopgo(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {err}");
    assert!(
        lines[0].starts_with(&format!("stopgo: {flag} ")) && lines[0].contains(words),
        "{args:?}: {err}"
    );
    assert!(
        !err.contains("'--") && !err.contains("scenario"),
        "{args:?}: {err}"
    );
}

#[test]
fn negative_numbers_are_bad_values_of_their_flag() {
    let ring = scenario("ring-sugiyama.json");
    let r = ring.as_str();
    refused(
        &["run", r, "--dt", "-0.1"],
        "--dt",
        "must be a step > 0 s, got -0.1",
    );
    refused(
        &["run", r, "--dt=-0.1"],
        "--dt",
        "must be a step > 0 s, got -0.1",
    );
    refused(&["run", r, "--dt", "0"], "--dt", "got 0");
    refused(&["run", r, "--dt", "nan"], "--dt", "got NaN");
    refused(
        &["run", r, "--duration", "-5"],
        "--duration",
        "> 0 s, got -5",
    );
    refused(&["run", r, "--duration=inf"], "--duration", "got inf");
    refused(&["run", r, "--record-every", "-1"], "--record-every", "≥ 1");
    refused(&["run", r, "--seed", "-1"], "--seed", "whole number");
    refused(
        &["run", r, "--seeds", "1:3", "--threads", "-2"],
        "--threads",
        "≥ 1",
    );
    refused(&["analyze", r, "--seed=-3"], "--seed", "whole number");
    refused(&["validate", r, "--periods", "-9"], "--periods", "≥ 1");
    refused(&["optimize", r, "--seed", "-1"], "--seed", "whole number");
    refused(&["sweep", "x.json", "--threads", "-1"], "--threads", "≥ 1");
    refused(
        &["metrics", "x.csv", "--ttc-threshold", "-1"],
        "--ttc-threshold",
        "> 0 s",
    );
    refused(
        &["metrics", "x.csv", "--omega", "-0.2"],
        "--omega",
        "> 0 rad/s",
    );
    refused(
        &["metrics", "x.csv", "--amplitude-start", "-4"],
        "--amplitude-start",
        "≥ 0 s",
    );
    refused(
        &["metrics", "x.csv", "--ring-reference", "-1"],
        "--ring-reference",
        "positive speed",
    );
    refused(
        &["metrics", "x.csv", "--spacing-min", "x"],
        "--spacing-min",
        "'x'",
    );
    for (flag, value) in [
        ("--width", "-3"),
        ("--height", "0"),
        ("--ring-length", "-5"),
        ("--max-vehicles", "-1"),
        ("--levels", "-4"),
        ("--speed-min", "inf"),
    ] {
        refused(
            &["plot", "trajectory", "x.csv", "--out", "x.svg", flag, value],
            flag,
            value.trim_start_matches('-'),
        );
    }
}

#[test]
fn negative_numbers_where_the_sign_is_allowed_are_taken() {
    // A spacing bound or a time window may be negative: taken as values, not as flags.
    let out = stopgo(&["metrics", "/nonexistent.csv", "--spacing-min", "-1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("nonexistent.csv"), "{err}");
}

/// `args` is refused with exit 2 naming `--out`/`flag`, the file and the accepted extensions.
fn refused_out(args: &[&str], flag: &str, file: &str, accepted: &str) {
    let out = stopgo(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.contains(&format!("{flag} {file}")) && err.contains(accepted),
        "{args:?}: {err}"
    );
}

/// A summary without its wall-clock fields, which differ from run to run.
fn untimed(mut v: serde_json::Value) -> serde_json::Value {
    if let Some(m) = v.as_object_mut() {
        m.remove("wall_s");
        m.remove("vehicle_steps_per_s");
    }
    v
}

#[test]
fn run_out_follows_the_extension() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = |name: &str| dir.path().join(name).display().to_string();
    let brake = scenario("platoon-brake.json");
    let short = ["--quiet", "--duration", "5"];
    let with = |extra: &[&str]| {
        let mut args = vec!["run", brake.as_str()];
        args.extend_from_slice(&short);
        args.extend_from_slice(extra);
        stopgo(&args)
    };
    let stdout_summary = untimed(json_of(&with(&[])));

    let (mcap, csv, json) = (d("log.MCAP"), d("traj.Csv"), d("sum.json"));
    let out = with(&["--out", &mcap]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&mcap).expect("mcap written");
    assert_eq!(
        &bytes[..8],
        b"\x89MCAP0\r\n",
        "an MCAP file starts with its magic"
    );

    let out = with(&["--out", &csv]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("csv written");
    assert!(
        text.starts_with("t,vehicle,"),
        "{}",
        &text[..40.min(text.len())]
    );

    let out = with(&["--out", &json]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).expect("json written")).expect("JSON");
    assert_eq!(
        untimed(written),
        stdout_summary,
        "--out FILE.json is the summary"
    );

    let accepted = ".mcap, .csv, .json";
    for name in ["run.txt", "run", "run.mcap.bak"] {
        let target = d(name);
        let mut args = vec!["run", brake.as_str()];
        args.extend_from_slice(&short);
        args.extend(["--out", &target]);
        refused_out(&args, "--out", &target, accepted);
        assert!(!Path::new(&target).exists());
    }
    let (a, b) = (d("a.csv"), d("b.csv"));
    let out = with(&["--out", &a, "--csv", &b]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("same output"));
    assert!(!Path::new(&a).exists() && !Path::new(&b).exists());
}

#[test]
fn run_seeds_out_is_the_ensemble_summary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let brake = scenario("platoon-brake.json");
    let file = dir.path().join("ens.json").display().to_string();
    let base = [
        "run",
        brake.as_str(),
        "--quiet",
        "--duration",
        "5",
        "--seeds",
        "1:3",
    ];
    let mut args = base.to_vec();
    args.extend(["--out", &file]);
    let out = stopgo(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stdout.is_empty());
    let written: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&file).expect("written")).expect("JSON");
    assert_eq!(written, json_of(&stopgo(&base)));
    assert_eq!(written["runs"].as_array().map(Vec::len), Some(2));
    let mcap = dir.path().join("ens.mcap").display().to_string();
    let mut args = base.to_vec();
    args.extend(["--out", &mcap]);
    refused_out(&args, "--out", &mcap, ".json");
}

#[test]
fn plot_and_sweep_out_follow_the_extension() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = |name: &str| dir.path().join(name).display().to_string();
    let csv = d("traj.csv");
    let brake = scenario("platoon-brake.json");
    let out = stopgo(&["run", &brake, "--quiet", "--duration", "5", "--csv", &csv]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = d("t.PNG");
    let out = stopgo(&["plot", "trajectory", &csv, "--out", &png]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        &std::fs::read(&png).expect("png")[..8],
        b"\x89PNG\r\n\x1a\n"
    );
    let svg = d("t.Svg");
    let out = stopgo(&["plot", "heatmap", &csv, "--out", &svg]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg"));
    for name in ["t.jpg", "t"] {
        let target = d(name);
        refused_out(
            &["plot", "trajectory", &csv, "--out", &target],
            "--out",
            &target,
            ".svg, .png",
        );
        assert!(!Path::new(&target).exists());
    }
    let sweep = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/sweeps")
        .read_dir()
        .expect("sweeps")
        .map(|e| e.expect("entry").path())
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .expect("a shipped sweep")
        .display()
        .to_string();
    let target = d("rows.tsv");
    refused_out(
        &["sweep", &sweep, "--out", &target],
        "--out",
        &target,
        ".csv",
    );
    refused_out(
        &["sweep", "--merge", &csv, "--out", &target],
        "--out",
        &target,
        ".csv",
    );
    assert!(!Path::new(&target).exists());
}

#[test]
fn json_flag_and_a_pipe_give_the_same_json() {
    let dir = tempfile::tempdir().expect("tempdir");
    let brake = scenario("platoon-brake.json");
    let base = ["run", brake.as_str(), "--quiet", "--duration", "5"];
    // The tests' stdout is a pipe: the JSON without --json too.
    let piped = untimed(json_of(&stopgo(&base)));
    let mut args = base.to_vec();
    args.push("--json");
    let flagged = untimed(json_of(&stopgo(&args)));
    assert_eq!(piped, flagged);
    // With an output file the pipe gets nothing, unless --json asks for it.
    let csv = dir.path().join("t.csv").display().to_string();
    let mut args = base.to_vec();
    args.extend(["--csv", &csv]);
    let out = stopgo(&args);
    assert!(out.status.success() && out.stdout.is_empty());
    let csv2 = dir.path().join("t2.csv").display().to_string();
    let mut args = base.to_vec();
    args.extend(["--csv", &csv2, "--json"]);
    assert_eq!(untimed(json_of(&stopgo(&args))), piped);
    assert!(Path::new(&csv2).exists());
}

#[test]
fn a_step_too_coarse_for_the_scenario_is_warned_about() {
    let ring = scenario("ring-sugiyama.json");
    // Three-step ring: the 1 s disturbance falls inside one 100 s step.
    let out = stopgo(&["run", &ring, "--dt", "100", "--duration", "300"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("stopgo: warning: dt = 100 s is longer than disturbances[0].duration_s (1 s)"),
        "{err}"
    );
    assert!(err.contains("is 3 steps, fewer than 10"), "{err}");
    let _ = json_of(&out); // the summary is still there
                           // --quiet: no notes, no warnings.
    let out = stopgo(&["run", &ring, "--dt", "100", "--duration", "300", "--quiet"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
    // The shipped step warns of nothing.
    let out = stopgo(&["run", &ring, "--duration", "20"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
    // A step longer than the shortest reaction delay, which the summary lists per driver.
    let het = scenario("paper-het-delay.json");
    let summary = json_of(&stopgo(&["run", &het, "--quiet", "--duration", "1"]));
    let (tau_s, vehicle) = summary["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .filter_map(|v| Some((v["tau_s"].as_f64()?, v["vehicle"].as_u64()?)))
        .fold((f64::INFINITY, 0), |m, x| if x.0 < m.0 { x } else { m });
    let out = stopgo(&["run", &het, "--dt", "1", "--duration", "30"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!(
            "dt = 1 s is longer than the shortest reaction/communication delay, {tau_s} s \
             (vehicle {vehicle}): the delay is rounded or interpolated within one step"
        )),
        "{err}"
    );
    let out = stopgo(&["run", &het, "--dt", "0.8", "--duration", "30"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("delay is rounded"));
}

#[test]
fn a_sweep_file_given_to_run_points_to_sweep() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sweeps/penetration.json");
    let out = stopgo(&["run", file.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("sweep file") && err.contains("stopgo sweep"),
        "{err}"
    );
}

#[test]
fn metrics_help_has_examples_and_exit_status() {
    let out = stopgo(&["metrics", "--help"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Examples:") && text.contains("Exit status"),
        "{text}"
    );
}

#[test]
fn a_count_written_as_text_is_asked_for_as_a_whole_number() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/platoon-brake.json");
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(base).expect("scenario")).expect("json");
    s["vehicles"][0]["count"] = serde_json::json!("22");
    let path = write_json(dir.path(), "count.json", &s);
    let out = stopgo(&["run", path.to_str().expect("utf-8")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("vehicles[0].count") && err.contains("whole number") && !err.contains("usize"),
        "{err}"
    );
}
