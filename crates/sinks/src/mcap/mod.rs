//! The MCAP log of a run (docs/format.md §5), for replay in Foxglove and for `stopgo inspect`.
//!
//! [`McapSink`] is an [`Observer`]: the simulation loop hands it each recorded frame, it copies
//! the numbers into a recycled buffer and sends them over a bounded channel to two threads in
//! a row: the formatter ([`format`]: TTC, unsafe episodes, running metrics and the protobuf
//! messages) and the writer ([`log_writer`]: chunks, indexes, statistics, summary, the chunks
//! compressed on a small pool of threads of their own, [`chunk_pool`]). The writer hands each
//! message, `(channel slot, log_time_ns, bytes)`, to its [`log_output`]: the
//! file, the live view ([`crate::live`], [`McapSink::create_with_live`]) or both, so a message
//! is formatted once whatever it goes to. The loop pays for a copy of five
//! slices per frame; when the threads fall behind by more than [`McapOptions::queue_frames`]
//! frames the loop waits for them.
//!
//! Topics (schemas in [`schema`]):
//! - `/platoon/state` (`stopgo.PlatoonState`): every vehicle's id, kind, x, v, a, spacing, gap,
//!   ttc at every recorded step;
//! - `/scene` (`foxglove.SceneUpdate`) and `/tf` (`foxglove.FrameTransform`): one cube per
//!   vehicle on the road, and a frame `platoon` the 3D panel can follow;
//! - `/events` (`foxglove.Log`): collisions, TTC at or below the threshold, spacing bounds
//!   crossed (the onset of each episode, per vehicle), start and end of the run;
//! - `/metrics` (`stopgo.Metrics`): running TET, TIT, minimum TTC and gap, worst amplification.
//!
//! Metadata `scenario` (`json`, `name`, `seed`, `stopgo_version`, …) and `run_end` (`reason`,
//! `interrupted`, `steps`, `t_end_s`, `frames`, `wall_s`) are written when the log is
//! finished, and the scenario text is attached as `scenario.json` when it is opened.
//! `interrupted` is `true` for every ending but `completed` (Ctrl-C, a collision stop, a
//! non-finite state, another output failing, a sink dropped unfinished); `reason` says which
//! (`interrupted`, `collision`, `non_finite`, `output_failed`, `aborted`). Every `log_time` and
//! `publish_time` is round(t · 1e9) ns.
//!
//! The file is finished properly (summary and footer) whatever ends the run: `finish` with any
//! [`EndReason`](stopgo_sim::observer::EndReason), or the sink being dropped (reason `aborted`).
//! Writing to a temporary file and renaming it is the caller's business.

mod chunk_pool;
mod episodes;
mod error;
mod file_writer;
mod format;
mod log_output;
mod log_writer;
mod proto_buf;
mod running_metrics;
mod scene;
pub mod schema;

use std::io::{Seek, Write};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

pub use error::McapSinkError;
pub use scene::{ColorBy, ROAD_WIDTH_M, VEHICLE_HEIGHT_M, VEHICLE_WIDTH_M};

use crate::live::LiveServer;
use format::{collision_event, Batch, FormatOptions, FrameFormatter, LogEvent, SceneMessages};
use log_writer::{LogWriter, RunMeta};
use stopgo_metrics::{check_spacing_bounds, MetricsError};
use stopgo_sim::observer::{
    batch_frames, Frame, Observer, ObserverError, OwnedFrame, RunEnd, RunEvent, RunInfo,
};

/// The compression of the log's chunks (both read by Foxglove and the official readers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogCompression {
    /// zstd at [`McapOptions::compression_level`]: the smaller file.
    #[default]
    Zstd,
    /// lz4: the faster to write, a larger file.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// What the log holds besides the frames, and how it is written.
