//! The fit of one follower (several seeded global searches, a local polish, intervals) and of
//! many in parallel.

use rayon::prelude::*;

use crate::differential_evolution::{minimise, DeSettings};
use crate::interval::{intervals, ParamInterval};
use crate::nelder_mead::{polish, NmSettings};
use crate::objective::{errors, objective_value, Errors, Objective};
use crate::record::FollowerRecord;
use crate::space::Space;

/// How every follower is fitted.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    pub space: Space,
    pub objective: Objective,
    /// Independent global searches, each from its own seed; the best is polished.
    pub starts: usize,
    pub seed: u64,
    /// Integration steps per sample.
    pub substeps: usize,
    pub de: DeSettings,
    pub nm: NmSettings,
    /// Length of the bootstrap's time blocks, s.
    pub block_s: f64,
}

impl FitSettings {
    /// Defaults for `space`: spacing objective, three starts, seed 0, one step per sample.
    pub fn new(space: Space) -> Self {
        Self {
            space,
            objective: Objective::Spacing,
            starts: 3,
            seed: 0,
            substeps: 1,
            de: DeSettings::default(),
            nm: NmSettings::default(),
            block_s: 20.0,
        }
    }
}

/// One follower's calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct FollowerFit {
    pub vehicle: String,
    pub leader: String,
    /// Every parameter of the model (free and held), in the model's order.
    pub params: Vec<(&'static str, f64)>,
    /// The free parameters' intervals and verdicts, in the order of [`Space::free`].
    pub intervals: Vec<(&'static str, ParamInterval)>,
    /// The errors of the fitted driver on the record it was fitted on.
    pub errors: Errors,
    /// The objective's value there.
    pub objective_value: f64,
    /// Simulations run (searches, polish, intervals).
    pub evaluations: u64,
}

impl FollowerFit {
    /// Whether every free parameter is pinned by the data.
    pub fn identifiable(&self) -> bool {
        self.intervals
            .iter()
            .all(|(_, i)| i.not_identified.is_none())
    }

    /// The value of `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| *n == name).map(|p| p.1)
    }
}

/// A seed of its own for start `start` of follower `index` (SplitMix64 of the three), so no
/// two searches share a stream and the thread that runs one does not matter.
fn stream_seed(seed: u64, index: usize, start: usize) -> u64 {
    let mut z = seed
        ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (start as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Fits the follower of `record` (the `index`-th of the input, which decides its seeds).
pub fn fit_follower(record: &FollowerRecord, settings: &FitSettings, index: usize) -> FollowerFit {
    let space = &settings.space;
    let f = |x: &[f64]| {
        objective_value(
            &space.driver(x, record.leader_length_m),
            record,
            settings.substeps,
            settings.objective,
        )
    };
    let mut evaluations = 0;
    let mut best: Option<(Vec<f64>, f64)> = None;
    for start in 0..settings.starts.max(1) {
        let m = minimise(
            f,
            &space.lo,
            &space.hi,
            &settings.de,
            stream_seed(settings.seed, index, start),
        );
        evaluations += m.evaluations;
        if best.as_ref().is_none_or(|b| m.value < b.1) {
            best = Some((m.x, m.value));
        }
    }
    let (x0, _) = best.unwrap_or_else(|| (space.lo.clone(), f64::INFINITY));
    // The squared objective has a smooth minimum where the NRMSE has a cone's tip.
    let (x, _, polish_evals) = polish(
        |x: &[f64]| f(x).powi(2),
        &x0,
        &space.lo,
        &space.hi,
        &settings.nm,
    );
    evaluations += polish_evals;
    let value = f(&x);
    let driver = space.driver(&x, record.leader_length_m);
    let errs = errors(&driver, record, settings.substeps);
    let ivs = intervals(
        space,
        record,
        &x,
        settings.objective,
        settings.substeps,
        settings.block_s,
    );
    evaluations += 1 + 2 * x.len() as u64 + 1;
    let full = space.full(&x);
    FollowerFit {
        vehicle: record.vehicle.clone(),
        leader: record.leader.clone(),
        params: space
            .model
            .params()
            .iter()
            .zip(&full)
            .map(|(p, &v)| (p.name, v))
            .collect(),
        intervals: space.free_names().into_iter().zip(ivs).collect(),
        errors: errs,
        objective_value: value,
        evaluations,
    }
}

/// Fits every record, in parallel over followers (and within each search over its trials);
/// the result does not depend on the number of threads.
pub fn fit_all(records: &[FollowerRecord], settings: &FitSettings) -> Vec<FollowerFit> {
    records
        .par_iter()
        .enumerate()
        .map(|(i, r)| fit_follower(r, settings, i))
        .collect()
}

/// The errors of a fitted follower's parameters on another record of it.
pub fn test_errors(
    fit: &FollowerFit,
    space: &Space,
    record: &FollowerRecord,
    substeps: usize,
) -> Errors {
    let values: Vec<f64> = fit.params.iter().map(|p| p.1).collect();
    let driver = space.model.driver(&values, record.leader_length_m);
    errors(&driver, record, substeps)
}
