//! A validation campaign, the tool's main job: recording files in, a [`ValidationReport`] and a
//! verdict out.
//!
//! The steps are those of DESIGN section 1: every file is read and measured on its own (in
//! parallel; one unreadable file is reported and the others go on), the sequences of all files
//! are pooled and grouped by speed, every group's mean speed is simulated for every quality
//! level through the same band-pass the recordings went through (designed at the recordings'
//! sample rate), and [`compare`] judges the result. Nothing here formats: [`crate::report`]
//! writes what this returns.

use crate::channel::{CHANNELS, PerChannel};
use crate::compare::{
    self, Comparison, GroupCase, MeasuredGroup, MeasuredSequence, Outcome, SimulatedLevel,
};
use crate::config::{Config, Method, Quality};
use crate::ingest::{self, ReadOptions};
use crate::model::{self, SimRequest, TrackMemo};
use crate::pipeline::{self, Measurement, SequenceResult};
use crate::predictive::{self, GroupLayout, Odometer, PredictiveOptions, SequencePlace, TrackPool};
use crate::progress::FileBytes;
pub use crate::progress::{NoProgress, Progress};
use crate::recording::Damage;
use crate::report::{
    GroupPsd, InputFile, LevelSpectrum, PlotData, RejectedWindow, RmsCurve, RunInfo, SequenceRow,
    Spectrum, SpeedProfile, ValidationReport,
};
use crate::segment;
use crate::signal::{Band, BandPass, psd};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A campaign that cannot be run at all (no report is written).
#[derive(Debug, Error)]
pub enum CampaignError {
    /// An input path does not exist or cannot be listed.
    #[error("input `{path}`: {message}")]
    Input { path: String, message: String },
    /// No input file could be read.
    #[error("no recording could be read:\n{}", .failures.iter().map(|f| format!("  {f}")).collect::<Vec<_>>().join("\n"))]
    NothingRead { failures: Vec<FileFailure> },
    /// The simulation could not be run with this config.
    #[error("simulation at {speed_kmh:.1} km/h, {quality}: {message}")]
    Simulation {
        speed_kmh: f64,
        quality: Quality,
        message: String,
    },
    /// The comparison refused its input.
    #[error("comparison: {0}")]
    Compare(String),
    /// The predictive check could not be run with this config.
    #[error("predictive check: {0}")]
    Predictive(String),
}

/// A file that could not be read or measured.
#[derive(Debug, Clone, PartialEq)]
pub struct FileFailure {
    /// The file, as named.
    pub path: String,
    /// What went wrong (the ingest error's message).
    pub error: String,
}

/// The error with its file named once: an ingest error already starts with the file, a
/// measuring error does not.
impl std::fmt::Display for FileFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.error.contains(&self.path) {
            f.write_str(&self.error)
        } else {
            write!(f, "{}: {}", self.path, self.error)
        }
    }
}

/// What a campaign is run on.
#[derive(Debug, Clone, Default)]
pub struct CampaignOptions {
    /// Recording files, or folders holding them (their `.mcap` and `.csv` files, sorted).
    pub inputs: Vec<PathBuf>,
    /// How files are read (strictness, a separate GPS file).
    pub read: ReadOptions,
    /// The command line, for the report.
    pub command_line: Vec<String>,
    /// The report's time stamp (UTC, RFC 3339); the caller decides so reports can be made
    /// reproducible.
    pub timestamp_utc: String,
}

/// The outcome of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignOutcome {
    /// Everything the report shows.
    pub report: ValidationReport,
    /// Files that could not be read; the others were used.
    pub failures: Vec<FileFailure>,
}

/// How a campaign ended, as the exit code reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Every check passed and every file was read (exit code 0).
    Passed,
    /// The comparison failed (exit code 1).
    Failed,
    /// Some input was unusable: a file could not be read, or no sequence was found
    /// (exit code 2; the report is still written for what could be used).
    BadInput,
    /// The campaign cannot decide (exit code 3).
    Inconclusive,
}

