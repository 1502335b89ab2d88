//! The fixed-step stepping loop.

use crate::error::DdeError;
use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use crate::history::{LagStage, Past, Ring, StageKey, StageTable};
use crate::method::Method;
use crate::system::{DelaySystem, InitialHistory};

/// Largest history the integrator will allocate (bytes); callers that know the machine's
/// memory should check [`history_bytes`] against it first.
const MAX_HISTORY_BYTES: u128 = 1 << 40;

/// Gives each integrator its own [`StageKey`]s, so a system driven by two integrators in turn
/// never mistakes one's stage for the other's.
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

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
    if back.is_finite() && back < 1e30 {
        back as u128 + 2
    } else {
        u128::MAX / 64
    }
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
    pub(crate) method: Method,
    pub(crate) dt_s: f64,
    t0_s: f64,
    pub(crate) n: i64,
    pub(crate) y: Vec<f64>,
    stage_y: Vec<f64>,
    k: [Vec<f64>; 4],
    pub(crate) ring: Ring,
    /// `tables[i].lags[k]`: where lag k falls at the i-th distinct stage time.
    tables: Vec<StageTable>,
    /// The distinct stage times as fractions of the step.
    fractions: &'static [f64],
    id: u64,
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

        let fractions = method.stage_fractions();
        let first: Vec<LagStage> = delays
            .iter()
            .map(|&tau| LagStage::new(tau, 0.0, dt_s))
            .collect();
        let tables: Vec<StageTable> = fractions
            .iter()
            .map(|&c| {
                let lags: Vec<LagStage> = if c == 0.0 {
                    first.clone()
                } else {
                    delays
                        .iter()
                        .zip(&first)
                        .map(|(&tau, l0)| match l0.one_step_later() {
                            Some(l) if c == 1.0 => l,
                            _ => LagStage::new(tau, c, dt_s),
                        })
                        .collect()
                };
                // Settled (see `Past::settled`): the data read are final when the stage runs
                // and the interval and θ depend on the stage time alone. A middle stage
                // (c = 1/2) runs after the step's first stage has stored the derivative at t_n,
                // and its time belongs to this step only. A step's first and last stages share
                // their time with the neighbouring step: there only a lag that stays behind the
                // current grid point qualifies, and `one_step_later` made both entries equal.
                StageTable::new(lags, |k, l| match *l {
                    LagStage::Current { .. } => false,
                    LagStage::Interval { .. } if c == 0.0 => first[k].one_step_later().is_some(),
                    LagStage::Interval { .. } if c == 1.0 => first[k].one_step_later() == Some(*l),
                    LagStage::Interval { .. } => true,
                })
            })
            .collect();
        debug_assert!(tables
            .iter()
            .flat_map(|t| &t.lags)
            .all(|l| (l.rows_back() as usize) < rows));
        let first_stage_reads_itself = tables[0].lags.iter().any(LagStage::reads_own_derivative);

        let mut ring = Ring::new(dim, rows);
        // Each grid point t0 − back·dt is written straight into its row (row `−back mod rows`),
        // on several threads for a large system: filling a history of a gigabyte is mostly
        // first touches of memory. The error reported is the latest bad time, as one thread
        // going back from t0 would find it.
        let fill = |row: usize, y: &mut [f64], d: &mut [f64]| {
            let back = (rows - row) % rows;
            let t_s = t0_s - back as f64 * dt_s;
            history.state(t_s, y, d);
            let bad = y.iter().chain(&*d).position(|v| !v.is_finite());
            bad.map(|c| (back, t_s, c % dim))
        };
        let bad = if dim < PARALLEL_COMPONENTS {
            let rows = ring.y.chunks_mut(dim).zip(ring.d.chunks_mut(dim));
            rows.enumerate()
                .filter_map(|(row, (y, d))| fill(row, y, d))
                .min_by_key(|&(back, ..)| back)
        } else {
            let rows = ring.y.par_chunks_mut(dim).zip(ring.d.par_chunks_mut(dim));
            rows.enumerate()
                .filter_map(|(row, (y, d))| fill(row, y, d))
                .min_by_key(|&(back, ..)| back)
        };
        if let Some((_, t_s, component)) = bad {
            return Err(DdeError::NonFiniteHistory { t_s, component });
        }
        let mut y = vec![0.0; dim];
        history.state(t0_s, &mut y, &mut ring.d_left0);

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
            fractions,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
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
        self.ring.rows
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
        let n = self.n + 1;
        // The new state goes to `y` and to its grid row in one pass, which also notes
        // whether it is finite.
        let (finite, last) = match self.method {
            Method::Euler => {
                let row = self.ring.y_row_mut(n);
                let [k1, ..] = &self.k;
                let finite = advance(&mut self.y, row, [k1], |[a]| h * a);
                (finite, 0)
            }
            Method::Heun => {
                self.stage(system, 1, 0, 1);
                let row = self.ring.y_row_mut(n);
                let [k1, k2, ..] = &self.k;
                let finite = advance(&mut self.y, row, [k1, k2], |[a, b]| 0.5 * h * (a + b));
                (finite, 1)
            }
            Method::Rk4 => {
                self.stage(system, 1, 0, 1);
                self.stage(system, 1, 1, 2);
                self.stage(system, 2, 2, 3);
                let row = self.ring.y_row_mut(n);
                let [k1, k2, k3, k4] = &self.k;
                let w = h / 6.0;
                let finite = advance(&mut self.y, row, [k1, k2, k3, k4], |[a, b, c, d]| {
                    w * (a + 2.0 * (b + c) + d)
                });
                (finite, 3)
            }
        };
        self.n = n;
        self.stats.steps += 1;
        // Until the next first stage computes f(t_{n+1}), the last stage's derivative stands in
        // for it (it is only read with weight zero, or by a lag shorter than dt, which then
        // re-evaluates).
        for_chunks(self.ring.d_row_mut(n), [&self.k[last]], |d, [k]| {
            d.copy_from_slice(k)
        });

        let t_s = self.t_s();
        if !finite {
            if let Some(component) = self.y.iter().position(|v| !v.is_finite()) {
                return StepOutcome::NonFinite { t_s, component };
            }
        }
        match system.event(t_s, &self.y) {
            Some(event) => StepOutcome::Event { t_s, event },
            None => StepOutcome::Advanced { t_s },
        }
    }

    /// The time and key of the stage at fraction `c` of the current step. `t0 + (n + c)·dt`
    /// rather than `t_n + c·dt`, so the last stage's time is the next step's `t_s()` exactly.
    fn stage_time(&self, c: f64) -> (f64, StageKey) {
        let t = self.t0_s + (self.n as f64 + c) * self.dt_s;
        let key = StageKey {
            integrator: self.id,
            half_steps: 2 * self.n + (2.0 * c) as i64,
        };
        (t, key)
    }

    /// k1 = f(t_n, y_n), stored as the derivative of grid point n.
    fn first_stage<S: DelaySystem + ?Sized>(&mut self, system: &mut S) {
        if self.k1_ready {
            return;
        }
        let (t, key) = self.stage_time(0.0);
        let passes = if self.first_stage_reads_itself && self.n > 0 {
            2
        } else {
            1
        };
        for _ in 0..passes {
            let past = Past {
                ring: &self.ring,
                n: self.n,
                row_n: self.ring.row(self.n),
                table: &self.tables[0],
                current: &self.y,
                key,
            };
            system.rhs(t, &self.y, &past, &mut self.k[0]);
            self.stats.rhs_evals += 1;
            let n = self.n;
            for_chunks(self.ring.d_row_mut(n), [&self.k[0]], |d, [k]| {
                d.copy_from_slice(k)
            });
        }
        self.k1_ready = true;
    }

    /// `k[out] = f(t, y_n + c·h·k[from])` at the `table`-th distinct stage time `t_n + c·h`.
    fn stage<S: DelaySystem + ?Sized>(
        &mut self,
        system: &mut S,
        table: usize,
        from: usize,
        out: usize,
    ) {
        let c = self.fractions[table];
        let (t, key) = self.stage_time(c);
        let ah = c * self.dt_s;
        for_chunks(&mut self.stage_y, [&self.y, &self.k[from]], |s, [y, k]| {
            for ((s, y), k) in s.iter_mut().zip(y).zip(k) {
                *s = y + ah * k;
            }
        });
        let past = Past {
            ring: &self.ring,
            n: self.n,
            row_n: self.ring.row(self.n),
            table: &self.tables[table],
            current: &self.stage_y,
            key,
        };
        system.rhs(t, &self.stage_y, &past, &mut self.k[out]);
        self.stats.rhs_evals += 1;
    }
}

