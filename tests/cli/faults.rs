//! Faults while stopgo writes or runs: an output folder that cannot be written, a
//! full disk, SIGINT and SIGTERM during a run and during a sweep, a run that blows up
//! numerically. Each: the exit status of docs/format.md §4, one message on stderr, no partial file,
//! and an MCAP log finished with what was simulated (read back with `stopgo_sinks::inspect`).
//!
//! Bad input (exit 2) is the corpus's (`corpus.rs`); this file is about exit 1.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use stopgo_sinks::inspect::inspect_path;
use stopgo_trajectory::{trajectory_metrics_file, TrajectoryMetricsConfig};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stopgo"))
}

fn stopgo(args: &[&str]) -> Output {
    bin().args(args).output().expect("run stopgo")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

fn write(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).expect("JSON")).expect("write");
    p
}

/// A string-stable platoon of `n` FVDM drivers with delay (α/2 + β > V'(h*)) behind a
/// leader with a small sine: no collision however long it runs.
fn platoon(n: usize, duration_s: f64) -> Value {
    json!({"format": 1, "name": "faults", "seed": 5, "equilibrium_speed_mps": 20.0,
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.01,
                                      "omega_rad_s": 0.2}]},
        "vehicles": [{"type": "hdv", "count": n, "model": {"type": "fvdm",
            "alpha_per_s": {"normal": {"mean": 1.0, "sd": 0.05}}, "beta_per_s": 1.0,
            "tau_s": 0.2}}],
        "time": {"dt_s": 0.05, "duration_s": duration_s}})
}

/// stderr, asserting one message line, no panic, and the exit status.
fn one_message(out: &Output, status: i32) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "a panic: {err}");
    assert_eq!(out.status.code(), Some(status), "stderr: {err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one message expected: {err}");
    assert!(lines[0].starts_with("stopgo: "), "{err}");
    err
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("read dir")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The frames of a trajectory CSV: (times, vehicles per frame), after checking it is whole:
/// every line has the 8 columns and ends with a newline, and `stopgo metrics` reads it.
fn whole_csv(path: &Path) -> (Vec<f64>, usize) {
    let text = std::fs::read_to_string(path).expect("CSV");
    assert!(text.ends_with('\n'), "the CSV ends inside a line");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,vehicle,kind,x,v,a,spacing,gap"));
    let mut times: Vec<f64> = Vec::new();
    let mut rows = 0usize;
    for line in lines {
        assert_eq!(line.split(',').count(), 8, "a cut row: {line:?}");
        let t: f64 = line
            .split(',')
            .next()
            .and_then(|c| c.parse().ok())
            .expect("t");
        if times.last() != Some(&t) {
            times.push(t);
        }
        rows += 1;
    }
    assert_eq!(rows % times.len(), 0, "frames of unequal size");
    let metrics = trajectory_metrics_file(path, &TrajectoryMetricsConfig::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(metrics.steps, times.len() as u64);
    let per_frame = rows / times.len();
    (times, per_frame)
}

fn summary(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("summary")).expect("summary JSON")
}

/// Waits until the run's CSV has data on disk (the simulation, and so the signal handler,
/// has started), then sends `signal`.
fn signal_when_running(child: &mut Child, dir: &Path, signal: &str) {
    let started = Instant::now();
    loop {
        let running = std::fs::read_dir(dir)
            .expect("read dir")
            .filter_map(Result::ok)
            .any(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.starts_with(".run.csv.") && e.metadata().is_ok_and(|m| m.len() > 0)
            });
        if running {
            break;
        }
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "ended too early"
        );
        assert!(started.elapsed() < Duration::from_secs(60), "never started");
        std::thread::sleep(Duration::from_millis(5));
    }
    // A little simulated time beyond the first frames.
    std::thread::sleep(Duration::from_millis(150));
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
}

