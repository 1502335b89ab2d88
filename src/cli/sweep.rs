//! `stopgo sweep` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct SweepArgs {}

pub fn run(_args: SweepArgs) -> Result<(), CliError> {
    Err(CliError::Failed("`stopgo sweep` is not built yet".into()))
}
