//! `bogieval inspect`: what a recording file holds, and a suggested channel map.

use bogieval::ingest::inspect;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// A summary, a table of the signals and the suggested map as TOML.
    Text,
    /// JSON for scripts: the same, every field named (`rate_hz`, `start_s`, ...).
    Json,
}

/// Show what a recording holds and suggest the `[channels]` map that reads it.
///
/// Any format bogieval reads (MCAP, CSV, and every format of named signals in this build),
/// found by content. Lists the format, the start time (UTC, when the file has one), the
/// duration (s), and every signal (MCAP topic and field, TDMS group/channel, MDF4 channel, CSV
/// column) with its unit as the file gives it, its sample rate (Hz; measured from the time
/// stamps when the file gives none), sample count, first and last time (s from the file's
/// start) and value range (in the file's unit). Then a suggested `[channels]` section: a
/// signal the reader finds anyway is taken as it is, others are guessed from their names and
/// units and marked "guess"; copy it into a config file and pass that with `--config`. The
/// whole file is read once, in constant memory.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording file.
    file: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    #[command(flatten)]
    rate: super::rate::RateArg,
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    args.rate.apply(&mut cfg)?;
    let spin = super::progress::spinner(format!("reading {}", args.file.display()));
    let ins = inspect::inspect_path(&args.file, &cfg);
    spin.finish_and_clear();
    let ins = ins?;
    match args.format {
        Format::Text => print!("{}", ins.to_text()),
        Format::Json => print!("{}", ins.to_json()),
    }
    Ok(ExitCode::SUCCESS)
}
