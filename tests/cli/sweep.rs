//! `stopgo sweep` end to end: determinism across thread counts and shards (merge of 3 shards =
//! the unsharded run, byte for byte), rows against `stopgo run` of the same edited scenario,
//! the penetration axis against explicitly written platoons, n_star against the reference
//! (fig3_recommended.json), resume after SIGKILL and after Ctrl-C, bad sweeps refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::common;

fn stopgo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .output()
        .expect("run stopgo")
}

fn ok(args: &[&str]) -> Output {
    let out = stopgo(args);
    assert!(
        out.status.success(),
        "stopgo {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn write(dir: &Path, name: &str, value: &Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, serde_json::to_string_pretty(value).expect("json")).expect("write");
    path
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CAV and five FVDM drivers with sampled parameters and delay behind a sine leader.
fn platoon(duration_s: f64) -> Value {
    json!({
        "format": 1, "name": "sweep-test", "seed": 1, "equilibrium_speed_mps": 20.1168,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.5, "omega_rad_s": 0.2}]},
        "vehicles": [
            {"type": "cav", "count": 1,
             "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5}},
            {"type": "hdv", "count": 5,
             "model": {"type": "fvdm",
                       "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}},
                       "beta_per_s": {"normal": {"mean": 0.185, "sd": 0.018}},
                       "tau_s": {"c_over_alpha": 0.04},
                       "spacing_m": {"normal": {"mean": 30.125, "sd": 3.0}}}}
        ],
        "time": {"dt_s": 0.1, "duration_s": duration_s},
        "safety": {"ttc_threshold_s": 3.0, "spacing_min_m": 7.0, "spacing_max_m": 60.0}
    })
}

/// 3 frequencies (0.1, 0.3, 0.5 rad/s) × 4 seeds = 12 runs of [`platoon`].
fn grid(dir: &Path) -> PathBuf {
    write(dir, "base.json", &platoon(120.0));
    write(
        dir,
        "grid.json",
        &json!({"format": 1, "scenario": "base.json",
                "axes": [{"pointer": "/leader/perturbation/0/omega_rad_s", "linspace": [0.1, 0.5, 3]},
                         {"pointer": "/seed", "range": [0, 4]}]}),
    )
}

fn cells(line: &str) -> Vec<&str> {
    line.split(',').collect()
}

fn column<'a>(header: &[&str], row: &[&'a str], name: &str) -> &'a str {
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    row[k]
}

#[test]
fn threads_and_shards_give_the_same_bytes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = grid(dir.path());
    let one = dir.path().join("one.csv");
    let two = dir.path().join("two.csv");
    ok(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&one),
        "--threads",
        "1",
        "--quiet",
    ]);
    ok(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&two),
        "--threads",
        "2",
        "--quiet",
    ]);
    let reference = read(&one);
    assert_eq!(reference.lines().count(), 13, "{reference}");
    assert_eq!(read(&two), reference, "2 threads differ from 1");
    assert!(!dir.path().join("one.csv.partial").exists());

    // Without --out the same bytes go to stdout.
    let stdout = ok(&["sweep", s(&sweep), "--threads", "2", "--quiet"]).stdout;
    assert_eq!(String::from_utf8(stdout).expect("utf-8"), reference);

    let mut shards = Vec::new();
    for k in 0..3 {
        let part = dir.path().join(format!("part-{k}.csv"));
        let shard = format!("{k}/3");
        ok(&[
            "sweep",
            s(&sweep),
            "--out",
            s(&part),
            "--shard",
            &shard,
            "--quiet",
        ]);
        let text = read(&part);
        // Shard k holds runs k, k + 3, ...
        let runs: Vec<usize> = text
            .lines()
            .skip(1)
            .map(|l| cells(l)[0].parse().expect("run"))
            .collect();
        assert_eq!(runs, (k..12).step_by(3).collect::<Vec<_>>());
        shards.push(part);
    }
    // Given in any order, with and without the sweep file to check against.
    let all = dir.path().join("all.csv");
    ok(&[
        "sweep",
        "--merge",
        s(&shards[2]),
        s(&shards[0]),
        s(&shards[1]),
        "--out",
        s(&all),
        "--quiet",
    ]);
    assert_eq!(
        read(&all),
        reference,
        "merged shards differ from the unsharded sweep"
    );
    let checked = dir.path().join("checked.csv");
    ok(&[
        "sweep",
        s(&sweep),
        "--merge",
        s(&shards[0]),
        s(&shards[1]),
        s(&shards[2]),
        "--out",
        s(&checked),
        "--quiet",
    ]);
    assert_eq!(read(&checked), reference);

    // A missing shard is refused: seen as gaps without the sweep file, and as missing runs
    // against it even when the missing one is the last.
    let gap = stopgo(&[
        "sweep",
        "--merge",
        s(&shards[0]),
        s(&shards[2]),
        "--out",
        s(&dir.path().join("x.csv")),
    ]);
    assert_eq!(gap.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&gap.stderr).contains("missing: 1, 4, 7, 10"));
    let tail = stopgo(&["sweep", s(&sweep), "--merge", s(&shards[0]), s(&shards[1])]);
    assert_eq!(tail.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&tail.stderr).contains("missing: 2, 5, 8, 11"));
    assert!(!dir.path().join("x.csv").exists());
}

