//! The scenario file, format 1 (SPEC §3): its serde types, parsing with the JSON path of every
//! error, and the checks of everything a user can get wrong before anything runs.

use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use stopgo_model::{CavControllerSpec, HdvModelSpec, OptimalVelocity};

/// Why a scenario was refused. Always bad input (exit status 2).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", location_prefix(.path, .line_col))]
pub struct ScenarioError {
    /// The file (or `<inline>`).
    pub file: String,
    /// JSON path of the field, e.g. `vehicles[1].model.alpha_per_s` (empty: the whole file).
    pub path: String,
    /// Line and column of a syntax error.
    pub line_col: Option<(usize, usize)>,
    pub message: String,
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
    /// HDV groups: the driver model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(with = "Option<HdvModelSpec>")]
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

/// What a collision (gap ≤ 0) does to the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema, Default)]
#[serde(rename_all = "snake_case")]
pub enum OnCollision {
    /// End the run at that step.
    #[default]
    Stop,
    /// Report it and go on.
    Continue,
}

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
    serde_json::to_value(schemars::schema_for!(Scenario)).unwrap_or(Value::Null)
}

/// A parsed scenario with its models parsed too, and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    /// Per group, the HDV model or CAV controller.
    pub groups: Vec<GroupModel>,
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

impl LoadedScenario {
    /// Reads and parses a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: file.clone(),
            path: String::new(),
            line_col: None,
            message: format!("cannot read: {e}"),
        })?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text(&text, &file, &base_dir)
    }

    /// Parses scenario text; `file` names it in messages.
    pub fn from_text(text: &str, file: &str, base_dir: &Path) -> Result<Self, ScenarioError> {
        let value: Value = serde_json::from_str(text).map_err(|e| ScenarioError {
            file: file.to_string(),
            path: String::new(),
            line_col: Some((e.line(), e.column())),
            message: e
                .to_string()
                .split(" at line ")
                .next()
                .unwrap_or_default()
                .to_string(),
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
        let scenario: Scenario = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            err(
                if path == "." { String::new() } else { path },
                e.into_inner().to_string(),
            )
        })?;
        let mut groups = Vec::with_capacity(scenario.vehicles.len());
        for (i, g) in scenario.vehicles.iter().enumerate() {
            let here = format!("vehicles[{i}]");
            let model = match (g.kind, &g.model, &g.controller) {
                (GroupKind::Hdv, Some(m), None) => {
                    GroupModel::Hdv(tagged::<HdvModelSpec>(m, &format!("{here}.model"), file)?)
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
            groups.push(model);
        }
        Ok(LoadedScenario {
            scenario,
            groups,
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
            let message = e.into_inner().to_string();
            // Tagged enums report field errors without a path: find the field named in the
            // message to say where it is.
            let field = field_in_message(&message);
            let path = match (inner.as_str(), field) {
                (".", Some(f)) if obj.contains_key(&f) => format!("{here}.{f}"),
                (".", _) => here.to_string(),
                (p, _) => format!("{here}.{p}"),
            };
            Err(fail(path, message))
        }
    }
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

fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "an object",
    }
}
