//! The oracle's trajectory `reference/td_hdv_het_delay_w0.2.json` as numbers: shared by
//! the reference tests of stopgo-metrics (the accumulator) and stopgo-trajectory (the CSV
//! path).

// Each test that includes this uses part of it.
#![allow(dead_code)]

use serde_json::Value;

pub fn reference() -> Value {
    stopgo_testdata::reference("td_hdv_het_delay_w0.2.json")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

pub struct Trajectory {
    pub t: Vec<f64>,
    // Vehicle-major: speed[i][k], position[i][k]; i = 0 is the leader.
    pub speed: Vec<Vec<f64>>,
    pub position: Vec<Vec<f64>>,
}

pub fn trajectory(r: &Value) -> Trajectory {
    let tr = &r["trajectory"];
    let v_star = r["v_star"].as_f64().expect("v_star");
    let t = floats(&tr["t"]);
    let mut u = vec![floats(&tr["leader_u"])];
    let mut xi = vec![floats(&tr["leader_xi"])];
    u.extend(tr["u"].as_array().expect("u").iter().map(floats));
    xi.extend(tr["xi"].as_array().expect("xi").iter().map(floats));
    let x0 = floats(&tr["x_initial"]);
    // The note: x_i(t) = x_initial[i] + v* t + xi_i(t); v_i = v* + u_i.
    let speed = u
        .iter()
        .map(|ui| ui.iter().map(|u| v_star + u).collect())
        .collect();
    let position = xi
        .iter()
        .zip(&x0)
        .map(|(xii, x0)| {
            xii.iter()
                .zip(&t)
                .map(|(xi, t)| x0 + v_star * t + xi)
                .collect()
        })
        .collect();
    Trajectory { t, speed, position }
}

/// The stored amplitudes for the trajectory's leader amplitude.
pub fn stored(r: &Value, leader_amplitude: f64) -> (Vec<f64>, Vec<f64>) {
    let entry = r["results"]
        .as_array()
        .expect("results")
        .iter()
        .find(|e| (e["A"].as_f64().expect("A") - leader_amplitude).abs() < 1e-12)
        .expect("a results entry for the trajectory's amplitude");
    (floats(&entry["amp"]), floats(&entry["phase"]))
}
