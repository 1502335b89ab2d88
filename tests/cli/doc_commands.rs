//! Every `stopgo …` command line the user is shown — in README.md, docs/*.md,
//! scenarios/README.md and the examples of each sub-command's `--help` — must still work:
//! (a) every repository path it names (scenarios/…, reference/…, tools/…, benches/…) exists,
//! and (b) it parses: each of its flags is one its sub-command's `--help` lists, and the
//! quick ones (`analyze`, `validate`, `schema`, `--help`) are run with the real binary in an
//! empty directory and must exit 0, or the status their comment names (`# exit 1 …`).
//! Synopses (`stopgo run SCENARIO [--csv F.csv]`), commands on files made by an earlier
//! command and slow commands (`run`, `sweep`, `optimize`, `plot`, `metrics`, `inspect`) are
//! checked for paths and flags only.
//!
//! Hand-written rather than `trycmd`: trycmd compares whole outputs, which these docs do
//! not show (docs/decisions.md).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::stopgo;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Path prefixes that name files of the repository.
const REPO_DIRS: [&str; 4] = ["scenarios/", "reference/", "tools/", "benches/"];

/// Sub-commands run for real: each takes well under a second on the shipped scenarios.
const RUN: [&str; 3] = ["analyze", "validate", "schema"];

/// One command line and where it was found.
#[derive(Debug, Clone)]
struct Doc {
    source: String,
    /// Words after `stopgo`, up to a redirection, pipe or comment.
    words: Vec<String>,
    /// The comment after `#`, if any.
    comment: String,
    /// Named in prose (`stopgo analyze --json`): a reference to a command, often without
    /// its arguments, so checked but never run.
    inline: bool,
}

/// Shell-like words: quotes group, `\` at a line's end was already joined.
fn shell_words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut quote: Option<char> = None;
    let mut any = false;
    for c in line.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '\'' | '"') => {
                quote = Some(c);
                any = true;
            }
            (None, c) if c.is_whitespace() => {
                if any || !word.is_empty() {
                    out.push(std::mem::take(&mut word));
                }
                any = false;
            }
            (None, c) => word.push(c),
        }
    }
    if any || !word.is_empty() {
        out.push(word);
    }
    out
}

/// The `stopgo` command in a line of shell, if it is one: `stopgo …`, `cargo run [--release]
/// -- …`, `target/release/stopgo …`, possibly behind `$` or `/usr/bin/time -v`.
fn command_of(line: &str, source: String) -> Option<Doc> {
    let (code, comment) = match line.find(" #") {
        Some(i) => (&line[..i], line[i + 2..].trim().to_string()),
        None => (line, String::new()),
    };
    let words = shell_words(code);
    let mut i = 0;
    while i < words.len() && matches!(words[i].as_str(), "$" | "/usr/bin/time" | "time" | "-v") {
        i += 1;
    }
    let rest: &[String] = if words
        .get(i)
        .is_some_and(|w| w == "stopgo" || w.ends_with("/stopgo"))
    {
        &words[i + 1..]
    } else if words.get(i).is_some_and(|w| w == "cargo")
        && words.get(i + 1).is_some_and(|w| w == "run")
    {
        let dashes = words.iter().position(|w| w == "--")?;
        &words[dashes + 1..]
    } else {
        return None;
    };
    // `stopgo (binary: …)` names the program, not a command.
    if rest
        .first()
        .is_some_and(|w| !w.starts_with(|c: char| c.is_ascii_alphanumeric() || c == '-'))
    {
        return None;
    }
    let end = rest
        .iter()
        .position(|w| {
            matches!(w.as_str(), "|" | "&&" | ";" | "||")
                || w.starts_with('>')
                || w.starts_with("2>")
                || w.starts_with('<')
        })
        .unwrap_or(rest.len());
    Some(Doc {
        source,
        words: rest[..end].to_vec(),
        comment,
        inline: false,
    })
}

