//! `stopgo metrics` end to end: files stopgo did not write, the JSON contract, the table,
//! bad input (exit 2 with the file and row), and the oracle's trajectory.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn stopgo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .output()
        .expect("run stopgo")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object().expect("object").keys().cloned().collect()
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// A "measured" file: ids 101 and 205, columns in another order, an extra column, CRLF
/// endings, a `length` column, no kind/a/spacing/gap. Δt = 1 s, TTC* = 3 s.
///
/// | t | x101 | v101 | x205 | v205 | spacing | gap (len101 = 4) | closing | TTC  | DRAC = c²/2g  |
/// |---|------|------|------|------|---------|------------------|---------|------|---------------|
/// | 0 | 100  | 10   | 85   | 12   | 15      | 11               | 2       | 5.5  | 4/22 = 0.1818 |
/// | 1 | 110  | 10   | 97   | 14   | 13      | 9                | 4       | 2.25 | 16/18 = 0.889 |
/// | 2 | 120  | 10   | 111  | 10   | 9       | 5                | 0       | —    | —             |
///
/// TET = 1 s (t = 1 only), TIT = (3 − 2.25)·1 = 0.75 s², min TTC 2.25 s, min gap 5 m; bounds
/// 10 ≤ h ≤ 14: 15 and 9 are outside, 2 s. Peak to peak: leader 0 (so no amplification),
/// follower (14 − 10)/2 = 2 m/s.
const MEASURED: &str = "vehicle,length,v,x,t,lane\r\n\
    101,4,10,100,0,1\r\n205,4.5,12,85,0,1\r\n\
    205,4.5,14,97,1,1\r\n101,4,10,110,1,1\r\n\
    101,4,10,120,2,1\r\n205,4.5,10,111,2,1\r\n";

#[test]
fn json_of_a_file_stopgo_did_not_write() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "measured.csv", MEASURED);
    let path = path.to_str().expect("utf-8 path");
    let out = stopgo(&[
        "metrics",
        path,
        "--json",
        "--spacing-min",
        "10",
        "--spacing-max",
        "14",
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON alone");
    assert_eq!(
        keys(&json),
        set(&[
            "ttc_threshold_s",
            "tet_s",
            "tit_s2",
            "min_ttc_s",
            "min_gap_m",
            "collided",
            "ring",
            "max_amplification",
            "max_amplification_vehicle",
            "string_stable",
            "vehicles"
        ])
    );
    assert_eq!(json["ttc_threshold_s"], 3.0);
    assert_eq!(json["tet_s"], 1.0);
    assert_eq!(json["tit_s2"], 0.75);
    assert_eq!(json["min_ttc_s"], 2.25);
    assert_eq!(json["min_gap_m"], 5.0);
    assert_eq!(json["collided"], false);
    // An open road (the first vehicle has no spacing): the leader did not swing, so there
    // is nothing to amplify against.
    assert_eq!(json["ring"], false);
    assert!(json["max_amplification"].is_null() && json["string_stable"].is_null());
    let vehicles = json["vehicles"].as_array().expect("vehicles");
    assert_eq!(vehicles.len(), 2);
    let vehicle_keys = set(&[
        "vehicle",
        "tet_s",
        "tit_s2",
        "min_ttc_s",
        "min_gap_m",
        "drac_max_mps2",
        "spacing_violations_s",
        "speed_amplitude_mps",
        "amplification",
    ]);
    for v in vehicles {
        assert_eq!(keys(v), vehicle_keys);
    }
    let (leader, follower) = (&vehicles[0], &vehicles[1]);
    assert_eq!(leader["vehicle"], 101);
    assert!(leader["min_ttc_s"].is_null() && leader["min_gap_m"].is_null());
    assert!(leader["drac_max_mps2"].is_null());
    assert_eq!(leader["speed_amplitude_mps"], 0.0);
    assert!(leader["amplification"].is_null());
    assert_eq!(follower["vehicle"], 205);
    assert_eq!(follower["tet_s"], 1.0);
    assert_eq!(follower["tit_s2"], 0.75);
    assert_eq!(follower["min_ttc_s"], 2.25);
    assert_eq!(follower["min_gap_m"], 5.0);
    let drac = follower["drac_max_mps2"].as_f64().expect("drac");
    assert!((drac - 16.0 / 18.0).abs() < 1e-15);
    assert_eq!(follower["spacing_violations_s"], 2.0);
    assert_eq!(follower["speed_amplitude_mps"], 2.0);
    // A threshold of 2 s leaves no exposure: TTC ≥ 2.25 s.
    let out = stopgo(&["metrics", path, "--json", "--ttc-threshold", "2"]);
    let json: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["tet_s"], 0.0);
    assert_eq!(json["ttc_threshold_s"], 2.0);
}