/// Systems at least this large have their element-wise passes (stage states, the update,
/// copies into the history) split between threads; each element is computed the same way
/// whatever the split, so the result does not depend on the number of threads.
const PARALLEL_COMPONENTS: usize = stopgo_parallel::PARALLEL_FROM;
/// Components per parallel chunk.
const CHUNK: usize = 1 << 13;

/// `f(out_chunk, [input_chunks])` over matching chunks of `out` and `inputs` (all of one
/// length), in parallel for large systems.
#[inline]
fn for_chunks<const S: usize>(
    out: &mut [f64],
    inputs: [&[f64]; S],
    f: impl Fn(&mut [f64], [&[f64]; S]) + Sync + Send,
) {
    let len = out.len();
    let inputs = inputs.map(|x| &x[..len]);
    if len < PARALLEL_COMPONENTS {
        f(out, inputs);
        return;
    }
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(i, o)| {
        let lo = i * CHUNK;
        f(o, inputs.map(|x| &x[lo..lo + o.len()]));
    });
}

/// `y[i] += increment(k_1[i], …, k_s[i])` for every component, copied to `row`; whether every
/// new value is finite.
#[inline(always)]
fn advance<const S: usize>(
    y: &mut [f64],
    row: &mut [f64],
    k: [&[f64]; S],
    increment: impl Fn([f64; S]) -> f64 + Sync + Send,
) -> bool {
    let len = y.len();
    let (row, k) = (&mut row[..len], k.map(|k| &k[..len]));
    let pass = |y: &mut [f64], row: &mut [f64], k: [&[f64]; S]| {
        let mut finite = true;
        for i in 0..y.len() {
            let v = y[i] + increment(k.map(|k| k[i]));
            y[i] = v;
            row[i] = v;
            finite &= v.is_finite();
        }
        finite
    };
    if len < PARALLEL_COMPONENTS {
        return pass(y, row, k);
    }
    y.par_chunks_mut(CHUNK)
        .zip(row.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(i, (y, row))| {
            let lo = i * CHUNK;
            pass(y, row, k.map(|k| &k[lo..lo + y.len()]))
        })
        .reduce(|| true, |a, b| a && b)
}
