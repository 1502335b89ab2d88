//! The sweep file (docs/format.md §4, format 1): a base scenario, axes, how they combine, and
//! whether to add the frequency-domain `n_star`.
//!
//! ```json
//! {"format": 1,
//!  "description": "optional free text",
//!  "scenario": "base.json",                 // relative to the sweep file, or the scenario inline
//!  "axes": [{"pointer": "/seed", "range": [0, 10]}, ...],
//!  "combine": "product",                    // or "zip"
//!  "frequency_domain": false}
//! ```
//!
//! Everything that can be checked without building the runs is checked here: unknown fields,
//! axis shapes, pointers against the base scenario, one penetration axis at most, the number
//! of runs. Axis values are checked run by run ([`SweepFile::setup`]).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use schemars::JsonSchema;
use serde::Deserialize;
use serde_json::Value;

use super::axis::{Axis, AxisTarget, RawAxis, INSIDE_PENETRATION};
use super::error::SweepError;
use super::json_pointer;
use super::run_list::{Combine, RunList};

#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    format: u32,
    #[serde(default)]
    #[allow(dead_code)] // free text for the reader of the file
    description: Option<String>,
    scenario: Value,
    #[serde(default)]
    axes: Vec<RawAxis>,
    #[serde(default)]
    combine: Combine,
    #[serde(default)]
    frequency_domain: bool,
}

/// A checked sweep file.
#[derive(Debug, Clone)]
pub struct SweepFile {
    /// The sweep file's name in messages.
    pub file: String,
    /// The base scenario as JSON, before any axis value.
    pub base: Value,
    /// The base scenario's name in messages (its path, or `SWEEP (inline scenario)`).
    pub scenario_file: String,
    /// Folder the scenario's relative paths (a leader trace) are read from.
    pub scenario_dir: PathBuf,
    pub axes: Vec<Axis>,
    pub combine: Combine,
    /// Add the `n_star` column (docs/model.md §5).
    pub frequency_domain: bool,
    /// The runs.
    pub runs: RunList,
    /// The penetration axis's controller as written, for axes inside it
    /// (`/penetration/controller/k2`); None without a penetration axis.
    pub penetration_controller: Option<Value>,
}

