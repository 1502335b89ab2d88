//! `stopgo analyze` and `stopgo optimize` end to end, against the oracle's Fig. 3 data
//! (`reference/fig3_recommended.json`): its 60 stored HDVs of each of the four
//! populations are written into a scenario as per-vehicle lists, behind the paper's CAV.

use std::collections::BTreeSet;

use serde_json::{json, Value};

use crate::common::{self, floats, fvdm_group, json_of, stopgo, write_json_str as write};

fn reference() -> Value {
    common::reference("fig3_recommended.json")
}

fn ints(v: &Value) -> Vec<i64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_i64().expect("integer"))
        .collect()
}

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object().expect("object").keys().cloned().collect()
}

fn has_all(v: &Value, names: &[&str]) {
    let k = keys(v);
    for n in names {
        assert!(k.contains(*n), "missing field {n}, got {k:?}");
    }
}

/// One reference population as a scenario: the CAV (0, 1, 0.5), λ2 = 1.125 s, λ3 = 2 m,
/// then the 60 stored drivers as FVDM lists, on the reference's own 500 frequencies.
fn scenario(r: &Value, population: &str) -> Value {
    let hdvs = r["scenarios"][population]["hdvs"].as_array().expect("hdvs");
    let cav = &r["cav"];
    json!({
        "format": 1,
        "name": population,
        "equilibrium_speed_mps": r["params"]["v_star"],
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": cav["k1"], "k2": cav["k2"],
             "k3": cav["k3"], "lambda2_s": cav["lam2"], "lambda3_m": cav["lam3"]}},
            fvdm_group(hdvs)
        ],
        "time": {"dt_s": 0.05, "duration_s": 10.0},
        "analysis": {"eta": r["eta"], "omega_rad_s": r["omega"]}
    })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1.0)
}

const POPULATIONS: [&str; 4] = ["homo_nodelay", "homo_delay", "het_nodelay", "het_delay"];

