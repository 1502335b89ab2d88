//! What a delay-differential system supplies: its size, its delays, its right-hand side.

use crate::history::Past;

/// A system `y'(t) = f(t, y(t), past)` whose components read their own and a few other
/// components' past at a set of constant delays.
///
/// The delays are declared once ([`DelaySystem::delays_s`]); the right-hand side then asks
/// [`Past::lag`] for lag *k* and reads any component at `t − delays_s()[k]`. Declaring the delays
/// up front lets the integrator precompute the ring-buffer offsets and interpolation weights:
/// a lookup costs four multiply-adds.
pub trait DelaySystem {
    /// What [`DelaySystem::event`] reports when the caller should stop (use `()` if never).
    type Event;

    /// Number of scalar components of the state.
    fn dim(&self) -> usize;

    /// The constant delays (seconds, ≥ 0) the right-hand side reads; index = lag id.
    /// A zero delay reads the current stage state (no history lookup).
    fn delays_s(&self) -> &[f64];

    /// Writes `dy = f(t, y, past)`. `y` is the current stage state; `past` gives delayed
    /// values. Called once per stage: it should not allocate.
    fn rhs(&mut self, t_s: f64, y: &[f64], past: &Past<'_>, dy: &mut [f64]);

    /// Called after every accepted step with the new state: `Some` stops the caller's loop
    /// with that reason (a collision, a threshold crossed). Default: never.
    fn event(&mut self, _t_s: f64, _y: &[f64]) -> Option<Self::Event> {
        None
    }
}

/// The solution before the start time: value and derivative of every component at `t_s ≤ t0`.
///
/// `Sync`: a large system's history rows are filled on several threads at once.
pub trait InitialHistory: Sync {
    /// Writes `y(t_s)` and `y'(t_s)` (the derivative from the left at `t0`).
    fn state(&self, t_s: f64, y: &mut [f64], dy: &mut [f64]);
}

/// An [`InitialHistory`] from a closure `|t_s, y, dy|`.
pub struct FnHistory<F>(pub F);

impl<F: Fn(f64, &mut [f64], &mut [f64]) + Sync> InitialHistory for FnHistory<F> {
    fn state(&self, t_s: f64, y: &mut [f64], dy: &mut [f64]) {
        (self.0)(t_s, y, dy)
    }
}
