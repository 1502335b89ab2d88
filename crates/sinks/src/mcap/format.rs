//! The formatting stage of the MCAP log: frames in, protobuf messages out.
//!
//! Formatting and compression share most of a log's cost (a 1000-vehicle frame is ~60 kB of
//! state and ~100 kB of scene protobuf), so formatting runs on its own thread, ahead of the
//! thread that compresses and writes: on two cores each has one. (Formatting the frames of a
//! batch in parallel as well gains nothing: the writer is the slower stage, and
//! rayon's idle workers spin on the core it needs.) Frames travel in batches, so the threads
//! meet once per batch rather than once per frame. TTC, the state message, the scene and
//! transform are functions of one frame; the choice of which frames draw the scene, the
//! unsafe episodes (the `/events` onsets) and the running metrics (`/metrics`) run from frame
//! to frame, in frame order; so the bytes written do not depend on batching. The episodes and
//! metrics are here rather than on the writer's thread because the writer, busy with zstd, is
//! the slower of the two: here they use the formatter's spare time instead of lengthening
//! the writer's (docs/performance.md).

use stopgo_metrics::{time_to_collision_s, SafetyConfig, Sample};

use super::episodes::{Episodes, EventKind, Onset};
use super::error::McapSinkError;
use super::log_writer::RunMeta;
use super::proto_buf::{log_time_ns, varint_field_len, ProtoBuf, DOUBLE_FIELD_LEN};
use super::running_metrics::RunningMetrics;
use super::scene::{ColorBy, SceneWriter};
use super::schema::{kind_value, level, state_field, vehicle_field};
use stopgo_sim::observer::{OwnedFrame, RunEvent, VehicleKind};

/// The `/scene` and `/tf` messages of one frame.
#[derive(Default)]
pub(crate) struct SceneMessages {
    pub(crate) ns: u64,
    pub(crate) scene: ProtoBuf,
    pub(crate) tf: ProtoBuf,
}

/// An `/events` message (`foxglove.Log`), before its encoding.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LogEvent {
    pub(crate) t_s: f64,
    pub(crate) level: u32,
    pub(crate) name: &'static str,
    pub(crate) vehicle: Option<usize>,
    /// TTC (s), spacing or gap (m) at the event; NaN when none applies.
    pub(crate) value: f64,
    pub(crate) message: String,
}

/// One frame's messages.
#[derive(Default)]
pub(crate) struct Formatted {
    /// Per vehicle, NaN when not closing in.
    pub(crate) ttc_s: Vec<f64>,
    pub(crate) state: ProtoBuf,
    /// Whether this frame draws the scene (then `scene` holds it).
    pub(crate) scene_due: bool,
    pub(crate) scene: SceneMessages,
    /// The onsets of unsafe episodes at this frame, in vehicle order.
    pub(crate) events: Vec<LogEvent>,
    /// The `/metrics` message.
    pub(crate) metrics: ProtoBuf,
}

/// Consecutive frames and their messages; the buffers go back and forth between the threads.
#[derive(Default)]
pub(crate) struct Batch {
    pub(crate) frames: Vec<OwnedFrame>,
    pub(crate) formatted: Vec<Formatted>,
}

/// How the scene is drawn: the options of [`McapOptions`](super::McapOptions) it needs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SceneOptions {
    pub(crate) color_by: ColorBy,
    pub(crate) speed_range_mps: Option<(f64, f64)>,
    pub(crate) min_interval_s: f64,
}

/// What is unsafe: the options of [`McapOptions`](super::McapOptions) the events and metrics
/// need.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SafetyOptions {
    pub(crate) ttc_threshold_s: f64,
    pub(crate) spacing_min_m: Option<f64>,
    pub(crate) spacing_max_m: Option<f64>,
}

/// Everything the formatter needs of [`McapOptions`](super::McapOptions).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FormatOptions {
    pub(crate) scene: SceneOptions,
    pub(crate) safety: SafetyOptions,
}

