//! A range of lags as a flat table, for right-hand sides that read many lags in one loop.
//!
//! [`Past::lag`](crate::Past::lag) builds a view per lag from an enum (zero delay or past
//! interval, the kink at t0); in a loop over thousands of lags that bookkeeping, not the
//! arithmetic, dominates the cost. [`Past::rows`](crate::Past::rows) checks once that every lag
//! of a range reads a past interval away from t0 and hands out this table: per lag, the
//! interval's left end and the four value weights. [`LagRows::gather4`] reads four
//! neighbouring components per lag for the whole range, with 256-bit vectors where the CPU has
//! AVX; every path computes the same sum in the same order as
//! [`HermiteWeights::eval`](crate::HermiteWeights::eval) (no fused multiply-add), so the
//! results are the bits [`LagView::values`](crate::LagView::values) gives.

use std::ops::Range;

use crate::history::{out_of_range, wrap_above, wrap_below, Ring};

/// Lags `0..len()` of a range, each reading a past interval away from t0 (see
/// [`Past::rows`](crate::Past::rows)). Index `k` is the k-th lag of the range.
#[derive(Clone, Copy)]
pub struct LagRows<'a> {
    y: &'a [f64],
    d: &'a [f64],
    j: &'a [i64],
    w: &'a [[f64; 4]],
    /// The row of the current grid point; every `j` is in `−(rows − 1)..=−1`.
    row_n: usize,
    rows: usize,
    dim: usize,
}

/// How [`LagRows::gather4`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GatherOptions {
    /// Use 256-bit vectors where the CPU has AVX (off: the scalar loop, same bits).
    pub simd: bool,
    /// Ask for the rows of lags a few ahead: worth it when the history no longer fits the
    /// caches, a loss when it does.
    pub prefetch: bool,
}

/// Lags ahead of the current one whose rows [`GatherOptions::prefetch`] asks for.
const AHEAD: usize = 8;

impl<'a> LagRows<'a> {
    pub(crate) fn new(ring: &'a Ring, row_n: usize, j: &'a [i64], w: &'a [[f64; 4]]) -> Self {
        debug_assert_eq!(j.len(), w.len());
        debug_assert!(row_n < ring.rows);
        debug_assert!(j.iter().all(|&j| j < 0 && -j < ring.rows as i64));
        LagRows {
            y: &ring.y,
            d: &ring.d,
            j,
            w,
            row_n,
            rows: ring.rows,
            dim: ring.dim,
        }
    }

    /// Lags in the range.
    pub fn len(&self) -> usize {
        self.j.len()
    }

    /// Whether the range is empty.
    pub fn is_empty(&self) -> bool {
        self.j.is_empty()
    }

    /// The lags `range` of this range (indices relative to it).
    ///
    /// # Panics
    /// If `range` goes past [`LagRows::len`].
    pub fn slice(&self, range: Range<usize>) -> Self {
        LagRows {
            j: &self.j[range.clone()],
            w: &self.w[range],
            ..*self
        }
    }

    /// First indices of the k-th lag's left and right rows.
    #[inline(always)]
    fn row_starts(&self, k: usize) -> (usize, usize) {
        // The interval's left end lies 1 to rows − 1 rows back, so one wrap each (no
        // division); its right end is the next row, at most the current one.
        let rows = self.rows as i64;
        let left = wrap_below(self.row_n as i64 + self.j[k], rows);
        let right = wrap_above(left + 1, rows);
        (left as usize * self.dim, right as usize * self.dim)
    }

    /// Components `c..c + N` at the k-th lag's delayed time: what
    /// [`LagView::values`](crate::LagView::values) gives.
    ///
    /// # Panics
    /// If `k` is outside the range or `c + N` exceeds the system's dimension.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // one index walks the four rows in step
    pub fn values<const N: usize>(&self, k: usize, c: usize) -> [f64; N] {
        let dim = self.dim;
        if !(c < dim && N <= dim - c) {
            out_of_range(c, N, dim);
        }
        let w = &self.w[k];
        let (o0, o1) = self.row_starts(k);
        debug_assert!(o0 + dim <= self.y.len() && o1 + dim <= self.d.len());
        let mut v = [0.0; N];
        for i in 0..N {
            // SAFETY: `o0` and `o1` are row starts (multiples of `dim` below `rows · dim`, the
            // length of both arrays) and `c + i < dim` was just checked.
            let (y0, d0, y1, d1) = unsafe {
                (
                    *self.y.get_unchecked(o0 + c + i),
                    *self.d.get_unchecked(o0 + c + i),
                    *self.y.get_unchecked(o1 + c + i),
                    *self.d.get_unchecked(o1 + c + i),
                )
            };
            // The order of `HermiteWeights::eval`, so that both give the same bits.
            v[i] = w[0] * y0 + w[1] * d0 + w[2] * y1 + w[3] * d1;
        }
        v
    }

