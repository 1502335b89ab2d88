//! Ring equilibria (docs/model.md §1): Σ h_i*(v) = L against closed forms, and the reasons given
//! when no equilibrium exists.

use stopgo_model::{
    population_rng, ring_equilibrium, CarFollowing, CavController, FvdmParams, FvdmSpec, HdvModel,
    IdmParams, LinearCavParams, LinearHdvParams, ModelSpec, NormalSpec, Observation,
    OptimalVelocity, ParamSpec, RingError, SampleContext, SteadyStates, TauSpec,
};

fn fvdm(shift_mps: f64) -> HdvModel {
    HdvModel::Fvdm(FvdmParams {
        alpha_per_s: 0.04,
        beta_per_s: 0.185,
        tau_s: 1.0,
        shift_mps,
    })
}

fn idm(v0_mps: f64) -> HdvModel {
    HdvModel::Idm(IdmParams {
        v0_mps,
        time_headway_s: 1.0,
        a_mps2: 1.0,
        b_mps2: 1.5,
        s0_m: 2.0,
        delta: 4.0,
        tau_s: 0.0,
        leader_length_m: 5.0,
    })
}

#[test]
fn homogeneous_ov_ring_moves_at_v_of_the_mean_spacing() {
    let ov = OptimalVelocity::default();
    let states: Vec<SteadyStates> = (0..20).map(|_| fvdm(0.0).steady_states(&ov)).collect();
    // 20 vehicles on 600 m: h = 30 each, v = V(30).
    let eq = ring_equilibrium(&states, 600.0).unwrap();
    assert!(
        (eq.speed_mps - ov.v(30.0)).abs() < 1e-11,
        "{}",
        eq.speed_mps
    );
    assert!(eq.spacings_m.iter().all(|h| (h - 30.0).abs() < 1e-9));
}

#[test]
fn heterogeneous_ring_of_the_sampled_length_moves_at_the_reference_speed() {
    let ov = OptimalVelocity::default();
    let v_star = 20.1168;
    let spec = FvdmSpec {
        alpha_per_s: ParamSpec::Number(0.04),
        beta_per_s: ParamSpec::Number(0.185),
        tau_s: TauSpec::COverAlpha { c_over_alpha: 0.04 },
        spacing_m: Some(ParamSpec::Normal {
            normal: NormalSpec {
                mean: 30.125,
                sd: 3.0,
                min: Some(10.0),
                max: None,
            },
        }),
    };
    let ctx = SampleContext {
        ov,
        v_star_mps: v_star,
        length_m: 5.0,
        first_leader_length_m: 5.0,
    };
    let drivers = spec.sample(30, &mut population_rng(3), &ctx).unwrap();
    // The sampled h_i* are V_i⁻¹(v*): a ring of exactly their sum closes at v*.
    let h_star: Vec<f64> = drivers
        .iter()
        .map(|d| d.equilibrium_spacing_m(&ov, v_star).unwrap())
        .collect();
    let states: Vec<SteadyStates> = drivers.iter().map(|d| d.steady_states(&ov)).collect();
    let eq = ring_equilibrium(&states, h_star.iter().sum()).unwrap();
    assert!((eq.speed_mps - v_star).abs() < 1e-11, "{}", eq.speed_mps);
    // A longer ring: faster, the spacings close it, and every driver is at rest.
    let length = h_star.iter().sum::<f64>() + 40.0;
    let eq = ring_equilibrium(&states, length).unwrap();
    assert!(eq.speed_mps > v_star);
    assert!((eq.spacings_m.iter().sum::<f64>() - length).abs() < 1e-9);
    for (d, h) in drivers.iter().zip(&eq.spacings_m) {
        let seen = Observation::new(*h, 5.0, eq.speed_mps, 0.0, 0.0);
        assert!(d.accel_mps2(&ov, seen).abs() < 1e-11);
    }
}

#[test]
fn idm_ring_matches_the_closed_form_gap() {
    // s_e(15) = (2 + 15) / sqrt(1 − (15/30)^4) = 17 / sqrt(0.9375); spacing + 5 m.
    let s_e = 17.0 / 0.9375_f64.sqrt();
    let states: Vec<SteadyStates> = (0..10)
        .map(|_| idm(30.0).steady_states(&OptimalVelocity::default()))
        .collect();
    let eq = ring_equilibrium(&states, 10.0 * (s_e + 5.0)).unwrap();
    assert!((eq.speed_mps - 15.0).abs() < 1e-11, "{}", eq.speed_mps);
    // At a jam-tight ring the speed is 0: 10 × (2 + 5) m.
    let eq = ring_equilibrium(&states, 70.0).unwrap();
    assert_eq!(eq.speed_mps, 0.0);
}

#[test]
fn cav_without_spacing_feedback_pins_the_speed_and_takes_the_rest() {
    let ov = OptimalVelocity::default();
    let v_star = 20.1168;
    let cav = CavController::Linear(LinearCavParams {
        k1: 0.0,
        k2: 1.0,
        k3: 0.5,
        lambda2_s: 1.125,
        lambda3_m: 7.0,
        v_star_mps: v_star,
        comm_delay_s: 0.0,
    });
    let mut states = vec![cav.steady_states(&ov)];
    states.extend((0..5).map(|_| fvdm(0.0).steady_states(&ov)));
    let h = ov.inverse(v_star).unwrap();
    let eq = ring_equilibrium(&states, 5.0 * h + 40.0).unwrap();
    assert_eq!(eq.speed_mps, v_star);
    assert!((eq.spacings_m[0] - 40.0).abs() < 1e-9);
    // Too little room left for it.
    assert!(matches!(
        ring_equilibrium(&states, 5.0 * h - 1.0),
        Err(RingError::TooShort { .. })
    ));
}

#[test]
fn impossible_rings_say_why() {
    let ov = OptimalVelocity::default();
    let states: Vec<SteadyStates> = (0..20).map(|_| fvdm(0.0).steady_states(&ov)).collect();
    // At v = 0, V⁻¹(0) ≈ 7.03 m each: 140 m needed.
    let e = ring_equilibrium(&states, 120.0).unwrap_err();
    match e {
        RingError::TooShort {
            speed_mps,
            total_spacing_m,
            ..
        } => {
            assert_eq!(speed_mps, 0.0);
            assert!((total_spacing_m - 20.0 * ov.inverse(0.0).unwrap()).abs() < 1e-9);
        }
        other => panic!("{other}"),
    }
    // Constant-spacing linear drivers (k2 = λ2 = 0) never fill a long ring.
    let flat = HdvModel::Linear(LinearHdvParams {
        k1: 0.1,
        k2: 0.0,
        k3: 0.2,
        lambda2_s: 0.0,
        tau_s: 0.0,
        spacing_m: 30.0,
        v_star_mps: 20.0,
    });
    let e = ring_equilibrium(&[flat.steady_states(&ov), flat.steady_states(&ov)], 100.0);
    assert!(matches!(e, Err(RingError::TooLong { .. })));
    // A driver whose shifted curve starts above another's desired speed: no common speed.
    let e = ring_equilibrium(
        &[fvdm(15.0).steady_states(&ov), idm(10.0).steady_states(&ov)],
        100.0,
    );
    assert!(matches!(e, Err(RingError::NoCommonSpeed { .. })), "{e:?}");
}