#[derive(Debug, Clone, PartialEq)]
pub struct McapOptions {
    /// The scenario file's text: key `json` of the metadata `scenario`, and the attachment
    /// `scenario.json`.
    pub scenario_text: String,
    /// Where the scenario came from (metadata key `file`), if from a file.
    pub scenario_file: Option<String>,
    /// Metadata key `stopgo_version`.
    pub stopgo_version: String,
    /// TTC* for the `ttc_below_threshold` events and for TET/TIT, s.
    pub ttc_threshold_s: f64,
    /// Δx⁻: spacings below it are logged as `spacing_below_min`, m.
    pub spacing_min_m: Option<f64>,
    /// Δx⁺: spacings above it are logged as `spacing_above_max`, m.
    pub spacing_max_m: Option<f64>,
    /// Colour of the cubes.
    pub color_by: ColorBy,
    /// Speeds mapped to red … green with [`ColorBy::Speed`]; `None`: 0 to 1.5 × the fastest
    /// vehicle of the first frame (30 m/s if all stand still).
    pub speed_range_mps: Option<(f64, f64)>,
    /// `/scene` and `/tf` are written at most once per this much simulated time (the state
    /// is written at every recorded step), s. 0: every recorded step.
    pub scene_min_interval_s: f64,
    /// How chunks are compressed.
    pub compression: LogCompression,
    /// zstd level (1 is the fastest; 0 means zstd's default, 3); unused by lz4.
    pub compression_level: u32,
    /// Threads that compress whole chunks, each its own, while the writer fills the next
    /// (0: compress on the writer thread itself). The file is the same on any number.
    pub compression_threads: u32,
    /// Uncompressed size at which a chunk is closed, bytes.
    pub chunk_size_bytes: u64,
    /// Frames the simulation may run ahead of the writer.
    pub queue_frames: usize,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self {
            scenario_text: String::new(),
            scenario_file: None,
            stopgo_version: String::new(),
            ttc_threshold_s: 3.0,
            spacing_min_m: None,
            spacing_max_m: None,
            color_by: ColorBy::Kind,
            speed_range_mps: None,
            scene_min_interval_s: 0.1,
            compression: LogCompression::Zstd,
            compression_level: 1,
            compression_threads: 2,
            chunk_size_bytes: 4 << 20,
            queue_frames: 16,
        }
    }
}

impl McapOptions {
    fn validate(&self) -> Result<(), McapSinkError> {
        let bad = |name, reason: String| Err(McapSinkError::Option { name, reason });
        if !(self.ttc_threshold_s.is_finite() && self.ttc_threshold_s >= 0.0) {
            return bad(
                "ttc_threshold_s",
                format!("{} is not a finite number >= 0", self.ttc_threshold_s),
            );
        }
        match check_spacing_bounds(self.spacing_min_m, self.spacing_max_m) {
            Ok(()) => {}
            Err(MetricsError::NotFinite { name, value }) => {
                return bad(name, format!("{value} is not finite"))
            }
            Err(MetricsError::SpacingBounds { min_m, max_m }) => {
                return bad(
                    "spacing_min_m",
                    format!("{min_m} m is above spacing_max_m {max_m} m"),
                )
            }
            Err(e) => return Err(McapSinkError::Metrics(e)),
        }
        if let Some((lo, hi)) = self.speed_range_mps {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return bad(
                    "speed_range_mps",
                    format!("({lo}, {hi}) is not an interval"),
                );
            }
        }
        if !(self.scene_min_interval_s.is_finite() && self.scene_min_interval_s >= 0.0) {
            return bad(
                "scene_min_interval_s",
                format!("{} is not a finite number >= 0", self.scene_min_interval_s),
            );
        }
        if self.compression_level > 22 {
            return bad(
                "compression_level",
                format!("{} is above zstd's 22", self.compression_level),
            );
        }
        if self.chunk_size_bytes == 0 {
            return bad("chunk_size_bytes", "0".into());
        }
        if self.queue_frames == 0 {
            return bad("queue_frames", "0".into());
        }
        Ok(())
    }
}

