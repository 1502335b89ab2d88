//! `stopgo`: the command line. Thin: it parses arguments, calls the library crates and turns
//! their typed errors into one message and an exit status (docs/format.md §4: 0 done, 1 the run
//! failed, 2 bad input or usage).

mod cli;
mod output;
mod progress;

use clap::Parser;

fn main() {
    ignore_file_size_signal();
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        // A bad number is one line naming the flag, like every other bad input.
        Err(e) => match cli::flags::value_error(&e) {
            Some(message) => {
                eprintln!("stopgo: {message}");
                std::process::exit(2);
            }
            None => e.exit(),
        },
    };
    match cli::dispatch(args) {
        Ok(()) => {}
        Err(err) => {
            eprintln!("stopgo: {err}");
            std::process::exit(err.exit_code());
        }
    }
}

/// A file-size limit (`ulimit -f`) would kill the process with SIGXFSZ mid-write, leaving
/// partial files; ignored, the write fails with EFBIG and the run reports it and cleans up.
fn ignore_file_size_signal() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_IGN runs no handler.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
}
