//! The `bogieval` command: parses arguments, calls the library, maps the outcome to an exit
//! code (0 pass, 1 validation failed, 2 bad input or usage, 3 inconclusive).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    restore_sigpipe();
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// The Rust runtime ignores SIGPIPE, so a write to a closed pipe (`bogieval plan | head`)
/// returns an error and `println!` panics on it. Put back the default action: the process
/// ends by the signal, quietly, as other Unix tools do.
#[cfg(unix)]
fn restore_sigpipe() {
    // SAFETY: called first thing in `main`, before any other thread exists; `signal` with
    // `SIG_DFL` only resets the disposition of one signal.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

#[cfg(not(unix))]
fn restore_sigpipe() {}
