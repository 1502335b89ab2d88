//! Pacing: a run held to a multiple of real time, for a live view that a person watches.
//!
//! [`Pacer`] is an [`Observer`] that sleeps in [`record`](Observer::record) until the wall
//! clock has caught up with the frame's simulated time divided by the speed, and in
//! [`finish`](Observer::finish) until it has caught up with the end of the run. It never runs
//! ahead: a simulation slower than the speed asked for just runs as fast as it can. The clock
//! starts with the first frame.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use stopgo_sim::observer::{Frame, FrameFields, Observer, ObserverError, RunEnd};

/// Longest single sleep: the cancel flag is looked at in between.
const SLICE: Duration = Duration::from_millis(50);

/// Holds the simulation to `speed` × real time (see the [module](self) documentation).
#[derive(Debug)]
pub struct Pacer<'a> {
    speed: f64,
    cancel: &'a AtomicBool,
    /// Wall clock and simulated time of the first frame.
    origin: Option<(Instant, f64)>,
}

impl<'a> Pacer<'a> {
    /// `speed` simulated seconds per wall-clock second (finite and > 0; anything else does not
    /// pace). Sleeping stops early once `cancel` is set.
    pub fn new(speed: f64, cancel: &'a AtomicBool) -> Self {
        Self {
            speed,
            cancel,
            origin: None,
        }
    }

    fn wait_until(&mut self, t_s: f64) {
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return;
        }
        let (start, t0) = *self.origin.get_or_insert((Instant::now(), t_s));
        let ahead_s = (t_s - t0) / self.speed;
        if !(ahead_s.is_finite() && ahead_s > 0.0) {
            return;
        }
        // A due time past what the clock holds is never reached: wait for the cancel flag.
        let due = Duration::try_from_secs_f64(ahead_s)
            .ok()
            .and_then(|d| start.checked_add(d));
        while !self.cancel.load(Ordering::Relaxed) {
            let now = Instant::now();
            let left = match due {
                Some(due) if now >= due => break,
                Some(due) => due - now,
                None => SLICE,
            };
            std::thread::sleep(left.min(SLICE));
        }
    }
}

impl Observer for Pacer<'_> {
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        self.wait_until(frame.t_s);
        Ok(())
    }

    fn reads(&self) -> FrameFields {
        FrameFields {
            x: false,
            v: false,
            a: false,
            spacing: false,
            gap: false,
        }
    }

    fn finish(&mut self, end: &RunEnd) -> Result<(), ObserverError> {
        self.wait_until(end.t_end_s);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(t_s: f64) -> Frame<'static> {
        Frame {
            step: 0,
            t_s,
            x_m: &[],
            v_mps: &[],
            a_mps2: &[],
            spacing_m: &[],
            gap_m: &[],
            predecessor: &[],
        }
    }

    #[test]
    fn a_paced_run_takes_its_simulated_time_over_the_speed() {
        let cancel = AtomicBool::new(false);
        let mut pacer = Pacer::new(4.0, &cancel);
        let start = Instant::now();
        for k in 0..=8 {
            pacer.record(&frame(k as f64 * 0.1)).unwrap();
        }
        // 0.8 s simulated at 4x: at least 0.2 s.
        assert!(start.elapsed() >= Duration::from_millis(200));
    }

    #[test]
    fn a_wait_past_the_clock_ends_with_the_cancel_flag_not_a_panic() {
        let cancel = AtomicBool::new(false);
        let mut slow = Pacer::new(1e-300, &cancel);
        slow.record(&frame(0.0)).unwrap();
        std::thread::scope(|scope| {
            scope.spawn(|| {
                std::thread::sleep(Duration::from_millis(200));
                cancel.store(true, Ordering::Relaxed);
            });
            slow.record(&frame(1.0)).unwrap();
        });
        assert!(cancel.load(Ordering::Relaxed));
    }

    #[test]
    fn no_pacing_without_a_finite_speed_or_once_cancelled() {
        let cancel = AtomicBool::new(false);
        let mut fast = Pacer::new(f64::INFINITY, &cancel);
        let start = Instant::now();
        fast.record(&frame(0.0)).unwrap();
        fast.record(&frame(1000.0)).unwrap();
        assert!(start.elapsed() < Duration::from_secs(10));
        cancel.store(true, Ordering::Relaxed);
        let mut cancelled = Pacer::new(1.0, &cancel);
        cancelled.record(&frame(0.0)).unwrap();
        cancelled.record(&frame(1000.0)).unwrap();
        assert!(start.elapsed() < Duration::from_secs(10));
    }
}
