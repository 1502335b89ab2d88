//! The stored past: a ring of grid points, and the view of it a right-hand side reads.
//!
//! Every grid point `t_n = t0 + n·dt` stores each component's value and derivative (one row
//! of `dim` values each), so the cubic Hermite interpolant between two grid points is known
//! without re-evaluating anything. The ring keeps exactly as many rows as the longest delay
//! needs: memory is O(components × τmax/dt). A stage finds the current point's row once (one
//! division); every lag's rows are then that row minus the lag's offset, wrapped with a
//! comparison, not a division. Rows hold all components side by side because a car-following
//! lookup reads a vehicle and its leader at the same delay: both sit in one row.

use crate::hermite::HermiteWeights;
use crate::lag_rows::LagRows;

/// The ring buffer of grid points.
#[derive(Debug, Clone)]
pub(crate) struct Ring {
    pub(crate) dim: usize,
    /// Grid points held: the current one and as many back as the longest delay reads.
    pub(crate) rows: usize,
    pub(crate) y: Vec<f64>,
    pub(crate) d: Vec<f64>,
    /// The history's derivative at t0 from the left. At t0 the solution usually has a kink
    /// (the right-hand side need not match the history's slope), so the interval just before
    /// t0 must use this one and the interval just after it the right-hand side's.
    pub(crate) d_left0: Vec<f64>,
}

/// `r` wrapped into the ring from at most one ring below: `r + rows` for `r` in
/// `−rows..0`, `r` for `r` in `0..rows`. With masks, not a branch: whether a lag's rows wrap
/// depends on its delay, which varies from lag to lag, so a branch would be mispredicted.
#[inline(always)]
pub(crate) fn wrap_below(r: i64, rows: i64) -> i64 {
    r + (rows & (r >> 63))
}

/// `r` wrapped into the ring from at most one ring above: `r − rows` for `r` in
/// `rows..2·rows`, `r` for `r` in `0..rows`.
#[inline(always)]
pub(crate) fn wrap_above(r: i64, rows: i64) -> i64 {
    r - (rows & -((r >= rows) as i64))
}

impl Ring {
    pub(crate) fn new(dim: usize, rows: usize) -> Self {
        debug_assert!(rows >= 2 && i64::try_from(rows).is_ok());
        Ring {
            dim,
            rows,
            y: vec![0.0; rows * dim],
            d: vec![0.0; rows * dim],
            d_left0: vec![0.0; dim],
        }
    }

    /// The row of grid point `n` (n may be negative: history before t0).
    #[inline]
    pub(crate) fn row(&self, n: i64) -> usize {
        n.rem_euclid(self.rows as i64) as usize
    }

    /// The row of grid point `n + j`, given `row_n`, the row of `n`, for |j| < rows: the
    /// lookups of a stage, without a division each.
    #[inline(always)]
    pub(crate) fn row_at(&self, row_n: usize, j: i64) -> usize {
        let rows = self.rows as i64;
        debug_assert!(row_n < self.rows && j.abs() < rows);
        wrap_above(wrap_below(row_n as i64 + j, rows), rows) as usize
    }

    /// First index of grid point `n`'s row.
    pub(crate) fn offset(&self, n: i64) -> usize {
        self.row(n) * self.dim
    }

    pub(crate) fn y_row_mut(&mut self, n: i64) -> &mut [f64] {
        let o = self.offset(n);
        &mut self.y[o..o + self.dim]
    }

    pub(crate) fn d_row_mut(&mut self, n: i64) -> &mut [f64] {
        let o = self.offset(n);
        &mut self.d[o..o + self.dim]
    }
}

/// Where one lag falls at one stage: the interval `[t_{n+j}, t_{n+j+1}]` and the weights at θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LagStage {
    /// Zero delay: read the current stage state.
    Current { extrapolate: HermiteWeights },
    /// A past interval (j ≤ −1); θ > 1 extrapolates the last interval (lag shorter than the
    /// stage offset: the delayed time lies inside the current step).
    Interval {
        j: i64,
        w: HermiteWeights,
        interpolates: bool,
    },
}

