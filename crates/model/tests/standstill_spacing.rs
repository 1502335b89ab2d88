//! λ3 is the spacing a CAV with spacing feedback steers towards at standstill, front to front:
//! it must exceed the predecessor's length (docs/format.md §7), and its default (the predecessor's
//! length + 2 m) always does.

use serde_json::{json, Value};
use stopgo_model::{
    population_rng, CavController, CavControllerSpec, Location, OptimalVelocity, ParamError,
    ParamProblem, SampleContext,
};

/// A group of 5 m cars behind a vehicle `first_leader_length_m` long.
fn ctx(first_leader_length_m: f64) -> SampleContext {
    SampleContext {
        ov: OptimalVelocity::default(),
        v_star_mps: 20.1168,
        length_m: 5.0,
        first_leader_length_m,
    }
}

fn sample(
    controller: Value,
    count: usize,
    ctx: &SampleContext,
) -> Result<Vec<CavController>, ParamError> {
    let spec: CavControllerSpec = serde_json::from_value(controller).expect("a controller");
    spec.sample(count, &mut population_rng(1), ctx)
}

fn lambda3_of(c: &CavController) -> f64 {
    match c {
        CavController::Linear(p) => p.lambda3_m,
        CavController::Acc(p) => p.lambda3_m,
        CavController::Cacc(p) => p.acc.lambda3_m,
        CavController::CaccMulti(p) => p.cacc.acc.lambda3_m,
    }
}

/// Every controller with spacing feedback, λ3 = `lambda3`.
fn with_feedback(lambda3: Value) -> Vec<Value> {
    vec![
        json!({"type": "linear", "k1": 0.5, "k2": 1.0, "k3": 0.5, "lambda3_m": lambda3}),
        json!({"type": "acc", "kv": 0.4, "kp": 0.1, "lambda3_m": lambda3}),
        json!({"type": "cacc", "kv": 0.4, "kp": 0.1, "ka": 0.5, "lambda3_m": lambda3}),
        json!({"type": "cacc_multi", "kv": 0.4, "kp": 0.1, "predecessors": 2,
               "lambda3_m": lambda3}),
    ]
}

#[test]
fn lambda3_equal_to_the_length_is_refused_for_every_controller_with_feedback() {
    for c in with_feedback(json!(5.0)) {
        let e = sample(c.clone(), 1, &ctx(5.0)).expect_err(&c.to_string());
        assert_eq!(e.field, "lambda3_m", "{c}");
        assert_eq!(e.location, Location::Draw(0), "{c}");
        let ParamProblem::NegativeStandstillGap {
            lambda3_m,
            leader_length_m,
            length_m,
            gain,
            ..
        } = e.problem
        else {
            panic!("{c}: {e}")
        };
        assert_eq!((lambda3_m, leader_length_m, length_m), (5.0, 5.0, 5.0));
        assert!(gain > 0.0);
        let text = e.to_string();
        for part in [
            "lambda3_m",
            "5 m",
            "predecessor's length 5 m",
            "negative gap",
        ] {
            assert!(text.contains(part), "{c}: {text} lacks {part}");
        }
    }
}

#[test]
fn a_hundredth_of_a_metre_more_passes() {
    for c in with_feedback(json!(5.01)) {
        let drawn = sample(c.clone(), 3, &ctx(5.0)).unwrap_or_else(|e| panic!("{c}: {e}"));
        assert!(drawn.iter().all(|d| lambda3_of(d) == 5.01), "{c}");
    }
}

#[test]
fn without_spacing_feedback_lambda3_is_not_checked() {
    // k1 = 0 (the paper's optimum) and kp = 0 never steer towards λ3; the policy spacing at
    // v* (22.6 m + λ3) is what must clear the vehicle ahead, and it does.
    for c in [
        json!({"type": "linear", "k1": 0.0, "k2": 1.0, "k3": 0.5, "lambda3_m": 2.0}),
        json!({"type": "acc", "kv": 0.4, "kp": 0.0, "lambda3_m": 0.0}),
        json!({"type": "cacc", "kv": 0.4, "kp": 0.0, "ka": 0.5, "lambda3_m": 1.0}),
    ] {
        sample(c.clone(), 2, &ctx(5.0)).unwrap_or_else(|e| panic!("{c}: {e}"));
    }
}

#[test]
fn the_first_vehicle_is_checked_against_the_vehicle_ahead_of_the_group() {
    // 7 m clears a 5 m car but not a 12 m truck: only vehicle 0 of the group follows the truck.
    let c = json!({"type": "linear", "k1": 0.2, "k2": 1.0, "k3": 0.5, "lambda3_m": 7.0});
    let e = sample(c.clone(), 3, &ctx(12.0)).expect_err("behind a truck");
    assert_eq!(e.location, Location::Draw(0));
    assert!(e.to_string().contains("predecessor's length 12 m"), "{e}");
    // A list names the item; only item 0 is behind the truck.
    let c = json!({"type": "linear", "k1": 0.2, "k2": 1.0, "k3": 0.5,
                   "lambda3_m": [14.0, 5.0, 7.0]});
    let e = sample(c, 3, &ctx(12.0)).expect_err("item 1 behind a 5 m car");
    assert_eq!(e.location, Location::ListItem(1));
    assert!(e.to_string().contains("lambda3_m[1]"), "{e}");
}

#[test]
fn the_default_is_the_predecessors_length_plus_two_metres() {
    for c in [
        json!({"type": "linear", "k1": 0.2, "k2": 1.0, "k3": 0.5}),
        json!({"type": "acc", "kv": 0.4, "kp": 0.1}),
        json!({"type": "cacc", "kv": 0.4, "kp": 0.1, "ka": 0.5}),
        json!({"type": "cacc_multi", "kv": 0.4, "kp": 0.1, "predecessors": 3}),
    ] {
        let drawn = sample(c.clone(), 3, &ctx(12.0)).unwrap_or_else(|e| panic!("{c}: {e}"));
        let l3: Vec<f64> = drawn.iter().map(lambda3_of).collect();
        assert_eq!(l3, [14.0, 7.0, 7.0], "{c}");
    }
}

#[test]
fn the_default_draws_nothing() {
    // A distribution after λ3 gets the same draws whether λ3 is defaulted or a number.
    let delay = json!({"uniform": {"min": 0.0, "max": 0.5}});
    let a = json!({"type": "acc", "kv": 0.4, "kp": 0.1, "comm_delay_s": delay});
    let b = json!({"type": "acc", "kv": 0.4, "kp": 0.1, "lambda3_m": 7.0, "comm_delay_s": delay});
    let a = sample(a, 4, &ctx(5.0)).unwrap();
    let b = sample(b, 4, &ctx(5.0)).unwrap();
    assert_eq!(a, b);
}