fn interrupted_run_keeps_whole_outputs(signal: &str) {
    let dir = tempfile::tempdir().expect("tempdir");
    // 100 vehicles for 10^5 s: far longer than the test waits.
    let scenario = write(dir.path(), "long.json", &platoon(100, 1e5));
    let csv = dir.path().join("run.csv");
    let mcap = dir.path().join("run.mcap");
    let sum = dir.path().join("summary.json");
    let mut child = bin()
        .args([
            "run",
            s(&scenario),
            "--quiet",
            "--csv",
            s(&csv),
            "--out",
            s(&mcap),
        ])
        .args(["--summary", s(&sum)])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    signal_when_running(&mut child, dir.path(), signal);
    let started = Instant::now();
    let out = child.wait_with_output().expect("wait");
    assert!(started.elapsed() < Duration::from_secs(10), "slow to stop");
    let err = one_message(&out, 1);
    assert!(err.contains("interrupted at t = "), "{err}");
    // Every output in place, none left as a temporary file.
    assert_eq!(
        names(dir.path()),
        ["long.json", "run.csv", "run.mcap", "summary.json"]
    );
    let (times, per_frame) = whole_csv(&csv);
    assert_eq!(per_frame, 101);
    let last = *times.last().expect("frames");
    assert!(last > 0.0 && last < 1e5);
    let sum = summary(&sum);
    assert_eq!(sum["end"], "interrupted");
    assert_eq!(sum["t_end_s"].as_f64(), Some(last));
    assert_eq!(sum["steps"].as_u64(), Some(times.len() as u64 - 1));
    // The log was finished (summary section, end record) with every frame simulated.
    let log = inspect_path(&mcap).expect("a readable MCAP log");
    assert!(log.indexed, "the MCAP summary section is missing");
    let end = log.run_end.clone().expect("run_end record");
    assert_eq!(end.reason, "interrupted");
    assert_eq!(end.frames, Some(times.len() as u64));
    assert_eq!(
        log.topic("/platoon/state").map(|t| t.messages),
        Some(times.len() as u64)
    );
}

#[test]
fn sigint_during_a_run_finishes_every_output_and_exits_1() {
    interrupted_run_keeps_whole_outputs("-INT");
}

#[test]
fn sigterm_during_a_run_finishes_every_output_and_exits_1() {
    interrupted_run_keeps_whole_outputs("-TERM");
}

