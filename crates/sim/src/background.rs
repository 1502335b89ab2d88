//! An observer on a thread of its own, so that its work overlaps the simulation's.
//!
//! [`Background`] wraps any [`Observer`]: the simulation loop only copies each frame the
//! observer is given (at its [`cadence`](Observer::cadence); the slices it
//! [`reads`](Observer::reads)) into a recycled buffer, and every few frames hands the batch to the observer's thread (one
//! meeting per batch, not per frame: waking a thread costs microseconds). On two cores the
//! summary's metrics then cost the run a copy instead of their arithmetic. The observer sees
//! the same calls in the same order as it would inline, so its results are the same; only
//! `progress` is not forwarded. A failure of the observer is reported at the next batch, at
//! [`flush`](Observer::flush) or at [`finish`](Observer::finish).
//!
//! ```
//! use std::sync::atomic::AtomicBool;
//! use stopgo_sim::background::Background;
//! use stopgo_scenario::prepare::{Overrides, Prepared};
//! use stopgo_scenario::format::LoadedScenario;
//! use stopgo_sim::summary::SummaryObserver;
//!
//! let text = r#"{"format": 1, "name": "two", "equilibrium_speed_mps": 20.0,
//!   "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 0.1, "omega_rad_s": 0.5}]},
//!   "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm", "alpha_per_s": 1.0,
//!     "beta_per_s": 1.0, "tau_s": 0.2}}],
//!   "time": {"dt_s": 0.1, "duration_s": 5.0}}"#;
//! let loaded = LoadedScenario::from_text(text, "two.json", std::path::Path::new("."))?;
//! let prepared = Prepared::new(loaded, &Overrides::default())?;
//! let mut summary = Background::spawn(prepared.summary_observer()?)?;
//! prepared.simulation()?.run(&mut [&mut summary], &AtomicBool::new(false))?;
//! let summary = summary.into_inner()?.into_summary().expect("finished");
//! assert_eq!(summary.steps, 50);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use crate::observer::{
    batch_frames, Cadence, Frame, FrameFields, Observer, ObserverError, OwnedFrame, OwnedRunInfo,
    RunEnd, RunEvent, RunInfo, ThreadError,
};

/// Batches the simulation may run ahead of the observer.
const QUEUE_BATCHES: usize = 2;

type Reply = SyncSender<Result<(), ObserverError>>;

enum Message {
    Start(Box<OwnedRunInfo>, Reply),
    Frames(Vec<OwnedFrame>),
    Event(RunEvent),
    Lane(f64, crate::lane_event::LaneChange),
    Flush(Reply),
    Finish(RunEnd, Reply),
}

/// Runs an observer on a thread of its own (see the [module](self) documentation).
pub struct Background<O: Observer + Send + 'static> {
    to_thread: Option<SyncSender<Message>>,
    thread: Option<JoinHandle<O>>,
    /// Set by the thread when the observer has failed.
    failed: Arc<AtomicBool>,
    batch: Vec<OwnedFrame>,
    batch_frames: usize,
    /// Batches the thread has given back: their frames are reused, then the empty vectors.
    recycled: Receiver<Vec<OwnedFrame>>,
    spare_frames: Vec<OwnedFrame>,
    spare_batches: Vec<Vec<OwnedFrame>>,
    /// What the observer reads of a frame: all that is copied.
    fields: FrameFields,
    cadence: Cadence,
    done: Option<O>,
}

impl<O: Observer + Send + 'static> Background<O> {
    /// Moves `observer` to a thread of its own.
    pub fn spawn(observer: O) -> Result<Self, ObserverError> {
        let fields = observer.reads();
        let cadence = observer.cadence();
        let (to_thread, from_sim) = mpsc::sync_channel(QUEUE_BATCHES);
        let (recycle, recycled) = mpsc::channel();
        let failed = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&failed);
        let thread = std::thread::Builder::new()
            .name("stopgo-observer".into())
            .spawn(move || observe(observer, from_sim, recycle, flag))
            .map_err(|e| ThreadError::CannotStart(Arc::new(e)))?;
        Ok(Self {
            to_thread: Some(to_thread),
            thread: Some(thread),
            failed,
            batch: Vec::new(),
            batch_frames: 1,
            recycled,
            spare_frames: Vec::new(),
            spare_batches: Vec::new(),
            fields,
            cadence,
            done: None,
        })
    }

    /// The observer back, once [`finish`](Observer::finish) has been called.
    pub fn into_inner(mut self) -> Result<O, ObserverError> {
        self.done
            .take()
            .ok_or(ObserverError::Thread(ThreadError::NotFinished))
    }

    fn send(&mut self, message: Message) -> Result<(), ObserverError> {
        let sent = self
            .to_thread
            .as_ref()
            .is_some_and(|to| to.send(message).is_ok());
        if sent {
            Ok(())
        } else {
            Err(ThreadError::Stopped.into())
        }
    }

    /// A frame buffer, reused when the thread has given one back.
    fn spare_frame(&mut self) -> OwnedFrame {
        if self.spare_frames.is_empty() {
            while let Ok(mut batch) = self.recycled.try_recv() {
                self.spare_frames.append(&mut batch);
                self.spare_batches.push(batch);
            }
        }
        self.spare_frames.pop().unwrap_or_default()
    }

    /// Hands the frames copied so far to the thread.
    fn send_batch(&mut self) -> Result<(), ObserverError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let next = self
            .spare_batches
            .pop()
            .unwrap_or_else(|| Vec::with_capacity(self.batch_frames));
        let full = std::mem::replace(&mut self.batch, next);
        self.send(Message::Frames(full))
    }

    /// The observer's failure, asked of its thread (which answers a flush with it).
    fn failure(&mut self) -> ObserverError {
        match self.ask(Message::Flush) {
            Err(e) => e,
            Ok(()) => ThreadError::Failed.into(),
        }
    }

    /// Sends `message` with a reply channel and waits for the observer's answer.
    fn ask(&mut self, message: impl FnOnce(Reply) -> Message) -> Result<(), ObserverError> {
        let (reply, answer) = mpsc::sync_channel(1);
        self.send(message(reply))?;
        answer
            .recv()
            .unwrap_or_else(|_| Err(ThreadError::Panicked.into()))
    }
}

