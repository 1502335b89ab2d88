//! Refusing gains that no transfer function can be built from.

use crate::FreqError;
use stopgo_model::LinearGains;

/// Every field finite, the delay and the actuator lag non-negative. Signs of the gains are free: a linearised
/// IDM or an unusual controller may have any sign, and the formulas hold for all of them.
pub fn check_gains(g: &LinearGains) -> Result<(), FreqError> {
    let fields = [
        ("k1", g.k1),
        ("k2", g.k2),
        ("k3", g.k3),
        ("lambda2_s", g.lambda2_s),
        ("tau_s", g.tau_s),
        ("ka", g.ka),
        ("actuator_lag_s", g.actuator_lag_s),
    ];
    for (field, value) in fields {
        if !value.is_finite() {
            return Err(FreqError::NonFinite { field, value });
        }
    }
    if g.tau_s < 0.0 {
        return Err(FreqError::NegativeDelay(g.tau_s));
    }
    if g.actuator_lag_s < 0.0 {
        return Err(FreqError::NegativeActuatorLag(g.actuator_lag_s));
    }
    Ok(())
}