#[test]
fn sigterm_during_a_sweep_keeps_whole_rows_and_resume_completes_it() {
    // SIGINT and SIGKILL are pinned by sweep.rs; SIGTERM goes through the same handler.
    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = write(
        dir.path(),
        "sweep.json",
        &json!({"format": 1, "scenario": platoon(20, 3000.0),
                "axes": [{"pointer": "/seed", "range": [0, 12]}]}),
    );
    let reference = dir.path().join("reference.csv");
    let out = stopgo(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&reference),
        "--threads",
        "2",
        "--quiet",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference = std::fs::read_to_string(&reference).expect("reference");
    assert_eq!(reference.lines().count(), 13);

    let target = dir.path().join("cut.csv");
    let partial = dir.path().join("cut.csv.partial");
    let mut child = bin()
        .args([
            "sweep",
            s(&sweep),
            "--out",
            s(&target),
            "--threads",
            "1",
            "--quiet",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let started = Instant::now();
    while std::fs::read_to_string(&partial).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            child.try_wait().expect("try_wait").is_none(),
            "ended too early"
        );
        assert!(started.elapsed() < Duration::from_secs(60), "no rows");
        std::thread::sleep(Duration::from_millis(5));
    }
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("wait");
    let err = one_message(&out, 1);
    assert!(
        err.contains("interrupted") && err.contains("--resume"),
        "{err}"
    );
    assert!(
        !target.exists(),
        "an interrupted sweep must not look complete"
    );
    let kept = std::fs::read_to_string(&partial).expect("partial");
    assert!(
        kept.ends_with('\n') && reference.starts_with(&kept),
        "not whole rows"
    );
    let rows = kept.lines().count() - 1;
    assert!((2..12).contains(&rows), "{rows} rows kept");
    let out = stopgo(&[
        "sweep",
        s(&sweep),
        "--out",
        s(&target),
        "--resume",
        "--quiet",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(std::fs::read_to_string(&target).expect("out"), reference);
    assert!(!partial.exists());
}

#[test]
fn a_numerical_blow_up_exits_1_naming_vehicle_and_time_with_the_outputs_whole() {
    let dir = tempfile::tempdir().expect("tempdir");
    // α = 1000 /s at dt = 0.05 s: far beyond RK4's stability limit (α·dt ≈ 2.8), so rounding
    // noise grows ~10^5-fold per step until the state overflows, a few seconds in.
    let mut sc = platoon(3, 20.0);
    sc["vehicles"][0]["model"] =
        json!({"type": "fvdm", "alpha_per_s": 1000.0, "beta_per_s": 0.2, "tau_s": 0.0});
    sc["on_collision"] = json!("continue");
    let scenario = write(dir.path(), "blow.json", &sc);
    let (csv, mcap, sum) = (
        dir.path().join("run.csv"),
        dir.path().join("run.mcap"),
        dir.path().join("summary.json"),
    );
    let out = stopgo(&[
        "run",
        s(&scenario),
        "--quiet",
        "--csv",
        s(&csv),
        "--out",
        s(&mcap),
        "--summary",
        s(&sum),
    ]);
    let err = one_message(&out, 1);
    assert!(err.contains("NaN or infinite"), "{err}");
    let sum = summary(&sum);
    assert_eq!(sum["end"], "non_finite");
    let t_end = sum["t_end_s"].as_f64().expect("t_end_s");
    assert!(t_end > 0.5 && t_end < 15.0, "blew up at {t_end}");
    assert!(err.contains(&format!("at t = {t_end} s")), "{err}");
    // The vehicle named is a follower (1..=3).
    assert!(
        (1..=3).any(|i| err.contains(&format!("vehicle {i} "))),
        "no vehicle in {err}"
    );
    // Whole outputs holding the finite steps before the blow-up.
    let (times, per_frame) = whole_csv(&csv);
    assert_eq!(per_frame, 4);
    assert!(*times.last().expect("frames") < t_end);
    assert_eq!(sum["steps"].as_u64(), Some(times.len() as u64));
    let text = std::fs::read_to_string(&csv).expect("csv");
    assert!(
        !text.contains("NaN") && !text.contains("inf"),
        "non-finite rows written"
    );
    let log = inspect_path(&mcap).expect("MCAP");
    assert!(log.indexed);
    assert_eq!(log.run_end.clone().expect("run_end").reason, "non_finite");
    // The end-of-run event names the vehicle and says the time once.
    let last = log.events.last().expect("the end-of-run event");
    assert!(
        last.message.contains("vehicle") && last.message.matches("at t = ").count() == 1,
        "{}",
        last.message
    );
}

#[test]
fn a_full_disk_exits_1_with_one_message_and_no_partial_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", &platoon(30, 100.0));
    // /dev/full: every write fails with ENOSPC. It is a device, so stopgo writes it in place
    // (a temporary file renamed over it would replace the device).
    // `--out` takes its format from the extension (docs/format.md §7): a link named `.mcap` to the
    // device.
    let links = tempfile::tempdir().expect("tempdir");
    let full_mcap = links.path().join("full.mcap");
    std::os::unix::fs::symlink("/dev/full", &full_mcap).expect("symlink");
    for flag in ["--csv", "--out", "--summary"] {
        let sum = dir.path().join("summary.json");
        let target = if flag == "--out" {
            s(&full_mcap)
        } else {
            "/dev/full"
        };
        let mut args = vec!["run", s(&scenario), "--quiet", flag, target];
        if flag != "--summary" {
            args.extend(["--summary", s(&sum)]);
        }
        let out = stopgo(&args);
        let err = one_message(&out, 1);
        assert!(err.contains("No space left on device"), "{flag}: {err}");
        assert!(
            !sum.exists(),
            "{flag}: a summary of a failed run was written"
        );
        assert_eq!(names(dir.path()), ["run.json"], "{flag}: files left behind");
    }
    let meta = std::fs::metadata("/dev/full").expect("/dev/full");
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        assert!(meta.file_type().is_char_device(), "/dev/full was replaced");
    }
    let _ = meta;
}