/// The observer's thread: calls it as the simulation would have, in order. After a failure
/// it calls nothing more but `finish`, and answers every question with the failure.
fn observe<O: Observer>(
    mut observer: O,
    from_sim: Receiver<Message>,
    recycle: Sender<Vec<OwnedFrame>>,
    failed: Arc<AtomicBool>,
) -> O {
    let mut error: Option<ObserverError> = None;
    let note = |r: Result<(), ObserverError>, error: &mut Option<ObserverError>| {
        if let Err(e) = r {
            failed.store(true, Ordering::Relaxed);
            error.get_or_insert(e);
        }
    };
    while let Ok(message) = from_sim.recv() {
        match message {
            Message::Start(info, reply) => {
                note(observer.start(&info.info()), &mut error);
                let _ = reply.send(error.as_ref().map_or(Ok(()), |e| Err(e.clone())));
            }
            Message::Frames(frames) => {
                for f in &frames {
                    if error.is_none() {
                        note(observer.record(&f.frame()), &mut error);
                    }
                }
                let _ = recycle.send(frames);
            }
            Message::Event(event) => {
                if error.is_none() {
                    note(observer.event(&event), &mut error);
                }
            }
            Message::Lane(t_s, change) => {
                if error.is_none() {
                    note(observer.lane_change(t_s, &change), &mut error);
                }
            }
            Message::Flush(reply) => {
                if error.is_none() {
                    note(observer.flush(), &mut error);
                }
                let _ = reply.send(error.as_ref().map_or(Ok(()), |e| Err(e.clone())));
            }
            Message::Finish(end, reply) => {
                let finished = observer.finish(&end);
                let _ = reply.send(match error.take() {
                    Some(e) => Err(e),
                    None => finished,
                });
                break;
            }
        }
    }
    observer
}

impl<O: Observer + Send + 'static> Observer for Background<O> {
    fn reads(&self) -> FrameFields {
        self.fields
    }

    fn cadence(&self) -> Cadence {
        self.cadence
    }

    fn start(&mut self, info: &RunInfo<'_>) -> Result<(), ObserverError> {
        self.batch_frames = batch_frames(info.kinds.len());
        let copy = Box::new(OwnedRunInfo::new(info));
        self.ask(|reply| Message::Start(copy, reply))
    }

    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        if self.failed.load(Ordering::Relaxed) {
            return Err(self.failure());
        }
        let mut copy = self.spare_frame();
        copy.fill_only(frame, self.fields);
        self.batch.push(copy);
        if self.batch.len() >= self.batch_frames {
            self.send_batch()?;
        }
        Ok(())
    }

    fn event(&mut self, event: &RunEvent) -> Result<(), ObserverError> {
        if self.failed.load(Ordering::Relaxed) {
            return Err(self.failure());
        }
        // After the frames before it.
        self.send_batch()?;
        self.send(Message::Event(event.clone()))
    }

    fn lane_change(
        &mut self,
        t_s: f64,
        change: &crate::lane_event::LaneChange,
    ) -> Result<(), ObserverError> {
        if self.failed.load(Ordering::Relaxed) {
            return Err(self.failure());
        }
        self.send_batch()?;
        self.send(Message::Lane(t_s, *change))
    }

    fn flush(&mut self) -> Result<(), ObserverError> {
        self.send_batch()?;
        self.ask(Message::Flush)
    }

    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        self.send_batch()?;
        let finished = self.ask(|reply| Message::Finish(end.clone(), reply));
        self.to_thread = None;
        if let Some(thread) = self.thread.take() {
            self.done = thread.join().ok();
        }
        finished
    }
}

impl<O: Observer + Send + 'static> Drop for Background<O> {
    fn drop(&mut self) {
        // Closing the channel ends the thread.
        self.to_thread = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
