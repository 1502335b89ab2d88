//! `stopgo validate` end to end: the time domain against the frequency domain, vehicle by
//! vehicle, on platoons small enough to stay linear, on the oracle's six delayed drivers
//! (`reference/td_hdv_het_delay_w0.2.json`), and on bad input.

use serde_json::{json, Value};

use crate::common::{self, floats, fvdm_group, json_of, stopgo, write_json_str as write};

fn reference() -> Value {
    common::reference("td_hdv_het_delay_w0.2.json")
}

/// The oracle's first three heterogeneous delayed drivers (τ = 1/(25 α), off the 0.05 s grid)
/// behind the paper's CAV: 1 CAV + 3 HDVs.
fn small_platoon(r: &Value) -> Value {
    let v = &r["vehicles"].as_array().expect("vehicles")[..3];
    json!({
        "format": 1, "name": "small", "equilibrium_speed_mps": r["v_star"],
        "vehicles": [
            {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5}},
            fvdm_group(v)
        ],
        "time": {"dt_s": 0.05, "duration_s": 60.0}
    })
}

fn max_errors(v: &Value) -> (f64, f64) {
    let rows = v["vehicles"].as_array().expect("vehicles");
    let max = |k: &str| {
        rows.iter()
            .map(|r| r[k].as_f64().expect(k).abs())
            .fold(0.0, f64::max)
    };
    (max("ratio_rel_error"), max("cumulative_rel_error"))
}

/// the format's acceptance: at A = 0.01 m/s every measured ratio, phase and cumulative gain agrees
/// with the linear theory to better than 1e-4, at the frequency that limits n* (the default,
/// which must be the one `analyze` reports).
#[test]
fn small_platoon_agrees_with_the_theory_to_1e4() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "small.json", &small_platoon(&r));
    let v = json_of(&stopgo(&[
        "validate",
        &path,
        "--json",
        "--max-error",
        "1e-4",
    ]));
    let a = json_of(&stopgo(&["analyze", &path, "--json"]));
    assert_eq!(v["omega_rad_s"], a["omega_limit_rad_s"]);
    assert_eq!(v["amplitude_mps"], 0.01);
    assert_eq!(v["passed"], true);
    assert_eq!(v["end"]["reason"], "completed");
    let rows = v["vehicles"].as_array().expect("vehicles");
    assert_eq!(
        rows.iter()
            .map(|r| r["vehicle"].as_u64().expect("n"))
            .collect::<Vec<_>>(),
        vec![1, 2, 3, 4]
    );
    assert_eq!(rows[0]["kind"], "cav");
    let (ratio, cumulative) = max_errors(&v);
    assert!(
        ratio < 1e-4 && cumulative < 1e-4,
        "ratio {ratio:e}, cumulative {cumulative:e}"
    );
    for row in rows {
        assert!(
            row["phase_error_rad"].as_f64().expect("phase").abs() < 1e-4,
            "{row}"
        );
    }
    // The CAV's controller is linear: only the integration and the DFT are left (≈ 1e-8).
    assert!(rows[0]["ratio_rel_error"].as_f64().expect("cav").abs() < 1e-7);
    // The predicted |T_i| are the analysis' at that frequency.
    let j = floats(&a["omega_rad_s"])
        .iter()
        .position(|&w| Some(w) == v["omega_rad_s"].as_f64())
        .expect("on the grid");
    for (k, h) in a["hdv"].as_array().expect("hdv").iter().enumerate() {
        let predicted = rows[k + 1]["abs_t"].as_f64().expect("abs_t");
        let analysed = floats(&h["abs_t"])[j];
        assert!(
            (predicted - analysed).abs() < 1e-12 * analysed,
            "{predicted} vs {analysed}"
        );
    }
    // What is left of the onset transient is small next to the errors it could blur.
    let settling = v["settling_rel_change"].as_f64().expect("settling");
    assert!(
        settling < 0.1 * cumulative,
        "settling {settling:e} against errors {cumulative:e}"
    );
}

/// The error left at small amplitude is the model's own nonlinearity, which grows as A²:
/// doubling A multiplies it by about 4 (the oracle's runs show the same law).
#[test]
fn the_remaining_error_grows_as_the_square_of_the_amplitude() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "small.json", &small_platoon(&r));
    let at = |a: &str| {
        max_errors(&json_of(&stopgo(&[
            "validate",
            &path,
            "--json",
            "--amplitude",
            a,
        ])))
        .1
    };
    let (e1, e2) = (at("0.01"), at("0.02"));
    let ratio = e2 / e1;
    assert!(
        (3.5..4.5).contains(&ratio),
        "errors {e1:e} and {e2:e}: ratio {ratio}"
    );
}

