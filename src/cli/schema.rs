//! `stopgo schema`: the JSON Schema of the scenario format, so editors can complete and check
//! scenario files (VS Code: `"$schema"` or `json.schemas` in the settings).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct SchemaArgs {}

pub fn run(_args: SchemaArgs) -> Result<(), CliError> {
    let schema = stopgo_scenario::format::json_schema();
    let text = serde_json::to_string_pretty(&schema)?;
    super::shared::write_stdout(&(text + "\n"))
}
