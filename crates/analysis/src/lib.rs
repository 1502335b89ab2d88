//! stopgo-analysis: from a scenario to the frequency domain, and back to the time domain to
//! check it.
//!
//! - [`linearise_population`]: each follower's linear gains about the scenario's equilibrium
//!   (docs/model.md §4), with the two delays of a CAV kept apart (own sensors current, V2V data
//!   `comm_delay_s` old);
//! - [`scenario_omegas`]: the grid of `analysis.omega_rad_s`;
//! - [`analyze_population`]: the `analyze --json` document of docs/format.md §5 (stopgo-freq's
//!   [`PlatoonAnalysis`]) for the scenario's vehicles in platoon order;
//! - [`gain_search_chain`]: the first CAV and the HDVs behind it, for the gain search;
//! - [`most_unfavourable_omega`]: the frequency `validate` forces at by default;
//! - [`locally_unstable`]: the followers whose own loop is unstable (docs/model.md §5b), for the
//!   warning `stopgo run` prints;
//! - [`validate`]: a time-domain run with a small sine on the leader, each vehicle's measured
//!   amplitude ratio and phase beside `|T_i(jω)|`, `arg T_i(jω)` and `Π|T_j|`.
//!
//! A ring has no leader: it is analysed as the open chain vehicle 0, 1, …, n−1 (vehicle 0's
//! predecessor, the last vehicle, is not fed back) and cannot be validated.
//!
//! **Split delays.** A CAV with `comm_delay_s = θ` acts on current own data and θ-old
//! predecessor data: `T = N(s) e^{−sθ} / (s² + K s + k1)`. Its `|T_A|` is that of the undelayed
//! controller (so eq. 39 still decides feasibility) but `|1 − T_A|` is not; stopgo-freq takes
//! both delays ([`PlatoonVehicle::predecessor_delay_s`]). The gain search has one delay per
//! follower: [`gain_search_chain`] refuses a split-delay CAV.
//!
//! ```
//! use std::path::Path;
//! use stopgo_analysis::{analyze_population, scenario_omegas};
//! use stopgo_scenario::format::LoadedScenario;
//!
//! // One paper CAV (k1, k2, k3) = (0, 1, 0.5) in front of five mean drivers with τ = 1 s.
//! let text = r#"{"format": 1, "name": "doc", "equilibrium_speed_mps": 20.1168,
//!   "vehicles": [
//!     {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5}},
//!     {"type": "hdv", "count": 5, "model": {"type": "fvdm", "alpha_per_s": 0.04,
//!      "beta_per_s": 0.185, "tau_s": 1.0, "spacing_m": 30.125}}],
//!   "time": {"dt_s": 0.05, "duration_s": 10}}"#;
//! let loaded = LoadedScenario::from_text(text, "doc.json", Path::new("."))?;
//! let pop = stopgo_scenario::build_population(&loaded)?;
//! let omegas = scenario_omegas(&loaded)?;
//! let a = analyze_population(&loaded, &pop, &omegas)?;
//! assert_eq!(a.n_star, Some(2));
//! // The mean driver's exact critical frequency (docs/model.md §5: 0.3615 rad/s).
//! assert!((a.hdv[0].omega_critical_rad_s - 0.3615263342612101).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::f64::consts::{PI, TAU};
use std::sync::atomic::AtomicBool;

use serde::Serialize;
use stopgo_freq::{
    analyze_platoon, check_omegas, geomspace, local_stability, split_delay_parts, transfer,
    Complex, FreqError, LinearGains, PlatoonAnalysis, PlatoonVehicle, VehicleKind as FreqKind,
};
use stopgo_metrics::{AmplitudeAccumulator, AmplitudeConfig, AmplitudeReport, DftWindow};
use stopgo_model::ModelError;

use stopgo_scenario::format::{LoadedScenario, OmegaGrid, OnCollision, ScenarioError};
use stopgo_sim::leader::{Leader, Perturbation};
use stopgo_sim::observer::{EndReason, Frame, Observer, ObserverError, RunEvent};
use stopgo_sim::population::{Driver, Population};
use stopgo_sim::simulation::{RunError, RunSettings, Simulation};

/// Why an analysis or a validation could not be made.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The scenario itself is refused.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A vehicle whose model has no linearisation here (e.g. `cacc_multi` with several
    /// predecessors, or no equilibrium at v*).
    #[error(
        "{file}: vehicle {vehicle} ({model}): no linearisation at v* = {v_star_mps} m/s: {source}"
    )]
    Linearise {
        file: String,
        vehicle: usize,
        model: &'static str,
        v_star_mps: f64,
        source: ModelError,
    },
    /// The frequency-domain library refused an input (a grid, η, a gain).
    #[error("{file}: {context}: {source}")]
    Freq {
        file: String,
        context: String,
        source: FreqError,
    },
    /// A command-line setting out of range.
    #[error("{0}")]
    BadSetting(String),
    /// Validation needs an open road: only a leader can be driven with a sine.
    #[error("{file}: validate needs an open road (a leader to drive with a sine); this scenario is a ring")]
    NoLeader { file: String },
    /// The gain search needs a CAV, with one delay on all its inputs.
    #[error("{file}: {reason}")]
    NoGainSearch { file: String, reason: String },
    /// The simulation could not run.
    #[error("the time-domain run failed: {0}")]
    Run(#[from] RunError),
    /// The state became NaN or infinite.
    #[error(
        "the time-domain run blew up at t = {t_s} s (vehicle {vehicle}): no amplitude to measure"
    )]
    NonFinite { t_s: f64, vehicle: usize },
    /// The amplitude measurement refused its settings.
    #[error("cannot measure amplitudes: {0}")]
    Metrics(#[from] stopgo_metrics::MetricsError),
}

