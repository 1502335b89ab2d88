//! `tools/slurm/sweep.sh` on a real Slurm cluster: a sweep submitted as a job array of four
//! shards and a merge job, one shard requeued while it runs, and the merged CSV byte for byte
//! the single-process `stopgo sweep` of the same file.
//!
//! The cluster is the single node `tools/slurm/cluster.sh start` runs (`.ci/run` starts it
//! and sets `STOPGO_SLURM` to its state folder). Without `STOPGO_SLURM` the test says so in
//! one line and passes, so `cargo test` on a machine without Slurm still does; with it set,
//! a cluster that does not answer is a failure.
//!
//! Its own test binary: it only runs `stopgo` and the scripts, and keeps the CLI suite's
//! binary free of a test that waits on a scheduler.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::thread;
use std::time::{Duration, Instant};

use serde_json::json;

const TASKS: usize = 4;
/// The shard requeued while it runs.
const REQUEUED: usize = 1;
/// Generous: the whole array takes seconds; a stuck scheduler must fail, not hang.
const TIMEOUT: Duration = Duration::from_secs(300);

/// The running `sweep.sh` and its jobs: on a failed assertion the script is stopped and the
/// jobs are cancelled, so nothing of the test outlives it.
struct Submission {
    child: Child,
    conf: PathBuf,
    jobs: Vec<String>,
}

impl Drop for Submission {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if !self.jobs.is_empty() {
            let _ = Command::new("scancel")
                .args(&self.jobs)
                .env("SLURM_CONF", &self.conf)
                .output();
        }
    }
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The folder of the stopgo binary under test, first on PATH: the scripts and the jobs
/// (which inherit the submitting environment) find it there.
fn path_with_stopgo() -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_stopgo"));
    let dir = bin.parent().expect("binary folder");
    match std::env::var("PATH") {
        Ok(p) => format!("{}:{p}", dir.display()),
        Err(_) => dir.display().to_string(),
    }
}

/// A Slurm client command against the test cluster.
fn slurm(conf: &Path, program: &str, args: &[&str]) -> Output {
    Command::new(program)
        .args(args)
        .env("SLURM_CONF", conf)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"))
}

fn text(out: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// `scontrol show job -o` of one array task: `(JobState, Restarts)`.
fn task_state(conf: &Path, job: &str) -> (String, u32) {
    let out = slurm(conf, "scontrol", &["show", "job", "-o", job]);
    assert!(
        out.status.success(),
        "scontrol show job {job}: {}",
        text(&out)
    );
    let line = String::from_utf8_lossy(&out.stdout).to_string();
    let field = |name: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(name))
            .unwrap_or_default()
            .to_string()
    };
    let restarts = field("Restarts=").parse().unwrap_or(0);
    (field("JobState="), restarts)
}

/// Complete data rows of a partial CSV (the header and a cut last line not counted).
fn rows_done(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// 24 runs of a platoon of ten delayed drivers behind a CAV, six per shard, each a few
/// tenths of a second: a shard lasts long enough to be caught mid-run.
fn write_sweep(dir: &Path) -> PathBuf {
    let sweep = json!({
        "format": 1,
        "description": "Slurm test: delay against forcing frequency",
        "scenario": {
            "format": 1,
            "name": "slurm-test",
            "equilibrium_speed_mps": 20.1168,
            "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.01, "omega_rad_s": 0.2}]},
            "vehicles": [
                {"type": "cav", "count": 1,
                 "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5,
                                "lambda2_s": 1.125, "lambda3_m": 7.0}},
                {"type": "hdv", "count": 10,
                 "model": {"type": "fvdm", "alpha_per_s": 0.04, "beta_per_s": 0.185,
                           "tau_s": 1.0, "spacing_m": 30.125}}
            ],
            "time": {"dt_s": 0.05, "duration_s": 10000.0}
        },
        "axes": [
            {"pointer": "/vehicles/1/model/tau_s", "linspace": [0.2, 1.2, 4]},
            {"pointer": "/leader/perturbation/0/omega_rad_s", "linspace": [0.1, 0.6, 6]}
        ],
        "frequency_domain": true
    });
    let path = dir.join("grid.json");
    std::fs::write(&path, serde_json::to_string_pretty(&sweep).unwrap()).unwrap();
    path
}

