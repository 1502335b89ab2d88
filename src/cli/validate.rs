//! `stopgo validate` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct ValidateArgs {}

pub fn run(_args: ValidateArgs) -> Result<(), CliError> {
    Err(CliError::Failed(
        "`stopgo validate` is not built yet".into(),
    ))
}
