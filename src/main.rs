//! The `bogieval` command: parses arguments, calls the library, maps the outcome to an exit
//! code (0 pass, 1 validation failed, 2 bad input or usage, 3 inconclusive).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
