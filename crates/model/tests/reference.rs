//! Against `reference/tf_points.json` (independent Python/sympy implementation of
//! docs/model.md): V, V', V'' at 8 spacings, both equilibria, the FVDM linearisation (decision B1)
//! of every parameter set, and the CAV gain sets.

use serde_json::Value;
use stopgo_model::{
    population_rng, CarFollowing, FvdmSpec, LinearCavSpec, ModelSpec, OptimalVelocity, ParamSpec,
    SampleContext, SplitDelayGains, TauSpec,
};

fn tf_points() -> Value {
    stopgo_testdata::reference("tf_points.json")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// |a − b| ≤ 1e-12 · max(1, |b|): plain arithmetic, agreement to rounding.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn optimal_velocity_values_and_derivatives() {
    let r = tf_points();
    let ov = OptimalVelocity::default();
    let points = r["ov"].as_array().expect("ov[]");
    assert_eq!(points.len(), 8);
    let mut worst = 0.0_f64;
    for p in points {
        let h = num(p, "h");
        for (got, want) in [
            (ov.v(h), num(p, "V")),
            (ov.dv_dh(h), num(p, "Vp")),
            (ov.d2v_dh2(h), num(p, "Vpp")),
        ] {
            assert!(close(got, want), "h = {h}: {got} vs {want}");
            worst = worst.max((got - want).abs());
        }
    }
    eprintln!("V, V', V'': worst absolute error {worst:e}");
}

#[test]
fn equilibria_at_30_and_45_mph() {
    let r = tf_points();
    let ov = OptimalVelocity::default();
    for e in r["equilibria"].as_array().expect("equilibria[]") {
        let v = num(e, "v");
        let h = ov.inverse(v).expect("inside the range");
        assert!(close(h, num(e, "h_eq_nominal")), "h*({v}) = {h}");
        assert!(close(ov.dv_dh(h), num(e, "Vp_at_h_eq")), "V'(h*({v}))");
        // The CAV's policy spacing 1.125 v + 2 (lambda defaults).
        assert!(close(1.125 * v + 2.0, num(e, "cav_h_eq_1p125v_plus_2")));
    }
}

#[test]
fn fvdm_linearisation_matches_every_reference_driver() {
    let r = tf_points();
    let ov = OptimalVelocity::default();
    let mut checked = 0;
    for d in r["hdv"].as_array().expect("hdv[]") {
        if d["form"] != "fvdm_linearisation_lam2_0" {
            continue;
        }
        // Sample the driver as a scenario would: its h* given as spacing_m at the paper's v*
        // (A1 makes the gains independent of v*; both reference speeds are tried).
        for v_star in [20.1168, 13.4112] {
            let spec = FvdmSpec {
                alpha_per_s: ParamSpec::Number(num(d, "alpha")),
                beta_per_s: ParamSpec::Number(num(d, "beta")),
                tau_s: TauSpec::from(num(d, "tau")),
                spacing_m: Some(ParamSpec::Number(num(d, "h_eq"))),
            };
            let ctx = SampleContext {
                ov,
                v_star_mps: v_star,
                length_m: 5.0,
                first_leader_length_m: 5.0,
            };
            let p = spec.sample(1, &mut population_rng(0), &ctx).expect("valid")[0];
            let g = p.linearise(&ov, v_star).expect("in range").gains;
            let name = d["name"].as_str().unwrap_or("?");
            assert!(
                close(g.k1, num(d, "k1")),
                "{name}: k1 {} vs {}",
                g.k1,
                num(d, "k1")
            );
            assert!(close(g.k2, num(d, "k2")), "{name}: k2");
            assert!(close(g.k3, num(d, "k3")), "{name}: k3");
            assert!(close(g.k_total(), num(d, "K")), "{name}: K");
            assert_eq!(g.lambda2_s, num(d, "lam2"));
            assert_eq!(g.tau_s, num(d, "tau"));
        }
        checked += 1;
    }
    assert_eq!(checked, 8, "eight B1 parameter sets");
}

#[test]
fn cav_gain_sets_linearise_to_themselves() {
    let r = tf_points();
    let ov = OptimalVelocity::default();
    let cavs = r["cav"].as_array().expect("cav[]");
    assert_eq!(cavs.len(), 7);
    for c in cavs {
        let spec = LinearCavSpec {
            k1: ParamSpec::Number(num(c, "k1")),
            k2: ParamSpec::Number(num(c, "k2")),
            k3: ParamSpec::Number(num(c, "k3")),
            lambda2_s: ParamSpec::Number(num(c, "lam2")),
            lambda3_m: Some(ParamSpec::Number(7.0)),
            comm_delay_s: ParamSpec::Number(0.0),
        };
        let ctx = SampleContext {
            ov,
            v_star_mps: 20.1168,
            length_m: 5.0,
            first_leader_length_m: 5.0,
        };
        let p = spec.sample(1, &mut population_rng(0), &ctx).expect("valid")[0];
        let g = p
            .linearise(&ov, 20.1168)
            .and_then(SplitDelayGains::single_delay)
            .expect("no delay");
        assert!(close(g.k_total(), num(c, "KA")), "K_A of {c}");
        // Eq. 39's left side, K_A² − k3² − 2 k1 (feasibility is freq's job; the gains are ours).
        let lhs = g.k_total().powi(2) - g.k3 * g.k3 - 2.0 * g.k1;
        assert!(close(lhs, num(c, "eq39_lhs")), "eq. 39 lhs of {c}");
    }
}
