//! Every model, through the [`CarFollowing`] trait alone: its linearisation against central
//! finite differences of its own nonlinear acceleration, about its equilibrium (docs/model.md §4),
//! where the acceleration must be zero. The gains map to partial derivatives as
//!
//! ```text
//! ∂a/∂h = k1,   ∂a/∂v_{i−1} = k3,   ∂a/∂v_i = −(k2 + k3 + k1 λ2),   ∂a/∂a_{i−1} = ka
//! ```
//!
//! so λ2 and k2 are checked through their sum k2 + k1 λ2 (only that sum is determined).

use stopgo_model::{
    AccParams, CaccMultiParams, CaccParams, CarFollowing, CavController, CavRun, FvdmParams,
    HdvModel, HdvRun, IdmParams, InputDelays, LinearCavParams, LinearGains, LinearHdvParams,
    ModelError, Observation, OptimalVelocity, OvmParams, RunVisitor, SteadyStates,
};

const LEADER_LENGTH_M: f64 = 5.0;

/// Partial derivatives by central differences at the observation `at`.
struct Partials {
    d_spacing: f64,
    d_leader_speed: f64,
    d_own_speed: f64,
    d_leader_accel: f64,
}

fn partials(accel: impl Fn(Observation) -> f64, at: Observation) -> Partials {
    // Steps ~1e-5 of the variable's scale: truncation ~1e-10, rounding ~1e-11.
    let e_h = 1e-4;
    let e_v = 1e-5;
    let obs = |dh: f64, dv_own: f64, dv_lead: f64, da: f64| {
        Observation::new(
            at.spacing_m + dh,
            LEADER_LENGTH_M,
            at.speed_mps + dv_own,
            at.dv_mps + dv_lead - dv_own,
            at.leader_accel_mps2 + da,
        )
    };
    let cd =
        |plus: Observation, minus: Observation, e: f64| (accel(plus) - accel(minus)) / (2.0 * e);
    Partials {
        d_spacing: cd(obs(e_h, 0.0, 0.0, 0.0), obs(-e_h, 0.0, 0.0, 0.0), e_h),
        d_leader_speed: cd(obs(0.0, 0.0, e_v, 0.0), obs(0.0, 0.0, -e_v, 0.0), e_v),
        d_own_speed: cd(obs(0.0, e_v, 0.0, 0.0), obs(0.0, -e_v, 0.0, 0.0), e_v),
        d_leader_accel: cd(obs(0.0, 0.0, 0.0, e_v), obs(0.0, 0.0, 0.0, -e_v), e_v),
    }
}

/// Relative 1e-6 with an absolute floor for zero gains; returns the worst relative error.
fn assert_gains_match(name: &str, g: &LinearGains, p: &Partials) -> f64 {
    let pairs = [
        ("k1", g.k1, p.d_spacing),
        ("k3", g.k3, p.d_leader_speed),
        ("-(k2+k3+k1 λ2)", -g.k_total(), p.d_own_speed),
        ("ka", g.ka, p.d_leader_accel),
    ];
    let mut worst = 0.0_f64;
    for (what, analytic, fd) in pairs {
        let err = (analytic - fd).abs();
        assert!(
            err <= 1e-6 * analytic.abs() + 1e-9,
            "{name}: {what} analytic {analytic} vs finite difference {fd}"
        );
        if analytic != 0.0 {
            worst = worst.max(err / analytic.abs());
        }
    }
    eprintln!("{name}: worst relative error {worst:.1e}");
    worst
}

/// The observation of a vehicle in equilibrium at `v` with spacing `h` as it sees it: the
/// predecessor's data `θp − θo` older than its own, so `v (θp − θo)` less spacing.
fn equilibrium_obs(h: f64, v: f64, delays: InputDelays) -> Observation {
    Observation::new(
        h - v * (delays.predecessor_s - delays.own_s),
        LEADER_LENGTH_M,
        v,
        0.0,
        0.0,
    )
}

const V_STAR: f64 = 20.1168;

/// What one model must satisfy at its equilibrium at `speed_mps`, through [`CarFollowing`]
/// alone: zero acceleration at the equilibrium spacing, gains equal to finite differences of
/// the acceleration (or the given error), the gains' delays those of the inputs, steady states
/// that contain the equilibrium, the inputs it reads declared, and a vectorised acceleration
/// with the plain one's bits.
struct Check<'a> {
    name: &'a str,
    ov: &'a OptimalVelocity,
    speed_mps: f64,
    /// The linearisation must fail with this instead.
    refusal: Option<ModelError>,
}

