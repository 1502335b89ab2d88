//! `stopgo inspect FILE.mcap`: topics, message counts, time span, scenario, how the run ended,
//! events. `--json` prints the same as one JSON object on stdout.

use std::fmt::Write as _;
use std::path::PathBuf;

use stopgo_sinks::inspect::{inspect_path, LogSummary};

use super::CliError;

/// Events listed in the text output (all of them are in `--json`).
const TEXT_EVENTS: usize = 40;

#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// The MCAP log written by `stopgo run --out`.
    pub file: PathBuf,
    /// Print a JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: InspectArgs) -> Result<(), CliError> {
    let summary = inspect_path(&args.file).map_err(|source| CliError::Inspect {
        file: args.file.display().to_string(),
        source,
    })?;
    let text = if args.json {
        serde_json::to_string_pretty(&summary)?
    } else {
        render(&args.file, &summary)
    };
    super::shared::write_stdout(&(text + "\n"))
}

fn level_name(level: u32) -> &'static str {
    match level {
        1 => "debug",
        2 => "info",
        3 => "warning",
        4 => "error",
        5 => "fatal",
        _ => "unknown",
    }
}

fn render(file: &std::path::Path, s: &LogSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "file        {} ({} bytes, {} chunks{}{})",
        file.display(),
        s.file_bytes,
        s.chunks,
        if s.compression.is_empty() {
            String::new()
        } else {
            format!(", {}", s.compression.join("/"))
        },
        if s.indexed {
            ""
        } else {
            ", no summary: scanned"
        }
    );
    if !s.library.is_empty() {
        let _ = writeln!(out, "written by  {}", s.library);
    }
    match &s.scenario {
        Some(sc) => {
            let _ = writeln!(
                out,
                "scenario    {} (seed {}, stopgo {}{})",
                sc.name.as_deref().unwrap_or("?"),
                sc.seed.map_or("?".to_string(), |seed| seed.to_string()),
                sc.stopgo_version.as_deref().unwrap_or("?"),
                sc.file
                    .as_deref()
                    .map(|f| format!(", from {f}"))
                    .unwrap_or_default()
            );
        }
        None => {
            let _ = writeln!(
                out,
                "scenario    none (no `scenario` metadata: not a stopgo log?)"
            );
        }
    }
    match &s.run_end {
        Some(end) => {
            let _ = writeln!(
                out,
                "run         {}{} at t = {} s, {} steps, {} frames{}",
                end.reason,
                // The log's `interrupted` means "not completed"; the reason says how.
                if end.interrupted && end.reason != "interrupted" {
                    " (cut short)"
                } else {
                    ""
                },
                end.t_end_s.map_or("?".to_string(), |t| t.to_string()),
                end.steps.map_or("?".to_string(), |n| n.to_string()),
                end.frames.map_or("?".to_string(), |n| n.to_string()),
                end.wall_s
                    .map(|w| format!(", {w:.3} s wall"))
                    .unwrap_or_default()
            );
        }
        None => {
            let _ = writeln!(out, "run         no `run_end` metadata");
        }
    }
    match (s.start_ns, s.end_ns, s.duration_s) {
        (Some(a), Some(b), Some(d)) => {
            let _ = writeln!(
                out,
                "time        {} s to {} s ({d} s)",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            );
        }
        _ => {
            let _ = writeln!(out, "time        no messages");
        }
    }
    let _ = writeln!(out, "messages    {}", s.messages);
    let width = s.topics.iter().map(|t| t.topic.len()).max().unwrap_or(0);
    let schema_width = s.topics.iter().map(|t| t.schema.len()).max().unwrap_or(0);
    for t in &s.topics {
        let _ = writeln!(
            out,
            "  {:width$}  {:schema_width$}  {:>9}  ({}/{})",
            t.topic, t.schema, t.messages, t.schema_encoding, t.message_encoding
        );
    }
    for a in &s.attachments {
        let _ = writeln!(
            out,
            "attachment  {} ({}, {} bytes)",
            a.name, a.media_type, a.bytes
        );
    }
    let _ = writeln!(out, "events      {}", s.events.len());
    for e in s.events.iter().take(TEXT_EVENTS) {
        let _ = writeln!(
            out,
            "  {:>10.3} s  {:7}  {}",
            e.t_s,
            level_name(e.level),
            e.message
        );
    }
    if s.events.len() > TEXT_EVENTS {
        let _ = writeln!(
            out,
            "  … {} more (all of them with --json)",
            s.events.len() - TEXT_EVENTS
        );
    }
    out.trim_end().to_string()
}