impl SweepFile {
    /// Reads and checks a sweep file.
    pub fn from_file(path: &Path) -> Result<Self, SweepError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SweepError::bad(&file, "", format!("cannot read: {e}")))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_text(&text, &file, &dir)
    }

    /// Checks sweep-file text; `file` names it in messages, `dir` is where a scenario path is
    /// relative to.
    pub fn from_text(text: &str, file: &str, dir: &Path) -> Result<Self, SweepError> {
        let value = parse_json(text, file)?;
        // serde would take a struct from the list of its fields in order.
        stopgo_scenario::list_for_object::check(&value, sweep_schema()).map_err(|e| {
            SweepError::bad(file, e.path, stopgo_scenario::list_for_object::MESSAGE)
        })?;
        let raw: RawSweep = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            SweepError::bad(
                file,
                if path == "." { String::new() } else { path },
                e.into_inner().to_string(),
            )
        })?;
        if raw.format != 1 {
            return Err(SweepError::bad(
                file,
                "format",
                format!(
                    "this stopgo reads sweep format 1, the file says {}",
                    raw.format
                ),
            ));
        }
        let (base, scenario_file, scenario_dir) = match raw.scenario {
            Value::String(p) => {
                let path = dir.join(&p);
                let shown = path.display().to_string();
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    SweepError::bad(file, "scenario", format!("cannot read {shown}: {e}"))
                })?;
                let base = parse_json(&text, &shown)?;
                let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
                (base, shown, folder)
            }
            v @ Value::Object(_) => (v, format!("{file} (inline scenario)"), dir.to_path_buf()),
            _ => return Err(SweepError::bad(
                file,
                "scenario",
                "a path to the base scenario (relative to the sweep file) or the scenario itself",
            )),
        };
        if !base.is_object() {
            return Err(SweepError::bad(
                &scenario_file,
                "",
                "a scenario is a JSON object",
            ));
        }
        let penetration_controller = raw.axes.iter().find_map(RawAxis::penetration_controller);
        let axes = raw
            .axes
            .into_iter()
            .enumerate()
            .map(|(k, a)| Axis::from_raw(a, k, file))
            .collect::<Result<Vec<_>, _>>()?;
        let mut pointers = BTreeSet::new();
        let mut penetration = None;
        for (k, axis) in axes.iter().enumerate() {
            match &axis.target {
                AxisTarget::Pointer(p) if p.starts_with(INSIDE_PENETRATION) => {
                    let here = format!("axes[{k}].pointer");
                    let Some(ctrl) = &penetration_controller else {
                        return Err(SweepError::bad(
                            file,
                            here,
                            format!("\"{p}\" points inside a penetration axis, and there is none"),
                        ));
                    };
                    if !p.starts_with("/penetration/controller/") {
                        return Err(SweepError::bad(
                            file,
                            here,
                            format!(
                                "\"{p}\": inside a penetration axis only its controller \
                                     (/penetration/controller/...) is swept"
                            ),
                        ));
                    }
                    let doc = serde_json::json!({"penetration": {"controller": ctrl}});
                    json_pointer::check(&doc, p)
                        .map_err(|m| SweepError::bad(file, &here, format!("\"{p}\" {m}")))?;
                    if !pointers.insert(p.as_str()) {
                        return Err(SweepError::bad(
                            file,
                            here,
                            format!("\"{p}\" is set by an earlier axis too"),
                        ));
                    }
                }
                AxisTarget::Pointer(p) => {
                    let here = format!("axes[{k}].pointer");
                    json_pointer::check(&base, p)
                        .map_err(|m| SweepError::bad(file, &here, format!("\"{p}\" {m}")))?;
                    if !pointers.insert(p.as_str()) {
                        return Err(SweepError::bad(
                            file,
                            here,
                            format!("\"{p}\" is set by an earlier axis too"),
                        ));
                    }
                }
                AxisTarget::Penetration(_) => {
                    if let Some(j) = penetration.replace(k) {
                        return Err(SweepError::bad(
                            file,
                            format!("axes[{k}].penetration"),
                            format!("axes[{j}] is a penetration axis already: one at most"),
                        ));
                    }
                }
            }
        }
        let lens: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
        let runs =
            RunList::new(&lens, raw.combine).map_err(|m| SweepError::bad(file, "axes", m))?;
        Ok(SweepFile {
            file: file.to_string(),
            base,
            scenario_file,
            scenario_dir,
            axes,
            combine: raw.combine,
            frequency_domain: raw.frequency_domain,
            runs,
            penetration_controller,
        })
    }

    /// Number of runs of the whole sweep.
    pub fn run_count(&self) -> usize {
        self.runs.len()
    }

    /// The penetration axis, if there is one.
    pub fn penetration_axis(&self) -> Option<usize> {
        self.axes
            .iter()
            .position(|a| matches!(a.target, AxisTarget::Penetration(_)))
    }
}

/// The sweep file's schema, built once.
fn sweep_schema() -> &'static Value {
    static SCHEMA: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
    SCHEMA.get_or_init(stopgo_scenario::list_for_object::schema_of::<RawSweep>)
}

fn parse_json(text: &str, file: &str) -> Result<Value, SweepError> {
    // The scenario parser's rules: a byte-order mark is skipped, a key given twice refused.
    stopgo_scenario::format::parse_json_strict(text).map_err(|e| SweepError::BadSweep {
        file: file.to_string(),
        path: String::new(),
        line_col: Some((e.line(), e.column())),
        message: stopgo_scenario::format::syntax_message(&e),
    })
}