#[test]
fn analyze_json_matches_the_fig3_oracle_for_all_four_populations() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let omega = floats(&r["omega"]);
    for pop in POPULATIONS {
        let path = write(dir.path(), &format!("{pop}.json"), &scenario(&r, pop));
        let a = json_of(&stopgo(&["analyze", &path, "--json"]));
        let want = &r["scenarios"][pop];

        // The fields of docs/format.md §5.
        has_all(
            &a,
            &[
                "omega_rad_s",
                "hdv",
                "cav",
                "omega_bar_rad_s",
                "n_stable",
                "n_safe",
                "n_stable_min",
                "n_safe_min",
                "n_star",
            ],
        );
        let hdv = a["hdv"].as_array().expect("hdv");
        let cav = a["cav"].as_array().expect("cav");
        assert_eq!((hdv.len(), cav.len()), (60, 1), "{pop}");
        has_all(
            &hdv[0],
            &[
                "vehicle",
                "k1",
                "k2",
                "k3",
                "lambda2_s",
                "tau_s",
                "omega_critical_rad_s",
                "omega_eq25_rad_s",
                "abs_t",
            ],
        );
        has_all(
            &cav[0],
            &["vehicle", "abs_t", "abs_one_minus_t", "feasible"],
        );
        assert_eq!(floats(&a["omega_rad_s"]), omega);
        assert_eq!(cav[0]["vehicle"], 1);
        assert_eq!(cav[0]["feasible"], true);

        // Per HDV: vehicles 2..=61, the oracle's gains, exact ω_c (1e-8) and eq. 25 (1e-10).
        let ref_hdvs = want["hdvs"].as_array().expect("hdvs");
        let omega_c = floats(&want["omega_c_exact"]);
        let eq25 = want["omega0_eq25"].as_array().expect("eq25");
        for (i, h) in hdv.iter().enumerate() {
            assert_eq!(h["vehicle"], i + 2);
            for k in ["k1", "k2", "k3"] {
                let (got, exp) = (h[k].as_f64().expect(k), ref_hdvs[i][k].as_f64().expect(k));
                assert!(close(got, exp, 1e-12), "{pop} hdv {i} {k}: {got} vs {exp}");
            }
            assert_eq!(h["lambda2_s"], 0.0);
            let got = h["omega_critical_rad_s"].as_f64().expect("omega_c");
            assert!(
                (got - omega_c[i]).abs() < 1e-8,
                "{pop} hdv {i} ω_c {got} vs {}",
                omega_c[i]
            );
            match (h["omega_eq25_rad_s"].as_f64(), eq25[i].as_f64()) {
                (Some(g), Some(e)) => {
                    assert!((g - e).abs() < 1e-10, "{pop} hdv {i} eq25 {g} vs {e}")
                }
                (None, None) => {}
                (g, e) => panic!("{pop} hdv {i}: eq. 25 {g:?} vs {e:?}"),
            }
        }
        // |T_i| of the first ten HDVs, |T_A| and |1 − T_A| over the grid, to 1e-10.
        for (i, row) in want["lnT_first10"]
            .as_array()
            .expect("lnT")
            .iter()
            .enumerate()
        {
            for (got, ln) in floats(&hdv[i]["abs_t"]).iter().zip(floats(row)) {
                assert!(
                    close(*got, ln.exp(), 1e-10),
                    "{pop} hdv {i} |T| {got} vs {}",
                    ln.exp()
                );
            }
        }
        for (field, ln_key) in [("abs_t", "lnTA"), ("abs_one_minus_t", "ln1mTA")] {
            for (got, ln) in floats(&cav[0][field]).iter().zip(floats(&want[ln_key])) {
                assert!(
                    close(*got, ln.exp(), 1e-10),
                    "{pop} CAV {field} {got} vs {}",
                    ln.exp()
                );
            }
        }

        // Counts: exact wherever the oracle's tie margin exceeds 1e-9.
        let (ms, mg) = (floats(&want["margin_stable"]), floats(&want["margin_se"]));
        let (ns, ng, nstar) = (
            ints(&a["n_stable"]),
            ints(&a["n_safe"]),
            ints(&a["n_star_by_omega"]),
        );
        let (rs, rg, rstar) = (
            ints(&want["n_stable"]),
            ints(&want["n_se"]),
            ints(&want["n_star"]),
        );
        let mut compared = 0;
        for j in 0..omega.len() {
            if ms[j] > 1e-9 {
                assert_eq!(ns[j], rs[j], "{pop} n_stable at ω = {}", omega[j]);
                compared += 1;
            }
            if mg[j] > 1e-9 {
                assert_eq!(ng[j], rg[j], "{pop} n_safe at ω = {}", omega[j]);
            }
            if ms[j] > 1e-9 && mg[j] > 1e-9 {
                assert_eq!(nstar[j], rstar[j], "{pop} n* at ω = {}", omega[j]);
            }
        }
        assert!(
            compared > 400,
            "{pop}: only {compared} frequencies clear of ties"
        );
        let s = &want["scalar"];
        assert!(
            (a["omega_bar_rad_s"].as_f64().expect("ω̄") - want["omega_bar"].as_f64().expect("ω̄"))
                .abs()
                < 1e-10
        );
        assert_eq!(a["n_stable_min"], s["n_stable"], "{pop}");
        assert_eq!(a["n_safe_min"], s["n_se"], "{pop}");
        assert_eq!(a["n_star"], s["n_star"], "{pop}");
        let frac = a["n_stable_frac_min"].as_f64().expect("frac");
        assert!(
            (frac - s["nfrac_stable"].as_f64().expect("frac")).abs() < 1e-9,
            "{pop} fractional n_stable {frac}"
        );
        let frac = a["n_safe_frac_min"].as_f64().expect("frac");
        assert!(
            (frac - s["nfrac_se"].as_f64().expect("frac")).abs() < 1e-9,
            "{pop} fractional n_safe {frac}"
        );
        assert_eq!(
            a["omega_limit_stable_rad_s"], s["argmin_omega_stable"],
            "{pop}"
        );
    }
}

/// The headline of the paper as the oracle reads it: n* = 3 for homogeneous drivers without
/// delay, 2 with heterogeneity and delay, and the table says which frequency limits it.
#[test]
fn analyze_table_names_the_limiting_frequencies() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    for (pop, n_star) in [("homo_nodelay", 3), ("het_delay", 2)] {
        let path = write(dir.path(), &format!("{pop}.json"), &scenario(&r, pop));
        let out = stopgo(&["analyze", &path]);
        assert!(out.status.success());
        let text = String::from_utf8(out.stdout).expect("utf-8");
        assert!(
            text.contains("ω_c (rad/s)") && text.contains("k1 (1/s²)"),
            "{text}"
        );
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with("n*"))
            .expect("n* line");
        assert!(
            line.contains(&format!("= {n_star:>3}")) && line.contains("most unfavourable ω ="),
            "{line}"
        );
        assert!(text
            .lines()
            .any(|l| l.contains("n_stable =") && l.contains("limited at ω =")));
        // One row per HDV, vehicles 2..=61.
        let rows = text
            .lines()
            .filter(|l| l.split_whitespace().nth(1) == Some("fvdm"))
            .count();
        assert_eq!(rows, 60, "{pop}");
    }
}

#[test]
fn analyze_omega_flag_overrides_the_grid() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "s.json", &scenario(&r, "het_delay"));
    let a = json_of(&stopgo(&[
        "analyze", &path, "--json", "--omega", "0.1", "0.22", "1.5",
    ]));
    assert_eq!(floats(&a["omega_rad_s"]), vec![0.1, 0.22, 1.5]);
    assert_eq!(floats(&a["hdv"][0]["abs_t"]).len(), 3);
    assert_eq!(ints(&a["n_stable"]).len(), 3);
}