impl Status {
    /// The process exit code: 0 pass, 1 fail, 2 bad input, 3 inconclusive.
    pub fn exit_code(self) -> u8 {
        match self {
            Status::Passed => 0,
            Status::Failed => 1,
            Status::BadInput => 2,
            Status::Inconclusive => 3,
        }
    }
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

/// The recording files named by `inputs`: files as given, folders expanded to their files
/// whose extension is a format bogieval reads (`.mcap`, `.csv`, and those of
/// [`ingest::registry::SIGNAL_FORMATS`]; not recursing; sorted by name so runs are
/// reproducible).
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, CampaignError> {
    let mut out = Vec::new();
    for p in inputs {
        let err = |message: String| CampaignError::Input {
            path: p.display().to_string(),
            message,
        };
        let meta = std::fs::metadata(p).map_err(|e| err(e.to_string()))?;
        if !meta.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| err(e.to_string()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|f| f.is_file() && is_recording_name(f))
            .collect();
        if found.is_empty() {
            return Err(err(format!(
                "folder holds no recording (files named like one: {})",
                ingest::registry::known_formats()
            )));
        }
        found.sort();
        out.extend(found);
    }
    if out.is_empty() {
        return Err(CampaignError::Input {
            path: String::new(),
            message: "no recording named".into(),
        });
    }
    Ok(out)
}

fn is_recording_name(p: &Path) -> bool {
    ingest::registry::is_recording_name(p)
}

/// One file, read and measured.
#[derive(Debug, Clone)]
pub struct FileMeasurement {
    /// The file, as named.
    pub path: String,
    /// `mcap` or `csv`.
    pub format: String,
    /// Where reading stopped early, if it did.
    pub damage: Option<Damage>,
    /// Its sequences and rejected windows.
    pub measurement: Measurement,
}

/// Read and measure one file: streamed when it can be ([`pipeline::measure_path`], memory
/// independent of its length), otherwise read whole and dropped as soon as it is measured.
pub fn measure_file(
    path: &Path,
    cfg: &Config,
    read: &ReadOptions,
) -> Result<FileMeasurement, FileFailure> {
    measure_file_with(path, cfg, read, &|_| {})
}

/// [`measure_file`], telling `read_to` the byte offsets of the file a streamed read gets past
/// (for progress; see [`ingest::stream_recording_with`]).
pub fn measure_file_with(
    path: &Path,
    cfg: &Config,
    read: &ReadOptions,
    read_to: &(dyn Fn(u64) + Sync),
) -> Result<FileMeasurement, FileFailure> {
    let name = path.display().to_string();
    let fail = |error: String| FileFailure {
        path: name.clone(),
        error,
    };
    let format = ingest::format_of(path);
    if let Some((measurement, damage, _)) = pipeline::measure_path_with(path, cfg, read, read_to) {
        return Ok(FileMeasurement {
            path: name,
            format: format.to_string(),
            damage,
            measurement,
        });
    }
    let rec = ingest::read_recording(path, cfg, read).map_err(|e| fail(e.to_string()))?;
    let measurement = pipeline::measure(&rec, cfg).map_err(|e| fail(e.to_string()))?;
    Ok(FileMeasurement {
        path: name,
        format: format.to_string(),
        damage: rec.damage.clone(),
        measurement,
    })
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
    use crate::calibrate::explain;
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

/// Read and measure every input file, in parallel (one unreadable file is reported and the
/// others go on), while the model's tracks are synthesised into `memo` (when they do not
/// depend on the speeds found) on whatever the reading leaves idle. Errs when no file could be
/// read. `calibrate` and `sensitivity` measure a campaign with this once and re-run only the
/// model.
pub fn read_files(
    cfg: &Config,
    opts: &CampaignOptions,
    progress: &dyn Progress,
    memo: &TrackMemo,
) -> Result<(Vec<FileMeasurement>, Vec<FileFailure>), CampaignError> {
    let files = expand_inputs(&opts.inputs)?;
    // Counted in bytes, so that one long recording moves as it is read.
    let lens: Vec<u64> = files
        .iter()
        .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
        .collect();
    progress.stage_bytes("reading recordings", lens.iter().sum());
    let (results, ()) = rayon::join(
        || -> Vec<Result<FileMeasurement, FileFailure>> {
            files
                .par_iter()
                .zip(&lens)
                .map(|(f, &len)| {
                    let bytes = FileBytes::new(progress, len);
                    let r = measure_file_with(f, cfg, &opts.read, &|at| bytes.reached(at));
                    bytes.finish();
                    r
                })
                .collect()
        },
        || memo.prewarm(cfg),
    );
    progress.finish();
    let mut measured = Vec::new();
    let mut failures = Vec::new();
    for r in results {
        match r {
            Ok(m) => measured.push(m),
            Err(f) => failures.push(f),
        }
    }
    if measured.is_empty() {
        return Err(CampaignError::NothingRead { failures });
    }
    Ok((measured, failures))
}

/// The predictive check's track pool for a config ([`TrackPool`]: the reference level,
/// `comparison.pool_tracks` realisations, seeds derived from `simulation.seed`). It depends
/// on the config only, so callers running many campaigns with one config build it once.
pub fn predictive_pool(cfg: &Config) -> Result<TrackPool, CampaignError> {
    TrackPool::new(
        cfg,
        cfg.comparison.reference_quality,
        cfg.comparison.pool_tracks,
        cfg.simulation.seed,
    )
    .map_err(|e| CampaignError::Predictive(e.to_string()))
}

/// A pooled sequence: which file, and its result.
#[derive(Debug, Clone, Copy)]
pub struct Pooled<'a> {
    /// The file, as named.
    pub file: &'a str,
    /// Its measurement.
    pub seq: &'a SequenceResult,
}

/// One speed group of the pooled sequences.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolGroup {
    /// Its name in reports ("117 km/h"), unique in the campaign.
    pub label: String,
    /// Mean speed of its sequences, km/h (the simulated speed).
    pub speed_kmh: f64,
    /// Its sequences' speeds, km/h, in `members` order.
    pub speeds_kmh: Vec<f64>,
    /// Indices into [`Pool::sequences`].
    pub members: Vec<usize>,
}

