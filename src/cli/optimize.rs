//! `stopgo optimize` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct OptimizeArgs {}

pub fn run(_args: OptimizeArgs) -> Result<(), CliError> {
    Err(CliError::Failed(
        "`stopgo optimize` is not built yet".into(),
    ))
}