#[test]
fn analyze_bad_input_exits_2_with_one_message() {
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, "{\"format\": 1,\n \"name\": \"x\",, }").expect("write");
    let broken = broken.to_str().expect("utf-8");
    let out = stopgo(&["analyze", broken, "--json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("broken.json") && err.contains("line 2"),
        "{err}"
    );

    let r = reference();
    let mut s = scenario(&r, "homo_delay");
    s["vehicles"][1]["model"]["alpha_per_s"]
        .as_array_mut()
        .expect("list")
        .pop();
    let path = write(dir.path(), "short.json", &s);
    let out = stopgo(&["analyze", &path]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("short.json") && err.contains("alpha_per_s"),
        "{err}"
    );

    let path = write(dir.path(), "ok.json", &scenario(&r, "homo_delay"));
    for bad in [["--omega", "-0.5"], ["--omega", "nan"]] {
        let out = stopgo(&["analyze", &path, bad[0], bad[1]]);
        assert_eq!(out.status.code(), Some(2), "{bad:?}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("omega"));
    }
    let out = stopgo(&["analyze", "/nonexistent/scenario.json"]);
    assert_eq!(out.status.code(), Some(2));
}

/// The gain search on the oracle's heterogeneous delayed drivers, over the grid of docs/model.md
/// §7 (0..1 step 0.05): the optimum is the oracle's (0, 1, 0.5) with n* = 2 and its
/// fractional n*; infeasible triples score −2 (k2 = k3 = 0: K_A = 0 fails eq. 40).
#[test]
fn optimize_finds_the_oracle_optimum_and_draws_fig2() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "het_delay.json", &scenario(&r, "het_delay"));
    let svg = dir.path().join("fig2.svg");
    let svg_arg = svg.to_str().expect("utf-8");
    let out = stopgo(&[
        "optimize", &path, "--k1", "0:1:21", "--k2", "0:1:21", "--k3", "0:1:21", "--json",
        "--plot", svg_arg, "--quiet",
    ]);
    let o = json_of(&out);
    has_all(
        &o,
        &["k1", "k2", "k3", "n_stable", "n_safe", "n_star", "best"],
    );
    assert_eq!(floats(&o["k1"]).len(), 21);
    assert!(
        (floats(&o["k2"])[20] - 1.0).abs() < 1e-15 && (floats(&o["k3"])[1] - 0.05).abs() < 1e-15
    );
    let best = &o["best"];
    let want = &r["scenarios"]["het_delay"]["scalar"]["own_grid_optimum"];
    let k = floats(&want["k"]);
    for (name, v) in ["k1", "k2", "k3"].iter().zip(&k) {
        assert!(
            (best[*name].as_f64().expect("gain") - v).abs() < 1e-12,
            "best {name} = {} vs {v}",
            best[*name]
        );
    }
    assert_eq!(best["n_star"], want["n_star"]);
    let frac = best["n_star_frac"].as_f64().expect("frac");
    let want_frac = want["nfrac_stable"]
        .as_f64()
        .expect("f")
        .min(want["nfrac_se"].as_f64().expect("f"));
    assert!(
        (frac - want_frac).abs() < 1e-9,
        "fractional n* {frac} vs {want_frac}"
    );
    assert_eq!(o["n_star"][0][0][0], -2);
    assert_eq!(o["n_stable"][0][0][0], -2);
    // The cube holds the same count at the best point as the analysis of that one CAV.
    assert_eq!(o["n_star"][0][20][10], want["n_star"]);
    let picture = std::fs::read_to_string(&svg).expect("svg written");
    assert!(
        picture.starts_with("<svg") && picture.contains("k2 (1/s)"),
        "{}",
        &picture[..picture.len().min(200)]
    );
    // Refused: an existing picture without --force, and a malformed range, before any work.
    let out = stopgo(&[
        "optimize", &path, "--k1", "0:1:3", "--k2", "0:1:3", "--k3", "0:1:3", "--plot", svg_arg,
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("already exists"));
    let out = stopgo(&["optimize", &path, "--k1", "0:1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--k1"));
}

#[test]
fn optimize_without_a_cav_is_bad_input() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = scenario(&r, "homo_delay");
    let hdv_only = s["vehicles"][1].clone();
    s["vehicles"] = json!([hdv_only]);
    let path = write(dir.path(), "nocav.json", &s);
    let out = stopgo(&[
        "optimize", &path, "--k1", "0:1:3", "--k2", "0:1:3", "--k3", "0:1:3",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no CAV"));
}