impl LagStage {
    /// Where delay `tau_s` falls at the stage `c·dt` into the step.
    ///
    /// At the end of a step (c = 1) a lag longer than the step reads the interval that the next
    /// step's first stage reads, with the same θ: [`LagStage::one_step_later`] gives it from the
    /// c = 0 entry, bit for bit, so that both stages compute the same delayed value.
    pub(crate) fn new(tau_s: f64, c: f64, dt_s: f64) -> Self {
        let mut s = c - tau_s / dt_s;
        // Delays that are multiples of dt up to rounding must land exactly on grid points,
        // or a breaking point would fall a hair inside an interval.
        let r = s.round();
        if (s - r).abs() <= 1e-9 * r.abs().max(1.0) {
            s = r;
        }
        let j = (s.floor() as i64).min(-1);
        let theta = s - j as f64;
        let w = HermiteWeights::new(theta, dt_s);
        if tau_s == 0.0 {
            LagStage::Current { extrapolate: w }
        } else {
            LagStage::Interval {
                j,
                w,
                interpolates: theta <= 1.0,
            }
        }
    }

    /// The c = 0 entry moved one step later (the c = 1 entry of a step), when the delayed
    /// time stays behind the current grid point (j ≤ −2 at c = 0); `None` otherwise.
    pub(crate) fn one_step_later(&self) -> Option<Self> {
        match *self {
            LagStage::Interval {
                j,
                w,
                interpolates: true,
            } if j <= -2 => Some(LagStage::Interval {
                j: j + 1,
                w,
                interpolates: true,
            }),
            _ => None,
        }
    }

    /// Rows back (≥ 1) from the current grid point to the interval's left end.
    pub(crate) fn rows_back(&self) -> i64 {
        match *self {
            LagStage::Current { .. } => 1,
            LagStage::Interval { j, .. } => -j,
        }
    }

    /// Whether the first stage reads the current grid point's derivative, which that stage
    /// itself computes (a lag strictly between 0 and dt).
    pub(crate) fn reads_own_derivative(&self) -> bool {
        matches!(*self, LagStage::Interval { j: -1, w, .. } if w.value[3] != 0.0)
    }
}

/// Every lag's [`LagStage`] at one of a method's distinct stage times, and which of them are
/// *settled* (see [`Past::settled`]), as a prefix count so that a range is checked in O(1).
///
/// The same lags are also kept flat (interval and value weights in two arrays) for
/// [`Past::rows`]: a loop over many lags then reads 40 bytes per lag instead of matching an
/// enum and building a view (the enum path spilled registers: two thirds of the platoon's
/// right-hand side).
#[derive(Debug, Clone)]
pub(crate) struct StageTable {
    pub(crate) lags: Vec<LagStage>,
    /// `settled_before[k]`: settled lags among `0..k` (length lags + 1).
    pub(crate) settled_before: Vec<u32>,
    /// `interval_before[k]`: lags among `0..k` that read a past interval (not a zero delay).
    interval_before: Vec<u32>,
    /// Per lag: the interval's left end `j` (rows from the current grid point) and the value
    /// weights; zeros for a zero delay.
    pub(crate) j: Vec<i64>,
    pub(crate) w: Vec<[f64; 4]>,
    /// The earliest interval any lag reads (0 if none): once `n + j_min ≥ 0`, no interval
    /// ends at t0, where the history's left derivative applies.
    j_min: i64,
}

impl StageTable {
    pub(crate) fn new(lags: Vec<LagStage>, settled: impl Fn(usize, &LagStage) -> bool) -> Self {
        let prefix = |count: &dyn Fn(usize, &LagStage) -> bool| {
            let mut before = Vec::with_capacity(lags.len() + 1);
            let mut total = 0u32;
            before.push(0);
            for (k, l) in lags.iter().enumerate() {
                total += u32::from(count(k, l));
                before.push(total);
            }
            before
        };
        let settled_before = prefix(&settled);
        let interval_before = prefix(&|_, l| matches!(l, LagStage::Interval { .. }));
        let (j, w): (Vec<i64>, Vec<[f64; 4]>) = lags
            .iter()
            .map(|l| match *l {
                LagStage::Interval { j, w, .. } => (j, w.value),
                LagStage::Current { .. } => (0, [0.0; 4]),
            })
            .unzip();
        let j_min = j.iter().copied().min().unwrap_or(0);
        StageTable {
            lags,
            settled_before,
            interval_before,
            j,
            w,
            j_min,
        }
    }
}

/// The exact time of a stage, as a key: which integrator, and `2n + 2c` in half steps (c the
/// stage's fraction of the step). RK4's second and third stages share one; the last stage of a
/// step shares it with the first stage of the next (and with [`Integrator::derivative`] there).
///
/// [`Integrator::derivative`]: crate::Integrator::derivative
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StageKey {
    pub(crate) integrator: u64,
    pub(crate) half_steps: i64,
}

