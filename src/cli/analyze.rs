//! `stopgo analyze` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {}

pub fn run(_args: AnalyzeArgs) -> Result<(), CliError> {
    Err(CliError::Failed("`stopgo analyze` is not built yet".into()))
}
