//! The stored past: a ring of grid points, and the view of it a right-hand side reads.
//!
//! Every grid point `t_n = t0 + n·dt` stores each component's value and derivative (one row
//! of `dim` values each), so the cubic Hermite interpolant between two grid points is known
//! without re-evaluating anything. The ring keeps as many rows as the longest delay needs
//! (rounded up to a power of two so the row index is a mask, not a division): memory is
//! O(components × τmax/dt). Rows hold all components side by side because a car-following
//! lookup reads a vehicle and its leader at the same delay: both sit in one row.

use crate::hermite::HermiteWeights;

/// The ring buffer of grid points.
#[derive(Debug, Clone)]
pub(crate) struct Ring {
    pub(crate) dim: usize,
    pub(crate) mask: usize,
    pub(crate) y: Vec<f64>,
    pub(crate) d: Vec<f64>,
    /// The history's derivative at t0 from the left. At t0 the solution usually has a kink
    /// (the right-hand side need not match the history's slope), so the interval just before
    /// t0 must use this one and the interval just after it the right-hand side's.
    pub(crate) d_left0: Vec<f64>,
}

impl Ring {
    pub(crate) fn new(dim: usize, rows: usize) -> Self {
        debug_assert!(rows.is_power_of_two());
        Ring {
            dim,
            mask: rows - 1,
            y: vec![0.0; rows * dim],
            d: vec![0.0; rows * dim],
            d_left0: vec![0.0; dim],
        }
    }

    /// First index of grid point `n`'s row (n may be negative: history before t0).
    #[inline(always)]
    pub(crate) fn offset(&self, n: i64) -> usize {
        // Two's complement wrap keeps this right for negative n: the row count divides 2^64.
        ((n as usize) & self.mask) * self.dim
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
#[derive(Debug, Clone, Copy)]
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

/// The past as the right-hand side sees it during one stage.
///
/// `past.lag(k)` gives a [`LagView`] for lag *k*; `view.value(c)` is component *c* at
/// `t − τ_k`. Build it once per vehicle and read several components from it.
#[derive(Clone, Copy)]
pub struct Past<'a> {
    pub(crate) ring: &'a Ring,
    pub(crate) n: i64,
    pub(crate) table: &'a [LagStage],
    pub(crate) current: &'a [f64],
}

impl<'a> Past<'a> {
    /// Number of declared lags.
    pub fn lags(&self) -> usize {
        self.table.len()
    }

    /// The view of the past at lag `k` (the index into the system's `delays_s()`).
    ///
    /// # Panics
    /// If `k` is not a declared lag (a programming error of the system, not user input).
    #[inline(always)]
    pub fn lag(&self, k: usize) -> LagView<'a> {
        let ring = self.ring;
        let dim = ring.dim;
        match self.table[k] {
            LagStage::Current { extrapolate } => {
                let o0 = ring.offset(self.n - 1);
                let o1 = ring.offset(self.n);
                LagView {
                    y0: &ring.y[o0..o0 + dim],
                    d0: &ring.d[o0..o0 + dim],
                    y1: &ring.y[o1..o1 + dim],
                    d1: &ring.d[o1..o1 + dim],
                    w: extrapolate,
                    current: Some(self.current),
                }
            }
            LagStage::Interval { j, w, interpolates } => {
                let left = self.n + j;
                let o0 = ring.offset(left);
                let o1 = ring.offset(left + 1);
                let d1 = if left + 1 == 0 && interpolates {
                    &ring.d_left0[..]
                } else {
                    &ring.d[o1..o1 + dim]
                };
                LagView {
                    y0: &ring.y[o0..o0 + dim],
                    d0: &ring.d[o0..o0 + dim],
                    y1: &ring.y[o1..o1 + dim],
                    d1,
                    w,
                    current: None,
                }
            }
        }
    }
}

/// The state at one delayed time `t − τ_k`, any component.
#[derive(Clone, Copy)]
pub struct LagView<'a> {
    y0: &'a [f64],
    d0: &'a [f64],
    y1: &'a [f64],
    d1: &'a [f64],
    w: HermiteWeights,
    current: Option<&'a [f64]>,
}

impl LagView<'_> {
    /// Component `c` at the delayed time (the current stage value for a zero delay).
    #[inline(always)]
    pub fn value(&self, c: usize) -> f64 {
        match self.current {
            Some(y) => y[c],
            None => self.w.eval(self.y0[c], self.d0[c], self.y1[c], self.d1[c]),
        }
    }

    /// Derivative of component `c` at the delayed time, from the Hermite cubic (one order
    /// lower than the value). For a zero delay it extrapolates the last completed interval.
    #[inline(always)]
    pub fn derivative(&self, c: usize) -> f64 {
        self.w
            .eval_derivative(self.y0[c], self.d0[c], self.y1[c], self.d1[c])
    }
}