#[test]
fn rows_are_stopgo_run_of_the_edited_scenario() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = grid(dir.path());
    let out = dir.path().join("grid.csv");
    ok(&["sweep", s(&sweep), "--out", s(&out), "--quiet"]);
    let text = read(&out);
    let lines: Vec<&str> = text.lines().collect();
    let header = cells(lines[0]);
    assert_eq!(
        header,
        [
            "run",
            "/leader/perturbation/0/omega_rad_s",
            "/seed",
            "collided",
            "tet_s",
            "tit_s2",
            "min_ttc_s",
            "min_gap_m",
            "max_amplification",
            "string_stable",
            "end",
            "t_end_s"
        ]
    );
    for run in [0usize, 5, 11] {
        let row = cells(lines[run + 1]);
        // Product order, last axis fastest; linspace [0.1, 0.5, 3] is the decimals 0.1, 0.3,
        // 0.5 as typed (0.1 + 0.4·1/2 in f64 is 0.30000000000000004), their shortest text
        // in the CSV.
        let (i, seed) = (run / 4, run % 4);
        let omega = [0.1, 0.3, 0.5][i];
        assert_eq!(row[0], run.to_string());
        assert_eq!(row[1], ["0.1", "0.3", "0.5"][i]);
        assert_eq!(row[1].parse::<f64>().expect("omega"), omega);
        assert_eq!(row[2], seed.to_string());

        let mut scenario = platoon(120.0);
        scenario["seed"] = json!(seed);
        scenario["leader"]["perturbation"][0]["omega_rad_s"] = json!(omega);
        let path = write(dir.path(), &format!("run{run}.json"), &scenario);
        let summary: Value =
            serde_json::from_slice(&ok(&["run", s(&path), "--quiet"]).stdout).expect("summary");
        for name in ["collided", "string_stable"] {
            let want = match &summary[name] {
                Value::Bool(b) => b.to_string(),
                Value::Null => String::new(),
                other => panic!("{name}: {other}"),
            };
            assert_eq!(column(&header, &row, name), want, "run {run} {name}");
        }
        for name in [
            "tet_s",
            "tit_s2",
            "min_ttc_s",
            "min_gap_m",
            "max_amplification",
            "t_end_s",
        ] {
            let cell = column(&header, &row, name);
            match summary[name].as_f64() {
                // Shortest round-trip text on both sides: equal numbers, bit for bit.
                Some(x) => assert_eq!(cell.parse::<f64>().expect(name), x, "run {run} {name}"),
                None => assert_eq!(cell, "", "run {run} {name}"),
            }
        }
        assert_eq!(
            column(&header, &row, "end"),
            summary["end"].as_str().expect("end")
        );
    }
}