#[test]
fn a_file_size_limit_mid_run_leaves_no_partial_file_and_finishes_the_log() {
    // A full disk on an ordinary file: RLIMIT_FSIZE makes writes past 256 kB fail with EFBIG
    // (SIGXFSZ ignored, which exec keeps), as ENOSPC would on a full file system.
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", &platoon(50, 100.0));
    let (csv, mcap, sum) = (
        dir.path().join("run.csv"),
        dir.path().join("run.mcap"),
        dir.path().join("summary.json"),
    );
    let out = Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 512 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_stopgo"))
        .args([
            "run",
            s(&scenario),
            "--quiet",
            "--csv",
            s(&csv),
            "--out",
            s(&mcap),
        ])
        .args(["--summary", s(&sum)])
        .output()
        .expect("sh");
    let err = one_message(&out, 1);
    assert!(err.contains("File too large"), "{err}");
    // The CSV (10 MB if whole) hit the limit first: neither it nor the summary is written,
    // no temporary file is left, and the MCAP log is finished with what was simulated.
    assert_eq!(
        names(dir.path()),
        ["run.json", "run.mcap"],
        "partial files left"
    );
    let log = inspect_path(&mcap).expect("the log is kept and readable");
    assert!(log.indexed, "the log was not finished");
    let end = log.run_end.clone().expect("run_end");
    assert!(end.interrupted, "a cut run must not look complete");
    assert_eq!(end.reason, "output_failed", "nobody interrupted it");
    let frames = end.frames.expect("frames");
    assert!(frames > 0 && frames < 2001, "{frames} frames");
    assert_eq!(
        log.topic("/platoon/state").map(|t| t.messages),
        Some(frames)
    );
}

#[test]
fn a_plain_file_size_limit_is_a_write_error_not_a_signal() {
    // `ulimit -f` without trapping SIGXFSZ: the signal would kill the process (status 153
    // in a shell) with its temporary files left; stopgo ignores it and reports the error.
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", &platoon(50, 100.0));
    let (csv, sum) = (dir.path().join("run.csv"), dir.path().join("summary.json"));
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -f 200 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_stopgo"))
        .args(["run", s(&scenario), "--quiet", "--csv", s(&csv)])
        .args(["--summary", s(&sum)])
        .output()
        .expect("sh");
    let err = one_message(&out, 1);
    assert!(err.contains("File too large"), "{err}");
    assert_eq!(names(dir.path()), ["run.json"], "partial files left");
}

#[test]
fn an_address_space_limit_is_taken_into_account_before_the_run() {
    // Under `ulimit -v` a million vehicles (about 3.6 GB) cannot fit in 2 GB: refused up
    // front with the estimate (exit 2), instead of an allocation abort (exit 134) with
    // temporary files left behind.
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "big.json", &platoon(1_000_000, 1.0));
    let csv = dir.path().join("run.csv");
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2000000 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_stopgo"))
        .args(["run", s(&scenario), "--quiet", "--csv", s(&csv)])
        .output()
        .expect("sh");
    let err = one_message(&out, 2);
    assert!(err.contains("vehicles[0].count"), "{err}");
    assert!(err.contains("need about"), "{err}");
    assert_eq!(names(dir.path()), ["big.json"], "partial files left");
}

