//! `quatflux`: batch quaternion work on files. `main → run() → Result<ExitCode>`; every error is
//! printed once as `quatflux: error: …` with its cause, and the exit status is 1.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("quatflux: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