impl RunVisitor for Check<'_> {
    type Output = ();

    fn visit<M: CarFollowing>(self, run: &[M]) {
        let Check {
            name,
            ov,
            speed_mps: v,
            refusal,
        } = self;
        let m = &run[0];
        let delays = m.input_delays();
        let h = m.equilibrium_spacing_m(ov, v).expect("equilibrium");
        let at = equilibrium_obs(h, v, delays);
        let accel = |o: Observation| m.accel_mps2(ov, o);
        assert!(accel(at).abs() < 1e-12, "{name} at rest at v = {v}");

        match (m.linearise(ov, v), refusal) {
            (Ok(split), None) => {
                assert_eq!(split.gains.tau_s, delays.own_s, "{name}: own delay");
                assert_eq!(
                    split.predecessor_delay_s, delays.predecessor_s,
                    "{name}: predecessor's delay"
                );
                assert_gains_match(name, &split.gains, &partials(accel, at));
            }
            (Err(e), Some(refusal)) => assert_eq!(e, refusal, "{name}"),
            (got, want) => panic!("{name}: linearisation {got:?}, expected refusal {want:?}"),
        }

        match m.steady_states(ov) {
            SteadyStates::Curve(c) => {
                let (lo, hi) = c.speed_range_mps;
                assert!(lo <= v && v < hi, "{name}: v = {v} outside {lo}..{hi}");
                assert_eq!(c.spacing_m(v), Ok(h), "{name}: the curve's spacing");
            }
            SteadyStates::AnySpacing { speed_mps } => {
                assert!(
                    speed_mps.is_none_or(|s| s == v),
                    "{name}: only at {speed_mps:?}"
                )
            }
        }

        // The runner supplies the predecessor's acceleration and the speed n ahead only to a
        // model that says it reads them.
        let leader_accel = Observation {
            leader_accel_mps2: at.leader_accel_mps2 + 1.0,
            ..at
        };
        if accel(leader_accel) != accel(at) {
            assert!(M::READS_LEADER_ACCEL, "{name} reads a_(i-1) unannounced");
        }
        if accel(at.with_speed_n_ahead(at.speed_n_ahead_mps + 1.0)) != accel(at) {
            assert!(m.predecessors() > 1, "{name} reads v_(i-n) unannounced");
        }
        // The vectorised loop gathers neither the predecessor's acceleration nor speeds
        // further ahead: a model that reads them must not take it.
        let vectorises = M::vectorises(run);
        if M::READS_LEADER_ACCEL || m.predecessors() > 1 {
            assert!(!vectorises, "{name} must be evaluated in order");
        }
        if vectorises {
            for dh in [-20.0, -3.0, 0.0, 0.7, 15.0] {
                for dv in [-v - 2.0, -1.5, 0.0, 0.3, 6.0] {
                    for ddv in [-4.0, 0.0, 2.5] {
                        let o =
                            Observation::new(at.spacing_m + dh, LEADER_LENGTH_M, v + dv, ddv, 0.0);
                        assert_eq!(
                            m.accel_mps2_vectorised(ov, o).to_bits(),
                            accel(o).to_bits(),
                            "{name}: vectorised at {o:?}"
                        );
                    }
                }
            }
        }
    }
}

/// Every name of `names` is among the `checked` ones: a model added to the list without a case
/// here fails.
fn assert_every_model_checked(names: &[&str], checked: &[&str]) {
    for name in names {
        assert!(checked.contains(name), "model {name} has no case here");
    }
}

