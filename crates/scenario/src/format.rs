//! The scenario file, format 1 (SPEC §3): its serde types, parsing with the JSON path of every
//! error, and the checks of everything a user can get wrong before anything runs.

use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use stopgo_model::{CavControllerSpec, HdvModelSpec, OptimalVelocity};

use crate::list_for_object;

/// Why a scenario was refused. Always bad input (exit status 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{}", location_prefix(.path, .line_col), shorten_quotes(.message))]
pub struct ScenarioError {
    /// The file (or `<inline>`).
    pub file: String,
    /// JSON path of the field, e.g. `vehicles[1].model.alpha_per_s` (empty: the whole file).
    pub path: String,
    /// Line and column of a syntax error.
    pub line_col: Option<(usize, usize)>,
    pub message: String,
}

/// Longest quoted piece of the input a message repeats, in characters.
const MAX_QUOTED_CHARS: usize = 60;

/// serde quotes the offending input (`unknown variant `…``, `invalid type: string "…"`):
/// a megabyte-long string must not become a megabyte-long message.
fn shorten_quotes(message: &str) -> std::borrow::Cow<'_, str> {
    if message.len() <= 2 * MAX_QUOTED_CHARS {
        return message.into();
    }
    let mut out = String::with_capacity(4 * MAX_QUOTED_CHARS);
    let mut open: Option<char> = None;
    let mut inside = 0usize;
    for c in message.chars() {
        match open {
            Some(q) if c == q => {
                if inside > MAX_QUOTED_CHARS {
                    out.push_str(&format!("… ({inside} characters)"));
                }
                out.push(c);
                open = None;
            }
            Some(_) => {
                inside += 1;
                if inside <= MAX_QUOTED_CHARS {
                    out.push(c);
                }
            }
            None => {
                out.push(c);
                if c == '`' || c == '"' {
                    open = Some(c);
                    inside = 0;
                }
            }
        }
    }
    if inside > MAX_QUOTED_CHARS && open.is_some() {
        out.push_str(&format!("… ({inside} characters)"));
    }
    out.into()
}

fn location_prefix(path: &str, line_col: &Option<(usize, usize)>) -> String {
    match (path.is_empty(), line_col) {
        (_, Some((l, c))) => format!("line {l}, column {c}: "),
        (true, None) => String::new(),
        (false, None) => format!("{path}: "),
    }
}

/// The road.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Road {
    /// Vehicle 0 is the leader, driven by `leader.perturbation`.
    #[default]
    Open,
    /// A circle: every vehicle follows its predecessor, vehicle 0 follows the last.
    Ring { length_m: f64 },
}

/// One change of the open-road leader's speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum PerturbationSpec {
    /// `A sin(ω (t − start))` while `start ≤ t < end` (end null: forever).
    Sine {
        amplitude_mps: f64,
        omega_rad_s: f64,
        #[serde(default)]
        start_s: f64,
        #[serde(default)]
        end_s: Option<f64>,
    },
    /// Brake at `decel_mps2` for `duration_s`, then recover at `recover_mps2` (default 1).
    Brake {
        decel_mps2: f64,
        start_s: f64,
        duration_s: f64,
        #[serde(default = "one")]
        recover_mps2: f64,
    },
    /// A jump of the speed by `delta_mps` at `start_s`.
    Step {
        delta_mps: f64,
        #[serde(default)]
        start_s: f64,
    },
    /// A measured speed trace: CSV with columns `t,v` (absolute speed, m/s), path relative to
    /// the scenario file; it replaces v* as the base speed, other perturbations add to it.
    Trace { csv: PathBuf },
}

fn one() -> f64 {
    1.0
}
fn five() -> f64 {
    5.0
}
fn three() -> f64 {
    3.0
}
fn two() -> f64 {
    2.0
}
fn one_u64() -> u64 {
    1
}

/// The open-road leader.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LeaderSpec {
    #[serde(default = "five")]
    pub length_m: f64,
    #[serde(default)]
    pub perturbation: Vec<PerturbationSpec>,
}

impl Default for LeaderSpec {
    fn default() -> Self {
        LeaderSpec {
            length_m: 5.0,
            perturbation: Vec::new(),
        }
    }
}

/// Overrides one vehicle's acceleration for a while (any road).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub vehicle: usize,
    pub accel_mps2: f64,
    pub start_s: f64,
    pub duration_s: f64,
}

/// Human-driven or automated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GroupKind {
    Hdv,
    Cav,
}

