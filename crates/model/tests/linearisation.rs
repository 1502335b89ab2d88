//! Every model's linearisation against central finite differences of its own nonlinear
//! acceleration, about its equilibrium (MODEL.md §4). The gains map to partial derivatives as
//!
//! ```text
//! ∂a/∂h = k1,   ∂a/∂v_{i−1} = k3,   ∂a/∂v_i = −(k2 + k3 + k1 λ2),   ∂a/∂a_{i−1} = ka
//! ```
//!
//! so λ2 and k2 are checked through their sum k2 + k1 λ2 (only that sum is determined).

use stopgo_model::{
    AccParams, CaccMultiParams, CaccParams, CavController, FvdmParams, HdvModel, IdmParams,
    LinearCavParams, LinearGains, LinearHdvParams, Observation, OptimalVelocity, OvmParams,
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

/// The observation of a vehicle in equilibrium at `v` with spacing `h` as it sees it.
fn equilibrium_obs(h: f64, v: f64) -> Observation {
    Observation::new(h, LEADER_LENGTH_M, v, 0.0, 0.0)
}

const V_STAR: f64 = 20.1168;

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
            let h = m.equilibrium_spacing_m(&ov, v).expect("equilibrium");
            let at = equilibrium_obs(h, v);
            assert!(
                m.accel_mps2(&ov, at).abs() < 1e-12,
                "{name} at rest at v = {v}"
            );
            let g = m.linearise(&ov, v).expect("linearisable");
            assert_eq!(g.tau_s, m.tau_s());
            assert_gains_match(name, &g, &partials(|o| m.accel_mps2(&ov, o), at));
        }
    }
}

#[test]
fn cav_controllers_match_finite_differences() {
    let acc = AccParams {
        kv: 0.4,
        kp: 0.1,
        lambda1: 0.01,
        lambda2_s: 1.125,
        lambda3_m: 2.0,
        comm_delay_s: 0.0,
    };
    let cacc = CaccParams { acc, ka: 0.5 };
    let controllers = [
        (
            "cav linear",
            CavController::Linear(LinearCavParams {
                k1: 0.2,
                k2: 1.0,
                k3: 0.5,
                lambda2_s: 1.125,
                lambda3_m: 2.0,
                v_star_mps: V_STAR,
                comm_delay_s: 0.0,
            }),
        ),
        ("acc", CavController::Acc(acc)),
        ("cacc", CavController::Cacc(cacc)),
        (
            "cacc_multi n=1",
            CavController::CaccMulti(CaccMultiParams {
                cacc,
                predecessors: 1,
            }),
        ),
        (
            "acc with comm delay",
            CavController::Acc(AccParams {
                comm_delay_s: 0.2,
                ..acc
            }),
        ),
    ];
    for (name, c) in controllers {
        for v in [V_STAR, 12.0] {
            let h = c.equilibrium_spacing_m(v).expect("equilibrium");
            // What it sees in steady motion: the predecessor θ late, i.e. v θ less spacing.
            let at = equilibrium_obs(h - v * c.comm_delay_s(), v);
            let speed_n_ahead = at.leader_speed_mps();
            let accel = |o: Observation| c.accel_mps2(o, speed_n_ahead + (o.dv_mps - at.dv_mps));
            assert!(accel(at).abs() < 1e-12, "{name} at rest at v = {v}");
            let split = c.linearise_split(v).expect("single predecessor");
            assert_eq!(split.gains.tau_s, 0.0, "own inputs current");
            assert_eq!(split.predecessor_delay_s, c.comm_delay_s());
            assert_gains_match(name, &split.gains, &partials(accel, at));
        }
    }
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
    let g = fvdm.linearise(&ov, V_STAR).unwrap();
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
    let g = idm.linearise(V_STAR).unwrap();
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
            let h = p.equilibrium_spacing_m(v).unwrap();
            let at = equilibrium_obs(h, v);
            prop_assert!(p.accel_mps2(at).abs() < 1e-12);
            assert_gains_match("idm", &p.linearise(v).unwrap(), &partials(|o| p.accel_mps2(o), at));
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
            let at = equilibrium_obs(h, v);
            assert_gains_match("fvdm", &p.linearise(&ov, v).unwrap(), &partials(|o| p.accel_mps2(&ov, o), at));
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
                acc: AccParams { kv, kp, lambda1, lambda2_s: lambda2, lambda3_m: 2.0, comm_delay_s: theta },
                ka,
            };
            let h = c.equilibrium_spacing_m(v).unwrap();
            let at = equilibrium_obs(h - v * theta, v);
            prop_assert!(c.accel_mps2(at).abs() < 1e-12);
            let split = c.linearise_split(v);
            prop_assert_eq!(split.predecessor_delay_s, theta);
            assert_gains_match("cacc", &split.gains, &partials(|o| c.accel_mps2(o), at));
        }
    }
}
