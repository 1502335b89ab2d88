//! The calibration as JSON (its stable shape), as a terminal table, and as a scenario.

use serde_json::{json, Map, Value};

use crate::fit::FollowerFit;
use crate::model_params::ModelKind;
use crate::objective::{Errors, Objective};

/// Every follower's fit, with out-of-sample errors where a test record was given.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    pub model: ModelKind,
    pub objective: Objective,
    pub seed: u64,
    pub fits: Vec<FollowerFit>,
    /// Per fit, the errors on its test record, if any.
    pub tests: Vec<Option<Errors>>,
}

fn errors_json(e: &Errors) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("spacing_rmse_m".into(), json!(e.spacing_rmse_m));
    m.insert("spacing_nrmse".into(), json!(e.spacing_nrmse));
    m.insert("speed_rmse_mps".into(), json!(e.speed_rmse_mps));
    m.insert("speed_nrmse".into(), json!(e.speed_nrmse));
    m.insert("collided".into(), json!(e.collided));
    m
}

/// Mean, standard deviation, smallest and largest of `values`.
fn moments(values: &[f64]) -> (f64, f64, f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = if values.len() > 1 {
        values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, var.sqrt(), min, max)
}

impl Calibration {
    /// Per parameter, the fitted values over the followers.
    pub fn values_of(&self, name: &str) -> Vec<f64> {
        self.fits.iter().filter_map(|f| f.value(name)).collect()
    }

    /// `{"model", "objective", "seed", "vehicles": [...], "population": {...}}`.
    pub fn to_json(&self) -> Value {
        let vehicles: Vec<Value> = self
            .fits
            .iter()
            .zip(&self.tests)
            .map(|(f, test)| {
                let mut v = Map::new();
                v.insert("vehicle".into(), json!(f.vehicle));
                v.insert("leader".into(), json!(f.leader));
                let params: Map<String, Value> = f
                    .params
                    .iter()
                    .map(|(n, x)| (n.to_string(), json!(x)))
                    .collect();
                v.insert("params".into(), Value::Object(params));
                let iv: Map<String, Value> = f
                    .intervals
                    .iter()
                    .map(|(n, i)| (n.to_string(), json!([i.lo, i.hi])))
                    .collect();
                v.insert("interval95".into(), Value::Object(iv));
                v.extend(errors_json(&f.errors));
                v.insert("objective_value".into(), json!(f.objective_value));
                v.insert("evaluations".into(), json!(f.evaluations));
                v.insert("identifiable".into(), json!(f.identifiable()));
                let why: Map<String, Value> = f
                    .intervals
                    .iter()
                    .filter_map(|(n, i)| {
                        i.not_identified.as_ref().map(|w| (n.to_string(), json!(w)))
                    })
                    .collect();
                v.insert("not_identified".into(), Value::Object(why));
                if let Some(t) = test {
                    v.insert("test".into(), Value::Object(errors_json(t)));
                }
                Value::Object(v)
            })
            .collect();
        let mut population = Map::new();
        for p in self.model.params() {
            let values = self.values_of(p.name);
            let (mean, sd, min, max) = moments(&values);
            population.insert(
                p.name.to_string(),
                json!({"mean": mean, "sd": sd, "min": min, "max": max, "count": values.len()}),
            );
        }
        json!({
            "model": self.model.name(),
            "objective": self.objective.name(),
            "seed": self.seed,
            "vehicles": vehicles,
            "population": population,
        })
    }

    /// A table for the terminal: one row per follower.
    pub fn table(&self) -> String {
        let names: Vec<&str> = self.model.params().iter().map(|p| p.name).collect();
        let mut out = format!(
            "model {}, objective {} NRMSE, {} follower(s)\n",
            self.model.name(),
            self.objective.name(),
            self.fits.len()
        );
        let mut header = format!("{:<14} {:<10}", "vehicle", "leader");
        for n in &names {
            header.push_str(&format!(" {:>14}", n));
        }
        header.push_str(&format!(
            " {:>10} {:>10} {:>10} {:>10}  identified",
            "s_rmse_m", "s_nrmse", "v_rmse", "test_nrmse"
        ));
        out.push_str(&header);
        out.push('\n');
        for (f, t) in self.fits.iter().zip(&self.tests) {
            let mut row = format!("{:<14} {:<10}", clip(&f.vehicle, 14), clip(&f.leader, 10));
            for (_, v) in &f.params {
                row.push_str(&format!(" {:>14.5}", v));
            }
            let test = t
                .map(|e| format!("{:.5}", e.spacing_nrmse))
                .unwrap_or_else(|| "-".into());
            let missing: Vec<&str> = f
                .intervals
                .iter()
                .filter(|(_, i)| i.not_identified.is_some())
                .map(|(n, _)| *n)
                .collect();
            row.push_str(&format!(
                " {:>10.4} {:>10.5} {:>10.4} {:>10}  {}",
                f.errors.spacing_rmse_m,
                f.errors.spacing_nrmse,
                f.errors.speed_rmse_mps,
                test,
                if missing.is_empty() {
                    "all".to_string()
                } else {
                    format!("not {}", missing.join(", "))
                }
            ));
            out.push_str(&row);
            out.push('\n');
        }
        out
    }