#[test]
fn zip_pairs_the_k_th_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    write(dir.path(), "base.json", &platoon(20.0));
    let sweep = write(
        dir.path(),
        "zip.json",
        &json!({"format": 1, "scenario": "base.json", "combine": "zip",
                "axes": [{"pointer": "/seed", "values": [7, 8, 9]},
                         {"pointer": "/time/method", "values": ["euler", "heun", "rk4"]}]}),
    );
    let text = String::from_utf8(ok(&["sweep", s(&sweep), "--quiet"]).stdout).expect("utf-8");
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(cells).collect();
    assert_eq!(rows.len(), 3);
    for (k, (seed, method)) in [("7", "euler"), ("8", "heun"), ("9", "rk4")]
        .iter()
        .enumerate()
    {
        assert_eq!(rows[k][..3], [k.to_string().as_str(), seed, method]);
    }
}

/// Eight drivers given one by one, so a platoon with CAVs in some slots can be written out.
const ALPHA: [f64; 8] = [0.04, 0.042, 0.038, 0.041, 0.039, 0.043, 0.037, 0.04];
const BETA: [f64; 8] = [0.185, 0.19, 0.18, 0.2, 0.17, 0.185, 0.195, 0.175];
const SPACING: [f64; 8] = [30.1, 28.5, 33.0, 31.2, 27.9, 29.4, 32.2, 30.0];

fn drivers(range: std::ops::Range<usize>) -> Value {
    json!({"type": "hdv", "count": range.len(),
           "model": {"type": "fvdm", "alpha_per_s": ALPHA[range.clone()],
                     "beta_per_s": BETA[range.clone()], "tau_s": {"c_over_alpha": 0.04},
                     "spacing_m": SPACING[range]}})
}

