//! One run of a sweep: the base scenario with the run's axis values, parsed, prepared and
//! checked like `stopgo run` would — before any run starts.

use std::borrow::Cow;

use serde_json::Value;

use super::axis::{controller_spec, AxisTarget, INSIDE_PENETRATION};
use super::error::SweepError;
use super::json_pointer;
use super::sweep_file::SweepFile;
use stopgo_analysis::{analyze_population, scenario_omegas};
use stopgo_scenario::format::LoadedScenario;
use stopgo_scenario::prepare::{Overrides, Prepared};

/// A run ready to simulate.
#[derive(Debug, Clone)]
pub struct RunSetup {
    pub prepared: Prepared,
    /// HDVs turned into CAVs by the penetration axis (None without one).
    pub penetration_cavs: Option<usize>,
}

/// What the check of a run found that its row needs (kept for every run of the shard until
/// it runs, so it is small).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunCheck {
    /// `n_star` of the frequency domain (when the sweep asks for it): the least `n*` over
    /// every CAV's chain (the weakest chain limits the platoon); `None` without a chain or
    /// when a chain's counts are null (a locally unstable vehicle, docs/model.md §5b).
    pub n_star: Option<i32>,
    /// Some follower's own loop is unstable (only known with `frequency_domain`).
    pub locally_unstable: bool,
}

impl SweepFile {
    /// The axis values of run `run`, one per axis (`run < run_count()`).
    pub fn values(&self, run: usize) -> Vec<Cow<'_, Value>> {
        self.runs
            .value_indices(run)
            .into_iter()
            .zip(&self.axes)
            // The run list's indices are below each axis's length.
            .filter_map(|(i, a)| a.values.get(i))
            .collect()
    }

    /// `pointer = value, ...` of run `run`, for messages.
    pub fn describe(&self, run: usize) -> String {
        if self.axes.is_empty() {
            return "the base scenario".into();
        }
        self.axes
            .iter()
            .zip(self.values(run))
            .map(|(a, v)| format!("{} = {v}", a.header()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn bad_run(&self, run: usize, message: impl Into<String>) -> SweepError {
        SweepError::BadRun {
            file: self.file.clone(),
            run,
            values: self.describe(run),
            message: message.into(),
        }
    }

    /// Run `run`'s scenario, prepared (bad input when an axis value does not fit).
    pub fn setup(&self, run: usize) -> Result<RunSetup, SweepError> {
        let mut value = self.base.clone();
        let values = self.values(run);
        // Axes inside the penetration axis edit its controller, not the scenario.
        let mut inside = self
            .penetration_controller
            .as_ref()
            .map(|c| serde_json::json!({"penetration": {"controller": c}}));
        let mut edited = false;
        for (axis, v) in self.axes.iter().zip(&values) {
            if let AxisTarget::Pointer(p) = &axis.target {
                let doc = match &mut inside {
                    Some(doc) if p.starts_with(INSIDE_PENETRATION) => {
                        edited = true;
                        doc
                    }
                    _ => &mut value,
                };
                json_pointer::set(doc, p, v.clone().into_owned())
                    .map_err(|m| self.bad_run(run, format!("\"{p}\" {m}")))?;
            }
        }
        let controller = match (&inside, edited) {
            (Some(doc), true) => Some(
                controller_spec(&doc["penetration"]["controller"])
                    .map_err(|(f, m)| self.bad_run(run, format!("penetration.{f}: {m}")))?,
            ),
            _ => None,
        };
        // The edited text, for anything that reports the scenario it ran.
        let text = serde_json::to_string(&value).unwrap_or_default();
        let loaded =
            LoadedScenario::from_value(value, text, &self.scenario_file, &self.scenario_dir)
                .map_err(|e| self.bad_run(run, e.to_string()))?;
        let mut prepared = Prepared::new(loaded, &Overrides::default())
            .map_err(|e| self.bad_run(run, e.to_string()))?;
        let mut penetration_cavs = None;
        for (axis, v) in self.axes.iter().zip(&values) {
            if let AxisTarget::Penetration(p) = &axis.target {
                let share = v.as_f64().unwrap_or(0.0);
                let mut p = p.as_ref().clone();
                if let Some(c) = &controller {
                    p.controller = c.clone();
                }
                let n = p
                    .apply(share, &mut prepared)
                    .map_err(|m| self.bad_run(run, format!("penetration: {m}")))?;
                penetration_cavs = Some(n);
            }
        }
        Ok(RunSetup {
            prepared,
            penetration_cavs,
        })
    }

    /// Everything `stopgo run` would refuse, for run `run`, without simulating: the scenario,
    /// the metrics' settings, the integrator's set-up, and when the sweep asks for it the
    /// frequency domain (whose `n_star` the row reports).
    pub fn check_run(&self, run: usize) -> Result<RunCheck, SweepError> {
        let setup = self.setup(run)?;
        let p = &setup.prepared;
        p.summary_observer()
            .map_err(|e| self.bad_run(run, e.to_string()))?;
        p.simulation()
            .map_err(|e| self.bad_run(run, e.to_string()))?;
        if !self.frequency_domain {
            return Ok(RunCheck::default());
        }
        let omegas = scenario_omegas(&p.loaded).map_err(|e| self.bad_run(run, e.to_string()))?;
        let a = analyze_population(&p.loaded, &p.population, &omegas)
            .map_err(|e| self.bad_run(run, e.to_string()))?;
        // Every chain must have counts; the weakest one is the platoon's.
        let n_star = a
            .chains
            .iter()
            .map(|c| c.n_star)
            .collect::<Option<Vec<i32>>>()
            .and_then(|n| n.into_iter().min());
        Ok(RunCheck {
            n_star,
            locally_unstable: !a.locally_unstable.is_empty(),
        })
    }
}