/// `vehicle 3 (hdv)`, or `vehicle 3` for a vehicle the run does not know.
pub(crate) fn vehicle_label(kinds: &[VehicleKind], i: usize) -> String {
    match kinds.get(i) {
        Some(kind) => format!("vehicle {i} ({kind})"),
        None => format!("vehicle {i}"),
    }
}

/// The `/events` message of a collision reported by the simulation.
pub(crate) fn collision_event(kinds: &[VehicleKind], event: &RunEvent) -> LogEvent {
    match *event {
        RunEvent::Collision {
            t_s,
            follower,
            leader,
            gap_m,
        } => LogEvent {
            t_s,
            level: level::ERROR,
            name: EventKind::Collision.name(),
            vehicle: Some(follower),
            value: gap_m,
            message: format!(
                "t = {t_s:.3} s: {} collided with {} (gap {gap_m:.3} m)",
                vehicle_label(kinds, follower),
                vehicle_label(kinds, leader)
            ),
        },
        RunEvent::Fallback {
            t_s,
            vehicle,
            started,
        } => LogEvent {
            t_s,
            level: level::WARNING,
            name: if started {
                EventKind::FallbackStart.name()
            } else {
                EventKind::FallbackEnd.name()
            },
            vehicle: Some(vehicle),
            value: 0.0,
            message: if started {
                format!(
                    "t = {t_s:.3} s: {} lost its V2V messages and falls back to ACC",
                    vehicle_label(kinds, vehicle)
                )
            } else {
                format!(
                    "t = {t_s:.3} s: {} receives V2V messages again (CACC)",
                    vehicle_label(kinds, vehicle)
                )
            },
        },
    }
}

/// `stopgo.VehicleKind` of a vehicle.
fn kind_number(kind: VehicleKind) -> u64 {
    match kind {
        VehicleKind::Leader => kind_value::LEADER,
        VehicleKind::Hdv => kind_value::HDV,
        VehicleKind::Cav => kind_value::CAV,
    }
}

/// Turns the frames of one run into messages.
pub(crate) struct FrameFormatter {
    ring: bool,
    scene: SceneWriter,
    scene_interval_ns: u64,
    last_scene_ns: Option<u64>,
    /// Per vehicle: its `id` and `kind` fields, and their length.
    state_heads: Vec<(ProtoBuf, usize)>,
    /// The last frame's time, positions and speeds when its scene was skipped: drawn at the
    /// end, so that the replay ends where the run did.
    skipped: Option<(u64, Vec<f64>, Vec<f64>)>,
    kinds: Vec<VehicleKind>,
    safety: SafetyOptions,
    episodes: Episodes,
    metrics: RunningMetrics,
    onsets: Vec<Onset>,
}

impl FrameFormatter {
    /// `meta` must have passed [`RunMeta::validate`]. Fails when the safety options and the
    /// sampling interval do not make a [`SafetyConfig`].
    pub(crate) fn new(meta: &RunMeta, options: FormatOptions) -> Result<Self, McapSinkError> {
        let n = meta.kinds.len();
        let o = options.safety;
        let config = SafetyConfig::new(o.ttc_threshold_s, meta.dt_s * meta.record_every as f64)?
            .with_spacing_bounds(o.spacing_min_m, o.spacing_max_m)?;
        let options = options.scene;
        Ok(Self {
            ring: meta.ring_length_m.is_some(),
            scene: SceneWriter::new(
                &meta.kinds,
                &meta.lengths_m,
                meta.ring_length_m,
                options.color_by,
                options.speed_range_mps,
            ),
            scene_interval_ns: log_time_ns(options.min_interval_s),
            last_scene_ns: None,
            state_heads: meta
                .kinds
                .iter()
                .enumerate()
                .map(|(i, kind)| {
                    let mut head = ProtoBuf::default();
                    head.varint(vehicle_field::ID, i as u64);
                    head.varint(vehicle_field::KIND, kind_number(*kind));
                    let len = head.bytes.len();
                    (head, len)
                })
                .collect(),
            skipped: None,
            kinds: meta.kinds.clone(),
            safety: o,
            episodes: Episodes::new(n, o.ttc_threshold_s, o.spacing_min_m, o.spacing_max_m),
            metrics: RunningMetrics::new(config, n)?,
            onsets: Vec::new(),
        })
    }

