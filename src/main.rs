//! `quatflux`: batch quaternion work on files. `main → run() → Result<ExitCode>`; every error is
//! printed once as `quatflux: error: …` with its cause, and the exit status is 1 (130 when
//! interrupted by Ctrl-C).

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("quatflux: error: {e:#}");
            if e.downcast_ref::<cli::Interrupted>().is_some() {
                ExitCode::from(130)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
