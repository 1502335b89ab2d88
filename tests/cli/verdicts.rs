//! Verdicts only where their preconditions hold (docs/model.md §5b, docs/format.md §7): a locally
//! unstable driver is named by `analyze`, `validate`, `optimize` and `sweep`, and its chain gets no
//! counts; every CAV's chain is analysed.

use serde_json::{json, Value};

use crate::common::{json_of, stopgo, write_json_str as write};

/// Jiang's α = 0.41, β = 0.5 FVDM drivers (vehicles 2–5) behind the paper's CAV (1); the
/// third, vehicle 4, has `tau3_s`.
fn jiang(tau3_s: f64) -> Value {
    json!({
        "format": 1, "name": "jiang", "equilibrium_speed_mps": 20.1168,
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
            {"type": "hdv", "count": 4, "model": {"type": "fvdm", "alpha_per_s": 0.41,
             "beta_per_s": 0.5, "tau_s": [0.5, 0.5, tau3_s, 0.5], "spacing_m": 30.125}}],
        "time": {"dt_s": 0.05, "duration_s": 60},
        "analysis": {"omega_rad_s": {"geomspace": [0.01, 3.0, 200]}}
    })
}

/// docs/model.md §5b's closed form for Jiang's driver at the 45 mph equilibrium (V' = 1.19685).
fn jiang_tau_crit_s() -> f64 {
    let (k1, k): (f64, f64) = (0.41 * 1.196848834867331, 0.41 + 0.5);
    let wx = ((k * k + (k.powi(4) + 4.0 * k1 * k1).sqrt()) / 2.0).sqrt();
    (wx * k).atan2(k1) / wx
}

#[test]
fn analyze_names_the_unstable_driver_and_nulls_its_chain() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "j.json", &jiang(1.2));
    let a = json_of(&stopgo(&["analyze", &path, "--json"]));
    let crit = jiang_tau_crit_s();
    assert!((crit - 1.06).abs() < 0.01, "{crit}");
    for h in a["hdv"].as_array().expect("hdv") {
        let l = &h["local_stability"];
        let got = l["critical_delay_s"].as_f64().expect("a critical delay");
        assert!((got - crit).abs() < 1e-9 * crit, "{got} vs {crit}");
        let tau = h["tau_s"].as_f64().expect("tau");
        assert_eq!(l["stable"], json!(tau < crit), "τ = {tau}");
    }
    assert_eq!(a["locally_unstable"], json!([4]));
    assert_eq!(a["n_star"], Value::Null);
    assert_eq!(a["n_safe_spacing_min"], Value::Null);
    let why = a["counts_null_reason"].as_str().expect("a reason");
    assert!(why.contains("vehicle 4"), "{why}");
    assert_eq!(a["chains"][0]["n_star"], Value::Null);
    // The CAV (k1 = 0, no delay): its speed loop would lose stability at π/(2 K_A).
    let cav = &a["cav"][0]["local_stability"];
    assert_eq!(cav["stable"], json!(true));
    let k_a: f64 = 1.0 + 0.5;
    assert!(
        (cav["critical_delay_s"].as_f64().expect("crit") - std::f64::consts::PI / (2.0 * k_a))
            .abs()
            < 1e-12
    );

    let out = stopgo(&["analyze", &path]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8");
    assert!(
        text.contains("locally unstable") && text.contains("No counts"),
        "{text}"
    );

    // Below the critical delay everything is counted.
    let path = write(dir.path(), "ok.json", &jiang(1.0));
    let a = json_of(&stopgo(&["analyze", &path, "--json"]));
    assert_eq!(a["locally_unstable"], json!([]));
    assert!(a["n_star"].is_i64() && a["n_safe_spacing_min"].is_i64());
    assert_eq!(a["chains"][0]["n_star"], a["n_star"]);
}

#[test]
fn validate_refuses_to_call_an_unstable_run_settled() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "j.json", &jiang(1.2));
    let args = [
        "validate",
        &path,
        "--omega",
        "0.5",
        "--amplitude",
        "0.001",
        "--periods",
        "8",
    ];
    let v = json_of(&stopgo(&[&args[..], &["--json"]].concat()));
    assert_eq!(v["locally_unstable"], json!([4]));
    assert_eq!(v["vehicles"][3]["locally_stable"], json!(false));
    let out = stopgo(&[&args[..], &["--max-error", "1"]].concat());
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8(out.stdout).expect("utf-8");
    assert!(
        text.contains("NOT SETTLED") && !text.contains("transient is gone"),
        "{text}"
    );
}

#[test]
fn optimize_refuses_a_chain_with_an_unstable_driver_and_reports_ties() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = write(dir.path(), "j.json", &jiang(1.2));
    let out = stopgo(&[
        "optimize", &bad, "--k1", "0:1:3", "--k2", "0:1:3", "--k3", "0:1:3",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("vehicle 4") && err.contains("locally unstable"),
        "{err}"
    );

    let good = write(dir.path(), "ok.json", &jiang(0.5));
    let o = json_of(&stopgo(&[
        "optimize", &good, "--k1", "0:0.4:3", "--k2", "0:2:5", "--k3", "0:1:3", "--json", "--quiet",
    ]));
    let cube: Vec<i64> = o["n_star"]
        .as_array()
        .expect("cube")
        .iter()
        .flat_map(|a| a.as_array().expect("row").iter())
        .flat_map(|b| b.as_array().expect("col").iter())
        .map(|n| n.as_i64().expect("int"))
        .collect();
    let best = o["best"]["n_star"].as_i64().expect("best");
    let ties = cube.iter().filter(|&&n| n == best).count() as u64;
    assert_eq!(o["ties_at_best"].as_u64(), Some(ties));
    let infeasible = cube.iter().filter(|&&n| n == -2).count() as u64;
    assert_eq!(
        o["infeasible_triples"].as_u64().expect("count")
            + o["unstable_triples"].as_u64().expect("count"),
        infeasible
    );
    assert!(o["tie_break"]
        .as_str()
        .expect("text")
        .contains("fractional"));
    assert!(o["best_on_edge"].is_array());
}

#[test]
fn every_cav_with_hdvs_behind_it_has_a_chain() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fvdm = json!({"type": "fvdm", "alpha_per_s": 0.04, "beta_per_s": 0.185, "tau_s": 1.0,
                      "spacing_m": 30.125});
    let cav = json!({"type": "linear", "k1": 0, "k2": 1, "k3": 0.5});
    let s = json!({
        "format": 1, "name": "chains", "equilibrium_speed_mps": 20.1168,
        "vehicles": [
            {"type": "cav", "count": 1, "controller": cav},
            {"type": "hdv", "count": 3, "model": fvdm},
            {"type": "cav", "count": 2, "controller": cav},
            {"type": "hdv", "count": 5, "model": fvdm}],
        "time": {"dt_s": 0.05, "duration_s": 10}
    });
    let path = write(dir.path(), "c.json", &s);
    let a = json_of(&stopgo(&["analyze", &path, "--json"]));
    let chains = a["chains"].as_array().expect("chains");
    assert_eq!(chains.len(), 2);
    assert_eq!(chains[0]["cav"], 1);
    assert_eq!(chains[0]["hdvs"], json!([2, 3, 4]));
    // Vehicle 5 is followed by the CAV 6: only 6 has a chain.
    assert_eq!(chains[1]["cav"], 6);
    assert_eq!(chains[1]["hdvs"], json!([7, 8, 9, 10, 11]));
    for c in chains {
        assert!(
            c["n_star"].is_i64() && c["n_safe_spacing_min"].is_i64(),
            "{c}"
        );
    }
}