    /// Formats every frame of `batch` (whose frames have one value per vehicle each).
    pub(crate) fn format(&mut self, batch: &mut Batch) -> Result<(), McapSinkError> {
        let Batch { frames, formatted } = batch;
        if formatted.len() < frames.len() {
            formatted.resize_with(frames.len(), Formatted::default);
        }
        let formatted = &mut formatted[..frames.len()];
        // Which frames draw the scene: at most one per scene_min_interval_s of simulated time.
        for (f, out) in frames.iter().zip(formatted.iter_mut()) {
            let f = f.frame();
            let ns = log_time_ns(f.t_s);
            // 1 µs of slack: the grid t = k·dt rounds to nanoseconds unevenly.
            out.scene_due = self.last_scene_ns.is_none_or(|last| {
                ns.saturating_add(1_000) >= last.saturating_add(self.scene_interval_ns)
            });
            if out.scene_due {
                if self.last_scene_ns.is_none() {
                    self.scene.fix_speed_range(f.v_mps);
                }
                self.last_scene_ns = Some(ns);
            }
        }
        for (f, out) in frames.iter().zip(formatted.iter_mut()) {
            self.format_frame(f, out);
            self.observe(f, out)?;
        }
        if let (Some(f), Some(out)) = (frames.last().map(OwnedFrame::frame), formatted.last()) {
            if out.scene_due {
                self.skipped = None;
            } else {
                let (mut x, mut v) = self
                    .skipped
                    .take()
                    .map(|(_, x, v)| (x, v))
                    .unwrap_or_default();
                x.clear();
                x.extend_from_slice(f.x_m);
                v.clear();
                v.extend_from_slice(f.v_mps);
                self.skipped = Some((log_time_ns(f.t_s), x, v));
            }
        }
        Ok(())
    }

    /// The `/events` message of a collision, if it starts a new episode.
    pub(crate) fn collision(&mut self, event: &RunEvent) -> Option<LogEvent> {
        match *event {
            RunEvent::Collision { follower, .. } => self
                .episodes
                .collision_onset(follower)
                .then(|| collision_event(&self.kinds, event)),
            RunEvent::Fallback { .. } => Some(collision_event(&self.kinds, event)),
        }
    }

    /// The frame's onsets of unsafe episodes and its `/metrics` message, after its TTC.
    fn observe(&mut self, f: &OwnedFrame, out: &mut Formatted) -> Result<(), McapSinkError> {
        let f = f.frame();
        self.onsets.clear();
        self.episodes
            .observe(&out.ttc_s, f.spacing_m, f.gap_m, &mut self.onsets);
        self.metrics.observe(
            f.t_s,
            &Sample {
                speed_mps: f.v_mps,
                spacing_m: f.spacing_m,
                gap_m: f.gap_m,
            },
            f.predecessor,
        )?;
        out.events.clear();
        for onset in &self.onsets {
            out.events.push(LogEvent {
                t_s: f.t_s,
                level: level::WARNING,
                name: onset.kind.name(),
                vehicle: Some(onset.vehicle),
                value: onset.value,
                message: self.onset_text(onset, f.gap_m[onset.vehicle], f.t_s),
            });
        }
        out.metrics.clear();
        self.metrics.write(&mut out.metrics, f.t_s);
        Ok(())
    }

