//! [`ValidationReport`]: everything a report shows, already computed. The formats only lay it
//! out; nothing here is derived at render time except text.

use bogieval_compare::Comparison;
use bogieval_core::channel::{Channel, PerChannel};
use bogieval_core::config::{Config, FilterKind, Method, Scaling, SpeedClassRule};
use bogieval_core::recording::Damage;
use bogieval_simulate::{GroupPsd, RmsCurve};
use serde::Serialize;

/// What was run, with what, and when.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunInfo {
    /// bogieval's version (`CARGO_PKG_VERSION` by [`RunInfo::from_config`]).
    pub tool_version: String,
    /// The command line as given, one argument per entry.
    pub command_line: Vec<String>,
    /// When the run was made, as the caller formatted it (RFC 3339 UTC is the convention).
    /// Given by the caller so that formatting never reads the clock.
    pub timestamp_utc: String,
    /// SHA-256 of the effective config's TOML, hex.
    pub config_digest: String,
    /// The effective config, TOML.
    pub config_toml: String,
    /// Seed of realisation 0; realisation r used seed + r.
    pub seed: u64,
    /// Track realisations per speed and level.
    pub realizations: usize,
    pub method: Method,
    pub scaling: Scaling,
    pub speed_class: SpeedClassRule,
    pub filter_kind: FilterKind,
    /// Order of each of the high-pass and low-pass filters.
    pub filter_order: usize,
    /// The band rule in words ("[V / 120 m, V / 3 m]").
    pub band_rule: String,
}

impl RunInfo {
    /// Fill the run info from the effective config.
    pub fn from_config(cfg: &Config, command_line: Vec<String>, timestamp_utc: String) -> Self {
        RunInfo {
            tool_version: env!("CARGO_PKG_VERSION").to_string(),
            command_line,
            timestamp_utc,
            config_digest: cfg.digest(),
            config_toml: cfg.to_toml(),
            seed: cfg.simulation.seed,
            realizations: cfg.simulation.realizations,
            method: cfg.simulation.method,
            scaling: cfg.track.scaling,
            speed_class: cfg.track.speed_class,
            filter_kind: cfg.filter.kind,
            filter_order: cfg.filter.order,
            band_rule: format!(
                "[V / {} m, V / {} m]",
                cfg.filter.wavelength_max_m, cfg.filter.wavelength_min_m
            ),
        }
    }
}

/// One input recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputFile {
    /// The path as the user gave it.
    pub path: String,
    /// `mcap` or `csv` (with the GPS source if separate, e.g. `csv + nmea`).
    pub format: String,
    pub sample_rate_hz: f64,
    pub duration_s: f64,
    /// Sequences taken from this file.
    pub n_sequences: usize,
    /// Where reading stopped early, if it did.
    pub damage: Option<Damage>,
    /// What the reader noted.
    pub warnings: Vec<String>,
    /// The channels this recording does not carry (its channel map left them out); absent
    /// from report.json for a recording of all four.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
}

/// One row of the `sequences` listing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SequenceRow {
    /// Index in its file's sequence list.
    pub index: usize,
    pub file: String,
    pub t_start_s: f64,
    pub t_end_s: f64,
    /// Time-weighted mean speed, km/h.
    pub speed_kmh: f64,
    /// Max - min of the speed over the sequence, km/h.
    pub speed_spread_kmh: f64,
    pub band_lo_hz: f64,
    pub band_hi_hz: f64,
    /// Band-passed RMS per channel, m/s^2.
    pub rms_mps2: PerChannel<f64>,
    /// The group it belongs to, if any.
    pub group: Option<String>,
}

impl SequenceRow {
    /// The listing row of a measured sequence.
    pub fn new(
        s: &bogieval_compare::MeasuredSequence,
        speed_spread_kmh: f64,
        band: bogieval_signal::Band,
        group: Option<String>,
    ) -> SequenceRow {
        SequenceRow {
            index: s.index,
            file: s.source.clone(),
            t_start_s: s.t_start_s,
            t_end_s: s.t_end_s,
            speed_kmh: s.speed_kmh,
            speed_spread_kmh,
            band_lo_hz: band.lo_hz,
            band_hi_hz: band.hi_hz,
            rms_mps2: s.rms_mps2,
            group,
        }
    }
}

