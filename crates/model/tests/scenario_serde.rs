//! The model part of the scenario format (docs/format.md §3): what parses, what is refused, and
//! that the refusals say what is accepted.

use serde_json::json;
use stopgo_model::{
    AccelBounds, CavControllerSpec, HdvModelSpec, NormalSpec, OptimalVelocity, ParamSpec, TauSpec,
};

fn hdv(v: serde_json::Value) -> Result<HdvModelSpec, String> {
    serde_json::from_value(v).map_err(|e| e.to_string())
}

fn cav(v: serde_json::Value) -> Result<CavControllerSpec, String> {
    serde_json::from_value(v).map_err(|e| e.to_string())
}

#[test]
fn spec_example_models_parse() {
    // Verbatim from docs/format.md §3.
    let m = hdv(json!({"type": "fvdm",
        "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}},
        "beta_per_s":  {"normal": {"mean": 0.185, "sd": 0.018}},
        "tau_s":       {"c_over_alpha": 0.04},
        "spacing_m":   {"normal": {"mean": 30.125, "sd": 3.0}}}))
    .unwrap();
    let HdvModelSpec::Fvdm(f) = m else {
        panic!("not fvdm")
    };
    assert_eq!(
        f.alpha_per_s,
        ParamSpec::Normal {
            normal: NormalSpec {
                mean: 0.04,
                sd: 0.004,
                min: None,
                max: None
            }
        }
    );
    assert_eq!(f.tau_s, TauSpec::COverAlpha { c_over_alpha: 0.04 });
    let c = cav(json!({"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5,
                       "lambda2_s": 1.125, "lambda3_m": 7.0}))
    .unwrap();
    assert!(matches!(c, CavControllerSpec::Linear(_)));
    let ov: OptimalVelocity = serde_json::from_value(
        json!({"v_max_mps": 16.8, "c_per_m": 0.086, "h_c_m": 25.0, "offset": 0.913}),
    )
    .unwrap();
    assert_eq!(ov, OptimalVelocity::default());
}

#[test]
fn text_parses_like_values() {
    // The runner reads text: internally tagged enums buffer their content first.
    let text = r#"{"type": "fvdm", "alpha_per_s": [0.04, 0.05], "beta_per_s": 0.185,
                   "tau_s": {"c_over_alpha": 0.04}}"#;
    let m: HdvModelSpec = serde_json::from_str(text).unwrap();
    let HdvModelSpec::Fvdm(f) = m else {
        panic!("not fvdm")
    };
    assert_eq!(f.alpha_per_s, ParamSpec::List(vec![0.04, 0.05]));
    let e = serde_json::from_str::<HdvModelSpec>(
        r#"{"type": "ovm", "alpha_per_s": {"normal": {"mean": 1, "sd": true}}}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("invalid type: boolean"), "{e}");
}

#[test]
fn every_model_and_controller_parses_with_defaults() {
    for v in [
        json!({"type": "ovm", "alpha_per_s": 0.5}),
        json!({"type": "idm"}),
        json!({"type": "idm", "v0_mps": [30, 31], "delta": 4, "tau_s": {"uniform": {"min": 0.5, "max": 1.0}}}),
        json!({"type": "linear", "k1": 0.05, "k2": 0.04, "k3": 0.185, "tau_s": 1}),
    ] {
        hdv(v.clone()).unwrap_or_else(|e| panic!("{v}: {e}"));
    }
    for v in [
        json!({"type": "acc", "kv": 0.4, "kp": 0.1}),
        json!({"type": "cacc", "kv": 0.4, "kp": 0.1, "ka": 0.5, "comm_delay_s": 0.1}),
        json!({"type": "cacc_multi", "kv": 0.4, "kp": 0.1, "predecessors": 3,
               "lambda1": {"lognormal": {"mu": -5.0, "sigma": 0.1}}}),
    ] {
        cav(v.clone()).unwrap_or_else(|e| panic!("{v}: {e}"));
    }
    // The IDM defaults (Treiber & Kesting's highway set).
    let HdvModelSpec::Idm(i) = hdv(json!({"type": "idm"})).unwrap() else {
        panic!()
    };
    assert_eq!(i.v0_mps, ParamSpec::Number(120.0 / 3.6));
    assert_eq!(
        (i.s0_m, i.delta),
        (ParamSpec::Number(2.0), ParamSpec::Number(4.0))
    );
}