    fn onset_text(&self, onset: &Onset, gap_m: f64, t_s: f64) -> String {
        let who = vehicle_label(&self.kinds, onset.vehicle);
        let o = &self.safety;
        match onset.kind {
            EventKind::TtcBelowThreshold => format!(
                "t = {t_s:.3} s: {who}: TTC {:.3} s at or below {} s (gap {gap_m:.3} m)",
                onset.value, o.ttc_threshold_s
            ),
            EventKind::SpacingBelowMin => format!(
                "t = {t_s:.3} s: {who}: spacing {:.3} m below the bound {} m",
                onset.value,
                o.spacing_min_m.unwrap_or(f64::NAN)
            ),
            EventKind::SpacingAboveMax => format!(
                "t = {t_s:.3} s: {who}: spacing {:.3} m above the bound {} m",
                onset.value,
                o.spacing_max_m.unwrap_or(f64::NAN)
            ),
            EventKind::Collision => format!("t = {t_s:.3} s: {who} collided"),
            // Reported by the simulation (`collision_event`), never an episode's onset.
            EventKind::FallbackStart => format!("t = {t_s:.3} s: {who} falls back to ACC"),
            EventKind::FallbackEnd => format!("t = {t_s:.3} s: {who} back to CACC"),
        }
    }

    /// The scene of the last frame, if it was skipped.
    pub(crate) fn last_skipped_scene(&mut self) -> Option<SceneMessages> {
        let (ns, x, v) = self.skipped.take()?;
        let mut out = SceneMessages {
            ns,
            ..SceneMessages::default()
        };
        self.scene.write_scene(&mut out.scene, ns, &x, &v);
        self.scene.write_transform(&mut out.tf, ns, &x);
        Some(out)
    }

