//! The bad-input corpus (`tests/bad-input/`): every case found by hand or by the fuzzers, with
//! the exit status and the message the contract asks for.
//!
//! The scenario files of it (a run with nothing but outputs asked for) are the scenario crate's
//! to refuse: `crates/scenario/tests/corpus.rs` checks their messages, and one test here that
//! a refused scenario exits with status 2 and an accepted one with 0. Every other case
//! (trajectories, sweeps, command-line flags, output paths) runs through the binary here: the
//! exit status is the expected one (never
//! 101, a panic, nor 134, an abort); stderr holds exactly one line, starting `stopgo: `, naming
//! the file (unless the case says otherwise) and holding every fragment listed; no output file
//! appears when the input is refused (nor any temporary `.part`); and the case ends within
//! [`CASE_TIMEOUT`] under a 4 GiB address-space limit, so a runaway allocation fails fast
//! instead of swapping. Cases marked `pending` document bugs in code owned elsewhere: they are
//! listed and counted, not run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Longest any case may take (far above any case's time: only a hang reaches it).
const CASE_TIMEOUT: Duration = Duration::from_secs(30);
/// Address-space limit for every case, KiB (`ulimit -v`).
const ADDRESS_SPACE_KIB: u64 = 4 << 20;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-input")
}

/// Runs `stopgo ARGS` in `cwd` under the address-space limit, killed after `timeout`.
fn stopgo_limited(args: &[String], cwd: &Path, timeout: Duration) -> Result<Output, String> {
    // `exec` keeps the pid, so the kill below reaches stopgo itself.
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_stopgo"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot start stopgo: {e}"))?;
    let started = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if started.elapsed() > timeout => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(format!("no answer within {timeout:?}: a hang"));
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return Err(format!("wait: {e}")),
        }
    }
    child
        .wait_with_output()
        .map_err(|e| format!("collect the output: {e}"))
}

