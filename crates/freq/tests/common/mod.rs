//! Shared helpers: reading the reference data (`reference/` at the repository root).

#![allow(dead_code)]

use serde_json::Value;
use stopgo_freq::LinearGains;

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