/// Command lines of a markdown file: lines of fenced blocks (with `\` continuations) and
/// inline code spans, which may run over a line break.
fn markdown_commands(rel: &str) -> Vec<Doc> {
    let text = std::fs::read_to_string(repo().join(rel)).expect("read doc");
    let mut out = Vec::new();
    let mut prose = String::new();
    let mut fenced = false;
    let mut pending: Option<(usize, String)> = None;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            prose.push('\n');
            continue;
        }
        if !fenced {
            prose.push_str(line);
            prose.push('\n');
            continue;
        }
        prose.push('\n');
        let (start, mut joined) = pending.take().unwrap_or((n + 1, String::new()));
        let body = line.trim();
        if let Some(head) = body.strip_suffix('\\') {
            joined.push_str(head);
            joined.push(' ');
            pending = Some((start, joined));
            continue;
        }
        joined.push_str(body);
        out.extend(command_of(&joined, format!("{rel}:{start}")));
    }
    // Inline spans: `…` pairs outside fences; a table's `\|` is a `|`.
    let mut rest = prose.as_str();
    let mut line = 1;
    while let Some(open) = rest.find('`') {
        line += rest[..open].matches('\n').count();
        let after = &rest[open + 1..];
        let Some(close) = after.find('`') else { break };
        let span = after[..close].replace("\\|", "|").replace('\n', " ");
        let command = command_of(span.trim(), format!("{rel}:{line}"));
        out.extend(command.map(|d| Doc { inline: true, ..d }));
        line += after[..close].matches('\n').count();
        rest = &after[close + 1..];
    }
    out
}

/// The docs the user reads.
fn doc_files() -> Vec<String> {
    let mut files = vec!["README.md".to_string(), "scenarios/README.md".to_string()];
    let mut docs: Vec<String> = std::fs::read_dir(repo().join("docs"))
        .expect("docs/")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

fn help(path: &[&str]) -> String {
    let mut args: Vec<&str> = path.to_vec();
    args.push("--help");
    let out = stopgo(&args);
    assert!(out.status.success(), "stopgo {args:?} failed");
    String::from_utf8(out.stdout).expect("utf-8 help")
}

/// Names listed under `Commands:` in a help text.
fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with(' '))
        // A name is indented by two; deeper lines continue a description.
        .filter(|l| l.len() - l.trim_start().len() == 2)
        .filter_map(|l| l.split_whitespace().next())
        .filter(|&c| c != "help")
        .map(str::to_string)
        .collect()
}

/// Flags listed in a help text's options (`-o, --out <FILE>`, `--force`).
fn flags(help: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in help.lines() {
        let l = line.trim_start();
        if !l.starts_with('-') {
            continue;
        }
        for word in l.split([' ', ',']) {
            let name = word.split(['=', '<', '[']).next().unwrap_or("");
            if name.starts_with("--") || (name.len() == 2 && name.starts_with('-')) {
                out.insert(name.to_string());
            } else if !name.is_empty() {
                break;
            }
        }
    }
    out
}

/// The CLI as its help texts describe it.
struct Cli {
    /// Flags by command path (`run`, `plot trajectory`); `""` is the top level.
    flags: BTreeMap<String, BTreeSet<String>>,
    commands: Vec<String>,
    plot_kinds: Vec<String>,
    /// `stopgo …` example lines of every help text.
    examples: Vec<Doc>,
}

fn cli() -> Cli {
    let top = help(&[]);
    let commands = subcommands(&top);
    let mut map = BTreeMap::new();
    map.insert(String::new(), flags(&top));
    let mut examples = Vec::new();
    let mut plot_kinds = Vec::new();
    let mut add = |path: &[&str], text: &str, map: &mut BTreeMap<String, BTreeSet<String>>| {
        map.insert(path.join(" "), flags(text));
        for line in text.lines() {
            examples.extend(command_of(
                line.trim(),
                format!("stopgo {} --help", path.join(" ")),
            ));
        }
    };
    for c in &commands {
        let text = help(&[c]);
        add(&[c], &text, &mut map);
        if c == "plot" {
            plot_kinds = subcommands(&text);
            for k in &plot_kinds {
                add(&[c, k], &help(&[c, k]), &mut map);
            }
        }
    }
    assert!(
        commands.len() >= 8 && plot_kinds.len() >= 6,
        "{commands:?} {plot_kinds:?}"
    );
    Cli {
        flags: map,
        commands,
        plot_kinds,
        examples,
    }
}

