//! The writing stage of the MCAP log: formatted frames and events into the file.
//!
//! It opens the `mcap` writer (zstd chunks, chunk and message indexes, statistics, summary)
//! and sends every message to the [`LogOutput`]: the file, the live view, or both. The frames,
//! their events and metrics come formatted by [`super::format`].

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use super::error::McapSinkError;
use super::file_writer::{FileOptions, FileWriter};
use super::format::{
    Batch, FormatOptions, Formatted, LogEvent, SafetyOptions, SceneMessages, SceneOptions,
};
use super::log_output::{LogOutput, McapFile};
use super::proto_buf::{log_time_ns, timestamp, ProtoBuf};
use super::schema::{self, level};
use super::McapOptions;
use crate::live::LiveServer;
use foxglove::messages::Log;
use prost::Message as _;
use stopgo_sim::observer::{EndReason, Frame, RunEnd};

/// What the writer keeps of [`RunInfo`](stopgo_sim::observer::RunInfo).
pub(crate) type RunMeta = stopgo_sim::observer::OwnedRunInfo;

/// Checks that the run's description holds together before anything is written.
pub(crate) fn validate(meta: &RunMeta) -> Result<(), McapSinkError> {
    let bad = |msg: String| Err(McapSinkError::RunInfo(msg));
    if meta.kinds.len() != meta.lengths_m.len() {
        return bad(format!(
            "{} vehicle kinds but {} lengths",
            meta.kinds.len(),
            meta.lengths_m.len()
        ));
    }
    if let Some(i) = meta
        .lengths_m
        .iter()
        .position(|l| !(l.is_finite() && *l > 0.0))
    {
        return bad(format!("vehicle {i} has length {} m", meta.lengths_m[i]));
    }
    if let Some(length_m) = meta.ring_length_m {
        if !(length_m.is_finite() && length_m > 0.0) {
            return bad(format!("ring length {length_m} m"));
        }
    }
    if !(meta.dt_s.is_finite() && meta.dt_s > 0.0) {
        return bad(format!("time step {} s", meta.dt_s));
    }
    if meta.record_every == 0 {
        return bad("record_every is 0".into());
    }
    Ok(())
}

/// Channel slots, in the order of [`schema::channels`].
const STATE: usize = 0;
const SCENE: usize = 1;
const TF: usize = 2;
const EVENTS: usize = 3;
const METRICS: usize = 4;

pub(crate) struct LogWriter<W: Write + Seek> {
    out: LogOutput<W>,
    options: McapOptions,
    buf: ProtoBuf,
    /// The run's description, from `start`.
    meta: Option<RunMeta>,
    frames: u64,
    last_frame: Option<(u64, f64)>,
}

impl<W: Write + Seek> LogWriter<W> {
    /// Opens the log on `writer` (header, schemas, channels and the scenario attachment)
    /// and/or on the live view.
    pub(crate) fn create(
        writer: Option<W>,
        live: Option<LiveServer>,
        options: McapOptions,
    ) -> Result<Self, McapSinkError> {
        let file = match writer {
            Some(w) => Some(Self::open_file(w, &options)?),
            None => None,
        };
        Ok(Self {
            out: LogOutput::new(file, live),
            options,
            buf: ProtoBuf::with_capacity(1 << 12),
            meta: None,
            frames: 0,
            last_frame: None,
        })
    }

    fn open_file(writer: W, options: &McapOptions) -> Result<McapFile<W>, McapSinkError> {
        let mut file = FileWriter::create(
            writer,
            FileOptions {
                library: format!("stopgo {}", options.stopgo_version),
                compression: options.compression,
                compression_level: options.compression_level,
                compression_threads: options.compression_threads,
                chunk_size_bytes: options.chunk_size_bytes,
            },
        )?;
        // The attachment goes before the first message and the metadata after the last, so
        // that the chunks between hold the messages alone.
        file.attach(
            schema::SCENARIO_ATTACHMENT,
            "application/json",
            options.scenario_text.as_bytes(),
        )?;
        McapFile::new(file)
    }