    /// A scenario whose vehicles are the calibrated drivers, front to back: each its own
    /// parameters (`population` false, per-vehicle lists) or the fitted distribution (normal
    /// with the followers' mean and sd, cut at their range). `v_star_mps` is its equilibrium
    /// speed; vehicles are `length_m` long, and spacing-valued parameters fitted in a frame
    /// whose leaders were `data_length_m` long move by the difference.
    pub fn to_scenario(
        &self,
        name: &str,
        v_star_mps: f64,
        length_m: f64,
        data_length_m: f64,
        population: bool,
    ) -> Value {
        let shift = length_m - data_length_m;
        let count = self.fits.len();
        let value = |n: &str, f: &dyn Fn(&FollowerFit) -> f64| -> Value {
            let values: Vec<f64> = self.fits.iter().map(f).collect();
            if population {
                let (mean, sd, min, max) = moments(&values);
                json!({"normal": {"mean": mean, "sd": sd, "min": min, "max": max}})
            } else {
                let _ = n;
                json!(values)
            }
        };
        let get = |n: &'static str| move |f: &FollowerFit| f.value(n).unwrap_or(f64::NAN);
        let mut scenario = json!({
            "format": 1,
            "name": name,
            "equilibrium_speed_mps": v_star_mps,
            "leader": {"length_m": length_m},
            "time": {"dt_s": 0.05, "duration_s": 600.0, "method": "rk4"},
        });
        let group = match self.model {
            ModelKind::Idm => json!({"type": "hdv", "count": count, "length_m": length_m,
                "model": {"type": "idm",
                    "v0_mps": value("v0_mps", &get("v0_mps")),
                    "time_headway_s": value("time_headway_s", &get("time_headway_s")),
                    "a_mps2": value("a_mps2", &get("a_mps2")),
                    "b_mps2": value("b_mps2", &get("b_mps2")),
                    "s0_m": value("s0_m", &get("s0_m")),
                    "delta": value("delta", &get("delta")),
                    "tau_s": value("tau_s", &get("tau_s"))}}),
            ModelKind::Linear => {
                // h* at v* of k1 (h − λ3 − λ2 v) − k2 v: λ3 + (λ2 + k2/k1) v*.
                let spacing = move |f: &FollowerFit| {
                    let g = |n| f.value(n).unwrap_or(f64::NAN);
                    let k1 = g("k1");
                    let slope = g("lambda2_s") + if k1 > 0.0 { g("k2") / k1 } else { 0.0 };
                    g("lambda3_m") + shift + slope * v_star_mps
                };
                json!({"type": "hdv", "count": count, "length_m": length_m,
                    "model": {"type": "linear",
                        "k1": value("k1", &get("k1")),
                        "k2": value("k2", &get("k2")),
                        "k3": value("k3", &get("k3")),
                        "lambda2_s": value("lambda2_s", &get("lambda2_s")),
                        "tau_s": value("tau_s", &get("tau_s")),
                        "spacing_m": value("spacing_m", &spacing)}})
            }
            ModelKind::CavLinear => {
                let lambda3 =
                    move |f: &FollowerFit| f.value("lambda3_m").unwrap_or(f64::NAN) + shift;
                json!({"type": "cav", "count": count, "length_m": length_m,
                    "controller": {"type": "linear",
                        "k1": value("k1", &get("k1")),
                        "k2": value("k2", &get("k2")),
                        "k3": value("k3", &get("k3")),
                        "lambda2_s": value("lambda2_s", &get("lambda2_s")),
                        "lambda3_m": value("lambda3_m", &lambda3),
                        "comm_delay_s": value("comm_delay_s", &get("comm_delay_s"))}})
            }
            ModelKind::Fvdm | ModelKind::Ovm => {
                // One optimal-velocity curve serves a scenario: the followers' mean curve.
                let mean = |n: &str| moments(&self.values_of(n)).0;
                scenario["optimal_velocity"] = json!({
                    "v_max_mps": mean("v_max_mps"),
                    "c_per_m": mean("c_per_m"),
                    "h_c_m": mean("h_c_m") + shift,
                    "offset": mean("offset"),
                });
                let mut model = json!({"type": self.model.name(),
                    "alpha_per_s": value("alpha_per_s", &get("alpha_per_s")),
                    "tau_s": value("tau_s", &get("tau_s"))});
                if self.model == ModelKind::Fvdm {
                    model["beta_per_s"] = value("beta_per_s", &get("beta_per_s"));
                }
                json!({"type": "hdv", "count": count, "length_m": length_m, "model": model})
            }
        };
        scenario["vehicles"] = json!([group]);
        scenario
    }
}

fn clip(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let tail: String = s
            .chars()
            .rev()
            .take(n - 1)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        format!("…{tail}")
    }
}
