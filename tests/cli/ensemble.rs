//! `stopgo run --seeds A:B` and `stopgo analyze --seeds A:B` end to end: each row is the
//! single-seed command's result, the collision probability and its Wilson interval follow
//! from the rows by their closed forms, the output is byte-identical for any thread count,
//! and bad ranges and flag combinations are bad input.

use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{json, Value};

use crate::common::*;

/// The paper's heterogeneous platoon, shortened to 200 s: seeds 1 and 2 collide before then
/// (at 150 s and 185 s), most others do not.
fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-het-delay.json")
}

const SHORT: [&str; 2] = ["--duration", "200"];

fn ok(args: &[&str]) -> Output {
    let out = stopgo(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stopgo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn bad(args: &[&str]) -> String {
    let out = stopgo(args);
    assert_eq!(out.status.code(), Some(2), "stopgo {}", args.join(" "));
    assert!(out.stdout.is_empty(), "stopgo {}: stdout", args.join(" "));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Wilson's interval from the score equation (p̂ − p)² = z² p(1 − p)/n, solved with the
/// quadratic formula — not the form the program uses.
fn wilson_roots(k: u64, n: u64) -> (f64, f64) {
    let z = 1.959963984540054_f64;
    let (p, zn) = (k as f64 / n as f64, z * z / n as f64);
    let (a, b, c) = (1.0 + zn, -(2.0 * p + zn), p * p);
    let d = (b * b - 4.0 * a * c).sqrt();
    ((-b - d) / (2.0 * a), (-b + d) / (2.0 * a))
}

/// The type-7 quantile of sorted `x` (R's and NumPy's default).
fn quantile(x: &[f64], p: f64) -> f64 {
    let h = (x.len() - 1) as f64 * p;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    x[lo] + (h - h.floor()) * (x[hi] - x[lo])
}

#[test]
fn each_seed_row_is_that_seeds_own_run_and_analysis() {
    let path = paper();
    let p = path.to_str().unwrap();
    let mut args = vec!["run", p, "--seeds", "1:7", "--quiet"];
    args.extend(SHORT);
    let e = json_of(&ok(&args));
    assert_eq!(e["seeds"], json!([1, 2, 3, 4, 5, 6]));
    let runs = e["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    let mut collided = 0;
    for (row, seed) in runs.iter().zip(1..) {
        let seed_text = seed.to_string();
        assert_eq!(row["seed"], seed);
        let one = run_summary(&path, &["--seed", &seed_text, "--duration", "200"]);
        for key in [
            "collided",
            "min_gap_m",
            "tet_s",
            "max_amplification",
            "end",
            "t_end_s",
        ] {
            assert_eq!(row[key], one[key], "seed {seed}: {key}");
        }
        collided += u64::from(one["collided"] == true);
        let a = json_of(&stopgo(&["analyze", p, "--seed", &seed_text, "--json"]));
        assert_eq!(row["n_star"], a["n_star"], "seed {seed}: n_star");
        assert!(row["n_star"].is_i64());
    }
    // The shortened paper platoon collides for some seeds and not for others.
    assert!(collided > 0 && collided < 6, "{collided} of 6 collided");
    assert_eq!(e["collided_runs"], collided);
    let cp = &e["collision_probability"];
    assert_eq!(cp["estimate"].as_f64().unwrap(), collided as f64 / 6.0);
    let (lo, hi) = wilson_roots(collided, 6);
    let w = floats(&cp["wilson95"]);
    assert!(
        (w[0] - lo).abs() < 1e-12 && (w[1] - hi).abs() < 1e-12,
        "{w:?} vs {lo}, {hi}"
    );

    // The spreads are those of the rows.
    for key in ["min_gap_m", "tet_s", "max_amplification", "n_star"] {
        let mut x: Vec<f64> = runs.iter().filter_map(|r| r[key].as_f64()).collect();
        x.sort_by(f64::total_cmp);
        let s = &e["spread"][key];
        assert_eq!(s["n"].as_u64().unwrap() as usize, x.len(), "{key}");
        assert_eq!(s["min"].as_f64().unwrap(), x[0], "{key}");
        assert_eq!(s["max"].as_f64().unwrap(), x[x.len() - 1], "{key}");
        for (q, p) in [("q1", 0.25), ("median", 0.5), ("q3", 0.75)] {
            let want = quantile(&x, p);
            let got = s[q].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{key} {q}: {got} vs {want}"
            );
        }
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        assert!((s["mean"].as_f64().unwrap() - mean).abs() <= 1e-12 * mean.abs().max(1.0));
    }
}

#[test]
fn ensembles_are_byte_identical_for_one_and_two_threads() {
    let path = paper();
    let p = path.to_str().unwrap();
    let run = |threads: &str| {
        let mut args = vec!["run", p, "--seeds", "3:11", "--quiet", "--threads", threads];
        args.extend(SHORT);
        ok(&args).stdout
    };
    let one = run("1");
    assert!(!one.is_empty());
    assert_eq!(one, run("2"));
    // The pool's default size (one per core) changes nothing either.
    let mut args = vec!["run", p, "--seeds", "3:11", "--quiet"];
    args.extend(SHORT);
    assert_eq!(one, ok(&args).stdout);

    let analyze = |threads: &str| {
        ok(&[
            "analyze",
            p,
            "--seeds",
            "1:41",
            "--json",
            "--threads",
            threads,
        ])
        .stdout
    };
    assert_eq!(analyze("1"), analyze("2"));
}

#[test]
fn summary_file_holds_the_ensemble_and_stdout_stays_empty() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ensemble.json");
    let path = paper();
    let mut args = vec!["run", path.to_str().unwrap(), "--seeds", "1:3", "--quiet"];
    args.extend(SHORT);
    let stdout = ok(&args).stdout;
    args.extend(["--summary", out.to_str().unwrap()]);
    let r = ok(&args);
    assert!(r.stdout.is_empty());
    assert_eq!(std::fs::read(&out).unwrap(), stdout);
    // An existing file is kept without --force.
    let refused = stopgo(&args);
    assert_eq!(refused.status.code(), Some(2));
    assert_eq!(std::fs::read(&out).unwrap(), stdout);
}

#[test]
fn without_a_cav_there_is_no_n_star() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = json!({
        "format": 1, "name": "hdvs", "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.3}]},
        "vehicles": [{"type": "hdv", "count": 3, "model": {"type": "fvdm",
            "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}}, "beta_per_s": 0.185,
            "tau_s": 1.0, "spacing_m": 30.125}}],
        "time": {"dt_s": 0.1, "duration_s": 30.0}
    });
    let p = write_json_str(dir.path(), "hdvs.json", &scenario);
    let e = json_of(&ok(&["run", &p, "--seeds", "0:4", "--quiet"]));
    assert_eq!(e["collided_runs"], 0);
    assert_eq!(e["collision_probability"]["estimate"], 0.0);
    // k = 0: [0, z²/(n + z²)].
    let z2 = 1.959963984540054_f64.powi(2);
    let w = floats(&e["collision_probability"]["wilson95"]);
    assert_eq!(w[0], 0.0);
    assert!((w[1] - z2 / (4.0 + z2)).abs() < 1e-15);
    assert!(e["runs"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r.get("n_star").is_none()));
    assert!(e["spread"].get("n_star").is_none());
    // analyze --seeds still gives ω̄ per seed; n* is null.
    let a = json_of(&ok(&["analyze", &p, "--seeds", "0:4", "--json"]));
    assert!(a["runs"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r["n_star"].is_null()));
    assert_eq!(a["spread"]["omega_bar_rad_s"]["n"], 4);
    assert_eq!(a["n_star_counts"], json!([]));
}

#[test]
fn analyze_over_seeds_matches_each_seeds_analysis() {
    let path = paper();
    let p = path.to_str().unwrap();
    let a = json_of(&ok(&["analyze", p, "--seeds", "10:16", "--json"]));
    let runs = a["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    let mut counts = std::collections::BTreeMap::<i64, u64>::new();
    for (row, seed) in runs.iter().zip(10..) {
        let one = json_of(&ok(&["analyze", p, "--seed", &seed.to_string(), "--json"]));
        assert_eq!(row["seed"], seed);
        assert_eq!(row["n_star"], one["n_star"], "seed {seed}");
        assert_eq!(
            row["omega_bar_rad_s"], one["omega_bar_rad_s"],
            "seed {seed}"
        );
        *counts.entry(one["n_star"].as_i64().unwrap()).or_default() += 1;
    }
    let want: Vec<Value> = counts
        .into_iter()
        .map(|(n, c)| json!({"n_star": n, "seeds": c}))
        .collect();
    assert_eq!(a["n_star_counts"], Value::from(want));
    assert_eq!(a["chain_cav"], 1);
    assert_eq!(a["chain_hdvs"].as_array().unwrap().len(), 20);
    // The readable form names the seeds and the distribution.
    let text = String::from_utf8(ok(&["analyze", p, "--seeds", "10:16"]).stdout).unwrap();
    assert!(text.contains("seeds 10–15 (6 populations)"), "{text}");
    assert!(text.contains("seeds by n*: n* = "), "{text}");
}

#[test]
fn bad_ranges_and_flag_combinations_are_bad_input() {
    let path = paper();
    let p = path.to_str().unwrap();
    for (range, says) in [
        ("5:5", "holds no seed"),
        ("9:3", "holds no seed"),
        ("1.5:3", "is not a seed"),
        ("-1:3", "is not a seed"),
        ("abc", "is not A:B"),
        ("0:1000001", "at most 1000000"),
    ] {
        for cmd in ["run", "analyze"] {
            let err = bad(&[cmd, p, "--seeds", range]);
            assert!(err.contains(says), "{cmd} --seeds {range}: {err}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let file = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    for extra in [
        vec!["--out".to_string(), file("x.mcap")],
        vec!["--csv".to_string(), file("x.csv")],
        vec!["--seed".to_string(), "4".to_string()],
        vec!["--threads".to_string(), "0".to_string()],
    ] {
        let mut args = vec!["run", p, "--seeds", "1:3"];
        args.extend(extra.iter().map(String::as_str));
        let err = bad(&args);
        assert!(err.contains("--"), "{err}");
    }
    assert!(!dir.path().join("x.mcap").exists() && !dir.path().join("x.csv").exists());
    // --threads belongs to --seeds.
    bad(&["run", p, "--threads", "2"]);
    bad(&["analyze", p, "--threads", "2"]);
    bad(&["analyze", p, "--seeds", "1:3", "--seed", "2"]);
    // A scenario error is reported once, without a seed.
    let broken = write_json_str(
        dir.path(),
        "broken.json",
        &json!({"format": 1, "name": "x"}),
    );
    let err = bad(&["run", &broken, "--seeds", "1:3"]);
    assert!(!err.contains("seed 1"), "{err}");
}

#[test]
fn a_blow_up_is_a_row_and_the_ensemble_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    // α = 1000 /s at dt = 0.05 s: far beyond RK4's stability limit, the state overflows a few
    // seconds in (as in faults.rs, where the single run exits 1).
    let scenario = json!({"format": 1, "name": "blow", "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.01, "omega_rad_s": 0.2}]},
        "vehicles": [{"type": "hdv", "count": 3, "model": {"type": "fvdm",
            "alpha_per_s": 1000.0, "beta_per_s": 0.2, "tau_s": 0.0}}],
        "on_collision": "continue",
        "time": {"dt_s": 0.05, "duration_s": 20.0}});
    let p = write_json_str(dir.path(), "blow.json", &scenario);
    let e = json_of(&ok(&["run", &p, "--seeds", "0:3", "--quiet"]));
    assert_eq!(e["non_finite_runs"], 3);
    for r in e["runs"].as_array().unwrap() {
        assert_eq!(r["end"], "non_finite");
        let t = r["t_end_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < 20.0, "{t}");
    }
}
