//! Every subcommand's `--help`, the subcommands read from `quatflux --help` itself.

use std::collections::BTreeSet;

use crate::run;

/// The subcommands `quatflux --help` lists under `Commands:` (clap's own `help` left out).
fn subcommands() -> Vec<String> {
    let o = run(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let list: Vec<String> = text
        .lines()
        .skip_while(|l| l.trim_end() != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect();
    // A lower bound, so that a change in clap's layout cannot make the list silently empty.
    for known in [
        "rotate",
        "compose",
        "chain",
        "integrate",
        "imu",
        "convert",
        "bench",
        "info",
    ] {
        assert!(
            list.iter().any(|s| s == known),
            "`quatflux --help` lists no {known}: {list:?}\n{text}"
        );
    }
    list
}

/// The `--long` options a help text lists.
fn options(help: &str) -> BTreeSet<String> {
    help.split_whitespace()
        .filter(|w| w.starts_with("--"))
        .map(|w| w.trim_end_matches(',').to_string())
        .collect()
}

/// An `Example:` or `Examples:` heading, then at least one indented `quatflux SUB …` line.
fn has_example_section(help: &str, sub: &str) -> bool {
    let lines: Vec<&str> = help.lines().collect();
    lines.iter().enumerate().any(|(i, l)| {
        matches!(l.trim_end(), "Example:" | "Examples:")
            && lines[i + 1..]
                .iter()
                .take_while(|l| l.starts_with("  "))
                .any(|l| l.trim_start().starts_with(&format!("quatflux {sub} ")))
    })
}

#[test]
fn every_subcommand_has_help_with_an_example() {
    let top = String::from_utf8_lossy(&run(&["--help"]).stdout).into_owned();
    for sub in subcommands() {
        let o = run(&[&sub, "--help"]);
        assert!(o.status.success(), "{sub} --help");
        let help = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            help.contains(&format!("quatflux {sub} ")),
            "{sub} --help shows an example"
        );
        if has_example_section(&help, &sub) {
            continue;
        }
        // `info` alone may go without one, and only while it takes no arguments: its usage line
        // names no argument, and its options are the global ones `quatflux --help` lists.
        assert_eq!(sub, "info", "{sub} --help has no Example section:\n{help}");
        assert!(
            help.lines()
                .any(|l| l.trim_end() == "Usage: quatflux info [OPTIONS]"),
            "info takes arguments now, so it needs an Example section:\n{help}"
        );
        assert_eq!(
            options(&help),
            options(&top),
            "info takes options of its own now, so it needs an Example section"
        );
    }
}