#[test]
fn absurd_sensor_and_link_rates_are_refused_before_the_first_step() {
    // A rate of 1e308 Hz used to spin inside the first step, deaf to signals.
    let dir = tempfile::tempdir().expect("tempdir");
    let base = json!({"format": 1, "name": "rates", "equilibrium_speed_mps": 20.0,
        "time": {"dt_s": 0.05, "duration_s": 10.0}});
    let perception = json!({"type": "cav", "count": 2,
        "controller": {"type": "acc", "kv": 0.6, "kp": 0.2, "lambda2_s": 1.0},
        "perception": {"rate_hz": 1e308, "gap_sd_m": 0.5}});
    let v2v = json!({"type": "cav", "count": 2,
        "controller": {"type": "cacc", "kv": 0.6, "kp": 0.2, "lambda2_s": 0.6, "ka": 0.8},
        "v2v": {"rate_hz": 1e7}});
    for (group, field) in [
        (perception, "vehicles[0].perception.rate_hz"),
        (v2v, "vehicles[0].v2v.rate_hz"),
    ] {
        let mut scenario = base.clone();
        scenario["vehicles"] = json!([group]);
        let file = write(dir.path(), "rates.json", &scenario);
        let start = Instant::now();
        let out = stopgo(&["run", s(&file), "--quiet"]);
        let err = one_message(&out, 2);
        assert!(err.contains(field), "{err}");
        assert!(err.contains("at most 20000 Hz"), "{err}");
        assert!(start.elapsed() < Duration::from_secs(60));
    }
    // 1000 updates in a step are still taken.
    let mut fine = base.clone();
    fine["vehicles"] = json!([{"type": "cav", "count": 2,
        "controller": {"type": "acc", "kv": 0.6, "kp": 0.2, "lambda2_s": 1.0},
        "perception": {"rate_hz": 20000.0}}]);
    let file = write(dir.path(), "fine.json", &fine);
    let out = stopgo(&["run", s(&file), "--quiet"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_sweep_whose_reader_leaves_early_is_no_failure() {
    use std::io::{BufRead, BufReader};
    // `stopgo sweep grid.json | head -1`: the rows meet a closed pipe.
    let dir = tempfile::tempdir().expect("temp dir");
    write(dir.path(), "base.json", &platoon(20, 5.0));
    let sweep = write(
        dir.path(),
        "grid.json",
        &json!({"format": 1, "scenario": "base.json",
            "axes": [{"pointer": "/seed", "range": [0, 4000]}]}),
    );
    let mut child = bin()
        .args(["sweep", s(&sweep), "--quiet", "--threads", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("the header");
    // The read end is closed here, with most rows still to come.
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!first.is_empty());
    assert!(err.is_empty(), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}

#[test]
fn an_output_folder_that_cannot_be_written_exits_1_before_running() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", &platoon(3, 5.0));
    // /proc refuses new files even to root.
    let out = stopgo(&[
        "run",
        s(&scenario),
        "--quiet",
        "--csv",
        "/proc/stopgo-run.csv",
    ]);
    let err = one_message(&out, 1);
    assert!(
        err.contains("/proc/stopgo-run.csv") && err.contains("cannot create"),
        "{err}"
    );
    assert!(!Path::new("/proc/stopgo-run.csv").exists());
    // A read-only folder: only meaningful where permissions bind (not for root).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.path().join("ro");
        std::fs::create_dir(&ro).expect("mkdir");
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).expect("chmod");
        if std::fs::write(ro.join("probe"), "x").is_ok() {
            eprintln!(
                "note: permissions do not bind here (root): the read-only folder case is skipped"
            );
        } else {
            let target = ro.join("run.csv");
            let out = stopgo(&["run", s(&scenario), "--quiet", "--csv", s(&target)]);
            let err = one_message(&out, 1);
            assert!(err.contains("Permission denied"), "{err}");
            assert!(names(&ro).is_empty());
        }
        let _ = std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755));
    }
    assert_eq!(names(dir.path()), ["ro", "run.json"]);
}

/// `stopgo run` of `scenario` with `--csv /dev/full --out run.mcap`: its one message (exit
/// 1) and the log it kept.
fn csv_on_dev_full_beside_a_log(scenario: &Value) -> (String, stopgo_sinks::inspect::LogSummary) {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", scenario);
    let mcap = dir.path().join("run.mcap");
    let out = stopgo(&[
        "run",
        s(&scenario),
        "--quiet",
        "--csv",
        "/dev/full",
        "--out",
        s(&mcap),
    ]);
    let err = one_message(&out, 1);
    let log = inspect_path(&mcap).expect("the log is kept and readable");
    (err, log)
}

#[test]
fn a_csv_failing_mid_run_ends_the_log_as_output_failed_not_interrupted() {
    // The CSV (2.4 MB if whole) fails once its buffer first reaches /dev/full; the MCAP log is
    // finished with what was simulated and must say why the run stopped: nobody pressed Ctrl-C.
    let (err, log) = csv_on_dev_full_beside_a_log(&platoon(30, 100.0));
    assert!(err.contains("No space left on device"), "{err}");
    assert!(log.indexed, "the log was not finished");
    let end = log.run_end.clone().expect("run_end");
    assert_eq!(end.reason, "output_failed");
    assert!(end.interrupted, "a cut run must not look complete");
    let frames = end.frames.expect("frames");
    assert!(
        frames > 0 && frames < 2001,
        "{frames} frames: not cut mid-run"
    );
    let last = log.events.last().expect("the end-of-run event");
    assert_eq!((last.name.as_str(), last.level), ("run", 4), "{last:?}");
    assert!(
        last.message.contains("could not be written")
            && last.message.contains("No space left on device")
            && !last.message.contains("interrupted"),
        "{}",
        last.message
    );
}

