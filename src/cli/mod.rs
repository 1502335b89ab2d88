//! Argument definitions and dispatch: one module per subcommand.

use clap::{Parser, Subcommand};

pub mod analyze;
pub mod calibrate;
pub mod flags;
pub mod inspect;
pub mod metrics;
pub mod optimize;
pub mod plot;
pub mod run;
pub mod run_table;
pub mod schema;
pub mod sweep;
pub mod validate;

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
    /// Car-following models fitted to measured trajectories, one per following vehicle.
    Calibrate(calibrate::CalibrateArgs),
}

/// Writes `text` to stdout. A reader that leaves early (`stopgo run x.json | head`) is no
/// failure: the rest is dropped quietly; any other write error is a failed run.
pub fn write_stdout(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::Failed(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// Ctrl-C and SIGTERM set `flag`; long work checks it and finishes its outputs.
pub fn install_interrupt_handler(flag: &'static std::sync::atomic::AtomicBool) {
    // A second handler cannot be installed in the same process: ignoring that is right.
    let _ = ctrlc::set_handler(move || flag.store(true, std::sync::atomic::Ordering::SeqCst));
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
        Command::Calibrate(args) => calibrate::run(args),
    }
}
