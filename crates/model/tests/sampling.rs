//! Population sampling: reproducibility, the documented recipe (re-implemented here from the
//! raw generator), statistics of 10 000 draws against the asked distributions, bounds, and the
//! typed errors that name the field.

use rand::RngCore;
use stopgo_model::{
    population_rng, CarFollowing, ChaCha8Rng, FvdmSpec, HdvModel, HdvModelSpec, IdmSpec,
    LinearHdvSpec, Location, LognormalSpec, ModelSpec, NormalSpec, OptimalVelocity, OvmSpec,
    ParamProblem, ParamSpec, Rule, SampleContext, TauSpec, UniformSpec,
};

const N: usize = 10_000;

fn ctx() -> SampleContext {
    SampleContext {
        ov: OptimalVelocity::default(),
        v_star_mps: 20.1168,
        length_m: 5.0,
        first_leader_length_m: 5.0,
    }
}

fn normal(mean: f64, sd: f64) -> ParamSpec {
    ParamSpec::Normal {
        normal: NormalSpec {
            mean,
            sd,
            min: None,
            max: None,
        },
    }
}

/// The paper's heterogeneous population with delay (docs/model.md §7).
fn paper_population() -> FvdmSpec {
    FvdmSpec {
        alpha_per_s: normal(0.04, 0.004),
        beta_per_s: normal(0.185, 0.018),
        tau_s: TauSpec::COverAlpha { c_over_alpha: 0.04 },
        spacing_m: Some(normal(30.125, 3.0)),
    }
}

fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Mean within 4 standard errors, sd within 4 of its standard errors (normal approximation).
fn assert_moments(name: &str, xs: &[f64], mean: f64, sd: f64) {
    let (m, s) = mean_sd(xs);
    let n = xs.len() as f64;
    let se_mean = sd / n.sqrt();
    let se_sd = sd / (2.0 * (n - 1.0)).sqrt();
    eprintln!("{name}: mean {m:.6} (want {mean}), sd {s:.6} (want {sd})");
    assert!(
        (m - mean).abs() < 4.0 * se_mean,
        "{name}: mean {m} vs {mean}"
    );
    assert!((s - sd).abs() < 4.0 * se_sd, "{name}: sd {s} vs {sd}");
}

#[test]
fn same_seed_same_population_other_seed_other_population() {
    let spec = HdvModelSpec::Fvdm(paper_population());
    let a = spec.sample(60, &mut population_rng(12345), &ctx()).unwrap();
    let b = spec.sample(60, &mut population_rng(12345), &ctx()).unwrap();
    let c = spec.sample(60, &mut population_rng(12346), &ctx()).unwrap();
    assert_eq!(a, b, "bit-identical for the same seed");
    assert_ne!(a, c);
    // Sampling two groups from one generator continues the stream: the second group differs
    // from a fresh start.
    let mut rng = population_rng(12345);
    let _first = spec.sample(60, &mut rng, &ctx()).unwrap();
    let second = spec.sample(60, &mut rng, &ctx()).unwrap();
    assert_ne!(a, second);
}

/// The recipe of `sampling`'s docs, written out again from `next_u64`.
fn recipe_uniform(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / 9_007_199_254_740_992.0
}

fn recipe_normal(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let p = 2.0 * recipe_uniform(rng) - 1.0;
        let q = 2.0 * recipe_uniform(rng) - 1.0;
        let s = p * p + q * q;
        if s < 1.0 && s > 0.0 {
            return p * (-2.0 * libm::log(s) / s).sqrt();
        }
    }
}

#[test]
fn population_follows_the_documented_order_and_recipe() {
    // α normal, β uniform, τ = c/α, h* lognormal: per vehicle in that order.
    let spec = FvdmSpec {
        alpha_per_s: normal(0.04, 0.004),
        beta_per_s: ParamSpec::Uniform {
            uniform: UniformSpec { min: 0.1, max: 0.3 },
        },
        tau_s: TauSpec::COverAlpha { c_over_alpha: 0.04 },
        spacing_m: Some(ParamSpec::Lognormal {
            lognormal: LognormalSpec {
                mu: 30.0_f64.ln(),
                sigma: 0.05,
            },
        }),
    };
    let got = spec.sample(25, &mut population_rng(7), &ctx()).unwrap();
    let ov = OptimalVelocity::default();
    let mut rng = population_rng(7);
    for p in got {
        let alpha = 0.04 + 0.004 * recipe_normal(&mut rng);
        // min + (max − min) · u, as documented ((0.3 − 0.1) is not the double 0.2).
        let beta = 0.1 + (0.3 - 0.1) * recipe_uniform(&mut rng);
        let h = libm::exp(30.0_f64.ln() + 0.05 * recipe_normal(&mut rng));
        assert_eq!(p.alpha_per_s, alpha);
        assert_eq!(p.beta_per_s, beta);
        assert_eq!(p.tau_s, 0.04 / alpha);
        assert_eq!(p.shift_mps, 20.1168 - ov.v(h));
    }
}