    /// What the formatter needs of the options.
    pub(crate) fn format_options(&self) -> FormatOptions {
        let o = &self.options;
        FormatOptions {
            scene: SceneOptions {
                color_by: o.color_by,
                speed_range_mps: o.speed_range_mps,
                min_interval_s: o.scene_min_interval_s,
            },
            safety: SafetyOptions {
                ttc_threshold_s: o.ttc_threshold_s,
                spacing_min_m: o.spacing_min_m,
                spacing_max_m: o.spacing_max_m,
            },
        }
    }

    fn write_buf(&mut self, slot: usize, ns: u64) -> Result<(), McapSinkError> {
        let buf = std::mem::take(&mut self.buf);
        let written = self.write_bytes(slot, ns, &buf.bytes);
        self.buf = buf;
        written
    }

    fn write_bytes(&mut self, slot: usize, ns: u64, bytes: &[u8]) -> Result<(), McapSinkError> {
        self.out.message(slot, ns, bytes)
    }

    fn write_scenario_metadata(&mut self) -> Result<(), McapSinkError> {
        let mut m = BTreeMap::new();
        m.insert("json".to_string(), self.options.scenario_text.clone());
        m.insert("stopgo_version".into(), self.options.stopgo_version.clone());
        if let Some(file) = &self.options.scenario_file {
            m.insert("file".into(), file.clone());
        }
        if let Some(meta) = &self.meta {
            m.insert("name".into(), meta.scenario_name.clone());
            m.insert("seed".into(), meta.seed.to_string());
            m.insert("dt_s".into(), meta.dt_s.to_string());
            m.insert("steps".into(), meta.steps.to_string());
            m.insert("record_every".into(), meta.record_every.to_string());
            m.insert("vehicles".into(), meta.kinds.len().to_string());
            match meta.ring_length_m {
                Some(length_m) => {
                    m.insert("road".into(), "ring".into());
                    m.insert("ring_length_m".into(), length_m.to_string());
                }
                None => {
                    m.insert("road".into(), "open".into());
                }
            }
        }
        self.out.metadata(schema::SCENARIO_METADATA, &m)
    }

    pub(crate) fn start(&mut self, meta: RunMeta) -> Result<(), McapSinkError> {
        if self.meta.is_some() {
            return Err(McapSinkError::Order("start() called twice"));
        }
        validate(&meta)?;
        self.meta = Some(meta);
        let text = match &self.meta {
            Some(m) => {
                format!(
                    "run started: scenario '{}', seed {}, {} vehicles on {}, dt {} s, {} steps, \
                     every {} recorded",
                    m.scenario_name,
                    m.seed,
                    m.kinds.len(),
                    match m.ring_length_m {
                        Some(l) => format!("a ring of {l} m"),
                        None => "an open road".into(),
                    },
                    m.dt_s,
                    m.steps,
                    m.record_every
                )
            }
            None => String::new(),
        };
        self.write_event(0.0, level::INFO, "run", &text)
    }

    /// An `/events` message made by the formatter.
    pub(crate) fn write_log_event(&mut self, e: &LogEvent) -> Result<(), McapSinkError> {
        self.write_event(e.t_s, e.level, e.name, &e.message)
    }

    /// One `/events` message (`foxglove.Log`): `name` is the kind of event (`run`,
    /// `collision`, `ttc_below_threshold`, …), the text names the vehicle and the value.
    fn write_event(
        &mut self,
        t_s: f64,
        level: u32,
        name: &str,
        message: &str,
    ) -> Result<(), McapSinkError> {
        let ns = log_time_ns(t_s);
        let log = Log {
            timestamp: Some(timestamp(ns)),
            level: level as i32,
            message: message.into(),
            name: name.into(),
            file: String::new(),
            line: 0,
        };
        self.buf.clear();
        log.encode_raw(&mut self.buf.bytes);
        self.write_buf(EVENTS, ns)
    }

