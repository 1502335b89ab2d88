//! `stopgo calibrate` end to end: a trajectory stopgo ran, fitted back; the JSON's shape; the
//! scenario it emits runs; bad input exits 2 naming the file, line or flag.

use serde_json::{json, Value};

use crate::common::{json_of, stopgo, write_json};

/// A leader that brakes twice behind which one linear driver with a delay follows.
fn scenario() -> Value {
    json!({"format": 1, "name": "cal", "equilibrium_speed_mps": 14.0,
        "leader": {"perturbation": [
            {"type": "brake", "decel_mps2": 2.0, "start_s": 5.0, "duration_s": 3.0, "recover_mps2": 1.0},
            {"type": "brake", "decel_mps2": 1.0, "start_s": 30.0, "duration_s": 4.0, "recover_mps2": 0.5}]},
        "vehicles": [{"type": "hdv", "count": 1, "model": {"type": "linear", "k1": 0.12,
            "k2": 0.0, "k3": 0.45, "lambda2_s": 1.1, "tau_s": 0.36, "spacing_m": 30.0}}],
        "time": {"dt_s": 0.1, "duration_s": 60.0}})
}

fn trajectory(dir: &std::path::Path) -> String {
    let s = write_json(dir, "s.json", &scenario());
    let csv = dir.join("run.csv");
    let out = stopgo(&[
        "run",
        s.to_str().unwrap(),
        "--quiet",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    csv.to_str().unwrap().to_string()
}

const QUICK: [&str; 4] = ["--starts", "1", "--max-generations", "60"];

#[test]
fn a_run_of_stopgo_is_fitted_back_and_its_drivers_emitted() {
    let dir = tempfile::tempdir().unwrap();
    let csv = trajectory(dir.path());
    let emitted = dir.path().join("drivers.json");
    let mut args = vec!["calibrate", &csv, "--model", "linear", "--json"];
    args.extend(QUICK);
    args.extend(["--emit-scenario", emitted.to_str().unwrap()]);
    let v = json_of(&stopgo(&args));
    assert_eq!(v["model"], "linear");
    assert_eq!(v["objective"], "spacing");
    let veh = &v["vehicles"][0];
    for key in [
        "vehicle",
        "leader",
        "params",
        "interval95",
        "spacing_rmse_m",
        "spacing_nrmse",
        "speed_rmse_mps",
        "evaluations",
        "identifiable",
    ] {
        assert!(!veh[key].is_null(), "{key} missing: {veh}");
    }
    assert!(veh["spacing_rmse_m"].as_f64().unwrap() < 0.05, "{veh}");
    assert!(
        (veh["params"]["lambda2_s"].as_f64().unwrap() - 1.1).abs() < 0.05,
        "{veh}"
    );
    assert!(v["population"]["k1"]["mean"].is_number());
    // The emitted scenario is one stopgo takes as it is.
    let out = stopgo(&["analyze", emitted.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_seed_alone_decides_the_fit_whatever_the_threads() {
    let dir = tempfile::tempdir().unwrap();
    let csv = trajectory(dir.path());
    let run = |threads: &str| {
        let mut args = vec![
            "calibrate",
            &csv,
            "--model",
            "linear",
            "--json",
            "--threads",
            threads,
        ];
        args.extend(QUICK);
        stopgo(&args).stdout
    };
    assert_eq!(run("1"), run("2"));
}

fn bad(args: &[&str], needle: &str) {
    let out = stopgo(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
}

#[test]
fn bad_flags_exit_2_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let csv = trajectory(dir.path());
    bad(
        &[
            "calibrate",
            &csv,
            "--model",
            "idm",
            "--fix",
            "alpha_per_s=0.1",
        ],
        "--fix",
    );
    bad(
        &[
            "calibrate",
            &csv,
            "--model",
            "idm",
            "--bounds",
            "tau_s=-1:2",
        ],
        "--bounds",
    );
    bad(
        &["calibrate", &csv, "--model", "idm", "--bounds", "tau_s=2:1"],
        "--bounds",
    );
    bad(&["calibrate", &csv, "--model", "gipps"], "--model");
    bad(
        &["calibrate", &csv, "--model", "idm", "--objective", "jerk"],
        "--objective",
    );
}

#[test]
fn bad_files_exit_2_naming_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let rows = |f: &dyn Fn(usize) -> String| -> String {
        let mut s = String::from("t,v1,v2,s2\n");
        for k in 0..200 {
            s.push_str(&f(k));
        }
        s
    };
    let ok = |k: usize| format!("{},10,10,20\n", k as f64 * 0.1);
    let zero_gap = write(
        "gap.csv",
        &rows(&|k| {
            if k == 7 {
                format!("{},10,10,0\n", 0.7)
            } else {
                ok(k)
            }
        }),
    );
    bad(&["calibrate", &zero_gap, "--model", "idm"], "gap.csv:9");
    let backwards = write(
        "back.csv",
        &rows(&|k| {
            if k == 5 {
                "0.3,10,10,20\n".into()
            } else {
                ok(k)
            }
        }),
    );
    bad(&["calibrate", &backwards, "--model", "idm"], "back.csv:7");
    let nan = write(
        "nan.csv",
        &rows(&|k| {
            if k == 3 {
                "0.3,NaN,10,20\n".into()
            } else {
                ok(k)
            }
        }),
    );
    bad(&["calibrate", &nan, "--model", "idm"], "nan.csv:5");
    let short = write(
        "short.csv",
        "t,v1,v2,s2\n0,10,10,20\n0.1,10,10,20\n0.2,10,10,20\n",
    );
    bad(&["calibrate", &short, "--model", "idm"], "too short");
    let lonely = write("lonely.csv", "t,vehicle,x,v\n0,0,0,10\n0.1,0,1,10\n");
    bad(&["calibrate", &lonely, "--model", "idm"], "lonely.csv");
}
