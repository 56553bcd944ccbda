//! Command-line definitions. Each subcommand lives in its own file with its `Args` and `run`;
//! they turn arguments into the library's config structs and print what the library returns.

mod calibrate;
mod config_cmd;
mod deterministic;
mod estimate_track;
mod external_runs;
mod fixture;
mod inspect;
mod plan;
mod progress;
mod rate;
mod sensitivity;
mod sequences;
mod simulate;
mod sweep;
mod track;
mod validate;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Check a railway bogie vibration model against a measurement campaign.
///
/// bogieval reads recordings of four vertical accelerometers (axle-boxes 1 and 2, bogie frame
/// above each axle) with GPS speed, cuts them into 20 s constant-speed sequences, band-passes
/// each to the track wavelengths 3-120 m at its speed and takes the RMS; it simulates the
/// 6-DOF bogie-track model of the reference paper on ORE B176 / UIC 518 track irregularities
/// at the same speeds and reports how far measurement and simulation are apart.
///
/// Exit codes: 0 pass, 1 validation failed, 2 bad input or usage, 3 inconclusive (the
/// campaign cannot decide).
#[derive(Debug, Parser)]
#[command(
    name = "bogieval",
    version,
    about,
    long_about,
    propagate_version = true
)]
pub struct Cli {
    /// Configuration file (TOML). Keys left out take the defaults printed by `bogieval config`.
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,

    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
// Each command's one-line `about` is set here for the list of commands; its `--help` is the
// doc comment of its `Args` (a doc comment here would replace that long help with this line).
pub enum Command {
    #[command(about = "Print the full default configuration, with a comment on every key")]
    Config(config_cmd::Args),
    #[command(
        about = "List a recording's 20 s constant-speed sequences with their band-passed RMS"
    )]
    Sequences(sequences::Args),
    #[command(about = "Show what a recording file holds and suggest the channel map that reads it")]
    Inspect(inspect::Args),
    #[command(
        about = "Compare a campaign with the simulated bogie: report folder, verdict, exit code"
    )]
    Validate(validate::Args),
    #[command(
        about = "Write a synthetic recording from the model, with a truth file of its in-band RMS"
    )]
    Fixture(fixture::Args),
    #[command(
        about = "Simulate the model at one speed on one track level: RMS mean and spread over realisations"
    )]
    Simulate(simulate::Args),
    #[command(about = "RMS of every output against speed per track level (the paper's Fig. 6)")]
    Sweep(sweep::Args),
    #[command(about = "Synthesise one track irregularity profile (the paper's Fig. 5)")]
    Track(track::Args),
    Sensitivity(sensitivity::Args),
    Calibrate(calibrate::Args),
    #[command(about = "How many sequences at one speed a campaign needs for the verdict to decide")]
    Plan(plan::Args),
    #[command(
        about = "Estimate the vertical track level under a recording from its axle-box accelerations"
    )]
    EstimateTrack(estimate_track::Args),
}

/// Run the chosen subcommand.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let config = cli.config.as_deref();
    match cli.command {
        Command::Config(a) => config_cmd::run(a, config),
        Command::Sequences(a) => sequences::run(a, config),
        Command::Inspect(a) => inspect::run(a, config),
        Command::Validate(a) => validate::run(a, config),
        Command::Fixture(a) => fixture::run(a, config),
        Command::Simulate(a) => simulate::run(a, config),
        Command::Sweep(a) => sweep::run(a, config),
        Command::Track(a) => track::run(a, config),
        Command::Sensitivity(a) => sensitivity::run(a, config),
        Command::Calibrate(a) => calibrate::run(a, config),
        Command::Plan(a) => plan::run(a, config),
        Command::EstimateTrack(a) => estimate_track::run(a, config),
    }
}

/// Load the config named by `--config`, or the defaults.
pub fn load_config(path: Option<&std::path::Path>) -> anyhow::Result<bogieval::Config> {
    Ok(bogieval::Config::load_or_default(path)?)
}