    /// Asks the CPU to start loading the k-th lag's data of components `c..c + 4`; nothing if
    /// `k` is outside the range.
    #[inline(always)]
    pub fn prefetch(&self, k: usize, c: usize) {
        #[cfg(target_arch = "x86_64")]
        if k < self.j.len() {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let (o0, o1) = self.row_starts(k);
            let at = |s: &[f64], o: usize| s.as_ptr().wrapping_add(o + c) as *const i8;
            // SAFETY: a prefetch never faults, whatever the address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(at(self.y, o0));
                _mm_prefetch::<_MM_HINT_T0>(at(self.d, o0));
                _mm_prefetch::<_MM_HINT_T0>(at(self.y, o1));
                _mm_prefetch::<_MM_HINT_T0>(at(self.d, o1));
            }
        }
        let _ = (k, c);
    }

    /// For every lag k of the range: components `first + stride·k .. + 4` at the k-th lag's
    /// delayed time, the i-th of them into `out[i][k]` — each exactly as
    /// [`LagRows::values`] gives it. (A car-following platoon reads, for driver k, its
    /// predecessor's position and speed and its own: four neighbouring components.)
    ///
    /// # Panics
    /// If an output is shorter than the range, or the last lag's components go past the
    /// system's dimension.
    pub fn gather4(&self, first: usize, stride: usize, out: [&mut [f64]; 4], opts: GatherOptions) {
        let len = self.len();
        if len == 0 {
            return;
        }
        let last = stride
            .checked_mul(len - 1)
            .and_then(|s| s.checked_add(first))
            .unwrap_or(usize::MAX);
        if !(last < self.dim && 4 <= self.dim - last) {
            out_of_range(last, 4, self.dim);
        }
        let [o0, o1, o2, o3] = out;
        let out = [
            &mut o0[..len],
            &mut o1[..len],
            &mut o2[..len],
            &mut o3[..len],
        ];
        #[cfg(target_arch = "x86_64")]
        if opts.simd && std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX, just checked; the components were checked above.
            unsafe { self.gather4_avx(first, stride, out, opts.prefetch) };
            return;
        }
        self.gather4_scalar(0, first, stride, out, opts.prefetch);
    }

    /// [`LagRows::gather4`] from lag `from` on, one lag at a time.
    fn gather4_scalar(
        &self,
        from: usize,
        first: usize,
        stride: usize,
        out: [&mut [f64]; 4],
        prefetch: bool,
    ) {
        let [o0, o1, o2, o3] = out;
        for k in from..self.len() {
            let c = first + stride * k;
            if prefetch {
                self.prefetch(k + AHEAD, c + stride * AHEAD);
            }
            let [a, b, e, f] = self.values::<4>(k, c);
            (o0[k], o1[k], o2[k], o3[k]) = (a, b, e, f);
        }
    }

    /// [`LagRows::gather4`] with 256-bit vectors: each lag's four components in one register
    /// (four loads, four products, three sums in `HermiteWeights::eval`'s order), four lags
    /// transposed into the four outputs.
    ///
    /// # Safety
    /// The CPU must have AVX, and `first + stride·(len − 1) + 4 ≤ dim`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn gather4_avx(
        &self,
        first: usize,
        stride: usize,
        out: [&mut [f64]; 4],
        prefetch: bool,
    ) {
        use std::arch::x86_64::*;
        let len = self.len();
        let (y, d) = (self.y.as_ptr(), self.d.as_ptr());
        // A macro, not a closure: the compiler does not inline the closure once the row
        // lookup wraps by comparison (the exact-length ring), and this is the hottest loop
        // of a run.
        macro_rules! one {
            ($k:expr) => {{
                let k: usize = $k;
                let c = first + stride * k;
                if prefetch {
                    self.prefetch(k + AHEAD, c + stride * AHEAD);
                }
                let (r0, r1) = self.row_starts(k);
                let w = &self.w[k];
                // SAFETY: row starts are below `rows · dim` in multiples of `dim`, and
                // `c + 4 ≤ dim` (the caller's contract), so all four reads stay inside a row.
                unsafe {
                    let p = _mm256_mul_pd(_mm256_set1_pd(w[0]), _mm256_loadu_pd(y.add(r0 + c)));
                    let q = _mm256_mul_pd(_mm256_set1_pd(w[1]), _mm256_loadu_pd(d.add(r0 + c)));
                    let r = _mm256_mul_pd(_mm256_set1_pd(w[2]), _mm256_loadu_pd(y.add(r1 + c)));
                    let s = _mm256_mul_pd(_mm256_set1_pd(w[3]), _mm256_loadu_pd(d.add(r1 + c)));
                    _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(p, q), r), s)
                }
            }};
        }
        let [o0, o1, o2, o3] = out;
        let whole = len - len % 4;
        for k in (0..whole).step_by(4) {
            let (v0, v1, v2, v3) = (one!(k), one!(k + 1), one!(k + 2), one!(k + 3));
            // Transpose: lane i of lag k + l goes to out[i][k + l].
            let t0 = _mm256_unpacklo_pd(v0, v1); // v0[0] v1[0] v0[2] v1[2]
            let t1 = _mm256_unpackhi_pd(v0, v1); // v0[1] v1[1] v0[3] v1[3]
            let t2 = _mm256_unpacklo_pd(v2, v3);
            let t3 = _mm256_unpackhi_pd(v2, v3);
            // SAFETY: every output holds `len` values (sliced by the caller), k + 3 < len.
            unsafe {
                _mm256_storeu_pd(o0.as_mut_ptr().add(k), _mm256_permute2f128_pd(t0, t2, 0x20));
                _mm256_storeu_pd(o1.as_mut_ptr().add(k), _mm256_permute2f128_pd(t1, t3, 0x20));
                _mm256_storeu_pd(o2.as_mut_ptr().add(k), _mm256_permute2f128_pd(t0, t2, 0x31));
                _mm256_storeu_pd(o3.as_mut_ptr().add(k), _mm256_permute2f128_pd(t1, t3, 0x31));
            }
        }
        self.gather4_scalar(whole, first, stride, [o0, o1, o2, o3], prefetch);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::{LagStage, Past, StageKey, StageTable};
    use rand::{Rng, SeedableRng};

    /// A ring of random data and a stage table of random delays (some zero, some shorter than
    /// the step), at step `n`.
    fn setup(dim: usize, lags: usize, seed: u64) -> (Ring, StageTable) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let mut ring = Ring::new(dim, 32);
        for v in ring.y.iter_mut().chain(ring.d.iter_mut()) {
            *v = rng.random_range(-100.0..100.0);
        }
        let dt = 0.1;
        let stages: Vec<LagStage> = (0..lags)
            .map(|k| {
                let tau = match k % 7 {
                    0 => 0.0,
                    1 => 0.03,
                    _ => rng.random_range(0.1..2.5),
                };
                LagStage::new(tau, 0.5, dt)
            })
            .collect();
        (ring, StageTable::new(stages, |_, _| false))
    }

    fn past<'a>(ring: &'a Ring, table: &'a StageTable, n: i64, current: &'a [f64]) -> Past<'a> {
        Past {
            ring,
            n,
            row_n: ring.row(n),
            table,
            current,
            key: StageKey {
                integrator: 0,
                half_steps: 0,
            },
        }
    }

    #[test]
    fn rows_refuse_zero_delays_and_the_interval_ending_at_t0() {
        let (ring, table) = setup(8, 14, 1);
        let current = vec![0.0; 8];
        let p = past(&ring, &table, 100, &current);
        assert!(p.rows(0..3).is_none(), "lag 0 is a zero delay");
        assert!(p.rows(1..7).is_some());
        assert!(p.rows(8..14).is_some());
        // Early on, some lag reads the interval that ends at t0: the table refuses every range.
        let early = past(&ring, &table, 2, &current);
        assert!(early.rows(1..7).is_none());
    }

    #[test]
    fn gather_and_values_give_the_bits_of_the_lag_view() {
        for seed in 0..20 {
            let lags = 40 + seed as usize;
            let dim = 2 * lags + 4;
            let (ring, table) = setup(dim, lags, seed);
            let current = vec![0.0; dim];
            let p = past(&ring, &table, 1000 + seed as i64, &current);
            // The longest runs of interval lags (every 7th is a zero delay).
            for start in (1..lags).step_by(7) {
                let end = (start + 6).min(lags);
                let rows = p.rows(start..end).expect("interval lags");
                for first in [0, 1, 3] {
                    let stride = 2;
                    let want: Vec<[f64; 4]> = (0..rows.len())
                        .map(|k| p.lag(start + k).values::<4>(first + stride * k))
                        .collect();
                    for (k, w) in want.iter().enumerate() {
                        assert_eq!(rows.values::<4>(k, first + stride * k), *w);
                    }
                    for simd in [false, true] {
                        for prefetch in [false, true] {
                            let mut out = vec![vec![f64::NAN; rows.len()]; 4];
                            let [a, b, c, e] = &mut out[..] else {
                                unreachable!()
                            };
                            let opts = GatherOptions { simd, prefetch };
                            rows.gather4(first, stride, [a, b, c, e], opts);
                            for (k, w) in want.iter().enumerate() {
                                let got = [out[0][k], out[1][k], out[2][k], out[3][k]];
                                assert_eq!(got.map(f64::to_bits), w.map(f64::to_bits));
                            }
                        }
                    }
                }
            }
        }
    }

    /// The ring holds exactly the rows the longest delay needs, any number of them: whatever
    /// the length and wherever the current row sits in it, every lag reads the grid points of
    /// its own delayed time. The stored past is a quadratic, t² + 100·c for component c,
    /// which the cubic Hermite interpolant reproduces exactly, so a wrong row shows as an
    /// error of at least 2·dt² rather than a rounding.
    #[test]
    fn a_ring_of_any_length_reads_the_rows_of_the_delayed_time() {
        let dt = 0.1;
        let dim = 4;
        let exact = |t: f64, c: usize| (t * t + 100.0 * c as f64, 2.0 * t);
        for rows in (2..=9).chain([20, 27]) {
            let mut ring = Ring::new(dim, rows);
            for n in -(rows as i64)..(4 * rows as i64) {
                // Grid point n written as the integrator writes it, the oldest overwritten.
                let t = n as f64 * dt;
                for c in 0..dim {
                    ring.y_row_mut(n)[c] = exact(t, c).0;
                    ring.d_row_mut(n)[c] = exact(t, c).1;
                }
                if n < 2 {
                    continue;
                }
                for c_frac in [0.0, 0.5, 1.0] {
                    let t_stage = (n as f64 + c_frac) * dt;
                    let current: Vec<f64> = (0..dim).map(|c| exact(t_stage, c).0).collect();
                    // Delays from zero to the longest this ring holds, on and off the grid.
                    let taus = (0..4 * rows).map(|i| i as f64 * 0.25 * dt);
                    let stages: Vec<LagStage> = taus
                        .clone()
                        .map(|tau| LagStage::new(tau, c_frac, dt))
                        .collect();
                    let fits: Vec<bool> = stages
                        .iter()
                        .map(|l| (l.rows_back() as usize) < rows && n + 1 - l.rows_back() > 0)
                        .collect();
                    let table = StageTable::new(stages, |_, _| false);
                    let p = past(&ring, &table, n, &current);
                    for (k, tau) in taus.enumerate().filter(|&(k, _)| fits[k]) {
                        let at = t_stage - tau;
                        let view = p.lag(k);
                        for c in 0..dim {
                            let (want, want_d) = exact(at, c);
                            let got = view.value(c);
                            assert!(
                                (got - want).abs() < 1e-9,
                                "rows {rows}, n {n}, c {c_frac}, tau {tau}: {got} != {want}"
                            );
                            let got_d = view.derivative(c);
                            assert!(
                                (got_d - want_d).abs() < 1e-9,
                                "rows {rows}, n {n}, c {c_frac}, tau {tau}: {got_d} != {want_d}"
                            );
                        }
                        if let Some(flat) = p.rows(k..k + 1) {
                            assert_eq!(flat.values::<4>(0, 0), view.values::<4>(0));
                        }
                    }
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "beyond the system")]
    fn gather_past_the_dimension_panics() {
        let (ring, table) = setup(8, 6, 3);
        let current = vec![0.0; 8];
        let p = past(&ring, &table, 100, &current);
        let rows = p.rows(1..6).expect("interval lags");
        let mut out = vec![vec![0.0; 5]; 4];
        let [a, b, c, e] = &mut out[..] else {
            unreachable!()
        };
        // Lag 4's components would be 8..12 of 8.
        let opts = GatherOptions {
            simd: true,
            prefetch: false,
        };
        rows.gather4(0, 2, [a, b, c, e], opts);
    }
}
