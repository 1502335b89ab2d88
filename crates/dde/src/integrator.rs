//! The fixed-step stepping loop.

use crate::error::DdeError;
use crate::history::{LagStage, Past, Ring};
use crate::method::Method;
use crate::system::{DelaySystem, InitialHistory};

/// Largest history the integrator will allocate (bytes); callers that know the machine's
/// memory should check [`history_bytes`] against it first.
const MAX_HISTORY_BYTES: u128 = 1 << 40;

/// Settings of an [`Integrator`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    pub method: Method,
    /// Fixed step, seconds.
    pub dt_s: f64,
    /// Start time, seconds; the history covers `t ≤ t0_s`.
    pub t0_s: f64,
}

/// What one call to [`Integrator::step`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum StepOutcome<E> {
    /// The step was taken; the integrator now stands at `t_s`.
    Advanced { t_s: f64 },
    /// The step was taken and the system reported an event at `t_s`.
    Event { t_s: f64, event: E },
    /// The new state has a NaN or infinity (first such component): stop, the run blew up.
    NonFinite { t_s: f64, component: usize },
}

/// Work done so far, for regression tests that pin the cost of a computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Right-hand-side evaluations (each covers the whole system).
    pub rhs_evals: u64,
}

/// Bytes the history of `dim` components needs for a longest delay `max_delay_s` at step
/// `dt_s` (values and derivatives). Useful to refuse a run before allocating it.
pub fn history_bytes(dim: usize, max_delay_s: f64, dt_s: f64) -> u128 {
    let rows = history_rows(max_delay_s, dt_s);
    rows * dim as u128 * 2 * 8
}

fn history_rows(max_delay_s: f64, dt_s: f64) -> u128 {
    // The longest lag reaches ceil(τ/dt) + 1 rows back from the current one at the first
    // stage; one more row holds the current point.
    let back = (max_delay_s / dt_s).ceil().max(0.0);
    let need = if back.is_finite() && back < 1e30 {
        back as u128 + 2
    } else {
        u128::MAX / 64
    };
    need.checked_next_power_of_two().unwrap_or(u128::MAX / 64)
}

/// Fixed-step explicit integrator (Euler, Heun, RK4) for a [`DelaySystem`].
///
/// Delayed values come from the cubic Hermite interpolant of the stored grid points. Where a
/// delay is shorter than the stage offset (0 < τ < c·dt) the delayed time falls inside the
/// current step; the last completed interval's cubic is then extrapolated, and a delay
/// strictly between 0 and dt makes the first stage depend on the derivative it computes, so
/// that stage is evaluated twice (one fixed-point pass; [`Stats::rhs_evals`] counts it).
///
/// The stepping loop does not allocate.
pub struct Integrator {
    method: Method,
    dt_s: f64,
    t0_s: f64,
    n: i64,
    y: Vec<f64>,
    stage_y: Vec<f64>,
    k: [Vec<f64>; 4],
    ring: Ring,
    /// `tables[i][k]`: where lag k falls at the i-th distinct stage time.
    tables: Vec<Vec<LagStage>>,
    /// Some lag lies strictly between 0 and dt.
    first_stage_reads_itself: bool,
    /// `k[0]` already holds f(t_n, y_n) (computed by [`Integrator::derivative`]).
    k1_ready: bool,
    stats: Stats,
}

