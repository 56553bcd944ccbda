//! `bogieval sequences`: list a recording's constant-speed sequences with their band-passed RMS.

use bogieval::ingest;
use bogieval::progress::{FileBytes, Progress};
use bogieval::{pipeline, report::listing};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format of the listing.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// Aligned text for a terminal.
    Table,
    /// JSON for scripts (shape in the docs of `report::listing`).
    Json,
    /// CSV, one row per sequence.
    Csv,
}

/// List the 20 s constant-speed sequences of one recording.
///
/// For each sequence: start and end (s from the recording's first sample), mean speed and
/// spread (km/h), the band [V/120 m, V/3 m] (Hz) it was filtered to, and the RMS of axle1,
/// axle2, frame1 and frame2 (m/s^2). Then the windows that were not used and why, and the
/// groups of about equal speed with n, mean, min and max per channel.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording, in any format bogieval reads (found by content: MCAP, CSV, and the
    /// formats of named signals this build has); `bogieval inspect` shows what it holds and
    /// suggests the `[channels]` map for `--config`.
    recording: PathBuf,
    #[command(flatten)]
    read: super::rate::ReadArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    args.read.rate.apply(&mut cfg)?;
    let opts = args.read.options();
    let size = std::fs::metadata(&args.recording).map_or(0, |m| m.len());
    // Streamed when the file allows it; the bar counts the bytes read.
    let bar = super::progress::Bar::new();
    bar.stage_bytes("reading", size);
    let bytes = FileBytes::new(&bar, size);
    let streamed =
        pipeline::measure_path_with(&args.recording, &cfg, &opts, &|at| bytes.reached(at));
    bar.finish();
    // Otherwise read whole.
    let m = match streamed {
        Some((m, _, _)) => m,
        None => {
            let spin = super::progress::spinner(format!(
                "reading {} ({:.1} MB)",
                args.recording.display(),
                size as f64 / 1e6
            ));
            let rec = ingest::read_recording(&args.recording, &cfg, &opts);
            let rec = match rec {
                Ok(r) => r,
                Err(e) => {
                    spin.finish_and_clear();
                    return Err(e.into());
                }
            };
            spin.set_message(format!(
                "measuring {:.0} s of {}",
                rec.duration_s(),
                args.recording.display()
            ));
            let m = pipeline::measure(&rec, &cfg);
            drop(rec);
            spin.finish_and_clear();
            m?
        }
    };
    let groups = pipeline::group_stats(&m, cfg.segmentation.group_width_kmh);
    match args.format {
        Format::Table => print!("{}", listing::table(&m, &groups)),
        Format::Json => print!("{}", listing::json(&m, &groups)),
        Format::Csv => print!("{}", listing::csv(&m, &groups)?),
    }
    if m.sequences.is_empty() {
        eprintln!(
            "warning: no constant-speed sequence in `{}`: see the rejected windows above",
            m.source
        );
    }
    for w in &m.warnings {
        if !matches!(args.format, Format::Table) {
            eprintln!("warning: {w}");
        }
    }
    Ok(ExitCode::SUCCESS)
}
