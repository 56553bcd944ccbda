//! `bogieval calibrate`: fit named model parameters to a campaign and write the fitted config.

use super::progress::Bar;
use super::sensitivity::{campaign_options, report_unused};
use bogieval::calibrate::{self, FitOptions, Param, output, params::parse_bounds};
use bogieval::report::calibration;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Output format of the fit's summary on stdout.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Format {
    /// Text: values, intervals, correlations, deviations before and after, history.
    Text,
    /// JSON for scripts.
    Json,
}

/// Fit model parameters to a campaign; write the complete fitted configuration.
///
/// The recordings are read and measured once (grouped by speed as `validate` does); the model
/// is re-run for each trial set of values: the reference level, the config's realisations and
/// seeds, the frequency-domain solver, measured through the recordings' band-pass. The fit
/// compares, per speed group, the mean RMS of every channel and the shape of every channel's
/// band PSD (log-spectral distance: RMS alone cannot tell a stiffer spring from a softer
/// damper, the frame's PSD peak can), each weighted by its standard error from the spread of
/// the group's sequences. Levenberg-Marquardt in ln of the values, within bounds (default:
/// 0.2x to 5x of the start, always positive).
///
/// Prints the fitted values with 95 % intervals (from the Jacobian and the measured spread),
/// the correlation of the estimates, a warning for parameters the data cannot separate or pin
/// down (those are kept at their start, not fitted to noise), the deviation table before and
/// after, and the objective's history. Fitting track.amplitude_scale (a_track) with the
/// vehicle gives the campaign's equivalent track.
///
/// The written file is the whole configuration with the fitted values, commented (fitted, from
/// what, when); `bogieval --config FITTED.toml validate ...` uses it.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Recordings (MCAP, TDMS, MDF4 or CSV files; `bogieval inspect FILE` shows what one holds), or folders holding them.
    #[arg(required = true, value_name = "RECORDING")]
    recordings: Vec<PathBuf>,
    /// Parameters to fit, comma-separated: [vehicle] keys or track.amplitude_scale, by key, key
    /// without table, or symbol (m_b, m_w, m_r, 2a_b, J_b, k_b, c_b, k_r, c_r, k_H, a_track).
    #[arg(long, required = true, value_name = "K1,K2,...")]
    params: String,
    /// Bounds, in each key's unit: KEY=LO:HI,... [default: 0.2x to 5x of the start].
    #[arg(long, value_name = "K1=LO:HI,...")]
    bounds: Option<String>,
    /// The fitted configuration file to write (TOML).
    #[arg(long, value_name = "FITTED.toml")]
    out: PathBuf,
    /// Replace the output file if it exists.
    #[arg(long)]
    force: bool,
    /// Summary format on stdout.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    #[command(flatten)]
    read: super::rate::ReadArgs,
}

pub fn run(args: Args, config: Option<&Path>) -> anyhow::Result<ExitCode> {
    let mut cfg = super::load_config(config)?;
    args.read.rate.apply(&mut cfg)?;
    let mut opts = FitOptions::new(Param::parse_list(&args.params)?);
    if let Some(b) = &args.bounds {
        opts.bounds = parse_bounds(b)?;
    }
    opts.check()?;
    if args.out.exists() && !args.force {
        anyhow::bail!(
            "`{}` exists: refusing to overwrite it (pass --force to replace it)",
            args.out.display()
        );
    }
    let copts = campaign_options(&args.recordings, &args.read);
    let data = calibrate::measure(&cfg, &copts, &Bar::new())?;
    report_unused(&data);
    let fit = calibrate::fit(&cfg, &data, &opts)?;
    let prov = output::Provenance {
        tool_version: env!("CARGO_PKG_VERSION").to_string(),
        timestamp_utc: copts.timestamp_utc.clone(),
        command_line: copts.command_line.clone(),
        files: data.files.clone(),
        n_sequences: data.n_sequences,
        groups: data.groups.iter().map(|g| g.label.clone()).collect(),
    };
    output::write(
        &args.out,
        &output::fitted_toml(&cfg, &fit, &prov),
        args.force,
    )?;
    match args.format {
        Format::Text => {
            print!("{}", calibration::fit_text(&fit));
            println!("\nfitted config: {}", args.out.display());
        }
        Format::Json => print!("{}", calibration::fit_json(&fit)),
    }
    Ok(ExitCode::SUCCESS)
}