/// A group of consecutive vehicles sharing a model (parameters may vary per vehicle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehicleGroup {
    #[serde(rename = "type")]
    pub kind: GroupKind,
    pub count: usize,
    #[serde(default = "five")]
    pub length_m: f64,
    /// HDV groups: the driver model, optionally with its acceleration noise (`noise`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<HdvModelWithNoise>")]
    pub model: Option<Value>,
    /// CAV groups: the controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<CavControllerSpec>")]
    pub controller: Option<Value>,
    /// `[a_min, a_max]` of eq. 2, m/s²; null: unbounded.
    #[serde(default)]
    pub accel_bounds_mps2: Option<[f64; 2]>,
    /// CAV groups: age of the predecessor data, s (may also be given in the controller).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comm_delay_s: Option<f64>,
    /// First-order lag between the law's command and the vehicle's acceleration,
    /// `τ_a ȧ = u − a`, s (≥ 0; default 0, none). Any group: a CAV's actuator, or a human's
    /// car. The frequency domain includes it (MODEL.md §5b).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_lag_s: Option<f64>,
    /// `cacc`/`cacc_multi` groups: the V2V link's message rate, loss and timeout (default:
    /// every message arrives, continuously). The latency is the controller's
    /// `comm_delay_s`. docs/imperfections.md has the models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v2v: Option<crate::imperfections::V2vLink>,
    /// CAV groups: what the CAV measures (gap, relative speed, own speed): an update rate,
    /// white Gaussian noise per measurement and an optional constant-velocity Kalman filter
    /// (default: exact, continuous). docs/imperfections.md has the models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<crate::imperfections::Perception>,
}

/// A human driver's acceleration noise (SPEC §7), added to the model's acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum NoiseSpec {
    /// An Ornstein–Uhlenbeck process: stationary sd `sd_mps2`, autocorrelation
    /// `e^{−|Δt|/correlation_s}`; one seeded stream per driver, held within a step.
    Ou(crate::imperfections::OuNoise),
}

impl NoiseSpec {
    /// The process the simulation runs.
    pub fn ou(&self) -> stopgo_sim::OuNoise {
        match self {
            NoiseSpec::Ou(n) => (*n).into(),
        }
    }
}

/// The schema of an HDV group's `model`: each model's, with the optional `noise` beside its
/// fields (the file's form; it is parsed in two parts, the noise apart from the model). Not
/// `#[serde(flatten)]`: that would drop each model's `additionalProperties: false`.
struct HdvModelWithNoise;

impl JsonSchema for HdvModelWithNoise {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "HdvModelWithNoise".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut schema = HdvModelSpec::json_schema(generator);
        let noise = serde_json::to_value(generator.subschema_for::<Option<NoiseSpec>>())
            .unwrap_or(Value::Bool(true));
        let mut noise = noise;
        if let Some(obj) = noise.as_object_mut() {
            obj.insert(
                "description".into(),
                "Acceleration noise of each driver of the group (default: none).".into(),
            );
        }
        let variants = schema
            .as_object_mut()
            .and_then(|o| o.get_mut("oneOf"))
            .and_then(Value::as_array_mut);
        for variant in variants.into_iter().flatten() {
            if let Some(props) = variant.get_mut("properties").and_then(Value::as_object_mut) {
                props.insert("noise".into(), noise.clone());
            }
        }
        schema
    }
}

/// The initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Initial {
    /// Every vehicle at its equilibrium spacing and speed; the history before t = 0 is the
    /// equilibrium motion. On a ring, `position_noise_m` adds a seeded normal offset (sd, m).
    Equilibrium {
        #[serde(default)]
        position_noise_m: Option<f64>,
    },
}

impl Default for Initial {
    fn default() -> Self {
        Initial::Equilibrium {
            position_noise_m: None,
        }
    }
}

pub use stopgo_sim::OnCollision;

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum MethodSpec {
    Euler,
    Heun,
    #[default]
    Rk4,
}

impl From<MethodSpec> for stopgo_dde::Method {
    fn from(m: MethodSpec) -> Self {
        match m {
            MethodSpec::Euler => stopgo_dde::Method::Euler,
            MethodSpec::Heun => stopgo_dde::Method::Heun,
            MethodSpec::Rk4 => stopgo_dde::Method::Rk4,
        }
    }
}

/// Time grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub dt_s: f64,
    pub duration_s: f64,
    #[serde(default)]
    pub method: MethodSpec,
    /// Steps between recorded frames (CSV rows, MCAP messages); the summary uses every step.
    #[serde(default = "one_u64")]
    pub record_every: u64,
}

