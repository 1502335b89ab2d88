//! Loading a scenario: the file read whole (a regular file or a pipe, never a device), strict
//! JSON, serde with the JSON path of every error, then each vehicle form's law read once
//! ([`super::law`]) and the checks serde cannot make ([`super::checks`]).

use std::path::{Path, PathBuf};

use serde_json::Value;

use super::checks::check_imperfections;
use super::law::read_law;
use super::messages::{kind_of, plain_expectation, syntax_message};
use super::strict_json::parse_json_strict;
use super::{scenario_schema, EventSpec, OmegaGrid, Scenario, ScenarioError};
use super::{MAX_GEOMSPACE_POINTS, TOO_MANY_VEHICLES};
use crate::list_for_object;

/// A parsed scenario, every vehicle form's law read, and where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub scenario: Scenario,
    /// The scenario text as read (for logs that explain themselves).
    pub text: String,
    /// Name used in messages.
    pub file: String,
    /// Folder that relative paths (a trace) are read from.
    pub base_dir: PathBuf,
}

impl LoadedScenario {
    /// Reads and parses a scenario file (a regular file or a pipe such as `/dev/stdin`; a
    /// device such as `/dev/zero` would never end, and is refused).
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = read_text_file(path, MAX_SCENARIO_BYTES)
            .map_err(|message| ScenarioError::at(&file, "", message))?;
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
        let err = |path: String, message: String| ScenarioError::at(file, path, message);
        // serde would also take a struct from a list of its fields in order: a scenario is
        // an object, and so is every struct inside it.
        if !value.is_object() {
            return Err(err(
                String::new(),
                format!("a scenario is a JSON object, got {}", kind_of(&value)),
            ));
        }
        // A sweep file (docs/format.md §4) handed to a scenario command: say which command takes
        // it.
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
        let mut scenario: Scenario = serde_path_to_error::deserialize(&value).map_err(|e| {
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
        for (i, g) in scenario.vehicles.iter_mut().enumerate() {
            let here = format!("vehicles[{i}]");
            read_law(g.law_parts(), &here, file)?;
            check_imperfections(g, &here, file)?;
        }
        for (k, e) in scenario.events.iter_mut().enumerate() {
            if let EventSpec::CutIn { vehicle, .. } = e {
                let here = format!("events[{k}].vehicle");
                read_law(vehicle.law_parts(), &here, file)?;
                check_imperfections(&vehicle.group(), &here, file)?;
            }
        }
        Ok(LoadedScenario {
            scenario,
            text,
            file: file.to_string(),
            base_dir: base_dir.to_path_buf(),
        })
    }

    /// A ScenarioError for this file.
    pub fn error(&self, path: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError::at(&self.file, path, message)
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
