//! Sensitivity and calibration: which parameter of the model, and by how much, would make it
//! match a campaign (DESIGN section 10).
//!
//! Owns: sensitivities, fits and the hints on a failure. Must not import the deterministic
//! route or the reports; it reads a campaign with `bogieval-measure`, runs the model as
//! `bogieval-simulate` does, and writes its fitted config with the fixtures' atomic writer.
//!
//! The measurement is read and measured once ([`CampaignData`], through the campaign's own
//! reading and grouping); the model is re-run per parameter set ([`evaluate::Evaluator`]: the
//! frequency-domain solver on tracks synthesised once, the same seeds every run).
//!
//! - [`params`]: the parameters (every `[vehicle]` key and `track.amplitude_scale`), names,
//!   units, bounds.
//! - [`data`]: what is compared, per speed group: the mean RMS per channel and the band PSD
//!   shape per channel, with covariances from the spread of the sequences.
//! - [`evaluate`]: the model's outputs for one parameter set.
//! - [`sensitivity`]: elasticities (% per %) of RMS and PSD by central differences on common
//!   random numbers.
//! - [`objective`]: whitened residuals, chi^2, deviation tables and log-spectral distances.
//! - [`mod@fit`]: Levenberg-Marquardt within bounds, identifiability, 95 % intervals,
//!   correlations.
//! - [`output`]: the fitted configuration file.
//! - [`explain`]: the smallest single-parameter changes that would bring each failed check of a
//!   validation within tolerance (a hint from the sensitivities, not a fit).
//!
//! Units: parameters in their config key's unit (kg, m, kg m^2, N/m, N s/m; the amplitude
//! factor has none), RMS in m/s^2, PSD in (m/s^2)^2/Hz, frequencies in Hz, speeds in km/h,
//! elasticities dimensionless.

pub mod data;
pub mod evaluate;
pub mod explain;
pub mod fit;
pub mod objective;
pub mod output;
pub mod params;
pub mod sensitivity;

pub use data::CampaignData;
pub use fit::{FitOptions, FitResult, Outcome, fit};
pub use params::{Bounds, Param};

use bogieval_core::config::Config;
use bogieval_core::progress::Progress;
use bogieval_measure::{CampaignError, CampaignOptions, read_files};
use thiserror::Error;

/// Why a sensitivity or calibration could not be made.
#[derive(Debug, Error)]
pub enum CalibrateError {
    /// A parameter name no key or symbol matches.
    #[error("unknown parameter `{name}`: expected one of {known}")]
    UnknownParam { name: String, known: String },
    /// Options that do not fit together.
    #[error("{0}")]
    Usage(String),
    /// The recordings could not be read or measured.
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// Nothing usable to compare with (for `sensitivity` as for `calibrate`).
    #[error("no usable data: {0}")]
    NoData(String),
    /// The model refused a parameter set.
    #[error("model at {speed_kmh:.1} km/h with {values}: {message}")]
    Model {
        speed_kmh: f64,
        values: String,
        message: String,
    },
    /// The fitted configuration could not be written.
    #[error("`{path}`: {message}")]
    Write { path: String, message: String },
}

/// Read and measure the campaign's recordings once, into what sensitivities and fits compare.
pub fn measure(
    cfg: &Config,
    opts: &CampaignOptions,
    progress: &dyn Progress,
) -> Result<CampaignData, CalibrateError> {
    let memo = bogieval_model::TrackMemo::new();
    let (measured, failures) = read_files(cfg, opts, progress, &memo)?;
    CampaignData::from_measurements(cfg, &measured, failures)
}
