//! The method checked on followers stopgo made with known parameters: noise-free they come
//! back to 1e-3 relative; with 0.2 m of white gap noise the truth lies in the reported 95 %
//! intervals; a record that never reaches free flow flags v0 as not identified.

mod common;

use common::{scenario, synthetic_record, RICH_LEADER, SUBSTEPS};
use stopgo_calibrate::{fit_follower, FitSettings, FollowerFit, ModelKind, Space};

fn fit(model: ModelKind, record: &stopgo_calibrate::FollowerRecord, starts: usize) -> FollowerFit {
    let space = Space::new(model, &[], &[]).unwrap();
    let mut settings = FitSettings::new(space);
    settings.starts = starts;
    settings.seed = 1;
    settings.substeps = SUBSTEPS;
    fit_follower(record, &settings, 0)
}

fn assert_recovered(fit: &FollowerFit, truth: &[(&str, f64)], rel: f64) {
    for &(name, t) in truth {
        let got = fit.value(name).unwrap();
        assert!(
            (got - t).abs() <= rel * t.abs(),
            "{name}: fitted {got}, truth {t} (relative error {:.2e}); fit {:?}",
            (got - t).abs() / t.abs(),
            fit.params
        );
    }
}

const IDM_TRUTH: &[(&str, f64)] = &[
    ("v0_mps", 30.0),
    ("time_headway_s", 1.3),
    ("a_mps2", 1.2),
    ("b_mps2", 1.8),
    ("s0_m", 2.5),
    ("tau_s", 0.63),
];

fn idm_model() -> String {
    r#"{"type": "idm", "v0_mps": 30.0, "time_headway_s": 1.3, "a_mps2": 1.2, "b_mps2": 1.8,
        "s0_m": 2.5, "tau_s": 0.63}"#
        .to_string()
}

#[test]
fn idm_with_delay_comes_back_noise_free() {
    let record = synthetic_record(&scenario(&idm_model(), 14.0, RICH_LEADER, 220.0), 0.0, 0);
    let fit = fit(ModelKind::Idm, &record, 1);
    assert!(fit.errors.spacing_rmse_m < 1e-3, "{:?}", fit.errors);
    assert_recovered(&fit, IDM_TRUTH, 1e-3);
}

#[test]
fn fvdm_with_delay_comes_back_noise_free() {
    let model = r#"{"type": "fvdm", "alpha_per_s": 0.6, "beta_per_s": 0.4, "tau_s": 0.47}"#;
    let record = synthetic_record(&scenario(model, 14.0, RICH_LEADER, 220.0), 0.0, 0);
    let fit = fit(ModelKind::Fvdm, &record, 1);
    assert!(fit.errors.spacing_rmse_m < 1e-3, "{:?}", fit.errors);
    // The scenario's optimal-velocity curve is the default one, eq. 41.
    let truth = [
        ("alpha_per_s", 0.6),
        ("beta_per_s", 0.4),
        ("tau_s", 0.47),
        ("v_max_mps", 16.8),
        ("h_c_m", 25.0),
    ];
    assert_recovered(&fit, &truth, 1e-3);
}

#[test]
fn linear_law_with_delay_comes_back_noise_free() {
    // h* = 30 m at v* = 14 m/s, λ2 = 1.1 s: λ3 = 30 − 1.1 · 14 = 14.6 m.
    let model = r#"{"type": "linear", "k1": 0.12, "k2": 0.0, "k3": 0.45, "lambda2_s": 1.1,
                    "tau_s": 0.36, "spacing_m": 30.0}"#;
    let record = synthetic_record(&scenario(model, 14.0, RICH_LEADER, 220.0), 0.0, 0);
    let fit = fit(ModelKind::Linear, &record, 1);
    assert!(fit.errors.spacing_rmse_m < 1e-3, "{:?}", fit.errors);
    let truth = [
        ("k1", 0.12),
        ("k3", 0.45),
        ("lambda2_s", 1.1),
        ("lambda3_m", 14.6),
        ("tau_s", 0.36),
    ];
    assert_recovered(&fit, &truth, 1e-3);
}

#[test]
fn with_gap_noise_the_truth_is_inside_the_intervals() {
    let record = synthetic_record(&scenario(&idm_model(), 14.0, RICH_LEADER, 220.0), 0.2, 5);
    let fit = fit(ModelKind::Idm, &record, 1);
    for &(name, t) in IDM_TRUTH {
        let (_, iv) = fit.intervals.iter().find(|(n, _)| *n == name).unwrap();
        assert!(
            iv.lo <= t && t <= iv.hi,
            "{name}: truth {t} outside [{}, {}] (fitted {})",
            iv.lo,
            iv.hi,
            fit.value(name).unwrap()
        );
    }
    // The noise is white: the fit's residual is about it, and the record pins every
    // parameter of this rich leader.
    assert!(
        (fit.errors.spacing_rmse_m - 0.2).abs() < 0.02,
        "{:?}",
        fit.errors
    );
    assert!(fit.identifiable(), "{:?}", fit.intervals);
}

#[test]
fn a_record_that_never_reaches_free_flow_leaves_v0_unidentified() {
    let slow = r#"[{"type": "sine", "amplitude_mps": 1.5, "omega_rad_s": 0.3, "start_s": 5.0}]"#;
    let record = synthetic_record(&scenario(&idm_model(), 6.0, slow, 150.0), 0.2, 9);
    let fit = fit(ModelKind::Idm, &record, 1);
    let (_, v0) = fit.intervals.iter().find(|(n, _)| *n == "v0_mps").unwrap();
    assert!(v0.not_identified.is_some(), "{v0:?}");
    assert!(!fit.identifiable());
}

/// To a millimetre, not to rounding: two of the leader's kinks (the ends of its recoveries)
/// fall between samples, where the record's linear speed cuts the corner.
#[test]
fn the_true_parameters_reproduce_what_the_simulation_core_made() {
    let model = r#"{"type": "linear", "k1": 0.12, "k2": 0.0, "k3": 0.45, "lambda2_s": 1.1,
                    "tau_s": 0.36, "spacing_m": 30.0}"#;
    let record = synthetic_record(&scenario(model, 14.0, RICH_LEADER, 220.0), 0.0, 0);
    let driver =
        ModelKind::Linear.driver(&[0.12, 0.0, 0.45, 1.1, 14.6, 0.36], record.leader_length_m);
    let e = stopgo_calibrate::objective::errors(&driver, &record, SUBSTEPS);
    assert!(e.spacing_rmse_m < 1e-3, "{e:?}");
    let record = synthetic_record(&scenario(&idm_model(), 14.0, RICH_LEADER, 220.0), 0.0, 0);
    let truth: Vec<f64> = [30.0, 1.3, 1.2, 1.8, 2.5, 4.0, 0.63].to_vec();
    let e = stopgo_calibrate::objective::errors(
        &ModelKind::Idm.driver(&truth, record.leader_length_m),
        &record,
        SUBSTEPS,
    );
    assert!(e.spacing_rmse_m < 1e-3, "{e:?}");
}
