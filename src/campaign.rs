//! A validation campaign, the tool's main job: recording files in, a [`ValidationReport`] and a
//! verdict out. This is the thin layer that runs the stages in order (DESIGN section 1) and
//! owns none of them: the files are read and measured by `bogieval-measure` (in parallel; one
//! unreadable file is reported and the others go on), every speed group is simulated at every
//! quality level through the recordings' band-pass by `bogieval-simulate`, judged by
//! `bogieval-compare` (with the predictive check over the campaign's own layout), and laid out
//! as a report by `bogieval-report`, which also writes it.

use bogieval_compare::Outcome;
use bogieval_compare::predictive::TrackPool;
use bogieval_core::config::Config;
use bogieval_model::TrackMemo;
use bogieval_report::ValidationReport;
use bogieval_report::assemble::{self, Parts};

pub use bogieval_compare::{Status, predictive_pool};
pub use bogieval_core::progress::{NoProgress, Progress};
pub use bogieval_measure::{
    CampaignError, CampaignOptions, FileFailure, FileMeasurement, Pool, PoolGroup, Pooled,
    expand_inputs, measure_file, pool, read_files,
};
pub use bogieval_simulate::simulate_level;

/// The outcome of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// Everything the report shows.
    pub report: ValidationReport,
    /// Files that could not be read; the others were used.
    pub failures: Vec<FileFailure>,
}

impl CampaignOutcome {
    /// The campaign's status: bad input outranks the verdict, since a campaign with a
    /// missing file or no sequences has not been checked as a whole.
    pub fn status(&self) -> Status {
        if !self.failures.is_empty() || self.report.sequences.is_empty() {
            return Status::BadInput;
        }
        match self.report.comparison.verdict.outcome {
            Outcome::Pass => Status::Passed,
            Outcome::Fail => Status::Failed,
            Outcome::Inconclusive => Status::Inconclusive,
        }
    }
}

/// Run a whole campaign.
pub fn run(
    cfg: &Config,
    opts: &CampaignOptions,
    progress: &dyn Progress,
) -> Result<CampaignOutcome, CampaignError> {
    let memo = TrackMemo::new();
    // The predictive check's track pool depends on the config only: it is built while the
    // files are read.
    let (read, track_pool) = rayon::join(
        || read_files(cfg, opts, progress, &memo),
        || predictive_pool(cfg),
    );
    let (measured, failures) = read?;
    let track_pool = track_pool?;
    let mut report = build_report(
        cfg,
        opts,
        &measured,
        &failures,
        progress,
        &memo,
        &track_pool,
    )?;
    if report.comparison.verdict.outcome == Outcome::Fail {
        explain_failure(cfg, &measured, &mut report);
    }
    Ok(CampaignOutcome { report, failures })
}

/// Add the "what would explain it" hints of a failed validation to its report (a warning
/// instead when the model cannot make them).
fn explain_failure(cfg: &Config, measured: &[FileMeasurement], report: &mut ValidationReport) {
    use bogieval_calibrate::explain;
    let checks = explain::failed_checks(&report.comparison.verdict);
    if checks.is_empty() {
        return;
    }
    match explain::explain(cfg, &checks, pool(cfg, measured).sample_rate_hz) {
        Ok(e) => report.explanation = Some(e),
        Err(e) => report.warnings.push(format!(
            "the hints on what would explain the failed checks could not be made: {e}"
        )),
    }
}

/// Everything after reading: pool and group the sequences of the measured files, simulate,
/// replay the layout (the predictive check), compare and assemble the report. [`run`] calls
/// it after reading the files; a caller that measured recordings itself (or runs many
/// campaigns, sharing `memo` and `pool`) calls it directly.
pub fn build_report(
    cfg: &Config,
    opts: &CampaignOptions,
    measured: &[FileMeasurement],
    failures: &[FileFailure],
    progress: &dyn Progress,
    memo: &TrackMemo,
    track_pool: &TrackPool,
) -> Result<ValidationReport, CampaignError> {
    let pool = pool(cfg, measured);
    let sims = bogieval_simulate::simulate_groups(cfg, &pool, memo, progress)
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let psds = bogieval_simulate::pool_psds(cfg, &pool, &sims)?;
    let comparison = bogieval_compare::judge(cfg, measured, &pool, &sims, track_pool, progress)?;
    let group_speeds: Vec<f64> = pool.groups.iter().map(|g| g.speed_kmh).collect();
    let rms_curves = bogieval_simulate::rms_curves(cfg, &group_speeds, pool.sample_rate_hz, memo)?;
    Ok(assemble::validation_report(
        cfg,
        Parts {
            command_line: opts.command_line.clone(),
            timestamp_utc: opts.timestamp_utc.clone(),
            measured,
            failures,
            pool: &pool,
            comparison,
            psds,
            rms_curves,
        },
    ))
}

/// The current time as RFC 3339 UTC, or `SOURCE_DATE_EPOCH` when set (reproducible reports).
pub fn timestamp_utc() -> String {
    let secs = std::env::var("SOURCE_DATE_EPOCH")
        .ok()
        .and_then(|s| s.trim().parse::<i64>().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs() as i64)
                .unwrap_or(0)
        });
    bogieval_ingest::clock::rfc3339(secs)
}
