//! Linear gains of a vehicle that may see its own state and its predecessor's with different
//! delays (a CAV with `comm_delay_s > 0`: own sensors current, V2V data old) — the form every
//! model's [`crate::CarFollowing::linearise`] returns.

use crate::error::ModelError;
use crate::linear_gains::LinearGains;

/// [`LinearGains`] whose `tau_s` is the age θo of the vehicle's own inputs, plus the age θp of
/// its predecessor's data:
///
/// ```text
/// δa(t) = k1 (δx_{i−1}(t−θp) − δx_i(t−θo) − λ2 δv_i(t−θo)) − k2 δv_i(t−θo)
///       + k3 (δv_{i−1}(t−θp) − δv_i(t−θo)) + ka δa_{i−1}(t−θp)
/// T(s)  = (ka s² + k3 s + k1) e^{−s θp} / (s² + (K s + k1) e^{−s θo}),   K = k2 + k3 + k1 λ2
/// ```
///
/// With θo = θp this is exactly `LinearGains` (see [`SplitDelayGains::single_delay`]). With
/// θo = 0 the delay only rotates the phase: |T(jω)| equals the undelayed |T_A(jω)|, but
/// |1 − T(jω)| does not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplitDelayGains {
    /// Gains; `gains.tau_s` is the age of the vehicle's own inputs, s.
    pub gains: LinearGains,
    /// Age of the predecessor's position, speed and acceleration, s.
    pub predecessor_delay_s: f64,
}

/// One delay on every input (a human driver's τ): `predecessor_delay_s = gains.tau_s`.
impl From<LinearGains> for SplitDelayGains {
    fn from(gains: LinearGains) -> Self {
        Self {
            gains,
            predecessor_delay_s: gains.tau_s,
        }
    }
}

impl SplitDelayGains {
    /// The single-delay [`LinearGains`] when both delays are equal; otherwise
    /// [`ModelError::SplitDelay`].
    pub fn single_delay(self) -> Result<LinearGains, ModelError> {
        if self.predecessor_delay_s == self.gains.tau_s {
            Ok(self.gains)
        } else {
            Err(ModelError::SplitDelay {
                own_s: self.gains.tau_s,
                predecessor_s: self.predecessor_delay_s,
            })
        }
    }
}
