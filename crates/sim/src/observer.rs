//! What the simulation loop tells the world, and the trait through which it tells it.
//!
//! The loop knows nothing of files, MCAP, progress bars or the command line: writers, metric
//! accumulators and progress reporters implement [`Observer`] from outside (argmin's pattern).

use std::fmt;
use std::sync::Arc;

/// Which kind of vehicle a slot holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleKind {
    Leader,
    Hdv,
    Cav,
}

impl VehicleKind {
    pub fn as_str(self) -> &'static str {
        match self {
            VehicleKind::Leader => "leader",
            VehicleKind::Hdv => "hdv",
            VehicleKind::Cav => "cav",
        }
    }
}

impl fmt::Display for VehicleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What is known before the first step.
#[derive(Debug, Clone)]
pub struct RunInfo<'a> {
    pub scenario_name: &'a str,
    pub seed: u64,
    pub dt_s: f64,
    /// Steps the run will take if nothing stops it.
    pub steps: u64,
    pub record_every: u64,
    /// Per vehicle, in order (vehicle 0 first).
    pub kinds: &'a [VehicleKind],
    pub lengths_m: &'a [f64],
    /// Ring length, or `None` on an open road.
    pub ring_length_m: Option<f64>,
}

/// An owned copy of a [`RunInfo`], for an observer that keeps it or hands it to a thread.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedRunInfo {
    pub scenario_name: String,
    pub seed: u64,
    pub dt_s: f64,
    pub steps: u64,
    pub record_every: u64,
    pub kinds: Vec<VehicleKind>,
    pub lengths_m: Vec<f64>,
    pub ring_length_m: Option<f64>,
}

impl OwnedRunInfo {
    pub fn new(info: &RunInfo<'_>) -> Self {
        Self {
            scenario_name: info.scenario_name.to_string(),
            seed: info.seed,
            dt_s: info.dt_s,
            steps: info.steps,
            record_every: info.record_every,
            kinds: info.kinds.to_vec(),
            lengths_m: info.lengths_m.to_vec(),
            ring_length_m: info.ring_length_m,
        }
    }

    /// Borrowed again, as the observer methods take it.
    pub fn info(&self) -> RunInfo<'_> {
        RunInfo {
            scenario_name: &self.scenario_name,
            seed: self.seed,
            dt_s: self.dt_s,
            steps: self.steps,
            record_every: self.record_every,
            kinds: &self.kinds,
            lengths_m: &self.lengths_m,
            ring_length_m: self.ring_length_m,
        }
    }
}

/// The platoon at one step. Per-vehicle slices are indexed by vehicle number.
/// `spacing_m` and `gap_m` are NaN for vehicle 0 on an open road (it follows nobody).
/// `a_mps2` costs an evaluation of the right-hand side and is filled only where somebody
/// reads it: at a recorded step always; at a step that is not recorded (only
/// [`Cadence::EveryStep`] observers see it) only if one of those
/// [`reads`](Observer::reads) it, and empty otherwise.
///
/// In a run with cut-ins or cut-outs (docs/format.md §7 `events`) the slices cover every id that
/// drives at some time in the run, NaN for a vehicle not in the lane at this step, and
/// `predecessor[i]` is the id vehicle `i` follows (None for the leader and for vehicles not in
/// the lane); without events `predecessor` is empty and vehicle `i` follows `i − 1` (on a
/// ring, vehicle 0 the last).
#[derive(Debug, Clone, Copy)]
pub struct Frame<'a> {
    pub step: u64,
    pub t_s: f64,
    pub x_m: &'a [f64],
    pub v_mps: &'a [f64],
    pub a_mps2: &'a [f64],
    pub spacing_m: &'a [f64],
    pub gap_m: &'a [f64],
    pub predecessor: &'a [Option<usize>],
}

/// Which per-vehicle slices of a [`Frame`] an observer reads ([`Observer::reads`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameFields {
    pub x: bool,
    pub v: bool,
    pub a: bool,
    pub spacing: bool,
    pub gap: bool,
}

impl FrameFields {
    /// Every slice.
    pub const ALL: Self = FrameFields {
        x: true,
        v: true,
        a: true,
        spacing: true,
        gap: true,
    };
}

/// When the loop calls an observer's [`record`](Observer::record) ([`Observer::cadence`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Cadence {
    /// At t = 0 and every `record_every` steps: the frames the outputs hold.
    #[default]
    Recorded,
    /// At t = 0 and after every integration step, whatever `record_every`: for results that
    /// recording less must not change (the run's summary, docs/model.md §6).
    EveryStep,
}