    /// TTC and the `/platoon/state` message of a frame, and its `/scene` and `/tf` when due.
    fn format_frame(&self, f: &OwnedFrame, out: &mut Formatted) {
        let f = f.frame();
        let (x, v, a, spacing, gap) = (f.x_m, f.v_mps, f.a_mps2, f.spacing_m, f.gap_m);
        let n = x.len();
        out.ttc_s.clear();
        // With cut-ins or cut-outs the frame names each vehicle's predecessor (and a vehicle
        // not in the lane has NaN values and no message).
        let lane = f.predecessor;
        out.ttc_s.extend((0..n).map(|i| {
            // Vehicle i follows i − 1; on a ring vehicle 0 follows the last one.
            let predecessor = match i {
                _ if !lane.is_empty() => lane[i],
                0 if self.ring => Some(n - 1),
                0 => None,
                _ => Some(i - 1),
            };
            predecessor
                .and_then(|p| time_to_collision_s(gap[i], v[i] - v[p]))
                .unwrap_or(f64::NAN)
        }));

        let b = &mut out.state;
        b.clear();
        b.double(state_field::T, f.t_s);
        let present = |x: f64| if x.is_nan() { 0 } else { DOUBLE_FIELD_LEN };
        for i in 0..n {
            if !lane.is_empty() && x[i].is_nan() {
                continue;
            }
            let (head, head_len) = &self.state_heads[i];
            let predecessor = lane.get(i).copied().flatten().map(|p| p as u64);
            let len = head_len
                + 3 * DOUBLE_FIELD_LEN
                + present(spacing[i])
                + present(gap[i])
                + present(out.ttc_s[i])
                + predecessor.map_or(0, varint_field_len);
            b.len_prefix(state_field::VEHICLES, len);
            b.raw(&head.bytes);
            b.double(vehicle_field::X, x[i]);
            b.double(vehicle_field::V, v[i]);
            b.double(vehicle_field::A, a[i]);
            b.opt_double(vehicle_field::SPACING, spacing[i]);
            b.opt_double(vehicle_field::GAP, gap[i]);
            b.opt_double(vehicle_field::TTC, out.ttc_s[i]);
            if let Some(p) = predecessor {
                b.varint(vehicle_field::PREDECESSOR, p);
            }
        }

        if out.scene_due {
            let s = &mut out.scene;
            s.ns = log_time_ns(f.t_s);
            s.scene.clear();
            self.scene.write_scene(&mut s.scene, s.ns, x, v);
            s.tf.clear();
            self.scene.write_transform(&mut s.tf, s.ns, x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stopgo_sim::observer::{Frame, VehicleKind};

    fn meta(n: usize) -> RunMeta {
        RunMeta {
            scenario_name: "t".into(),
            seed: 1,
            dt_s: 0.1,
            steps: 100,
            record_every: 1,
            kinds: vec![VehicleKind::Hdv; n],
            lengths_m: vec![5.0; n],
            ring_length_m: None,
        }
    }

    fn frame_buf(step: u64, n: usize) -> OwnedFrame {
        let t_s = step as f64 * 0.1;
        let x: Vec<f64> = (0..n)
            .map(|i| t_s * 20.0 - 30.0 * i as f64 + 0.1 * step as f64)
            .collect();
        let v: Vec<f64> = (0..n).map(|i| 20.0 - 0.37 * i as f64).collect();
        // Below the 29 m bound at two steps of every five: episodes start and end.
        let spacing: Vec<f64> = (0..n)
            .map(|i| 28.4 + 0.4 * ((step as usize + i) % 5) as f64)
            .collect();
        let gap: Vec<f64> = spacing.iter().map(|s| s - 5.0).collect();
        let mut f = OwnedFrame::default();
        f.fill(&Frame {
            step,
            t_s,
            x_m: &x,
            v_mps: &v,
            a_mps2: &v,
            spacing_m: &spacing,
            gap_m: &gap,
            predecessor: &[],
        });
        f
    }

    /// Every message of `steps` frames formatted in batches of `size`, in order.
    fn messages(steps: u64, size: usize, interval_s: f64) -> (Vec<Vec<u8>>, Option<Vec<u8>>) {
        let n = 7;
        let options = FormatOptions {
            scene: SceneOptions {
                color_by: ColorBy::Speed,
                speed_range_mps: None,
                min_interval_s: interval_s,
            },
            safety: SafetyOptions {
                ttc_threshold_s: 3.0,
                spacing_min_m: Some(29.0),
                spacing_max_m: None,
            },
        };
        let mut formatter = FrameFormatter::new(&meta(n), options).expect("valid options");
        let mut out = Vec::new();
        let frames: Vec<u64> = (0..steps).collect();
        for chunk in frames.chunks(size) {
            let mut batch = Batch {
                frames: chunk.iter().map(|&s| frame_buf(s, n)).collect(),
                formatted: Vec::new(),
            };
            formatter.format(&mut batch).expect("frames of 7 vehicles");
            for f in &batch.formatted[..batch.frames.len()] {
                out.push(f.state.bytes.clone());
                if f.scene_due {
                    out.push(f.scene.scene.bytes.clone());
                    out.push(f.scene.tf.bytes.clone());
                }
                for e in &f.events {
                    out.push(e.message.clone().into_bytes());
                }
                out.push(f.metrics.bytes.clone());
            }
        }
        let last = formatter.last_skipped_scene().map(|s| s.scene.bytes);
        (out, last)
    }

    #[test]
    fn batching_does_not_change_the_bytes() {
        let one = messages(23, 1, 0.25);
        for size in [2, 3, 8, 23] {
            assert!(messages(23, size, 0.25) == one, "batches of {size}");
        }
        // Scenes at t = 0, 0.3, 0.6, …, 2.1 s (0.25 s apart at least, on a 0.1 s grid):
        // 23 states + 8 × (scene + tf) + 23 metrics, and an event where a vehicle's spacing
        // falls below the bound (28.4 and 28.8 m of the cycle 28.4 … 30.0 m).
        let below = |step: usize, i: usize| (step + i) % 5 < 2;
        let onsets = (0..23)
            .flat_map(|step| (0..7).map(move |i| (step, i)))
            .filter(|&(step, i)| below(step, i) && (step == 0 || !below(step - 1, i)))
            .count();
        assert!(onsets > 0);
        assert_eq!(one.0.len(), 23 + 8 * 2 + 23 + onsets);
        // The last frame (2.2 s) was skipped: drawn at the end.
        assert!(one.1.is_some());
        assert!(messages(22, 4, 0.25).1.is_none());
    }
}