#[test]
fn table_is_aligned_and_has_units() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "measured.csv", MEASURED);
    let out = stopgo(&["metrics", path.to_str().expect("path")]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let header = text
        .lines()
        .find(|l| l.contains("TET [s]"))
        .expect("table header");
    for unit in [
        "TIT [s^2]",
        "min TTC [s]",
        "min gap [m]",
        "max DRAC [m/s^2]",
        "amplitude [m/s]",
    ] {
        assert!(header.contains(unit), "{header}");
    }
    // Every row of the table is as wide as the header.
    let start = text.lines().position(|l| l == header).expect("header line");
    let rows: Vec<&str> = text
        .lines()
        .skip(start)
        .take_while(|l| !l.is_empty())
        .collect();
    assert_eq!(rows.len(), 5, "{text}"); // header, 2 vehicles, rule, platoon
    assert!(
        rows.iter()
            .all(|r| r.chars().count() == header.chars().count()),
        "{text}"
    );
    assert!(rows[2].trim_start().starts_with("205"));
    assert!(text.contains("collided: no"));
}

/// Each bad file: exit 2, nothing on stdout, one message naming the file and the line.
#[test]
fn bad_csv_exits_2_with_the_row() {
    let cases = [
        ("missing_column.csv", "t,vehicle,x\n0,0,1\n", "line 1"),
        (
            "non_numeric.csv",
            "t,vehicle,x,v\n0,0,100,20\n0,1,70,fast\n",
            "line 3",
        ),
        (
            "unsorted.csv",
            "t,vehicle,x,v\n0,0,100,20\n1,0,120,20\n0.5,0,110,20\n",
            "line 4",
        ),
        (
            "missing_vehicle.csv",
            "t,vehicle,x,v\n0,0,100,20\n0,1,70,20\n1,0,120,20\n2,0,140,20\n2,1,110,20\n",
            "line 4",
        ),
        (
            "non_uniform.csv",
            "t,vehicle,x,v\n0,0,1,1\n0.1,0,2,1\n0.3,0,3,1\n",
            "line 4",
        ),
    ];
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, text, line) in cases {
        let path = write(dir.path(), name, text);
        let out = stopgo(&["metrics", path.to_str().expect("path"), "--json"]);
        assert_eq!(out.status.code(), Some(2), "{name}");
        assert!(
            out.stdout.is_empty(),
            "{name}: stdout {:?}",
            String::from_utf8_lossy(&out.stdout)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(name) && err.contains(line), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    }
    let out = stopgo(&["metrics", "/nonexistent/trajectory.csv"]);
    assert_eq!(out.status.code(), Some(2));
    let out = stopgo(&["metrics", "x.csv", "--ttc-threshold", "abc"]);
    assert_eq!(out.status.code(), Some(2));
    let path = write(dir.path(), "ok.csv", MEASURED);
    let out = stopgo(&[
        "metrics",
        path.to_str().expect("path"),
        "--ttc-threshold",
        "-1",
    ]);
    assert_eq!(out.status.code(), Some(2));
}

