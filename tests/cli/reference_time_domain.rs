//! The time domain against independent truth: the reference implementation's nonlinear
//! heterogeneous delayed platoon, and a linear follower's exact transfer function.

use serde_json::{json, Value};

use crate::common::*;

/// The six reference HDVs as a scenario with per-vehicle lists.
fn reference_scenario(amplitude: f64) -> (Value, Value) {
    let r = reference("td_hdv_het_delay_w0.2.json");
    let drivers = r["vehicles"].as_array().unwrap();
    let scenario = json!({
        "format": 1,
        "name": "td_hdv_het_delay_w0.2",
        "equilibrium_speed_mps": r["v_star"],
        "leader": {"perturbation": [{"type": "sine", "amplitude_mps": amplitude, "omega_rad_s": r["omega"]}]},
        "vehicles": [fvdm_group(drivers)],
        "time": {"dt_s": r["h"], "duration_s": r["T_end"], "method": "rk4"},
    });
    (scenario, r)
}

#[test]
fn heterogeneous_delayed_platoon_matches_the_reference_amplitudes() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, r) = reference_scenario(0.01);
    let path = write_json(dir.path(), "td.json", &scenario);
    let summary = run_summary(&path, &[]);
    let results = r["results"].as_array().unwrap();
    let at = results
        .iter()
        .find(|x| x["A"].as_f64() == Some(0.01))
        .unwrap();
    let want = floats(&at["amp"]);
    let cum = floats(&r["cum_gain_linear"]);
    let vehicles = summary["vehicles"].as_array().unwrap();
    assert_eq!(vehicles.len(), 6);
    for (k, v) in vehicles.iter().enumerate() {
        let amp = v["speed_amplitude_mps"].as_f64().unwrap();
        let rel = (amp - want[k + 1]).abs() / want[k + 1];
        // Same model, same method, same window as the independent implementation.
        assert!(
            rel < 1e-4,
            "vehicle {}: amplitude {amp} vs reference {} (rel {rel:e})",
            k + 1,
            want[k + 1]
        );
        // Small amplitude: the nonlinear platoon follows the product of |T_i(jω)|.
        let ratio = v["amplification"].as_f64().unwrap();
        let rel_t = (ratio - cum[k]).abs() / cum[k];
        assert!(
            rel_t < 3e-4,
            "vehicle {}: amplification {ratio} vs Π|T| {} (rel {rel_t:e})",
            k + 1,
            cum[k]
        );
    }
    assert_eq!(summary["collided"], false);
    assert_eq!(summary["string_stable"], false);
}

/// |T(jω)| of the linear follower a = k1 (h − h*) − k2 (v − v*) + k3 dv, all τ late.
fn abs_t(k1: f64, k2: f64, k3: f64, tau: f64, w: f64) -> f64 {
    let (s, c) = (w * tau).sin_cos();
    // Numerator (k1 + j w k3) e^{-jwτ}; denominator −w² + (j w K + k1) e^{-jwτ}, K = k2 + k3.
    let k = k2 + k3;
    let num = (k1 * k1 + w * w * k3 * k3).sqrt();
    let (er, ei) = (c, -s);
    let (br, bi) = (k1, w * k);
    let (dr, di) = (-w * w + br * er - bi * ei, br * ei + bi * er);
    num / (dr * dr + di * di).sqrt()
}

#[test]
fn linear_follower_matches_its_transfer_function_at_fourth_order() {
    let (k1, k2, k3, tau, w) = (0.05, 0.04, 0.19, 1.0, 0.2);
    let exact = abs_t(k1, k2, k3, tau, w);
    let period = std::f64::consts::TAU / w;
    let dir = tempfile::tempdir().unwrap();
    let mut errors = Vec::new();
    for per_period in [32.0, 64.0, 128.0] {
        let scenario = json!({
            "format": 1, "name": "linear-follower", "equilibrium_speed_mps": 20.0,
            "leader": {"perturbation": [{"type": "sine", "amplitude_mps": 1.0, "omega_rad_s": w}]},
            "vehicles": [{"type": "hdv", "count": 1, "model": {
                "type": "linear", "k1": k1, "k2": k2, "k3": k3, "tau_s": tau, "spacing_m": 30.0}}],
            "time": {"dt_s": period / per_period, "duration_s": 40.0 * period},
        });
        let path = write_json(dir.path(), "lin.json", &scenario);
        let summary = run_summary(&path, &[]);
        let ratio = summary["vehicles"][0]["amplification"].as_f64().unwrap();
        errors.push((ratio - exact).abs() / exact);
    }
    eprintln!("relative errors at P/32, P/64, P/128: {errors:?}");
    assert!(errors[2] < 1e-7, "{errors:?}");
    for e in errors.windows(2) {
        let order = (e[0] / e[1]).log2();
        assert!(order >= 3.5, "measured order {order} ({errors:?})");
    }
}