#[test]
fn a_csv_failing_only_at_its_last_write_still_ends_the_log_as_output_failed() {
    // 41 frames of 4 vehicles: the whole CSV sits in its 1 MB buffer until the run is over,
    // so /dev/full refuses it only when it is flushed. That is before the log is finished,
    // which must then not say `completed`.
    let (err, log) = csv_on_dev_full_beside_a_log(&platoon(3, 2.0));
    assert!(err.contains("/dev/full: No space left on device"), "{err}");
    assert!(
        !err.contains("run.mcap"),
        "only the failed output is named: {err}"
    );
    let end = log.run_end.clone().expect("run_end");
    assert_eq!(end.reason, "output_failed");
    assert_eq!(end.frames, Some(41), "every frame was logged");
}

#[test]
fn a_write_that_fails_mid_run_names_the_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "run.json", &platoon(30, 100.0));
    let out = stopgo(&["run", s(&scenario), "--quiet", "--csv", "/dev/full"]);
    let err = one_message(&out, 1);
    assert!(err.contains("/dev/full"), "{err}");
}

/// Peak resident memory of a process so far (VmHWM), bytes.
fn peak_rss_bytes(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn the_memory_estimate_bounds_what_a_recorded_run_really_uses() {
    // The estimate that refuses a scenario before allocating it (count-1e12.json in the
    // corpus) must be right for the runs it lets through: measured against the peak RSS of
    // a run of 50 000 vehicles writing the CSV and the MCAP log.
    if peak_rss_bytes(std::process::id()).is_none() {
        eprintln!("note: no /proc/PID/status here: the memory measurement is skipped");
        return;
    }
    let n = 50_000u64;
    let dir = tempfile::tempdir().expect("tempdir");
    let scenario = write(dir.path(), "wide.json", &platoon(n as usize, 1e5));
    let csv = dir.path().join("run.csv");
    let mcap = dir.path().join("run.mcap");
    let mut child = bin()
        .args([
            "run",
            s(&scenario),
            "--quiet",
            "--csv",
            s(&csv),
            "--out",
            s(&mcap),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    // Sample the peak while a few hundred frames are simulated and recorded.
    let mut peak = 0;
    let started = Instant::now();
    while started.elapsed() < Duration::from_millis(1500) {
        if let Some(p) = peak_rss_bytes(child.id()) {
            peak = peak.max(p);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    // τ = 0.2 s at dt = 0.05 s: ceil(τ/dt) + 2 = 6 rows of 2 states per follower, value and
    // derivative, 8 bytes each.
    let history = n * 6 * 2 * 2 * 8;
    let estimate = stopgo_scenario::memory::BYTES_PER_VEHICLE as u64 * (n + 1) + history;
    // The program itself (code, allocator, thread stacks) costs some 20 MB whatever the run.
    let fixed = 32 << 20;
    eprintln!("peak RSS {peak} bytes, estimate {estimate} bytes");
    assert!(
        peak <= estimate + fixed,
        "the estimate {estimate} is below the real {peak}"
    );
    assert!(
        2 * peak >= estimate,
        "the estimate {estimate} is more than twice the real {peak}"
    );
}

#[test]
fn a_reader_that_leaves_early_is_no_failure() {
    use std::io::Read;
    // `stopgo run big.json | head`: the summary of 2000 vehicles (~900 kB) is far more than a
    // pipe holds, so the writer meets the closed pipe. (`stopgo schema`, 30 kB, fits in the
    // pipe and could not fail this way.)
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = write(dir.path(), "big.json", &platoon(2000, 0.1));
    let args = ["run", s(&scenario), "--quiet"];
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut head = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout")
        .read_exact(&mut head)
        .expect("the first bytes");
    // The pipe's read end is closed here.
    let out = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.is_empty(), "{args:?}: {err}");
    assert_eq!(out.status.code(), Some(0), "{args:?}");
}