/// Safety thresholds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    #[serde(default = "three")]
    pub ttc_threshold_s: f64,
    #[serde(default)]
    pub spacing_min_m: Option<f64>,
    #[serde(default)]
    pub spacing_max_m: Option<f64>,
}

impl Default for SafetySpec {
    fn default() -> Self {
        SafetySpec {
            ttc_threshold_s: 3.0,
            spacing_min_m: None,
            spacing_max_m: None,
        }
    }
}

/// Most frequencies `{"geomspace": [lo, hi, n]}` may ask for (8 MB per array over the grid).
pub const MAX_GEOMSPACE_POINTS: usize = 1_000_000;

/// A frequency grid: a list, or `{"geomspace": [lo, hi, n]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(untagged)]
pub enum OmegaGrid {
    List(Vec<f64>),
    Geomspace { geomspace: (f64, f64, usize) },
}

impl Default for OmegaGrid {
    fn default() -> Self {
        OmegaGrid::Geomspace {
            geomspace: (0.001, 2.0, 500),
        }
    }
}

/// Frequency-domain settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// η = allowed spacing deviation / disturbance position amplitude (MODEL.md §5).
    #[serde(default = "two")]
    pub eta: f64,
    #[serde(default)]
    pub omega_rad_s: OmegaGrid,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        AnalysisSpec {
            eta: 2.0,
            omega_rad_s: OmegaGrid::default(),
        }
    }
}

/// A vehicle entering or leaving the lane during the run (SPEC §7 `events`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum EventSpec {
    /// A vehicle enters the lane in front of vehicle `ahead_of` (an id) at bumper-to-bumper
    /// gap `gap_m` to it and speed `speed_mps`, having driven at that speed before; it takes
    /// the next free id (the vehicle count, then one more per earlier cut-in).
    CutIn {
        t_s: f64,
        ahead_of: usize,
        gap_m: f64,
        speed_mps: f64,
        /// The entering vehicle: a group of `vehicles` without `count`.
        vehicle: EventVehicle,
    },
    /// Vehicle `vehicle` (an id, not the leader) leaves the lane.
    CutOut { t_s: f64, vehicle: usize },
}

impl EventSpec {
    pub fn t_s(&self) -> f64 {
        match self {
            EventSpec::CutIn { t_s, .. } | EventSpec::CutOut { t_s, .. } => *t_s,
        }
    }
}

/// The vehicle of a cut-in: the fields of a [`VehicleGroup`] but `count`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EventVehicle {
    #[serde(rename = "type")]
    pub kind: GroupKind,
    #[serde(default = "five")]
    pub length_m: f64,
    /// HDV: the driver model, optionally with its acceleration noise (`noise`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<HdvModelWithNoise>")]
    pub model: Option<Value>,
    /// CAV: the controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<CavControllerSpec>")]
    pub controller: Option<Value>,
    #[serde(default)]
    pub accel_bounds_mps2: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comm_delay_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_lag_s: Option<f64>,
    /// `cacc`/`cacc_multi`: the V2V link, as a group's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v2v: Option<crate::imperfections::V2vLink>,
    /// CAV: the sensors, as a group's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<crate::imperfections::Perception>,
}

impl EventVehicle {
    /// As a group of one vehicle.
    pub fn group(&self) -> VehicleGroup {
        VehicleGroup {
            kind: self.kind,
            count: 1,
            length_m: self.length_m,
            model: self.model.clone(),
            controller: self.controller.clone(),
            accel_bounds_mps2: self.accel_bounds_mps2,
            comm_delay_s: self.comm_delay_s,
            actuator_lag_s: self.actuator_lag_s,
            v2v: self.v2v,
            perception: self.perception,
        }
    }
}

/// A scenario file, format 1 (SPEC §3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Always 1.
    pub format: u32,
    pub name: String,
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub road: Road,
    #[serde(default)]
    pub optimal_velocity: OptimalVelocity,
    /// v*: required on an open road; on a ring it follows from the spacing unless given.
    #[serde(default)]
    pub equilibrium_speed_mps: Option<f64>,
    /// Open road only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leader: Option<LeaderSpec>,
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
    /// Cut-ins and cut-outs, in time order (SPEC §7; open road only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<EventSpec>,
    /// Groups, in order from the front.
    pub vehicles: Vec<VehicleGroup>,
    #[serde(default)]
    pub initial: Initial,
    #[serde(default)]
    pub on_collision: OnCollision,
    pub time: TimeSpec,
    #[serde(default)]
    pub safety: SafetySpec,
    #[serde(default)]
    pub analysis: AnalysisSpec,
}