#[test]
fn paper_population_statistics() {
    let drivers = paper_population()
        .sample(N, &mut population_rng(2024), &ctx())
        .unwrap();
    let ov = OptimalVelocity::default();
    let alpha: Vec<f64> = drivers.iter().map(|d| d.alpha_per_s).collect();
    let beta: Vec<f64> = drivers.iter().map(|d| d.beta_per_s).collect();
    // Recover h_i* from the shift (A1): V(h*) = v* − shift.
    let h: Vec<f64> = drivers
        .iter()
        .map(|d| d.equilibrium_spacing_m(&ov, 20.1168).unwrap())
        .collect();
    assert_moments("alpha", &alpha, 0.04, 0.004);
    assert_moments("beta", &beta, 0.185, 0.018);
    assert_moments("h*", &h, 30.125, 3.0);
    for d in &drivers {
        assert_eq!(d.tau_s, 0.04 / d.alpha_per_s);
    }
}

#[test]
fn bounded_normal_stays_inside_with_the_truncated_moments() {
    // N(0, 1) truncated to [−1, 1]: mean 0, variance 1 − 2 φ(1) / (2Φ(1) − 1)
    // with φ(1) = 0.24197072451914337, 2Φ(1) − 1 = 0.6826894921370859 → sd 0.5395...
    let spec = ParamSpec::Normal {
        normal: NormalSpec {
            mean: 0.0,
            sd: 1.0,
            min: Some(-1.0),
            max: Some(1.0),
        },
    };
    let mut rng = population_rng(99);
    let xs: Vec<f64> = (0..N)
        .map(|j| spec.value("x", j, Rule::Finite, &mut rng).unwrap())
        .collect();
    assert!(xs.iter().all(|x| (-1.0..=1.0).contains(x)));
    let sd = (1.0 - 2.0 * 0.24197072451914337 / 0.6826894921370859_f64).sqrt();
    assert_moments("truncated normal", &xs, 0.0, sd);
}

#[test]
fn uniform_and_lognormal_statistics() {
    let uni = ParamSpec::Uniform {
        uniform: UniformSpec { min: 2.0, max: 5.0 },
    };
    let logn = ParamSpec::Lognormal {
        lognormal: LognormalSpec {
            mu: 0.5,
            sigma: 0.25,
        },
    };
    let mut rng = population_rng(5);
    let u: Vec<f64> = (0..N)
        .map(|j| uni.value("u", j, Rule::Finite, &mut rng).unwrap())
        .collect();
    assert!(u.iter().all(|x| (2.0..5.0).contains(x)));
    // Uniform on [2, 5]: mean 3.5, sd 3/sqrt(12)
    assert_moments("uniform", &u, 3.5, 3.0 / 12.0_f64.sqrt());
    let ln_x: Vec<f64> = (0..N)
        .map(|j| logn.value("l", j, Rule::Positive, &mut rng).unwrap().ln())
        .collect();
    assert_moments("ln lognormal", &ln_x, 0.5, 0.25);
}

fn err_of(spec: HdvModelSpec, count: usize) -> stopgo_model::ParamError {
    spec.sample(count, &mut population_rng(0), &ctx())
        .expect_err("must be refused")
}

