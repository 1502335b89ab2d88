//! Shared helpers: reading the reference data (`reference/` at the repository root), the
//! paper's drivers and CAV, and the closed forms the tests hold the library to.

#![allow(dead_code)]

use serde_json::Value;
use stopgo_freq::LinearGains;

// Not every test binary reads the reference data.
#[allow(unused_imports)]
pub use stopgo_testdata::reference;

pub fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

pub fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

pub fn ints(v: &Value) -> Vec<i32> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_i64().unwrap_or_else(|| panic!("not an integer: {x}")) as i32)
        .collect()
}

/// Gains from a reference record with `k1, k2, k3, lam2` and optionally `tau`.
pub fn gains(v: &Value) -> LinearGains {
    LinearGains {
        k1: num(v, "k1"),
        k2: num(v, "k2"),
        k3: num(v, "k3"),
        lambda2_s: num(v, "lam2"),
        tau_s: v["tau"].as_f64().unwrap_or(0.0),
        ka: 0.0,
        actuator_lag_s: 0.0,
    }
}

/// Running maximum of absolute errors, printed for the report.
pub struct MaxErr(pub &'static str, pub f64);

impl MaxErr {
    pub fn check(&mut self, got: f64, want: f64, tol: f64, what: &str) {
        let e = (got - want).abs();
        assert!(
            e <= tol,
            "{}: {what}: got {got}, want {want}, error {e:e} > {tol:e}",
            self.0
        );
        self.1 = self.1.max(e);
    }
}

impl Drop for MaxErr {
    fn drop(&mut self) {
        eprintln!("max error {}: {:e}", self.0, self.1);
    }
}

/// The mean delayed driver of docs/model.md §7 (string unstable below 0.3615 rad/s).
pub const MEAN_DRIVER: LinearGains = LinearGains {
    k1: 0.04787395339469324,
    k2: 0.04,
    k3: 0.185,
    lambda2_s: 0.0,
    tau_s: 1.0,
    ka: 0.0,
    actuator_lag_s: 0.0,
};

/// The paper's optimum CAV, k1 = 0: `T_A = k3 / (s + k2 + k3)`.
pub const PAPER_CAV: LinearGains = LinearGains {
    k1: 0.0,
    k2: 1.0,
    k3: 0.5,
    lambda2_s: 1.125,
    tau_s: 0.0,
    ka: 0.0,
    actuator_lag_s: 0.0,
};

/// docs/model.md §5b's closed form for the critical delay of s² + (K s + k1) e^{−sτ}:
/// `ω_x² = (K² + √(K⁴ + 4k1²))/2`, `τ_crit = atan2(ω_x K, k1)/ω_x`; `π/(2K)` at k1 = 0.
pub fn tau_crit_closed_form(g: &LinearGains) -> f64 {
    let k = g.k_total();
    if g.k1 == 0.0 {
        return std::f64::consts::PI / (2.0 * k);
    }
    let wx = ((k * k + (k.powi(4) + 4.0 * g.k1 * g.k1).sqrt()) / 2.0).sqrt();
    (wx * k).atan2(g.k1) / wx
}
