//! Argument definitions and dispatch: one module per subcommand, each with its arguments
//! and its `run`. A new command is its file here, one variant in [`Command`] and one arm in
//! [`dispatch`]; what it shares with the others it takes from [`shared`], never from another
//! command.

use clap::{Parser, Subcommand};

pub mod analyze;
pub mod calibrate;
pub mod design;
pub mod error;
pub mod flags;
pub mod inspect;
pub mod metrics;
pub mod optimize;
pub mod plot;
pub mod run;
pub mod run_table;
pub mod schema;
pub mod shared;
pub mod sweep;
pub mod validate;

pub use error::CliError;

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
    /// Simulate a scenario and write the trajectory, log and summary.
    Run(run::RunArgs),
    /// Frequency-domain string-stability prediction for a scenario.
    Analyze(analyze::AnalyzeArgs),
    /// Time domain against frequency domain, vehicle by vehicle.
    Validate(validate::ValidateArgs),
    /// Gain search for the first CAV (the paper's Fig. 2).
    Optimize(optimize::OptimizeArgs),
    /// Many runs in parallel, one CSV row each.
    Sweep(sweep::SweepArgs),
    /// What an MCAP log holds.
    Inspect(inspect::InspectArgs),
    /// Print the JSON Schema of the scenario format.
    Schema(schema::SchemaArgs),
    /// Pictures: time-space diagrams, heatmaps, gains, n*, sweeps.
    Plot(plot::PlotArgs),
    /// Safety metrics (TTC, TET, TIT, DRAC, spacing bounds, amplification) of any trajectory
    /// file: CSV or SUMO FCD XML.
    Metrics(metrics::MetricsArgs),
    /// Which gains and CAV shares stay safe under a battery of disturbances.
    Design(design::DesignArgs),
    /// Car-following models fitted to measured trajectories, one per following vehicle.
    Calibrate(calibrate::CalibrateArgs),
}

pub fn dispatch(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run(args) => run::run(args),
        Command::Analyze(args) => analyze::run(args),
        Command::Validate(args) => validate::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::Sweep(args) => sweep::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Schema(args) => schema::run(args),
        Command::Plot(args) => plot::run(args),
        Command::Metrics(args) => metrics::run(args),
        Command::Design(args) => design::run(args),
        Command::Calibrate(args) => calibrate::run(args),
    }
}