/// Every file in `dir`, names only, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|it| {
            it.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .map(|a| {
            a.iter()
                .filter_map(Value::as_str)
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// Checks one case; `Err` says what is wrong.
fn run_case(case: &Value, dir: &Path) -> Result<(), String> {
    let file = case["file"].as_str().ok_or("case without a file")?;
    let path = if file.starts_with('/') {
        PathBuf::from(file)
    } else {
        dir.join(file)
    };
    let out = tempfile::tempdir().map_err(|e| e.to_string())?;
    let fill = |s: &str| {
        s.replace("{file}", &path.display().to_string())
            .replace("{out}", &out.path().display().to_string())
    };
    let args: Vec<String> = strings(&case["args"]).iter().map(|a| fill(a)).collect();
    let expected = case["status"].as_i64().ok_or("case without a status")? as i32;
    let before = listing(dir);
    let started = Instant::now();
    let output = stopgo_limited(&args, dir, CASE_TIMEOUT)?;
    let took = started.elapsed();
    let stderr = String::from_utf8_lossy(&output.stderr);
    let status = output.status.code();
    let mut problems = Vec::new();
    if stderr.contains("panicked") || status == Some(101) {
        problems.push("panicked".to_string());
    }
    if status != Some(expected) {
        problems.push(format!("exit status {status:?}, expected {expected}"));
    }
    if expected != 0 {
        let lines: Vec<&str> = stderr.lines().collect();
        if lines.len() != 1 || !lines[0].starts_with("stopgo: ") {
            problems.push(format!(
                "{} lines on stderr, expected one message",
                lines.len()
            ));
        }
        let name = Path::new(file)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if case["names_file"].as_bool() != Some(false) && !stderr.contains(&name) {
            problems.push(format!("the message does not name {name}"));
        }
        for fragment in strings(&case["message"]) {
            let fragment = fill(&fragment);
            if !stderr.contains(&fragment) {
                problems.push(format!("no {fragment:?} in the message"));
            }
        }
        // Refused before anything runs: nothing written anywhere.
        let written = listing(out.path());
        if !written.is_empty() {
            problems.push(format!("refused, yet wrote {written:?}"));
        }
    }
    let after = listing(dir);
    if after != before {
        problems.push(format!(
            "the corpus folder changed: {before:?} -> {after:?}"
        ));
    }
    if problems.is_empty() {
        eprintln!("ok   {:>5} ms  {}: {}", took.as_millis(), file, case["why"]);
        Ok(())
    } else {
        Err(format!(
            "{} ({}): {}\n  stopgo {}\n  stderr: {}",
            file,
            case["why"],
            problems.join("; "),
            args.join(" "),
            stderr.trim_end()
        ))
    }
}

/// The command lines of a scenario case (the scenario crate's tests run those).
const SCENARIO_ARGS: [&[&str]; 2] = [
    &["run", "{file}", "--quiet"],
    &[
        "run",
        "{file}",
        "--quiet",
        "--csv",
        "{out}/run.csv",
        "--summary",
        "{out}/summary.json",
        "--out",
        "{out}/run.mcap",
    ],
];

/// Whether the case is a scenario file's, checked by the scenario crate.
fn is_scenario_case(case: &Value) -> bool {
    let args = strings(&case["args"]);
    SCENARIO_ARGS
        .iter()
        .any(|s| s.iter().copied().eq(args.iter().map(String::as_str)))
}

fn manifest() -> Value {
    let path = corpus_dir().join("cases.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn every_bad_input_but_the_scenario_files_is_refused_as_the_contract_says() {
    let dir = corpus_dir();
    let doc = manifest();
    let cases = doc["cases"].as_array().expect("a list of cases");
    let mut failures = Vec::new();
    let mut pending = Vec::new();
    let mut ran = 0;
    for case in cases.iter().filter(|c| !is_scenario_case(c)) {
        if let Some(why) = case["pending"].as_str() {
            pending.push(format!("{}: {why}", case["file"]));
            continue;
        }
        ran += 1;
        if let Err(e) = run_case(case, &dir) {
            failures.push(e);
        }
    }
    for p in &pending {
        eprintln!("pending  {p}");
    }
    eprintln!("{ran} cases run, {} pending", pending.len());
    assert!(ran >= 30, "only {ran} cases ran");
    assert!(
        failures.is_empty(),
        "{} of {ran} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn a_refused_scenario_exits_with_status_2_and_an_accepted_one_with_0() {
    // One case each way from the corpus: the messages are the scenario crate's to test, the
    // exit status and the one line on stderr the binary's.
    let dir = corpus_dir();
    let doc = manifest();
    let cases = doc["cases"].as_array().expect("a list of cases");
    let first = |status: i64| {
        cases
            .iter()
            .find(|c| is_scenario_case(c) && c["status"] == status && c["pending"].is_null())
            .unwrap_or_else(|| panic!("no scenario case with status {status}"))
    };
    for case in [first(2), first(0)] {
        if let Err(e) = run_case(case, &dir) {
            panic!("{e}");
        }
    }
}

#[test]
fn every_file_of_the_corpus_is_a_case_or_read_by_one() {
    // A file left out of the manifest is a case nobody runs.
    let dir = corpus_dir();
    let doc = manifest();
    let cases = doc["cases"].as_array().expect("a list of cases");
    let mut named: Vec<String> = cases
        .iter()
        .filter_map(|c| c["file"].as_str().map(str::to_string))
        .collect();
    // Traces are read by the scenario of the same stem (trace-nan.json reads trace-nan.csv),
    // and the sweeps' base is valid.json or bom-accepted.json.
    for c in cases {
        if let Some(f) = c["file"].as_str() {
            if let Some(stem) = f.strip_suffix(".json") {
                named.push(format!("{stem}.csv"));
            }
        }
    }
    named.push("trace-ok.csv".into());
    named.push("cases.json".into());
    let orphans: Vec<String> = listing(&dir)
        .into_iter()
        .filter(|f| !named.contains(f))
        .collect();
    assert!(orphans.is_empty(), "files no case uses: {orphans:?}");
}

#[test]
fn the_reliability_table_lists_every_case() {
    // docs/reliability.md is the table of every bad input tried: a case missing from it is a
    // row nobody reads.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reliability.md");
    let doc = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let manifest = manifest();
    let missing: Vec<String> = manifest["cases"]
        .as_array()
        .expect("a list of cases")
        .iter()
        .filter_map(|c| {
            let why = c["why"].as_str()?.replace('|', "\\|");
            let row = format!("| {why} | `{}` |", c["file"].as_str()?);
            (!doc.contains(&row)).then_some(row)
        })
        .collect();
    assert!(
        missing.is_empty(),
        "rows missing from docs/reliability.md: {missing:#?}"
    );
}
