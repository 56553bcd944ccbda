//! `--rate` (the sample rate of a CSV recording without a time column) for every command that
//! reads recordings, and with `--gps` and `--strict` for those that read a campaign.

use bogieval::Config;
use bogieval::ingest::ReadOptions;
use std::path::PathBuf;

/// `--rate HZ`, flattened into each command that reads recordings.
#[derive(Debug, clap::Args)]
pub struct RateArg {
    /// Sample rate, Hz, of a CSV file without a time column: its rows are 1/HZ s apart (sets
    /// `channels.rate_hz`; a `Sample rate` line before the file's header does the same, and a
    /// file with a time column takes its rate from the times).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
}

impl RateArg {
    /// Set `channels.rate_hz` from `--rate` and check it as a config file's value is checked.
    pub fn apply(&self, cfg: &mut Config) -> anyhow::Result<()> {
        if let Some(r) = self.rate {
            cfg.channels.rate_hz = Some(r);
            cfg.validate()?;
        }
        Ok(())
    }
}

/// How the recordings are read (`--gps`, `--strict`, `--rate`), flattened into each command
/// that reads a campaign, so they spell and mean the same everywhere.
#[derive(Debug, clap::Args)]
pub struct ReadArgs {
    /// A separate GPS log for the recordings: CSV `time_s, speed_kmh` or NMEA 0183 (RMC/VTG);
    /// its clock is shifted by `channels.gps_time_offset_s`.
    #[arg(long, value_name = "FILE")]
    pub gps: Option<PathBuf>,
    /// Refuse damaged or cut-short files instead of using the data before the damage.
    #[arg(long)]
    pub strict: bool,
    #[command(flatten)]
    pub rate: RateArg,
}

impl ReadArgs {
    /// The reader's options these flags ask for.
    pub fn options(&self) -> ReadOptions {
        ReadOptions {
            strict: self.strict,
            gps: self.gps.clone(),
        }
    }
}
