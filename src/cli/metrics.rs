//! `stopgo metrics TRAJECTORY.csv [--ttc-threshold S] [--json]`.

use std::path::PathBuf;

use super::CliError;

#[derive(Debug, clap::Args)]
pub struct MetricsArgs {
    /// Trajectory CSV (SPEC §5): needs columns t,vehicle,x,v; `length` optional (default 5 m).
    pub trajectory: PathBuf,
    /// TTC threshold TTC* in seconds for TET and TIT.
    #[arg(long, default_value_t = 3.0)]
    pub ttc_threshold: f64,
    /// Print JSON to stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(_args: MetricsArgs) -> Result<(), CliError> {
    Err(CliError::Failed("`stopgo metrics` is not built yet".into()))
}