/// The JSON Schema of the format, for editors.
pub fn json_schema() -> Value {
    scenario_schema().clone()
}

/// The schema, built once: every scenario a sweep checks is walked beside it.
fn scenario_schema() -> &'static Value {
    static SCHEMA: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(list_for_object::schema_of::<Scenario>)
}

/// A parsed scenario with its models parsed too, and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    /// Per group, the HDV model or CAV controller.
    pub groups: Vec<GroupModel>,
    /// Per group, its drivers' acceleration noise (`model.noise`), if any.
    pub noise: Vec<Option<stopgo_sim::OuNoise>>,
    /// Per event, the entering vehicle's model (None for a cut-out).
    pub event_models: Vec<Option<GroupModel>>,
    /// Per event, the entering driver's acceleration noise, if any.
    pub event_noise: Vec<Option<stopgo_sim::OuNoise>>,
    /// The scenario text as read (for logs that explain themselves).
    pub text: String,
    /// Name used in messages.
    pub file: String,
    /// Folder that relative paths (a trace) are read from.
    pub base_dir: PathBuf,
}

/// A group's parsed model.
#[derive(Debug, Clone, PartialEq)]
pub enum GroupModel {
    Hdv(HdvModelSpec),
    Cav(CavControllerSpec),
}

/// Why a scenario's counts cannot be added up.
pub(crate) const TOO_MANY_VEHICLES: &str = "the counts add up to more vehicles than can be counted";

impl Scenario {
    /// The vehicles of all groups (the open road's leader not included); None when the
    /// counts add up to more than a `usize` holds.
    pub fn vehicle_count(&self) -> Option<usize> {
        self.vehicles
            .iter()
            .try_fold(0usize, |n, g| n.checked_add(g.count))
    }
}

impl LoadedScenario {
    /// Reads and parses a scenario file (a regular file or a pipe such as `/dev/stdin`; a
    /// device such as `/dev/zero` would never end, and is refused).
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let fail = |message: String| ScenarioError {
            file: file.clone(),
            path: String::new(),
            line_col: None,
            message,
        };
        let text = read_text_file(path, MAX_SCENARIO_BYTES).map_err(fail)?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text(&text, &file, &base_dir)
    }

    /// Parses scenario text; `file` names it in messages. A leading byte-order mark (editors
    /// on Windows write one) is skipped; a key given twice in one object is refused.
    pub fn from_text(text: &str, file: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let value = parse_json_strict(text).map_err(|e| ScenarioError {
            file: file.to_string(),
            path: String::new(),
            line_col: Some((e.line(), e.column())),
            message: syntax_message(&e),
        })?;
        Self::from_value(value, text.to_string(), file, base_dir)
    }

    /// Parses an already decoded JSON value (sweeps edit scenarios as values).
    pub fn from_value(
        value: Value,
        text: String,
        file: &str,
        base_dir: &Path,
    ) -> Result<Self, ScenarioError> {
        let err = |path: String, message: String| ScenarioError {
            file: file.to_string(),
            path,
            line_col: None,
            message,
        };
        // serde would also take a struct from a list of its fields in order: a scenario is
        // an object, and so is every struct inside it.
        if !value.is_object() {
            return Err(err(
                String::new(),
                format!("a scenario is a JSON object, got {}", kind_of(&value)),
            ));
        }
        // A sweep file (SPEC §4) handed to a scenario command: say which command takes it.
        if value.get("axes").is_some() && value.get("vehicles").is_none() {
            return Err(err(
                String::new(),
                "this is a sweep file (it has `axes` and no `vehicles`): run it with \
                 `stopgo sweep FILE`"
                    .into(),
            ));
        }
        list_for_object::check(&value, scenario_schema())
            .map_err(|e| err(e.path, list_for_object::MESSAGE.into()))?;
        let scenario: Scenario = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            err(
                if path == "." { String::new() } else { path },
                plain_expectation(&e.into_inner().to_string()),
            )
        })?;
        if scenario.vehicle_count().is_none() {
            return Err(err("vehicles".into(), TOO_MANY_VEHICLES.into()));
        }
        if let OmegaGrid::Geomspace {
            geomspace: (_, _, n),
        } = scenario.analysis.omega_rad_s
        {
            // The grid is allocated (and analysed per vehicle) whole: a typo such as 1e12 is
            // refused here, not attempted.
            if n > MAX_GEOMSPACE_POINTS {
                return Err(err(
                    "analysis.omega_rad_s.geomspace".into(),
                    format!(
                        "{n} frequencies is more than a grid may hold ({MAX_GEOMSPACE_POINTS})"
                    ),
                ));
            }
        }
        let mut groups = Vec::with_capacity(scenario.vehicles.len());
        let mut noise = Vec::with_capacity(scenario.vehicles.len());
        for (i, g) in scenario.vehicles.iter().enumerate() {
            let (model, group_noise) = group_model(g, &format!("vehicles[{i}]"), file)?;
            groups.push(model);
            noise.push(group_noise);
        }
        let mut event_models = Vec::with_capacity(scenario.events.len());
        let mut event_noise = Vec::with_capacity(scenario.events.len());
        for (k, e) in scenario.events.iter().enumerate() {
            let (model, noise) = match e {
                EventSpec::CutIn { vehicle, .. } => {
                    let here = format!("events[{k}].vehicle");
                    let (model, noise) = group_model(&vehicle.group(), &here, file)?;
                    (Some(model), noise)
                }
                EventSpec::CutOut { .. } => (None, None),
            };
            event_models.push(model);
            event_noise.push(noise);
        }
        Ok(LoadedScenario {
            scenario,
            groups,
            noise,
            event_models,
            event_noise,
            text,
            file: file.to_string(),
            base_dir: base_dir.to_path_buf(),
        })
    }

    /// A ScenarioError for this file.
    pub fn error(&self, path: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            path: path.into(),
            line_col: None,
            message: message.into(),
        }
    }
}