/// `stopgo metrics --json` of `text` written to a file, with `extra` arguments; its JSON.
fn metrics_json(dir: &Path, name: &str, text: &str, extra: &[&str]) -> Value {
    let path = write(dir, name, text);
    let mut args = vec!["metrics", path.to_str().expect("path"), "--json"];
    args.extend_from_slice(extra);
    let out = stopgo(&args);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn quoted_fields_are_read() {
    // MEASURED with quoted cells: a lane name holding the delimiter, a quote and a line
    // break, quoted numbers and a quoted header name. Same metrics (TET 1 s, TIT 0.75 s²).
    let quoted = "vehicle,length,v,\"x\",t,lane\r\n\
        101,4,10,100,0,\"1, left\"\r\n205,4.5,12,85,0,\"a \"\"b\"\"\nc\"\r\n\
        205,4.5,\"14\",97,1,1\r\n101,4,10,110,1,1\r\n\
        101,4,10,\"120\",2,1\r\n205,4.5,10,111,2,1\r\n";
    let dir = tempfile::tempdir().expect("tempdir");
    let plain = metrics_json(dir.path(), "plain.csv", MEASURED, &[]);
    let json = metrics_json(dir.path(), "quoted.csv", quoted, &[]);
    assert_eq!(json, plain);
    assert_eq!(json["tet_s"], 1.0);
    assert_eq!(json["tit_s2"], 0.75);
    // A line after the quoted line break is counted: the bad speed is on line 5.
    let bad = quoted.replace("\"14\"", "fast");
    let path = write(dir.path(), "bad.csv", &bad);
    let out = stopgo(&["metrics", path.to_str().expect("path")]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 5") && err.contains("`v`"), "{err}");
}

#[test]
fn semicolon_and_tab_delimiters() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plain = metrics_json(dir.path(), "plain.csv", MEASURED, &[]);
    assert_eq!(plain["min_ttc_s"], 2.25);
    // A ';' file may hold commas in its cells.
    let semi = MEASURED
        .replace(',', ";")
        .replace(";1\r\n", ";lane 1, left\r\n");
    assert_eq!(
        metrics_json(dir.path(), "semi.csv", &semi, &["--delimiter", ";"]),
        plain
    );
    let tabs = MEASURED.replace(',', "\t");
    for spelling in ["tab", "TAB", "\\t", "\t"] {
        assert_eq!(
            metrics_json(dir.path(), "tabs.csv", &tabs, &["--delimiter", spelling]),
            plain,
            "{spelling:?}"
        );
    }
    // Read with the default comma, the ';' file has no `t` column: bad input, line 1.
    let path = write(dir.path(), "semi.csv", &semi);
    let out = stopgo(&["metrics", path.to_str().expect("path"), "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 1") && err.contains("semi.csv"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_delimiter_exits_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "ok.csv", MEASURED);
    for (bad, why) in [
        ("ab", "not one character"),
        ("", "not one character"),
        ("é", "not an ASCII character"),
        ("\"", "quote"),
        ("x", "numbers and column names"),
        ("5", "numbers and column names"),
        (".", "numbers and column names"),
        ("\n", "ends lines"),
    ] {
        let out = stopgo(&[
            "metrics",
            path.to_str().expect("path"),
            "--json",
            "--delimiter",
            bad,
        ]);
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(out.stdout.is_empty(), "{bad:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--delimiter") && err.contains(why),
            "{bad:?}: {err}"
        );
    }
}

/// The oracle's trajectory written as a plain CSV: `--omega 0.2` gives the stored amplitudes
/// (default window: the last 10 of the 40 periods, as the oracle measured).
#[test]
fn reference_trajectory_amplitudes() {
    let r = stopgo_testdata::reference("td_hdv_het_delay_w0.2.json");
    let tr = &r["trajectory"];
    let f = |v: &Value| -> Vec<f64> {
        v.as_array()
            .expect("array")
            .iter()
            .map(|x| x.as_f64().expect("num"))
            .collect()
    };
    let v_star = r["v_star"].as_f64().expect("v*");
    let t = f(&tr["t"]);
    let mut u = vec![f(&tr["leader_u"])];
    let mut xi = vec![f(&tr["leader_xi"])];
    u.extend(tr["u"].as_array().expect("u").iter().map(f));
    xi.extend(tr["xi"].as_array().expect("xi").iter().map(f));
    let x0 = f(&tr["x_initial"]);
    let mut csv = String::from("t,vehicle,kind,x,v,a,spacing,gap\n");
    for (k, tk) in t.iter().enumerate() {
        for i in 0..u.len() {
            let kind = if i == 0 { "leader" } else { "hdv" };
            let x = x0[i] + v_star * tk + xi[i][k];
            // spacing/gap left empty: the reader computes them from x.
            csv.push_str(&format!("{tk},{i},{kind},{x},{},,,\n", v_star + u[i][k]));
        }
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let file = write(dir.path(), "reference.csv", &csv);
    let out = stopgo(&[
        "metrics",
        file.to_str().expect("path"),
        "--omega",
        "0.2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let stored = r["results"]
        .as_array()
        .expect("results")
        .iter()
        .find(|e| e["A"] == 0.1)
        .map(|e| f(&e["amp"]))
        .expect("A = 0.1");
    for (i, v) in json["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .enumerate()
    {
        let got = v["speed_amplitude_mps"].as_f64().expect("amplitude");
        assert!(
            (got - stored[i]).abs() / stored[i] < 1e-9,
            "vehicle {i}: {got} vs {}",
            stored[i]
        );
        let ratio = v["amplification"].as_f64().expect("amplification");
        assert!((ratio - stored[i] / stored[0]).abs() / ratio < 1e-9);
    }
}

/// `run`'s summary and `metrics --json` on that run's own CSV give the same verdict: the
/// same rule (stopgo_metrics), the same amplitudes (the CSV records every step, as the
/// summary sees them). Sugiyama's ring (no leader: amplification over half |accel| x
/// duration of its disturbance, 0.5 x 2 m/s² x 1 s = 1 m/s) and an open-road braking platoon.
#[test]
fn metrics_of_a_runs_csv_agree_with_its_summary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (scenario, extra) in [
        ("ring-sugiyama.json", &["--ring-reference", "1"][..]),
        ("platoon-brake.json", &[][..]),
    ] {
        let csv = dir.path().join(format!("{scenario}.csv"));
        let summary = dir.path().join(format!("{scenario}.summary.json"));
        let path = root.join("scenarios").join(scenario);
        let out = stopgo(&[
            "run",
            path.to_str().expect("path"),
            "--quiet",
            "--csv",
            csv.to_str().expect("path"),
            "--summary",
            summary.to_str().expect("path"),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let run: Value =
            serde_json::from_slice(&std::fs::read(&summary).expect("summary")).expect("JSON");
        let mut args = vec!["metrics", csv.to_str().expect("path"), "--json"];
        args.extend_from_slice(extra);
        let out = stopgo(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let metrics: Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let ring = scenario.starts_with("ring");
        assert_eq!(metrics["ring"], ring, "{scenario}");
        assert_eq!(metrics["string_stable"], run["string_stable"], "{scenario}");
        assert_eq!(
            metrics["max_amplification"], run["max_amplification"],
            "{scenario}"
        );
        let worst = run["vehicles"]
            .as_array()
            .expect("vehicles")
            .iter()
            .filter(|v| v["amplification"].is_number())
            .max_by(|a, b| {
                let (a, b) = (&a["amplification"], &b["amplification"]);
                a.as_f64().unwrap().total_cmp(&b.as_f64().unwrap())
            })
            .expect("amplifications");
        assert_eq!(
            metrics["max_amplification_vehicle"], worst["vehicle"],
            "{scenario}"
        );
        assert_eq!(metrics["tet_s"], run["tet_s"], "{scenario}");
        // Sugiyama's ring is string unstable (its wave grows to several times the dip),
        // the braking platoon stable.
        assert_eq!(run["string_stable"], !ring, "{scenario}");
        if ring {
            assert!(run["max_amplification"].as_f64().expect("amplification") > 2.0);
            // Without the reference the ring has no verdict, never a leader's "yes".
            let out = stopgo(&["metrics", csv.to_str().expect("path"), "--json"]);
            let bare: Value = serde_json::from_slice(&out.stdout).expect("JSON");
            assert!(bare["string_stable"].is_null() && bare["max_amplification"].is_null());
        } else {
            let out = stopgo(&[
                "metrics",
                csv.to_str().expect("path"),
                "--ring-reference",
                "1",
            ]);
            assert_eq!(out.status.code(), Some(2));
            assert!(String::from_utf8_lossy(&out.stderr).contains("open road"));
        }
    }
}