/// The sequences of every file, pooled and grouped by speed (`segmentation.group_width_kmh`).
#[derive(Debug, Clone)]
pub struct Pool<'a> {
    /// Every sequence, file by file in input order.
    pub sequences: Vec<Pooled<'a>>,
    /// The groups, in [`segment::group`] order.
    pub groups: Vec<PoolGroup>,
    /// The sample rate the simulated measurement chain uses, Hz: the recordings' (ingest checks
    /// each file's four channels share one), else `simulation.output_rate_hz`.
    pub sample_rate_hz: f64,
}

/// Pool the files' sequences and group them by speed.
pub fn pool<'a>(cfg: &Config, measured: &'a [FileMeasurement]) -> Pool<'a> {
    let sequences: Vec<Pooled> = measured
        .iter()
        .flat_map(|f| {
            f.measurement
                .sequences
                .iter()
                .map(move |seq| Pooled { file: &f.path, seq })
        })
        .collect();
    let speeds: Vec<f64> = sequences.iter().map(|p| p.seq.speed_kmh).collect();
    let mut labels: Vec<String> = Vec::new();
    let groups = segment::group(&speeds, cfg.segmentation.group_width_kmh)
        .into_iter()
        .map(|members| {
            let sp: Vec<f64> = members.iter().map(|&i| speeds[i]).collect();
            let mean = sp.iter().sum::<f64>() / sp.len() as f64;
            let label = segment::group_label(mean, &labels);
            labels.push(label.clone());
            PoolGroup {
                label,
                speed_kmh: mean,
                speeds_kmh: sp,
                members,
            }
        })
        .collect();
    let sample_rate_hz = measured
        .iter()
        .map(|m| m.measurement.sample_rate_hz)
        .find(|r| *r > 0.0)
        .unwrap_or(cfg.simulation.output_rate_hz);
    Pool {
        sequences,
        groups,
        sample_rate_hz,
    }
}