#[test]
fn wrong_shapes_say_what_is_accepted() {
    let e = hdv(json!({"type": "fvdm", "alpha_per_s": "0.04", "beta_per_s": 0.1})).unwrap_err();
    assert!(e.contains("a number, a list of numbers"), "{e}");
    let e = hdv(json!({"type": "fvdm", "alpha_per_s": {"gauss": {"mean": 1}}, "beta_per_s": 0.1}))
        .unwrap_err();
    assert!(
        e.contains("unknown distribution `gauss`") && e.contains("lognormal"),
        "{e}"
    );
    let e = hdv(json!({"type": "fvdm", "alpha_per_s": {"c_over_alpha": 1}, "beta_per_s": 0.1}))
        .unwrap_err();
    assert!(e.contains("only by tau_s"), "{e}");
    let e = hdv(json!({"type": "ovm", "alpha_per_s": 0.5, "tau_s": {"gamma": 1}})).unwrap_err();
    assert!(
        e.contains("c_over_alpha"),
        "tau_s lists c_over_alpha among its forms: {e}"
    );
    let e = hdv(json!({"type": "fvdm", "beta_per_s": 0.1,
        "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004}, "uniform": {"min": 0, "max": 1}}}))
    .unwrap_err();
    assert!(e.contains("exactly one key"), "{e}");
    let e = hdv(json!({"type": "fvdm", "beta_per_s": 0.1,
        "alpha_per_s": {"normal": {"mean": 0.04, "sdev": 0.004}}}))
    .unwrap_err();
    assert!(e.contains("unknown field `sdev`"), "{e}");
    let e =
        hdv(json!({"type": "fvdm", "alpha_per_s": [0.04, "x"], "beta_per_s": 0.1})).unwrap_err();
    assert!(e.contains("invalid type"), "{e}");
}

#[test]
fn unknown_fields_and_types_are_refused() {
    let e = hdv(json!({"type": "fvdm", "alpha_per_s": 0.04, "beta_per_s": 0.1, "betta": 1}))
        .unwrap_err();
    assert!(e.contains("unknown field `betta`"), "{e}");
    let e = hdv(json!({"type": "fvd", "alpha_per_s": 0.04})).unwrap_err();
    assert!(e.contains("unknown variant `fvd`"), "{e}");
    let e = hdv(json!({"type": "fvdm", "alpha_per_s": 0.04})).unwrap_err();
    assert!(e.contains("missing field `beta_per_s`"), "{e}");
    let e = cav(json!({"type": "acc", "kv": 0.4, "kp": 0.1, "ka": 0.5})).unwrap_err();
    assert!(e.contains("unknown field `ka`"), "ACC has no ka: {e}");
    let e = serde_json::from_value::<OptimalVelocity>(json!({"vmax": 16.8})).unwrap_err();
    assert!(e.to_string().contains("unknown field `vmax`"));
    let e =
        cav(json!({"type": "cacc_multi", "kv": 0.4, "kp": 0.1, "predecessors": -1})).unwrap_err();
    assert!(e.contains("invalid value"), "{e}");
}

#[test]
fn accel_bounds_parse_as_a_pair() {
    let b: AccelBounds = serde_json::from_value(json!([-3.0, 2.0])).unwrap();
    assert_eq!((b.min_mps2, b.max_mps2), (-3.0, 2.0));
    let e = serde_json::from_value::<AccelBounds>(json!([1.0, 2.0])).unwrap_err();
    assert!(e.to_string().contains("accel_bounds_mps2"), "{e}");
    assert!(serde_json::from_value::<AccelBounds>(json!([1.0])).is_err());
}

#[test]
fn specs_round_trip_through_json() {
    let v = json!({"type": "fvdm",
        "alpha_per_s": {"normal": {"mean": 0.04, "sd": 0.004, "min": 0.01}},
        "beta_per_s": [0.1, 0.2],
        "tau_s": {"c_over_alpha": 0.04},
        "spacing_m": {"lognormal": {"mu": 3.4, "sigma": 0.1}}});
    let m = hdv(v).unwrap();
    let back = hdv(serde_json::to_value(&m).unwrap()).unwrap();
    assert_eq!(m, back);
}

#[test]
fn json_schema_describes_the_forms() {
    let hdv_schema = serde_json::to_string(&schemars::schema_for!(HdvModelSpec)).unwrap();
    for word in [
        "fvdm",
        "idm",
        "alpha_per_s",
        "c_over_alpha",
        "normal",
        "lognormal",
    ] {
        assert!(hdv_schema.contains(word), "schema lacks {word}");
    }
    let cav_schema = serde_json::to_string(&schemars::schema_for!(CavControllerSpec)).unwrap();
    for word in ["cacc_multi", "predecessors", "comm_delay_s", "lambda3_m"] {
        assert!(cav_schema.contains(word), "schema lacks {word}");
    }
}
