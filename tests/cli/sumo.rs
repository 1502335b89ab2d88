//! `stopgo metrics` on what SUMO users have: FCD XML, `;`-separated CSV with SUMO's column
//! names and string ids. The truth is SUMO's own SSM device (reference/sumo-ssm/, made by
//! tools/sumo-ssm/ssm_case.py), or numbers worked out by hand.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;
use stopgo_testdata::{reference, reference_path};

use crate::common::{json_of, stopgo};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// TET counts samples of Δt, so it must agree exactly; TTC and TIT are computed from the
/// FCD's positions and speeds printed with 6 decimals, which SSM had unrounded: they agree
/// to that rounding (relative 1e-5 at the smallest TTC, 1 s).
fn assert_matches_ssm(ours: &Value, truth: &Value) {
    let rel = 1e-5;
    let close = |a: f64, b: f64, tol: f64, what: &str| {
        assert!(
            (a - b).abs() <= tol * b.abs().max(1.0),
            "{what}: stopgo {a}, SSM {b}"
        );
    };
    close(num(&ours["tet_s"]), num(&truth["tet_s"]), 1e-9, "TET");
    close(num(&ours["tit_s2"]), num(&truth["tit_s2"]), rel, "TIT");
    close(
        num(&ours["min_ttc_s"]),
        num(&truth["min_ttc_s"]),
        rel,
        "min TTC",
    );
    assert!(num(&truth["tet_s"]) > 0.0, "the case has conflicts");
    assert_eq!(ours["collided"], false);
    let vehicles = ours["vehicles"].as_array().expect("vehicles");
    assert_eq!(vehicles.len() as f64, num(&truth["vehicle_count"]));
    for v in vehicles {
        let name = v["name"].as_str().expect("FCD ids are names");
        match truth["vehicles"].get(name) {
            Some(t) => {
                close(num(&v["tet_s"]), num(&t["tet_s"]), 1e-9, name);
                close(num(&v["tit_s2"]), num(&t["tit_s2"]), rel, name);
                close(num(&v["min_ttc_s"]), num(&t["min_ttc_s"]), rel, name);
            }
            // SSM logs no TTC for the leader, nor for a follower that never closed in.
            None => {
                assert_eq!(num(&v["tet_s"]), 0.0, "{name}");
                assert!(v["min_ttc_s"].is_null(), "{name}: {v}");
            }
        }
    }
}

#[test]
fn a_sumo_fcd_file_gives_the_tet_tit_and_min_ttc_of_sumos_ssm_device() {
    let truth = reference("sumo-ssm/ssm-truth.json");
    let fcd = reference_path("sumo-ssm/platoon.fcd.xml");
    let vtypes = reference_path("sumo-ssm/platoon.rou.xml");
    let out = stopgo(&[
        "metrics",
        fcd.to_str().expect("path"),
        "--vtypes",
        vtypes.to_str().expect("path"),
        "--ttc-threshold",
        &truth["threshold_s"].to_string(),
        "--json",
    ]);
    let ours = json_of(&out);
    assert_matches_ssm(&ours, &truth);
    // Front to back by position, whatever the ids say.
    let names: Vec<&str> = ours["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| v["name"].as_str().expect("name"))
        .collect();
    assert_eq!(names, ["veh0", "veh1", "veh2", "veh3"]);
    // The table names them too, and says how spacing was found.
    let table = stopgo(&["metrics", fcd.to_str().expect("path")]);
    assert!(table.status.success());
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("veh3") && text.contains("SUMO FCD"), "{text}");
}

#[test]
fn sumo_run_live_matches_its_ssm_device_or_skips() {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/sumo-ssm/ssm_case.py");
    let probe = Command::new("python3")
        .args([
            "-c",
            "import shutil, sys\ntry:\n import sumo\nexcept ImportError:\n sys.exit(0 if shutil.which('sumo') else 3)",
        ])
        .status();
    if !matches!(probe, Ok(s) if s.success()) {
        eprintln!("skipped: SUMO is not installed (pip install eclipse-sumo)");
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let out = Command::new("python3")
        .arg(&script)
        .args(["--out", dir.path().to_str().expect("path")])
        .args([
            "--vehicles",
            "10",
            "--step-length-s",
            "0.1",
            "--duration-s",
            "30",
        ])
        .args(["--stopgo", env!("CARGO_BIN_EXE_stopgo")])
        .output()
        .expect("run python3");
    match out.status.code() {
        Some(3) => {
            eprintln!("skipped: ssm_case.py found no SUMO");
            return;
        }
        Some(0) => {}
        _ => panic!(
            "ssm_case.py failed: {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    }
    let read = |name: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.path().join(name)).expect(name))
            .expect("JSON")
    };
    assert_matches_ssm(&read("stopgo-metrics.json"), &read("ssm-truth.json"));
}

/// SUMO's xml2csv names and `;`, ids that are names (`veh10` after `veh9`), Δt = 1 s, TTC*
/// = 3 s, lengths 5 m:
///
/// | t | veh9 x, v | veh10 x, v | gap veh10 | closing | TTC |
/// |---|-----------|------------|-----------|---------|-----|
/// | 0 | 100, 10   | 80, 12     | 15        | 2       | 7.5 |
/// | 1 | 110, 10   | 92, 14     | 13        | 4       | 3.25|
/// | 2 | 120, 8    | 106, 12    | 9         | 4       | 2.25|
///
/// TET = 1 s, TIT = 0.75 s², min TTC 2.25 s, min gap 9 m.
const SUMO_CSV: &str = "timestep_time;vehicle_id;vehicle_pos;vehicle_speed;vehicle_type\n\
    0.00;veh9;100;10;car\n0.00;veh10;80;12;car\n\
    1.00;veh10;92;14;car\n1.00;veh9;110;10;car\n\
    2.00;veh9;120;8;car\n2.00;veh10;106;12;car\n";