impl AnalysisError {
    /// True for errors of the input (exit status 2), false for failures of the run (1).
    pub fn is_bad_input(&self) -> bool {
        !matches!(
            self,
            AnalysisError::Run(_) | AnalysisError::NonFinite { .. } | AnalysisError::Metrics(_)
        )
    }
}

/// One follower, linearised about the scenario's equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearisedVehicle {
    /// Vehicle number (docs/format.md §2).
    pub vehicle: usize,
    /// HDV or CAV.
    pub kind: FreqKind,
    /// Model or controller name (`fvdm`, `linear`, …).
    pub model: &'static str,
    /// Gains; `gains.tau_s` is the age of the vehicle's own inputs, s.
    pub gains: LinearGains,
    /// Age of the predecessor's data, s (equal to `gains.tau_s` for a human driver).
    pub predecessor_delay_s: f64,
}

impl LinearisedVehicle {
    /// Whether both delays are equal, so stopgo-freq's single-delay form is exact.
    pub fn is_single_delay(&self) -> bool {
        self.predecessor_delay_s == self.gains.tau_s
    }

    /// `T(jω) = (ka s² + k3 s + k1) e^{−sθp} / (s² + (K s + k1) e^{−sθo})` at `s = jω`.
    pub fn transfer(&self, omega_rad_s: f64) -> Complex {
        if self.is_single_delay() {
            // stopgo-freq's own evaluation, so the numbers agree with `analyze` bit for bit.
            return transfer(&self.gains, omega_rad_s);
        }
        let (num, den) = self.split_parts(omega_rad_s);
        num / den
    }

    /// `1 − T(jω)`, the spacing response.
    pub fn one_minus_transfer(&self, omega_rad_s: f64) -> Complex {
        let (num, den) = self.split_parts(omega_rad_s);
        (den - num) / den
    }

    fn split_parts(&self, omega_rad_s: f64) -> (Complex, Complex) {
        split_delay_parts(&self.gains, self.predecessor_delay_s, omega_rad_s)
    }
}

/// Every follower's gains, in platoon order (an open road's leader is skipped).
pub fn linearise_population(
    loaded: &LoadedScenario,
    pop: &Population,
) -> Result<Vec<LinearisedVehicle>, AnalysisError> {
    let v = pop.v_star_mps;
    let mut out = Vec::with_capacity(pop.len());
    for (i, veh) in pop.vehicles.iter().enumerate() {
        let fail = |model: &'static str, source: ModelError| AnalysisError::Linearise {
            file: loaded.file.clone(),
            vehicle: i,
            model,
            v_star_mps: v,
            source,
        };
        // The actuator's lag is the vehicle's, not the law's: the models linearise without it.
        let lagged = |g: LinearGains| LinearGains {
            actuator_lag_s: veh.actuator_lag_s,
            ..g
        };
        let lin = match veh.driver {
            Driver::Leader => continue,
            Driver::Hdv(m) => {
                let split = m.linearise(&pop.ov, v).map_err(|e| fail(m.name(), e))?;
                LinearisedVehicle {
                    vehicle: i,
                    kind: FreqKind::Hdv,
                    model: m.name(),
                    gains: lagged(split.gains),
                    predecessor_delay_s: split.predecessor_delay_s,
                }
            }
            Driver::Cav(c) => {
                let split = c.linearise(&pop.ov, v).map_err(|e| fail(c.name(), e))?;
                LinearisedVehicle {
                    vehicle: i,
                    kind: FreqKind::Cav,
                    model: c.name(),
                    gains: lagged(split.gains),
                    predecessor_delay_s: split.predecessor_delay_s,
                }
            }
        };
        out.push(lin);
    }
    Ok(out)
}

/// The scenario's frequency grid (`analysis.omega_rad_s`), checked.
pub fn scenario_omegas(loaded: &LoadedScenario) -> Result<Vec<f64>, AnalysisError> {
    let freq = |source| AnalysisError::Freq {
        file: loaded.file.clone(),
        context: "analysis.omega_rad_s".into(),
        source,
    };
    let w = match &loaded.scenario.analysis.omega_rad_s {
        OmegaGrid::List(w) => w.clone(),
        OmegaGrid::Geomspace {
            geomspace: (lo, hi, n),
        } => geomspace(*lo, *hi, *n).map_err(freq)?,
    };
    check_omegas(&w).map_err(freq)?;
    Ok(w)
}

/// The frequency-domain prediction for the scenario on `omega_rad_s` (module docs; the
/// counts are for the first CAV and the HDVs behind it, up to the next CAV).
pub fn analyze_population(
    loaded: &LoadedScenario,
    pop: &Population,
    omega_rad_s: &[f64],
) -> Result<PlatoonAnalysis, AnalysisError> {
    let vehicles = linearise_population(loaded, pop)?;
    analyze_vehicles(loaded, &vehicles, omega_rad_s)
}

/// [`analyze_population`] from already linearised vehicles.
pub fn analyze_vehicles(
    loaded: &LoadedScenario,
    vehicles: &[LinearisedVehicle],
    omega_rad_s: &[f64],
) -> Result<PlatoonAnalysis, AnalysisError> {
    let eta = loaded.scenario.analysis.eta;
    let freq = |source| AnalysisError::Freq {
        file: loaded.file.clone(),
        context: "analysis".into(),
        source,
    };
    let platoon: Vec<PlatoonVehicle> = vehicles
        .iter()
        .map(|v| PlatoonVehicle {
            vehicle: v.vehicle,
            kind: v.kind,
            gains: v.gains,
            predecessor_delay_s: v.predecessor_delay_s,
        })
        .collect();
    analyze_platoon(&platoon, eta, omega_rad_s).map_err(freq)
}

/// A follower whose own loop is unstable (docs/model.md §5b), for a warning before a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnstableVehicle {
    /// Vehicle number.
    pub vehicle: usize,
    /// HDV or CAV.
    pub kind: FreqKind,
    /// The delay of its own inputs, s.
    pub tau_s: f64,
    /// The delay at which its loop loses stability, s (0: unstable without delay).
    pub critical_delay_s: f64,
}