#[test]
fn human_models_match_finite_differences() {
    let ov = OptimalVelocity::default();
    let fvdm = FvdmParams {
        alpha_per_s: 0.04,
        beta_per_s: 0.185,
        tau_s: 1.0,
        shift_mps: V_STAR - ov.v(30.125),
    };
    let ovm = OvmParams {
        alpha_per_s: 0.6,
        tau_s: 0.3,
        shift_mps: -0.7,
    };
    let idm = IdmParams {
        v0_mps: 30.0,
        time_headway_s: 1.0,
        a_mps2: 1.0,
        b_mps2: 1.5,
        s0_m: 2.0,
        delta: 4.0,
        tau_s: 0.8,
        leader_length_m: LEADER_LENGTH_M,
    };
    let idm_delta3 = IdmParams {
        delta: 3.0,
        s0_m: 1.0,
        time_headway_s: 1.6,
        ..idm
    };
    let linear = LinearHdvParams {
        k1: 0.05,
        k2: 0.04,
        k3: 0.2,
        lambda2_s: 0.7,
        tau_s: 1.0,
        spacing_m: 30.0,
        v_star_mps: V_STAR,
    };
    let models = [
        ("fvdm", HdvModel::Fvdm(fvdm)),
        ("ovm", HdvModel::Ovm(ovm)),
        ("idm", HdvModel::Idm(idm)),
        ("idm δ=3", HdvModel::Idm(idm_delta3)),
        ("linear hdv", HdvModel::Linear(linear)),
    ];
    for (name, m) in models {
        // About equilibria at the paper's speed and at a second one.
        for v in [V_STAR, 12.0] {
            let check = Check {
                name,
                ov: &ov,
                speed_mps: v,
                refusal: None,
            };
            HdvRun::new(m).visit(0..1, check);
        }
    }
    let checked: Vec<&str> = models.iter().map(|(_, m)| m.name()).collect();
    assert_every_model_checked(HdvModel::NAMES, &checked);
}

#[test]
fn cav_controllers_match_finite_differences() {
    let ov = OptimalVelocity::default();
    let acc = AccParams {
        kv: 0.4,
        kp: 0.1,
        lambda1: 0.01,
        lambda2_s: 1.125,
        lambda3_m: 7.0,
        comm_delay_s: 0.0,
    };
    let cacc = CaccParams { acc, ka: 0.5 };
    let linear = LinearCavParams {
        k1: 0.2,
        k2: 1.0,
        k3: 0.5,
        lambda2_s: 1.125,
        lambda3_m: 7.0,
        v_star_mps: V_STAR,
        comm_delay_s: 0.0,
    };
    let controllers = [
        ("cav linear", CavController::Linear(linear), None),
        (
            "cav linear with comm delay",
            CavController::Linear(LinearCavParams {
                k2: 0.0,
                comm_delay_s: 0.3,
                ..linear
            }),
            None,
        ),
        ("acc", CavController::Acc(acc), None),
        ("cacc", CavController::Cacc(cacc), None),
        (
            "cacc_multi n=1",
            CavController::CaccMulti(CaccMultiParams {
                cacc,
                predecessors: 1,
            }),
            None,
        ),
        (
            "cacc_multi n=3",
            CavController::CaccMulti(CaccMultiParams {
                cacc,
                predecessors: 3,
            }),
            Some(ModelError::MultiPredecessor { predecessors: 3 }),
        ),
        (
            "acc with comm delay",
            CavController::Acc(AccParams {
                comm_delay_s: 0.2,
                ..acc
            }),
            None,
        ),
    ];
    for (name, c, refusal) in &controllers {
        for v in [V_STAR, 12.0] {
            let check = Check {
                name,
                ov: &ov,
                speed_mps: v,
                refusal: refusal.clone(),
            };
            CavRun::new(*c).visit(0..1, check);
        }
    }
    let checked: Vec<&str> = controllers.iter().map(|(_, c, _)| c.name()).collect();
    assert_every_model_checked(CavController::NAMES, &checked);
}

