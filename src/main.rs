//! `quatflux`: batch quaternion work on files. `main → run() → Result<ExitCode>`; every error is
//! printed once as `quatflux: error: …` with its cause, and the exit status is 1 (130 when
//! interrupted by Ctrl-C).

mod cli;

use std::process::ExitCode;

use clap::Parser;

/// Gives the GPU drivers a runtime folder when the environment has none (a container, a cron job,
/// CI): without one, Mesa's Vulkan loader prints `error: XDG_RUNTIME_DIR is invalid or not set`
/// on stderr on every run that looks for a GPU, successful or not. The command's business, never
/// the library's (which may live in a process whose environment is not its own).
#[cfg(unix)]
fn ensure_runtime_dir() {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    let usable = std::env::var_os("XDG_RUNTIME_DIR")
        .map(std::path::PathBuf::from)
        .and_then(|d| std::fs::metadata(d).ok())
        .is_some_and(|m| m.is_dir());
    if usable {
        return;
    }
    let uid = std::fs::metadata("/proc/self").map_or(0, |m| m.uid());
    let dir = std::env::temp_dir().join(format!("quatflux-runtime-{uid}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    // Only a folder of our own, not readable by others, will do.
    let ours = std::fs::symlink_metadata(&dir)
        .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
    if ours {
        // SAFETY: called first thing in `main`, before any thread is started.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}

#[cfg(not(unix))]
fn ensure_runtime_dir() {}

fn main() -> ExitCode {
    ensure_runtime_dir();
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