/// Every follower whose own loop is unstable about the scenario's equilibrium; empty when
/// some model has no linearisation there (nothing to say then).
pub fn locally_unstable(loaded: &LoadedScenario, pop: &Population) -> Vec<UnstableVehicle> {
    let Ok(vehicles) = linearise_population(loaded, pop) else {
        return Vec::new();
    };
    vehicles
        .iter()
        .filter_map(|v| {
            let s = local_stability(&v.gains);
            (!s.stable).then(|| UnstableVehicle {
                vehicle: v.vehicle,
                kind: v.kind,
                tau_s: v.gains.tau_s,
                critical_delay_s: s.critical_delay_s.unwrap_or(0.0),
            })
        })
        .collect()
}

/// The CAV the gain search tunes (the first) and the HDVs behind it up to the next CAV.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSearchChain {
    /// The first CAV: its `lambda2_s`, `tau_s` and `ka` are kept, `k1..k3` searched.
    pub cav: LinearisedVehicle,
    /// The HDVs behind it, in order.
    pub hdvs: Vec<LinearisedVehicle>,
}

/// The chain of [`GainSearchChain`]; refused when there is no CAV, its delays differ
/// (stopgo-freq's search has one delay per follower), or an HDV of the chain is locally
/// unstable (docs/model.md §5b).
pub fn gain_search_chain(
    loaded: &LoadedScenario,
    vehicles: &[LinearisedVehicle],
) -> Result<GainSearchChain, AnalysisError> {
    let refuse = |reason: String| AnalysisError::NoGainSearch {
        file: loaded.file.clone(),
        reason,
    };
    let Some(first) = vehicles.iter().position(|v| v.kind == FreqKind::Cav) else {
        return Err(refuse(
            "no CAV in the scenario: the gain search tunes the first CAV".into(),
        ));
    };
    let cav = vehicles[first];
    if !cav.is_single_delay() {
        return Err(refuse(format!(
            "vehicle {}: a CAV with comm_delay_s = {} s (own data current, predecessor data late) \
             has no single-delay form; the gain search supports comm_delay_s = 0 only",
            cav.vehicle, cav.predecessor_delay_s
        )));
    }
    let hdvs: Vec<LinearisedVehicle> = vehicles[first + 1..]
        .iter()
        .take_while(|v| v.kind == FreqKind::Hdv)
        .copied()
        .collect();
    let unstable = hdvs.iter().find_map(|h| {
        let s = local_stability(&h.gains);
        (!s.stable).then(|| (h, s.critical_delay_s.unwrap_or(0.0)))
    });
    if let Some((h, crit)) = unstable {
        return Err(refuse(format!(
            "vehicle {} (hdv) is locally unstable: its reaction delay {} s is not below its critical delay {crit:.4} s; \
             no CAV gain gives its chain a steady state, so there is nothing to optimise",
            h.vehicle, h.gains.tau_s
        )));
    }
    Ok(GainSearchChain { cav, hdvs })
}

/// The frequency `validate` uses by default: the one limiting `n*` (the most unfavourable
/// frequency of the paper's Fig. 3) when the analysis has a counted CAV and some HDV
/// amplifies; otherwise the grid frequency where the gain of the whole platoon, `Π|T_j|`
/// over every follower, is largest.
pub fn most_unfavourable_omega(a: &PlatoonAnalysis) -> f64 {
    if let Some(w) = a.omega_limit_rad_s {
        return w;
    }
    let mut best = (f64::NEG_INFINITY, a.omega_rad_s[0]);
    for (j, &w) in a.omega_rad_s.iter().enumerate() {
        let ln_gain: f64 = a.hdv.iter().map(|h| h.abs_t[j].ln()).sum::<f64>()
            + a.cav.iter().map(|c| c.abs_t[j].ln()).sum::<f64>();
        if ln_gain > best.0 {
            best = (ln_gain, w);
        }
    }
    best.1
}

/// How to validate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidationSettings {
    /// Forcing frequency ω, rad/s.
    pub omega_rad_s: f64,
    /// Leader's speed amplitude A, m/s: `v_0 = v* + A sin ωt` from t = 0.
    pub amplitude_mps: f64,
    /// Forcing periods simulated; the last quarter of them is measured (at least 8).
    pub periods: u32,
}

impl ValidationSettings {
    /// The default run length: 40 periods, 10 measured (the reference data's choice). The
    /// onset transient decays like `e^{σt}` with σ the rightmost characteristic root, −0.110
    /// 1/s for the paper's mean delayed driver (`tf_points.json`), so at ω ≈ 0.2 rad/s the 30
    /// periods before the window (≈ 940 s) leave nothing measurable. A slower driver needs
    /// more: [`Validation::settling_rel_change`] measures what is left in every run.
    pub const DEFAULT_PERIODS: u32 = 40;
}

/// How the validation run ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum ValidationEnd {
    /// All the periods were simulated.
    Completed,
    /// A collision stopped the run (the amplitude was too large to stay linear).
    Collision {
        t_s: f64,
        follower: usize,
        leader: usize,
    },
}