#[test]
fn a_job_array_with_a_requeued_shard_merges_to_the_single_process_sweep() {
    let Some(state) = std::env::var_os("STOPGO_SLURM") else {
        // Straight to the process's stderr: the test harness keeps what `eprintln!` says
        // from a passing test to itself.
        let _ = writeln!(
            std::io::stderr(),
            "slurm: skipped: no Slurm cluster (STOPGO_SLURM is unset; \
             `eval \"$(tools/slurm/cluster.sh start && tools/slurm/cluster.sh env)\"` starts one)"
        );
        return;
    };
    let conf = PathBuf::from(state).join("slurm.conf");
    assert!(
        conf.is_file(),
        "STOPGO_SLURM is set but {} is missing",
        conf.display()
    );
    let ping = slurm(&conf, "scontrol", &["ping"]);
    assert!(
        ping.status.success() && String::from_utf8_lossy(&ping.stdout).contains("is UP"),
        "the cluster of STOPGO_SLURM does not answer: {}",
        text(&ping)
    );

    let dir = tempfile::tempdir().expect("tempdir");
    let sweep = write_sweep(dir.path());
    let single = dir.path().join("single.csv");
    let out = Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(["sweep", sweep.to_str().unwrap(), "--quiet", "--out"])
        .arg(&single)
        .output()
        .expect("run stopgo");
    assert!(out.status.success(), "single-process sweep: {}", text(&out));

    let merged = dir.path().join("merged.csv");
    let work = dir.path().join("work");
    let child = Command::new("bash")
        .arg(repo().join("tools/slurm/sweep.sh"))
        .arg(&sweep)
        .arg(&merged)
        .args(["--tasks", &TASKS.to_string(), "--timeout", "300", "--work"])
        .arg(&work)
        .env("PATH", path_with_stopgo())
        .env("SLURM_CONF", &conf)
        .env("STOPGO_SLURM_POLL_S", "0.5")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run tools/slurm/sweep.sh");
    let mut run = Submission {
        child,
        conf: conf.clone(),
        jobs: Vec::new(),
    };
    // The script's lines, as they come: the first names the array job.
    let (tx, rx) = mpsc::channel();
    let stdout = run.child.stdout.take().expect("piped stdout");
    let reader = thread::spawn(move || {
        let mut all = Vec::new();
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line.clone());
            all.push(line);
        }
        all
    });
    let started = Instant::now();
    let array = loop {
        let Ok(line) = rx.recv_timeout(TIMEOUT) else {
            let _ = run.child.kill();
            let mut stderr = String::new();
            if let Some(mut e) = run.child.stderr.take() {
                let _ = e.read_to_string(&mut stderr);
            }
            panic!("sweep.sh named no array job: {stderr}");
        };
        // `stopgo-slurm: array job 12 (4 tasks), merge job 13; logs in …`
        if let Some(rest) = line.strip_prefix("stopgo-slurm: array job ") {
            let mut words = rest.split_whitespace();
            let array = words.next().expect("job id").to_string();
            if let Some(merge) = words.nth(4) {
                run.jobs.push(merge.trim_end_matches(';').to_string());
            }
            run.jobs.push(array.clone());
            break array;
        }
    };

    // Requeue the shard once it has written some rows and before it has finished: the
    // second attempt must resume them.
    let task = format!("{array}_{REQUEUED}");
    let partial = work.join(format!("parts/part-{REQUEUED}.csv.partial"));
    loop {
        assert!(
            started.elapsed() < TIMEOUT,
            "task {task} never ran with rows written"
        );
        let (state, _) = task_state(&conf, &task);
        assert!(
            state == "PENDING" || state == "RUNNING",
            "task {task} ended ({state}) before it could be requeued: the shards are too short"
        );
        if state == "RUNNING" && rows_done(&partial) >= 1 {
            break;
        }
        thread::sleep(Duration::from_millis(50));
    }
    let requeue = slurm(&conf, "scontrol", &["requeue", &task]);
    assert!(
        requeue.status.success(),
        "scontrol requeue: {}",
        text(&requeue)
    );
    let rows_before = rows_done(&partial);
    // Slurm holds a requeued job back for a while before it may start again; let it go.
    loop {
        assert!(started.elapsed() < TIMEOUT, "task {task} never came back");
        let (state, restarts) = task_state(&conf, &task);
        if state == "PENDING" && restarts >= 1 {
            break;
        }
        thread::sleep(Duration::from_millis(50));
    }
    let go = slurm(
        &conf,
        "scontrol",
        &["update", &format!("JobId={task}"), "StartTime=now"],
    );
    assert!(
        go.status.success(),
        "scontrol update StartTime: {}",
        text(&go)
    );

    let status = run.child.wait().expect("wait for sweep.sh");
    let lines = reader.join().expect("stdout reader");
    let mut stderr = String::new();
    if let Some(mut e) = run.child.stderr.take() {
        let _ = e.read_to_string(&mut stderr);
    }
    assert!(
        status.success(),
        "sweep.sh failed: {status:?}\n{}\n{stderr}",
        lines.join("\n")
    );

    // The requeued shard ran twice, and its second attempt resumed the rows of the first
    // (its log is appended to, so both attempts are in it).
    let (state, restarts) = task_state(&conf, &task);
    assert_eq!((state.as_str(), restarts), ("COMPLETED", 1), "task {task}");
    let log = std::fs::read_to_string(work.join(format!("logs/task-{REQUEUED}.log")))
        .expect("the requeued task's log");
    assert!(
        log.contains(&format!("task {REQUEUED}/{TASKS} on"))
            && log.contains(", restart 0,")
            && log.contains(", restart 1,"),
        "both attempts in the log:\n{log}"
    );
    let resumed: usize = log
        .lines()
        .find_map(|l| {
            let (_, rest) = l.split_once(" resumed")?.0.rsplit_once(", ")?;
            rest.parse().ok()
        })
        .unwrap_or_else(|| panic!("the second attempt resumed rows:\n{log}"));
    assert!(
        resumed >= rows_before.max(1),
        "resumed {resumed} rows, {rows_before} were done when requeued:\n{log}"
    );

    let a = std::fs::read(&single).expect("single-process CSV");
    let b = std::fs::read(&merged).expect("merged CSV");
    assert_eq!(
        String::from_utf8_lossy(&b),
        String::from_utf8_lossy(&a),
        "merged CSV against the single-process sweep"
    );
    assert_eq!(a, b);
    assert_eq!(
        String::from_utf8_lossy(&a).lines().count(),
        1 + 24,
        "header and 24 runs"
    );
}
