//! Cubic Hermite interpolation on one grid interval.
//!
//! On `[t_j, t_j + h]` with values `y0, y1` and derivatives `d0, d1`, the cubic
//! `p(t_j + θh) = h00(θ) y0 + h h10(θ) d0 + h01(θ) y1 + h h11(θ) d1` matches all four and has
//! local error O(h⁴) for smooth functions. For a constant delay on a fixed grid, θ is the same
//! at every step, so the weights are computed once ([`HermiteWeights::new`]) and each lookup is
//! four multiply-adds.

/// Weights of the four Hermite data for one position θ in an interval of width `h`,
/// for the value and for the first derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HermiteWeights {
    /// Multipliers of `(y0, d0, y1, d1)` giving `p(θ)`.
    pub value: [f64; 4],
    /// Multipliers of `(y0, d0, y1, d1)` giving `p'(θ)` (per unit time).
    pub derivative: [f64; 4],
}

impl HermiteWeights {
    /// Weights at `θ` (0 = left end, 1 = right end; θ outside [0, 1] extrapolates the cubic)
    /// for an interval of width `h`.
    pub fn new(theta: f64, h: f64) -> Self {
        let t = theta;
        let t2 = t * t;
        let t3 = t2 * t;
        let value = [
            2.0 * t3 - 3.0 * t2 + 1.0,
            h * (t3 - 2.0 * t2 + t),
            -2.0 * t3 + 3.0 * t2,
            h * (t3 - t2),
        ];
        let derivative = [
            (6.0 * t2 - 6.0 * t) / h,
            3.0 * t2 - 4.0 * t + 1.0,
            (-6.0 * t2 + 6.0 * t) / h,
            3.0 * t2 - 2.0 * t,
        ];
        HermiteWeights { value, derivative }
    }

    /// `p(θ)` for the data `(y0, d0, y1, d1)`.
    #[inline(always)]
    pub fn eval(&self, y0: f64, d0: f64, y1: f64, d1: f64) -> f64 {
        let w = &self.value;
        w[0] * y0 + w[1] * d0 + w[2] * y1 + w[3] * d1
    }

    /// `p'(θ)` for the data `(y0, d0, y1, d1)`.
    #[inline(always)]
    pub fn eval_derivative(&self, y0: f64, d0: f64, y1: f64, d1: f64) -> f64 {
        let w = &self.derivative;
        w[0] * y0 + w[1] * d0 + w[2] * y1 + w[3] * d1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cubic(c: [f64; 4], t: f64) -> (f64, f64) {
        let v = c[0] + t * (c[1] + t * (c[2] + t * c[3]));
        let d = c[1] + t * (2.0 * c[2] + t * 3.0 * c[3]);
        (v, d)
    }

    proptest! {
        // A cubic is its own Hermite interpolant: value and derivative are reproduced exactly
        // (to rounding) anywhere in the interval, and when extrapolating a little beyond it.
        #[test]
        fn reproduces_cubics(
            c0 in -10.0..10.0f64, c1 in -10.0..10.0f64, c2 in -10.0..10.0f64, c3 in -10.0..10.0f64,
            tj in -5.0..5.0f64, h in 0.01..2.0f64, theta in -0.5..2.0f64,
        ) {
            let c = [c0, c1, c2, c3];
            let (y0, d0) = cubic(c, tj);
            let (y1, d1) = cubic(c, tj + h);
            let (want, want_d) = cubic(c, tj + theta * h);
            let w = HermiteWeights::new(theta, h);
            let scale = 1.0 + c.iter().map(|x| x.abs()).sum::<f64>() * 1e3;
            prop_assert!((w.eval(y0, d0, y1, d1) - want).abs() <= 1e-12 * scale);
            prop_assert!((w.eval_derivative(y0, d0, y1, d1) - want_d).abs() <= 1e-10 * scale / h);
        }
    }

    #[test]
    fn ends_are_the_data() {
        let w0 = HermiteWeights::new(0.0, 0.1);
        let w1 = HermiteWeights::new(1.0, 0.1);
        assert_eq!(w0.eval(3.0, 7.0, 5.0, 11.0), 3.0);
        assert_eq!(w1.eval(3.0, 7.0, 5.0, 11.0), 5.0);
        assert!((w0.eval_derivative(3.0, 7.0, 5.0, 11.0) - 7.0).abs() < 1e-12);
        assert!((w1.eval_derivative(3.0, 7.0, 5.0, 11.0) - 11.0).abs() < 1e-12);
    }
}
