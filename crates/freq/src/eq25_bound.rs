//! The paper's eq. 25 "critical frequency" — in truth an **upper bound** on `ω_c`.
//!
//! From `ω sin ωτ ≤ ω² τ` and `cos ωτ ≤ 1` (valid for `K ≥ 0`, `k1 ≥ 0`),
//! `F(ω) ≥ (1 − ka² − 2Kτ) ω² − (k3² + 2k1 − 2k1 ka − K²)` (eq. 22–23, with `ka`). When the
//! leading coefficient is positive, `F ≥ 0` beyond
//!
//! ```text
//! ω_eq25 = sqrt((k3² + 2k1 − 2k1 ka − K²) / (1 − ka² − 2Kτ))
//! ```
//!
//! so `ω_c ≤ ω_eq25`, with equality when `τ = 0` (e.g. 0.3798 against the exact 0.3615 for
//! the mean delayed driver of docs/model.md §7). The paper presents it as exact; it is not.
//! `1 − 2Kτ ≤ 0` does *not* mean unstable at every ω (docs/model.md §5): the bound merely says
//! nothing then.

use serde::{Deserialize, Serialize};
use stopgo_model::LinearGains;

/// The three outcomes of eq. 25, named as in the reference data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Eq25Status {
    /// The bound exists: `1 − 2Kτ > 0` and the numerator `≥ 0`.
    #[serde(rename = "ok")]
    Ok,
    /// `1 − 2Kτ > 0` and the numerator `< 0`: the lower bound on `F` is positive everywhere,
    /// so the follower is string stable at every frequency (the reference stores 0 for it).
    #[serde(rename = "stable_all_w")]
    StableAllOmega,
    /// `1 − 2Kτ ≤ 0` (or `K < 0`, `k1 < 0`): the bound does not apply.
    #[serde(rename = "inapplicable")]
    Inapplicable,
}

/// Eq. 25 for one follower.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eq25Bound {
    /// Which case applies.
    pub status: Eq25Status,
    /// The bound, rad/s, only when `status` is [`Eq25Status::Ok`].
    pub omega_rad_s: Option<f64>,
}

/// Evaluate eq. 25 (module docs).
pub fn eq25_bound(g: &LinearGains) -> Eq25Bound {
    let k = g.k_total();
    let denom = 1.0 - g.ka * g.ka - 2.0 * k * g.tau_s;
    let numer = g.k3 * g.k3 + 2.0 * g.k1 - 2.0 * g.k1 * g.ka - k * k;
    let applicable = k >= 0.0 && g.k1 >= 0.0 && denom > 0.0 && numer.is_finite();
    let (status, omega_rad_s) = if !applicable {
        (Eq25Status::Inapplicable, None)
    } else if numer < 0.0 {
        (Eq25Status::StableAllOmega, None)
    } else {
        (Eq25Status::Ok, Some((numer / denom).sqrt()))
    };
    Eq25Bound {
        status,
        omega_rad_s,
    }
}
