//! Reading an MCAP log back for `stopgo inspect`: what it holds, without replaying it.
//!
//! The summary section (statistics, channels, chunk, metadata and attachment indexes) gives
//! nearly everything at once; only the chunks that hold `/events` messages are decompressed.
//! A file without a summary is scanned from start to end instead. A file that is not MCAP, or
//! that was cut short (no footer: the writer never finished), is an error, not a guess.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ::mcap::records::{self, Record};
use ::mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use ::mcap::{parse_record, McapError, Summary, MAGIC};
use prost::Message as _;
use serde::{Deserialize, Serialize};

use crate::mcap::schema::{EVENTS_TOPIC, RUN_END_METADATA, SCENARIO_METADATA};

/// Why a log could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("not an MCAP file (it does not start with the MCAP magic bytes)")]
    NotMcap,
    #[error(
        "truncated MCAP file ({bytes} bytes, no footer at the end): the log was never finished \
         (the writer was killed, or the file was cut)"
    )]
    Truncated { bytes: u64 },
    #[error("corrupt MCAP file: {0}")]
    Corrupt(String),
}

/// The largest record, and decompressed chunk, read here: a damaged length field must give an
/// error, not an allocation of exabytes. Far above what a log holds (a chunk is ~4 MiB, the
/// largest message a few MiB for ten thousand vehicles).
const RECORD_LIMIT_BYTES: usize = 256 << 20;

impl From<McapError> for InspectError {
    fn from(e: McapError) -> Self {
        match e {
            McapError::UnexpectedEof | McapError::BadFooter => InspectError::Truncated { bytes: 0 },
            other => InspectError::Corrupt(other.to_string()),
        }
    }
}

/// One channel of the log.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TopicSummary {
    pub topic: String,
    /// Schema name, e.g. `foxglove.SceneUpdate`; empty for a schemaless channel.
    pub schema: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub messages: u64,
}

/// The `scenario` metadata record.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ScenarioSummary {
    pub name: Option<String>,
    pub seed: Option<u64>,
    pub stopgo_version: Option<String>,
    /// Where the scenario came from.
    pub file: Option<String>,
}

/// The `run_end` metadata record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEndSummary {
    /// `completed`, `collision`, `interrupted`, `non_finite`, `output_failed` or `aborted`.
    pub reason: String,
    /// True unless the run reached its duration.
    pub interrupted: bool,
    pub steps: Option<u64>,
    pub t_end_s: Option<f64>,
    /// Recorded frames in the log.
    pub frames: Option<u64>,
    pub wall_s: Option<f64>,
}

/// One `/events` message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EventSummary {
    pub t_s: f64,
    /// Foxglove log level: 2 info, 3 warning, 4 error.
    pub level: u32,
    /// `collision`, `ttc_below_threshold`, `spacing_below_min`, `spacing_above_max`, `run`.
    pub name: String,
    pub vehicle: Option<u64>,
    pub message: String,
}

/// An attachment.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AttachmentSummary {
    pub name: String,
    pub media_type: String,
    pub bytes: u64,
}

/// What a log holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogSummary {
    pub file_bytes: u64,
    /// Whether the summary section was read (false: the file was scanned).
    pub indexed: bool,
    /// The writing library, from the header.
    pub library: String,
    pub topics: Vec<TopicSummary>,
    pub messages: u64,
    pub chunks: u64,
    /// Chunk compressions (e.g. `zstd`), each once.
    pub compression: Vec<String>,
    /// First and last `log_time`, ns; `None` without messages.
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    pub duration_s: Option<f64>,
    pub scenario: Option<ScenarioSummary>,
    pub run_end: Option<RunEndSummary>,
    pub attachments: Vec<AttachmentSummary>,
    /// Names of every metadata record.
    pub metadata: Vec<String>,
    pub events: Vec<EventSummary>,
}

impl LogSummary {
    /// The channel on `topic`, if any.
    pub fn topic(&self, topic: &str) -> Option<&TopicSummary> {
        self.topics.iter().find(|t| t.topic == topic)
    }
}