/// A group's model (or controller) and its drivers' noise, checked; `here` names the group in
/// messages.
fn group_model(
    g: &VehicleGroup,
    here: &str,
    file: &str,
) -> Result<(GroupModel, Option<stopgo_sim::OuNoise>), ScenarioError> {
    let here = here.to_string();
    let err = |path: String, message: String| ScenarioError {
        file: file.to_string(),
        path,
        line_col: None,
        message,
    };
    if let Some(lag) = g.actuator_lag_s {
        if !(lag.is_finite() && lag >= 0.0) {
            return Err(err(
                format!("{here}.actuator_lag_s"),
                format!("must be a time ≥ 0 s, got {lag}"),
            ));
        }
    }
    let mut group_noise = None;
    let model = match (g.kind, &g.model, &g.controller) {
        (GroupKind::Hdv, Some(m), None) => {
            let mut m = m.clone();
            if let Some(n) = m.as_object_mut().and_then(|o| o.remove("noise")) {
                group_noise = Some(parse_noise(&n, &format!("{here}.model.noise"), file)?);
            }
            GroupModel::Hdv(tagged::<HdvModelSpec>(&m, &format!("{here}.model"), file)?)
        }
        (GroupKind::Cav, None, Some(c)) => {
            let mut c = c.clone();
            if let Some(d) = g.comm_delay_s {
                match c.as_object_mut() {
                    Some(obj) if obj.contains_key("comm_delay_s") => {
                        return Err(err(
                            format!("{here}.comm_delay_s"),
                            "given both here and in the controller: keep one".into(),
                        ))
                    }
                    Some(obj) => {
                        obj.insert("comm_delay_s".into(), Value::from(d));
                    }
                    None => {}
                }
            }
            GroupModel::Cav(tagged::<CavControllerSpec>(
                &c,
                &format!("{here}.controller"),
                file,
            )?)
        }
        (GroupKind::Hdv, None, _) => {
            return Err(err(here, "an hdv group needs a \"model\"".into()))
        }
        (GroupKind::Hdv, Some(_), Some(_)) => {
            return Err(err(
                format!("{here}.controller"),
                "an hdv group has a \"model\", not a \"controller\"".into(),
            ))
        }
        (GroupKind::Cav, _, None) => {
            return Err(err(here, "a cav group needs a \"controller\"".into()))
        }
        (GroupKind::Cav, Some(_), Some(_)) => {
            return Err(err(
                format!("{here}.model"),
                "a cav group has a \"controller\", not a \"model\"".into(),
            ))
        }
    };
    if g.kind == GroupKind::Hdv && g.comm_delay_s.is_some() {
        return Err(err(
            format!("{here}.comm_delay_s"),
            "only CAVs communicate; a human's delay is the model's tau_s".into(),
        ));
    }
    if let Some(link) = &g.v2v {
        check_v2v(link, &model, &format!("{here}.v2v"), file)?;
    }
    if let Some(p) = &g.perception {
        check_perception(p, g.kind, &format!("{here}.perception"), file)?;
    }
    Ok((model, group_noise))
}

