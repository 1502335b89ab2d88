//! Finds the start of each unsafe episode, vehicle by vehicle, from the recorded frames.
//!
//! An episode is a run of consecutive recorded steps in one condition: TTC at or below the
//! threshold, spacing below Δx⁻, spacing above Δx⁺. Only its onset becomes an event, so a
//! vehicle that tailgates for a minute gives one line in the log, not six hundred.
//! Collisions come from the simulation ([`RunEvent::Collision`](stopgo_sim::observer::RunEvent));
//! they too are logged once per episode (until the gap is positive again).

/// Which condition an event reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EventKind {
    Collision,
    TtcBelowThreshold,
    SpacingBelowMin,
    SpacingAboveMax,
    FallbackStart,
    FallbackEnd,
}

impl EventKind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            EventKind::Collision => "collision",
            EventKind::TtcBelowThreshold => "ttc_below_threshold",
            EventKind::SpacingBelowMin => "spacing_below_min",
            EventKind::SpacingAboveMax => "spacing_above_max",
            EventKind::FallbackStart => "v2v_fallback_start",
            EventKind::FallbackEnd => "v2v_fallback_end",
        }
    }
}

/// The onset of an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Onset {
    pub(crate) kind: EventKind,
    pub(crate) vehicle: usize,
    /// TTC (s) or spacing (m) at the onset.
    pub(crate) value: f64,
}

/// Per-vehicle "in an episode" flags.
pub(crate) struct Episodes {
    ttc_threshold_s: f64,
    spacing_min_m: f64,
    spacing_max_m: f64,
    ttc_low: Vec<bool>,
    below_min: Vec<bool>,
    above_max: Vec<bool>,
    colliding: Vec<bool>,
}

impl Episodes {
    pub(crate) fn new(
        n_vehicles: usize,
        ttc_threshold_s: f64,
        spacing_min_m: Option<f64>,
        spacing_max_m: Option<f64>,
    ) -> Self {
        Self {
            ttc_threshold_s,
            spacing_min_m: spacing_min_m.unwrap_or(f64::NEG_INFINITY),
            spacing_max_m: spacing_max_m.unwrap_or(f64::INFINITY),
            ttc_low: vec![false; n_vehicles],
            below_min: vec![false; n_vehicles],
            above_max: vec![false; n_vehicles],
            colliding: vec![false; n_vehicles],
        }
    }

    /// Takes one frame (`ttc_s` NaN where undefined) and appends the onsets to `out`.
    pub(crate) fn observe(
        &mut self,
        ttc_s: &[f64],
        spacing_m: &[f64],
        gap_m: &[f64],
        out: &mut Vec<Onset>,
    ) {
        for (vehicle, ((&ttc, &spacing), &gap)) in
            ttc_s.iter().zip(spacing_m).zip(gap_m).enumerate()
        {
            let conditions = [
                (
                    EventKind::TtcBelowThreshold,
                    ttc <= self.ttc_threshold_s,
                    ttc,
                ),
                (
                    EventKind::SpacingBelowMin,
                    spacing < self.spacing_min_m,
                    spacing,
                ),
                (
                    EventKind::SpacingAboveMax,
                    spacing > self.spacing_max_m,
                    spacing,
                ),
            ];
            for (kind, now, value) in conditions {
                let flag = match kind {
                    EventKind::TtcBelowThreshold => &mut self.ttc_low[vehicle],
                    EventKind::SpacingBelowMin => &mut self.below_min[vehicle],
                    _ => &mut self.above_max[vehicle],
                };
                if now && !*flag {
                    out.push(Onset {
                        kind,
                        vehicle,
                        value,
                    });
                }
                *flag = now;
            }
            // A collision episode ends when the gap opens again.
            if gap > 0.0 {
                self.colliding[vehicle] = false;
            }
        }
    }

    /// Whether a collision of `vehicle` starts a new episode (and marks it as started).
    pub(crate) fn collision_onset(&mut self, vehicle: usize) -> bool {
        match self.colliding.get_mut(vehicle) {
            Some(flag) => !std::mem::replace(flag, true),
            // A vehicle the frames do not know: log it rather than drop it.
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAN: f64 = f64::NAN;

    /// Vehicle 1's TTC goes 5, 2, 2.5, NaN, 1 with TTC* = 3: episodes start at frames 1 and 4.
    /// Its spacing goes 20, 6, 6, 65, 30 with bounds [7, 60]: below at frame 1, above at 3.
    #[test]
    fn only_onsets_are_reported() {
        let mut e = Episodes::new(2, 3.0, Some(7.0), Some(60.0));
        let ttc = [5.0, 2.0, 2.5, NAN, 1.0];
        let spacing = [20.0, 6.0, 6.0, 65.0, 30.0];
        let mut frames = Vec::new();
        for k in 0..5 {
            let mut out = Vec::new();
            e.observe(
                &[NAN, ttc[k]],
                &[NAN, spacing[k]],
                &[NAN, spacing[k] - 5.0],
                &mut out,
            );
            frames.push(out);
        }
        let onset = |kind, value| Onset {
            kind,
            vehicle: 1,
            value,
        };
        assert_eq!(frames[0], vec![]);
        assert_eq!(
            frames[1],
            vec![
                onset(EventKind::TtcBelowThreshold, 2.0),
                onset(EventKind::SpacingBelowMin, 6.0)
            ]
        );
        assert_eq!(frames[2], vec![]);
        assert_eq!(frames[3], vec![onset(EventKind::SpacingAboveMax, 65.0)]);
        assert_eq!(frames[4], vec![onset(EventKind::TtcBelowThreshold, 1.0)]);
    }

    #[test]
    fn collisions_once_per_episode() {
        let mut e = Episodes::new(2, 3.0, None, None);
        assert!(e.collision_onset(1));
        assert!(!e.collision_onset(1));
        let mut out = Vec::new();
        // Still overlapping: the episode goes on.
        e.observe(&[NAN, 0.0], &[NAN, 4.0], &[NAN, -1.0], &mut out);
        assert!(!e.collision_onset(1));
        // Gap open again: the next collision is a new episode.
        e.observe(&[NAN, NAN], &[NAN, 6.0], &[NAN, 1.0], &mut out);
        assert!(e.collision_onset(1));
        assert!(e.collision_onset(7));
    }
}