/// Reads the log at `path`.
pub fn inspect_path(path: &Path) -> Result<LogSummary, InspectError> {
    let bytes = std::fs::read(path).map_err(|source| InspectError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    inspect_bytes(&bytes)
}

/// Reads a log held in memory.
pub fn inspect_bytes(bytes: &[u8]) -> Result<LogSummary, InspectError> {
    if !bytes.starts_with(MAGIC) {
        return Err(InspectError::NotMcap);
    }
    let truncated = InspectError::Truncated {
        bytes: bytes.len() as u64,
    };
    if bytes.len() < 2 * MAGIC.len() || !bytes.ends_with(MAGIC) {
        return Err(truncated);
    }
    // The mcap reader trusts the offsets it reads; a forged index could make it slice out of
    // range. Catch that rather than crash on a bad file.
    let read = std::panic::catch_unwind(|| read_log(bytes));
    match read {
        Ok(Err(InspectError::Truncated { .. })) => Err(truncated),
        Ok(result) => result,
        Err(_) => Err(InspectError::Corrupt(
            "the MCAP reader failed on an inconsistent index".into(),
        )),
    }
}

fn read_log(bytes: &[u8]) -> Result<LogSummary, InspectError> {
    let mut out = LogSummary {
        file_bytes: bytes.len() as u64,
        indexed: false,
        library: String::new(),
        topics: Vec::new(),
        messages: 0,
        chunks: 0,
        compression: Vec::new(),
        start_ns: None,
        end_ns: None,
        duration_s: None,
        scenario: None,
        run_end: None,
        attachments: Vec::new(),
        metadata: Vec::new(),
        events: Vec::new(),
    };
    if let Some(Ok(Record::Header(header))) = ::mcap::read::LinearReader::new(bytes)?.next() {
        out.library = header.library;
    }
    match Summary::read(bytes)? {
        Some(summary) if summary.stats.is_some() => read_indexed(bytes, &summary, &mut out)?,
        _ => read_linear(bytes, &mut out)?,
    }
    out.duration_s = match (out.start_ns, out.end_ns) {
        (Some(a), Some(b)) => Some(b.saturating_sub(a) as f64 * 1e-9),
        _ => None,
    };
    out.events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    Ok(out)
}

fn in_file(bytes: &[u8], offset: u64, length: u64) -> bool {
    offset
        .checked_add(length)
        .is_some_and(|end| end <= bytes.len() as u64)
}

fn read_indexed(bytes: &[u8], summary: &Summary, out: &mut LogSummary) -> Result<(), InspectError> {
    out.indexed = true;
    let stats = summary
        .stats
        .as_ref()
        .ok_or_else(|| InspectError::Corrupt("no statistics".into()))?;
    out.messages = stats.message_count;
    out.chunks = u64::from(stats.chunk_count);
    if stats.message_count > 0 {
        out.start_ns = Some(stats.message_start_time);
        out.end_ns = Some(stats.message_end_time);
    }
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    for c in &channels {
        out.topics.push(TopicSummary {
            topic: c.topic.clone(),
            schema: c
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            schema_encoding: c
                .schema
                .as_ref()
                .map(|s| s.encoding.clone())
                .unwrap_or_default(),
            message_encoding: c.message_encoding.clone(),
            messages: stats
                .channel_message_counts
                .get(&c.id)
                .copied()
                .unwrap_or(0),
        });
    }
    for chunk in &summary.chunk_indexes {
        if !out.compression.contains(&chunk.compression) {
            out.compression.push(chunk.compression.clone());
        }
    }
    for index in &summary.metadata_indexes {
        if !in_file(bytes, index.offset, index.length) {
            return Err(InspectError::Corrupt(format!(
                "metadata `{}` lies outside the file",
                index.name
            )));
        }
        add_metadata(&::mcap::read::metadata(bytes, index)?, out);
    }
    for index in &summary.attachment_indexes {
        out.attachments.push(AttachmentSummary {
            name: index.name.clone(),
            media_type: index.media_type.clone(),
            bytes: index.data_size,
        });
    }
    let events: Vec<u16> = channels
        .iter()
        .filter(|c| c.topic == EVENTS_TOPIC)
        .map(|c| c.id)
        .collect();
    for chunk in &summary.chunk_indexes {
        if !events
            .iter()
            .any(|id| chunk.message_index_offsets.contains_key(id))
        {
            continue;
        }
        if !in_file(bytes, chunk.chunk_start_offset, chunk.chunk_length) {
            return Err(InspectError::Corrupt(
                "a chunk index points outside the file".into(),
            ));
        }
        let start = chunk.chunk_start_offset as usize;
        let record = &bytes[start..start + chunk.chunk_length as usize];
        let options = LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true);
        for_each_record(record, options, |r| {
            if let Record::Message { header, data } = r {
                if events.contains(&header.channel_id) {
                    out.events.push(parse_event(&data, header.log_time));
                }
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// Every record of `bytes`, chunks decompressed and their CRC checked before any of their
/// records is used (the `mcap` crate's own chunk streaming trusts the lengths it decompresses).
fn for_each_record(
    bytes: &[u8],
    options: LinearReaderOptions,
    mut f: impl FnMut(Record<'_>) -> Result<(), InspectError>,
) -> Result<(), InspectError> {
    let mut reader = LinearReader::new_with_options(
        options
            .with_record_length_limit(RECORD_LIMIT_BYTES)
            .with_prevalidate_chunk_crcs(true),
    );
    let mut rest = bytes;
    loop {
        let need = match reader.next_event() {
            None => return Ok(()),
            Some(Err(e)) => return Err(e.into()),
            Some(Ok(LinearReadEvent::Record { data, opcode })) => {
                f(parse_record(opcode, data)?)?;
                continue;
            }
            Some(Ok(LinearReadEvent::ReadRequest(need))) => need,
        };
        let n = need.min(rest.len());
        reader.insert(n).copy_from_slice(&rest[..n]);
        reader.notify_read(n);
        rest = &rest[n..];
    }
}

fn read_linear(bytes: &[u8], out: &mut LogSummary) -> Result<(), InspectError> {
    // First the file's own records (chunks whole), then the records inside the chunks.
    for_each_record(
        bytes,
        LinearReaderOptions::default().with_emit_chunks(true),
        |r| {
            match r {
                Record::Chunk { header, .. } => {
                    out.chunks += 1;
                    if !out.compression.contains(&header.compression) {
                        out.compression.push(header.compression);
                    }
                }
                Record::Metadata(m) => add_metadata(&m, out),
                Record::Attachment { header, data, .. } => {
                    out.attachments.push(AttachmentSummary {
                        name: header.name,
                        media_type: header.media_type,
                        bytes: data.len() as u64,
                    })
                }
                _ => {}
            }
            Ok(())
        },
    )?;
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut topics: BTreeMap<u16, TopicSummary> = BTreeMap::new();
    let mut events = Vec::new();
    for_each_record(bytes, LinearReaderOptions::default(), |r| {
        match r {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(c) => {
                let (schema, schema_encoding) =
                    schemas.get(&c.schema_id).cloned().unwrap_or_default();
                topics.entry(c.id).or_insert(TopicSummary {
                    topic: c.topic,
                    schema,
                    schema_encoding,
                    message_encoding: c.message_encoding,
                    messages: 0,
                });
            }
            Record::Message { header, data } => {
                let topic = topics.get_mut(&header.channel_id).ok_or_else(|| {
                    InspectError::Corrupt(format!(
                        "a message on channel {} that was never declared",
                        header.channel_id
                    ))
                })?;
                topic.messages += 1;
                out.messages += 1;
                let t = header.log_time;
                out.start_ns = Some(out.start_ns.map_or(t, |s| s.min(t)));
                out.end_ns = Some(out.end_ns.map_or(t, |e| e.max(t)));
                if topic.topic == EVENTS_TOPIC {
                    events.push(parse_event(&data, t));
                }
            }
            _ => {}
        }
        Ok(())
    })?;
    out.events = events;
    out.topics = topics.into_values().collect();
    Ok(())
}

fn add_metadata(m: &records::Metadata, out: &mut LogSummary) {
    out.metadata.push(m.name.clone());
    let get = |key: &str| m.metadata.get(key).cloned();
    if m.name == SCENARIO_METADATA {
        out.scenario = Some(ScenarioSummary {
            name: get("name"),
            seed: get("seed").and_then(|s| s.parse().ok()),
            stopgo_version: get("stopgo_version"),
            file: get("file"),
        });
    } else if m.name == RUN_END_METADATA {
        out.run_end = Some(RunEndSummary {
            reason: get("reason").unwrap_or_default(),
            interrupted: get("interrupted").is_none_or(|s| s != "false"),
            steps: get("steps").and_then(|s| s.parse().ok()),
            t_end_s: get("t_end_s").and_then(|s| s.parse().ok()),
            frames: get("frames").and_then(|s| s.parse().ok()),
            wall_s: get("wall_s").and_then(|s| s.parse().ok()),
        });
    }
}

/// The vehicle an `/events` text is about: the first `vehicle N` in it (stopgo's texts name
/// their vehicle first: `t = 12.300 s: vehicle 3 (hdv): TTC …`).
fn vehicle_of(message: &str) -> Option<u64> {
    let at = message.find("vehicle ")?;
    let digits: String = message[at + "vehicle ".len()..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().ok()
}

/// Reads a `foxglove.Log` message, tolerating any that another writer produced.
fn parse_event(data: &[u8], log_time_ns: u64) -> EventSummary {
    let t_from_log_time = log_time_ns as f64 * 1e-9;
    match foxglove::messages::Log::decode(data) {
        Ok(log) => EventSummary {
            t_s: log
                .timestamp
                .map_or(t_from_log_time, |t| t.total_nanos() as f64 * 1e-9),
            level: u32::try_from(log.level).unwrap_or(0),
            vehicle: if log.name == "run" {
                None
            } else {
                vehicle_of(&log.message)
            },
            name: log.name,
            message: log.message,
        },
        Err(_) => EventSummary {
            t_s: t_from_log_time,
            level: 0,
            name: String::new(),
            vehicle: None,
            message: "(not a protobuf foxglove.Log message)".into(),
        },
    }
}
