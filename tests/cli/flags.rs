//! Flags as flags (issue 22): a negative or malformed number is one message naming the flag,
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
