//! What a follower saw before its predecessor changed at a lane event. A driver reacts to
//! what it saw its delay ago: until `t_event + delay` its delayed inputs are those of the
//! vehicle it followed then, and the vehicle now ahead is seen from then on. The platoon's
//! state stays in lane order, so the vehicle followed before is read through a view: from its
//! components if it is still in the lane, from a ghost's if it left (two components that carry
//! its history over the event, then coast; nobody reads them after the event's time).

use stopgo_dde::LagView;

use super::layout::Layout;

/// Whose data an earlier view reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ahead {
    /// The open-road leader (its prescribed motion).
    Leader,
    /// The vehicle (or ghost) whose position is this state component; its speed follows.
    Component(usize),
}

/// Vehicle `vehicle` (a slot) sees `ahead` (of length `length_m`) at delayed times before
/// `before_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Earlier {
    pub vehicle: usize,
    pub before_s: f64,
    pub ahead: Ahead,
    pub length_m: f64,
}

/// What a follower sees of the vehicle ahead at a delayed time: its position, speed,
/// acceleration (read only where asked), its length.
pub(super) struct AheadSeen {
    pub(super) x_m: f64,
    pub(super) v_mps: f64,
    pub(super) length_m: f64,
    pub(super) ahead: Ahead,
}

impl Layout {
    /// The earlier view vehicle `i` reads at the delayed time `t_d_s`, if any.
    #[inline(never)]
    pub(super) fn earlier_at(&self, i: usize, t_d_s: f64) -> Option<&Earlier> {
        self.earlier
            .iter()
            .find(|e| e.vehicle == i && t_d_s < e.before_s)
    }

    /// What vehicle `i` sees ahead through the view `pred` (at delay `delay_s` from `t_s`) if
    /// that is not its current predecessor.
    #[inline(never)]
    pub(super) fn earlier_seen(
        &self,
        i: usize,
        t_s: f64,
        delay_s: f64,
        pred: &LagView<'_>,
    ) -> Option<AheadSeen> {
        let e = self.earlier_at(i, t_s - delay_s)?;
        let (x_m, v_mps) = match e.ahead {
            Ahead::Leader => {
                let (x, v, _) = self.leader_seen(t_s - delay_s);
                (x, v)
            }
            Ahead::Component(c) => (pred.value(c), pred.value(c + 1)),
        };
        Some(AheadSeen {
            x_m,
            v_mps,
            length_m: e.length_m,
            ahead: e.ahead,
        })
    }

    /// The acceleration of what [`Layout::earlier_seen`] saw.
    pub(super) fn earlier_accel(
        &self,
        ahead: Ahead,
        t_s: f64,
        delay_s: f64,
        pred: &LagView<'_>,
    ) -> f64 {
        match ahead {
            Ahead::Leader => self.leader_seen(t_s - delay_s).2,
            Ahead::Component(c) => pred.derivative(c + 1),
        }
    }
}