/// The past as the right-hand side sees it during one stage.
///
/// `past.lag(k)` gives a [`LagView`] for lag *k*; `view.value(c)` is component *c* at
/// `t − τ_k`. Build it once per vehicle and read several components from it.
///
/// Reusing work: two evaluations with the same [`Past::stage_key`] in which lag *k* is
/// [`Past::settled`] read the same stored data with the same weights, so `lag(k)` gives
/// bit-identical values and derivatives in both. A system whose output for some components
/// depends on settled lags only may keep it from the previous evaluation with the same key.
#[derive(Clone, Copy)]
pub struct Past<'a> {
    pub(crate) ring: &'a Ring,
    pub(crate) n: i64,
    /// `ring.row(n)`, found once per stage.
    pub(crate) row_n: usize,
    pub(crate) table: &'a StageTable,
    pub(crate) current: &'a [f64],
    pub(crate) key: StageKey,
}

impl<'a> Past<'a> {
    /// Number of declared lags.
    pub fn lags(&self) -> usize {
        self.table.lags.len()
    }

    /// The exact time of this evaluation (see [`StageKey`]).
    #[inline]
    pub fn stage_key(&self) -> StageKey {
        self.key
    }

    /// Whether lag `k` reads, at this stage, only grid points that no later stage changes,
    /// at an interval and weights fixed by the stage time: then every evaluation with the
    /// same [`Past::stage_key`] sees the same value for it. True for every nonzero delay at
    /// RK4's middle stages, and for delays longer than one step at a step's first and last
    /// stages; never for a zero delay (it reads the current stage state).
    ///
    /// # Panics
    /// If `k` is not a declared lag.
    #[inline]
    pub fn settled(&self, k: usize) -> bool {
        self.table.settled_before[k + 1] > self.table.settled_before[k]
    }

    /// Whether every lag in `lags` is [`Past::settled`]; O(1).
    ///
    /// # Panics
    /// If the range goes past the declared lags.
    #[inline]
    pub fn all_settled(&self, lags: std::ops::Range<usize>) -> bool {
        let c = &self.table.settled_before;
        lags.is_empty() || (c[lags.end] - c[lags.start]) as usize == lags.len()
    }

    /// The lags `lags` as one flat table, for a loop that reads many of them: `Some` when every
    /// one reads a past interval (no zero delay) and none ends at t0 (true after the first
    /// `τmax/dt` steps). [`LagRows`] then gives what [`LagView::values`] gives, bit for
    /// bit.
    ///
    /// # Panics
    /// If the range goes past the declared lags.
    #[inline]
    pub fn rows(&self, lags: std::ops::Range<usize>) -> Option<LagRows<'a>> {
        let t = self.table;
        let intervals = (t.interval_before[lags.end] - t.interval_before[lags.start]) as usize;
        if intervals != lags.len() || self.n + t.j_min < 0 {
            return None;
        }
        Some(LagRows::new(
            self.ring,
            self.row_n,
            &t.j[lags.clone()],
            &t.w[lags],
        ))
    }

    /// The view of the past at lag `k` (the index into the system's `delays_s()`).
    ///
    /// # Panics
    /// If `k` is not a declared lag (a programming error of the system, not user input).
    #[inline(always)]
    pub fn lag(&self, k: usize) -> LagView<'a> {
        let ring = self.ring;
        let (y, d) = (&ring.y[..], &ring.d[..]);
        // By reference: a copy of the weights through the stack, re-read at other offsets,
        // stalls on store forwarding, in the hottest read of a run.
        match &self.table.lags[k] {
            LagStage::Current { extrapolate } => LagView {
                y,
                d,
                o0: ring.row_at(self.row_n, -1) * ring.dim,
                o1: self.row_n * ring.dim,
                // The current row's derivatives (not row 0's, a past point's: a zero-delay lag
                // reads the derivative at the current grid point).
                d1: &d[self.row_n * ring.dim..],
                w: extrapolate,
                dim: ring.dim,
                current: Some(self.current),
            },
            LagStage::Interval { j, w, interpolates } => {
                let left = self.n + j;
                let o1 = ring.row_at(self.row_n, j + 1) * ring.dim;
                // The interval just before t0 ends with the history's own slope (the kink).
                let (d1, o1_d) = if left + 1 == 0 && *interpolates {
                    (&ring.d_left0[..], 0)
                } else {
                    (d, o1)
                };
                LagView {
                    y,
                    d,
                    o0: ring.row_at(self.row_n, *j) * ring.dim,
                    o1,
                    d1: &d1[o1_d..],
                    w,
                    dim: ring.dim,
                    current: None,
                }
            }
        }
    }
}