fn cav() -> Value {
    json!({"type": "cav", "count": 1,
           "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5}})
}

fn open_road(vehicles: Vec<Value>) -> Value {
    json!({"format": 1, "name": "penetration", "equilibrium_speed_mps": 20.1168,
           "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.3, "omega_rad_s": 0.22}]},
           "vehicles": vehicles, "time": {"dt_s": 0.1, "duration_s": 150.0},
           "safety": {"ttc_threshold_s": 4.0, "spacing_min_m": 20.0}})
}

/// The sweep's row (after `run` and the axis columns) and `stopgo run` of `scenario` hold the
/// same metrics: numbers within `rel` (relative), the rest as the same text.
fn same_metrics(row: &str, axes: usize, scenario: &Path, rel: f64) {
    let summary: Value =
        serde_json::from_slice(&ok(&["run", s(scenario), "--quiet"]).stdout).expect("summary");
    let cell = |name: &str| match &summary[name] {
        Value::Null => String::new(),
        Value::Bool(b) => b.to_string(),
        Value::String(t) => t.clone(),
        Value::Number(n) => n.as_f64().map(|x| format!("{x:?}")).unwrap_or_default(),
        other => panic!("{name}: {other}"),
    };
    let row = cells(row);
    let names = [
        "collided",
        "tet_s",
        "tit_s2",
        "min_ttc_s",
        "min_gap_m",
        "max_amplification",
        "string_stable",
        "end",
        "t_end_s",
    ];
    for (k, name) in names.iter().enumerate() {
        let got = row[1 + axes + k];
        let want = cell(name);
        match (got.parse::<f64>(), want.parse::<f64>()) {
            (Ok(a), Ok(b)) => assert!(
                (a - b).abs() <= rel * b.abs(),
                "{name} of {}: {a} against {b}",
                scenario.display()
            ),
            _ => assert_eq!(got, want, "{name} of {}", scenario.display()),
        }
    }
}

#[test]
fn penetration_turns_chosen_drivers_into_cavs_and_keeps_the_others() {
    let dir = tempfile::tempdir().expect("tempdir");
    let base = open_road(vec![drivers(0..8)]);
    let sweep = write(
        dir.path(),
        "pen.json",
        &json!({"format": 1, "scenario": base,
                "axes": [{"penetration": {"values": [0.0, 0.25, 0.5],
                                          "controller": cav()["controller"]}}]}),
    );
    let text = String::from_utf8(ok(&["sweep", s(&sweep), "--quiet"]).stdout).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("run,penetration,collided,"));
    assert!(lines[0].ends_with(",end,t_end_s,penetration_cavs"));
    // round(share · 8) CAVs, evenly: 0; 2 at slots 0 and 4; 4 at slots 0, 2, 4, 6.
    let explicit = [
        open_road(vec![drivers(0..8)]),
        open_road(vec![cav(), drivers(1..4), cav(), drivers(5..8)]),
        open_road(vec![
            cav(),
            drivers(1..2),
            cav(),
            drivers(3..4),
            cav(),
            drivers(5..6),
            cav(),
            drivers(7..8),
        ]),
    ];
    for (k, (scenario, cavs)) in explicit.iter().zip(["0", "2", "4"]).enumerate() {
        let row = lines[k + 1];
        assert!(row.ends_with(&format!(",{cavs}")), "{row}");
        let path = write(dir.path(), &format!("explicit{k}.json"), scenario);
        // Same drivers, same arithmetic: bit for bit.
        same_metrics(row, 1, &path, 0.0);
    }
    // The CAVs change the outcome (else the comparison above proves little).
    assert_ne!(cells(lines[1])[2..9], cells(lines[2])[2..9]);
}

#[test]
fn penetration_on_a_ring_solves_the_equilibrium_again() {
    let dir = tempfile::tempdir().expect("tempdir");
    let hdv = |count: usize| {
        json!({"type": "hdv", "count": count,
               "model": {"type": "fvdm", "alpha_per_s": 0.5, "beta_per_s": 0.2, "tau_s": 0.3}})
    };
    let ring_cav = json!({"type": "cav", "count": 1,
        "controller": {"type": "linear", "k1": 0.2, "k2": 0.5, "k3": 0.5}});
    let ring = |vehicles: Vec<Value>, noise: Option<f64>| {
        json!({"format": 1, "name": "ring", "seed": 5, "road": {"type": "ring", "length_m": 170.0},
               "vehicles": vehicles,
               "initial": {"type": "equilibrium", "position_noise_m": noise},
               "disturbances": [{"vehicle": 2, "accel_mps2": -1.5, "start_s": 5.0, "duration_s": 2.0}],
               "time": {"dt_s": 0.1, "duration_s": 80.0}})
    };
    // Without and with initial position noise: the sampled offsets must be kept.
    for noise in [None, Some(0.3)] {
        let sweep = write(
            dir.path(),
            "ring.json",
            &json!({"format": 1, "scenario": ring(vec![hdv(6)], noise),
                    "axes": [{"penetration": {"values": [0.34], "controller": ring_cav["controller"]}}]}),
        );
        let text = String::from_utf8(ok(&["sweep", s(&sweep), "--quiet"]).stdout).expect("utf-8");
        let row = text.lines().nth(1).expect("row");
        // round(0.34 · 6) = 2 CAVs at slots 0 and 3.
        assert!(row.ends_with(",2"), "{row}");
        let path = write(
            dir.path(),
            "explicit.json",
            &ring(
                vec![ring_cav.clone(), hdv(2), ring_cav.clone(), hdv(2)],
                noise,
            ),
        );
        // The offsets are recovered as x0 − nominal place, exact only up to the rounding of
        // that difference (~1e-14 m): a relative 1e-9 with noise, bit for bit without.
        same_metrics(row, 1, &path, if noise.is_some() { 1e-9 } else { 0.0 });
    }
}

#[test]
fn n_star_matches_the_reference_populations() {
    let reference = common::reference("fig3_recommended.json");
    let names = ["homo_nodelay", "homo_delay", "het_nodelay", "het_delay"];
    let models: Vec<Value> = names
        .iter()
        .map(|n| common::fvdm_model(reference["scenarios"][n]["hdvs"].as_array().expect("hdvs")))
        .collect();
    let c = &reference["cav"];
    let base = json!({
        "format": 1, "name": "fig3", "equilibrium_speed_mps": reference["params"]["v_star"],
        "vehicles": [
            {"type": "cav", "count": 1,
             "controller": {"type": "linear", "k1": c["k1"], "k2": c["k2"], "k3": c["k3"],
                            "lambda2_s": c["lam2"], "lambda3_m": c["lam3"]}},
            {"type": "hdv", "count": 60, "model": models[0]}
        ],
        "time": {"dt_s": 0.1, "duration_s": 1.0},
        "analysis": {"eta": reference["eta"], "omega_rad_s": reference["omega"]}
    });
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = write(
        dir.path(),
        "fig3.json",
        &json!({"format": 1, "scenario": base, "frequency_domain": true,
                "axes": [{"pointer": "/vehicles/1/model", "values": models}]}),
    );
    let text = String::from_utf8(ok(&["sweep", s(&sweep), "--quiet"]).stdout).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    let header = cells(lines[0]);
    assert_eq!(header[header.len() - 3..], ["n_star", "end", "t_end_s"]);
    for (k, name) in names.iter().enumerate() {
        // The model objects are quoted JSON cells: n_star is the third cell from the end.
        let row = cells(lines[k + 1]);
        let want = reference["scenarios"][name]["scalar"]["n_star"]
            .as_i64()
            .expect("n_star");
        assert_eq!(row[row.len() - 3], want.to_string(), "{name}");
    }
}

/// Lines of `path` (0 when it does not exist yet).
fn rows_in(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.matches('\n').count().saturating_sub(1))
}