/// The oracle's six delayed drivers on its own grid (320 steps per period, 40 periods, the
/// last 10 measured): the same measured amplitudes, the same |T_i|, so the same errors.
#[test]
fn six_delayed_drivers_reproduce_the_oracle() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let veh = r["vehicles"].as_array().expect("vehicles");
    let s = json!({
        "format": 1, "name": "oracle-6", "equilibrium_speed_mps": r["v_star"],
        "vehicles": [fvdm_group(veh)],
        "time": {"dt_s": r["h"], "duration_s": 60.0}
    });
    let path = write(dir.path(), "oracle.json", &s);
    let run = r["results"]
        .as_array()
        .expect("results")
        .iter()
        .find(|x| x["A"] == 0.01)
        .expect("A = 0.01");
    let v = json_of(&stopgo(&[
        "validate",
        &path,
        "--json",
        "--omega",
        "0.2",
        "--amplitude",
        "0.01",
    ]));
    assert_eq!(v["samples"], 3200);
    // The spacings at A = 0.01 m/s follow docs/model.md §5b's prediction as the speeds follow |T|
    // (the nonlinear remainder is of the same order).
    let spacing = v["max_spacing_rel_error"].as_f64().expect("spacing error");
    assert!(spacing < 1e-3, "{spacing}");
    assert!(v["locally_unstable"].as_array().expect("list").is_empty());
    let amp = floats(&run["amp"]);
    let rel_cum = floats(&run["relerr_cum_vs_linear"]);
    for (k, row) in v["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .enumerate()
    {
        let got = row["amplitude_mps"].as_f64().expect("amplitude");
        assert!(
            (got / amp[k + 1] - 1.0).abs() < 1e-9,
            "vehicle {}: {got} vs {}",
            k + 1,
            amp[k + 1]
        );
        assert!((row["abs_t"].as_f64().expect("|T|") - floats(&r["absT_linear"])[k]).abs() < 1e-10);
        assert!((row["cumulative_rel_error"].as_f64().expect("err") - rel_cum[k]).abs() < 1e-8);
    }
    // The readable table of the same run, with the column heads and the verdict.
    let out = stopgo(&["validate", &path, "--omega", "0.2", "--max-error", "1e-3"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).expect("utf-8");
    for head in [
        "measured",
        "|T_i(jω)|",
        "rel. error",
        "arg T_i",
        "Π |T_j|",
        "PASS",
    ] {
        assert!(text.contains(head), "no {head:?} in\n{text}");
    }
    // A row per driver in the speed table and in the spacing table.
    assert_eq!(
        text.lines()
            .filter(|l| l.split_whitespace().nth(1) == Some("hdv"))
            .count(),
        12
    );
    assert!(text.contains("spacing amplitude"), "{text}");
}

#[test]
fn max_error_below_the_nonlinearity_exits_1_after_the_table() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "small.json", &small_platoon(&r));
    let out = stopgo(&["validate", &path, "--max-error", "1e-8"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-error"));
}

#[test]
fn validate_bad_input_exits_2() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = write(dir.path(), "small.json", &small_platoon(&r));
    for (args, word) in [
        (vec!["--amplitude", "-1"], "amplitude"),
        (vec!["--omega", "0"], "omega"),
        (vec!["--omega", "200"], "too fast"),
        (vec!["--periods", "3"], "periods"),
        (vec!["--max-error", "-1"], "max-error"),
    ] {
        let mut all = vec!["validate", path.as_str()];
        all.extend(args.iter().copied());
        let out = stopgo(&all);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(word),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(out.stdout.is_empty());
    }
    let mut ring = small_platoon(&r);
    ring["road"] = json!({"type": "ring", "length_m": 130.0});
    let path = write(dir.path(), "ring.json", &ring);
    let out = stopgo(&["validate", &path]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("open road"));
}

/// Other models and split delays: the linear CAV with 0.3 s of V2V delay (own data current,
/// `T = N e^{−jωθ}/D`: only the phase moves), a CACC with feed-forward and 0.2 s of V2V delay,
/// and delayed IDM drivers. Their measured ratios and phases must follow the same theory.
#[test]
fn split_delays_cacc_and_idm_follow_the_theory() {
    let r = reference();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = small_platoon(&r);
    s["vehicles"][0]["controller"]["comm_delay_s"] = json!(0.3);
    let extra = json!([
        {"type": "cav", "count": 1, "controller": {"type": "cacc", "kv": 0.5, "kp": 0.1, "ka": 0.3,
         "lambda2_s": 1.0, "comm_delay_s": 0.2}},
        {"type": "hdv", "count": 2, "model": {"type": "idm", "v0_mps": 33.0, "time_headway_s": 1.5,
         "a_mps2": 1.0, "b_mps2": 1.5, "s0_m": 2.0, "delta": 4.0, "tau_s": 0.7}}
    ]);
    s["vehicles"]
        .as_array_mut()
        .expect("groups")
        .extend(extra.as_array().expect("list").iter().cloned());
    let path = write(dir.path(), "mixed.json", &s);
    let v = json_of(&stopgo(&[
        "validate",
        &path,
        "--json",
        "--max-error",
        "1e-4",
    ]));
    let rows = v["vehicles"].as_array().expect("vehicles");
    assert_eq!(rows.len(), 7);
    let (ratio, cumulative) = max_errors(&v);
    assert!(
        ratio < 1e-4 && cumulative < 1e-4,
        "ratio {ratio:e}, cumulative {cumulative:e}"
    );
    for row in rows {
        assert!(
            row["phase_error_rad"].as_f64().expect("phase").abs() < 1e-5,
            "{row}"
        );
    }
    // The V2V delay adds −ωθ to the CAV's phase and nothing to its gain: against the same
    // CAV without delay (vehicle 1 of the small platoon) at the same frequency.
    let w = v["omega_rad_s"].as_f64().expect("ω");
    let plain = write(dir.path(), "plain.json", &small_platoon(&r));
    let p = json_of(&stopgo(&[
        "validate",
        &plain,
        "--json",
        "--omega",
        &w.to_string(),
    ]));
    let (a, b) = (&rows[0], &p["vehicles"][0]);
    assert!((a["abs_t"].as_f64().expect("|T|") - b["abs_t"].as_f64().expect("|T|")).abs() < 1e-14);
    let shift = a["phase_rad"].as_f64().expect("phase") - b["phase_rad"].as_f64().expect("phase");
    assert!(
        (shift + w * 0.3).abs() < 1e-6,
        "measured phase shift {shift} vs {}",
        -w * 0.3
    );
}
