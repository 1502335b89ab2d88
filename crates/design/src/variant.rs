//! A candidate on a disturbance: the scenario with every CAV's gains set, the leader's
//! perturbations replaced by the disturbance's, its cut-ins added to the events and its
//! duration; the CAV share applied to each seed's population.

use serde_json::{json, Value};
use stopgo_model::CavControllerSpec;
use stopgo_scenario::{LoadedScenario, Overrides, Prepared};
use stopgo_sweep::{Penetration, Placement};

use crate::battery::{Disturbance, DisturbanceEdit};
use crate::candidate::Candidate;
use crate::error::DesignError;

/// A candidate's scenario on one disturbance, ready for any seed.
#[derive(Debug, Clone)]
pub struct Variant {
    pub loaded: LoadedScenario,
    /// The CAV share turned from HDVs, and how.
    pub penetration: Option<(f64, Penetration)>,
    /// The disturbance's size (m/s) and the start of the late window (s).
    pub size_mps: f64,
    pub window_start_s: f64,
}

/// The controller object of the scenario's first CAV group: the one the gains go into.
fn first_cav_controller(doc: &Value) -> Option<&Value> {
    doc.get("vehicles")?
        .as_array()?
        .iter()
        .find(|g| g.get("type").and_then(Value::as_str) == Some("cav"))?
        .get("controller")
}

/// Sets `k1..k3` of every linear CAV controller of `doc`'s groups; a CAV group with another
/// controller is refused (the gains are the linear controller's).
fn set_gains(doc: &mut Value, c: &Candidate) -> Result<(), DesignError> {
    let Some(groups) = doc.get_mut("vehicles").and_then(Value::as_array_mut) else {
        return Ok(());
    };
    for (i, g) in groups.iter_mut().enumerate() {
        if g.get("type").and_then(Value::as_str) != Some("cav") {
            continue;
        }
        let Some(ctrl) = g.get_mut("controller").and_then(Value::as_object_mut) else {
            continue;
        };
        if ctrl.get("type").and_then(Value::as_str) != Some("linear") {
            return Err(DesignError::Usage(format!(
                "vehicles[{i}]: design tunes the gains of the linear controller; this CAV group \
                 has another controller"
            )));
        }
        ctrl.insert("k1".into(), json!(c.k1));
        ctrl.insert("k2".into(), json!(c.k2));
        ctrl.insert("k3".into(), json!(c.k3));
    }
    Ok(())
}

impl Variant {
    /// The variant of `base` (the scenario's JSON) for `candidate` on `disturbance`, with
    /// `v_star_mps` and the chain's `omega_bar_rad_s`.
    pub fn new(
        base: &LoadedScenario,
        doc: &Value,
        candidate: &Candidate,
        disturbance: &Disturbance,
        v_star_mps: f64,
        omega_bar_rad_s: f64,
    ) -> Result<Variant, DesignError> {
        let mut doc = doc.clone();
        set_gains(&mut doc, candidate)?;
        let DisturbanceEdit {
            perturbation,
            cut_in,
            size_mps,
        } = disturbance.edit(v_star_mps, omega_bar_rad_s);
        let obj = doc
            .as_object_mut()
            .ok_or_else(|| DesignError::Scenario("a scenario is a JSON object".into()))?;
        let leader = obj.entry("leader").or_insert_with(|| json!({}));
        if let Some(l) = leader.as_object_mut() {
            l.insert("perturbation".into(), Value::Array(perturbation));
        }
        if let Some((t_s, time_gap_s, dv)) = cut_in {
            let model = obj
                .get("vehicles")
                .and_then(Value::as_array)
                .and_then(|g| {
                    g.iter()
                        .find(|g| g.get("type").and_then(Value::as_str) == Some("hdv"))
                })
                .and_then(|g| g.get("model"))
                .cloned()
                .ok_or_else(|| {
                    DesignError::Usage(format!(
                        "{}: a cut-in disturbance needs an hdv group (its model drives the \
                         entering vehicle)",
                        base.file
                    ))
                })?;
            let speed = v_star_mps + dv;
            let events = obj.entry("events").or_insert_with(|| json!([]));
            if let Some(list) = events.as_array_mut() {
                for &cav in &candidate.cav_vehicles {
                    list.push(json!({"type": "cut_in", "t_s": t_s, "ahead_of": cav,
                        "gap_m": time_gap_s * speed, "speed_mps": speed,
                        "vehicle": {"type": "hdv", "model": model}}));
                }
            }
        }
        if let Some(time) = obj.get_mut("time").and_then(Value::as_object_mut) {
            time.insert("duration_s".into(), json!(disturbance.duration_s));
        }
        let penetration = match candidate.penetration {
            None => None,
            Some(share) => {
                let ctrl = first_cav_controller(&doc).cloned().ok_or_else(|| {
                    DesignError::Usage(format!(
                        "{}: --penetration needs a cav group whose controller the new CAVs take",
                        base.file
                    ))
                })?;
                let controller: CavControllerSpec = serde_json::from_value(ctrl)
                    .map_err(|e| DesignError::Scenario(format!("{}: {e}", base.file)))?;
                Some((
                    share,
                    Penetration {
                        group: None,
                        placement: Placement::Even,
                        seed: None,
                        controller,
                        accel_bounds_mps2: None,
                    },
                ))
            }
        };
        let text = serde_json::to_string(&doc).unwrap_or_default();
        let loaded = LoadedScenario::from_value(doc, text, &base.file, &base.base_dir)
            .map_err(|e| DesignError::Scenario(format!("disturbance {}: {e}", disturbance.name)))?;
        Ok(Variant {
            loaded,
            penetration,
            size_mps,
            window_start_s: crate::late_amplification::late_window_start_s(disturbance.duration_s),
        })
    }

    /// The variant with seed `seed`, its CAV share applied.
    pub fn prepare(&self, seed: u64) -> Result<Prepared, DesignError> {
        let o = Overrides {
            seed: Some(seed),
            ..Overrides::default()
        };
        let mut p = Prepared::new(self.loaded.clone(), &o)
            .map_err(|e| DesignError::Scenario(format!("seed {seed}: {e}")))?;
        if let Some((share, pen)) = &self.penetration {
            pen.apply(*share, &mut p)
                .map_err(|e| DesignError::Scenario(format!("seed {seed}: {e}")))?;
        }
        Ok(p)
    }
}