/// An owned copy of a [`Frame`], for an observer that hands frames to another thread.
/// [`fill`](Self::fill) reuses the allocation: one vector for the five slices.
#[derive(Debug, Default, Clone)]
pub struct OwnedFrame {
    step: u64,
    t_s: f64,
    /// x, v, a, spacing, gap one after the other; `ends[k]` is where slice `k` ends.
    values: Vec<f64>,
    ends: [usize; 5],
    predecessor: Vec<Option<usize>>,
}

impl OwnedFrame {
    pub fn fill(&mut self, frame: &Frame<'_>) {
        self.fill_only(frame, FrameFields::ALL);
    }

    /// As [`fill`](Self::fill), copying only the slices in `fields`; the others come back
    /// empty from [`frame`](Self::frame).
    pub fn fill_only(&mut self, frame: &Frame<'_>, fields: FrameFields) {
        self.step = frame.step;
        self.t_s = frame.t_s;
        self.values.clear();
        let slices = [
            (fields.x, frame.x_m),
            (fields.v, frame.v_mps),
            (fields.a, frame.a_mps2),
            (fields.spacing, frame.spacing_m),
            (fields.gap, frame.gap_m),
        ];
        for (end, (wanted, slice)) in self.ends.iter_mut().zip(slices) {
            if wanted {
                self.values.extend_from_slice(slice);
            }
            *end = self.values.len();
        }
        self.predecessor.clear();
        self.predecessor.extend_from_slice(frame.predecessor);
    }

    /// Borrowed again, as the observer methods take it.
    pub fn frame(&self) -> Frame<'_> {
        let e = self.ends;
        Frame {
            step: self.step,
            t_s: self.t_s,
            x_m: &self.values[..e[0]],
            v_mps: &self.values[e[0]..e[1]],
            a_mps2: &self.values[e[1]..e[2]],
            spacing_m: &self.values[e[2]..e[3]],
            gap_m: &self.values[e[3]..e[4]],
            predecessor: &self.predecessor,
        }
    }
}

/// Frames of `n` vehicles an observer's thread should be handed at once: up to 8, and up to
/// 8192 vehicle-frames (~330 kB of copies), so threads meet once per batch rather than once
/// per frame (waking a thread costs microseconds) and little memory is in flight.
pub fn batch_frames(n_vehicles: usize) -> usize {
    (8192 / n_vehicles.max(1)).clamp(1, 8)
}

/// Something that happened during the run.
#[derive(Debug, Clone, PartialEq)]
pub enum RunEvent {
    /// `follower` touched `leader` (gap ≤ 0).
    Collision {
        t_s: f64,
        follower: usize,
        leader: usize,
        gap_m: f64,
    },
    /// A CACC's V2V messages timed out (`started`) and it drives by its ACC law, or they are
    /// back (`!started`).
    Fallback {
        t_s: f64,
        vehicle: usize,
        started: bool,
    },
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum EndReason {
    /// Reached the scenario's duration.
    Completed,
    /// A collision with `on_collision: stop`.
    Collision,
    /// Stopped from outside (Ctrl-C).
    Interrupted,
    /// The state became NaN or infinite: the run failed.
    NonFinite { t_s: f64, vehicle: usize },
    /// An observer failed (a full disk under the CSV, say): the run failed, and the other
    /// observers are finished with this reason and the observer's message.
    OutputFailed { message: String },
}

impl EndReason {
    /// The reason as the summary's `end` and the log's `run_end` write it.
    pub fn as_str(&self) -> &'static str {
        match self {
            EndReason::Completed => "completed",
            EndReason::Collision => "collision",
            EndReason::Interrupted => "interrupted",
            EndReason::NonFinite { .. } => "non_finite",
            EndReason::OutputFailed { .. } => "output_failed",
        }
    }
}

/// The end of a run, given to [`Observer::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunEnd {
    pub reason: EndReason,
    pub steps: u64,
    pub t_end_s: f64,
    pub wall_s: f64,
}