#[test]
fn a_sumo_csv_with_names_semicolons_and_its_column_names_reads() {
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = write(dir.path(), "fcd.csv", SUMO_CSV);
    let path = csv.to_str().expect("path");
    let out = json_of(&stopgo(&["metrics", path, "--delimiter", ";", "--json"]));
    assert_eq!(num(&out["tet_s"]), 1.0);
    assert!((num(&out["tit_s2"]) - 0.75).abs() < 1e-12);
    assert_eq!(num(&out["min_ttc_s"]), 2.25);
    assert_eq!(num(&out["min_gap_m"]), 9.0);
    assert_eq!(out["vehicles"][0]["name"], "veh9");
    assert_eq!(out["vehicles"][1]["name"], "veh10");
    // The same with other names, mapped by --columns.
    let renamed = SUMO_CSV.replacen(
        "timestep_time;vehicle_id;vehicle_pos;vehicle_speed",
        "time;id;pos;speed",
        1,
    );
    let csv = write(dir.path(), "renamed.csv", &renamed);
    let path = csv.to_str().expect("path");
    let mapped = json_of(&stopgo(&[
        "metrics",
        path,
        "--delimiter",
        ";",
        "--columns",
        "t=time,vehicle=id,x=pos,v=speed",
        "--json",
    ]));
    assert_eq!(mapped, out);
    // Without the map: the missing column is named, with the way out.
    let bad = stopgo(&["metrics", path, "--delimiter", ";"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("missing column `t`") && err.contains("--columns"),
        "{err}"
    );
    let bad = stopgo(&["metrics", path, "--delimiter", ";", "--columns", "t=when"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("missing column `when`"), "{err}");
    let bad = stopgo(&["metrics", path, "--columns", "time=t"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`time` is not a role"));
}

#[test]
fn ids_numbered_back_to_front_are_warned_about() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Vehicle 0 is behind vehicle 1: a negative spacing, "collided at t = 0".
    let csv = write(
        dir.path(),
        "back.csv",
        "t,vehicle,x,v\n0,0,80,10\n0,1,100,10\n1,0,90,10\n1,1,110,10\n",
    );
    let out = stopgo(&["metrics", csv.to_str().expect("path"), "--json"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning:") && err.contains("vehicle ids seem numbered back to front"),
        "{err}"
    );
    assert!(
        err.contains("vehicle 1 is 20 m ahead of vehicle 0"),
        "{err}"
    );
    // Numbered from the front: no warning.
    let csv = write(
        dir.path(),
        "front.csv",
        "t,vehicle,x,v\n0,0,100,10\n0,1,80,10\n1,0,110,10\n1,1,90,10\n",
    );
    let out = stopgo(&["metrics", csv.to_str().expect("path"), "--json"]);
    assert!(out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).contains("warning"));
}

const FCD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fcd-export>
    <timestep time="0.00"/>
    <timestep time="1.00">
        <vehicle id="b" x="0" y="0" angle="90" type="truck" speed="12.00" pos="80.00" lane="e_0" slope="0"/>
        <vehicle id="a" x="0" y="0" angle="90" type="car" speed="10.00" pos="100.00" lane="e_0" slope="0"/>
    </timestep>
    <timestep time="2.00">
        <vehicle id="a" x="0" y="0" angle="90" type="car" speed="10.00" pos="110.00" lane="e_0" slope="0"/>
        <vehicle id="b" x="0" y="0" angle="90" type="truck" speed="14.00" pos="92.00" lane="e_0" slope="0"/>
    </timestep>
</fcd-export>
"#;

#[test]
fn fcd_lengths_come_from_vtypes_or_the_default_and_several_lanes_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    // No extension: found by content. The empty first timestep (before any departure) is
    // skipped; `a` leads by position although it appears second.
    let fcd = write(dir.path(), "fcd", FCD);
    let path = fcd.to_str().expect("path");
    // Gap of b: 100 − 80 − length(a) at t = 1, 110 − 92 − length(a) at t = 2; the least is
    // 13 m at SUMO's default 5 m, 14 m for a 4 m car.
    let out = json_of(&stopgo(&["metrics", path, "--json"]));
    assert_eq!(out["vehicles"][0]["name"], "a");
    assert_eq!(num(&out["vehicles"][1]["min_gap_m"]), 13.0);
    let out = json_of(&stopgo(&["metrics", path, "--length-m", "4", "--json"]));
    assert_eq!(num(&out["vehicles"][1]["min_gap_m"]), 14.0);
    let vtypes = write(
        dir.path(),
        "types.add.xml",
        r#"<additional><vType id="car" length="3.5"/><vType id="truck" length="12"/></additional>"#,
    );
    let out = json_of(&stopgo(&[
        "metrics",
        path,
        "--vtypes",
        vtypes.to_str().expect("path"),
        "--json",
    ]));
    // t = 2: 110 − 92 − 3.5 = 14.5 m, closing 4 m/s: TTC 3.625 s.
    assert_eq!(num(&out["vehicles"][1]["min_gap_m"]), 14.5);
    assert_eq!(num(&out["vehicles"][1]["min_ttc_s"]), 3.625);
    // --format csv forces the CSV reader: it finds no header.
    let forced = stopgo(&["metrics", path, "--format", "csv"]);
    assert_eq!(forced.status.code(), Some(2));
    let lanes = write(
        dir.path(),
        "lanes.fcd.xml",
        &FCD.replacen("lane=\"e_0\"", "lane=\"e_1\"", 1),
    );
    let bad = stopgo(&["metrics", lanes.to_str().expect("path")]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("line 6") && err.contains("reads one lane"),
        "{err}"
    );
}
