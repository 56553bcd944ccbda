//! `bogieval sensitivity`: how much each model parameter moves the simulated RMS and PSD of a
//! campaign's speed groups.

use super::progress::Bar;
use bogieval::calibrate::{self, Param, sensitivity};
use bogieval::campaign::CampaignOptions;
use bogieval::report::{calibration, tornado};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// Aligned text, one table per speed group.
    Table,
    /// JSON for scripts (every elasticity, the PSD ones per bin).
    Json,
}

/// Elasticities of the simulated RMS and band PSD to the model's parameters.
///
/// The recordings are read and grouped by speed as `validate` does (groups with fewer than
/// comparison.min_sequences sequences are left out). At every group speed the model is run at
/// the reference level (comparison.reference_quality, QN2) with the config's realisations and
/// seeds, measured through the recordings' band-pass, once with each parameter up and once
/// down by the step (the same tracks every time: common random numbers). The elasticity is
/// the % change of an output per % change of the parameter: +1 means the output grows in
/// proportion. Columns: the mean RMS of axle1, axle2, frame1, frame2, and the change of the
/// PSD's shape over the band (its elasticity per bin, less the mean, RMS over the bins).
///
/// Parameters: every key of [vehicle] and track.amplitude_scale, by key, key without table, or
/// the paper's symbol (m_b, m_w, m_r, 2a_b, J_b, k_b, c_b, k_r, c_r, k_H, a_track).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Recordings (MCAP, TDMS, MDF4 or CSV files; `bogieval inspect FILE` shows what one holds), or folders holding them.
    #[arg(required = true, value_name = "RECORDING")]
    recordings: Vec<PathBuf>,
    /// Parameters, comma-separated [default: every [vehicle] key and track.amplitude_scale].
    #[arg(long, value_name = "K1,K2,...")]
    params: Option<String>,
    /// Step of the central differences, in ln of the parameter (0.01 = 1 %).
    #[arg(long, value_name = "H", default_value_t = sensitivity::DEFAULT_STEP_LN)]
    step: f64,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    format: Format,
    /// Also draw a tornado plot (SVG): per group and channel, the parameters' RMS elasticities
    /// sorted by size.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Replace the plot file if it exists.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    read: super::rate::ReadArgs,
}

/// The campaign options for reading `recordings` (shared with `calibrate`).
pub fn campaign_options(recordings: &[PathBuf], read: &super::rate::ReadArgs) -> CampaignOptions {
    CampaignOptions {
        inputs: recordings.to_vec(),
        read: read.options(),
        command_line: std::env::args().collect(),
        timestamp_utc: bogieval::campaign::timestamp_utc(),
    }
}

/// Print what could not be used (files, groups) to stderr.
pub fn report_unused(data: &calibrate::CampaignData) {
    for f in &data.failures {
        eprintln!("warning: {f}; the file was not used");
    }
    for s in &data.skipped {
        eprintln!("warning: {s}");
    }
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    args.read.rate.apply(&mut cfg)?;
    let params = match &args.params {
        Some(p) => Param::parse_list(p)?,
        None => Param::ALL.to_vec(),
    };
    if let Some(p) = &args.plot
        && p.exists()
        && !args.force
    {
        anyhow::bail!(
            "`{}` exists: refusing to overwrite it (pass --force)",
            p.display()
        );
    }
    let opts = campaign_options(&args.recordings, &args.read);
    let data = calibrate::measure(&cfg, &opts, &Bar::new())?;
    report_unused(&data);
    let run = sensitivity::run(&cfg, &data, &params, args.step)?;
    match args.format {
        Format::Table => print!("{}", calibration::sensitivity_table(&run)),
        Format::Json => print!("{}", calibration::sensitivity_json(&run)),
    }
    if let Some(path) = &args.plot
        && let Some(svg) = tornado::svg(&tornado::groups_of(&run))?
    {
        calibrate::output::write(path, &svg, args.force)?;
        eprintln!("tornado plot: {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
