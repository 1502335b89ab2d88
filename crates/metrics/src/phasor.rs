//! `(cos ωt, sin ωt)` on a uniform time grid without a `sin_cos` call per sample.

/// Exact `sin_cos` this often; rotations in between. Rotating by a rounded unit phasor drifts
/// by about one rounding per step: measured in the tests below, 1.7e-10 after 10⁷ steps
/// without anchoring, growing with the run. Anchored every 1024 steps the error stays at
/// 1.9e-11 over the same 10⁷ steps, which is the rounding of the argument ω·t itself at
/// t = 5·10⁵ s (a direct `sin_cos` per sample would carry it too). Cost: one `sin_cos` per
/// 1024 samples, shared by all vehicles.
pub(crate) const REANCHOR_EVERY: u32 = 1024;

/// A rotating phasor: each [`next`](Self::next) multiplies by `e^{iωΔt}`, and every
/// [`REANCHOR_EVERY`] calls it restarts from an exact `sin_cos(ω t)` at the time it is given.
/// The caller promises the times it passes are `Δt` apart.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Phasor {
    omega_rad_s: f64,
    step_cos: f64,
    step_sin: f64,
    cos: f64,
    sin: f64,
    until_anchor: u32,
    reanchor_every: u32,
}

impl Phasor {
    pub(crate) fn new(omega_rad_s: f64, sample_interval_s: f64) -> Self {
        Self::with_reanchor(omega_rad_s, sample_interval_s, REANCHOR_EVERY)
    }

    pub(crate) fn with_reanchor(omega_rad_s: f64, sample_interval_s: f64, every: u32) -> Self {
        let (step_sin, step_cos) = (omega_rad_s * sample_interval_s).sin_cos();
        Self {
            omega_rad_s,
            step_cos,
            step_sin,
            cos: 1.0,
            sin: 0.0,
            until_anchor: 0,
            reanchor_every: every.max(1),
        }
    }

    /// `(cos ω t_s, sin ω t_s)` for the next sample.
    #[inline(always)]
    pub(crate) fn next(&mut self, t_s: f64) -> (f64, f64) {
        if self.until_anchor == 0 {
            let (sin, cos) = (self.omega_rad_s * t_s).sin_cos();
            self.cos = cos;
            self.sin = sin;
            self.until_anchor = self.reanchor_every;
        } else {
            let cos = self.cos * self.step_cos - self.sin * self.step_sin;
            self.sin = self.sin * self.step_cos + self.cos * self.step_sin;
            self.cos = cos;
        }
        self.until_anchor -= 1;
        (self.cos, self.sin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Largest |phasor − e^{iωt}| over `steps` samples of t = k Δt, with ωΔt = 2π/N so that
    /// the truth is e^{2πi (k mod N)/N}: an argument below 2π, exact to a rounding (sin_cos of
    /// ω·t itself would not be: at ω t ~ 10⁵ rad the argument alone rounds by 1e-11).
    fn max_error(n_per_period: u64, dt: f64, steps: u64, every: u32) -> f64 {
        let omega = TAU / (n_per_period as f64 * dt);
        let mut p = Phasor::with_reanchor(omega, dt, every);
        let mut worst = 0.0f64;
        for k in 0..steps {
            let t = k as f64 * dt;
            let (c, s) = p.next(t);
            // Every 997th sample (prime, so not in step with the anchors) is enough to see
            // the drift, and keeps the test fast.
            if k % 997 == 0 || k == steps - 1 {
                let (se, ce) = (TAU * (k % n_per_period) as f64 / n_per_period as f64).sin_cos();
                worst = worst.max((c - ce).hypot(s - se));
            }
        }
        worst
    }

    /// 10⁷ samples, ω ≈ 0.2 rad/s on a 0.05 s grid (628 samples per period).
    #[test]
    fn drift_over_ten_million_samples() {
        let anchored = max_error(628, 0.05, 10_000_000, REANCHOR_EVERY);
        let free = max_error(628, 0.05, 10_000_000, u32::MAX);
        eprintln!("phasor error after 1e7 samples: anchored {anchored:e}, free {free:e}");
        assert!(anchored < 1e-10, "anchored {anchored:e}");
        assert!(free < 1e-9, "free {free:e}");
    }
}
