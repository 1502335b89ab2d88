//! `stopgo plot` (being written).

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct PlotArgs {}

pub fn run(_args: PlotArgs) -> Result<(), CliError> {
    Err(CliError::Failed("`stopgo plot` is not built yet".into()))
}
