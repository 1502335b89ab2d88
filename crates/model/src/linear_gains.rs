//! The linear car-following form every model reduces to about its equilibrium (docs/model.md §4).

/// Gains of the linearised follower (paper eq. 14 / 18):
///
/// `δa_i = k1 (δh − λ2 δv) − k2 δv + k3 δ(dv) + ka δa_{i−1}`, every input seen `tau_s` late,
/// with `δ` the deviation from equilibrium. Transfer function from the predecessor's position
/// `T(s) = (ka s² + k3 s + k1) e^{-sτ} / (s² + K s e^{-sτ} + k1 e^{-sτ})`, `K = k2 + k3 + k1 λ2`
/// (paper eq. 16 when `ka = 0`; `ka` is the CACC acceleration feed-forward of eq. 4). With an
/// actuator lag the denominator's `s²` becomes `s² (1 + τ_a s)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearGains {
    /// Spacing gain, 1/s².
    pub k1: f64,
    /// Own-speed gain, 1/s.
    pub k2: f64,
    /// Relative-speed gain, 1/s.
    pub k3: f64,
    /// Time gap of the spacing policy, s (0 for human drivers, decision B1).
    pub lambda2_s: f64,
    /// Delay on every input, s (perception–reaction or communication).
    pub tau_s: f64,
    /// Feed-forward gain on the predecessor's acceleration (CACC eq. 4), dimensionless;
    /// 0 for every other model.
    pub ka: f64,
    /// First-order lag between the command and the acceleration, `τ_a ȧ = u − a`, s (0: the
    /// acceleration is the command). Not part of the law: the vehicle's actuator
    /// (docs/model.md §5b); it multiplies the `s²` of the denominator by `1 + τ_a s`.
    pub actuator_lag_s: f64,
}

impl LinearGains {
    /// `K = k2 + k3 + k1 λ2`, the coefficient of `s` in the characteristic polynomial.
    pub fn k_total(&self) -> f64 {
        self.k2 + self.k3 + self.k1 * self.lambda2_s
    }
}
