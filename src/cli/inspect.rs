//! `stopgo inspect` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct InspectArgs {}

pub fn run(_args: InspectArgs) -> Result<(), CliError> {
    Err(CliError::Failed("`stopgo inspect` is not built yet".into()))
}
