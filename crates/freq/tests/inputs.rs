//! Bad input is refused with a typed error, never a panic; grids parse as in the scenario.

use stopgo_freq::{
    analyze_platoon, chain_counts, critical_frequency, geomspace, FreqError, FrequencyGrid,
    LinearGains, PlatoonVehicle, VehicleKind,
};

const G: LinearGains = LinearGains {
    k1: 0.05,
    k2: 0.04,
    k3: 0.185,
    lambda2_s: 0.0,
    tau_s: 1.0,
    ka: 0.0,
    actuator_lag_s: 0.0,
};

#[test]
fn bad_gains_are_refused() {
    let nan = LinearGains { k2: f64::NAN, ..G };
    assert!(matches!(
        critical_frequency(&nan),
        Err(FreqError::NonFinite { field: "k2", .. })
    ));
    let neg = LinearGains { tau_s: -0.1, ..G };
    assert_eq!(
        critical_frequency(&neg),
        Err(FreqError::NegativeDelay(-0.1))
    );
    let ff = LinearGains { ka: 1.0, ..G };
    assert_eq!(
        critical_frequency(&ff),
        Err(FreqError::UnboundedInstability(1.0))
    );
    let v = [
        PlatoonVehicle::new(1, VehicleKind::Cav, G),
        PlatoonVehicle::new(2, VehicleKind::Hdv, neg),
    ];
    match analyze_platoon(&v, 2.0, &[0.1]) {
        Err(FreqError::Vehicle { vehicle: 2, source }) => {
            assert_eq!(*source, FreqError::NegativeDelay(-0.1))
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_grids_and_eta_are_refused() {
    assert_eq!(chain_counts(&G, &[G], 2.0, &[]), Err(FreqError::EmptyGrid));
    assert!(matches!(
        chain_counts(&G, &[G], 2.0, &[0.1, 0.0]),
        Err(FreqError::BadFrequency { index: 1, .. })
    ));
    assert!(matches!(
        chain_counts(&G, &[G], 2.0, &[f64::NAN]),
        Err(FreqError::BadFrequency { index: 0, .. })
    ));
    assert_eq!(
        chain_counts(&G, &[G], 0.0, &[0.1]),
        Err(FreqError::BadEta(0.0))
    );
    assert!(geomspace(0.0, 1.0, 5).is_err());
    assert!(geomspace(0.1, 1.0, 0).is_err());
    assert_eq!(geomspace(0.1, 1.0, 1).expect("ok"), [0.1]);
}

#[test]
fn grids_parse_from_scenario_json() {
    let g: FrequencyGrid =
        serde_json::from_str(r#"{"geomspace": [0.001, 2.0, 500]}"#).expect("geomspace form");
    assert_eq!(g, FrequencyGrid::default());
    let w = g.omegas_rad_s().expect("valid");
    assert_eq!((w.len(), w[0], w[499]), (500, 0.001, 2.0));
    // Log-spaced: constant ratio.
    let r = w[1] / w[0];
    assert!(w.windows(2).all(|p| (p[1] / p[0] / r - 1.0).abs() < 1e-12));

    let g: FrequencyGrid = serde_json::from_str("[0.1, 0.2, 0.5]").expect("list form");
    assert_eq!(g.omegas_rad_s().expect("valid"), [0.1, 0.2, 0.5]);

    for bad in [
        r#"{"geomspace": [0.001, 2.0, 2.5]}"#,
        r#"{"geomspace": [-1, 2.0, 5]}"#,
        "[]",
    ] {
        let g: FrequencyGrid = serde_json::from_str(bad).expect("parses");
        assert!(g.omegas_rad_s().is_err(), "{bad}");
    }
    assert!(serde_json::from_str::<FrequencyGrid>(r#"{"linspace": [1, 2, 3]}"#).is_err());
}

#[test]
fn analysis_without_cav_has_null_counts() {
    let v = [PlatoonVehicle::new(1, VehicleKind::Hdv, G)];
    let a = analyze_platoon(&v, 2.0, &[0.1, 0.2]).expect("valid");
    assert_eq!(a.chain_cav, None);
    assert_eq!(a.n_star, None);
    let json = serde_json::to_value(&a).expect("serialises");
    assert!(json["n_stable"].is_null() && json["n_star"].is_null());
    let wc = critical_frequency(&G).expect("valid").omega_critical_rad_s;
    assert_eq!(a.omega_bar_rad_s, wc);
}