/// One follower's measured response beside the prediction. Ratios and phases are vehicle
/// over predecessor; "cumulative" is vehicle over leader.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleValidation {
    /// Vehicle number.
    pub vehicle: usize,
    /// `hdv` or `cav`.
    pub kind: FreqKind,
    /// Model or controller name.
    pub model: &'static str,
    /// Measured speed amplitude, m/s.
    pub amplitude_mps: Option<f64>,
    /// Measured `A_i / A_{i−1}`.
    pub ratio: Option<f64>,
    /// `|T_i(jω)|`.
    pub abs_t: f64,
    /// `ratio / |T_i| − 1`.
    pub ratio_rel_error: Option<f64>,
    /// Measured phase of vehicle i's speed relative to its predecessor's, rad in (−π, π]
    /// (negative: it lags).
    pub phase_rad: Option<f64>,
    /// `arg T_i(jω)`, rad in (−π, π].
    pub arg_t_rad: f64,
    /// `phase − arg T_i`, wrapped to (−π, π], rad.
    pub phase_error_rad: Option<f64>,
    /// Measured amplitude of the spacing `x_{i−1} − x_i` at ω (exact DFT bin, like the
    /// speed), m.
    pub spacing_amplitude_m: Option<f64>,
    /// `(A/ω) |Π_{j<i} T_j| |1 − T_i|`: the leader's position amplitude carried to vehicle
    /// i's predecessor, times the spacing response (docs/model.md §5b), m.
    pub spacing_predicted_m: f64,
    /// `spacing_amplitude_m / spacing_predicted_m − 1`.
    pub spacing_rel_error: Option<f64>,
    /// The vehicle's own loop (docs/model.md §5b); unstable means its transient never dies.
    pub locally_stable: bool,
    /// Measured `A_i / A_0`.
    pub cumulative: Option<f64>,
    /// `Π_{j≤i} |T_j(jω)|`.
    pub cumulative_predicted: f64,
    /// `cumulative / cumulative_predicted − 1`.
    pub cumulative_rel_error: Option<f64>,
    /// Measured phase relative to the leader, rad in (−π, π].
    pub cumulative_phase_rad: Option<f64>,
    /// `arg Π_{j≤i} T_j(jω)`, rad in (−π, π].
    pub cumulative_arg_rad: f64,
}

/// The result of [`validate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validation {
    /// Scenario name.
    pub scenario: String,
    /// Forcing frequency, rad/s.
    pub omega_rad_s: f64,
    /// Leader's speed amplitude asked for, m/s.
    pub amplitude_mps: f64,
    /// Equilibrium speed, m/s.
    pub v_star_mps: f64,
    /// Integration step (the scenario's), s.
    pub dt_s: f64,
    /// Integration method (the scenario's).
    pub method: String,
    /// Periods simulated.
    pub periods: u32,
    /// Simulated time, s.
    pub duration_s: f64,
    /// DFT window `[start, end)`, s: the last whole periods.
    pub window_start_s: f64,
    /// See `window_start_s`.
    pub window_end_s: f64,
    /// Periods in the window.
    pub window_periods: f64,
    /// Samples in the window.
    pub samples: u64,
    /// How the run ended.
    pub end: ValidationEnd,
    /// Measured leader amplitude, m/s (the ratios divide by it).
    pub leader_amplitude_mps: Option<f64>,
    /// Per follower, in order.
    pub vehicles: Vec<VehicleValidation>,
    /// Largest `|ratio_rel_error|`.
    pub max_abs_ratio_rel_error: Option<f64>,
    /// Largest `|cumulative_rel_error|`.
    pub max_abs_cumulative_rel_error: Option<f64>,
    /// Largest `|phase_error_rad|`, rad.
    pub max_abs_phase_error_rad: Option<f64>,
    /// Largest `|spacing_rel_error|`.
    pub max_spacing_rel_error: Option<f64>,
    /// Followers whose own loop is unstable (docs/model.md §5b): the linear prediction describes
    /// no steady state for them or anyone behind them, and the run cannot settle.
    pub locally_unstable: Vec<usize>,
    /// Largest `A · Π|T_j|`: the speed amplitude the theory predicts at the worst vehicle
    /// (far above A, the linear prediction stops applying).
    pub predicted_max_amplitude_mps: f64,
    /// Largest relative change of any amplitude between the measured window and the same
    /// number of periods before it: what is left of the onset transient (plus the
    /// measurement's own error). Small against the errors above means the run was long enough.
    pub settling_rel_change: Option<f64>,
}

impl Validation {
    /// The larger of the two amplitude errors (ratio and cumulative), `None` if any vehicle
    /// went unmeasured: what `--max-error` is compared with.
    pub fn max_amplitude_error(&self) -> Option<f64> {
        let complete = self
            .vehicles
            .iter()
            .all(|v| v.ratio_rel_error.is_some() && v.cumulative_rel_error.is_some());
        if !complete {
            return None;
        }
        match (
            self.max_abs_ratio_rel_error,
            self.max_abs_cumulative_rel_error,
        ) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (Some(a), None) | (None, Some(a)) => Some(a),
            (None, None) => Some(0.0),
        }
    }
}

/// Feeds the two DFT windows and remembers the first collision.
struct Measure {
    main: AmplitudeAccumulator,
    before: AmplitudeAccumulator,
    /// The spacing over the main window.
    spacing: AmplitudeAccumulator,
    /// The frame's spacings with the leader's (NaN: it has no predecessor) set to 0.
    spacing_m: Vec<f64>,
    collision: Option<ValidationEnd>,
}

impl Observer for Measure {
    fn record(&mut self, frame: &Frame<'_>) -> Result<(), ObserverError> {
        let fail = ObserverError::Metrics;
        self.main.observe(frame.t_s, frame.v_mps).map_err(fail)?;
        self.before.observe(frame.t_s, frame.v_mps).map_err(fail)?;
        self.spacing_m.clear();
        self.spacing_m.extend_from_slice(frame.spacing_m);
        if let Some(first) = self.spacing_m.first_mut() {
            *first = 0.0;
        }
        self.spacing
            .observe(frame.t_s, &self.spacing_m)
            .map_err(fail)
    }

    fn event(&mut self, event: &RunEvent) -> Result<(), ObserverError> {
        let RunEvent::Collision {
            t_s,
            follower,
            leader,
            ..
        } = *event
        else {
            return Ok(());
        };
        if self.collision.is_none() {
            self.collision = Some(ValidationEnd::Collision {
                t_s,
                follower,
                leader,
            });
        }
        Ok(())
    }
}

