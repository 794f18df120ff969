//! `quatflux`: batch quaternion work on files. `main → run() → Result<ExitCode>`; every error is
//! printed once as `quatflux: error: …` with its cause, and the exit status is 1 (130 when
//! interrupted by Ctrl-C).

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let result = match cli::Cli::try_parse() {
        Ok(args) => cli::run(args),
        // A value that the command's own parsers refused (`--initial`, `--shape`, …) is reported
        // like every other error; clap's usage errors, help and version print as clap prints them.
        Err(e) => match cli::invalid_value(&e) {
            Some(msg) => Err(anyhow::anyhow!(msg)),
            None => e.exit(),
        },
    };
    match result {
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