/// From the simulation to the formatter.
enum ToWriter {
    Start(Box<RunMeta>),
    Frame(OwnedFrame),
    Event(RunEvent),
    Finish(RunEnd),
}

/// From the formatter to the writer, in the order of the run.
enum ToLog {
    Start(Box<RunMeta>),
    Batch(Batch),
    Event(Box<LogEvent>),
    /// The last frame's scene, when its turn was skipped.
    Scene(Box<SceneMessages>),
    Finish(RunEnd),
}

type WriterResult<W> = Result<W, McapSinkError>;

enum State<W: Write + Seek + Send + 'static> {
    /// Created, not started: the log is open on this thread.
    Ready(Box<LogWriter<W>>),
    Running {
        to_writer: SyncSender<ToWriter>,
        recycled: Receiver<OwnedFrame>,
        threads: Threads<W>,
        n_vehicles: usize,
    },
    /// Finished; the writer until [`McapSink::into_inner`] takes it.
    Done(Option<W>),
    /// The writer failed; the message is repeated to every later call.
    Failed(String),
}

/// An earlier failure of the log, repeated to a later call.
fn failed(msg: String) -> ObserverError {
    ObserverError::sink(McapSinkError::Failed(msg))
}

/// Writes a run as an MCAP log beside the simulation (see the [module](self) documentation).
///
/// ```
/// use std::io::Cursor;
/// use stopgo_sim::observer::{EndReason, Frame, Observer, RunEnd, RunInfo, VehicleKind};
/// use stopgo_sinks::mcap::{McapOptions, McapSink};
///
/// let options = McapOptions { scenario_text: "{}".into(), ..McapOptions::default() };
/// let mut sink = McapSink::create(Cursor::new(Vec::new()), options)?;
/// let kinds = [VehicleKind::Leader, VehicleKind::Hdv];
/// sink.start(&RunInfo { scenario_name: "two", seed: 7, dt_s: 0.1, steps: 1, record_every: 1,
///                       kinds: &kinds, lengths_m: &[5.0, 5.0], ring_length_m: None })?;
/// for step in 0..=1 {
///     let t = step as f64 * 0.1;
///     let x = [100.0 + 20.0 * t, 70.0 + 20.0 * t];
///     sink.record(&Frame { step, t_s: t, x_m: &x, v_mps: &[20.0; 2], a_mps2: &[0.0; 2],
///                          spacing_m: &[f64::NAN, 30.0], gap_m: &[f64::NAN, 25.0], predecessor: &[] })?;
/// }
/// sink.finish(&RunEnd { reason: EndReason::Completed, steps: 1, t_end_s: 0.1, wall_s: 0.0 })?;
/// let bytes = sink.into_inner()?.into_inner();
/// let summary = mcap::Summary::read(&bytes)?.expect("a summary");
/// assert_eq!(summary.stats.expect("statistics").message_count, 2 + 2 + 2 + 2 + 2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct McapSink<W: Write + Seek + Send + 'static> {
    state: State<W>,
    queue_frames: usize,
}