/// A group's `perception`, checked: on a CAV only, rate > 0, sds ≥ 0, a Kalman filter's
/// acceleration sd > 0 with both measured sds > 0 (it weighs one against the other).
fn check_perception(
    p: &crate::imperfections::Perception,
    kind: GroupKind,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    let fail = |path: String, message: String| ScenarioError {
        file: file.to_string(),
        path,
        line_col: None,
        message,
    };
    if kind != GroupKind::Cav {
        return Err(fail(
            here.to_string(),
            "only a cav group has sensors; a human's perception is its model's delay".into(),
        ));
    }
    if !(p.rate_hz.is_finite() && p.rate_hz > 0.0) {
        return Err(fail(
            format!("{here}.rate_hz"),
            format!("must be a rate > 0 Hz, got {}", p.rate_hz),
        ));
    }
    for (field, sd, unit) in [
        ("gap_sd_m", p.gap_sd_m, "m"),
        ("relative_speed_sd_mps", p.relative_speed_sd_mps, "m/s"),
        ("speed_sd_mps", p.speed_sd_mps, "m/s"),
    ] {
        if !(sd.is_finite() && sd >= 0.0) {
            return Err(fail(
                format!("{here}.{field}"),
                format!("must be a standard deviation ≥ 0 {unit}, got {sd}"),
            ));
        }
    }
    if let crate::imperfections::PerceptionFilter::Kalman { accel_sd_mps2 } = p.filter {
        if !(accel_sd_mps2.is_finite() && accel_sd_mps2 > 0.0) {
            return Err(fail(
                format!("{here}.filter.kalman.accel_sd_mps2"),
                format!("must be a standard deviation > 0 m/s², got {accel_sd_mps2}"),
            ));
        }
        for (field, sd) in [
            ("gap_sd_m", p.gap_sd_m),
            ("relative_speed_sd_mps", p.relative_speed_sd_mps),
        ] {
            if sd == 0.0 {
                return Err(fail(
                    format!("{here}.{field}"),
                    "must be > 0 with a Kalman filter (an exact measurement needs none)".into(),
                ));
            }
        }
    }
    Ok(())
}

/// A group's `v2v`, checked: on a CACC only, rate > 0, timeout ≥ 0, probabilities in [0, 1].
fn check_v2v(
    link: &crate::imperfections::V2vLink,
    model: &GroupModel,
    here: &str,
    file: &str,
) -> Result<(), ScenarioError> {
    let fail = |path: String, message: String| ScenarioError {
        file: file.to_string(),
        path,
        line_col: None,
        message,
    };
    if !matches!(
        model,
        GroupModel::Cav(CavControllerSpec::Cacc(_) | CavControllerSpec::CaccMulti(_))
    ) {
        return Err(fail(
            here.to_string(),
            "only a cav group with a cacc or cacc_multi controller has a V2V link".into(),
        ));
    }
    if !(link.rate_hz.is_finite() && link.rate_hz > 0.0) {
        return Err(fail(
            format!("{here}.rate_hz"),
            format!("must be a rate > 0 Hz, got {}", link.rate_hz),
        ));
    }
    if let Some(t) = link.timeout_s {
        if !(t.is_finite() && t >= 0.0) {
            return Err(fail(
                format!("{here}.timeout_s"),
                format!("must be a time ≥ 0 s, got {t}"),
            ));
        }
    }
    for (field, p) in link.loss.iter().flat_map(|l| l.probabilities()) {
        if !(0.0..=1.0).contains(&p) {
            return Err(fail(
                format!("{here}.loss.{field}"),
                format!("must be a probability in [0, 1], got {p}"),
            ));
        }
    }
    Ok(())
}

/// A group's `model.noise`, checked: σ > 0 and θ > 0, finite.
fn parse_noise(v: &Value, here: &str, file: &str) -> Result<stopgo_sim::OuNoise, ScenarioError> {
    let fail = |path: String, message: String| ScenarioError {
        file: file.to_string(),
        path,
        line_col: None,
        message,
    };
    let spec: NoiseSpec = serde_path_to_error::deserialize(v).map_err(|e| {
        let inner = e.path().to_string();
        let path = if inner == "." {
            here.to_string()
        } else {
            format!("{here}.{inner}")
        };
        fail(path, plain_expectation(&e.into_inner().to_string()))
    })?;
    let n = spec.ou();
    for (field, value, unit) in [
        ("sd_mps2", n.sd_mps2, "an acceleration"),
        ("correlation_s", n.correlation_s, "a time"),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(fail(
                format!("{here}.ou.{field}"),
                format!("must be {unit} > 0, got {value}"),
            ));
        }
    }
    Ok(n)
}