fn wrap_rad(x: f64) -> f64 {
    let y = x.rem_euclid(TAU);
    if y > PI {
        y - TAU
    } else {
        y
    }
}

/// Runs the scenario's vehicles behind a leader `v* + A sin ωt` (the scenario's own leader
/// perturbations and disturbances are left out; its step, method and collision rule kept) and
/// compares each follower with the linear prediction (module docs). Recording is every step,
/// so the DFT sees the integration grid.
pub fn validate(
    loaded: &LoadedScenario,
    pop: &Population,
    settings: &ValidationSettings,
    cancel: &AtomicBool,
) -> Result<Validation, AnalysisError> {
    let ValidationSettings {
        omega_rad_s: w,
        amplitude_mps: amp,
        periods,
    } = *settings;
    if !pop.is_open_road() {
        return Err(AnalysisError::NoLeader {
            file: loaded.file.clone(),
        });
    }
    if !(w.is_finite() && w > 0.0) {
        return Err(AnalysisError::BadSetting(format!(
            "--omega must be a finite frequency > 0 rad/s, got {w}"
        )));
    }
    if !(amp.is_finite() && amp > 0.0) {
        return Err(AnalysisError::BadSetting(format!(
            "--amplitude must be a finite speed > 0 m/s, got {amp}"
        )));
    }
    if periods < 8 {
        return Err(AnalysisError::BadSetting(format!(
            "--periods must be at least 8 (a quarter is measured, a quarter before it checks the settling), got {periods}"
        )));
    }
    let time = &loaded.scenario.time;
    let dt = time.dt_s;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(loaded
            .error("time.dt_s", format!("must be a step > 0 s, got {dt}"))
            .into());
    }
    // At least 8 samples per period: fewer and the DFT of a sampled sinusoid is no test.
    if w * dt > TAU / 8.0 {
        return Err(AnalysisError::BadSetting(format!(
            "omega = {w} rad/s is too fast for dt = {dt} s: {:.1} samples per period, at least 8 needed",
            TAU / (w * dt)
        )));
    }
    let vehicles = linearise_population(loaded, pop)?;

    let duration = f64::from(periods) * TAU / w;
    // Whole steps covering the periods (1e-9: 40 periods must not round up to an extra step).
    let steps = (duration / dt - 1e-9).ceil().max(1.0) as u64;
    let end_s = steps as f64 * dt;
    let main_window = DftWindow::last_quarter(w, 0.0, end_s)?;
    let span = main_window.end_s - main_window.start_s;
    let before_window = DftWindow::new(w, main_window.start_s - span, main_window.start_s)?;
    let n = pop.len();
    let mut measure = Measure {
        main: AmplitudeAccumulator::new(AmplitudeConfig::dft(main_window, dt), n)?,
        before: AmplitudeAccumulator::new(AmplitudeConfig::dft(before_window, dt), n)?,
        spacing: AmplitudeAccumulator::new(AmplitudeConfig::dft(main_window, dt), n)?,
        spacing_m: Vec::with_capacity(n),
        collision: None,
    };
    let leader = Leader {
        v_star_mps: pop.v_star_mps,
        length_m: pop.vehicles[0].length_m,
        perturbations: vec![Perturbation::Sine {
            amplitude_mps: amp,
            omega_rad_s: w,
            start_s: 0.0,
            end_s: None,
        }],
        trace: None,
    };
    let run_settings = RunSettings {
        method: time.method.into(),
        dt_s: dt,
        steps,
        record_every: 1,
        on_collision: OnCollision::Stop,
        scenario_name: loaded.scenario.name.clone(),
        seed: loaded.scenario.seed,
    };
    let mut sim = Simulation::new(pop, Some(leader), Vec::new(), run_settings)?;
    let run_end = sim.run(&mut [&mut measure], cancel)?;
    if let EndReason::NonFinite { t_s, vehicle } = run_end.reason {
        return Err(AnalysisError::NonFinite { t_s, vehicle });
    }
    let end = measure.collision.unwrap_or(ValidationEnd::Completed);
    let main = measure.main.finish();
    let before = measure.before.finish();
    let spacing = measure.spacing.finish();
    let reports = Reports {
        main: &main,
        before: &before,
        spacing: &spacing,
    };
    Ok(compare(
        loaded, pop, settings, &vehicles, &reports, end, dt, end_s,
    ))
}

/// The three DFT measurements of a validation run.
struct Reports<'a> {
    /// Speeds over the measured window.
    main: &'a AmplitudeReport,
    /// Speeds over the same number of periods before it.
    before: &'a AmplitudeReport,
    /// Spacings over the measured window.
    spacing: &'a AmplitudeReport,
}