    /// Writes a batch of consecutive formatted frames (see [`FrameFormatter`]).
    ///
    /// [`FrameFormatter`]: super::format::FrameFormatter
    pub(crate) fn write_batch(&mut self, batch: &Batch) -> Result<(), McapSinkError> {
        let n = match &self.meta {
            Some(meta) => meta.kinds.len(),
            None => return Err(McapSinkError::Order("record() called before start()")),
        };
        for (f, out) in batch.frames.iter().zip(&batch.formatted) {
            let f = f.frame();
            if f.x_m.len() != n {
                return Err(McapSinkError::FrameShape {
                    step: f.step,
                    field: "x",
                    got: f.x_m.len(),
                    expected: n,
                });
            }
            self.write_frame(&f, out)?;
        }
        Ok(())
    }

    /// A frame's `/scene` and `/tf`.
    pub(crate) fn write_scene(&mut self, s: &SceneMessages) -> Result<(), McapSinkError> {
        self.write_bytes(SCENE, s.ns, &s.scene.bytes)?;
        self.write_bytes(TF, s.ns, &s.tf.bytes)
    }

    /// The messages of one formatted frame: state, scene, the onsets of unsafe episodes and
    /// the running metrics.
    fn write_frame(&mut self, f: &Frame<'_>, out: &Formatted) -> Result<(), McapSinkError> {
        let ns = log_time_ns(f.t_s);
        self.write_bytes(STATE, ns, &out.state.bytes)?;
        if out.scene_due {
            self.write_scene(&out.scene)?;
        }
        for event in &out.events {
            self.write_log_event(event)?;
        }
        self.write_bytes(METRICS, ns, &out.metrics.bytes)?;
        self.frames += 1;
        self.last_frame = Some((f.step, f.t_s));
        Ok(())
    }

    /// Closes the log: the end-of-run event, the `run_end` metadata,
    /// then the summary and footer. `end` is `None` when the sink was dropped unfinished.
    /// The file's writer comes back (`None` for the live view alone).
    pub(crate) fn finish(mut self, end: Option<&RunEnd>) -> Result<Option<W>, McapSinkError> {
        let (reason, lvl, text) = match end.map(|e| &e.reason) {
            Some(EndReason::Completed) => ("completed", level::INFO, "run completed".to_string()),
            Some(EndReason::Collision) => (
                "collision",
                level::WARNING,
                "run stopped by a collision".to_string(),
            ),
            Some(EndReason::Interrupted) => (
                "interrupted",
                level::WARNING,
                "run interrupted from outside (Ctrl-C)".to_string(),
            ),
            Some(EndReason::NonFinite { vehicle, .. }) => (
                "non_finite",
                level::ERROR,
                // The time follows, as for every ending.
                format!("run failed: vehicle {vehicle}'s state is not finite"),
            ),
            Some(EndReason::OutputFailed { message }) => (
                "output_failed",
                level::ERROR,
                format!("run failed: another output could not be written: {message}"),
            ),
            None => (
                "aborted",
                level::ERROR,
                "run aborted: the log was closed without an end of run".to_string(),
            ),
        };
        let t_end_s = end
            .map(|e| e.t_end_s)
            .or(self.last_frame.map(|(_, t)| t))
            .unwrap_or(0.0);
        let steps = end.map(|e| e.steps).or(self.last_frame.map(|(s, _)| s));
        let message = format!(
            "{text} at t = {t_end_s} s after {} steps ({} frames logged)",
            steps.map_or("?".to_string(), |s| s.to_string()),
            self.frames
        );
        self.write_event(t_end_s, lvl, "run", &message)?;
        self.write_scenario_metadata()?;
        let mut m = BTreeMap::new();
        m.insert("reason".to_string(), reason.to_string());
        m.insert("interrupted".into(), (reason != "completed").to_string());
        m.insert("t_end_s".into(), t_end_s.to_string());
        if let Some(steps) = steps {
            m.insert("steps".into(), steps.to_string());
        }
        m.insert("frames".into(), self.frames.to_string());
        if let Some(e) = end {
            m.insert("wall_s".into(), e.wall_s.to_string());
        }
        self.out.metadata(schema::RUN_END_METADATA, &m)?;
        self.out.finish()
    }
}