#[test]
fn paper_default_point_gains() {
    // The numbers the report quotes, recomputed by hand here.
    let ov = OptimalVelocity::default();
    // FVDM: k1 = 0.04 · V'(30.125) = 0.04 · 1.196848834867331
    let fvdm = FvdmParams {
        alpha_per_s: 0.04,
        beta_per_s: 0.185,
        tau_s: 1.0,
        shift_mps: V_STAR - ov.v(30.125),
    };
    let g = fvdm.linearise(&ov, V_STAR).unwrap().gains;
    assert!((g.k1 - 0.04787395339469324).abs() < 1e-12);
    // IDM (a=1, b=1.5, T=1, s0=2, δ=4, v0=30) at v* = 20.1168:
    // s* = 22.1168; (v/v0)^4 = 0.6705600^4 = 0.20218…; s_e = 22.1168/sqrt(1 − 0.20218…)
    let idm = IdmParams {
        v0_mps: 30.0,
        time_headway_s: 1.0,
        a_mps2: 1.0,
        b_mps2: 1.5,
        s0_m: 2.0,
        delta: 4.0,
        tau_s: 0.0,
        leader_length_m: 5.0,
    };
    let r4 = (V_STAR / 30.0_f64).powi(4);
    let s_star = 2.0 + V_STAR;
    let s_e = s_star / (1.0 - r4).sqrt();
    let g = idm.linearise(&ov, V_STAR).unwrap().gains;
    assert!((g.k1 - 2.0 * s_star * s_star / s_e.powi(3)).abs() < 1e-15);
    assert!((g.k3 - s_star * V_STAR / (s_e * s_e * 1.5_f64.sqrt())).abs() < 1e-15);
    assert!(
        (g.k2 - (4.0 / 30.0 * (V_STAR / 30.0).powi(3) + 2.0 * s_star / (s_e * s_e))).abs() < 1e-15
    );
    eprintln!("IDM at v* = {V_STAR}: s_e = {s_e} m, gains {g:?}");
}

mod random_parameters {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn idm_gains_match_finite_differences(
            v0 in 15.0..40.0_f64,
            t in 0.5..2.5_f64,
            a in 0.3..3.0_f64,
            b in 0.5..4.0_f64,
            s0 in 0.5..4.0_f64,
            delta in 1.0..6.0_f64,
            frac in 0.05..0.9_f64,
        ) {
            let p = IdmParams {
                v0_mps: v0, time_headway_s: t, a_mps2: a, b_mps2: b, s0_m: s0, delta,
                tau_s: 0.4, leader_length_m: LEADER_LENGTH_M,
            };
            let v = frac * v0;
            let ov = OptimalVelocity::default();
            let h = p.equilibrium_spacing_m(&ov, v).unwrap();
            let at = equilibrium_obs(h, v, p.input_delays());
            prop_assert!(p.accel_mps2(&ov, at).abs() < 1e-12);
            let g = p.linearise(&ov, v).unwrap().gains;
            assert_gains_match("idm", &g, &partials(|o| p.accel_mps2(&ov, o), at));
        }

        #[test]
        fn fvdm_gains_match_finite_differences(
            alpha in 0.01..1.0_f64,
            beta in 0.0..1.0_f64,
            h_star in 12.0..45.0_f64,
            v in 5.0..28.0_f64,
        ) {
            let ov = OptimalVelocity::default();
            // Shift so the driver's curve passes through (h*, v).
            let p = FvdmParams { alpha_per_s: alpha, beta_per_s: beta, tau_s: 1.0, shift_mps: v - ov.v(h_star) };
            let h = p.equilibrium_spacing_m(&ov, v).unwrap();
            prop_assert!((h - h_star).abs() < 1e-9 * h_star);
            let at = equilibrium_obs(h, v, p.input_delays());
            let g = p.linearise(&ov, v).unwrap().gains;
            assert_gains_match("fvdm", &g, &partials(|o| p.accel_mps2(&ov, o), at));
        }

        #[test]
        fn cacc_gains_match_finite_differences(
            kv in 0.0..2.0_f64,
            kp in 0.01..1.0_f64,
            lambda1 in 0.0..0.2_f64,
            lambda2 in 0.0..2.0_f64,
            ka in 0.0..1.0_f64,
            theta in 0.0..0.5_f64,
            v in 0.0..35.0_f64,
        ) {
            let c = CaccParams {
                acc: AccParams { kv, kp, lambda1, lambda2_s: lambda2, lambda3_m: 7.0, comm_delay_s: theta },
                ka,
            };
            let ov = OptimalVelocity::default();
            let h = c.equilibrium_spacing_m(&ov, v).unwrap();
            let at = equilibrium_obs(h, v, c.input_delays());
            prop_assert!((at.spacing_m - (h - v * theta)).abs() <= 1e-12 * h);
            prop_assert!(c.accel_mps2(&ov, at).abs() < 1e-12);
            let split = c.linearise(&ov, v).unwrap();
            prop_assert_eq!(split.predecessor_delay_s, theta);
            assert_gains_match("cacc", &split.gains, &partials(|o| c.accel_mps2(&ov, o), at));
        }
    }
}