#[allow(clippy::too_many_arguments)]
fn compare(
    loaded: &LoadedScenario,
    pop: &Population,
    settings: &ValidationSettings,
    vehicles: &[LinearisedVehicle],
    reports: &Reports<'_>,
    end: ValidationEnd,
    dt: f64,
    end_s: f64,
) -> Validation {
    let (main, before) = (reports.main, reports.before);
    let w = settings.omega_rad_s;
    // The leader's position amplitude: its speed amplitude over ω.
    let position_amplitude_m = settings.amplitude_mps / w;
    let spacing_of = |i: usize| {
        reports
            .spacing
            .vehicles
            .get(i)
            .and_then(|v| v.speed_amplitude_mps)
    };
    let amp_of = |i: usize| main.vehicles.get(i).and_then(|v| v.speed_amplitude_mps);
    let phase_of = |i: usize| main.vehicles.get(i).and_then(|v| v.phase_rad);
    let leader_amp = amp_of(0);
    let mut product = Complex::new(1.0, 0.0);
    let mut rows = Vec::with_capacity(vehicles.len());
    let mut max_pred = settings.amplitude_mps;
    for v in vehicles {
        let i = v.vehicle;
        let t = v.transfer(w);
        let spacing_predicted_m =
            position_amplitude_m * product.abs() * v.one_minus_transfer(w).abs();
        let spacing_amplitude_m = spacing_of(i);
        let locally_stable = local_stability(&v.gains).stable;
        product = product * t;
        max_pred = max_pred.max(settings.amplitude_mps * product.abs());
        let (a_i, a_prev) = (amp_of(i), amp_of(i - 1));
        let ratio = a_i.zip(a_prev).and_then(|(a, b)| (b > 0.0).then(|| a / b));
        let cumulative = a_i
            .zip(leader_amp)
            .and_then(|(a, b)| (b > 0.0).then(|| a / b));
        let phase = phase_of(i)
            .zip(phase_of(i - 1))
            .map(|(p, q)| wrap_rad(p - q));
        let cumulative_phase = phase_of(i).zip(phase_of(0)).map(|(p, q)| wrap_rad(p - q));
        rows.push(VehicleValidation {
            vehicle: i,
            kind: v.kind,
            model: v.model,
            amplitude_mps: a_i,
            ratio,
            abs_t: t.abs(),
            ratio_rel_error: ratio.map(|r| r / t.abs() - 1.0),
            phase_rad: phase,
            arg_t_rad: t.arg(),
            phase_error_rad: phase.map(|p| wrap_rad(p - t.arg())),
            spacing_amplitude_m,
            spacing_predicted_m,
            spacing_rel_error: spacing_amplitude_m.map(|a| a / spacing_predicted_m - 1.0),
            locally_stable,
            cumulative,
            cumulative_predicted: product.abs(),
            cumulative_rel_error: cumulative.map(|c| c / product.abs() - 1.0),
            cumulative_phase_rad: cumulative_phase,
            cumulative_arg_rad: product.arg(),
        });
    }
    let max_abs = |f: &dyn Fn(&VehicleValidation) -> Option<f64>| {
        rows.iter()
            .filter_map(f)
            .map(f64::abs)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    };
    let settling = main
        .vehicles
        .iter()
        .zip(&before.vehicles)
        .map(
            |(a, b)| match (a.speed_amplitude_mps, b.speed_amplitude_mps) {
                (Some(a), Some(b)) if a > 0.0 => Some((a - b).abs() / a),
                _ => None,
            },
        )
        .try_fold(0.0_f64, |m, x| x.map(|x| m.max(x)));
    Validation {
        scenario: loaded.scenario.name.clone(),
        omega_rad_s: w,
        amplitude_mps: settings.amplitude_mps,
        v_star_mps: pop.v_star_mps,
        dt_s: dt,
        method: format!("{:?}", loaded.scenario.time.method).to_lowercase(),
        periods: settings.periods,
        duration_s: end_s,
        window_start_s: main.window_start_s,
        window_end_s: main.window_end_s.unwrap_or(end_s),
        // Whole periods by construction; the rounding only removes float noise.
        window_periods: ((main.window_end_s.unwrap_or(end_s) - main.window_start_s) * w / TAU)
            .round(),
        samples: main.samples,
        end,
        leader_amplitude_mps: leader_amp,
        max_abs_ratio_rel_error: max_abs(&|r| r.ratio_rel_error),
        max_abs_cumulative_rel_error: max_abs(&|r| r.cumulative_rel_error),
        max_abs_phase_error_rad: max_abs(&|r| r.phase_error_rad),
        max_spacing_rel_error: max_abs(&|r| r.spacing_rel_error),
        locally_unstable: rows
            .iter()
            .filter(|r| !r.locally_stable)
            .map(|r| r.vehicle)
            .collect(),
        vehicles: rows,
        predicted_max_amplitude_mps: max_pred,
        settling_rel_change: settling,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn loaded(text: &str) -> LoadedScenario {
        LoadedScenario::from_text(text, "t.json", Path::new(".")).unwrap()
    }

    /// A CAV with θ = 0.3 s of V2V delay: `T = k3 jω e^{−jωθ} / (−ω² + jω (k2 + k3))` at
    /// k1 = 0; by hand `|T| = k3 / |jω + k2 + k3|` and `1 − T = (jω + k2 + k3 − k3 e^{−jωθ}) /
    /// (jω + k2 + k3)`.
    #[test]
    fn split_delay_cav_by_hand() {
        let l = loaded(
            r#"{"format": 1, "name": "s", "equilibrium_speed_mps": 20.1168,
            "vehicles": [{"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0, "k2": 1, "k3": 0.5, "comm_delay_s": 0.3}},
                         {"type": "hdv", "count": 3, "model": {"type": "fvdm", "alpha_per_s": 0.04, "beta_per_s": 0.185, "tau_s": 1.0, "spacing_m": 30.125}}],
            "time": {"dt_s": 0.05, "duration_s": 10}}"#,
        );
        let pop = stopgo_scenario::build_population(&l).unwrap();
        let v = linearise_population(&l, &pop).unwrap();
        assert!(!v[0].is_single_delay());
        let w = 0.3_f64;
        let (k2, k3, th) = (1.0, 0.5, 0.3);
        let d = Complex::new(k2 + k3, w);
        let one_minus = (d - Complex::new(k3, 0.0) * Complex::cis(-w * th)) / d;
        assert!((v[0].transfer(w).abs() - k3 / d.abs()).abs() < 1e-15);
        assert!((v[0].one_minus_transfer(w).abs() - one_minus.abs()).abs() < 1e-15);
        let a = analyze_vehicles(&l, &v, &[0.1, w, 0.5]).unwrap();
        assert!((a.cav[0].abs_one_minus_t[1] - one_minus.abs()).abs() < 1e-15);
        // The recount agrees with stopgo-freq's own counts where they must: |T_A| is the same
        // as without delay, so n_stable is unchanged.
        let undelayed = linearise_population(&l, &pop)
            .unwrap()
            .iter()
            .map(|x| PlatoonVehicle::new(x.vehicle, x.kind, x.gains))
            .collect::<Vec<_>>();
        let b = analyze_platoon(&undelayed, 2.0, &[0.1, w, 0.5]).unwrap();
        assert_eq!(a.n_stable, b.n_stable);
        assert_eq!(a.n_stable_min, b.n_stable_min);
        assert!(gain_search_chain(&l, &v).is_err());
    }

    /// docs/model.md §5b in the time domain: on a chain of linear laws (a CAV, then delayed
    /// linear drivers, one string unstable) each vehicle's measured spacing amplitude is
    /// `(A/ω) |Π_{j<i} T_j| |1 − T_i|` to 1e-6; the models are linear, so only the step and
    /// the settling are left.
    #[test]
    fn spacing_amplitudes_of_a_linear_chain_match_the_prediction() {
        let l = loaded(
            r#"{"format": 1, "name": "lin", "equilibrium_speed_mps": 20,
            "vehicles": [
              {"type": "cav", "count": 1, "controller": {"type": "linear", "k1": 0.2, "k2": 0.6, "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7}},
              {"type": "hdv", "count": 3, "model": {"type": "linear", "k1": [0.05, 0.1, 0.08], "k2": [0.04, 0.3, 0.1], "k3": [0.2, 0.4, 0.3], "tau_s": [0.8, 0.4, 0.6], "spacing_m": 30}}],
            "time": {"dt_s": 0.05, "duration_s": 10}}"#,
        );
        let pop = stopgo_scenario::build_population(&l).unwrap();
        let s = ValidationSettings {
            omega_rad_s: 0.25,
            amplitude_mps: 0.5,
            periods: 60,
        };
        let v = validate(&l, &pop, &s, &AtomicBool::new(false)).unwrap();
        assert_eq!(v.end, ValidationEnd::Completed);
        assert!(v.locally_unstable.is_empty());
        for r in &v.vehicles {
            let e = r.spacing_rel_error.unwrap();
            assert!(e.abs() < 1e-6, "vehicle {}: {e:e}", r.vehicle);
            assert!(r.spacing_predicted_m > 0.1, "{}", r.spacing_predicted_m);
        }
        assert!(v.max_spacing_rel_error.unwrap() < 1e-6);
        // The prediction by hand for the CAV (the first follower): (A/ω) |1 − T_A|, with
        // 1 − T_A = (s² + (k2 + k1 λ2) s) / (s² + K s + k1).
        let w = 0.25_f64;
        let (k1, k2, k3, l2) = (0.2, 0.6, 0.5, 1.125);
        let num = Complex::new(-w * w, (k2 + k1 * l2) * w);
        let den = Complex::new(k1 - w * w, (k2 + k3 + k1 * l2) * w);
        let by_hand = 0.5 / w * (num / den).abs();
        assert!((v.vehicles[0].spacing_predicted_m / by_hand - 1.0).abs() < 1e-14);
    }

    /// A linear CAV whose acceleration lags its command (τ_a = 0.6 s), and a lagged human
    /// driver behind it, against docs/model.md §5b's
    /// `T_A = (k1 + k3 s) / (τ_a s³ + s² + K s + k1)`: the measured ratios, phases and spacings
    /// within 1e-6 of the lagged prediction, which differs from the unlagged one by far more.
    #[test]
    fn a_lagged_linear_cav_follows_the_lagged_transfer_function() {
        let l = loaded(
            r#"{"format": 1, "name": "lag", "equilibrium_speed_mps": 20,
            "vehicles": [
              {"type": "cav", "count": 1, "actuator_lag_s": 0.6, "controller": {"type": "linear", "k1": 0.2, "k2": 0.6, "k3": 0.5, "lambda2_s": 1.125, "lambda3_m": 7}},
              {"type": "hdv", "count": 2, "actuator_lag_s": 0.3, "model": {"type": "linear", "k1": 0.05, "k2": 0.3, "k3": 0.3, "tau_s": 0.5, "spacing_m": 30}}],
            "time": {"dt_s": 0.05, "duration_s": 10}}"#,
        );
        let pop = stopgo_scenario::build_population(&l).unwrap();
        let w = 0.4_f64;
        let s = ValidationSettings {
            omega_rad_s: w,
            amplitude_mps: 0.5,
            periods: 60,
        };
        let v = validate(&l, &pop, &s, &AtomicBool::new(false)).unwrap();
        assert_eq!(v.end, ValidationEnd::Completed);
        assert!(v.locally_unstable.is_empty());
        for r in &v.vehicles {
            let (e, p, g) = (
                r.ratio_rel_error.unwrap(),
                r.phase_error_rad.unwrap(),
                r.spacing_rel_error.unwrap(),
            );
            assert!(e.abs() < 1e-6, "vehicle {}: ratio {e:e}", r.vehicle);
            assert!(p.abs() < 1e-6, "vehicle {}: phase {p:e}", r.vehicle);
            assert!(g.abs() < 1e-6, "vehicle {}: spacing {g:e}", r.vehicle);
        }
        // By hand, the CAV: |T_A(jω)| = |k1 + j k3 ω| / |k1 − ω² + j(Kω − τ_a ω³)|.
        let (k1, k2, k3, l2, lag) = (0.2, 0.6, 0.5, 1.125, 0.6);
        let k = k2 + k3 + k1 * l2;
        let num = Complex::new(k1, k3 * w);
        let lagged = (num / Complex::new(k1 - w * w, k * w - lag * w.powi(3))).abs();
        let unlagged = (num / Complex::new(k1 - w * w, k * w)).abs();
        assert!((v.vehicles[0].abs_t / lagged - 1.0).abs() < 1e-14);
        assert!((v.vehicles[0].ratio.unwrap() / unlagged - 1.0).abs() > 0.05);
    }

    /// Jiang's driver past its critical delay: validate names it and never calls it settled.
    #[test]
    fn a_locally_unstable_driver_is_named() {
        let l = loaded(
            r#"{"format": 1, "name": "jiang", "equilibrium_speed_mps": 20.1168,
            "vehicles": [{"type": "hdv", "count": 2, "model": {"type": "fvdm", "alpha_per_s": 0.41, "beta_per_s": 0.5, "tau_s": [0.5, 1.2], "spacing_m": 30.125}}],
            "time": {"dt_s": 0.05, "duration_s": 10}}"#,
        );
        let pop = stopgo_scenario::build_population(&l).unwrap();
        let s = ValidationSettings {
            omega_rad_s: 0.5,
            amplitude_mps: 0.01,
            periods: 8,
        };
        let v = validate(&l, &pop, &s, &AtomicBool::new(false)).unwrap();
        assert_eq!(v.locally_unstable, vec![2]);
    }

    #[test]
    fn phase_wrap() {
        assert!((wrap_rad(3.5 * PI) + 0.5 * PI).abs() < 1e-12);
        assert!((wrap_rad(-0.25) + 0.25).abs() < 1e-15);
        assert!((wrap_rad(PI) - PI).abs() < 1e-15);
    }
}