impl<W: Write + Seek + Send + 'static> McapSink<W> {
    /// Opens the log on `writer` (header, schemas, channels, the scenario attachment). Fails
    /// on a bad option or when the first bytes cannot be written.
    pub fn create(writer: W, options: McapOptions) -> Result<Self, McapSinkError> {
        Self::create_with_live(Some(writer), None, options)
    }

    /// The log on `writer`, on the `live` view ([`crate::live`]), or on both: every message is
    /// formatted once and goes to each. The live view alone writes no file (then
    /// [`into_inner`](Self::into_inner) has no writer to give back). Fails as
    /// [`create`](Self::create), or when neither output is given.
    pub fn create_with_live(
        writer: Option<W>,
        live: Option<LiveServer>,
        options: McapOptions,
    ) -> Result<Self, McapSinkError> {
        options.validate()?;
        if writer.is_none() && live.is_none() {
            return Err(McapSinkError::Order(
                "a log with neither a file nor a live view",
            ));
        }
        let queue_frames = options.queue_frames;
        Ok(Self {
            state: State::Ready(Box::new(LogWriter::create(writer, live, options)?)),
            queue_frames,
        })
    }

    /// The writer back, once [`finish`](Observer::finish) has succeeded.
    pub fn into_inner(mut self) -> Result<W, McapSinkError> {
        match std::mem::replace(&mut self.state, State::Done(None)) {
            State::Done(Some(w)) => Ok(w),
            State::Failed(msg) => {
                self.state = State::Failed(msg.clone());
                Err(McapSinkError::Failed(msg))
            }
            other => {
                self.state = other;
                Err(McapSinkError::Order(
                    "into_inner() before a successful finish(), or without a file",
                ))
            }
        }
    }

    /// The writer thread has gone: joins it and keeps its error.
    fn writer_failed(&mut self) -> ObserverError {
        let msg = match std::mem::replace(&mut self.state, State::Failed(String::new())) {
            State::Running {
                to_writer, threads, ..
            } => {
                drop(to_writer);
                match threads.join() {
                    Err(e) => e.to_string(),
                    Ok(_) => "MCAP log: the writer thread stopped early".to_string(),
                }
            }
            State::Failed(msg) => msg,
            _ => "MCAP log: the writer is not running".to_string(),
        };
        self.state = State::Failed(msg.clone());
        failed(msg)
    }

    fn send(&mut self, message: ToWriter) -> Result<(), ObserverError> {
        let sent = match &self.state {
            State::Running { to_writer, .. } => to_writer.send(message).is_ok(),
            State::Failed(msg) => return Err(failed(msg.clone())),
            _ => {
                return Err(ObserverError::sink(McapSinkError::Order(
                    "record() or event() before start() or after finish()",
                )))
            }
        };
        if sent {
            Ok(())
        } else {
            Err(self.writer_failed())
        }
    }

    fn check_frame(&self, frame: &Frame<'_>, n: usize) -> Result<(), McapSinkError> {
        let fields = [
            ("x_m", frame.x_m.len()),
            ("v_mps", frame.v_mps.len()),
            ("a_mps2", frame.a_mps2.len()),
            ("spacing_m", frame.spacing_m.len()),
            ("gap_m", frame.gap_m.len()),
        ];
        for (field, got) in fields {
            if got != n {
                return Err(McapSinkError::FrameShape {
                    step: frame.step,
                    field,
                    got,
                    expected: n,
                });
            }
        }
        Ok(())
    }
}

/// The formatter and writer threads of a running log.
struct Threads<W> {
    formatter: JoinHandle<Result<(), McapSinkError>>,
    writer: JoinHandle<WriterResult<Option<W>>>,
}

impl<W> Threads<W> {
    /// Waits for both (the caller has closed their input). The writer's failure comes first:
    /// the formatter stops when the writer has gone, but the writer's error says why.
    fn join(self) -> WriterResult<Option<W>> {
        let formatted = self.formatter.join();
        let written = self.writer.join();
        match (formatted, written) {
            (_, Err(_)) | (Err(_), _) => Err(McapSinkError::WriterPanicked),
            (_, Ok(Err(e))) | (Ok(Err(e)), Ok(Ok(_))) => Err(e),
            (Ok(Ok(())), Ok(Ok(w))) => Ok(w),
        }
    }
}