/// One group's simulations: the band and its filter, the levels for the comparison, and each
/// level's mean K_eta^2 (for the model PSD without synthesising the tracks again).
struct SimulatedGroup {
    band: Band,
    filter: BandPass,
    levels: Vec<SimulatedLevel>,
    k_eta_sq: Vec<(Quality, f64)>,
}

/// Simulate one level at a group's speed as the campaign compares it: the config's
/// realisations, seed and solver, measured through the recordings' band-pass (designed at
/// their sample rate), tracks from `memo`.
pub fn simulate_level(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<model::SimStats, CampaignError> {
    let (_, filter) = band_pass(cfg, speed_kmh, quality, sample_rate_hz)?;
    simulate_through(cfg, speed_kmh, quality, &filter, memo)
}

/// The wavelength band of `[filter]` at `speed_kmh` and the recordings' band-pass for it,
/// designed at their sample rate; a design failure is reported against the level it was for.
fn band_pass(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    sample_rate_hz: f64,
) -> Result<(Band, BandPass), CampaignError> {
    let band = Band::for_speed(
        speed_kmh,
        cfg.filter.wavelength_min_m,
        cfg.filter.wavelength_max_m,
    );
    let filter = BandPass::with_design_rate(band, &cfg.filter, sample_rate_hz).map_err(|e| {
        CampaignError::Simulation {
            speed_kmh,
            quality,
            message: e.to_string(),
        }
    })?;
    Ok((band, filter))
}

/// [`simulate_level`] through a band-pass already designed.
fn simulate_through(
    cfg: &Config,
    speed_kmh: f64,
    quality: Quality,
    filter: &BandPass,
    memo: &TrackMemo,
) -> Result<model::SimStats, CampaignError> {
    let mut req = SimRequest::from_config(cfg, speed_kmh, quality);
    req.filter = Some(filter);
    req.memo = Some(memo);
    model::simulate(cfg, &req).map_err(|e| CampaignError::Simulation {
        speed_kmh,
        quality,
        message: e.to_string(),
    })
}

/// Simulate one group speed at every level, through the recordings' band-pass.
fn simulate_group(
    cfg: &Config,
    speed_kmh: f64,
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<SimulatedGroup, CampaignError> {
    let (band, filter) = band_pass(
        cfg,
        speed_kmh,
        cfg.comparison.reference_quality,
        sample_rate_hz,
    )?;
    let mut levels = Vec::new();
    let mut k_eta_sq = Vec::new();
    for &quality in &cfg.comparison.qualities {
        let s = simulate_through(cfg, speed_kmh, quality, &filter, memo)?;
        k_eta_sq.push((quality, s.mean_k_eta_sq));
        levels.push(SimulatedLevel {
            quality,
            speed_kmh,
            seed: s.seed,
            method: s.method,
            scaling: s.scaling,
            sigma_uic_mm: s.sigma_uic_mm,
            eta_adm_mm: s.eta_adm_mm,
            class_label: s.class_label,
            per_realization: s.per_realization,
        });
    }
    Ok(SimulatedGroup {
        band,
        filter,
        levels,
        k_eta_sq,
    })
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
    // One sample rate for the simulated measurement chain (files of different rates each
    // filter at their own).
    let Pool {
        sequences: pooled,
        groups,
        sample_rate_hz: fs,
    } = pool(cfg, measured);
    let mut group_of = vec![None; pooled.len()];
    for g in &groups {
        for &i in &g.members {
            group_of[i] = Some(g.label.clone());
        }
    }
    let measured_groups: Vec<(String, f64, Vec<f64>, Vec<usize>)> = groups
        .into_iter()
        .map(|g| (g.label, g.speed_kmh, g.speeds_kmh, g.members))
        .collect();

    // The groups' speeds mostly share UIC classes, so their tracks are synthesised once.
    progress.stage("simulating", measured_groups.len() as u64);
    let sims: Vec<Result<SimulatedGroup, CampaignError>> = measured_groups
        .par_iter()
        .map(|(_, mean, _, _)| {
            let r = simulate_group(cfg, *mean, fs, memo);
            progress.step();
            r
        })
        .collect();
    progress.finish();

    // Where every sequence lies along its recording's route, for the predictive check.
    let file_index: std::collections::HashMap<&str, usize> = measured
        .iter()
        .enumerate()
        .map(|(i, m)| (m.path.as_str(), i))
        .collect();
    let odometers: Vec<Option<Odometer>> = measured
        .iter()
        .map(|m| Odometer::new(&m.measurement.speed_track.samples))
        .collect();

    let mut cases = Vec::new();
    let mut psds = Vec::new();
    let mut layouts = Vec::new();
    let mut filters = Vec::new();
    for ((label, mean, sp, members), sim) in measured_groups.iter().zip(sims) {
        let SimulatedGroup {
            band,
            filter,
            levels: simulated,
            k_eta_sq,
        } = sim?;
        layouts.push(GroupLayout {
            speed_kmh: *mean,
            places: members
                .iter()
                .map(|&i| {
                    let p = &pooled[i];
                    let route = file_index[p.file];
                    let duration = p.seq.t_end_s - p.seq.t_start_s;
                    SequencePlace {
                        route,
                        x_start_m: odometers[route]
                            .as_ref()
                            .map_or(p.seq.t_start_s * p.seq.speed_kmh / 3.6, |o| {
                                o.at(p.seq.t_start_s)
                            }),
                        length_m: p.seq.speed_kmh / 3.6 * duration,
                    }
                })
                .collect(),
        });
        filters.push(filter);
        let sequences = members
            .iter()
            .map(|&i| {
                let p = &pooled[i];
                MeasuredSequence {
                    source: p.file.to_string(),
                    index: p.seq.index,
                    t_start_s: p.seq.t_start_s,
                    t_end_s: p.seq.t_end_s,
                    speed_kmh: p.seq.speed_kmh,
                    rms_mps2: p.seq.rms,
                }
            })
            .collect();
        psds.extend(group_psds(cfg, label, *mean, members, &pooled, &k_eta_sq)?);
        cases.push(GroupCase {
            measured: MeasuredGroup {
                label: label.clone(),
                speed_kmh: *mean,
                speed_min_kmh: sp.iter().copied().fold(f64::INFINITY, f64::min),
                speed_max_kmh: sp.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                band,
                sequences,
            },
            simulated,
        });
    }
    progress.stage("predictive check", 1);
    let filter_refs: Vec<Option<&dyn crate::signal::BandFilter>> = filters
        .iter()
        .map(|f| Some(f as &dyn crate::signal::BandFilter))
        .collect();
    let prediction = predictive::predict(
        cfg,
        &layouts,
        &filter_refs,
        track_pool,
        &PredictiveOptions::from_config(cfg),
    )
    .map_err(|e| CampaignError::Predictive(e.to_string()))?;
    progress.step();
    progress.finish();
    let comparison: Comparison =
        compare::compare_with(&cases, Some(&prediction), &cfg.comparison, &cfg.track)
            .map_err(|e| CampaignError::Compare(e.to_string()))?;

    let mut warnings: Vec<String> = failures
        .iter()
        .map(|f| format!("{f}; the file was not used, the other files were"))
        .collect();
    if pooled.is_empty() {
        // Name the recordings read, so the message says which files it is about.
        let read: Vec<String> = measured
            .iter()
            .map(|m| {
                format!(
                    "{}: {:.1} s, {} rejected windows",
                    m.path,
                    m.measurement.duration_s,
                    m.measurement.rejected.len()
                )
            })
            .collect();
        let read = if read.is_empty() {
            String::new()
        } else {
            format!(" ({})", read.join("; "))
        };
        warnings.push(format!(
            "no constant-speed sequence was found in any recording{read}: see the rejected \
             windows for the reasons, and `bogieval config` for the segmentation thresholds"
        ));
    }

    let inputs = measured
        .iter()
        .map(|m| InputFile {
            path: m.path.clone(),
            format: m.format.clone(),
            sample_rate_hz: m.measurement.sample_rate_hz,
            duration_s: m.measurement.duration_s,
            n_sequences: m.measurement.sequences.len(),
            damage: m.damage.clone(),
            warnings: m.measurement.warnings.clone(),
        })
        .collect();
    let sequences = pooled
        .iter()
        .zip(&group_of)
        .map(|(p, g)| SequenceRow {
            index: p.seq.index,
            file: p.file.to_string(),
            t_start_s: p.seq.t_start_s,
            t_end_s: p.seq.t_end_s,
            speed_kmh: p.seq.speed_kmh,
            speed_spread_kmh: p.seq.speed_spread_kmh,
            band_lo_hz: p.seq.band.lo_hz,
            band_hi_hz: p.seq.band.hi_hz,
            rms_mps2: p.seq.rms,
            group: g.clone(),
        })
        .collect();
    let rejected = measured
        .iter()
        .flat_map(|m| {
            m.measurement.rejected.iter().map(|r| RejectedWindow {
                file: m.path.clone(),
                t_start_s: r.t_start_s,
                t_end_s: r.t_end_s,
                channel: None,
                reason: r.reason.clone(),
            })
        })
        .collect();
    let speed_profiles = measured
        .iter()
        .map(|m| SpeedProfile {
            file: m.path.clone(),
            t_s: m.measurement.speed_profile.iter().map(|p| p.0).collect(),
            speed_kmh: m.measurement.speed_profile.iter().map(|p| p.1).collect(),
        })
        .collect();
    let group_speeds: Vec<f64> = cases.iter().map(|c| c.measured.speed_kmh).collect();
    let rms_curves = rms_curves(cfg, &group_speeds, fs, memo)?;

    Ok(ValidationReport {
        run: RunInfo::from_config(cfg, opts.command_line.clone(), opts.timestamp_utc.clone()),
        inputs,
        sequences,
        rejected,
        comparison,
        warnings,
        plots: PlotData {
            speed_profiles,
            rms_curves,
            psds,
        },
        explanation: None,
        deterministic: None,
    })
}

/// Highest frequency shown in the PSD plots, Hz: well above every band of interest.
const PSD_PLOT_MAX_HZ: f64 = 40.0;
/// Realisations behind the RMS-against-speed curves (their spread is not shown).
const CURVE_REALIZATIONS: usize = 20;

/// The measured (mean Welch PSD over the group's sequences) and simulated (expected response
/// PSD of the model) acceleration spectra of one group, per channel, unfiltered.
fn group_psds(
    cfg: &Config,
    label: &str,
    speed_kmh: f64,
    members: &[usize],
    pooled: &[Pooled],
    k_eta_sq: &[(Quality, f64)],
) -> Result<Vec<GroupPsd>, CampaignError> {
    let mut out = Vec::new();
    let seq_psds: Vec<&PerChannel<psd::Psd>> = members
        .iter()
        .filter_map(|&i| pooled[i].seq.psd.as_ref())
        .collect();
    if seq_psds.len() != members.len() || seq_psds.is_empty() {
        return Ok(out);
    }
    // One frequency grid for the group: the sequences' common Welch grid, up to the plot limit.
    let Ok(Some(first)) = psd::average(seq_psds.iter().map(|p| p.get(CHANNELS[0]))) else {
        return Ok(out);
    };
    let keep: Vec<usize> = (0..first.freqs_hz.len())
        .filter(|&k| first.freqs_hz[k] > 0.0 && first.freqs_hz[k] <= PSD_PLOT_MAX_HZ)
        .collect();
    let freqs: Vec<f64> = keep.iter().map(|&k| first.freqs_hz[k]).collect();
    // The model's PSD of all four outputs per level, scaled by the mean K_eta^2 of the very
    // realisations the comparison used.
    let mut simulated_all = Vec::new();
    for &(quality, k2) in k_eta_sq {
        let s = model::response_psd_with_k2(cfg, speed_kmh, quality, &freqs, None, k2).map_err(
            |e| CampaignError::Simulation {
                speed_kmh,
                quality,
                message: e.to_string(),
            },
        )?;
        simulated_all.push((quality, s));
    }
    for c in CHANNELS {
        let Ok(Some(mean)) = psd::average(seq_psds.iter().map(|p| p.get(c))) else {
            continue;
        };
        let measured = Spectrum {
            freq_hz: freqs.clone(),
            density_mps2sq_per_hz: keep.iter().map(|&k| mean.density[k]).collect(),
        };
        let simulated = simulated_all
            .iter()
            .map(|(quality, s)| LevelSpectrum {
                quality: *quality,
                spectrum: Spectrum {
                    freq_hz: freqs.clone(),
                    density_mps2sq_per_hz: s.get(c).clone(),
                },
            })
            .collect();
        out.push(GroupPsd {
            group: label.to_string(),
            channel: c,
            measured,
            simulated,
        });
    }
    Ok(out)
}

/// Simulated RMS against speed (the paper's Fig. 6, measured like the recordings), from 40 km/h
/// to 10 km/h past the fastest group in 10 km/h steps plus the group speeds themselves, with
/// the frequency-domain solver.
fn rms_curves(
    cfg: &Config,
    group_speeds: &[f64],
    sample_rate_hz: f64,
    memo: &TrackMemo,
) -> Result<Vec<RmsCurve>, CampaignError> {
    let top = group_speeds
        .iter()
        .copied()
        .fold(cfg.track.vehicle_top_speed_kmh, f64::max)
        + 10.0;
    let mut speeds: Vec<f64> = (4..)
        .map(|k| 10.0 * k as f64)
        .take_while(|v| *v <= top)
        .collect();
    speeds.extend_from_slice(group_speeds);
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() < 0.05);
    let mut curves = Vec::new();
    for &quality in &cfg.comparison.qualities {
        let points: Vec<Result<PerChannel<f64>, CampaignError>> = speeds
            .par_iter()
            .map(|&v| {
                let err = |message: String| CampaignError::Simulation {
                    speed_kmh: v,
                    quality,
                    message,
                };
                let (_, filter) = band_pass(cfg, v, quality, sample_rate_hz)?;
                let mut req = SimRequest::from_config(cfg, v, quality);
                req.realizations = cfg.simulation.realizations.min(CURVE_REALIZATIONS);
                req.method = Method::Freq;
                req.filter = Some(&filter);
                req.memo = Some(memo);
                let s = model::simulate(cfg, &req).map_err(|e| err(e.to_string()))?;
                Ok(s.mean)
            })
            .collect();
        let points = points.into_iter().collect::<Result<Vec<_>, _>>()?;
        curves.push(RmsCurve {
            quality,
            speed_kmh: speeds.clone(),
            rms_mps2: PerChannel::from_fn(|c| points.iter().map(|p| *p.get(c)).collect()),
        });
    }
    Ok(curves)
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
    rfc3339(secs)
}

/// Seconds since 1970 as `YYYY-MM-DDThh:mm:ssZ` (proleptic Gregorian calendar).
pub(crate) fn rfc3339(secs: i64) -> String {
    let days = secs.div_euclid(86_400);
    let tod = secs.rem_euclid(86_400);
    let (year, month, day) = crate::ingest::clock::civil_from_days(days);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        tod / 3600,
        tod % 3600 / 60,
        tod % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_known_dates() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339(1_797_163_199), "2026-12-13T11:59:59Z");
        assert_eq!(rfc3339(-1), "1969-12-31T23:59:59Z");
    }

    #[test]
    fn labels_stay_unique() {
        let a = segment::group_label(117.2, &[]);
        let b = segment::group_label(116.8, std::slice::from_ref(&a));
        assert_eq!(a, "117 km/h");
        assert_eq!(b, "116.8 km/h");
    }

    #[test]
    fn folder_without_recordings_is_refused() {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("notes.txt"), "x").unwrap();
        let e = expand_inputs(&[d.path().to_path_buf()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("holds no recording"), "{e}");
        let e = expand_inputs(&[d.path().join("missing.mcap")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.mcap"), "{e}");
    }
}