#[cfg(test)]
mod reference_tests {
    use super::*;
    use serde_json::Value;
    use std::path::Path;
    use stopgo_testdata::reference;

    /// Vehicle i's own measured phase against the leader's sine (whose phase is 0).
    fn phase_of(v: &Validation, vehicle: usize) -> f64 {
        v.vehicles
            .iter()
            .find(|r| r.vehicle == vehicle)
            .and_then(|r| r.cumulative_phase_rad)
            .unwrap()
    }

    fn floats(v: &Value) -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    }

    /// The oracle's six heterogeneous delayed FVDM drivers behind a sine leader at ω = 0.2
    /// rad/s on its own grid (320 steps per period, 40 periods, the last 10 measured): the
    /// measured amplitudes and phases must be the oracle's, nonlinearity included.
    #[test]
    fn six_delayed_drivers_match_the_oracle() {
        let r = reference("td_hdv_het_delay_w0.2.json");
        let veh = r["vehicles"].as_array().unwrap();
        let list = |k: &str| {
            veh.iter()
                .map(|v| v[k].as_f64().unwrap())
                .collect::<Vec<_>>()
        };
        let scenario = serde_json::json!({
            "format": 1, "name": "td-reference", "equilibrium_speed_mps": r["v_star"],
            "vehicles": [{"type": "hdv", "count": veh.len(), "model": {"type": "fvdm",
                "alpha_per_s": list("alpha"), "beta_per_s": list("beta"), "tau_s": list("tau"),
                "spacing_m": list("h_eq")}}],
            "time": {"dt_s": r["h"], "duration_s": 10.0}
        });
        let loaded = LoadedScenario::from_value(
            scenario.clone(),
            scenario.to_string(),
            "td.json",
            Path::new("."),
        )
        .unwrap();
        let pop = stopgo_scenario::build_population(&loaded).unwrap();
        let omega = r["omega"].as_f64().unwrap();
        let mut checked = false;
        for res in r["results"].as_array().unwrap() {
            let a = res["A"].as_f64().unwrap();
            if a != 0.01 {
                continue;
            }
            let s = ValidationSettings {
                omega_rad_s: omega,
                amplitude_mps: a,
                periods: 40,
            };
            let v = validate(&loaded, &pop, &s, &AtomicBool::new(false)).unwrap();
            assert_eq!(v.end, ValidationEnd::Completed);
            assert_eq!(v.samples, 3200, "10 periods of 320 samples");
            let (amp, phase) = (floats(&res["amp"]), floats(&res["phase"]));
            let (abs_t, arg_t) = (floats(&r["absT_linear"]), floats(&r["argT_linear"]));
            let (rel_ratio, rel_cum) = (
                floats(&res["relerr_ratio_vs_linear"]),
                floats(&res["relerr_cum_vs_linear"]),
            );
            let dphase = floats(&res["dphase"]);
            assert!((v.leader_amplitude_mps.unwrap() / amp[0] - 1.0).abs() < 1e-12);
            for (k, row) in v.vehicles.iter().enumerate() {
                // Measured: the same nonlinear run as the oracle's (measured 4e-11 apart).
                assert!(
                    (row.amplitude_mps.unwrap() / amp[k + 1] - 1.0).abs() < 1e-9,
                    "vehicle {}",
                    row.vehicle
                );
                let own = phase_of(&v, row.vehicle);
                assert!(
                    wrap_rad(own - phase[k + 1]).abs() < 1e-8,
                    "vehicle {} phase",
                    row.vehicle
                );
                assert!(wrap_rad(row.phase_rad.unwrap() - dphase[k]).abs() < 1e-8);
                // Predicted: the oracle's linear |T_i|, arg T_i.
                assert!(
                    (row.abs_t - abs_t[k]).abs() < 1e-10
                        && (row.arg_t_rad - arg_t[k]).abs() < 1e-10
                );
                // So the errors of the linear prediction are the oracle's too (≈ 3e-5 per
                // vehicle at A = 0.01 m/s: the model's own nonlinearity).
                assert!((row.ratio_rel_error.unwrap() - rel_ratio[k]).abs() < 1e-8);
                assert!((row.cumulative_rel_error.unwrap() - rel_cum[k]).abs() < 1e-8);
            }
            assert!(
                v.settling_rel_change.unwrap() < 1e-7,
                "settling {:?}",
                v.settling_rel_change
            );
            checked = true;
        }
        assert!(checked, "the reference has a run at A = 0.01 m/s");
    }
}