/// Starts the sweep, waits until `min_rows` rows are on disk, then interrupts it with
/// `signal` (None: SIGKILL via `Child::kill`); returns the exit status code.
fn interrupt(sweep: &Path, out: &Path, min_rows: usize, signal: Option<&str>) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args([
            "sweep",
            s(sweep),
            "--out",
            s(out),
            "--threads",
            "1",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn stopgo");
    let partial = PathBuf::from(format!("{}.partial", out.display()));
    let start = Instant::now();
    while rows_in(&partial) < min_rows {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no rows appeared"
        );
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "the sweep ended before the interruption"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    match signal {
        None => child.kill().expect("kill"),
        Some(sig) => {
            let status = Command::new("kill")
                .args([sig, &child.id().to_string()])
                .status()
                .expect("run kill");
            assert!(status.success());
        }
    }
    let out = child.wait_with_output().expect("wait");
    if signal.is_some() {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--resume"), "{err}");
    }
    out.status.code()
}

#[test]
fn resume_after_a_kill_or_ctrl_c_loses_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The paper's 21 vehicles for 600 s at dt 0.05, with a sine small enough that no run
    // collides (a collision ends a run early): whole runs long enough to interrupt midway.
    let mut base: Value = serde_json::from_str(&read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-het-delay.json"),
    ))
    .expect("paper scenario");
    base["leader"]["perturbation"][0]["amplitude_mps"] = json!(0.001);
    let sweep = write(
        dir.path(),
        "long.json",
        &json!({"format": 1, "scenario": base,
                "axes": [{"pointer": "/seed", "range": [0, 40]}]}),
    );
    let reference = dir.path().join("reference.csv");
    ok(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&reference),
        "--threads",
        "2",
        "--quiet",
    ]);
    let reference = read(&reference);
    assert_eq!(reference.lines().count(), 41);
    assert!(
        !reference.contains(",collision,"),
        "a run collided: {reference}"
    );

    // SIGKILL: no handler runs; the rows flushed so far stay in FILE.partial.
    let out = dir.path().join("killed.csv");
    let partial = dir.path().join("killed.csv.partial");
    assert_eq!(
        interrupt(&sweep, &out, 3, None),
        None,
        "SIGKILL leaves no exit code"
    );
    assert!(!out.exists(), "an interrupted sweep must not look complete");
    let kept = read(&partial);
    assert!(
        reference.starts_with(&kept),
        "the partial file is not a prefix of the sweep"
    );
    assert!(rows_in(&partial) >= 3 && rows_in(&partial) < 40);
    // As if killed in the middle of a write: a cut row, which resume must drop.
    std::fs::write(
        &partial,
        format!("{kept}{}", &reference[kept.len()..kept.len() + 9]),
    )
    .expect("cut a row");
    ok(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&out),
        "--resume",
        "--threads",
        "2",
        "--quiet",
    ]);
    assert_eq!(
        read(&out),
        reference,
        "killed + resumed differs from uninterrupted"
    );
    assert!(!partial.exists());
    // Resuming a complete sweep does nothing.
    ok(&["sweep", s(&sweep), "--out", s(&out), "--resume", "--quiet"]);
    assert_eq!(read(&out), reference);

    // Ctrl-C (SIGINT): the handler stops new runs, keeps whole rows, exits 1.
    let out = dir.path().join("interrupted.csv");
    let partial = dir.path().join("interrupted.csv.partial");
    assert_eq!(interrupt(&sweep, &out, 2, Some("-INT")), Some(1));
    let kept = read(&partial);
    assert!(kept.ends_with('\n') && reference.starts_with(&kept));
    // Without --resume or --force the partial file is not overwritten.
    let again = stopgo(&["sweep", s(&sweep), "--out", s(&out), "--quiet"]);
    assert_eq!(again.status.code(), Some(2));
    assert_eq!(read(&partial), kept);
    ok(&["sweep", s(&sweep), "--out", s(&out), "--resume", "--quiet"]);
    assert_eq!(
        read(&out),
        reference,
        "interrupted + resumed differs from uninterrupted"
    );
}

