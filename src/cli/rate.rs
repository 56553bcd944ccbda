//! `--rate`: the sample rate of a CSV recording without a time column, for every command that
//! reads recordings.

use bogieval::Config;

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