/// An observer's failure (a full disk, say): the run stops and reports it. Cheap to clone,
/// because an observer on a thread of its own repeats its failure at every later call.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ObserverError {
    /// Writing the output failed.
    #[error("{0}")]
    Io(Arc<std::io::Error>),
    /// A metric could not be set up or computed.
    #[error("{0}")]
    Metrics(#[from] stopgo_metrics::MetricsError),
    /// The thread an observer runs on failed ([`Background`](crate::background::Background)).
    #[error("{0}")]
    Thread(#[from] ThreadError),
    /// A sink's own error (the MCAP log's, say).
    #[error("{0}")]
    Sink(Arc<dyn std::error::Error + Send + Sync>),
    /// A failure of the output written to `path`.
    #[error("{path}: {source}")]
    File {
        path: String,
        source: Box<ObserverError>,
    },
}

impl ObserverError {
    /// A sink's own error.
    pub fn sink(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        ObserverError::Sink(Arc::new(e))
    }

    /// The same failure, said of the output written to `path`.
    pub fn in_file(self, path: impl Into<String>) -> Self {
        ObserverError::File {
            path: path.into(),
            source: Box::new(self),
        }
    }
}

impl From<std::io::Error> for ObserverError {
    fn from(e: std::io::Error) -> Self {
        ObserverError::Io(Arc::new(e))
    }
}

/// Why an observer's own thread could not do its work.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ThreadError {
    #[error("cannot start an observer thread: {0}")]
    CannotStart(Arc<std::io::Error>),
    #[error("the observer's thread has stopped")]
    Stopped,
    #[error("the observer's thread panicked")]
    Panicked,
    #[error("the observer's thread has not finished (or it panicked)")]
    NotFinished,
    #[error("the observer failed")]
    Failed,
}

/// Watches a run. Every method has a default that does nothing.
///
/// `Send`, because the loop that calls it runs on a thread of rayon's pool (see
/// [`Simulation::run`](crate::simulation::Simulation::run)).
pub trait Observer: Send {
    /// Before the first step.
    fn start(&mut self, _info: &RunInfo<'_>) -> Result<(), ObserverError> {
        Ok(())
    }
    /// At t = 0 and every `record_every` steps, or after every step: see
    /// [`cadence`](Self::cadence).
    fn record(&mut self, _frame: &Frame<'_>) -> Result<(), ObserverError> {
        Ok(())
    }
    /// Which steps [`record`](Self::record) is called at: the recorded ones unless said
    /// otherwise. Asked once, before the first step.
    fn cadence(&self) -> Cadence {
        Cadence::Recorded
    }
    /// The slices of [`Frame`] that [`record`](Self::record) reads: an observer on another
    /// thread ([`Background`](crate::background::Background)) is handed copies of these
    /// only, the others empty. Every slice unless said otherwise.
    fn reads(&self) -> FrameFields {
        FrameFields::ALL
    }
    /// When something happens.
    fn event(&mut self, _event: &RunEvent) -> Result<(), ObserverError> {
        Ok(())
    }
    /// After every step (cheap: for progress reporting).
    fn progress(&mut self, _step: u64, _steps: u64) {}

    /// A vehicle entered or left the lane at `t_s` (the frames' `predecessor` follows it).
    fn lane_change(
        &mut self,
        _t_s: f64,
        _change: &crate::lane_event::LaneChange,
    ) -> Result<(), ObserverError> {
        Ok(())
    }
    /// After the last step, before any observer is finished: push buffered output to where
    /// it goes, so that a failure there (a full disk at the last write) is known in time
    /// for the others to be finished with [`EndReason::OutputFailed`].
    fn flush(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }
    /// After the last step, whatever the reason.
    fn finish(&mut self, _end: &RunEnd) -> Result<(), ObserverError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_owned_frame_gives_back_the_frame_it_copied() {
        let (x, v, a, h, g) = ([1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [f64::NAN, 7.0], [8.0]);
        let frame = Frame {
            step: 9,
            t_s: 0.9,
            x_m: &x,
            v_mps: &v,
            a_mps2: &a,
            spacing_m: &h,
            gap_m: &g,
            predecessor: &[],
        };
        let mut owned = OwnedFrame::default();
        // Filled twice: the second copy replaces the first.
        owned.fill(&Frame { step: 1, ..frame });
        owned.fill(&frame);
        let back = owned.frame();
        assert_eq!((back.step, back.t_s), (9, 0.9));
        assert_eq!(
            (back.x_m, back.v_mps, back.a_mps2),
            (&x[..], &v[..], &a[..])
        );
        assert!(back.spacing_m[0].is_nan() && back.spacing_m[1] == 7.0);
        // Slices of different lengths stay apart.
        assert_eq!(back.gap_m, &g[..]);

        // Only some slices: the others come back empty.
        let fields = FrameFields {
            x: false,
            v: true,
            a: false,
            spacing: false,
            gap: true,
        };
        owned.fill_only(&frame, fields);
        let back = owned.frame();
        assert_eq!(
            (back.x_m, back.a_mps2, back.spacing_m),
            (&[][..], &[][..], &[][..])
        );
        assert_eq!((back.v_mps, back.gap_m), (&v[..], &g[..]));
    }

    #[test]
    fn batches_stay_small() {
        assert_eq!(batch_frames(1000), 8);
        assert_eq!(batch_frames(4096), 2);
        assert_eq!(batch_frames(100_000), 1);
        assert_eq!(batch_frames(0), 8);
    }
}