#[test]
fn a_partial_file_of_another_sweep_is_not_resumed() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = grid(dir.path());
    let out = dir.path().join("grid.csv");
    let partial = dir.path().join("grid.csv.partial");
    // Right header, but run 0 with another frequency.
    let text = String::from_utf8(ok(&["sweep", s(&sweep), "--quiet"]).stdout).expect("utf-8");
    let header = text.lines().next().expect("header");
    std::fs::write(&partial, format!("{header}\n0,0.15,0,false\n")).expect("write");
    let r = stopgo(&["sweep", s(&sweep), "--out", s(&out), "--resume"]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("another sweep"));
    assert!(!out.exists());
}

#[test]
fn bad_sweeps_exit_2_before_any_run() {
    let dir = tempfile::tempdir().expect("tempdir");
    write(dir.path(), "base.json", &platoon(20.0));
    let axis_cases = [
        // A pointer that names nothing in the base scenario.
        (
            json!([{"pointer": "/vehicles/7/count", "values": [1]}]),
            "axes[0].pointer",
        ),
        (
            json!([{"pointer": "/leader/perturbation/0/omega/x", "values": [1]}]),
            "names nothing",
        ),
        // A value of the wrong type, in run 1 only; and a typo'd new key.
        (
            json!([{"pointer": "/vehicles/1/model/alpha_per_s", "values": [0.04, "fast"]}]),
            "run 1",
        ),
        (
            json!([{"pointer": "/vehicles/1/model/tua_s", "values": [0.5]}]),
            "tua_s",
        ),
        (json!([{"pointer": "/seed", "values": [-1]}]), "run 0"),
        // Axis shapes.
        (
            json!([{"pointer": "/seed", "linspace": [0, 1, 0]}]),
            "axes[0].linspace",
        ),
        (
            json!([{"pointer": "/seed", "range": [0, "x"]}]),
            "axes[0].range",
        ),
        (
            json!([{"pointer": "/seed", "values": [1], "range": [0, 2]}]),
            "exactly one",
        ),
        (json!([{"pointer": "/seed", "values": []}]), "no values"),
        (
            json!([{"pointer": "/seed", "values": [1]}, {"pointer": "/seed", "values": [2]}]),
            "earlier axis",
        ),
        (
            json!([{"penetration": {"values": [0.5], "group": 0,
                                 "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}}}]),
            "cav group",
        ),
        (
            json!([{"penetration": {"values": [1.5],
                                 "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}}}]),
            "between 0 and 1",
        ),
        (
            json!([{"penetration": {"values": [0.5], "controller": {"type": "pid"}}}]),
            "penetration.controller",
        ),
    ];
    let out = dir.path().join("out.csv");
    let partial = dir.path().join("out.csv.partial");
    for (k, (axes, expect)) in axis_cases.iter().enumerate() {
        let sweep = write(
            dir.path(),
            &format!("bad{k}.json"),
            &json!({"format": 1, "scenario": "base.json", "axes": axes}),
        );
        let r = stopgo(&["sweep", s(&sweep), "--out", s(&out)]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(expect), "case {k}: `{expect}` not in {err}");
        assert!(
            err.contains(&format!("bad{k}.json")),
            "case {k}: file not named: {err}"
        );
        assert!(
            !out.exists() && !partial.exists(),
            "case {k}: output written"
        );
    }
    // A shard checks its own runs (all of them) before running any; `--check` checks all.
    let sweep = write(
        dir.path(),
        "bad-run-1.json",
        &json!({"format": 1, "scenario": "base.json",
                "axes": [{"pointer": "/time/dt_s", "values": [0.1, -0.1, 0.2]}]}),
    );
    for args in [
        vec!["--shard", "1/2"],
        vec!["--check"],
        vec!["--check", "--shard", "1/2"],
    ] {
        let mut all = vec!["sweep", s(&sweep), "--out", s(&out)];
        all.extend(args.iter().copied());
        let r = stopgo(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("run 1") && err.contains("time.dt_s"),
            "{args:?}: {err}"
        );
        assert!(!out.exists() && !partial.exists());
    }
    // Shard 0/2 (runs 0 and 2) has no bad run: it runs.
    ok(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&out),
        "--shard",
        "0/2",
        "--quiet",
    ]);
    assert_eq!(rows_in(&out), 2);
    std::fs::remove_file(&out).expect("remove");

    let file_cases = [
        (
            json!({"format": 1, "scenario": "base.json", "axis": []}),
            "unknown field",
        ),
        (json!({"format": 2, "scenario": "base.json"}), "format"),
        (
            json!({"format": 1, "scenario": "missing.json"}),
            "cannot read",
        ),
        (
            json!({"format": 1, "scenario": "base.json", "combine": "zip",
                "axes": [{"pointer": "/seed", "values": [1, 2]},
                         {"pointer": "/time/dt_s", "values": [0.1]}]}),
            "zip",
        ),
        // 10^14 runs fit a usize but no sweep: refused, not allocated.
        (
            json!({"format": 1, "scenario": "base.json",
                "axes": [{"pointer": "/seed", "range": [0, 10_000_000]},
                         {"pointer": "/time/dt_s", "linspace": [0.05, 0.1, 10_000_000]}]}),
            "100000000000000 runs",
        ),
    ];
    for (k, (file, expect)) in file_cases.iter().enumerate() {
        let sweep = write(dir.path(), &format!("badfile{k}.json"), file);
        let r = stopgo(&["sweep", s(&sweep), "--out", s(&out)]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "file case {k}: {err}");
        assert!(
            err.contains(expect),
            "file case {k}: `{expect}` not in {err}"
        );
        assert!(!out.exists() && !partial.exists());
    }
    let syntax = dir.path().join("syntax.json");
    std::fs::write(&syntax, "{\"format\": 1,\n \"axes\": [}").expect("write");
    let r = stopgo(&["sweep", s(&syntax)]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("line 2"));

    // An existing output is kept without --force.
    let sweep = grid(dir.path());
    std::fs::write(&out, "keep me").expect("write");
    let r = stopgo(&["sweep", s(&sweep), "--out", s(&out)]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(read(&out), "keep me");
}

#[test]
fn shipped_sweeps_check_with_the_expected_run_counts() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sweeps");
    // 10 frequencies × 5 amplitudes × 20 seeds; 7 shares × 10 seeds; 8 delays × 12 frequencies.
    for (name, runs) in [
        ("paper-1000.json", 1000),
        ("penetration.json", 70),
        ("tau-omega.json", 96),
    ] {
        let path = root.join(name);
        let out = ok(&["sweep", s(&path), "--check", "--shard", "0/50"]);
        let text = String::from_utf8(out.stdout).expect("utf-8");
        assert!(text.contains(&format!(": {runs} runs,")), "{name}: {text}");
        assert!(text.contains("\nrun,"), "{name}: {text}");
    }
}