/// Deserialises an internally tagged value with the path of the error kept: serde's tagged
/// enums buffer their content and lose the path, so the tag is read here and the variant
/// deserialised through a tagged wrapper with path tracking.
fn tagged<T: serde::de::DeserializeOwned>(
    v: &Value,
    here: &str,
    file: &str,
) -> Result<T, ScenarioError> {
    let fail = |path: String, message: String| ScenarioError {
        file: file.to_string(),
        path,
        line_col: None,
        message,
    };
    let Some(obj) = v.as_object() else {
        return Err(fail(
            here.to_string(),
            format!("expected an object with a \"type\", got {}", kind_of(v)),
        ));
    };
    if !obj.contains_key("type") {
        return Err(fail(format!("{here}.type"), "missing field `type`".into()));
    }
    // Deserialise the object with the tag removed into the variant through the enum: the
    // enum's error then names the field, and path_to_error gives its path within the object.
    match serde_path_to_error::deserialize::<_, T>(v) {
        Ok(t) => Ok(t),
        Err(e) => {
            let inner = e.path().to_string();
            let message = plain_expectation(&e.into_inner().to_string());
            // Tagged enums report field errors without a path: find the field named in the
            // message to say where it is.
            let field = field_in_message(&message)
                .filter(|f| obj.contains_key(f))
                .or_else(|| culprit_field::<T>(obj, &message));
            let path = match (inner.as_str(), field) {
                (".", Some(f)) => format!("{here}.{f}"),
                (".", None) => here.to_string(),
                (p, _) => format!("{here}.{p}"),
            };
            Err(fail(path, message))
        }
    }
}

/// The field of a tagged object whose value gives `message` (a wrong type such as
/// `"alpha_per_s": "fast"`, whose message names no field): each field is tried alone beside
/// the tag. A field of the right type fails only for the fields left out ("missing field"),
/// so the one that fails with the same message is the culprit. Only run on an error.
fn culprit_field<T: serde::de::DeserializeOwned>(
    obj: &serde_json::Map<String, Value>,
    message: &str,
) -> Option<String> {
    let tag = obj.get("type")?;
    obj.iter()
        .filter(|(k, _)| k.as_str() != "type")
        .find(|(k, v)| {
            let mut alone = serde_json::Map::new();
            alone.insert("type".into(), tag.clone());
            alone.insert((*k).clone(), (*v).clone());
            serde_json::from_value::<T>(Value::Object(alone))
                .err()
                .is_some_and(|e| plain_expectation(&e.to_string()) == message)
        })
        .map(|(k, _)| k.clone())
}

/// serde names Rust's integer types (`expected usize`); a scenario's author wrote JSON.
fn plain_expectation(message: &str) -> String {
    let mut out = message.to_string();
    for (rust, json) in [
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected f64", "expected a number"),
    ] {
        out = out.replace(rust, json);
    }
    out
}

/// The field a serde message is about (`unknown field `x``, `missing field `x``, or a parameter
/// error that starts with the field name).
fn field_in_message(message: &str) -> Option<String> {
    if let Some(start) = message.find('`') {
        let rest = &message[start + 1..];
        if let Some(end) = rest.find('`') {
            return Some(rest[..end].to_string());
        }
    }
    let word: String = message
        .chars()
        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
        .collect();
    (!word.is_empty()).then_some(word)
}

/// A JSON syntax error's message without serde_json's " at line L column C" (the position is
/// reported on its own).
pub fn syntax_message(e: &serde_json::Error) -> String {
    e.to_string()
        .split(" at line ")
        .next()
        .unwrap_or_default()
        .to_string()
}

/// What kind of JSON value `v` is, for messages ("a list", "an object", …).
pub fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}

/// Largest scenario file read, bytes (per-vehicle lists of a million vehicles fit easily).
pub const MAX_SCENARIO_BYTES: u64 = 1 << 30;

/// Reads a whole text file of at most `max_bytes`; refuses folders and devices up front.
pub(crate) fn read_text_file(path: &Path, max_bytes: u64) -> Result<String, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if meta.is_dir() {
        return Err("cannot read: is a directory, not a file".into());
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let kind = meta.file_type();
        if kind.is_char_device() || kind.is_block_device() || kind.is_socket() {
            return Err("cannot read: is a device, not a file".into());
        }
    }
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut bytes = Vec::new();
    f.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > max_bytes {
        return Err(format!(
            "cannot read: larger than {} MiB, more than any such file needs",
            max_bytes >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "cannot read: not UTF-8 text (byte {} is not valid)",
            e.utf8_error().valid_up_to()
        )
    })
}

