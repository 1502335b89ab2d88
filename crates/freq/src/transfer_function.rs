//! Transfer functions of a linear follower (docs/model.md §4), for human drivers and CAVs alike.
//!
//! From the predecessor's position (or speed: the ratio is the same) to the follower's:
//!
//! ```text
//! T(s) = (ka s² + k3 s + k1) e^{-sτ} / (s² + (K s + k1) e^{-sτ}),   K = k2 + k3 + k1 λ2
//! ```
//!
//! `ka` is the CACC feed-forward on the predecessor's acceleration (eq. 4): the numerator
//! becomes `ka s² + k3 s + k1`; `ka = 0` gives the paper's eq. 16 (HDV) and, with `τ = 0`,
//! eq. 19 (CAV). A CAV has a delay only when its `tau_s > 0` (communication delay). An
//! actuator lag `τ_a` (the acceleration follows the command through `τ_a ȧ = u − a`)
//! multiplies the denominator's `s²` by `1 + τ_a s` (docs/model.md §5b).

use crate::Complex;
use stopgo_model::LinearGains;

/// `T(jω)` as numerator and denominator, both already carrying the delay, so that `T` and
/// `1 − T` share one evaluation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Parts {
    pub num: Complex,
    pub den: Complex,
}

impl Parts {
    /// Evaluate at `omega_rad_s` with the delay factor `e^{-jωτ}` supplied (the gain search
    /// reuses it across gain triples).
    pub fn with_delay(g: &LinearGains, omega_rad_s: f64, delay: Complex) -> Self {
        Self::with_delays(g, omega_rad_s, delay, delay)
    }

    /// The same with the delay factors of the vehicle's own inputs and of its predecessor's
    /// apart (a CAV whose V2V data is older than its own sensors').
    pub fn with_delays(
        g: &LinearGains,
        omega_rad_s: f64,
        own: Complex,
        predecessor: Complex,
    ) -> Self {
        let w = omega_rad_s;
        let num = Complex::new(g.k1 - g.ka * w * w, g.k3 * w) * predecessor;
        // s² (1 + τ_a s) at s = jω: −ω² − j τ_a ω³ (−0 imaginary part without lag: the
        // same bits as −ω²).
        let den = Complex::new(-w * w, -g.actuator_lag_s * w * w * w)
            + Complex::new(g.k1, g.k_total() * w) * own;
        Self { num, den }
    }

    pub fn new(g: &LinearGains, omega_rad_s: f64) -> Self {
        Self::with_delay(g, omega_rad_s, delay_factor(g.tau_s, omega_rad_s))
    }

    /// `ln|T|`, from squared moduli (one log instead of two hypot + two logs).
    pub fn ln_abs_t(&self) -> f64 {
        0.5 * (self.num.norm_sqr() / self.den.norm_sqr()).ln()
    }

    /// `ln|1 − T|`; `1 − T = (den − num) / den`.
    pub fn ln_abs_one_minus_t(&self) -> f64 {
        0.5 * ((self.den - self.num).norm_sqr() / self.den.norm_sqr()).ln()
    }
}

/// `e^{-jωτ}`; exactly 1 when `τ = 0`.
pub(crate) fn delay_factor(tau_s: f64, omega_rad_s: f64) -> Complex {
    if tau_s == 0.0 {
        Complex::new(1.0, 0.0)
    } else {
        Complex::cis(-omega_rad_s * tau_s)
    }
}

/// `T(jω)` as numerator and denominator when the vehicle's own inputs are `g.tau_s` old and
/// its predecessor's `predecessor_delay_s` old:
/// `T(s) = (ka s² + k3 s + k1) e^{−sθp} / (s² + (K s + k1) e^{−sθo})`; `1 − T` is
/// `(den − num) / den`.
pub fn split_delay_parts(
    g: &LinearGains,
    predecessor_delay_s: f64,
    omega_rad_s: f64,
) -> (Complex, Complex) {
    let w = omega_rad_s;
    let p = Parts::with_delays(
        g,
        w,
        Complex::cis(-w * g.tau_s),
        Complex::cis(-w * predecessor_delay_s),
    );
    (p.num, p.den)
}

/// `T(jω)` of any linear follower (see the module docs for the formula).
pub fn transfer(g: &LinearGains, omega_rad_s: f64) -> Complex {
    let p = Parts::new(g, omega_rad_s);
    p.num / p.den
}

/// `T_i(jω)` of a (delayed) human driver, eq. 16 with the sign of eq. 15 corrected.
pub fn t_hdv(g: &LinearGains, omega_rad_s: f64) -> Complex {
    transfer(g, omega_rad_s)
}

/// `T_A(jω)` of a CAV, eq. 19 (no delay unless `tau_s > 0`, feed-forward `ka` if any).
pub fn t_cav(g: &LinearGains, omega_rad_s: f64) -> Complex {
    transfer(g, omega_rad_s)
}

/// `|T(jω)|`.
pub fn abs_t(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let p = Parts::new(g, omega_rad_s);
    p.num.abs() / p.den.abs()
}

/// `1 − T(jω)`: the spacing response `δh_i / δx_{i-1}` (eq. 36).
pub fn one_minus_t(g: &LinearGains, omega_rad_s: f64) -> Complex {
    let p = Parts::new(g, omega_rad_s);
    (p.den - p.num) / p.den
}

/// `|1 − T(jω)|`.
pub fn abs_one_minus_t(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let p = Parts::new(g, omega_rad_s);
    (p.den - p.num).abs() / p.den.abs()
}

/// `|T(jω)|²` in the closed form of eq. 20 (exact for any `τ`), with the numerator
/// generalised to `ka`:
///
/// `((k1 − ka ω²)² + ω² k3²) / (ω⁴ + ω² K² + k1² − 2ω³ K sin ωτ − 2ω² k1 cos ωτ)`.
pub fn mag2_eq20(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let w = omega_rad_s;
    let k = g.k_total();
    let (sin, cos) = (w * g.tau_s).sin_cos();
    let a = g.k1 - g.ka * w * w;
    let num = a * a + w * w * g.k3 * g.k3;
    let den = w.powi(4) + w * w * k * k + g.k1 * g.k1
        - 2.0 * w.powi(3) * k * sin
        - 2.0 * w * w * g.k1 * cos;
    num / den
}

/// `|T_A(jω)|²` in the closed form of eq. 27, the delay-free CAV (ignores `tau_s`;
/// numerator generalised to `ka`): `((k1 − ka ω²)² + ω² k3²) / ((k1 − ω²)² + ω² K²)`.
pub fn mag2_eq27(g: &LinearGains, omega_rad_s: f64) -> f64 {
    let w = omega_rad_s;
    let k = g.k_total();
    let a = g.k1 - g.ka * w * w;
    let b = g.k1 - w * w;
    (a * a + w * w * g.k3 * g.k3) / (b * b + w * w * k * k)
}

/// `Π_{j≤i} T_j(jω)` for every prefix of a chain of followers: the predicted response of
/// each vehicle to the head of the chain (what a time-domain run measures).
pub fn cumulative_transfer(chain: &[LinearGains], omega_rad_s: f64) -> Vec<Complex> {
    let mut acc = Complex::new(1.0, 0.0);
    chain
        .iter()
        .map(|g| {
            acc = acc * transfer(g, omega_rad_s);
            acc
        })
        .collect()
}