#[test]
fn invalid_values_are_typed_errors_naming_the_field() {
    // List of the wrong length.
    let mut s = paper_population();
    s.beta_per_s = ParamSpec::List(vec![0.1, 0.2]);
    let e = err_of(HdvModelSpec::Fvdm(s), 3);
    assert_eq!(e.field, "beta_per_s");
    assert_eq!(
        e.problem,
        ParamProblem::ListLength {
            got: 2,
            expected: 3
        }
    );
    // Negative delay in a list: the item is named.
    let mut s = paper_population();
    s.tau_s = TauSpec::Value(ParamSpec::List(vec![1.0, -0.5, 1.0]));
    let e = err_of(HdvModelSpec::Fvdm(s), 3);
    assert_eq!((e.field, e.location), ("tau_s", Location::ListItem(1)));
    assert_eq!(e.to_string(), "tau_s[1]: -0.5 must be finite and ≥ 0");
    // α ≤ 0.
    let e = err_of(
        HdvModelSpec::Ovm(OvmSpec {
            alpha_per_s: ParamSpec::Number(0.0),
            tau_s: TauSpec::from(0.0),
            spacing_m: None,
        }),
        2,
    );
    assert_eq!(e.field, "alpha_per_s");
    // sd < 0, min > max.
    let mut s = paper_population();
    s.alpha_per_s = normal(0.04, -0.1);
    let e = err_of(HdvModelSpec::Fvdm(s), 2);
    assert!(matches!(e.problem, ParamProblem::BadDistribution(_)) && e.field == "alpha_per_s");
    let mut s = paper_population();
    s.spacing_m = Some(ParamSpec::Uniform {
        uniform: UniformSpec {
            min: 40.0,
            max: 30.0,
        },
    });
    assert_eq!(err_of(HdvModelSpec::Fvdm(s), 2).field, "spacing_m");
    // Hopeless bounds.
    let mut s = paper_population();
    s.alpha_per_s = ParamSpec::Normal {
        normal: NormalSpec {
            mean: 0.04,
            sd: 0.004,
            min: Some(1.0),
            max: Some(2.0),
        },
    };
    let e = err_of(HdvModelSpec::Fvdm(s), 2);
    assert!(matches!(e.problem, ParamProblem::HopelessBounds { .. }));
    assert_eq!(e.location, Location::Draw(0));
    // A spacing that overlaps the 5 m predecessor.
    let mut s = paper_population();
    s.spacing_m = Some(ParamSpec::List(vec![30.0, 4.0]));
    let e = err_of(HdvModelSpec::Fvdm(s), 2);
    assert_eq!((e.field, e.location), ("spacing_m", Location::ListItem(1)));
    assert!(matches!(e.problem, ParamProblem::Overlap { .. }));
    // IDM faster than its desired speed has no equilibrium.
    let idm: IdmSpec = serde_json::from_str(r#"{"v0_mps": 15.0}"#).unwrap();
    let e = err_of(HdvModelSpec::Idm(idm), 1);
    assert_eq!(e.field, "v0_mps");
    assert!(matches!(e.problem, ParamProblem::NoEquilibrium(_)));
}

#[test]
fn c_over_alpha_uses_k2_for_the_linear_driver() {
    let spec = LinearHdvSpec {
        k1: ParamSpec::Number(0.05),
        k2: ParamSpec::List(vec![0.04, 0.05]),
        k3: ParamSpec::Number(0.185),
        lambda2_s: ParamSpec::Number(0.0),
        tau_s: TauSpec::COverAlpha { c_over_alpha: 0.04 },
        spacing_m: None,
    };
    let ps = spec.sample(2, &mut population_rng(0), &ctx()).unwrap();
    assert_eq!(ps[0].tau_s, 0.04 / 0.04);
    assert_eq!(ps[1].tau_s, 0.04 / 0.05);
    // Default h* = V⁻¹(v*) = 28.40109175946021 (tf_points.json).
    assert!((ps[0].spacing_m - 28.40109175946021).abs() < 1e-12);
    let model = HdvModel::Linear(ps[0]);
    assert_eq!(model.alpha_per_s(), None);
}

#[test]
fn normal_draws_follow_the_normal_cdf() {
    // Φ at −2, −1, 0, 1, 2 (tables); each empirical fraction within 4 binomial sd.
    let phi = [
        (-2.0, 0.022750131948179195),
        (-1.0, 0.15865525393145707),
        (0.0, 0.5),
        (1.0, 0.8413447460685429),
        (2.0, 0.9772498680518208),
    ];
    let spec = normal(0.0, 1.0);
    let mut rng = population_rng(31);
    let xs: Vec<f64> = (0..N)
        .map(|j| spec.value("z", j, Rule::Finite, &mut rng).unwrap())
        .collect();
    for (z, p) in phi {
        let frac = xs.iter().filter(|&&x| x <= z).count() as f64 / N as f64;
        let sd = (p * (1.0 - p) / N as f64).sqrt();
        assert!((frac - p).abs() < 4.0 * sd, "P(Z ≤ {z}) = {frac}, want {p}");
    }
}
