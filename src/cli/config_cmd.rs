//! `bogieval config`: print the default configuration, or the effective one.

use std::path::Path;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the effective configuration (defaults merged with `--config`) instead of the
    /// commented default file.
    #[arg(long)]
    effective: bool,
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    if args.effective || config.is_some() {
        let cfg = super::load_config(config)?;
        print!("{}", cfg.to_toml());
        println!("# digest sha256:{}", cfg.digest());
    } else {
        print!("{}", bogieval::config::DEFAULT_TOML);
    }
    Ok(ExitCode::SUCCESS)
}