/// The formatter thread: batches the frames that are waiting, formats them and hands them on.
/// Returns early (and fine) when the writer has gone: the writer says why.
fn formatter_thread(
    options: FormatOptions,
    from_sim: Receiver<ToWriter>,
    to_log: SyncSender<ToLog>,
    batches: Receiver<Batch>,
) -> Result<(), McapSinkError> {
    let mut formatter: Option<FrameFormatter> = None;
    let mut batch_len = 1;
    let mut end = None;
    let mut next = from_sim.recv().ok();
    while let Some(message) = next.take() {
        let to_send = match message {
            ToWriter::Start(meta) => {
                formatter = Some(FrameFormatter::new(&meta, options)?);
                batch_len = batch_frames(meta.kinds.len());
                Some(ToLog::Start(meta))
            }
            ToWriter::Frame(frame) => {
                let Some(formatter) = formatter.as_mut() else {
                    return Err(McapSinkError::Order("record() called before start()"));
                };
                let mut batch = batches.try_recv().unwrap_or_default();
                batch.frames.push(frame);
                // The frames already waiting go with this one (a batch of one when the
                // writer keeps up); a message that is not a frame waits for the batch.
                while batch.frames.len() < batch_len {
                    match from_sim.try_recv() {
                        Ok(ToWriter::Frame(frame)) => batch.frames.push(frame),
                        Ok(other) => {
                            next = Some(other);
                            break;
                        }
                        Err(_) => break,
                    }
                }
                formatter.format(&mut batch)?;
                Some(ToLog::Batch(batch))
            }
            // A collision is logged once per episode; before the start, always.
            ToWriter::Event(event) => match formatter.as_mut() {
                Some(formatter) => formatter.collision(&event),
                None => Some(collision_event(&[], &event)),
            }
            .map(|e| ToLog::Event(Box::new(e))),
            ToWriter::Finish(run_end) => {
                end = Some(run_end);
                break;
            }
        };
        if let Some(to_send) = to_send {
            if to_log.send(to_send).is_err() {
                return Ok(());
            }
        }
        if next.is_none() {
            next = from_sim.recv().ok();
        }
    }
    // The last scene, then the end; without one (the simulation side was dropped mid-run)
    // the writer closes the log as `aborted`.
    if let Some(scene) = formatter.as_mut().and_then(|f| f.last_skipped_scene()) {
        if to_log.send(ToLog::Scene(Box::new(scene))).is_err() {
            return Ok(());
        }
    }
    if let Some(end) = end {
        let _ = to_log.send(ToLog::Finish(end));
    }
    Ok(())
}

/// The writer thread: writes what the formatter sends, in order, and gives the buffers back.
fn writer_thread<W: Write + Seek>(
    mut log: LogWriter<W>,
    from_formatter: Receiver<ToLog>,
    frames_back: mpsc::Sender<OwnedFrame>,
    batches_back: mpsc::Sender<Batch>,
) -> WriterResult<Option<W>> {
    let mut end = None;
    while let Ok(message) = from_formatter.recv() {
        match message {
            ToLog::Start(meta) => log.start(*meta)?,
            ToLog::Batch(mut batch) => {
                log.write_batch(&batch)?;
                // The simulation may have finished already: then nobody needs them back.
                for frame in batch.frames.drain(..) {
                    let _ = frames_back.send(frame);
                }
                let _ = batches_back.send(batch);
            }
            ToLog::Event(event) => log.write_log_event(&event)?,
            ToLog::Scene(scene) => log.write_scene(&scene)?,
            ToLog::Finish(run_end) => {
                end = Some(run_end);
                break;
            }
        }
    }
    // A closed channel without Finish: the sink was dropped mid-run.
    log.finish(end.as_ref())
}