/// A window no sequence could use, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RejectedWindow {
    pub file: String,
    pub t_start_s: f64,
    pub t_end_s: f64,
    /// The channel concerned, or `None` when all are.
    pub channel: Option<Channel>,
    pub reason: String,
}

/// GPS speed of one file over time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeedProfile {
    pub file: String,
    pub t_s: Vec<f64>,
    pub speed_kmh: Vec<f64>,
}

/// Inputs of the plots that are not in the comparison itself. Any list may be empty; the
/// plot is then left out.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct PlotData {
    pub speed_profiles: Vec<SpeedProfile>,
    pub rms_curves: Vec<RmsCurve>,
    pub psds: Vec<GroupPsd>,
}

/// Everything a report shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationReport {
    pub run: RunInfo,
    pub inputs: Vec<InputFile>,
    pub sequences: Vec<SequenceRow>,
    pub rejected: Vec<RejectedWindow>,
    /// The channels no recording of the campaign carries: not judged, the verdict is over the
    /// others; absent from report.json when every channel is recorded somewhere.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_recorded: Vec<Channel>,
    /// The groups with their comparisons and the verdict.
    pub comparison: Comparison,
    /// Warnings of the run (the comparison's own are in `comparison.warnings`).
    pub warnings: Vec<String>,
    pub plots: PlotData,
    /// When the validation failed: the single-parameter changes that would bring each failed
    /// check within tolerance (a hint from the sensitivities, not a fit).
    pub explanation: Option<bogieval_calibrate::explain::Explanation>,
    /// The deterministic route's comparison, when a track geometry was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deterministic: Option<bogieval_deterministic::DeterministicResult>,
    /// With `--compare-builtin` beside another model's runs: the built-in model's comparison
    /// of the same groups, shown as reference (`comparison` then holds the external model's,
    /// which decides).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub builtin_reference: Option<bogieval_compare::Comparison>,
}

/// Which comparison decides a validation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DecidedBy {
    /// The statistical comparison (measured RMS against model tracks of a quality level).
    Statistical,
    /// With a track geometry: the model over that track, signal against signal.
    Deterministic,
}

/// The outcome a validation ends with, as its exit code reports it (before any
/// `--inconclusive` mapping and apart from unreadable files).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalOutcome {
    Pass,
    Fail,
    Inconclusive,
    /// The deterministic comparison could not be made (no credible alignment, no sequence
    /// on the geometry): bad input.
    Refused,
}

impl FinalOutcome {
    /// "PASS", "FAIL", "INCONCLUSIVE" or "REFUSED".
    pub fn word(self) -> &'static str {
        match self {
            FinalOutcome::Pass => "PASS",
            FinalOutcome::Fail => "FAIL",
            FinalOutcome::Inconclusive => "INCONCLUSIVE",
            FinalOutcome::Refused => "REFUSED",
        }
    }
}

impl ValidationReport {
    /// The deciding comparison and its outcome: the deterministic one when a track geometry
    /// was given (the statistical verdict is then context), else the statistical verdict.
    pub fn decision(&self) -> (FinalOutcome, DecidedBy) {
        use bogieval_compare::Outcome;
        use bogieval_deterministic::DeterministicOutcome;
        match &self.deterministic {
            Some(d) => (
                match d.outcome() {
                    DeterministicOutcome::Pass => FinalOutcome::Pass,
                    DeterministicOutcome::Fail => FinalOutcome::Fail,
                    DeterministicOutcome::Refused => FinalOutcome::Refused,
                },
                DecidedBy::Deterministic,
            ),
            None => (
                match self.comparison.verdict.outcome {
                    Outcome::Pass => FinalOutcome::Pass,
                    Outcome::Fail => FinalOutcome::Fail,
                    Outcome::Inconclusive => FinalOutcome::Inconclusive,
                },
                DecidedBy::Statistical,
            ),
        }
    }

    /// Every warning: the run's, then the comparison's.
    pub fn all_warnings(&self) -> impl Iterator<Item = &String> {
        self.warnings.iter().chain(&self.comparison.warnings)
    }
}