/// A placeholder such as `SCENARIO`, `F.csv`, `A:B:N` or `scenarios/NAME.json`: a word in
/// capitals.
fn is_placeholder(word: &str) -> bool {
    // A shell variable (`scenarios/paper-$p.json`) is one too.
    word.contains('$')
        || word
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .any(|w| {
                w.chars().any(|c| c.is_ascii_uppercase())
                    && !w.chars().any(|c| c.is_ascii_lowercase())
            })
}

/// A word without a synopsis' brackets and ellipses.
fn bare(word: &str) -> &str {
    word.trim_start_matches('[')
        .trim_end_matches("...")
        .trim_end_matches(']')
        .trim_end_matches("...")
}

/// What is wrong with a command, if anything; `Ok(true)` when it was run.
fn check(doc: &Doc, cli: &Cli, tmp: &Path) -> Result<bool, String> {
    let words: Vec<&str> = doc
        .words
        .iter()
        .map(|w| bare(w))
        .filter(|w| !w.is_empty())
        .collect();
    // The command path: a sub-command, and for `plot` its kind.
    let mut path: Vec<&str> = Vec::new();
    let mut placeholder = false;
    if let Some(&first) = words.first().filter(|w| !w.starts_with('-')) {
        if cli.commands.iter().any(|c| c == first) {
            path.push(first);
            if first == "plot" {
                match words.get(1).filter(|w| !w.starts_with('-')) {
                    Some(&k) if cli.plot_kinds.iter().any(|p| p == k) => path.push(k),
                    Some(&k) if is_placeholder(k) => placeholder = true,
                    Some(&k) => return Err(format!("`plot {k}`: no such kind of plot")),
                    None => {}
                }
            }
        } else if is_placeholder(first) {
            placeholder = true;
        } else {
            return Err(format!("`{first}`: no such sub-command"));
        }
    }
    // Flags known here: the command's, or any plot kind's under `plot KIND`.
    let known: BTreeSet<&str> = if placeholder && path == ["plot"] {
        cli.plot_kinds
            .iter()
            .flat_map(|k| cli.flags[&format!("plot {k}")].iter().map(String::as_str))
            .collect()
    } else if placeholder {
        cli.flags.values().flatten().map(String::as_str).collect()
    } else {
        cli.flags[&path.join(" ")]
            .iter()
            .map(String::as_str)
            .collect()
    };
    let mut runnable = !placeholder && !doc.inline;
    let mut args: Vec<String> = Vec::new();
    for &w in &words {
        for part in w.split('|') {
            let (flag, value) = match part.split_once('=') {
                Some((f, v)) if f.starts_with("--") => (Some(f), Some(v)),
                _ if part.starts_with("--")
                    || (part.len() == 2
                        && part.starts_with('-')
                        && !part[1..].starts_with(|c: char| c.is_ascii_digit())) =>
                {
                    (Some(part), None)
                }
                _ => (None, Some(part)),
            };
            if let Some(f) = flag {
                if !known.contains(f) {
                    return Err(format!(
                        "`{f}` is not a flag of `stopgo {}`",
                        path.join(" ")
                    ));
                }
            }
            let Some(v) = value else { continue };
            if is_placeholder(v) || v.contains('*') {
                runnable = false;
                continue;
            }
            if REPO_DIRS.iter().any(|d| v.starts_with(d)) && !repo().join(v).exists() {
                return Err(format!("{v}: no such file in the repository"));
            }
        }
        if w.contains('|') {
            runnable = false;
        }
        // Run with the repository's files where they are, others are made by earlier steps.
        let (flag, value) = match w.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (format!("{f}="), v),
            _ => (String::new(), w),
        };
        if REPO_DIRS.iter().any(|d| value.starts_with(d)) {
            args.push(format!("{flag}{}", repo().join(value).display()));
        } else {
            if [".json", ".csv", ".mcap"]
                .iter()
                .any(|e| value.ends_with(e))
            {
                runnable = false;
            }
            args.push(w.to_string());
        }
    }
    let quick = path.first().is_some_and(|c| RUN.contains(c)) || words.contains(&"--help");
    if !(runnable && quick) {
        return Ok(false);
    }
    let expected = doc
        .comment
        .split_once("exit ")
        .and_then(|(_, n)| n.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|n| n.parse::<i32>().ok());
    let out = Command::new(env!("CARGO_BIN_EXE_stopgo"))
        .args(&args)
        .current_dir(tmp)
        .output()
        .expect("run stopgo");
    let code = out.status.code();
    if code == Some(0) || (expected.is_some() && code == expected) {
        Ok(true)
    } else {
        Err(format!(
            "exit status {code:?}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

#[test]
fn every_documented_command_names_real_files_and_parses() {
    let cli = cli();
    let mut docs: Vec<Doc> = doc_files()
        .iter()
        .flat_map(|f| markdown_commands(f))
        .collect();
    let from_docs = docs.len();
    docs.extend(cli.examples.iter().cloned());
    let tmp = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    let mut ran = 0;
    for d in &docs {
        match check(d, &cli, tmp.path()) {
            Ok(r) => ran += usize::from(r),
            Err(e) => failures.push(format!("{}: stopgo {}: {e}", d.source, d.words.join(" "))),
        }
    }
    assert!(
        failures.is_empty(),
        "stale command lines:\n{}",
        failures.join("\n")
    );
    // The extractor finds what is there: the README alone shows a dozen commands, and the
    // help texts' examples include `validate`'s three.
    assert!(
        from_docs > 60,
        "only {from_docs} command lines found in the docs"
    );
    assert!(
        cli.examples
            .iter()
            .filter(|d| d.words.first().is_some_and(|w| w == "validate"))
            .count()
            >= 3
    );
    assert!(ran >= 10, "only {ran} commands were run");
}

/// The checker itself: it must refuse what it is there to catch.
#[test]
fn the_checker_refuses_a_missing_file_a_bad_flag_and_a_failing_run() {
    let cli = cli();
    let tmp = tempfile::tempdir().unwrap();
    let doc = |line: &str| command_of(line, "test".into()).expect("a command");
    let check = |line: &str| check(&doc(line), &cli, tmp.path());
    assert_eq!(
        check("stopgo analyze scenarios/paper-het-delay.json --json"),
        Ok(true)
    );
    assert!(check("stopgo analyze scenarios/no-such.json")
        .unwrap_err()
        .contains("no such file"));
    assert!(
        check("stopgo run scenarios/paper-het-delay.json --no-such-flag")
            .unwrap_err()
            .contains("not a flag")
    );
    // A synopsis: flags checked, nothing run.
    assert_eq!(
        check("stopgo run SCENARIO [--csv F.csv] [--seed N]"),
        Ok(false)
    );
    assert!(check("stopgo run SCENARIO [--cvs F.csv]").is_err());
    assert!(check("stopgo plot trajectory run.csv --speed-max 9 --levles 9").is_err());
    assert!(check("stopgo plot KIND INPUT --out F.svg --dpi 200 --xlabel X").is_ok());
    // Run for real: a bad value is caught by the binary, not by the flag list.
    assert!(
        check("stopgo analyze scenarios/paper-het-delay.json --omega -1")
            .unwrap_err()
            .contains("exit status")
    );
    assert_eq!(
        doc("cargo run --release -- run scenarios/x.json --csv a.csv > out # exit 1").words,
        ["run", "scenarios/x.json", "--csv", "a.csv"]
    );
    assert!(check("stopgo frobnicate").is_err());
}