impl<W: Write + Seek + Send + 'static> Observer for McapSink<W> {
    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        let log = match std::mem::replace(&mut self.state, State::Done(None)) {
            State::Ready(log) => log,
            other => {
                self.state = other;
                return Err(ObserverError::sink(McapSinkError::Order(
                    "start() called twice or after finish()",
                )));
            }
        };
        let meta = RunMeta::new(info);
        if let Err(e) = log_writer::validate(&meta) {
            // The log stays open: finish() still closes it properly.
            self.state = State::Ready(log);
            return Err(ObserverError::sink(e));
        }
        let n_vehicles = meta.kinds.len();
        let format_options = log.format_options();
        let (to_writer, from_sim) = mpsc::sync_channel(self.queue_frames);
        let (to_log, from_formatter) = mpsc::sync_channel(1);
        let (frames_back, recycled) = mpsc::channel();
        let (batches_back, batches) = mpsc::channel();
        let writer = std::thread::Builder::new()
            .name("stopgo-mcap".into())
            .spawn(move || writer_thread(*log, from_formatter, frames_back, batches_back));
        let writer = match writer {
            Ok(thread) => thread,
            Err(e) => {
                let msg = format!("MCAP log: cannot start the writer thread: {e}");
                self.state = State::Failed(msg.clone());
                return Err(failed(msg));
            }
        };
        let formatter = std::thread::Builder::new()
            .name("stopgo-mcap-format".into())
            .spawn(move || formatter_thread(format_options, from_sim, to_log, batches));
        let formatter = match formatter {
            Ok(thread) => thread,
            Err(e) => {
                // The writer's input closed with the failed spawn: it finishes the log.
                let _ = writer.join();
                let msg = format!("MCAP log: cannot start the formatter thread: {e}");
                self.state = State::Failed(msg.clone());
                return Err(failed(msg));
            }
        };
        self.state = State::Running {
            to_writer,
            recycled,
            threads: Threads { formatter, writer },
            n_vehicles,
        };
        self.send(ToWriter::Start(Box::new(meta)))
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        let (n, buf) = match &self.state {
            State::Running {
                recycled,
                n_vehicles,
                ..
            } => (*n_vehicles, recycled.try_recv().unwrap_or_default()),
            State::Failed(msg) => return Err(failed(msg.clone())),
            _ => {
                return Err(ObserverError::sink(McapSinkError::Order(
                    "record() before start() or after finish()",
                )))
            }
        };
        self.check_frame(frame, n).map_err(ObserverError::sink)?;
        let mut buf = buf;
        buf.fill(frame);
        self.send(ToWriter::Frame(buf))
    }

    fn event(&mut self, event: &RunEvent) -> Result<(), ObserverError> {
        self.send(ToWriter::Event(event.clone()))
    }

    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        match std::mem::replace(&mut self.state, State::Done(None)) {
            State::Ready(log) => match log.finish(Some(end)) {
                Ok(w) => {
                    self.state = State::Done(w);
                    Ok(())
                }
                Err(e) => {
                    self.state = State::Failed(e.to_string());
                    Err(ObserverError::sink(e))
                }
            },
            State::Running {
                to_writer, threads, ..
            } => {
                // If the threads are gone the send fails; join says why.
                let _ = to_writer.send(ToWriter::Finish(end.clone()));
                drop(to_writer);
                match threads.join() {
                    Ok(w) => {
                        self.state = State::Done(w);
                        Ok(())
                    }
                    Err(e) => {
                        self.state = State::Failed(e.to_string());
                        Err(ObserverError::sink(e))
                    }
                }
            }
            // A second finish: the log is already closed.
            done @ State::Done(_) => {
                self.state = done;
                Ok(())
            }
            State::Failed(msg) => {
                self.state = State::Failed(msg.clone());
                Err(failed(msg))
            }
        }
    }
}

impl<W: Write + Seek + Send + 'static> Drop for McapSink<W> {
    /// An unfinished log is closed as `aborted`, so even then the file is a whole MCAP.
    fn drop(&mut self) {
        match std::mem::replace(&mut self.state, State::Done(None)) {
            State::Ready(log) => {
                let _ = log.finish(None);
            }
            State::Running {
                to_writer, threads, ..
            } => {
                drop(to_writer);
                let _ = threads.join();
            }
            State::Done(_) | State::Failed(_) => {}
        }
    }
}
