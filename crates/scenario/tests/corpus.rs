//! The bad-input corpus (`tests/bad-input/` of the repository), the scenario files of it: every
//! case that runs a scenario with nothing but its outputs asked for is loaded and prepared
//! here, as `stopgo run` does before it simulates, and refused (or accepted) as the corpus
//! says: the message names the file (unless the case says otherwise) and holds every fragment
//! listed. The other cases (trajectories, sweeps, command-line flags, output paths) belong to
//! the crates and the binary that read them; `tests/cli/corpus.rs` runs those through the
//! binary, and checks the exit statuses.

use std::path::{Path, PathBuf};

use serde_json::Value;
use stopgo_scenario::{LoadedScenario, Overrides, Prepared};

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-input")
}

/// The command lines of a scenario case: `stopgo run FILE` alone, or with the three outputs.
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

/// Whether the case is the scenario crate's: a run of a scenario file, no flag but outputs.
fn is_scenario_case(case: &Value) -> bool {
    let args: Vec<&str> = case["args"]
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    SCENARIO_ARGS.contains(&args.as_slice())
}

/// What `stopgo run` checks before it simulates: the file loaded, the scenario prepared, its
/// summary and its simulation built. `Err` is the message the binary prints after `stopgo: `.
fn prepare(path: &Path) -> Result<(), String> {
    let loaded = LoadedScenario::from_file(path).map_err(|e| e.to_string())?;
    let prepared = Prepared::new(loaded, &Overrides::default()).map_err(|e| e.to_string())?;
    prepared
        .summary_observer()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    prepared.simulation().map_err(|e| e.to_string())?;
    Ok(())
}

/// Checks one case; `Err` says what is wrong.
fn check_case(case: &Value, dir: &Path) -> Result<(), String> {
    let file = case["file"].as_str().ok_or("case without a file")?;
    let path = if file.starts_with('/') {
        PathBuf::from(file)
    } else {
        dir.join(file)
    };
    let expected = case["status"].as_i64().ok_or("case without a status")?;
    let why = &case["why"];
    match (prepare(&path), expected) {
        (Ok(()), 0) => Ok(()),
        (Ok(()), _) => Err(format!("{file} ({why}): accepted, expected a refusal")),
        (Err(message), 0) => Err(format!(
            "{file} ({why}): refused, expected to run: {message}"
        )),
        (Err(message), _) => {
            let mut problems = Vec::new();
            let name = Path::new(file)
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if case["names_file"].as_bool() != Some(false) && !message.contains(&name) {
                problems.push(format!("the message does not name {name}"));
            }
            if message.lines().count() > 1 {
                problems.push("a message of more than one line".to_string());
            }
            let fragments = case["message"].as_array().cloned().unwrap_or_default();
            for fragment in fragments.iter().filter_map(Value::as_str) {
                let fragment = fragment.replace("{file}", &path.display().to_string());
                if !message.contains(&fragment) {
                    problems.push(format!("no {fragment:?} in the message"));
                }
            }
            if problems.is_empty() {
                Ok(())
            } else {
                Err(format!(
                    "{file} ({why}): {}\n  message: {message}",
                    problems.join("; ")
                ))
            }
        }
    }
}

#[test]
fn every_bad_scenario_of_the_corpus_is_refused_with_the_message_it_lists() {
    let dir = corpus_dir();
    let manifest = dir.join("cases.json");
    let text = std::fs::read_to_string(&manifest)
        .unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
    let doc: Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
    let cases = doc["cases"].as_array().expect("a list of cases");
    let mut failures = Vec::new();
    let mut ran = 0;
    for case in cases
        .iter()
        .filter(|c| is_scenario_case(c) && c["pending"].is_null())
    {
        ran += 1;
        if let Err(e) = check_case(case, &dir) {
            failures.push(e);
        }
    }
    // The corpus holds some seventy scenario files; far fewer means the filter went wrong.
    assert!(ran >= 60, "only {ran} scenario cases ran");
    assert!(
        cases
            .iter()
            .any(|c| is_scenario_case(c) && c["status"] == 0),
        "no case of a scenario that must be accepted"
    );
    assert!(
        failures.is_empty(),
        "{} of {ran} cases failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
