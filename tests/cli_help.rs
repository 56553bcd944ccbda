//! `--help` teaches: every command's long help is its whole description (what it does, the
//! units, the exit codes), not only the one line of the command list.

use std::process::Command;

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_bogieval"))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}: exit {:?}", out.status);
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn each_command_help_holds_its_long_description() {
    // A phrase from the body (not the first line) of each command's description.
    for (cmd, phrase) in [
        ("sequences", "spread (km/h), the band [V/120 m, V/3 m] (Hz)"),
        ("validate", "Exit codes: 0 pass; 1 validation failed"),
        ("fixture", "2000 m each, own seed"),
        ("plan", "sequences"),
        ("estimate-track", "axle-box"),
        ("calibrate", "Levenberg-Marquardt"),
        ("sensitivity", "common random numbers"),
    ] {
        let long = help(&[cmd, "--help"]);
        let short = help(&[cmd, "-h"]);
        assert!(
            long.contains(phrase),
            "`{cmd} --help` lacks {phrase:?}:\n{long}"
        );
        assert!(
            long.lines().count() > short.lines().count(),
            "`{cmd} --help` is no longer than `-h`"
        );
        // The list of commands keeps its one line per command.
        let list = help(&["--help"]);
        assert!(
            list.lines().any(|l| l.trim_start().starts_with(cmd)),
            "{cmd} missing from the command list"
        );
    }
}
