//! Argument definitions and dispatch: one module per subcommand.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

pub mod metrics;

/// Why a command failed, and so which exit status it gets.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input or usage: exit status 2.
    #[error("{0}")]
    BadInput(String),
    /// The run itself failed (I/O, numerical blow-up): exit status 1.
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}

#[derive(Debug, Parser)]
#[command(
    name = "stopgo",
    version,
    about = "Time-domain traffic simulation with delayed human drivers and CAV controllers",
    long_about = "stopgo simulates platoons and rings of human drivers (with perception-reaction \
                  delay) and connected automated vehicles, measures safety and wave amplification, \
                  and checks frequency-domain string-stability predictions against the time domain."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Safety metrics (TTC, TET, TIT, DRAC, spacing bounds, amplification) of any trajectory CSV.
    Metrics(metrics::MetricsArgs),
}

pub fn dispatch(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Metrics(args) => metrics::run(args),
    }
}

/// Kept for subcommands that take a file: a path that names the file in messages.
#[allow(dead_code)]
pub fn display_path(path: &std::path::Path) -> String {
    PathBuf::from(path).display().to_string()
}