/// Parses JSON text like `serde_json::from_str::<Value>`, but skips a leading byte-order mark
/// and refuses a key that appears twice in one object: `Value` would keep the last silently,
/// and a typo must not be silently ignored (SPEC §3). The error carries the line and column
/// of the second key. For every file stopgo reads as JSON (scenarios, sweeps).
pub fn parse_json_strict(text: &str) -> Result<Value, serde_json::Error> {
    use serde::de::DeserializeSeed;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut de = serde_json::Deserializer::from_str(text);
    let value = StrictValue {
        at: &JsonPath::Root,
    }
    .deserialize(&mut de)?;
    de.end()?;
    Ok(value)
}

/// Where a value sits, built only as deep as the parser is, rendered only for a message.
enum JsonPath<'a> {
    Root,
    Key(&'a JsonPath<'a>, &'a str),
    Index(&'a JsonPath<'a>, usize),
}

impl std::fmt::Display for JsonPath<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JsonPath::Root => Ok(()),
            JsonPath::Key(JsonPath::Root, k) => write!(f, "{k}"),
            JsonPath::Key(parent, k) => write!(f, "{parent}.{k}"),
            JsonPath::Index(parent, i) => write!(f, "{parent}[{i}]"),
        }
    }
}

/// A `Value` seed that checks for duplicate keys on the way.
struct StrictValue<'a> {
    at: &'a JsonPath<'a>,
}

impl<'de> serde::de::DeserializeSeed<'de> for StrictValue<'_> {
    type Value = Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for StrictValue<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, b: bool) -> Result<Value, E> {
        Ok(Value::Bool(b))
    }
    fn visit_i64<E>(self, x: i64) -> Result<Value, E> {
        Ok(Value::from(x))
    }
    fn visit_u64<E>(self, x: u64) -> Result<Value, E> {
        Ok(Value::from(x))
    }
    fn visit_f64<E>(self, x: f64) -> Result<Value, E> {
        // serde_json never hands over a non-finite number; Null mirrors `Value::from`.
        Ok(serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number))
    }
    fn visit_str<E>(self, s: &str) -> Result<Value, E> {
        Ok(Value::String(s.to_owned()))
    }
    fn visit_string<E>(self, s: String) -> Result<Value, E> {
        Ok(Value::String(s))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let at = JsonPath::Index(self.at, items.len());
            match seq.next_element_seed(StrictValue { at: &at })? {
                Some(v) => items.push(v),
                None => return Ok(Value::Array(items)),
            }
        }
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut obj = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if obj.contains_key(&key) {
                let at = JsonPath::Key(self.at, &key);
                return Err(serde::de::Error::custom(format_args!(
                    "`{at}` is given twice (the first value would be silently ignored)"
                )));
            }
            let value = {
                let at = JsonPath::Key(self.at, &key);
                map.next_value_seed(StrictValue { at: &at })?
            };
            obj.insert(key, value);
        }
        Ok(Value::Object(obj))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_key_given_twice_is_refused_with_its_path_and_place() {
        let text = "{\"a\": 1,\n \"vehicles\": [{}, {\"model\": {\"tau_s\": 1, \"tau_s\": 2}}]}";
        let e = parse_json_strict(text).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.contains("`vehicles[1].model.tau_s` is given twice"),
            "{shown}"
        );
        // The second `"tau_s"` spans columns 42 to 48 of line 2: the error points at its end.
        assert_eq!((e.line(), e.column()), (2, 48));
        // Same value as serde_json otherwise, numbers included.
        let ok = "\u{feff}{\"x\": [1, -2, 0.5, 1e300, null, true, \"s\", {}]}";
        let expected: Value = serde_json::from_str(&ok[3..]).unwrap();
        assert_eq!(parse_json_strict(ok).unwrap(), expected);
    }

    #[test]
    fn long_quoted_input_is_shortened_in_messages() {
        let short = "unknown field `dt`, expected one of `dt_s`";
        assert_eq!(shorten_quotes(short), short);
        let long = format!("unknown variant `{}`, expected `rk4`", "r".repeat(1000));
        let shown = shorten_quotes(&long);
        assert!(shown.len() < 150, "{shown}");
        assert!(
            shown.contains("… (1000 characters)`, expected `rk4`"),
            "{shown}"
        );
    }
}
