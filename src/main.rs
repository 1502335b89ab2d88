//! `stopgo`: the command line. Thin: it parses arguments, calls the library crates and turns
//! their typed errors into one message and an exit status (SPEC §4: 0 done, 1 the run failed,
//! 2 bad input or usage).

mod cli;
mod output;
mod plot;
mod progress;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    match cli::dispatch(args) {
        Ok(()) => {}
        Err(err) => {
            eprintln!("stopgo: {err}");
            std::process::exit(err.exit_code());
        }
    }
}
