//! From the law's command to the vehicle's acceleration, for vehicles that are not ideal:
//! a driver's acceleration noise (docs/format.md §7 `model.noise`) and an actuator lag
//! (`actuator_lag_s`, docs/model.md §5b).
//!
//! The kernels compute every vehicle's command `u` (the law, within its bounds) and add the
//! driver's noise in their last pass ([`Layout::reuse_piece`]); this pass then rewrites the
//! speed derivative of the lagged vehicles. For each vehicle:
//!
//! ```text
//! u' = clamp(u + ξ_i, a_min, a_max)      (ξ_i the driver's noise of this step, 0 if none)
//! τ_a ȧ = u' − a,   v̇ = a               (with a lag: a is a state of the integrator)
//! v̇ = u'                                (without)
//! ```
//!
//! and `v̇ ≥ 0` at standstill, as for every vehicle. The lag states follow the `2·followers`
//! position and speed components, one per lagged vehicle in vehicle order, so the gathers and
//! kernels of the ideal platoon read the same components as before; a platoon without lags
//! skips this pass.

use super::layout::Layout;

/// The vehicles this pass rewrites, and how.
#[derive(Debug, Clone, Default)]
pub(super) struct Actuation {
    /// Per follower: the index of its lag state in `y` and 1/τ_a, if lagged.
    lag: Vec<Option<(usize, f64)>>,
    /// The lagged followers, in order (their lag states are consecutive).
    lagged: Vec<usize>,
    /// Some driver is noisy: every follower goes through the noise loop (ξ = 0 for the rest).
    noisy: bool,
}

impl Actuation {
    /// `lags_s[k]`: follower k's actuator lag (0: none); the lag states start at `first_state`.
    pub(super) fn new(lags_s: &[f64], first_state: usize) -> Self {
        let mut lag = vec![None; lags_s.len()];
        let mut lagged = Vec::new();
        for (k, &lag_s) in lags_s.iter().enumerate() {
            if lag_s > 0.0 {
                lag[k] = Some((first_state + lagged.len(), 1.0 / lag_s));
                lagged.push(k);
            }
        }
        Actuation {
            lag,
            lagged,
            noisy: false,
        }
    }

    /// Number of lag states (extra components of the integrator's state).
    pub(super) fn states(&self) -> usize {
        self.lagged.len()
    }

    /// Follower whose lag state is component `state`, if it is one.
    pub(super) fn follower_of_state(&self, state: usize) -> Option<usize> {
        let first = self.lagged.first().and_then(|&k| self.lag[k])?.0;
        state
            .checked_sub(first)
            .and_then(|j| self.lagged.get(j).copied())
    }

    pub(super) fn set_noisy(&mut self, noisy: bool) {
        self.noisy = noisy;
    }

    /// Nothing to rewrite after the kernels (the kernels add the noise themselves, in their
    /// last pass: [`Layout::reuse_piece`]).
    pub(super) fn is_ideal(&self) -> bool {
        self.lagged.is_empty()
    }

    /// Whether follower `k`'s acceleration is not its command.
    #[inline]
    pub(super) fn rewrites(&self, k: usize) -> bool {
        self.noisy || self.lag[k].is_some()
    }

    /// The speed derivative of follower `k` from its command `command_mps2` (the law within
    /// its bounds), its noise `noise_mps2` and the stage state `y`, and, when it is lagged,
    /// its lag state's index and derivative.
    #[inline(always)]
    fn accel(
        &self,
        layout: &Layout,
        k: usize,
        command_mps2: f64,
        noise_mps2: f64,
        y: &[f64],
    ) -> (f64, Option<(usize, f64)>) {
        let i = k + layout.offset;
        let u = if self.noisy {
            (command_mps2 + noise_mps2)
                .max(layout.accel_min[i])
                .min(layout.accel_max[i])
        } else {
            command_mps2
        };
        let (a, lag) = match self.lag[k] {
            Some((s, inv_lag)) => (y[s], Some((s, (u - y[s]) * inv_lag))),
            None => (u, None),
        };
        let v = y[2 * k + 1];
        (if v <= 0.0 { a.max(0.0) } else { a }, lag)
    }

    /// Follower `k`'s acceleration now, as this pass will write it (what a CACC behind it
    /// without communication delay reads).
    pub(super) fn actual_accel_mps2(
        &self,
        layout: &Layout,
        k: usize,
        command_mps2: f64,
        noise_mps2: &[f64],
        y: &[f64],
    ) -> f64 {
        let xi = noise_mps2.get(k).copied().unwrap_or(0.0);
        self.accel(layout, k, command_mps2, xi, y).0
    }

    /// Rewrites `dy` for every lagged vehicle. `command_mps2[k]` is follower k's command of
    /// this evaluation, `noise_mps2[k]` its noise (empty: none).
    pub(super) fn apply(
        &self,
        layout: &Layout,
        y: &[f64],
        dy: &mut [f64],
        command_mps2: &[f64],
        noise_mps2: &[f64],
    ) {
        for &k in &self.lagged {
            let xi = noise_mps2.get(k).copied().unwrap_or(0.0);
            let (a, lag) = self.accel(layout, k, command_mps2[k], xi, y);
            dy[2 * k + 1] = a;
            if let Some((s, d)) = lag {
                dy[s] = d;
            }
        }
    }
}
