//! The serialised documents carry every field docs/format.md §5 names, with the right types.

mod common;

use common::{MEAN_DRIVER as HDV, PAPER_CAV as CAV};
use serde_json::Value;
use stopgo_freq::{
    analyze_platoon, even_values, gain_search, GainSearchInput, PlatoonVehicle, VehicleKind,
};

fn is_number_array(v: &Value, len: usize) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() == len && a.iter().all(Value::is_number))
}

#[test]
fn analyze_json_has_the_spec_fields() {
    let omega = [0.05, 0.2, 0.5, 1.0];
    let v = [
        PlatoonVehicle::new(1, VehicleKind::Cav, CAV),
        PlatoonVehicle::new(2, VehicleKind::Hdv, HDV),
        PlatoonVehicle::new(3, VehicleKind::Hdv, HDV),
    ];
    let j = serde_json::to_value(analyze_platoon(&v, 2.0, &omega).expect("valid")).expect("json");
    assert!(is_number_array(&j["omega_rad_s"], 4));
    let h = &j["hdv"][1];
    assert_eq!(h["vehicle"], 3);
    for key in [
        "k1",
        "k2",
        "k3",
        "lambda2_s",
        "tau_s",
        "omega_critical_rad_s",
        "omega_eq25_rad_s",
    ] {
        assert!(h[key].is_number(), "hdv.{key}");
    }
    assert!(is_number_array(&h["abs_t"], 4));
    let c = &j["cav"][0];
    assert_eq!(c["vehicle"], 1);
    assert!(is_number_array(&c["abs_t"], 4) && is_number_array(&c["abs_one_minus_t"], 4));
    assert_eq!(c["feasible"], true);
    assert!(j["omega_bar_rad_s"].is_number());
    assert!(is_number_array(&j["n_stable"], 4) && is_number_array(&j["n_safe"], 4));
    for key in ["n_stable_min", "n_safe_min", "n_star"] {
        assert!(j[key].is_i64(), "{key}");
    }
    assert_eq!(j["omega_eq25_rad_s"], Value::Null);
    assert_eq!(h["omega_eq25_status"], "ok");
}

#[test]
fn optimize_json_has_the_spec_fields() {
    let axis = even_values(0.0, 1.0, 3);
    let input = GainSearchInput {
        hdvs: &[HDV, HDV],
        cav: CAV,
        eta: 2.0,
        omega_rad_s: &[0.05, 0.2],
        k1: &axis,
        k2: &axis,
        k3: &axis,
    };
    let j = serde_json::to_value(gain_search(&input, None).expect("valid")).expect("json");
    for key in ["k1", "k2", "k3"] {
        assert!(is_number_array(&j[key], 3), "{key}");
    }
    for key in ["n_stable", "n_safe", "n_star"] {
        let cube = &j[key];
        assert!(cube.as_array().is_some_and(|a| a.len() == 3), "{key}");
        assert!(is_number_array(&cube[2][1], 3), "{key}");
    }
    // (k1, k2, k3) = (0, 0, 0): K_A = 0, infeasible.
    assert_eq!(j["n_star"][0][0][0], -2);
    for key in ["k1", "k2", "k3", "n_star"] {
        assert!(j["best"][key].is_number(), "best.{key}");
    }
}