impl Integrator {
    /// Builds the integrator for `system`, filling the history from `history` on the grid
    /// `t0 − m·dt` back to the longest delay.
    pub fn new<S: DelaySystem + ?Sized, H: InitialHistory + ?Sized>(
        system: &S,
        history: &H,
        config: Config,
    ) -> Result<Self, DdeError> {
        let Config { method, dt_s, t0_s } = config;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(DdeError::BadStep(dt_s));
        }
        if !t0_s.is_finite() {
            return Err(DdeError::BadStart(t0_s));
        }
        let dim = system.dim();
        if dim == 0 {
            return Err(DdeError::Empty);
        }
        let delays = system.delays_s();
        let mut max_delay_s = 0.0_f64;
        for (index, &value) in delays.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(DdeError::BadDelay { index, value });
            }
            max_delay_s = max_delay_s.max(value);
        }
        let rows = history_rows(max_delay_s, dt_s);
        let bytes = rows * dim as u128 * 16;
        if bytes > MAX_HISTORY_BYTES || rows > usize::MAX as u128 {
            return Err(DdeError::HistoryTooLarge {
                bytes,
                components: dim,
                rows,
                max_delay_s,
                dt_s,
            });
        }
        let rows = rows as usize;

        let tables: Vec<Vec<LagStage>> = method
            .stage_fractions()
            .iter()
            .map(|&c| {
                delays
                    .iter()
                    .map(|&tau| LagStage::new(tau, c, dt_s))
                    .collect()
            })
            .collect();
        debug_assert!(tables
            .iter()
            .flatten()
            .all(|l| (l.rows_back() as usize) < rows));
        let first_stage_reads_itself = tables[0].iter().any(LagStage::reads_own_derivative);

        let mut ring = Ring::new(dim, rows);
        let mut y = vec![0.0; dim];
        let mut dy = vec![0.0; dim];
        for back in 0..rows as i64 {
            let t_s = t0_s - back as f64 * dt_s;
            history.state(t_s, &mut y, &mut dy);
            if let Some(component) = y.iter().chain(&dy).position(|v| !v.is_finite()) {
                return Err(DdeError::NonFiniteHistory {
                    t_s,
                    component: component % dim,
                });
            }
            ring.y_row_mut(-back).copy_from_slice(&y);
            ring.d_row_mut(-back).copy_from_slice(&dy);
        }
        history.state(t0_s, &mut y, &mut dy);
        ring.d_left0.copy_from_slice(&dy);

        Ok(Integrator {
            method,
            dt_s,
            t0_s,
            n: 0,
            stage_y: vec![0.0; dim],
            k: [
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
                vec![0.0; dim],
            ],
            y,
            ring,
            tables,
            first_stage_reads_itself,
            k1_ready: false,
            stats: Stats::default(),
        })
    }

    /// Current time `t0 + n·dt`.
    pub fn t_s(&self) -> f64 {
        self.t0_s + self.n as f64 * self.dt_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.n as u64
    }

    /// The step, seconds.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The current state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Work counters.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Grid points the history ring holds.
    pub fn history_rows(&self) -> usize {
        self.ring.mask + 1
    }

    /// Changes the current state in place (a projection onto a constraint, say speeds ≥ 0);
    /// the stored grid point follows, so the history stays the solution that was continued.
    pub fn project(&mut self, f: impl FnOnce(&mut [f64])) {
        f(&mut self.y);
        let n = self.n;
        self.ring.y_row_mut(n).copy_from_slice(&self.y);
        self.k1_ready = false;
    }

    /// `f(t_n, y_n)` at the current point: what a recorder wants as the acceleration. The
    /// next step starts from it, so asking costs nothing extra.
    pub fn derivative<S: DelaySystem + ?Sized>(&mut self, system: &mut S) -> &[f64] {
        self.first_stage(system);
        &self.k[0]
    }

    /// Takes one step.
    pub fn step<S: DelaySystem + ?Sized>(&mut self, system: &mut S) -> StepOutcome<S::Event> {
        self.first_stage(system);
        self.k1_ready = false;
        let h = self.dt_s;
        let t = self.t_s();
        let last = match self.method {
            Method::Euler => {
                axpy(&mut self.y, h, &self.k[0]);
                0
            }
            Method::Heun => {
                self.stage(system, 1, t + h, 1.0, 0, 1);
                let [k1, k2, ..] = &self.k;
                for ((y, a), b) in self.y.iter_mut().zip(k1).zip(k2) {
                    *y += 0.5 * h * (a + b);
                }
                1
            }
            Method::Rk4 => {
                self.stage(system, 1, t + 0.5 * h, 0.5, 0, 1);
                self.stage(system, 1, t + 0.5 * h, 0.5, 1, 2);
                self.stage(system, 2, t + h, 1.0, 2, 3);
                let [k1, k2, k3, k4] = &self.k;
                let w = h / 6.0;
                for i in 0..self.y.len() {
                    self.y[i] += w * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
                3
            }
        };
        self.n += 1;
        self.stats.steps += 1;
        // Until the next first stage computes f(t_{n+1}), the last stage's derivative stands in
        // for it (it is only read with weight zero, or by a lag shorter than dt, which then
        // re-evaluates).
        let n = self.n;
        self.ring.y_row_mut(n).copy_from_slice(&self.y);
        let d = self.ring.d_row_mut(n);
        d.copy_from_slice(&self.k[last]);

        let t_s = self.t_s();
        if let Some(component) = self.y.iter().position(|v| !v.is_finite()) {
            return StepOutcome::NonFinite { t_s, component };
        }
        match system.event(t_s, &self.y) {
            Some(event) => StepOutcome::Event { t_s, event },
            None => StepOutcome::Advanced { t_s },
        }
    }

    /// k1 = f(t_n, y_n), stored as the derivative of grid point n.
    fn first_stage<S: DelaySystem + ?Sized>(&mut self, system: &mut S) {
        if self.k1_ready {
            return;
        }
        let t = self.t_s();
        let passes = if self.first_stage_reads_itself && self.n > 0 {
            2
        } else {
            1
        };
        for _ in 0..passes {
            let past = Past {
                ring: &self.ring,
                n: self.n,
                table: &self.tables[0],
                current: &self.y,
            };
            system.rhs(t, &self.y, &past, &mut self.k[0]);
            self.stats.rhs_evals += 1;
            let n = self.n;
            self.ring.d_row_mut(n).copy_from_slice(&self.k[0]);
        }
        self.k1_ready = true;
    }

    /// `k[out] = f(t, y_n + a·h·k[from])` using lag table `table`.
    fn stage<S: DelaySystem + ?Sized>(
        &mut self,
        system: &mut S,
        table: usize,
        t: f64,
        a: f64,
        from: usize,
        out: usize,
    ) {
        let ah = a * self.dt_s;
        for ((s, y), k) in self.stage_y.iter_mut().zip(&self.y).zip(&self.k[from]) {
            *s = y + ah * k;
        }
        let past = Past {
            ring: &self.ring,
            n: self.n,
            table: &self.tables[table],
            current: &self.stage_y,
        };
        system.rhs(t, &self.stage_y, &past, &mut self.k[out]);
        self.stats.rhs_evals += 1;
    }
}

fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}
