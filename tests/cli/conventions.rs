//! One convention everywhere: value names with units, `-o` for every
//! `--out`, pretty JSON from every `--json`, one wording for a missing output folder.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::common::{stopgo, write_json};

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/bad-input")
        .join(name)
}

fn valid() -> Value {
    let text = std::fs::read_to_string(corpus("valid.json")).expect("valid.json");
    serde_json::from_str(&text).expect("JSON")
}

fn help(command: &str) -> String {
    let mut args: Vec<&str> = command.split(' ').collect();
    args.push("--help");
    let out = stopgo(&args);
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn numeric_flags_name_their_unit() {
    for (command, shown) in [
        ("metrics", "--ttc-threshold <S>"),
        ("metrics", "--length-m <M>"),
        ("metrics", "--ring-reference <M_PER_S>"),
        ("validate", "--amplitude <M_PER_S>"),
        ("validate", "--omega <RAD_PER_S>"),
        ("run", "--dt <S>"),
        ("plot trajectory", "--speed-min <M_PER_S>"),
        ("plot heatmap", "--speed-max <M_PER_S>"),
    ] {
        assert!(help(command).contains(shown), "{command}: {shown}");
    }
    assert!(!help("metrics").contains("<TTC_THRESHOLD>"));
    assert!(!help("validate").contains("<MPS>"));
    assert!(!help("plot heatmap").contains("<MPS>"));
}

#[test]
fn every_command_with_out_takes_o() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write_json(dir.path(), "s.json", &valid());
    let csv = dir.path().join("run.csv");
    let out = stopgo(&[
        "run",
        scenario.to_str().expect("path"),
        "--quiet",
        "-o",
        csv.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&csv)
        .expect("csv")
        .starts_with("t,vehicle"));
    let sweep = write_json(
        dir.path(),
        "sweep.json",
        &json!({"format": 1, "scenario": valid(), "axes": [{"pointer": "/seed", "range": [0, 2]}]}),
    );
    let rows = dir.path().join("sweep.csv");
    let out = stopgo(&[
        "sweep",
        sweep.to_str().expect("path"),
        "--quiet",
        "-o",
        rows.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&rows)
            .expect("rows")
            .lines()
            .count(),
        3
    );
    for command in ["run", "sweep"] {
        assert!(help(command).contains("-o, --out"), "{command}");
    }
    let plot = stopgo(&["plot", "trajectory", "--help"]);
    assert!(String::from_utf8_lossy(&plot.stdout).contains("-o, --out"));
}

#[test]
fn every_json_is_pretty_printed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write_json(dir.path(), "s.json", &valid());
    let s = scenario.to_str().expect("path");
    let cav = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/paper-homo-nodelay.json")
        .display()
        .to_string();
    for args in [
        vec!["run", s, "--json", "--quiet"],
        vec!["analyze", s, "--json"],
        vec!["analyze", s, "--json", "--seeds", "1:3"],
        vec![
            "optimize", &cav, "--json", "--quiet", "--k1", "0:0.1:2", "--k2", "0:1:2", "--k3",
            "0:1:2",
        ],
        vec!["validate", s, "--json"],
    ] {
        let out = stopgo(&args);
        let text = String::from_utf8_lossy(&out.stdout);
        // Some of these exit 1 on a verdict; the document is still written.
        let value: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{args:?}: {e}"));
        assert!(value.is_object(), "{args:?}");
        assert!(
            text.starts_with("{\n  \""),
            "{args:?}: {}",
            &text[..text.len().min(80)]
        );
        assert!(text.ends_with("}\n"), "{args:?}");
    }
}

#[test]
fn a_missing_output_folder_has_one_wording() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write_json(dir.path(), "s.json", &valid());
    let sweep = write_json(
        dir.path(),
        "sweep.json",
        &json!({"format": 1, "scenario": valid(), "axes": [{"pointer": "/seed", "range": [0, 1]}]}),
    );
    let missing = dir.path().join("nodir");
    let target = |name: &str| missing.join(name).display().to_string();
    let expected = format!("folder {} does not exist", missing.display());
    for args in [
        vec![
            "run".to_owned(),
            scenario.display().to_string(),
            "--quiet".into(),
            "--csv".into(),
            target("a.csv"),
        ],
        vec![
            "sweep".to_owned(),
            sweep.display().to_string(),
            "--quiet".into(),
            "--out".into(),
            target("a.csv"),
        ],
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = stopgo(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&expected), "{args:?}: {err}");
        assert!(!err.contains("its folder"), "{args:?}: {err}");
    }
}
