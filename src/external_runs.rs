//! A campaign judged against another model's simulation runs (`validate --simulated-runs
//! DIR`) instead of the built-in model: the thin layer that runs the stages in order. The
//! recordings are read and measured as in [`crate::campaign`], the runs by `bogieval-external`
//! (with `[simulated.channels]`); the built-in model still simulates every group, since the
//! measured side's intervals are the predictive check's (the campaign replayed on model track)
//! and its filter; `bogieval-compare` judges the groups against the runs
//! ([`bogieval_compare::external`]), and with `compare_builtin` against the built-in reference
//! level too, shown beside it.

use crate::campaign::CampaignOutcome;
use bogieval_compare::external::{RunGroup, RunMean, Runs};
use bogieval_core::config::Config;
use bogieval_core::progress::Progress;
use bogieval_external::RunsError;
use bogieval_measure::{CampaignError, CampaignOptions};
use bogieval_model::TrackMemo;
use bogieval_report::assemble::{self, Parts};
use std::path::PathBuf;
use thiserror::Error;

/// What the runs are and how they are shown.
#[derive(Debug, Clone)]
pub struct RunsOptions {
    /// The folder of runs, one file per run.
    pub dir: PathBuf,
    /// Also judge the built-in model and show it beside the runs' (the runs' verdict decides).
    pub compare_builtin: bool,
}

/// A campaign with runs that cannot be run.
#[derive(Debug, Error)]
pub enum ExternalRunsError {
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    #[error(transparent)]
    Runs(#[from] RunsError),
}

/// Run a whole campaign against the runs in `runs.dir`.
pub fn run(
    cfg: &Config,
    opts: &CampaignOptions,
    runs: &RunsOptions,
    progress: &dyn Progress,
) -> Result<CampaignOutcome, ExternalRunsError> {
    let memo = TrackMemo::new();
    let (read, (track_pool, measured_runs)) = rayon::join(
        || bogieval_measure::read_files(cfg, opts, progress, &memo),
        || {
            rayon::join(
                || bogieval_compare::predictive_pool(cfg),
                || bogieval_external::read_runs(&runs.dir, cfg),
            )
        },
    );
    let (measured, failures) = read?;
    let track_pool = track_pool?;
    let measured_runs = measured_runs?;
    let pool = bogieval_measure::pool(cfg, &measured);
    let sims = bogieval_simulate::simulate_groups(cfg, &pool, &memo, progress)
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let (cases, prediction) =
        bogieval_compare::judge::prepare(cfg, &measured, &pool, &sims, &track_pool, progress)?;
    let name = bogieval_external::model_name(&runs.dir.display().to_string());
    let input = Runs {
        name,
        groups: bogieval_external::at_groups(&measured_runs, &pool, cfg)
            .into_iter()
            .map(|g| RunGroup {
                window_kmh: g.window_kmh,
                runs: g
                    .runs
                    .into_iter()
                    .map(|r| RunMean {
                        source: r.source,
                        speed_kmh: r.speed_kmh,
                        sequences: r.sequences,
                        rms_mps2: r.rms_mps2,
                    })
                    .collect(),
            })
            .collect(),
        run_speeds_kmh: measured_runs
            .iter()
            .map(|r| {
                let s = &r.measurement.sequences;
                s.iter().map(|q| q.speed_kmh).sum::<f64>() / s.len() as f64
            })
            .collect(),
    };
    let compare_err = |e: bogieval_compare::CompareError| CampaignError::Compare(e.to_string());
    let comparison = bogieval_compare::external::compare_runs(
        &cases,
        &prediction,
        &input,
        &cfg.comparison,
        &cfg.track,
    )
    .map_err(compare_err)?;
    // The built-in model's PSDs and RMS curves are shown only beside its own comparison.
    let (builtin, psds, rms_curves) = if runs.compare_builtin {
        let b =
            bogieval_compare::compare_with(&cases, Some(&prediction), &cfg.comparison, &cfg.track)
                .map_err(compare_err)?;
        let psds = bogieval_simulate::pool_psds(cfg, &pool, &sims)?;
        let speeds: Vec<f64> = pool.groups.iter().map(|g| g.speed_kmh).collect();
        let curves = bogieval_simulate::rms_curves(cfg, &speeds, pool.sample_rate_hz, &memo)?;
        (Some(b), psds, curves)
    } else {
        (None, Vec::new(), Vec::new())
    };
    let mut report = assemble::validation_report(
        cfg,
        Parts {
            command_line: opts.command_line.clone(),
            timestamp_utc: opts.timestamp_utc.clone(),
            measured: &measured,
            failures: &failures,
            pool: &pool,
            comparison,
            psds,
            rms_curves,
        },
    );
    report.builtin_reference = builtin;
    for r in &measured_runs {
        for w in &r.measurement.warnings {
            report
                .warnings
                .push(format!("simulation run `{}`: {w}", r.path));
        }
    }
    Ok(CampaignOutcome { report, failures })
}