/// The state at one delayed time `t − τ_k`, any component.
///
/// It holds the two grid rows around the delayed time as offsets into the ring, so a read
/// checks its component once against the dimension instead of each of four rows.
#[derive(Clone, Copy)]
pub struct LagView<'a> {
    /// The ring's values and derivatives, all rows.
    y: &'a [f64],
    d: &'a [f64],
    /// First index of the left and right rows (multiples of `dim`, each row inside the ring).
    o0: usize,
    o1: usize,
    /// The right end's derivatives, starting at the row (the ring from `o1`, or the
    /// history's left derivative at t0).
    d1: &'a [f64],
    w: &'a HermiteWeights,
    dim: usize,
    current: Option<&'a [f64]>,
}

impl LagView<'_> {
    /// The four Hermite data of components `c..c + N`.
    ///
    /// # Panics
    /// If `c + N` exceeds the dimension (a programming error of the system).
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index walks the four rows in step
    fn data<const N: usize>(&self, c: usize) -> [[f64; N]; 4] {
        let dim = self.dim;
        if !(c < dim && N <= dim - c) {
            out_of_range(c, N, dim);
        }
        debug_assert!(self.o0 + self.dim <= self.y.len() && self.o1 + self.dim <= self.y.len());
        debug_assert!(self.o0 + self.dim <= self.d.len() && self.dim <= self.d1.len());
        // SAFETY: `o0` and `o1` are row starts from `Ring::offset`, a multiple of `dim` below
        // `rows · dim`, so `o + c + k < o + dim ≤ len` for both arrays; `d1` holds at least
        // `dim` values (a ring row onward, or `d_left0`); and `c + k < dim` was just checked.
        let mut data = [[0.0; N]; 4];
        for k in 0..N {
            unsafe {
                data[0][k] = *self.y.get_unchecked(self.o0 + c + k);
                data[1][k] = *self.d.get_unchecked(self.o0 + c + k);
                data[2][k] = *self.y.get_unchecked(self.o1 + c + k);
                data[3][k] = *self.d1.get_unchecked(c + k);
            }
        }
        data
    }

    /// Asks the CPU to start loading the data of components `c..c + 4` (a hint: a loop over
    /// vehicles issues it a few vehicles ahead, so the rows' cache lines arrive in time).
    #[inline(always)]
    pub fn prefetch(&self, c: usize) {
        #[cfg(target_arch = "x86_64")]
        if self.current.is_none() {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let at = |s: &[f64], o: usize| s.as_ptr().wrapping_add(o + c) as *const i8;
            // SAFETY: a prefetch never faults, whatever the address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(at(self.y, self.o0));
                _mm_prefetch::<_MM_HINT_T0>(at(self.d, self.o0));
                _mm_prefetch::<_MM_HINT_T0>(at(self.y, self.o1));
                _mm_prefetch::<_MM_HINT_T0>(at(self.d1, 0));
            }
        }
        let _ = c;
    }

    /// Component `c` at the delayed time (the current stage value for a zero delay).
    ///
    /// # Panics
    /// If `c` is not a component of the system.
    #[inline(always)]
    pub fn value(&self, c: usize) -> f64 {
        self.values::<1>(c)[0]
    }

    /// Components `c..c + N` at the delayed time, each exactly as [`LagView::value`] gives it;
    /// one call for neighbouring components (a vehicle's and its leader's position and speed)
    /// saves the per-call work.
    ///
    /// # Panics
    /// If `c + N` exceeds the system's dimension.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index walks the four rows in step
    pub fn values<const N: usize>(&self, c: usize) -> [f64; N] {
        match self.current {
            Some(y) => match y.get(c..).and_then(|y| y.first_chunk::<N>()) {
                Some(v) => *v,
                None => out_of_range(c, N, y.len()),
            },
            None => {
                let [y0, d0, y1, d1] = self.data::<N>(c);
                let mut v = [0.0; N];
                for k in 0..N {
                    v[k] = self.w.eval(y0[k], d0[k], y1[k], d1[k]);
                }
                v
            }
        }
    }

    /// Derivative of component `c` at the delayed time, from the Hermite cubic (one order
    /// lower than the value). For a zero delay it extrapolates the last completed interval.
    ///
    /// # Panics
    /// If `c` is not a component of the system.
    #[inline(always)]
    pub fn derivative(&self, c: usize) -> f64 {
        let [[y0], [d0], [y1], [d1]] = self.data::<1>(c);
        self.w.eval_derivative(y0, d0, y1, d1)
    }
}

/// The panic of a read past the system's components, kept out of line: formatting it in
/// place would make the view live in memory instead of registers.
#[cold]
#[inline(never)]
pub(crate) fn out_of_range(c: usize, n: usize, dim: usize) -> ! {
    panic!("components {c}..{} beyond the system's {dim}", c + n)
}
